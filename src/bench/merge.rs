//! Merging results files: the shards of one run (or any runs of one set of
//! settings) into one set of lines.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::planner::planner_names;
use crate::report::SolveReport;

use super::keys::{condition, key};
use super::store::{read_valid, regular_or_absent, same_result, valid_lines_phrase};

/// What merging gave.
#[derive(Clone, Debug, Default)]
pub struct Merged {
    /// The lines, one per pair, sorted by scene, planner and condition,
    /// without their `shard`.
    pub lines: Vec<SolveReport>,
    /// Pairs found in more than one file (taken from the first).
    pub duplicates: usize,
    /// Shards of the split that no file held, as `K/N`.
    pub missing_shards: Vec<String>,
    /// The planners, [`planner_names`] first, then any others in the lines.
    pub planners: Vec<String>,
}

/// Reads every file and merges their lines. A file that is missing, not a
/// regular file, holds no result lines, or was made with other settings
/// than the first is refused, naming it; so is, unless `skip_bad_lines`, a
/// line that is not a report (a cut-short last line included) or that
/// repeats a pair with another result, naming file and line. Across files,
/// one scene with two contents, a pair with two results and a file whose
/// lines name different shards are refused always.
pub fn merge(inputs: &[PathBuf], skip_bad_lines: bool) -> Result<Merged> {
    let mut seen = HashMap::new();
    let mut hashes: HashMap<String, String> = HashMap::new();
    let mut m = Merged::default();
    // The first file's fingerprint, and which file set it.
    let mut settings: Option<(String, &Path)> = None;
    for f in inputs {
        if !f.exists() {
            return Err(Error::invalid(f, "No such file or directory"));
        }
        if f.is_dir() {
            return Err(Error::invalid(
                f,
                "is a directory; merge reads results files, give them (e.g. DIR/*.jsonl)",
            ));
        }
        regular_or_absent(f)?;
        let read = read_valid(f)?;
        if read.lines.is_empty() {
            return Err(Error::invalid(f, "holds no phpush bench result lines"));
        }
        // A merge takes finished files: a cut-short last line is bad too.
        let bad = read.bad_lines(true);
        let (n, lines) = (bad.len(), valid_lines_phrase(&bad));
        if n > 0 && !skip_bad_lines {
            return Err(Error::invalid(
                f,
                format!(
                    "{lines}: {n} lines are not result lines or repeat a pair with another result \
                     (give --skip-bad-lines to merge the rest)"
                ),
            ));
        }
        if n > 0 {
            crate::log::note(
                "merge",
                format!("{}: skipped {n} bad lines ({lines})", f.display()),
            );
        }
        m.duplicates += read.duplicates;
        let valid = read.lines;
        let shards: HashSet<Option<&str>> = valid.iter().map(|v| v.shard.as_deref()).collect();
        if shards.len() > 1 {
            return Err(Error::invalid(
                f,
                "holds lines of different shards; a shard's file holds its own lines only",
            ));
        }
        crate::log::note("merge", format!("{}: {} results", f.display(), valid.len()));
        for v in valid {
            if let Some(h) = hashes.get(&v.scene).filter(|&h| *h != v.scene_hash) {
                return Err(Error::invalid(
                    f,
                    format!(
                        "holds {} with content {} where an earlier file has {h}: the shards ran different scenes",
                        v.scene, v.scene_hash
                    ),
                ));
            }
            hashes.insert(v.scene.clone(), v.scene_hash.clone());
            match &settings {
                None => settings = Some((v.run.fingerprint.clone(), f)),
                Some((first, from)) if *first != v.run.fingerprint => {
                    return Err(Error::invalid(
                        f,
                        format!(
                            "was made with other settings than {} (run fingerprints {} and {}; \
                             compare their \"run\" fields); merge only shards of one run",
                            from.display(),
                            v.run.fingerprint,
                            first
                        ),
                    ));
                }
                Some(_) => {}
            }
            match seen.get(&key(&v)) {
                None => {
                    seen.insert(key(&v), m.lines.len());
                    m.lines.push(v);
                }
                Some(&i) if same_result(&m.lines[i], &v) => m.duplicates += 1,
                Some(_) => {
                    return Err(Error::invalid(
                        f,
                        format!(
                            "{} × {} has another result than in an earlier file; merge one run's shards",
                            v.scene, v.planner
                        ),
                    ));
                }
            }
        }
    }
    m.missing_shards = missing_shards(&m.lines)?;
    // Merged, the lines are one run's: which shard ran a pair no longer matters.
    for l in &mut m.lines {
        l.shard = None;
    }
    m.planners = planner_names().map(str::to_string).collect();
    for l in &m.lines {
        if !m.planners.contains(&l.planner) {
            m.planners.push(l.planner.clone());
        }
    }
    // Sorted by scene, then planner, so merged output does not depend on
    // which shard finished first.
    let rank = |p: &str| m.planners.iter().position(|x| x == p);
    m.lines.sort_by_cached_key(|v| {
        (
            v.scene.clone(),
            rank(&v.planner),
            condition(v.noise, v.closed_loop),
        )
    });
    Ok(m)
}

/// Shards must split the pairs one way (all K/N with one N); the missing
/// ones are returned.
fn missing_shards(lines: &[SolveReport]) -> Result<Vec<String>> {
    let shards: HashSet<(usize, usize)> = lines
        .iter()
        .filter_map(|l| {
            let (k, n) = l.shard.as_deref()?.split_once('/')?;
            Some((k.parse().ok()?, n.parse().ok()?))
        })
        .collect();
    let mut ns: Vec<usize> = shards.iter().map(|&(_, n)| n).collect();
    ns.sort();
    ns.dedup();
    if ns.len() > 1 {
        return Err(Error::Input(format!(
            "the shards split the run different ways (into {} parts); merge shards of one split",
            ns.iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(" and ")
        )));
    }
    Ok(ns
        .first()
        .map(|&n| {
            (1..=n)
                .filter(|k| !shards.contains(&(*k, n)))
                .map(|k| format!("{k}/{n}"))
                .collect()
        })
        .unwrap_or_default())
}
