//! Whether the 3D evaluator's verdicts have converged in its step: every
//! plan of a results file replayed nominally at each `eval_dt`, verdicts and
//! stall sets compared across the steps, folder by folder.
//! `cargo bench --bench eval3d_convergence -- RESULTS.jsonl [DT ...]`
//! (steps in seconds; by default 1/60, 1/240 and 1/500 s).
use std::collections::BTreeMap;
use std::path::PathBuf;

use phpush::execute::{ExecuteParams, execute};
use phpush::sim::{PhysicsParams, Rapier3dSim};
use rayon::prelude::*;

#[path = "support/plans.rs"]
#[allow(dead_code)]
mod plans;

/// One plan at one step: its verdict and which pushes stalled.
struct Replay {
    success: bool,
    stalls: Vec<bool>,
}

#[derive(Default)]
struct Tally {
    plans: usize,
    successes: Vec<usize>,
    verdicts_agree: usize,
    pushes: usize,
    stalls_agree: usize,
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let results = PathBuf::from(args.first().map_or("results.jsonl", String::as_str));
    let mut dts: Vec<f64> = args[1.min(args.len())..]
        .iter()
        .map(|a| a.parse().expect("a step in seconds"))
        .collect();
    if dts.is_empty() {
        dts = vec![1.0 / 60.0, 1.0 / 240.0, 1.0 / 500.0];
    }
    let runs = plans::read_runs(&results);
    let replays: Vec<Vec<Replay>> = runs
        .par_iter()
        .map(|run| {
            dts.iter()
                .map(|&dt| {
                    let sim = Rapier3dSim::new(PhysicsParams {
                        eval_dt: dt,
                        ..PhysicsParams::default()
                    });
                    let e = execute(&run.scene, &run.actions, &sim, &ExecuteParams::default());
                    Replay {
                        success: e.success,
                        stalls: e.outcomes.iter().map(|o| o.stalled).collect(),
                    }
                })
                .collect()
        })
        .collect();
    let mut folders: BTreeMap<String, Tally> = BTreeMap::new();
    for (run, r) in runs.iter().zip(&replays) {
        for key in [run.folder.clone(), "all".to_string()] {
            let t = folders.entry(key).or_default();
            t.successes.resize(dts.len(), 0);
            t.plans += 1;
            for (i, x) in r.iter().enumerate() {
                t.successes[i] += usize::from(x.success);
            }
            t.verdicts_agree += usize::from(r.iter().all(|x| x.success == r[0].success));
            // The pushes every step executed (a failed push ends a replay).
            let common = r.iter().map(|x| x.stalls.len()).min().unwrap_or(0);
            t.pushes += common;
            t.stalls_agree += (0..common)
                .filter(|&k| r.iter().all(|x| x.stalls[k] == r[0].stalls[k]))
                .count();
        }
    }
    let steps: Vec<String> = dts
        .iter()
        .map(|dt| format!("1/{:.0} s", 1.0 / dt))
        .collect();
    println!(
        "{} plans of {}, replayed nominally at {}",
        runs.len(),
        results.display(),
        steps.join(", ")
    );
    println!(
        "| folder | plans | successes at {} | verdicts agree | pushes | stalls agree |",
        steps.join(" / ")
    );
    println!("|---|---:|---:|---:|---:|---:|");
    for (folder, t) in &folders {
        let succ: Vec<String> = t.successes.iter().map(usize::to_string).collect();
        println!(
            "| {folder} | {} | {} | {:.1}% | {} | {:.1}% |",
            t.plans,
            succ.join(" / "),
            100.0 * t.verdicts_agree as f64 / t.plans.max(1) as f64,
            t.pushes,
            100.0 * t.stalls_agree as f64 / t.pushes.max(1) as f64
        );
    }
}
