//! The planners on real physics and on mock simulators: layering, failure
//! rules, the least-time answer, budgets, seeds and execution.
use crate::common;

use std::time::Duration;

use common::{Counting, scene};
use phpush::execute::{ExecuteParams, execute};
use phpush::planner::{Budget, PlanSettings, Primitive, Rejection, Status, planner_by_name};
use phpush::scene::{Scene, load_scene};
use phpush::sim::{BackendInfo, Job, Outcome, RapierSim, Simulator};

/// A simulator in which no push ever moves anything.
struct Frozen;

impl Simulator for Frozen {
    fn info(&self) -> BackendInfo {
        RapierSim::default().info()
    }
    fn run(&self, jobs: &[Job]) -> phpush::Result<Vec<Outcome>> {
        Ok(jobs
            .iter()
            .map(|j| Outcome::from_states(j, j.start.clone(), 0))
            .collect())
    }
}

fn fig1() -> Scene {
    load_scene("scenes/fig1/fig1.json".as_ref()).unwrap()
}

fn plan(
    name: &str,
    s: &Scene,
    sim: &dyn Simulator,
    settings: &PlanSettings,
) -> phpush::planner::Plan {
    planner_by_name(name)
        .unwrap()
        .plan(s, sim, settings)
        .unwrap()
}

#[test]
fn phis_expands_each_layer_as_one_batch() {
    let sim = Counting::<RapierSim>::default();
    let p = plan("phis+", &fig1(), &sim, &PlanSettings::default());
    assert_eq!(p.status, Status::Solved);
    let batches = sim.batches.lock().unwrap();
    // One call per layer: the root layer holds every candidate of the root.
    assert!(batches.len() <= p.actions.len() + 2, "{batches:?}");
    assert!(batches[0] > 1, "{batches:?}");
    assert!(p.nodes_expanded >= 1);
}

#[test]
fn unchanged_children_are_failures() {
    for name in ["phia", "phis", "phis+", "ooa", "random"] {
        let p = plan(name, &fig1(), &Frozen, &PlanSettings::default());
        assert_eq!(p.status, Status::Infeasible, "{name}");
        assert!(
            p.rejected
                .get(&Rejection::NothingMoved)
                .copied()
                .unwrap_or(0)
                > 0,
            "{name}"
        );
    }
}

#[test]
fn phis_finds_a_path_no_slower_than_phia() {
    let sim = RapierSim::default();
    let exec = ExecuteParams::default();
    for f in [
        "scenes/fig1/fig1.json",
        "scenes/random/random-002.json",
        "scenes/random/random-004.json",
    ] {
        let s = load_scene(f.as_ref()).unwrap();
        let a = plan("phia", &s, &sim, &PlanSettings::default());
        let b = plan("phis", &s, &sim, &PlanSettings::default());
        if a.status == Status::Solved {
            assert_eq!(b.status, Status::Solved, "{f}");
            let ta = execute(&s, &a.actions, &sim, &exec).execution_time;
            let tb = execute(&s, &b.actions, &sim, &exec).execution_time;
            assert!(tb <= ta + 1e-9, "{f}: phis {tb} s > phia {ta} s");
        }
    }
}

#[test]
fn budgets_stop_a_solve_with_status_budget() {
    let s = fig1();
    let sim = RapierSim::default();
    let with = |budget: Budget| PlanSettings {
        budget,
        ..PlanSettings::default()
    };
    let zero_time = with(Budget {
        time: Duration::ZERO,
        ..Budget::default()
    });
    let one_push = with(Budget {
        max_depth: 1,
        ..Budget::default()
    });
    let one_node = with(Budget {
        max_nodes: 1,
        ..Budget::default()
    });
    for name in ["phia", "phis", "ooa", "grtc"] {
        assert_eq!(
            plan(name, &s, &sim, &zero_time).status,
            Status::Budget,
            "{name} time"
        );
    }
    // The two-disc lane needs two pushes of OOA.
    assert_eq!(
        plan("ooa", &two_in_lane(), &sim, &one_push).status,
        Status::Budget
    );
    assert_eq!(
        plan("ooa", &two_in_lane(), &sim, &one_node).status,
        Status::Budget
    );
}

/// Two discs apart in the corridor, far from the walls, so one-at-a-time
/// sweeps have room.
fn two_in_lane() -> Scene {
    scene([0.5, 0.3], &[[0.18, 0.3], [0.36, 0.27]])
}

#[test]
fn ooa_pushes_one_object_at_a_time() {
    let p = plan(
        "ooa",
        &two_in_lane(),
        &RapierSim::default(),
        &PlanSettings::default(),
    );
    assert_eq!(p.status, Status::Solved);
    assert!(p.actions.len() > 1);
    assert!(p.actions.iter().all(|a| a.objects.len() == 1));
}

#[test]
fn paper_planners_use_only_the_paper_sweep() {
    let sim = RapierSim::default();
    for f in std::fs::read_dir("scenes/random").unwrap().take(30) {
        let s = load_scene(&f.unwrap().path()).unwrap();
        for name in ["phia", "phis"] {
            let p = plan(name, &s, &sim, &PlanSettings::default());
            assert!(p.actions.iter().all(|a| a.primitive == Primitive::Sweep));
        }
    }
}

#[test]
fn seeded_planners_repeat_and_seeds_matter() {
    let s = load_scene("scenes/random/random-004.json".as_ref()).unwrap();
    let sim = RapierSim::default();
    let seeded = |seed| PlanSettings {
        seed,
        ..PlanSettings::default()
    };
    for name in ["grtc", "random"] {
        let a = plan(name, &s, &sim, &seeded(1));
        let b = plan(name, &s, &sim, &seeded(1));
        assert_eq!(a.actions, b.actions, "{name}");
    }
    let differ = (0..6).any(|k| {
        plan("grtc", &s, &sim, &seeded(k)).actions != plan("grtc", &s, &sim, &seeded(k + 1)).actions
    });
    assert!(differ, "grtc ignores its seed");
}

#[test]
fn execution_succeeds_on_a_solved_plan_and_noise_is_seeded() {
    let s = fig1();
    let sim = RapierSim::default();
    let p = plan("phis+", &s, &sim, &PlanSettings::default());
    let clean = execute(&s, &p.actions, &sim, &ExecuteParams::default());
    assert!(clean.success, "{:?}", clean.failure);
    assert_eq!(clean.states.len(), p.actions.len());
    // Execution time counts the whole arm path at arm.speed, reach included.
    assert!(clean.execution_time > 0.0);
    let noisy = ExecuteParams {
        noise: phpush::uncertainty::Uncertainty::new(0.003, 0.003).unwrap(),
        seed: 5,
        ..ExecuteParams::default()
    };
    let a = execute(&s, &p.actions, &sim, &noisy);
    let b = execute(&s, &p.actions, &sim, &noisy);
    assert_eq!(a.states, b.states);
    assert_ne!(a.states, clean.states);
}

#[test]
fn empty_scene_is_solved_with_zero_pushes() {
    let s = scene([0.5, 0.3], &[]);
    for name in phpush::planner::planner_names() {
        let p = plan(name, &s, &RapierSim::default(), &PlanSettings::default());
        assert_eq!(p.status, Status::Solved, "{name}");
        assert!(p.actions.is_empty());
    }
}

#[test]
fn lockstep_searches_plan_what_each_search_plans_alone_in_one_batch_per_layer() {
    use phpush::planner::{lockstep, lockstep_search};
    use phpush::sim::QuasiStaticSim;
    let files =
        phpush::scene::scene_files(&["scenes/papallas".into(), "scenes/fig1".into()]).unwrap();
    let scenes: Vec<Scene> = files.iter().map(|f| load_scene(f).unwrap()).collect();
    let settings = PlanSettings::default();
    let exact = QuasiStaticSim::default();
    let sim = Counting::<QuasiStaticSim>::default();
    for name in ["phis", "phis+", "phim"] {
        let searches = scenes
            .iter()
            .map(|s| lockstep_search(name, s, settings, phpush::sim::BackendKind::Cpu).unwrap())
            .collect();
        let (together, stats) = lockstep(searches, &exact).unwrap();
        let mut deepest = 0;
        for (s, got) in scenes.iter().zip(&together) {
            sim.batches.lock().unwrap().clear();
            let alone = plan(name, s, &exact, &settings);
            assert_eq!(
                (got.status, &got.actions, got.nodes_expanded),
                (alone.status, &alone.actions, alone.nodes_expanded),
                "{name} on {}",
                s.name
            );
            // Layers simulated alone: one batch each on a whole-layer backend.
            plan(name, s, &sim, &settings);
            deepest = deepest.max(sim.batches.lock().unwrap().len());
        }
        assert!(stats.rollouts > 0);
        // Each plan carries its share of the simulator time, and its own work.
        let charged: Duration = together.iter().map(|p| p.planning_time).sum();
        assert!(charged >= stats.simulator_time, "{charged:?} < {stats:?}");
        assert_eq!(stats.batches, deepest, "{name}: one batch per step");
    }
}

/// The kernel's CPU copy, slowed by `pause` a batch: a device shared with
/// many searches.
struct Slow(std::time::Duration);

impl Simulator for Slow {
    fn info(&self) -> BackendInfo {
        phpush::sim::QuasiStaticSim::default().info()
    }
    fn run(&self, jobs: &[Job]) -> phpush::Result<Vec<Outcome>> {
        std::thread::sleep(self.0);
        phpush::sim::QuasiStaticSim::default().run(jobs)
    }
}

#[test]
fn a_lockstep_search_is_timed_by_its_share_not_by_the_runs_wall_clock() {
    use phpush::planner::{lockstep, lockstep_search};
    let scenes: Vec<Scene> = (1..=16)
        .map(|i| load_scene(format!("scenes/dense/dense-{i:03}.json").as_ref()).unwrap())
        .collect();
    // The run's batches alone take longer than a search's limit, each
    // search's share of them far less.
    let pause = Duration::from_secs(1);
    let mut settings = PlanSettings::default();
    settings.budget.time = Duration::from_millis(1500);
    let searches = scenes
        .iter()
        .map(|s| lockstep_search("phis", s, settings, phpush::sim::BackendKind::Cpu).unwrap())
        .collect();
    let started = std::time::Instant::now();
    let (together, stats) = lockstep(searches, &Slow(pause)).unwrap();
    assert!(
        started.elapsed() > settings.budget.time,
        "{} batches took {:?}",
        stats.batches,
        started.elapsed()
    );
    let exact = phpush::sim::QuasiStaticSim::default();
    for (s, got) in scenes.iter().zip(&together) {
        let alone = plan("phis", s, &exact, &PlanSettings::default());
        assert_eq!(
            (got.status, &got.actions),
            (alone.status, &alone.actions),
            "{}: {:?} charged of {:?}",
            s.name,
            got.planning_time,
            started.elapsed()
        );
    }
}

/// The suite's random scenes, enough to show what the clearance does.
fn some_random_scenes() -> Vec<Scene> {
    (1..=100)
        .map(|i| load_scene(format!("scenes/random/random-{i:03}.json").as_ref()).unwrap())
        .collect()
}

/// How many of `planner`'s plans, executed in 2D, end with Π(X) widened by
/// `margin` empty, and how many are solved.
fn ends_clear(planner: &str, scenes: &[Scene], clearance: f64, margin: f64) -> (usize, usize) {
    use rayon::prelude::*;
    let settings = PlanSettings {
        clearance,
        ..PlanSettings::default()
    };
    let ends: Vec<(bool, bool)> = scenes
        .par_iter()
        .map(|s| {
            // The default clearance's plans are the suite's, planned once.
            let own;
            let p = if clearance == PlanSettings::default().clearance {
                common::suite_plan(planner, &s.name)
            } else {
                own = plan(planner, s, &RapierSim::default(), &settings);
                &own
            };
            let exec = execute(
                s,
                &p.actions,
                &RapierSim::default(),
                &ExecuteParams::default(),
            );
            let last = exec.states.last().cloned().unwrap_or_else(|| s.config());
            let clear = exec.success && phpush::reach::is_goal_with(s, &last, margin);
            (clear, p.status == Status::Solved)
        })
        .collect();
    (
        ends.iter().filter(|e| e.0).count(),
        ends.iter().filter(|e| e.1).count(),
    )
}

#[test]
fn the_clearance_pushes_what_it_clears_further_out_and_loses_no_plan() {
    let scenes = some_random_scenes();
    for planner in ["phis+", "phia+"] {
        let (rule_clear, rule_solved) = ends_clear(planner, &scenes, 0.0, 0.01);
        let (wide_clear, wide_solved) = ends_clear(planner, &scenes, 0.01, 0.01);
        println!(
            "{planner}: {rule_clear} → {wide_clear} of {} end 1 cm clear; solved {rule_solved} → {wide_solved}",
            scenes.len()
        );
        assert!(
            wide_clear > rule_clear,
            "{planner}: no plan ends further out"
        );
        assert!(
            wide_solved >= rule_solved,
            "{planner}: the fallback lost a plan"
        );
    }
}

#[test]
fn a_clearance_no_plan_can_meet_falls_back_to_the_rules_plan() {
    // Half a metre beyond Π(X) takes in the whole shelf: no plan gets there.
    let wide = PlanSettings {
        clearance: 0.5,
        ..PlanSettings::default()
    };
    let s = fig1();
    for planner in ["phis+", "phia+", "rphis", "rphia"] {
        let rule = plan(planner, &s, &RapierSim::default(), &PlanSettings::default());
        let p = plan(planner, &s, &RapierSim::default(), &wide);
        assert_eq!(p.status, Status::Solved, "{planner}");
        assert_eq!(p.actions.len(), rule.actions.len(), "{planner}");
        let exec = execute(
            &s,
            &p.actions,
            &RapierSim::default(),
            &ExecuteParams::default(),
        );
        assert!(exec.success, "{planner}: {:?}", exec.failure);
    }
}
