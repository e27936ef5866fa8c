//! The 3D evaluator: sliding, toppling, falling off the open edge, and the
//! force-limited arm.
use crate::common;

use common::scene;
use glam::DVec2;
use phpush::rules::Failure;
use phpush::scene::{Config, Scene};
use phpush::sim::PhysicsDraw;
use phpush::sim::{Job, PhysicsParams, Rapier3dSim};

/// A job whose arm points along +x.
fn x_job<'a>(s: &'a Scene, start: &'a Config, path: &'a [DVec2]) -> Job<'a> {
    Job {
        scene: s,
        start,
        path,
        heading: DVec2::X,
        physics: PhysicsDraw::NOMINAL,
        grasp: None,
    }
}

/// A straight push along +x at the disc's y, from outside the shelf to `to_x`.
fn push_x(s: &Scene, y: f64, to_x: f64) -> phpush::sim::Outcome {
    let start = s.config();
    let path = vec![
        DVec2::new(-0.05, y),
        DVec2::new(to_x, y),
        DVec2::new(-0.05, y),
    ];
    let job = x_job(s, &start, &path);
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
    let job = x_job(&s, &start, &path);
    let out = Rapier3dSim::new(params).rollout(&job);
    println!("{out:?}");
    assert!(out.toppled, "it toppled");
    assert_eq!(
        out.failure().map(Failure::as_str),
        Some("a cylinder toppled")
    );
}

#[test]
fn a_cylinder_past_the_open_edge_falls() {
    // Its centre 1 cm past the edge, over no floor; the arm stays out.
    let s = scene([0.55, 0.1], &[[0.2, 0.3]]);
    let mut start = s.config();
    start.obstacles[0] = DVec2::new(-0.01, 0.3);
    let path = vec![DVec2::new(-0.05, 0.1), DVec2::new(-0.05, 0.12)];
    let job = x_job(&s, &start, &path);
    let out = Rapier3dSim::default().rollout(&job);
    assert!(out.fell, "it fell: {out:?}");
    assert_eq!(
        out.failure().map(Failure::as_str),
        Some("a cylinder fell off the shelf")
    );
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

/// The evaluator at time step `dt`.
fn at_step(dt: f64) -> Rapier3dSim {
    Rapier3dSim::new(PhysicsParams {
        eval_dt: dt,
        ..PhysicsParams::default()
    })
}

const STEPS: [f64; 3] = [1.0 / 60.0, 1.0 / 240.0, 1.0 / 500.0];

#[test]
fn the_stall_does_not_depend_on_the_step() {
    // Pinned to the back wall: a stall at every step.
    let s = scene([0.3, 0.1], &[[0.57, 0.4]]);
    let start = s.config();
    let path = vec![
        DVec2::new(-0.05, 0.4),
        DVec2::new(0.6 - 0.041, 0.4),
        DVec2::new(-0.05, 0.4),
    ];
    let pinned = x_job(&s, &start, &path);
    // Five cylinders in a row, pushed along it over open floor: about 5 N
    // of sliding friction, no stall at any step.
    let row = scene(
        [0.55, 0.1],
        &[
            [0.1, 0.3],
            [0.16, 0.3],
            [0.22, 0.3],
            [0.28, 0.3],
            [0.34, 0.3],
        ],
    );
    let row_start = row.config();
    let row_path = vec![DVec2::new(-0.05, 0.3), DVec2::new(0.15, 0.3)];
    let pushed = x_job(&row, &row_start, &row_path);
    for dt in STEPS {
        let sim = at_step(dt);
        assert!(sim.rollout(&pinned).stalled, "pinned, 1/{:.0} s", 1.0 / dt);
        let out = sim.rollout(&pushed);
        assert!(!out.stalled, "a steady push, 1/{:.0} s: {out:?}", 1.0 / dt);
        assert!(
            out.end.obstacles[4].x > 0.34 + 0.04,
            "the row slid: {out:?}"
        );
    }
}

#[test]
fn a_cylinder_beyond_the_rounded_tip_slides_off_it() {
    // The arm sweeps towards -y with its tip's centre at x = 0.3; the
    // cylinder's centre is 3 cm further in, where the tip's surface leans
    // 25° from the sweep, past the friction cone's 17° (μ = 0.3): it slides
    // off along the tip and is left behind, not carried across.
    let s = scene([0.55, 0.55], &[[0.33, 0.3]]);
    let start = s.config();
    let path = vec![
        DVec2::new(-0.05, 0.4),
        DVec2::new(0.3, 0.4),
        DVec2::new(0.3, 0.1),
        DVec2::new(-0.05, 0.1),
    ];
    let job = x_job(&s, &start, &path);
    for dt in STEPS {
        let out = at_step(dt).rollout(&job);
        let end = out.end.obstacles[0];
        println!("1/{:.0} s: {end}", 1.0 / dt);
        // Off the tip: its centre an arm radius plus its own past the tip's.
        assert!(end.x > 0.3 + 0.07 - 0.002, "it slid off the tip: {end}");
        assert!(
            end.y > 0.1 + 0.07 + 0.02,
            "it was not carried to the sweep's end: {end}"
        );
    }
}

#[test]
fn group_pushes_end_near_where_an_independent_engine_ends_them() {
    // MuJoCo's end states for phis+' papallas plans, one line a plan:
    // `python benches/crosscheck_mujoco.py` on those result lines
    // (benches/crosscheck.sh). The reference need not match another
    // engine exactly, but its group pushes must not part from it by
    // centimetres, as rapier's default twist friction made them do.
    let text = include_str!("data/mujoco_papallas.jsonl");
    let sim = Rapier3dSim::default();
    let mut gaps = Vec::new();
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let s =
            phpush::scene::load_scene(std::path::Path::new(v["scene"].as_str().unwrap())).unwrap();
        let point =
            |p: &serde_json::Value| DVec2::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
        let mut cfg = s.config();
        let mut gap: f64 = 0.0;
        for (a, theirs) in v["actions"]
            .as_array()
            .unwrap()
            .iter()
            .zip(v["mujoco"].as_array().unwrap())
        {
            let path: Vec<DVec2> = a["waypoints"]
                .as_array()
                .unwrap()
                .iter()
                .map(point)
                .collect();
            let job = Job {
                scene: &s,
                start: &cfg,
                path: &path,
                heading: point(&a["heading"]),
                physics: PhysicsDraw::NOMINAL,
                grasp: None,
            };
            let out = sim.rollout(&job);
            let their_obstacles = theirs["obstacles"].as_array().unwrap();
            for (ours, t) in out.end.obstacles.iter().zip(their_obstacles) {
                gap = gap.max(ours.distance(point(t)));
            }
            gap = gap.max(out.end.target.distance(point(&theirs["target"])));
            cfg = out.end;
        }
        println!(
            "{}: largest cylinder gap {:.1} mm",
            v["scene"],
            1000.0 * gap
        );
        gaps.push(gap);
    }
    gaps.sort_by(f64::total_cmp);
    let median = gaps[gaps.len() / 2];
    assert!(
        median < 0.03,
        "median plan's largest gap {:.1} mm",
        1000.0 * median
    );
}
