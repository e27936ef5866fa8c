//! The robust planners rphia and rphis: beliefs of particles, their batches,
//! and what they reduce to without noise.
// The tests that drive the binary need the `cli` feature; without it their
// helpers and imports are unused.
#![cfg_attr(not(feature = "cli"), allow(unused))]
use crate::common;

use common::Counting;

use std::process::Command;

use phpush::execute::{Loop, TrialSettings, Trials, run_trials};
use phpush::planner::{Plan, PlanSettings, Status, planner_by_name};
use phpush::rules::Failure;
use phpush::scene::{Scene, load_scene};
use phpush::sim::{RapierSim, Simulator};
use phpush::uncertainty::{NoiseSeeds, Uncertainty};

fn plan(name: &str, s: &Scene, sim: &dyn Simulator, settings: &PlanSettings) -> Plan {
    planner_by_name(name)
        .unwrap()
        .plan(s, sim, settings)
        .unwrap()
}

fn same(a: &Plan, b: &Plan) -> bool {
    a.status == b.status
        && a.actions.len() == b.actions.len()
        && a.actions
            .iter()
            .zip(&b.actions)
            .all(|(x, y)| x.waypoints == y.waypoints)
}

#[test]
fn without_noise_one_particle_is_the_plus_search() {
    // σ = 0 with K = 1 (and K = 16, which collapses to one particle: every
    // draw would be the nominal) plans exactly as phis+ and phia+ do.
    use rayon::prelude::*;
    let sim = RapierSim::default();
    // Every ninth scene: among those the jam check plans phis+ on.
    let scenes: Vec<&Scene> = common::shared_suite().iter().step_by(9).collect();
    assert!(scenes.len() >= 13);
    for k in [1, 16] {
        let mut settings = PlanSettings::default();
        settings.robust.particles = k;
        // K = 16 on every other one of them: it takes the same path.
        let some: Vec<&Scene> = scenes
            .iter()
            .step_by(if k == 1 { 1 } else { 2 })
            .copied()
            .collect();
        some.par_iter().for_each(|s| {
            let (r, p) = (
                plan("rphis", s, &sim, &settings),
                common::suite_plan("phis+", &s.name),
            );
            assert!(
                same(&r, p),
                "{}: rphis (K = {k}) differs from phis+",
                s.name
            );
            let (r, p) = (
                plan("rphia", s, &sim, &settings),
                common::suite_plan("phia+", &s.name),
            );
            assert!(
                same(&r, p),
                "{}: rphia (K = {k}) differs from phia+",
                s.name
            );
            assert!(r.probability.is_some() && p.probability.is_none());
        });
    }
}

fn noisy(k: usize) -> PlanSettings {
    let mut settings = PlanSettings {
        uncertainty: Uncertainty::new(0.005, 0.005).unwrap(),
        ..PlanSettings::default()
    };
    settings.robust.particles = k;
    settings
}

fn scene(name: &str) -> Scene {
    load_scene(std::path::Path::new(name)).unwrap()
}

#[test]
fn a_layer_simulates_each_surviving_candidate_on_every_particle() {
    // A scene whose robust plan is one push, so that no shortcut's
    // replays follow the search's batches.
    let s = scene("scenes/random/random-002.json");
    let sim = Counting::<RapierSim>::default();
    let p = plan("rphis", &s, &sim, &noisy(16));
    assert_eq!(p.actions.len(), 1);
    let batches = sim.batches.lock().unwrap().clone();
    // Screens (one job per candidate) alternate with the survivors' other
    // 15 particles each, and the exact world's push while no push has
    // broken a rule there: n survivors make 15n to 16n jobs.
    assert!(batches.len() >= 2, "{batches:?}");
    assert!(
        batches
            .iter()
            .skip(1)
            .step_by(2)
            .all(|&b| b.div_ceil(16) <= b / 15),
        "{batches:?}"
    );
    assert!(batches.iter().any(|&b| b >= 15 * 3), "{batches:?}");
    let prob = p.probability.unwrap();
    assert!((0.0..=1.0).contains(&prob));
    if p.status == Status::Solved {
        assert!(prob >= 0.9, "solved below the confidence: {prob}");
    }
}

/// `name`'s plan of `s`, told of the 5 mm noise or not, and its 20 trials
/// under that noise.
fn under_noise(name: &str, s: &Scene, file: &str, told: bool) -> (Trials, Plan) {
    let sim = RapierSim::default();
    let settings = noisy(16);
    let planned = if told {
        settings
    } else {
        PlanSettings::default()
    };
    let p = plan(name, s, &sim, &planned);
    let t = TrialSettings {
        trials: 20,
        noise: settings.uncertainty,
        ..TrialSettings::default()
    };
    let seeds = NoiseSeeds::new(0, file, name);
    (
        run_trials(s, &p.actions, &sim, &seeds, &t, Loop::Open).unwrap(),
        p,
    )
}

/// The least clearance between the arm and a wall at the in-shelf
/// waypoints of `p` (m).
fn wall_clearance(s: &Scene, p: &Plan) -> f64 {
    p.actions
        .iter()
        .map(|a| phpush::walls::path_clearance(s, &a.waypoints, a.heading))
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn rphis_plans_off_the_walls_where_phis_plus_touches_them() {
    // random-007's phis+ plan sweeps 1 mm off the S wall: 5 mm of actuation
    // noise makes the arm touch it in most trials. rphis sees that on its
    // particles and keeps the arm further off; phis+ told of the noise
    // prefers its sweeps' copies kept 3 σ_a off the walls.
    let file = "scenes/random/random-007.json";
    let s = scene(file);
    let (blind, b) = under_noise("phis+", &s, file, false);
    let (told, t) = under_noise("phis+", &s, file, true);
    let (robust, p) = under_noise("rphis", &s, file, true);
    let [blind, told, robust] = [blind, told, robust].map(|r| r.success_rate());
    println!(
        "phis+ {blind:.2} (told of the noise {told:.2}), rphis {robust:.2} (plan probability {:?})",
        p.probability
    );
    assert!(robust >= blind + 0.2, "phis+ {blind}, rphis {robust}");
    assert!(
        wall_clearance(&s, &p) >= 2.0 * 0.005,
        "rphis keeps the arm 2 σ_a off the walls: {} m",
        wall_clearance(&s, &p)
    );
    let margin = 0.001 + 3.0 * 0.005;
    assert!(wall_clearance(&s, &b) < 0.002, "the blind plan is flush");
    assert!(
        wall_clearance(&s, &t) >= margin - 1e-6,
        "told of the noise, phis+ keeps {} m off the walls",
        wall_clearance(&s, &t)
    );
    assert!(told >= blind + 0.2, "phis+ {blind}, told {told}");
}

#[test]
fn without_room_for_the_full_margin_phis_plus_keeps_what_margin_it_can() {
    // These scenes' pushes have no room for the 3 σ_a wall margin, and
    // phis+ told of the noise used to fall back on its flush sweeps. Its
    // copies kept 1 and 2 σ_a off give the fallback a plan less close to
    // the wall, which touches it in fewer trials.
    for file in [
        "scenes/random/random-049.json",
        "scenes/random/random-081.json",
    ] {
        let s = scene(file);
        let (blind, b) = under_noise("phis+", &s, file, false);
        let (told, t) = under_noise("phis+", &s, file, true);
        let (wb, wt) = (wall_clearance(&s, &b), wall_clearance(&s, &t));
        let touches = |r: &Trials| r.failures.get(&Failure::ArmHitWall).copied().unwrap_or(0);
        println!(
            "{file}: blind {:.2} at {wb:.4} m ({} touches), told {:.2} at {wt:.4} m ({} touches)",
            blind.success_rate(),
            touches(&blind),
            told.success_rate(),
            touches(&told)
        );
        assert_eq!(t.status, Status::Solved, "{file}");
        assert!(wb < 0.002, "{file}: the blind plan keeps {wb} m");
        assert!(wt >= 0.001 + 0.005 - 1e-6, "{file}: told, {wt} m");
        assert!(
            wt < 0.001 + 3.0 * 0.005 - 1e-6,
            "{file}: the full margin fits"
        );
        assert!(touches(&blind) >= 4, "{file}: blind {:?}", blind.failures);
        assert!(
            touches(&told) < touches(&blind) / 2,
            "{file}: told {:?}",
            told.failures
        );
        assert!(told.successes >= blind.successes, "{file}");
    }
}

#[test]
fn phis_plus_told_of_noise_still_solves_what_it_solves_blind() {
    use rayon::prelude::*;
    // A plan that cannot keep the wall margin is still a plan: told of the
    // noise, phis+ solves every scene it solves blind with a sweep flush
    // against a wall, where only its fallback may be left. The scenes are
    // those of every third scene of the suite (whose blind plans the jam
    // check makes) that have such a plan.
    let sim = RapierSim::default();
    let every_third: Vec<usize> = (0..common::shared_suite().len()).step_by(3).collect();
    let blind = common::suite_plans("phis+", &every_third);
    let flush: Vec<(&Scene, &Plan)> = every_third
        .iter()
        .zip(blind)
        .map(|(&k, p)| (&common::shared_suite()[k], p))
        .filter(|(s, p)| p.status == Status::Solved && wall_clearance(s, p) < 0.002)
        .collect();
    assert!(flush.len() >= 5, "only {} flush plans", flush.len());
    let lost: Vec<String> = flush
        .par_iter()
        .filter_map(|(s, _)| {
            let told = plan("phis+", s, &sim, &noisy(16));
            (told.status != Status::Solved).then(|| s.name.clone())
        })
        .collect();
    assert!(lost.is_empty(), "told of the noise, phis+ lost {lost:?}");
}

#[test]
fn robust_plans_work_in_the_exact_world_where_one_does() {
    // On random-096 the likeliest plan of rphis' 16 particles used to be
    // eight pushes that fail in the scene's own poses (13 of 16 particles
    // at the goal, the exact world not); the search now tracks that world
    // beside the particles and returns a plan that works in it.
    let s = scene("scenes/random/random-096.json");
    let sim = RapierSim::default();
    let p = plan("rphis", &s, &sim, &noisy(16));
    let exact = phpush::execute::execute(
        &s,
        &p.actions,
        &sim,
        &phpush::execute::ExecuteParams::default(),
    );
    assert!(
        exact.success,
        "its {} pushes fail in 2D without noise: {:?}",
        p.actions.len(),
        exact.failure
    );
}

#[cfg(feature = "cli")]
#[test]
fn bad_robust_settings_exit_2() {
    let cases: &[(&[&str], &str)] = &[
        (&["--particles", "0"], "--particles must be between 1"),
        (&["--confidence", "0"], "--confidence must be in (0, 1]"),
        (&["--confidence", "1.5"], "--confidence must be in (0, 1]"),
        (&["--confidence", "NaN"], "--confidence must be in (0, 1]"),
    ];
    for (extra, want) in cases {
        let mut args = vec!["solve", "scenes/fig1/fig1.json", "--planner", "rphis"];
        args.extend_from_slice(extra);
        let o = Command::new(env!("CARGO_BIN_EXE_phpush"))
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(want), "{extra:?}: wanted '{want}' in {err}");
    }
}

#[cfg(feature = "cli")]
#[test]
fn rphis_runs_in_lockstep_waves_with_the_same_plans() {
    if std::env::var("PHPUSH_REQUIRE_GPU").as_deref() != Ok("1")
        && phpush::sim::gpu::list_adapters().is_empty()
    {
        eprintln!("skipping: wgpu finds no adapter");
        return;
    }
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    let run = |wave: &str| {
        let out = dir.join(format!("rphis-wave{wave}.jsonl"));
        let _ = std::fs::remove_file(&out);
        let o = Command::new(env!("CARGO_BIN_EXE_phpush"))
            .args([
                "bench",
                "scenes/papallas/s2.json",
                "scenes/papallas/s7.json",
                "scenes/papallas/s9.json",
                "--planners",
                "rphis",
                "--backend",
                "gpu",
                "--pose-noise",
                "0.005",
                "--actuation-noise",
                "0.005",
                "--trials",
                "2",
                "--wave",
                wave,
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(o.status.success(), "{err}");
        assert!(
            err.contains("lock-step:"),
            "rphis did not run in lock-step: {err}"
        );
        let mut lines: Vec<String> = std::fs::read_to_string(&out)
            .unwrap()
            .lines()
            .map(|l| {
                let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
                v["planning_time_s"] = serde_json::Value::Null;
                v.to_string()
            })
            .collect();
        lines.sort();
        lines
    };
    let (all, one) = (run("1024"), run("1"));
    assert_eq!(all.len(), 3);
    assert_eq!(all, one, "waves changed rphis' plans");
}
