//! Faults, limits, determinism, interrupted runs and shards, on the real binary
//! where the behaviour is the binary's.
// The tests that drive the binary need the `cli` feature; without it their
// helpers and imports are unused.
#![cfg_attr(not(feature = "cli"), allow(unused))]
use crate::common;
use rand::{Rng, SeedableRng};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::thread::sleep;
use std::time::{Duration, Instant};

use glam::DVec2;
use phpush::planner::{Budget, PlanSettings, Rejection, Status, planner_by_name};
use phpush::rules::Failure;
use phpush::scene::{Config, load_scene};
use phpush::sim::PhysicsDraw;
use phpush::sim::{BackendInfo, Job, Outcome, RapierSim, Simulator};
use serde_json::Value;

#[cfg(feature = "cli")]
fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_phpush"))
}

#[cfg(feature = "cli")]
fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("binary runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("robustness");
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

/// The JSONL lines by (scene, planner), with the wall-clock fields removed.
#[cfg(feature = "cli")]
fn results(path: &Path) -> BTreeMap<(String, String), Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: Value = serde_json::from_str(l).expect("every line is valid JSON");
            let key = (
                v["scene"].as_str().unwrap().to_string(),
                v["planner"].as_str().unwrap().to_string(),
            );
            let o = v.as_object_mut().unwrap();
            o.remove("planning_time_s");
            o.remove("backend");
            (key, v)
        })
        .collect()
}

/// Moves one obstacle by a millimetre per push, slowly, forever: a search
/// that can only end on its budget.
struct Treadmill;

impl Simulator for Treadmill {
    fn info(&self) -> BackendInfo {
        RapierSim::default().info()
    }
    fn run(&self, jobs: &[Job]) -> phpush::Result<Vec<Outcome>> {
        sleep(Duration::from_millis(4) * jobs.len() as u32);
        Ok(jobs
            .iter()
            .map(|j| {
                let mut end = j.start.clone();
                end.obstacles[0] += DVec2::new(0.0, 0.001);
                Outcome::from_states(j, end, 1)
            })
            .collect())
    }
}

/// Clears one blocker per push, slowly: progress a search keeps (PHIS+ drops
/// pushes that leave no fewer blockers, so the treadmill would end it at once),
/// but too slow to reach the goal within the time limit.
struct Creeper;

impl Simulator for Creeper {
    fn info(&self) -> BackendInfo {
        RapierSim::default().info()
    }
    fn run(&self, jobs: &[Job]) -> phpush::Result<Vec<Outcome>> {
        sleep(Duration::from_millis(10) * jobs.len() as u32);
        Ok(jobs
            .iter()
            .map(|j| {
                let region = phpush::region::path_region(j.scene, j.start);
                let mut end = j.start.clone();
                if let Some(&i) = region.obstacles.first() {
                    end.obstacles[i].y = region.band.max.y + 0.05;
                }
                Outcome::from_states(j, end, 1)
            })
            .collect())
    }
}

/// Explodes: every state it returns is NaN.
struct Exploding;

impl Simulator for Exploding {
    fn info(&self) -> BackendInfo {
        RapierSim::default().info()
    }
    fn run(&self, jobs: &[Job]) -> phpush::Result<Vec<Outcome>> {
        Ok(jobs
            .iter()
            .map(|j| {
                let end = Config::new(DVec2::NAN, vec![DVec2::NAN; j.start.obstacles.len()]);
                Outcome::from_states(j, end, 1)
            })
            .collect())
    }
}

#[test]
fn time_limits_hold_within_ten_percent_and_report_budget() {
    let scene = load_scene("scenes/fig1/fig1.json".as_ref()).unwrap();
    let limit = Duration::from_millis(400);
    let settings = PlanSettings {
        budget: Budget {
            time: limit,
            max_nodes: usize::MAX,
            max_depth: usize::MAX,
        },
        ..PlanSettings::default()
    };
    // GRTC gives up on a blocker that stays in Π(X), so it ends infeasible here;
    // its time limit is tested with a zero budget in tests/planners.rs.
    for name in ["phia", "phia+", "phis", "phis+", "ooa", "random"] {
        let sim: &dyn Simulator = if name == "phis+" {
            &Creeper
        } else {
            &Treadmill
        };
        let t = Instant::now();
        let plan = planner_by_name(name)
            .unwrap()
            .plan(&scene, sim, &settings)
            .unwrap();
        let took = t.elapsed();
        assert_eq!(plan.status, Status::Budget, "{name}");
        assert!(
            took <= limit.mul_f64(1.1),
            "{name} took {took:?} for a {limit:?} limit"
        );
        assert!(
            plan.planning_time >= limit.mul_f64(0.9),
            "{name} stopped early"
        );
    }
}

#[test]
fn the_time_limit_holds_inside_long_rollouts() {
    // 2,000 cylinders on a 7.5 m shelf: one push across it takes rapier2d
    // longer than the whole limit, so the limit must cut rollouts short.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    let mut obstacles: Vec<[f64; 2]> = Vec::new();
    while obstacles.len() < 2000 {
        let p = [rng.random_range(0.1..7.4), rng.random_range(0.1..7.4)];
        let clear = |q: &[f64; 2]| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) > 0.0049;
        if clear(&[7.45, 3.5]) && obstacles.iter().all(clear) {
            obstacles.push(p);
        }
    }
    let scene: phpush::scene::Scene = serde_json::from_value(serde_json::json!({
        "units": "m", "shelf": {"depth": 7.5, "width": 7.5}, "object_radius": 0.03,
        "target": [7.45, 3.5], "obstacles": obstacles,
    }))
    .unwrap();
    let limit = Duration::from_millis(1000);
    let settings = PlanSettings {
        budget: Budget {
            time: limit,
            ..Budget::default()
        },
        ..PlanSettings::default()
    };
    let mut sims: Vec<(&str, Box<dyn Simulator>)> =
        vec![("rapier2d", Box::new(RapierSim::default()))];
    // On the GPU backend these jobs are too big for the device and run on
    // the kernel's CPU copy, which must keep the limit too.
    #[cfg(feature = "gpu")]
    if std::env::var("PHPUSH_REQUIRE_GPU").as_deref() == Ok("1")
        || !phpush::sim::gpu::list_adapters().is_empty()
    {
        let choice = phpush::backend::BackendChoice::Gpu;
        sims.push((
            "gpu",
            phpush::backend::select(choice, Default::default())
                .unwrap()
                .sim,
        ));
    }
    // phis+ on each: phia+'s limit on a large scene is checked through the
    // command line in tests/reliability.rs.
    for ((backend, sim), planner) in sims.iter().map(|s| (s, "phis+")) {
        let name = format!("{planner} on {backend}");
        let t = Instant::now();
        let plan = planner_by_name(planner)
            .unwrap()
            .plan(&scene, sim.as_ref(), &settings)
            .unwrap();
        let took = t.elapsed();
        assert!(
            took <= limit.mul_f64(1.1),
            "{name}: took {took:?} for a {limit:?} limit"
        );
        assert_ne!(
            plan.status,
            Status::Infeasible,
            "{name}: a cut search is not infeasible"
        );
    }
}

#[test]
fn exploding_states_fail_the_push_and_never_reach_the_planner() {
    let scene = load_scene("scenes/fig1/fig1.json".as_ref()).unwrap();
    let start = scene.config();
    let job = Job {
        scene: &scene,
        start: &start,
        path: &[DVec2::new(-0.05, 0.3)],
        heading: DVec2::X,
        physics: PhysicsDraw::NOMINAL,
        grasp: None,
    };
    let out = Exploding.run(std::slice::from_ref(&job)).unwrap().remove(0);
    assert!(out.non_finite && out.broke_rule());
    assert!(out.end.target.is_finite() && out.end.obstacles.iter().all(|p| p.is_finite()));
    for name in ["phia", "phis", "phis+", "ooa", "grtc"] {
        let plan = planner_by_name(name)
            .unwrap()
            .plan(&scene, &Exploding, &PlanSettings::default())
            .unwrap();
        assert_eq!(plan.status, Status::Infeasible, "{name}");
        assert!(
            plan.rejected
                .contains_key(&Rejection::Broke(Failure::NonFinite)),
            "{name}: {:?}",
            plan.rejected
        );
    }
}

#[cfg(feature = "cli")]
#[test]
fn solve_and_bench_repeat_exactly_across_runs_and_thread_counts() {
    let args = |out: &str, jobs: &str| -> Vec<String> {
        [
            "bench",
            "scenes/papallas",
            "scenes/fig1",
            "--planners",
            "phia,phis,phis+,grtc,random",
            "--backend",
            "cpu",
            "--seed",
            "3",
            "--out",
            out,
            "--jobs",
            jobs,
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let (a, b, c) = (tmp("det_a.jsonl"), tmp("det_b.jsonl"), tmp("det_c.jsonl"));
    for (p, jobs) in [(&a, "1"), (&b, "2"), (&c, "2")] {
        let out = bin()
            .args(args(p.to_str().unwrap(), jobs))
            .output()
            .unwrap();
        assert!(out.status.success());
    }
    let (ra, rb, rc) = (results(&a), results(&b), results(&c));
    assert_eq!(ra.len(), 55);
    assert_eq!(ra, rb, "1 thread vs 2 threads");
    assert_eq!(rb, rc, "two runs on 2 threads");
    let solve = |threads: &str| {
        let out = bin()
            .args([
                "solve",
                "scenes/random/random-004.json",
                "--planner",
                "phis+",
                "--backend",
                "cpu",
                "--json",
            ])
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        let mut v: Value = serde_json::from_slice(&out.stdout).unwrap();
        v.as_object_mut().unwrap().remove("planning_time_s");
        v.as_object_mut().unwrap().remove("backend");
        v
    };
    assert_eq!(solve("1"), solve("2"));
}

#[cfg(feature = "cli")]
#[test]
fn a_killed_bench_resumes_to_exactly_one_line_per_pair() {
    let out = tmp("killed.jsonl");
    let o = out.to_str().unwrap();
    // 200 pairs of the quick planners: enough for a kill a third of the way
    // in (about 0.6 s), and quick to run twice.
    let args = [
        "bench",
        "scenes/random",
        "--planners",
        "phia,ooa",
        "--backend",
        "cpu",
        "--out",
        o,
        "--jobs",
        "2",
    ];
    let mut child = bin()
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill (SIGKILL) once some, but not all, pairs are written.
    let start = Instant::now();
    loop {
        sleep(Duration::from_millis(50));
        let n = std::fs::read_to_string(&out).map_or(0, |t| t.lines().count());
        if n >= 70 || start.elapsed() > Duration::from_secs(60) {
            break;
        }
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = std::fs::read_to_string(&out).unwrap();
    let written = before.lines().count();
    assert!(written > 0 && written < 200, "killed after {written} lines");
    // And a half-written line, as a kill inside a write leaves.
    let mut text = before.clone();
    text.push_str(&before.lines().next().unwrap()[..60]);
    std::fs::write(&out, text).unwrap();
    let mut resume = args.to_vec();
    resume.push("--resume");
    let again = run(&resume);
    assert!(again.status.success());
    let lines: Vec<Value> = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).expect("only valid lines remain"))
        .collect();
    assert_eq!(lines.len(), 200);
    assert_eq!(
        common::distinct_pairs(&lines),
        200,
        "duplicate pairs after resume"
    );
    // The resumed file is the fresh run's, line for line, timings aside.
    let fresh = tmp("unkilled.jsonl");
    let mut whole = args.to_vec();
    whole[7] = fresh.to_str().unwrap();
    assert!(run(&whole).status.success());
    let untimed = |p: &Path| -> Vec<String> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .map(|l| {
                let mut v: Value = serde_json::from_str(l).unwrap();
                v.as_object_mut().unwrap().remove("planning_time_s");
                v.to_string()
            })
            .collect()
    };
    assert!(
        untimed(&out) == untimed(&fresh),
        "the resumed file differs from a fresh run"
    );
}

#[cfg(feature = "cli")]
#[test]
fn merged_shards_equal_an_unsharded_run() {
    let common = [
        "bench",
        "scenes/simple",
        "scenes/fig1",
        "scenes/papallas",
        "--planners",
        "phia,ooa,grtc,random",
        "--backend",
        "cpu",
    ];
    let whole = tmp("whole.jsonl");
    let mut args = common.to_vec();
    args.extend(["--out", whole.to_str().unwrap()]);
    assert!(run(&args).status.success());
    let mut shards = Vec::new();
    for k in 1..=3 {
        let p = tmp(&format!("shard{k}.jsonl"));
        let shard = format!("{k}/3");
        let mut args = common.to_vec();
        args.extend(["--out", p.to_str().unwrap(), "--shard", &shard]);
        assert!(run(&args).status.success());
        let n = std::fs::read_to_string(&p).unwrap().lines().count();
        assert!((28..=29).contains(&n), "shard {k} has {n} of 84 pairs");
        shards.push(p);
    }
    let merged = tmp("merged.jsonl");
    let mut args: Vec<&str> = vec!["merge"];
    args.extend(shards.iter().map(|p| p.to_str().unwrap()));
    args.extend(["--out", merged.to_str().unwrap(), "--json"]);
    let m = run(&args);
    assert!(m.status.success(), "{}", String::from_utf8_lossy(&m.stderr));
    assert_eq!(results(&merged), results(&whole));
    let table: Value = serde_json::from_slice(&m.stdout).unwrap();
    assert_eq!(table.as_array().unwrap().len(), 3 * 4);
    let bad = run(&["bench", "scenes/fig1", "--shard", "4/3"]);
    assert_eq!(bad.status.code(), Some(2));
}
