use std::collections::HashSet;
use std::path::PathBuf;

use std::process::ExitCode;

use serde_json::Value;

use super::bench_cmd::{condition, key, print_table, read_valid, summarise, write_report};
use super::results_file::regular_or_absent;
use phpush::error::Error;
use phpush::planner::PLANNER_NAMES;

/// Combines the JSONL files of `bench --shard` runs (or any bench runs) into
/// one results file and one table. A pair present in several files is taken
/// from the first; half-written lines are skipped.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// JSONL files written by `phpush bench`.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Write the merged lines here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write DIR/report.md and the bar charts.
    #[arg(long, value_name = "DIR")]
    report: Option<PathBuf>,
    /// Print the table as JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> phpush::Result<ExitCode> {
    let mut seen = HashSet::new();
    let mut lines: Vec<Value> = Vec::new();
    let mut duplicates = 0;
    // The first file's fingerprint, and which file set it.
    let mut settings: Option<(Value, PathBuf)> = None;
    for f in &a.inputs {
        if !f.exists() {
            return Err(Error::invalid(f, "No such file or directory"));
        }
        regular_or_absent(f)?;
        let valid = read_valid(f)?;
        if valid.is_empty() {
            return Err(Error::invalid(f, "holds no phpush bench result lines"));
        }
        say!("merge", "{}: {} results", f.display(), valid.len());
        for v in valid {
            let fp = v["run"]["fingerprint"].clone();
            match &settings {
                None => settings = Some((fp, f.clone())),
                Some((first, from)) if *first != fp => {
                    return Err(Error::invalid(
                        f,
                        format!(
                            "was made with other settings than {} (run fingerprints {} and {}; \
                             compare their \"run\" fields); merge only shards of one run",
                            from.display(),
                            fp,
                            first
                        ),
                    ));
                }
                Some(_) => {}
            }
            if key(&v).is_some_and(|k| seen.insert(k)) {
                lines.push(v);
            } else {
                duplicates += 1;
            }
        }
    }
    check_shards(&lines)?;
    // Merged, the lines are one run's: which shard ran a pair no longer matters.
    for l in &mut lines {
        if let Some(o) = l.as_object_mut() {
            o.remove("shard");
        }
    }
    if duplicates > 0 {
        say!(
            "merge",
            "{duplicates} duplicate lines (the same scene, planner and noise) were taken once, from the first file"
        );
    }
    // Sorted by scene, then planner, so merged output does not depend on
    // which shard finished first.
    let rank = |p: &str| {
        PLANNER_NAMES
            .iter()
            .position(|x| *x == p)
            .unwrap_or(usize::MAX)
    };
    lines.sort_by(|x, y| {
        let key = |v: &Value| {
            (
                v["scene"].as_str().unwrap_or("").to_string(),
                rank(v["planner"].as_str().unwrap_or("")),
                condition(v),
            )
        };
        key(x).cmp(&key(y))
    });
    if let Some(out) = &a.out {
        let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
        std::fs::write(out, text).map_err(|e| Error::io(out, e))?;
    }
    let mut planners: Vec<String> = PLANNER_NAMES.iter().map(|s| s.to_string()).collect();
    for l in &lines {
        if let Some(p) = l["planner"]
            .as_str()
            .filter(|p| !planners.iter().any(|x| x == p))
        {
            planners.push(p.to_string());
        }
    }
    let table = summarise(&lines, &planners);
    if let Some(dir) = &a.report {
        write_report(dir, &table, &planners)?;
    }
    if a.json {
        super::print_json(&serde_json::to_value(&table).unwrap_or(Value::Null));
    } else {
        print_table(&table);
    }
    Ok(ExitCode::SUCCESS)
}

/// Shards must split the pairs one way (all K/N with one N); the missing
/// ones are named.
fn check_shards(lines: &[Value]) -> phpush::Result<()> {
    let shards: HashSet<(usize, usize)> = lines
        .iter()
        .filter_map(|l| {
            let (k, n) = l["shard"].as_str()?.split_once('/')?;
            Some((k.parse().ok()?, n.parse().ok()?))
        })
        .collect();
    let ns: HashSet<usize> = shards.iter().map(|&(_, n)| n).collect();
    if ns.len() > 1 {
        let mut ns: Vec<usize> = ns.into_iter().collect();
        ns.sort();
        return Err(Error::Input(format!(
            "the shards split the run different ways (into {} parts); merge shards of one split",
            ns.iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(" and ")
        )));
    }
    if let Some(&n) = ns.iter().next() {
        let missing: Vec<String> = (1..=n)
            .filter(|k| !shards.contains(&(*k, n)))
            .map(|k| format!("{k}/{n}"))
            .collect();
        if !missing.is_empty() {
            say!(
                "merge",
                "missing shards: {} (the table covers the others only)",
                missing.join(", ")
            );
        }
    }
    Ok(())
}
