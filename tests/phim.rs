//! PHIM: its plans replay to the states its search recorded, its budgets
//! stop it with the best plan so far, and it repeats itself exactly.

use std::time::Duration;

use phpush::execute::{ExecuteParams, execute};
use phpush::planner::{Budget, PhimSearch, PlanSettings, Search, Status, planner_by_name};
use phpush::scene::{Scene, load_scene};
use phpush::sim::{RapierSim, Simulator};
use phpush::uncertainty::Uncertainty;

fn dense(k: usize) -> Scene {
    load_scene(format!("scenes/dense/dense-{k:03}.json").as_ref()).unwrap()
}

/// Runs a PHIM search to its end on `sim`, as the planner does, and keeps
/// the states it recorded for its plan.
fn search(
    scene: &Scene,
    settings: PlanSettings,
    sim: &dyn Simulator,
) -> (phpush::planner::Plan, Option<Vec<phpush::scene::Config>>) {
    let mut s = PhimSearch::new(scene, settings, false);
    while s.expand() > 0 {
        let outs = sim.run(&s.jobs()).unwrap().into_iter().map(Some).collect();
        s.absorb(outs);
    }
    let states = s.predicted_states().map(<[_]>::to_vec);
    (Box::new(s).finish(), states)
}

#[test]
fn its_plans_replay_on_rapier_to_the_states_its_tree_recorded() {
    let sim = RapierSim::default();
    let mut checked = 0;
    // σ = 0: the search plans the nominal exactly, without its model noise.
    // A short search: the replay holds for any plan the tree recorded.
    let mut exact = PlanSettings::default();
    exact.phim.noise_floor = 0.0;
    exact.phim.iterations = 16;
    exact.phim.patience = 3;
    for k in 1..=6 {
        let scene = dense(k);
        let (plan, states) = search(&scene, exact, &sim);
        let Some(states) = states else { continue };
        assert_eq!(states.len(), plan.actions.len());
        assert!(plan.iterations.unwrap() >= 1 && plan.rollouts.unwrap() >= 1);
        let run = execute(&scene, &plan.actions, &sim, &ExecuteParams::default());
        assert!(run.success, "dense-{k:03}: {:?}", run.failure);
        for (i, (got, want)) in run.states.iter().zip(&states).enumerate() {
            let worst = got.furthest_from(want);
            assert!(worst < 1e-9, "dense-{k:03} push {i}: {worst} m off");
        }
        checked += 1;
    }
    assert!(checked >= 4, "only {checked} of 6 dense scenes gave a plan");
}

fn budget(f: impl FnOnce(&mut Budget)) -> PlanSettings {
    let mut s = PlanSettings::default();
    f(&mut s.budget);
    s
}

#[test]
fn time_nodes_and_depth_each_stop_it_with_status_budget_and_the_best_plan_so_far() {
    let sim = RapierSim::default();
    let phim = planner_by_name("phim").unwrap();
    let scene = dense(3);
    // The nominal search (no model noise) is enough to show it needs two.
    let mut nominal = PlanSettings::default();
    nominal.phim.noise_floor = 0.0;
    let full = phim.plan(&scene, &sim, &nominal).unwrap();
    assert!(
        full.actions.len() >= 2,
        "dense-003 takes more than one push"
    );

    let none = phim
        .plan(&scene, &sim, &budget(|b| b.time = Duration::ZERO))
        .unwrap();
    assert_eq!(none.status, Status::Budget);
    assert!(none.actions.is_empty());

    // One expansion: the root's children and one rollout from the best.
    let one = phim
        .plan(&scene, &sim, &budget(|b| b.max_nodes = 1))
        .unwrap();
    assert_eq!(one.status, Status::Budget);
    assert_eq!(one.nodes_expanded, 1);
    assert_eq!(one.iterations, Some(1));
    if !one.actions.is_empty() {
        let run = execute(&scene, &one.actions, &sim, &ExecuteParams::default());
        assert!(run.success, "the plan so far is a plan: {:?}", run.failure);
    }

    let shallow = phim
        .plan(&scene, &sim, &budget(|b| b.max_depth = 1))
        .unwrap();
    assert_eq!(shallow.status, Status::Budget);
    assert!(shallow.actions.len() <= 1);
}

#[test]
fn a_fixed_seed_and_batch_give_the_same_plan_and_noise_gives_a_probability() {
    let sim = RapierSim::default();
    let phim = planner_by_name("phim").unwrap();
    let mut settings = PlanSettings {
        uncertainty: Uncertainty::new(0.005, 0.005).unwrap(),
        ..PlanSettings::default()
    };
    settings.robust.particles = 8;
    settings.phim.batch = 4;
    settings.phim.iterations = 12;
    settings.phim.patience = 3;
    // Short searches on one dense scene: repeating one needs no full search.
    let scene = dense(1);
    let a = phim.plan(&scene, &sim, &settings).unwrap();
    let b = phim.plan(&scene, &sim, &settings).unwrap();
    assert_eq!(
        (&a.actions, a.iterations, a.rollouts),
        (&b.actions, b.iterations, b.rollouts)
    );
    assert!(!a.actions.is_empty(), "no plan to give a probability");
    let p = a
        .probability
        .expect("under noise the plan has a probability");
    assert!((0.0..=1.0).contains(&p));
}

/// Under its model noise PHIM also replays its best plans with one push left
/// out. Where that drops a push, the shorter plan must still be what the
/// search says: its recorded states are its own replay on the reference
/// physics, and it reaches the goal there.
#[test]
fn plans_shortened_at_validation_replay_to_their_recorded_states() {
    let sim = RapierSim::default();
    let mut short = PlanSettings::default();
    short.phim.iterations = 8;
    short.phim.patience = 2;
    let mut long = short;
    long.phim.shorten = false;
    let (mut fewer, mut pushes) = (0, (0, 0));
    for k in [3, 32] {
        let scene = dense(k);
        let (with, states) = search(&scene, short, &sim);
        let (without, _) = search(&scene, long, &sim);
        pushes.0 += with.actions.len();
        pushes.1 += without.actions.len();
        fewer += usize::from(with.actions.len() < without.actions.len());
        let states = states.expect("a plan");
        assert_eq!(states.len(), with.actions.len(), "dense-{k:03}");
        let run = execute(&scene, &with.actions, &sim, &ExecuteParams::default());
        assert!(run.success, "dense-{k:03}: {:?}", run.failure);
        for (i, (got, want)) in run.states.iter().zip(&states).enumerate() {
            assert_eq!(got, want, "dense-{k:03} push {i}");
        }
    }
    assert!(
        fewer > 0 && pushes.0 < pushes.1,
        "no plan got shorter: {pushes:?}"
    );
}

#[test]
fn its_validation_replays_the_plan_phis_plus_makes_and_returns_it_when_the_tree_has_none() {
    // No iteration of the tree: the only plan to validate is the warm start's.
    let scene = dense(1);
    let sim = RapierSim::default();
    let mut s = PlanSettings {
        uncertainty: Uncertainty::new(0.005, 0.005).unwrap(),
        ..PlanSettings::default()
    };
    s.phim.iterations = 0;
    let warm = planner_by_name("phis+")
        .unwrap()
        .plan(&scene, &sim, &s)
        .unwrap();
    assert_eq!(warm.status, Status::Solved);
    let (plan, _) = search(&scene, s, &sim);
    assert_eq!(plan.actions, warm.actions);
    assert!(plan.probability.is_some_and(|p| p > 0.0));
    s.phim.seed_with_phis = false;
    let (cold, _) = search(&scene, s, &sim);
    assert!(cold.actions.is_empty(), "{:?}", cold.actions);
}
