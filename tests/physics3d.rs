//! The 3D evaluator: sliding, toppling, falling off the open edge, and the
//! force-limited arm.
use crate::common;

use common::scene;
use glam::DVec2;
use phpush::scene::Scene;
use phpush::sim::{Job, PhysicsParams, Rapier3dSim};

/// A straight push along +x at the disc's y, from outside the shelf to `to_x`.
fn push_x(s: &Scene, y: f64, to_x: f64) -> phpush::sim::Outcome {
    let start = s.config();
    let path = vec![
        DVec2::new(-0.05, y),
        DVec2::new(to_x, y),
        DVec2::new(-0.05, y),
    ];
    let job = Job {
        scene: s,
        start: &start,
        path: &path,
        heading: DVec2::X,
    };
    Rapier3dSim::default().rollout(&job)
}

#[test]
fn a_cylinder_pushed_at_half_height_slides_and_stays_upright() {
    let s = scene([0.55, 0.1], &[[0.2, 0.3]]);
    let out = push_x(&s, 0.3, 0.35);
    let end = out.end.obstacles[0];
    println!("slid to {end} ({out:?})");
    assert!(end.x > 0.2 + 0.05, "it slid forward: {end}");
    assert!((end.y - 0.3).abs() < 0.01, "straight ahead: {end}");
    assert!(!out.toppled && !out.stalled && !out.broke_rule());
}

#[test]
fn a_cylinder_pushed_near_its_top_with_high_friction_topples() {
    let mut s = scene([0.55, 0.1], &[[0.2, 0.3]]);
    // μ·z > r: 0.9 · 0.09 > 0.03 tips it over instead of sliding.
    s.arm.push_height = Some(0.09);
    s.arm.radius = 0.01;
    let params = PhysicsParams {
        floor_friction: 0.9,
        ..PhysicsParams::default()
    };
    let start = s.config();
    let path = vec![
        DVec2::new(-0.05, 0.3),
        DVec2::new(0.35, 0.3),
        DVec2::new(-0.05, 0.3),
    ];
    let job = Job {
        scene: &s,
        start: &start,
        path: &path,
        heading: DVec2::X,
    };
    let out = Rapier3dSim::new(params).rollout(&job);
    println!("{out:?}");
    assert!(out.toppled, "it toppled");
    assert_eq!(out.failure(), Some("a cylinder toppled"));
}

#[test]
fn a_cylinder_past_the_open_edge_falls() {
    // Its centre 1 cm past the edge, over no floor; the arm stays out.
    let s = scene([0.55, 0.1], &[[0.2, 0.3]]);
    let mut start = s.config();
    start.obstacles[0] = DVec2::new(-0.01, 0.3);
    let path = vec![DVec2::new(-0.05, 0.1), DVec2::new(-0.05, 0.12)];
    let job = Job {
        scene: &s,
        start: &start,
        path: &path,
        heading: DVec2::X,
    };
    let out = Rapier3dSim::default().rollout(&job);
    assert!(out.fell, "it fell: {out:?}");
    assert_eq!(out.failure(), Some("a cylinder fell off the shelf"));
    // On the shelf, the same cylinder stands.
    let mut on_shelf = s.config();
    on_shelf.obstacles[0] = DVec2::new(0.04, 0.3);
    let job = Job {
        start: &on_shelf,
        ..job
    };
    assert!(!Rapier3dSim::default().rollout(&job).fell);
}

#[test]
fn a_force_limited_arm_stalls_at_a_cylinder_pinned_to_the_wall() {
    // The disc stands against the back wall; the arm pushes straight at it.
    let s = scene([0.3, 0.1], &[[0.57, 0.4]]);
    let out = push_x(&s, 0.4, 0.6 - 0.041);
    println!("{out:?}");
    assert!(out.stalled, "the arm stalled");
    let end = out.end.obstacles[0];
    assert!(
        end.distance(DVec2::new(0.57, 0.4)) < 0.01,
        "not crushed: {end}"
    );
}
