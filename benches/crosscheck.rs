//! The 3D evaluator against an engine that is not rapier: every plan of a
//! results file judged twice by phpush's own rules, once on the 3D
//! evaluator of this build and once on the end states another engine gave
//! for the same pushes (`benches/crosscheck.sh` makes them in MuJoCo and
//! PyBullet).
//! Prints, folder by folder, how often the verdicts agree and how far the
//! engines' cylinders end apart.
//! `cargo bench --bench crosscheck -- RESULTS.jsonl ENGINE.jsonl [NAME [ENGINE2.jsonl NAME2 ...]]`
//! With two engines or more it also prints how often each pair agrees, and
//! how often ours agrees with the others where they agree with one another.
//! With `XC_VERDICTS=FILE` it writes one line a plan (scene, planner, our
//! verdict, each engine's) so runs can be compared plan by plan.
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
        let end = Config::new(
            DVec2::from(p.end.target),
            p.end.obstacles.iter().map(|&q| DVec2::from(q)).collect(),
        );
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

/// One tab-separated line a plan: scene, planner, ours, then each other
/// engine's (1 or 0).
fn write_verdicts(path: &str, runs: &[plans::SavedRun], ours: &[Execution], engines: &[Engine]) {
    let text: String = runs
        .iter()
        .enumerate()
        .map(|(i, run)| {
            let mut line = format!(
                "{}\t{}\t{}",
                run.scene_file,
                run.planner,
                u8::from(ours[i].success)
            );
            for e in engines {
                line.push_str(&format!("\t{}", u8::from(e.judged[i].success)));
            }
            line + "\n"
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

/// Another engine's replays of every plan, judged by phpush's rules.
struct Engine {
    name: String,
    judged: Vec<Execution>,
}

/// Reads an engine's output (one line a result line, in order) and judges
/// each of its plans.
fn judge_engine(path: &str, name: &str, runs: &[plans::SavedRun]) -> Engine {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| {
        eprintln!("{path}: {e}");
        std::process::exit(2)
    });
    let theirs: Vec<EngineRun> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| serde_json::from_str(l).expect("a line of the engine's output"))
        .collect();
    assert_eq!(
        runs.len(),
        theirs.len(),
        "{path}: one engine line per result line"
    );
    let judged = runs
        .par_iter()
        .zip(&theirs)
        .map(|(run, other)| {
            assert!(other.scene == run.scene_file && other.planner == run.planner);
            let recorded = Recorded {
                pushes: &other.pushes,
                next: AtomicUsize::new(0),
            };
            execute(
                &run.scene,
                &run.actions,
                &recorded,
                &ExecuteParams::default(),
            )
        })
        .collect();
    Engine {
        name: name.to_string(),
        judged,
    }
}

/// The table of one engine against ours, folder by folder.
fn print_against_ours(
    results: &str,
    path: &str,
    runs: &[plans::SavedRun],
    ours: &[Execution],
    e: &Engine,
) {
    let name = &e.name;
    let mut folders: BTreeMap<String, Tally> = BTreeMap::new();
    for ((run, ours), other) in runs.iter().zip(ours).zip(&e.judged) {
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
        "{} plans of {results}: the 3D evaluator against {name} ({path})",
        runs.len()
    );
    println!(
        "| folder | plans | 3D evaluator | {name} | verdicts agree | only ours | only {name} | largest cylinder gap, median / p90 (mm) |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    for (folder, t) in &mut folders {
        let med = plans::quantile(&mut t.deviations, 0.5);
        let p90 = plans::quantile(&mut t.deviations, 0.9);
        println!(
            "| {folder} | {} | {} | {} | {} | {} | {} | {:.1} / {:.1} |",
            t.plans,
            t.ours,
            t.theirs,
            percent(t.agree, t.plans),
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

fn percent(n: usize, of: usize) -> String {
    format!("{:.1}%", 100.0 * n as f64 / of.max(1) as f64)
}

/// With several engines: how often each pair of the three or more agrees,
/// and, on the plans where all the other engines agree with one another,
/// how often ours does too.
fn print_pairs(runs: &[plans::SavedRun], ours: &[Execution], engines: &[Engine]) {
    let mut verdicts: Vec<(&str, Vec<bool>)> =
        vec![("ours", ours.iter().map(|x| x.success).collect())];
    verdicts.extend(engines.iter().map(|e| {
        (
            e.name.as_str(),
            e.judged.iter().map(|x| x.success).collect(),
        )
    }));
    let pairs: Vec<(usize, usize)> = (0..verdicts.len())
        .flat_map(|a| (a + 1..verdicts.len()).map(move |b| (a, b)))
        .collect();
    let mut folders: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for i in 0..runs.len() {
        let others: Vec<bool> = verdicts[1..].iter().map(|(_, v)| v[i]).collect();
        let consensus = others.iter().all(|&v| v == others[0]);
        for key in [runs[i].folder.clone(), "all".to_string()] {
            let t = folders
                .entry(key)
                .or_insert_with(|| vec![0; pairs.len() + 3]);
            t[0] += 1;
            for (k, &(a, b)) in pairs.iter().enumerate() {
                t[k + 1] += usize::from(verdicts[a].1[i] == verdicts[b].1[i]);
            }
            t[pairs.len() + 1] += usize::from(consensus);
            t[pairs.len() + 2] += usize::from(consensus && verdicts[0].1[i] == others[0]);
        }
    }
    let heads: Vec<String> = pairs
        .iter()
        .map(|&(a, b)| format!("{} – {}", verdicts[a].0, verdicts[b].0))
        .collect();
    println!("Verdicts agree, pair by pair:");
    println!(
        "| folder | plans | {} | the others agree | ours agrees with them there |",
        heads.join(" | ")
    );
    println!("|---|---:|{}---:|---:|", "---:|".repeat(pairs.len()));
    for (folder, t) in &folders {
        let cells: Vec<String> = (1..=pairs.len()).map(|k| percent(t[k], t[0])).collect();
        let (agree, with) = (t[pairs.len() + 1], t[pairs.len() + 2]);
        println!(
            "| {folder} | {} | {} | {agree} | {} |",
            t[0],
            cells.join(" | "),
            percent(with, agree)
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    if args.len() < 2 {
        eprintln!(
            "usage: cargo bench --bench crosscheck -- RESULTS.jsonl ENGINE.jsonl [NAME [ENGINE2.jsonl NAME2 ...]]"
        );
        std::process::exit(2);
    }
    let results = &args[0];
    let runs = plans::read_runs(&PathBuf::from(results));
    let sim = Rapier3dSim::new(physics());
    let ours: Vec<Execution> = runs
        .par_iter()
        .map(|run| execute(&run.scene, &run.actions, &sim, &ExecuteParams::default()))
        .collect();
    let named: Vec<(&str, &str)> = args[1..]
        .chunks(2)
        .map(|c| {
            (
                c[0].as_str(),
                c.get(1).map_or("the other engine", String::as_str),
            )
        })
        .collect();
    let engines: Vec<Engine> = named
        .iter()
        .map(|&(path, name)| judge_engine(path, name, &runs))
        .collect();
    if let Ok(path) = std::env::var("XC_VERDICTS") {
        write_verdicts(&path, &runs, &ours, &engines);
    }
    for (e, &(path, _)) in engines.iter().zip(&named) {
        print_against_ours(results, path, &runs, &ours, e);
    }
    if engines.len() > 1 {
        print_pairs(&runs, &ours, &engines);
    }
}
