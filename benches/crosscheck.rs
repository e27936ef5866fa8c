//! The 3D evaluator against an engine that is not rapier: every plan of a
//! results file judged twice by phpush's own rules, once on the 3D
//! evaluator of this build and once on the end states another engine gave
//! for the same pushes (`benches/crosscheck.sh` makes them in MuJoCo).
//! Prints, folder by folder, how often the verdicts agree and how far the
//! engines' cylinders end apart.
//! `cargo bench --bench crosscheck -- RESULTS.jsonl ENGINE.jsonl [NAME]`
//! With `XC_VERDICTS=FILE` it also writes one line a plan (scene, planner,
//! our verdict, the other engine's) so two engine runs can be compared plan
//! by plan.
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use glam::DVec2;
use phpush::execute::{ExecuteParams, Execution, execute};
use phpush::scene::Config;
use phpush::sim::{Evaluator, Job, Outcome, PhysicsParams, Rapier3dSim};
use rayon::prelude::*;
use serde::Deserialize;

#[path = "support/plans.rs"]
mod plans;

/// What the other engine says one push did.
#[derive(Deserialize)]
struct EnginePush {
    end: EngineState,
    stalled: bool,
    toppled: bool,
    fell: bool,
}

#[derive(Deserialize)]
struct EngineState {
    target: [f64; 2],
    obstacles: Vec<[f64; 2]>,
}

#[derive(Deserialize)]
struct EngineRun {
    scene: String,
    planner: String,
    pushes: Vec<EnginePush>,
}

/// The other engine as an evaluator: the k-th push replayed is its k-th
/// push, so `execute` judges it by exactly the rules it judges ours by.
struct Recorded<'a> {
    pushes: &'a [EnginePush],
    next: AtomicUsize,
}

impl Evaluator for Recorded<'_> {
    fn kind(&self) -> phpush::sim::EvaluatorChoice {
        phpush::sim::EvaluatorChoice::ThreeD
    }

    fn replay(&self, job: &Job) -> Outcome {
        let k = self.next.fetch_add(1, Ordering::Relaxed);
        let Some(p) = self.pushes.get(k) else {
            return Outcome::from_states(job, job.start.clone(), 0);
        };
        let end = Config {
            target: DVec2::from(p.end.target),
            obstacles: p.end.obstacles.iter().map(|&q| DVec2::from(q)).collect(),
        };
        let mut out = Outcome::from_states(job, end, 0);
        out.stalled = p.stalled;
        out.toppled = p.toppled;
        out.fell = p.fell;
        out
    }
}

/// The largest distance between a cylinder's places after any push both
/// replays executed (m).
fn deviation(a: &Execution, b: &Execution) -> f64 {
    a.states
        .iter()
        .zip(&b.states)
        .flat_map(|(x, y)| {
            std::iter::once(x.target.distance(y.target)).chain(
                x.obstacles
                    .iter()
                    .zip(&y.obstacles)
                    .map(|(p, q)| p.distance(*q)),
            )
        })
        .fold(0.0, f64::max)
}

/// The 3D evaluator's constants, with `XC_EVAL_DT` and `XC_FORCE_WINDOW`
/// (seconds) overriding the defaults: the bench is how a change to the
/// reference is judged against the other engine.
fn physics() -> PhysicsParams {
    let var = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    let mut p = PhysicsParams::default();
    if let Some(v) = var("XC_EVAL_DT") {
        p.eval_dt = v;
    }
    if let Some(v) = var("XC_FORCE_WINDOW") {
        p.force_window = v;
    }
    p
}

/// One tab-separated line a plan: scene, planner, ours, theirs (1 or 0).
fn write_verdicts(path: &str, runs: &[plans::SavedRun], judged: &[(Execution, Execution)]) {
    let text: String = runs
        .iter()
        .zip(judged)
        .map(|(run, (ours, other))| {
            format!(
                "{}\t{}\t{}\t{}\n",
                run.scene_file,
                run.planner,
                u8::from(ours.success),
                u8::from(other.success)
            )
        })
        .collect();
    if let Err(e) = std::fs::write(path, text) {
        eprintln!("{path}: {e}");
        std::process::exit(2);
    }
}

#[derive(Default)]
struct Tally {
    plans: usize,
    ours: usize,
    theirs: usize,
    agree: usize,
    ours_only: usize,
    theirs_only: usize,
    deviations: Vec<f64>,
    /// Why the other engine failed the plans only ours passed, and why
    /// ours failed those only it passed.
    reasons: BTreeMap<String, usize>,
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    if args.len() < 2 {
        eprintln!("usage: cargo bench --bench crosscheck -- RESULTS.jsonl ENGINE.jsonl [NAME]");
        std::process::exit(2);
    }
    let (results, engine) = (PathBuf::from(&args[0]), PathBuf::from(&args[1]));
    let name = args.get(2).map_or("the other engine", String::as_str);
    let runs = plans::read_runs(&results);
    let text = std::fs::read_to_string(&engine).unwrap_or_else(|e| {
        eprintln!("{}: {e}", engine.display());
        std::process::exit(2)
    });
    let theirs: Vec<EngineRun> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| serde_json::from_str(l).expect("a line of the engine's output"))
        .collect();
    assert_eq!(runs.len(), theirs.len(), "one engine line per result line");
    let sim = Rapier3dSim::new(physics());
    let judged: Vec<(Execution, Execution)> = runs
        .par_iter()
        .zip(&theirs)
        .map(|(run, other)| {
            assert!(other.scene == run.scene_file && other.planner == run.planner);
            let p = ExecuteParams::default();
            let ours = execute(&run.scene, &run.actions, &sim, &p);
            let recorded = Recorded {
                pushes: &other.pushes,
                next: AtomicUsize::new(0),
            };
            (ours, execute(&run.scene, &run.actions, &recorded, &p))
        })
        .collect();
    if let Ok(path) = std::env::var("XC_VERDICTS") {
        write_verdicts(&path, &runs, &judged);
    }
    let mut folders: BTreeMap<String, Tally> = BTreeMap::new();
    for (run, (ours, other)) in runs.iter().zip(&judged) {
        for key in [run.folder.clone(), "all".to_string()] {
            let t = folders.entry(key).or_default();
            t.plans += 1;
            t.ours += usize::from(ours.success);
            t.theirs += usize::from(other.success);
            t.agree += usize::from(ours.success == other.success);
            t.ours_only += usize::from(ours.success && !other.success);
            t.theirs_only += usize::from(!ours.success && other.success);
            t.deviations.push(deviation(ours, other));
            let why = match (ours.success, other.success) {
                (true, false) => other.failure.map(|f| format!("{name}: {f}")),
                (false, true) => ours.failure.map(|f| format!("ours: {f}")),
                _ => None,
            };
            if let Some(why) = why {
                *t.reasons.entry(why).or_default() += 1;
            }
        }
    }
    println!(
        "{} plans of {}: the 3D evaluator against {name} ({})",
        runs.len(),
        results.display(),
        engine.display()
    );
    println!(
        "| folder | plans | 3D evaluator | {name} | verdicts agree | only ours | only {name} | largest cylinder gap, median / p90 (mm) |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    for (folder, t) in &mut folders {
        let med = plans::quantile(&mut t.deviations, 0.5);
        let p90 = plans::quantile(&mut t.deviations, 0.9);
        println!(
            "| {folder} | {} | {} | {} | {:.1}% | {} | {} | {:.1} / {:.1} |",
            t.plans,
            t.ours,
            t.theirs,
            100.0 * t.agree as f64 / t.plans.max(1) as f64,
            t.ours_only,
            t.theirs_only,
            1000.0 * med,
            1000.0 * p90
        );
    }
    if let Some(all) = folders.get("all") {
        println!("Where the verdicts part, the failing side's reason:");
        for (why, n) in &all.reasons {
            println!("- {why}: {n}");
        }
    }
}
