//! `--verify`: a plan is checked in the 3D evaluator before it is returned
//! (by default `phis+`'s and `phia+`'s, with `3d` every planner's), and
//! where it fails the search goes on to its next goal or the planner plans
//! again with a wider clearance.
// The tests that drive the binary need the `cli` feature; without it their
// helper is unused.
#![cfg_attr(not(feature = "cli"), allow(unused))]
use crate::common;

use std::sync::Mutex;

use phpush::planner::verify::{VerifyParams, verified};
use phpush::planner::{Plan, PlanSettings, Planner, planner_by_name, planner_spec};
use phpush::scene::{Scene, load_scene};
use phpush::sim::{Rapier3dSim, RapierSim, Simulator};

/// phis+ once its clearance is past `wide`; below it, a plan of no push,
/// which fails in 3D (fig1's target is blocked). Records every clearance
/// it was asked for.
struct Picky {
    wide: f64,
    asked: Mutex<Vec<f64>>,
    /// The node budget of every plan asked for.
    nodes: Mutex<Vec<usize>>,
}

/// A [`Picky`] with nothing asked yet.
fn new_picky(wide: f64) -> Picky {
    Picky {
        wide,
        asked: Mutex::new(Vec::new()),
        nodes: Mutex::new(Vec::new()),
    }
}

impl Planner for Picky {
    fn name(&self) -> &'static str {
        "picky"
    }

    fn plan(&self, scene: &Scene, sim: &dyn Simulator, s: &PlanSettings) -> phpush::Result<Plan> {
        self.asked.lock().unwrap().push(s.clearance);
        self.nodes.lock().unwrap().push(s.budget.max_nodes);
        let mut plan = planner_by_name("phis+")?.plan(scene, sim, s)?;
        if s.clearance <= self.wide {
            plan.actions.clear();
        }
        Ok(plan)
    }
}

fn fig1() -> Scene {
    load_scene("scenes/fig1/fig1.json".as_ref()).unwrap()
}

/// The default settings kept to pushes: with picks, a check whose plans
/// all fail tries picking every blocker last (tests/picks.rs), which these
/// tests of the widening leave out.
fn pushes_only() -> PlanSettings {
    PlanSettings {
        picks: false,
        ..PlanSettings::default()
    }
}

/// `first`, `planner`'s plan of `s`, through [`verified`] with
/// [`pushes_only`] on rapier2d and the 3D evaluator.
fn check(planner: &Picky, s: &Scene, first: Plan) -> Plan {
    let (sim, eval) = (RapierSim::default(), Rapier3dSim::default());
    let settings = pushes_only();
    verified(
        planner,
        s,
        &sim,
        &settings,
        first,
        &eval,
        &VerifyParams::default(),
    )
    .unwrap()
}

#[test]
fn a_plan_that_fails_in_3d_is_planned_again_wider_and_the_better_kept() {
    let s = fig1();
    let sim = RapierSim::default();
    let settings = pushes_only();
    let picky = new_picky(0.015);
    let first = picky.plan(&s, &sim, &settings).unwrap();
    let (first_time, first_nodes) = (first.planning_time, first.nodes_expanded);
    let plan = check(&picky, &s, first);
    assert_eq!(
        *picky.asked.lock().unwrap(),
        vec![0.01, 0.02],
        "widened once, then good"
    );
    assert!(!plan.actions.is_empty());
    assert_eq!(plan.probability_3d, Some(1.0));
    let nodes = picky.nodes.lock().unwrap().clone();
    let p = VerifyParams::default();
    let later = ((first_nodes as f64 * p.effort).ceil() as usize).max(p.least_nodes);
    assert_eq!(
        nodes,
        vec![settings.budget.max_nodes, later],
        "a later plan's node budget"
    );
    assert!(plan.planning_time >= first_time, "the time of both plans");
    // A planner that never gets there makes every plan it may and returns
    // the first (the best on a tie), at share 0.
    let hopeless = new_picky(10.0);
    let first = hopeless.plan(&s, &sim, &settings).unwrap();
    let plan = check(&hopeless, &s, first);
    assert_eq!(hopeless.asked.lock().unwrap().len(), p.attempts);
    assert_eq!(plan.probability_3d, Some(0.0));
    assert!(plan.actions.is_empty());
    // A plan its planner did not solve is returned as it is: no plan is
    // made again.
    let stuck = new_picky(10.0);
    let mut first = stuck.plan(&s, &sim, &settings).unwrap();
    first.status = phpush::planner::Status::Budget;
    let plan = check(&stuck, &s, first);
    assert_eq!(stuck.asked.lock().unwrap().len(), 1, "the first plan only");
    assert_eq!(plan.status, phpush::planner::Status::Budget);
}

#[cfg(feature = "cli")]
#[test]
fn by_default_the_plus_and_robust_searches_are_checked_and_the_rest_are_not() {
    let solve = |planner: &str, extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["solve", "scenes/fig1/fig1.json", "--planner", planner];
        args.extend_from_slice(&["--backend", "cpu", "--json"]);
        args.extend_from_slice(extra);
        // Exit 1 is a plan that failed, still written out.
        let o = common::phpush(&args);
        assert!(
            o.status.code().unwrap_or(2) < 2,
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        serde_json::from_slice(&o.stdout).unwrap()
    };
    for (planner, checked) in [
        ("phis+", true),
        ("phia+", true),
        ("rphis", true),
        ("phis", false),
        ("phim", false),
    ] {
        let d = solve(planner, &[]);
        assert_eq!(d["run"]["settings"]["verify"], "auto", "{planner}");
        assert_eq!(d.get("plan_probability_3d").is_some(), checked, "{planner}");
        assert_eq!(
            planner_spec(planner).unwrap().checked,
            checked,
            "{planner}: the table"
        );
    }
    let off = solve("phis+", &["--verify", "none"]);
    assert!(off.get("plan_probability_3d").is_none());
    assert!(off["run"]["settings"].get("verify").is_none());
    let default = solve("phis+", &[]);
    assert!(default["run"]["settings"].get("verify_attempts").is_none());
    let more = solve("phis+", &["--verify-attempts", "3"]);
    assert_eq!(more["run"]["settings"]["verify_attempts"], 3);
    assert_ne!(more["run"]["fingerprint"], default["run"]["fingerprint"]);
    for bad in [&["--verify", "4d"][..], &["--verify-attempts", "0"]] {
        let mut args = vec!["solve", "scenes/fig1/fig1.json"];
        args.extend_from_slice(bad);
        let o = common::phpush(&args);
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("--verify"),
            "{bad:?}"
        );
    }
}

#[cfg(feature = "cli")]
#[test]
fn verify_3d_records_the_share_and_runs_in_the_fingerprint() {
    let noisy = ["--pose-noise", "0.005", "--actuation-noise", "0.005"];
    let run = |extra: &[&str]| common::solve_fig1_rphis(&[&noisy[..], extra].concat());
    let plain = run(&["--verify", "none"]);
    assert!(plain.get("plan_probability_3d").is_none());
    let checked = run(&["--verify", "3d"]);
    let share = checked["plan_probability_3d"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&share));
    assert_eq!(checked["run"]["settings"]["verify"], "3d");
    assert_ne!(plain["run"]["fingerprint"], checked["run"]["fingerprint"]);
}

#[cfg(feature = "cli")]
#[test]
fn the_calibration_is_computed_from_the_result_lines() {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("calibration");
    let _ = std::fs::remove_dir_all(&d);
    let suite = d.join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    for f in ["simple-001.json", "simple-002.json", "simple-003.json"] {
        std::fs::copy(std::path::Path::new("scenes/simple").join(f), suite.join(f)).unwrap();
    }
    let out = d.join("results.jsonl");
    let o = common::phpush(&[
        "bench",
        suite.to_str().unwrap(),
        "--planners",
        "phis+,rphis",
        "--backend",
        "cpu",
        "--verify",
        "3d",
        "--pose-noise",
        "0.005",
        "--actuation-noise",
        "0.005",
        "--trials",
        "3",
        "--out",
        out.to_str().unwrap(),
        "--report",
        d.join("report").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(d.join("report/report.md")).unwrap();
    assert!(
        md.contains("(calibration.svg)") && md.contains("| all | 6 |"),
        "{md}"
    );
    let svg = std::fs::read_to_string(d.join("report/calibration.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("observed in trials"));
    let lines = phpush::bench::read_valid(&out).unwrap().lines;
    assert_eq!(lines.len(), 6);
    let c = phpush::bench::calibration(&lines, 5).expect("predictions and trials");
    // By hand: the mean prediction and the pooled trial successes.
    let predicted: f64 = lines
        .iter()
        .map(|l| l.plan_probability_3d.unwrap())
        .sum::<f64>()
        / 6.0;
    let ok: usize = lines
        .iter()
        .map(|l| l.trials.as_ref().unwrap().successes)
        .sum();
    assert_eq!(c.overall.plans, 6);
    assert!((c.overall.predicted - predicted).abs() < 1e-12);
    assert!((c.overall.observed - ok as f64 / 18.0).abs() < 1e-12);
    assert_eq!(c.bins.iter().map(|b| b.plans).sum::<usize>(), 6);
    for b in &c.bins {
        assert!(b.lo <= b.predicted && b.predicted <= b.hi, "{b:?}");
    }
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("| all | 6 |"), "{table}");
}

/// A search told to pass over its plan goes on to its next goal: another
/// solved plan, and past both, a third unlike either.
#[test]
fn a_search_goes_on_past_the_plans_it_is_told_to_pass_over() {
    let s = fig1();
    let sim = RapierSim::default();
    let settings = PlanSettings::default();
    let phis = planner_by_name("phis+").unwrap();
    let first = phis.plan(&s, &sim, &settings).unwrap();
    let mut past = vec![first.actions];
    for _ in 0..2 {
        let next = phis.plan_past(&s, &sim, &settings, &past).unwrap().unwrap();
        assert_eq!(next.status, phpush::planner::Status::Solved);
        assert!(!past.contains(&next.actions), "{:?}", next.actions);
        past.push(next.actions);
    }
    assert!(
        planner_by_name("phia+")
            .unwrap()
            .plan_past(&s, &sim, &settings, &past)
            .is_none()
    );
}
