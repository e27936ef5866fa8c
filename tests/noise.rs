//! The uncertainty model, execution trials and closed-loop execution.
// The tests that drive the binary need the `cli` feature; without it their
// helpers and imports are unused.
#![cfg_attr(not(feature = "cli"), allow(unused))]
use crate::common;
use common::phpush;

use std::sync::Mutex;

use phpush::execute::{Loop, Replanner, TrialSettings, closed_loop, run_trials};
use phpush::planner::{Plan, PlanSettings, Planner, Status, planner_by_name};
use phpush::scene::{Config, Scene, load_scene};
use phpush::sim::{RapierSim, Simulator};
use phpush::uncertainty::{MAX_SIGMA, NoiseSeeds, PUSHED, Stream, Uncertainty, model_error};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn overlaps(s: &Scene, c: &Config) -> Option<String> {
    let r = s.object_radius;
    let discs: Vec<_> = std::iter::once(c.target)
        .chain(c.obstacles.clone())
        .collect();
    for (i, p) in discs.iter().enumerate() {
        let inside = p.x >= r - 1e-6
            && p.x <= s.shelf.depth - r + 1e-6
            && p.y >= r - 1e-6
            && p.y <= s.shelf.width - r + 1e-6;
        if !inside {
            return Some(format!("disc {i} at {p} is outside the shelf"));
        }
        for (j, q) in discs.iter().enumerate().skip(i + 1) {
            if p.distance(*q) < 2.0 * r - 1e-6 {
                return Some(format!("discs {i} and {j} overlap: {p} {q}"));
            }
        }
    }
    None
}

#[test]
fn perturbed_configurations_never_overlap() {
    // Property test over the suite, dense scenes included, at noise levels
    // from a camera's error to one larger than the discs themselves.
    let mut moved = 0;
    for s in common::suite() {
        for (k, sigma) in [0.002, 0.005, 0.02, 0.1].into_iter().enumerate() {
            let u = Uncertainty::new(sigma, 0.0).unwrap();
            for seed in 0..5u64 {
                let mut rng = ChaCha8Rng::seed_from_u64(seed * 7 + k as u64);
                let c = u.sample_config(&s, &s.config(), &mut rng);
                if let Some(why) = overlaps(&s, &c) {
                    panic!("{} at σ = {sigma}, seed {seed}: {why}", s.name);
                }
                moved += (c != s.config()) as usize;
            }
        }
    }
    assert!(
        moved > 100,
        "the noise moved almost nothing ({moved} draws)"
    );
}

#[test]
fn draws_in_a_tight_corner_stay_physical() {
    // Discs packed against the S wall and each other: most draws overlap, so
    // redrawing (or keeping the nominal pose) is what keeps them apart.
    let s = common::scene(
        [0.5, 0.3],
        &[[0.1, 0.03], [0.16, 0.03], [0.13, 0.082], [0.22, 0.03]],
    );
    let u = Uncertainty::new(0.02, 0.0).unwrap();
    for seed in 0..50 {
        let c = u.sample_config(&s, &s.config(), &mut ChaCha8Rng::seed_from_u64(seed));
        assert!(overlaps(&s, &c).is_none(), "seed {seed}");
    }
}

#[test]
fn model_error_moves_only_the_pushed_obstacles_and_stays_physical() {
    // Property test over the suite: push every other obstacle 1 cm along x
    // in the model (where it fits), then draw the model's error on it.
    let mut disturbed = 0;
    for s in common::suite() {
        let before = s.config();
        let mut after = before.clone();
        for i in (0..after.obstacles.len()).step_by(2) {
            let mut p = after.obstacles[i];
            p.x += 0.01;
            let mut probe = after.clone();
            probe.obstacles[i] = p;
            if overlaps(&s, &probe).is_none() {
                after = probe;
            }
        }
        for (k, sigma) in [0.005, 0.05].into_iter().enumerate() {
            let mut rng = ChaCha8Rng::seed_from_u64(k as u64);
            let mut c = after.clone();
            model_error(&s, &before, &mut c, sigma, &mut rng);
            if let Some(why) = overlaps(&s, &c) {
                panic!("{} at σ = {sigma}: {why}", s.name);
            }
            assert_eq!(
                c.target, after.target,
                "{}: the target is not an obstacle",
                s.name
            );
            for (i, (p, q)) in c.obstacles.iter().zip(&after.obstacles).enumerate() {
                let pushed = q.distance(before.obstacles[i]) > PUSHED;
                assert!(pushed || p == q, "{}: unpushed obstacle {i} moved", s.name);
                disturbed += (p != q) as usize;
            }
            let mut again = after.clone();
            model_error(
                &s,
                &before,
                &mut again,
                sigma,
                &mut ChaCha8Rng::seed_from_u64(k as u64),
            );
            assert_eq!(again, c, "{}: a seed gives one draw", s.name);
        }
        let mut exact = after.clone();
        model_error(
            &s,
            &before,
            &mut exact,
            0.0,
            &mut ChaCha8Rng::seed_from_u64(0),
        );
        assert_eq!(exact, after, "σ = 0 leaves the model's state");
    }
    assert!(
        disturbed > 100,
        "the error moved almost nothing ({disturbed})"
    );
}

#[test]
fn noise_out_of_range_is_refused() {
    for bad in [-0.001, f64::NAN, f64::INFINITY, MAX_SIGMA * 2.0] {
        assert!(Uncertainty::new(bad, 0.0).is_err(), "{bad}");
        assert!(Uncertainty::new(0.0, bad).is_err(), "{bad}");
    }
    assert!(Uncertainty::new(0.0, 0.0).unwrap().is_exact());
}

#[test]
fn the_streams_never_share_a_seed() {
    let seeds = NoiseSeeds::new(3, "scenes/random/random-001.json", "rphis");
    let mut all = std::collections::HashSet::new();
    for stream in [Stream::Execution, Stream::Observation, Stream::Particles] {
        for k in 0..1000 {
            assert!(all.insert(seeds.seed(stream, k)), "{stream:?} {k}");
        }
    }
    // The file's name, not its path, picks the seeds; the planner does too.
    let same = NoiseSeeds::new(3, "./scenes/random/../random/random-001.json", "rphis");
    assert_eq!(
        same.seed(Stream::Execution, 0),
        seeds.seed(Stream::Execution, 0)
    );
    let other = NoiseSeeds::new(3, "scenes/random/random-001.json", "phis+");
    assert_ne!(
        other.seed(Stream::Execution, 0),
        seeds.seed(Stream::Execution, 0)
    );
}

fn fig1() -> Scene {
    load_scene(std::path::Path::new("scenes/fig1/fig1.json")).unwrap()
}

fn noisy(sigma: f64, trials: usize) -> TrialSettings {
    TrialSettings {
        trials,
        noise: Uncertainty::new(sigma, sigma).unwrap(),
        ..TrialSettings::default()
    }
}

#[test]
fn trials_are_reproducible_across_thread_counts() {
    let s = fig1();
    let sim = RapierSim::default();
    let plan = planner_by_name("phis+")
        .unwrap()
        .plan(&s, &sim, &PlanSettings::default())
        .unwrap();
    let seeds = NoiseSeeds::new(0, "fig1.json", "phis+");
    let t = noisy(0.005, 8);
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run_trials(&s, &plan.actions, &sim, &seeds, &t, Loop::Open).unwrap())
    };
    let (one, two) = (on(1), on(2));
    assert_eq!(one, two);
    assert_eq!(one.trials, 8);
    // Different seeds draw different worlds: at 2 cm some trial must differ.
    let wide = noisy(0.02, 8);
    let a = run_trials(&s, &plan.actions, &sim, &seeds, &wide, Loop::Open).unwrap();
    let b = run_trials(
        &s,
        &plan.actions,
        &sim,
        &NoiseSeeds::new(1, "fig1.json", "phis+"),
        &wide,
        Loop::Open,
    )
    .unwrap();
    assert!(a.successes < 8 || b.successes < 8 || a != b, "{a:?} {b:?}");
}

/// A planner that records every configuration it is asked to plan from and
/// the target shift it is allowed, and plans with phis+.
struct Recorder {
    inner: Box<dyn Planner>,
    seen: Mutex<Vec<Config>>,
    shift: Mutex<Vec<f64>>,
}

impl Planner for Recorder {
    fn name(&self) -> &'static str {
        "recorder"
    }

    fn plan(&self, scene: &Scene, sim: &dyn Simulator, s: &PlanSettings) -> phpush::Result<Plan> {
        self.seen.lock().unwrap().push(scene.config());
        self.shift.lock().unwrap().push(s.rules.max_target_shift);
        self.inner.plan(scene, sim, s)
    }
}

#[test]
fn the_closed_loop_replans_from_the_observation_not_the_truth() {
    // phia+ clears random-010 in two pushes, so the loop replans after the first.
    let s = load_scene(std::path::Path::new("scenes/random/random-010.json")).unwrap();
    let sim = RapierSim::default();
    let rec = Recorder {
        inner: planner_by_name("phia+").unwrap(),
        seen: Mutex::new(Vec::new()),
        shift: Mutex::new(Vec::new()),
    };
    let settings = PlanSettings::default();
    let first = rec.plan(&s, &sim, &settings).unwrap();
    assert_eq!(
        rec.seen.lock().unwrap()[0],
        s.config(),
        "plans from the nominal"
    );
    assert!(first.actions.len() >= 2, "{:?}", first.status);
    let params = phpush::execute::ExecuteParams {
        noise: Uncertainty::new(0.004, 0.0).unwrap(),
        seed: 11,
        ..Default::default()
    };
    let mut observe = ChaCha8Rng::seed_from_u64(12);
    let e = closed_loop(
        &s,
        &first.actions,
        &rec,
        &sim,
        &settings,
        &sim,
        &params,
        &mut observe,
    )
    .unwrap();
    let seen = rec.seen.lock().unwrap();
    assert!(e.replans >= 1, "no replan: {:?}", e.failure);
    assert_eq!(seen.len(), 1 + e.replans);
    let truth = &e.states[0];
    let observed = &seen[1];
    assert_ne!(observed, truth, "the replan saw the true world");
    for (o, t) in observed.obstacles.iter().zip(&truth.obstacles) {
        assert!(
            o.distance(*t) < 0.004 * 6.0,
            "{o} is not a noisy view of {t}"
        );
    }
    assert_eq!(e.actions.len(), e.states.len());
    assert!(e.actions.len() <= settings.budget.max_depth);
    // The rule judges the episode's whole shift of the target: each replan
    // is allowed what is left of it after the shift it sees.
    let shift = rec.shift.lock().unwrap();
    let limit = settings.rules.max_target_shift;
    assert_eq!(shift[0], limit);
    for (c, allowed) in seen.iter().zip(shift.iter()).skip(1) {
        let moved = c.target.distance(s.config().target);
        assert!(moved > 0.0, "the observed target is noisy");
        assert!(
            (allowed - (limit - moved).max(0.0)).abs() < 1e-12,
            "{allowed} after {moved}"
        );
    }
}

/// A planner with nothing to offer from any observation.
struct Empty;

impl Planner for Empty {
    fn name(&self) -> &'static str {
        "empty"
    }

    fn plan(&self, _: &Scene, _: &dyn Simulator, _: &PlanSettings) -> phpush::Result<Plan> {
        Ok(Plan {
            status: Status::Infeasible,
            actions: Vec::new(),
            nodes_expanded: 0,
            planning_time: std::time::Duration::ZERO,
            rejected: Default::default(),
            probability: None,
            iterations: None,
            rollouts: None,
            probability_3d: None,
        })
    }
}

#[test]
fn a_closed_loop_whose_replan_finds_nothing_goes_on_with_its_plan() {
    let s = load_scene(std::path::Path::new("scenes/random/random-010.json")).unwrap();
    let sim = RapierSim::default();
    let settings = PlanSettings::default();
    let first = planner_by_name("phia+")
        .unwrap()
        .plan(&s, &sim, &settings)
        .unwrap();
    assert!(first.actions.len() >= 2, "{:?}", first.status);
    let params = phpush::execute::ExecuteParams {
        noise: Uncertainty::new(0.002, 0.0).unwrap(),
        seed: 11,
        ..Default::default()
    };
    let e = closed_loop(
        &s,
        &first.actions,
        &Empty,
        &sim,
        &settings,
        &sim,
        &params,
        &mut ChaCha8Rng::seed_from_u64(12),
    )
    .unwrap();
    // The pushes run are the plan's, in order, and all of them ran unless
    // one broke a rule.
    assert_eq!(e.actions, first.actions[..e.actions.len()]);
    let broke = e.outcomes.iter().any(|o| o.failure().is_some());
    assert!(
        broke || e.actions.len() == first.actions.len(),
        "stopped after {} pushes",
        e.actions.len()
    );
    assert_eq!(e.replans, e.actions.len().min(first.actions.len() - 1));
}

/// Seen without noise after a pick of the one blocker, a cylinder beside
/// Π(X) by `beside` (m): the loop ends there only if that clears the
/// planner's clearance; otherwise it replans (here with [`Empty`], which
/// leaves it nothing to go on with).
fn replans_after_a_pick_leaving_a_cylinder_beside_the_region(beside: f64) -> usize {
    let mut s = common::scene([0.5, 0.3], &[[0.25, 0.3]]);
    // Π(X)'s half-width (docs/design.md).
    let w = s.arm.radius + s.object_radius;
    s.obstacles.push([0.3, 0.3 + w + beside]);
    s.arm.tool = phpush::scene::Tool::Suction;
    let pick = phpush::geometry::pick::plan_pick(&s, &s.config(), 0).expect("a free blocker");
    let first = [phpush::planner::Action::from_pick(pick)];
    let sim = RapierSim::default();
    let params = phpush::execute::ExecuteParams::default();
    let e = closed_loop(
        &s,
        &first,
        &Empty,
        &sim,
        &PlanSettings::default(),
        &sim,
        &params,
        &mut ChaCha8Rng::seed_from_u64(12),
    )
    .unwrap();
    assert_eq!(e.actions.len(), 1, "{:?}", e.failure);
    assert!(e.states[0].is_present(1) && !e.states[0].is_present(0));
    e.replans
}

#[test]
fn a_closed_loop_ends_only_where_it_sees_the_region_clear_by_the_clearance() {
    let clearance = PlanSettings::default().clearance;
    assert_eq!(
        replans_after_a_pick_leaving_a_cylinder_beside_the_region(clearance / 2.0),
        1
    );
    assert_eq!(
        replans_after_a_pick_leaving_a_cylinder_beside_the_region(clearance * 2.0),
        0
    );
}

#[test]
fn the_closed_loop_runs_as_trials() {
    let s = fig1();
    let sim = RapierSim::default();
    let planner = planner_by_name("phia+").unwrap();
    let settings = PlanSettings::default();
    let plan = planner.plan(&s, &sim, &settings).unwrap();
    assert_eq!(plan.status, Status::Solved);
    let seeds = NoiseSeeds::new(0, "fig1.json", "phia+");
    let r = Replanner {
        planner: planner.as_ref(),
        sim: &sim,
        settings: &settings,
    };
    let t = noisy(0.005, 4);
    let a = run_trials(&s, &plan.actions, &sim, &seeds, &t, Loop::Closed(r)).unwrap();
    let b = run_trials(&s, &plan.actions, &sim, &seeds, &t, Loop::Closed(r)).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.trials, 4);
    assert!(a.pushes >= 4, "every trial pushed at least once: {a:?}");
}

fn lines(path: &std::path::Path) -> Vec<serde_json::Value> {
    let mut v: Vec<serde_json::Value> = std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    v.sort_by_key(|l| (l["scene"].to_string(), l["planner"].to_string()));
    v
}

#[cfg(feature = "cli")]
#[test]
fn bench_trials_are_the_same_across_jobs_and_shards() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    let run = |name: &str, extra: &[&str]| {
        let out = dir.join(name);
        let _ = std::fs::remove_file(&out);
        let mut args = vec![
            "bench",
            "scenes/papallas",
            "--planners",
            "phia,grtc",
            "--backend",
            "cpu",
            "--pose-noise",
            "0.005",
            "--actuation-noise",
            "0.005",
            "--trials",
            "3",
            "--model-noise",
            "0.25",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = phpush(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        lines(&out)
    };
    let strip = |v: Vec<serde_json::Value>| -> Vec<serde_json::Value> {
        v.into_iter()
            .map(|mut l| {
                let o = l.as_object_mut().unwrap();
                o.remove("planning_time_s");
                o.remove("shard");
                l
            })
            .collect()
    };
    let full = strip(run("trials-full.jsonl", &["--jobs", "2"]));
    let one = strip(run("trials-one.jsonl", &["--jobs", "1"]));
    let mut shards = run("trials-s1.jsonl", &["--shard", "1/2"]);
    shards.extend(run("trials-s2.jsonl", &["--shard", "2/2"]));
    shards.sort_by_key(|l| (l["scene"].to_string(), l["planner"].to_string()));
    let shards = strip(shards);
    assert_eq!(full.len(), 20);
    assert!(
        full.iter().all(|l| l["trials"] == 3
            && l["success_rate"].is_number()
            && l["noise"]["model"] == 0.25)
    );
    assert_eq!(full, one, "--jobs changed the draws");
    assert_eq!(full, shards, "sharding changed the draws");
}

#[cfg(feature = "cli")]
#[test]
fn bad_trial_settings_exit_2() {
    let cases: &[(&[&str], &str)] = &[
        (&["--pose-noise=-0.01"], "pose noise must be"),
        (&["--actuation-noise", "NaN"], "actuation noise must be"),
        (&["--actuation-noise", "1e4"], "actuation noise must be"),
        (&["--trials", "0"], "--trials must be at least 1"),
    ];
    for (extra, want) in cases {
        let mut args = vec!["solve", "scenes/fig1/fig1.json", "--backend", "cpu"];
        args.extend_from_slice(extra);
        let o = phpush(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(want), "{extra:?}: wanted '{want}' in {err}");
    }
}

#[cfg(feature = "cli")]
#[test]
fn bench_noise_levels_make_a_robustness_curve() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("curve");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("curve.jsonl");
    let report = dir.join("report");
    let args = [
        "bench",
        "scenes/simple/simple-001.json",
        "scenes/simple/simple-002.json",
        "--planners",
        "phia,ooa",
        "--backend",
        "cpu",
        "--noise",
        "0,0.005,0.01",
        "--trials",
        "2",
        "--out",
        out.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ];
    let o = phpush(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let got = lines(&out);
    assert_eq!(got.len(), 2 * 2 * 3, "one line per scene × planner × level");
    for sigma in [0.0, 0.005, 0.01] {
        let at: Vec<_> = got
            .iter()
            .filter(|l| l["noise"]["pose"] == sigma && l["noise"]["actuation"] == sigma)
            .collect();
        assert_eq!(at.len(), 4, "σ = {sigma}");
        // Trials run only where there is noise to draw.
        assert!(at.iter().all(|l| l["trials"].is_number() == (sigma > 0.0)));
    }
    let svg = std::fs::read_to_string(report.join("robustness.svg")).unwrap();
    assert!(svg.contains("phia") && svg.contains("ooa"));
    // A resume keeps the levels apart: nothing is left to run.
    let mut resume = args.to_vec();
    resume.push("--resume");
    let o = phpush(&resume);
    assert!(String::from_utf8_lossy(&o.stderr).contains("0 pairs to run, 12 already"));
    // --noise sets both noises, once each.
    let mut both = args.to_vec();
    both.extend_from_slice(&["--pose-noise", "0.01"]);
    assert_eq!(phpush(&both).status.code(), Some(2));
    let mut twice = args.to_vec();
    twice[8] = "0.005,0.005";
    assert_eq!(phpush(&twice).status.code(), Some(2));
}

#[test]
fn the_wall_touch_chance_matches_the_drawn_arm() {
    use glam::DVec2;
    use phpush::walls::{arm_clearance, touch_probability, wall_survival};
    // PHIM counts wall touches by this chance instead of on its particles:
    // it must agree with drawing the in-shelf waypoints as the trials do.
    let s = load_scene(std::path::Path::new("scenes/papallas/s6.json")).unwrap();
    let noise = Uncertainty::new(0.0, 0.005).unwrap();
    let (w, d, r) = (s.shelf.width, s.shelf.depth, s.arm.radius);
    let straight = DVec2::X;
    let diagonal = DVec2::new(0.73, -0.68).normalize();
    let cases = [
        (
            "1 mm off the N wall",
            DVec2::new(0.3, w - r - 0.001),
            straight,
        ),
        (
            "6 mm off the N wall",
            DVec2::new(0.3, w - r - 0.006),
            straight,
        ),
        (
            "in the NE corner",
            DVec2::new(d - r - 0.004, w - r - 0.004),
            straight,
        ),
        (
            "diagonal, 3 mm off the S wall",
            DVec2::new(0.4, r + 0.003),
            diagonal,
        ),
        ("mid-shelf", DVec2::new(0.3, w / 2.0), straight),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let n = 20_000;
    for (what, tip, heading) in cases {
        let touched = (0..n)
            .filter(|_| {
                let drawn = noise.sample_path(&[tip], &mut rng)[0];
                arm_clearance(&s, drawn, heading) < 0.0
            })
            .count() as f64
            / n as f64;
        let p = touch_probability(&s, tip, heading, 0.005);
        println!("{what}: {p:.4} against {touched:.4} drawn");
        assert!((p - touched).abs() < 0.015, "{what}: {p} against {touched}");
    }
    // Only in-shelf waypoints are drawn, so only they count.
    let tip = DVec2::new(0.3, w - r - 0.001);
    let outside = DVec2::new(-0.05, w - r - 0.001);
    let both = wall_survival(&s, &[outside, tip], straight, 0.005);
    assert!((both - (1.0 - touch_probability(&s, tip, straight, 0.005))).abs() < 1e-12);
    assert_eq!(wall_survival(&s, &[tip], straight, 0.0), 1.0);
    // A tip through a wall has touched it, however far its link is from
    // the wall's segment.
    let through = DVec2::new(0.3, w + 0.2);
    assert_eq!(touch_probability(&s, through, straight, 0.005), 1.0);
}
