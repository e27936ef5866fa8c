// Shared helpers for the integration tests (`mod common;`).
#![allow(dead_code)]

use std::sync::{Mutex, OnceLock};

use phpush::scene::{Arm, Scene, Shelf, load_scene, scene_files};
use phpush::sim::{BackendInfo, Job, Outcome, RapierSim, Simulator};

/// The 121 scenes of the suite the paper's comparisons run on (`fig1`,
/// `papallas`, `simple`, `random`); the dense tier is its own.
pub fn suite() -> Vec<Scene> {
    let folders: Vec<std::path::PathBuf> = ["fig1", "papallas", "simple", "random"]
        .iter()
        .map(|f| std::path::Path::new("scenes").join(f))
        .collect();
    scene_files(&folders)
        .unwrap()
        .iter()
        .map(|f| load_scene(f).unwrap())
        .collect()
}

/// The suite, loaded once for the whole test binary.
pub fn shared_suite() -> &'static [Scene] {
    static SUITE: OnceLock<Vec<Scene>> = OnceLock::new();
    SUITE.get_or_init(suite)
}

/// The suite's root candidate pushes (every primitive of both sets at every
/// radius), generated once: several tests compare backends on them.
pub fn suite_candidates() -> &'static [phpush::planner::Candidate<'static>] {
    static CANDIDATES: OnceLock<Vec<phpush::planner::Candidate<'static>>> = OnceLock::new();
    CANDIDATES.get_or_init(|| phpush::planner::root_candidates(shared_suite()))
}

/// The simulator jobs of [`suite_candidates`].
pub fn suite_jobs() -> Vec<Job<'static>> {
    suite_candidates().iter().map(|c| c.job()).collect()
}

/// The exact CPU copy of the kernel's model on [`suite_jobs`], run once.
pub fn suite_exact() -> &'static [Outcome] {
    static EXACT: OnceLock<Vec<Outcome>> = OnceLock::new();
    EXACT.get_or_init(|| {
        phpush::sim::QuasiStaticSim::default()
            .run(&suite_jobs())
            .unwrap()
    })
}

/// rapier2d on [`suite_jobs`], run once.
pub fn suite_rapier() -> &'static [Outcome] {
    static RAPIER: OnceLock<Vec<Outcome>> = OnceLock::new();
    RAPIER.get_or_init(|| RapierSim::default().run(&suite_jobs()).unwrap())
}

/// `planner`'s plans of the suite scenes at `indices` (positions in
/// [`shared_suite`]), planned on rapier2d with the default settings. Each
/// plan is made once for the whole binary, when a test first asks for it,
/// and the missing ones of a call are planned in parallel; the jam, robust
/// and clearance checks share them, each on the scenes it needs. No caller
/// ever waits on another's planning (a slot is only ever `set`), so asking
/// from inside a parallel loop cannot deadlock a rayon worker on its own
/// work: two callers that race plan the same scene twice, and the plans
/// are the same.
pub fn suite_plans(planner: &str, indices: &[usize]) -> Vec<&'static phpush::planner::Plan> {
    use phpush::planner::{PLANNERS, PlanSettings, planner_by_name};
    use rayon::prelude::*;
    type Slots = Vec<OnceLock<phpush::planner::Plan>>;
    static PLANS: OnceLock<Vec<Slots>> = OnceLock::new();
    let slot = PLANNERS
        .iter()
        .position(|p| p.name == planner)
        .expect("a planner name");
    let slots = &PLANS.get_or_init(|| {
        PLANNERS
            .iter()
            .map(|_| shared_suite().iter().map(|_| OnceLock::new()).collect())
            .collect()
    })[slot];
    let p = planner_by_name(planner).unwrap();
    indices
        .par_iter()
        .filter(|&&k| slots[k].get().is_none())
        .for_each(|&k| {
            let plan = p
                .plan(
                    &shared_suite()[k],
                    &RapierSim::default(),
                    &PlanSettings::default(),
                )
                .unwrap();
            let _ = slots[k].set(plan);
        });
    indices.iter().map(|&k| slots[k].get().unwrap()).collect()
}

/// `planner`'s plan of the suite scene called `name` (see [`suite_plans`]).
pub fn suite_plan(planner: &str, name: &str) -> &'static phpush::planner::Plan {
    let k = shared_suite()
        .iter()
        .position(|s| s.name == name)
        .expect("a suite scene");
    suite_plans(planner, &[k])[0]
}

/// A 0.6 m × 0.6 m shelf with r = 0.03 and the default arm, so w = 0.07.
pub fn scene(target: [f64; 2], obstacles: &[[f64; 2]]) -> Scene {
    Scene {
        name: "test".into(),
        source: String::new(),
        units: "m".into(),
        shelf: Shelf {
            depth: 0.6,
            width: 0.6,
        },
        object_radius: 0.03,
        object_height: 0.1,
        target,
        obstacles: obstacles.to_vec(),
        arm: Arm::default(),
        seed: None,
        generator: None,
        removed: Vec::new(),
    }
}

/// The distinct (scene, planner) pairs of bench JSONL lines.
pub fn distinct_pairs(lines: &[serde_json::Value]) -> usize {
    let mut keys: Vec<(&str, &str)> = lines
        .iter()
        .map(|l| {
            (
                l["scene"].as_str().unwrap_or(""),
                l["planner"].as_str().unwrap_or(""),
            )
        })
        .collect();
    keys.sort();
    keys.dedup();
    keys.len()
}

/// A simulator (rapier unless named), recording the size of every batch it
/// is given; like the GPU backend, it takes a whole layer in one call.
#[derive(Default)]
pub struct Counting<S = RapierSim> {
    pub inner: S,
    pub batches: Mutex<Vec<usize>>,
}

impl<S: Simulator> Simulator for Counting<S> {
    fn info(&self) -> BackendInfo {
        self.inner.info()
    }
    fn run(&self, jobs: &[Job]) -> phpush::Result<Vec<Outcome>> {
        self.batches.lock().unwrap().push(jobs.len());
        self.inner.run(jobs)
    }
    fn run_within(
        &self,
        jobs: &[Job],
        deadline: std::time::Instant,
    ) -> phpush::Result<Vec<Option<Outcome>>> {
        if std::time::Instant::now() >= deadline {
            return Ok(vec![None; jobs.len()]);
        }
        Ok(self.run(jobs)?.into_iter().map(Some).collect())
    }
}

/// Runs the `phpush` binary with `args`.
pub fn phpush(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_phpush"))
        .args(args)
        .output()
        .expect("binary runs")
}

/// `phpush solve scenes/fig1/fig1.json --planner rphis --backend cpu --json`
/// with `extra` flags; its document, once the run succeeded.
pub fn solve_fig1_rphis(extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "solve",
        "scenes/fig1/fig1.json",
        "--planner",
        "rphis",
        "--backend",
        "cpu",
        "--json",
    ];
    args.extend_from_slice(extra);
    let o = phpush(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("a solve document")
}

/// Solves fig1 with `phia+` on rapier2d through the binary and writes its
/// `solve --json` document to `path`; the document's bytes.
pub fn write_fig1_plan(path: &std::path::Path) -> Vec<u8> {
    let o = phpush(&[
        "solve",
        "scenes/fig1/fig1.json",
        "--planner",
        "phia+",
        "--backend",
        "cpu",
        "--json",
    ]);
    std::fs::write(path, &o.stdout).unwrap();
    o.stdout
}
