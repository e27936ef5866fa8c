//! Jams: a rigid arm cannot pass through a cylinder pinned against a wall or
//! other cylinders. Both 2D backends flag them, and flag the same pushes.
use crate::common;

use common::scene;
use glam::DVec2;
use phpush::scene::Scene;
use phpush::sim::PhysicsDraw;
use phpush::sim::{Job, QuasiStaticSim, RapierSim};

/// One disc 1 cm off the N wall, swept north by the arm inserted beside it to
/// a lateral end `end_y`.
fn wall_sweep(end_y: f64) -> (Scene, Vec<DVec2>) {
    let s = scene([0.5, 0.3], &[[0.25, 0.56]]);
    let path = vec![
        DVec2::new(-0.05, 0.3),
        DVec2::new(-0.05, 0.45),
        DVec2::new(0.3, 0.45),
        DVec2::new(0.3, end_y),
        DVec2::new(-0.05, end_y),
    ];
    (s, path)
}

fn both(s: &Scene, path: &[DVec2]) -> [bool; 2] {
    let start = s.config();
    let job = Job {
        scene: s,
        start: &start,
        path,
        heading: DVec2::X,
        physics: PhysicsDraw::NOMINAL,
        grasp: None,
    };
    [
        QuasiStaticSim::default().rollout(&job).jammed,
        RapierSim::default().rollout(&job).jammed,
    ]
}

#[test]
fn a_disc_swept_flush_against_a_wall_jams_on_both_backends() {
    // The capsule ends 1 mm off the wall: no room for a 6 cm disc.
    let (s, path) = wall_sweep(0.6 - 0.041);
    assert_eq!(both(&s, &path), [true, true]);
}

#[test]
fn a_disc_swept_with_room_to_spare_does_not_jam() {
    // The capsule ends a disc's width and 5 mm off the wall.
    let (s, path) = wall_sweep(0.6 - 0.04 - 0.06 - 0.005);
    assert_eq!(both(&s, &path), [false, false]);
}

#[test]
fn kernel_model_and_rapier_flag_the_same_jams_on_the_suite() {
    let (q, r) = (common::suite_exact(), common::suite_rapier());
    let jams = |o: &[phpush::sim::Outcome]| o.iter().filter(|o| o.jammed).count();
    let agree = q
        .iter()
        .zip(r)
        .filter(|(a, b)| a.jammed == b.jammed)
        .count();
    let rate = agree as f64 / q.len() as f64;
    println!(
        "{} root pushes: kernel model jams {}, rapier {}, same flag on {:.1}%",
        q.len(),
        jams(q),
        jams(r),
        100.0 * rate
    );
    assert!(jams(r) > 0, "the suite's candidates include jams");
    assert!(rate >= 0.9, "jam flags agree on {rate}");
}

/// The deepest any obstacle of `cfg` sits inside the arm capsule with its
/// tip at `tip` (m).
fn capsule_overlap(s: &Scene, cfg: &phpush::scene::Config, tip: DVec2, heading: DVec2) -> f64 {
    let (a, b) = phpush::walls::arm_segment(s, tip, heading);
    cfg.obstacles
        .iter()
        .map(|&p| s.arm.radius + s.object_radius - phpush::walls::point_segment_distance(p, a, b))
        .fold(0.0, f64::max)
}

#[test]
fn no_successful_plan_ends_a_sweep_inside_a_cylinder() {
    use phpush::execute::{ExecuteParams, execute};
    use phpush::planner::{PLANNERS, PlanSettings, planner_by_name};
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let scenes = common::shared_suite();
    let jam = phpush::sim::PhysicsParams::default().jam_depth;
    let (stalls, pushes) = (AtomicUsize::new(0), AtomicUsize::new(0));
    // Without noise rphia and rphis plan exactly what phia+ and phis+ plan
    // (tests/robust.rs checks it), so they would repeat those plans here.
    // Each other planner is checked on every third scene, in turn, so every
    // scene is checked with a third of the planners and every planner on a
    // third of the scenes: the rest would check the same primitives on more
    // scenes, at three times the time.
    // PHIM plans the nominal, as the others do, in a short search, on every
    // sixteenth scene: its pushes come from the phis+ generator checked here,
    // and its full search under its 5 mm model noise costs minutes on the
    // suite (its plans under noise are judged in tests/phim.rs and
    // BENCHMARKS.md).
    let checked = |i: usize, k: usize| match PLANNERS[i].name {
        "rphia" | "rphis" => false,
        "phim" => k.is_multiple_of(16),
        _ => k % 3 == i % 3,
    };
    let pairs: Vec<(&Scene, &str)> = scenes
        .iter()
        .enumerate()
        .flat_map(|(k, s)| {
            (0..PLANNERS.len())
                .filter(move |&i| checked(i, k))
                .map(move |i| (s, PLANNERS[i].name))
        })
        .collect();
    let mut settings = PlanSettings::default();
    settings.phim.noise_floor = 0.0;
    settings.phim.iterations = 8;
    settings.phim.patience = 2;
    for (i, p) in PLANNERS.iter().map(|p| &p.name).enumerate() {
        if *p != "phim" {
            let at: Vec<usize> = (0..scenes.len()).filter(|&k| checked(i, k)).collect();
            common::suite_plans(p, &at);
        }
    }
    let found: Vec<(String, f64)> = pairs
        .par_iter()
        .flat_map(|&(s, name)| {
            let own;
            let plan = if name == "phim" {
                own = planner_by_name(name)
                    .unwrap()
                    .plan(s, &RapierSim::default(), &settings)
                    .unwrap();
                &own
            } else {
                common::suite_plan(name, &s.name)
            };
            if plan.actions.is_empty() {
                // No sweep to check.
                return Vec::new();
            }
            let reference = phpush::sim::Rapier3dSim::default();
            let exec = execute(s, &plan.actions, &reference, &ExecuteParams::default());
            if !exec.success {
                return Vec::new();
            }
            plan.actions
                .iter()
                .zip(&exec.outcomes)
                .filter(|(_, o)| {
                    stalls.fetch_add(usize::from(o.stalled), Ordering::Relaxed);
                    pushes.fetch_add(1, Ordering::Relaxed);
                    // A stalled arm backed off before the sweep's end.
                    !o.stalled
                })
                .map(|(a, o)| (a, &o.end))
                .filter_map(|(a, cfg)| {
                    let end = a.waypoints[a.waypoints.len().checked_sub(2)?];
                    let depth = capsule_overlap(s, cfg, end, a.heading);
                    (depth > jam)
                        .then(|| (format!("{name} on {} ({:?})", s.name, a.primitive), depth))
                })
                .collect()
        })
        .collect();
    println!(
        "{} pushes of successful plans judged in 3D, {} of them stalled",
        pushes.into_inner(),
        stalls.into_inner()
    );
    assert!(
        found.is_empty(),
        "{} successful pushes end inside a cylinder, e.g. {:?}",
        found.len(),
        found.first()
    );
}
