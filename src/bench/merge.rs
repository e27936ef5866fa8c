//! Merging results files: the shards of one run (or any runs of one set of
//! settings) into one set of lines.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::planner::planner_names;
use crate::report::SolveReport;

use super::keys::{condition, key};
use super::store::{read_valid, regular_or_absent};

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
/// than the first is refused, naming it.
pub fn merge(inputs: &[PathBuf]) -> Result<Merged> {
    let mut seen = HashSet::new();
    let mut m = Merged::default();
    // The first file's fingerprint, and which file set it.
    let mut settings: Option<(String, &Path)> = None;
    for f in inputs {
        if !f.exists() {
            return Err(Error::invalid(f, "No such file or directory"));
        }
        regular_or_absent(f)?;
        let valid = read_valid(f)?.lines;
        if valid.is_empty() {
            return Err(Error::invalid(f, "holds no phpush bench result lines"));
        }
        crate::log::note("merge", format!("{}: {} results", f.display(), valid.len()));
        for v in valid {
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
            if seen.insert(key(&v)) {
                m.lines.push(v);
            } else {
                m.duplicates += 1;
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
