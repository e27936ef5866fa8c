//! The kernel's model against the 3D evaluator that judges its plans: a
//! cylinder pushed at mid-height bears on its leading edge
//! (`PhysicsParams::lead_load`), so the arm's rounded tip carries it about
//! as far as the 3D evaluator does, and on the suite's root pushes the
//! kernel leaves the same obstacles in Π(X) as 3D about as often as
//! rapier2d does, and flags no more jams that 3D passes.
use std::sync::OnceLock;

use crate::common;

use common::scene;
use glam::DVec2;
use phpush::region::path_region;
use phpush::sim::{
    Evaluator, Job, Outcome, PhysicsDraw, PhysicsParams, QuasiStaticSim, Rapier3dSim,
};

/// How far along the push (m) one disc ends when the arm's tip meets it
/// `offset` × (arm radius + r) off its axis and goes on 15 cm past it.
fn carried(offset: f64, run: impl Fn(&Job) -> Outcome) -> f64 {
    let mut s = scene([0.5, 0.05], &[[0.15, 0.3]]);
    let reach = s.arm.radius + s.object_radius;
    s.obstacles[0][1] += offset * reach;
    let start = s.config();
    let path = [
        DVec2::new(-0.05, 0.3),
        DVec2::new(0.3, 0.3),
        DVec2::new(-0.05, 0.3),
    ];
    let job = Job {
        scene: &s,
        start: &start,
        path: &path,
        heading: DVec2::X,
        physics: PhysicsDraw::NOMINAL,
        grasp: None,
    };
    run(&job).end.obstacles[0].x - start.obstacles[0].x
}

#[test]
fn the_tip_carries_a_disc_on_its_flank_about_as_far_as_in_3d() {
    let level = QuasiStaticSim {
        params: PhysicsParams {
            lead_load: 0.0,
            ..PhysicsParams::default()
        },
    };
    for offset in [0.3, 0.5, 0.7] {
        let three = carried(offset, |j| Rapier3dSim::default().replay(j));
        let kernel = carried(offset, |j| QuasiStaticSim::default().rollout(j));
        let flat = carried(offset, |j| level.rollout(j));
        println!("offset {offset}: 3D {three:.4}, kernel {kernel:.4}, level load {flat:.4} m");
        assert!(
            (kernel - three).abs() < (flat - three).abs(),
            "at {offset}: the leading-edge load takes the kernel from {flat} to {kernel} m, 3D {three} m"
        );
        assert!(
            (kernel - three).abs() <= 0.15 * three,
            "at {offset}: the kernel carries the disc {kernel} m, 3D {three} m"
        );
    }
}

/// The 3D evaluator on the suite's root pushes, run once.
fn suite_3d() -> &'static [Outcome] {
    static THREE: OnceLock<Vec<Outcome>> = OnceLock::new();
    THREE.get_or_init(|| {
        use rayon::prelude::*;
        common::suite_jobs()
            .par_iter()
            .map(|j| Rapier3dSim::default().replay(j))
            .collect()
    })
}

fn flagged_3d(o: &Outcome) -> bool {
    o.stalled || o.jammed || o.toppled || o.fell
}

/// The suite's root pushes a 2D model jams that 3D passes, and those 3D
/// flags that it does not jam.
fn jam_errors(two: &[Outcome]) -> (usize, usize) {
    let pairs = || two.iter().zip(suite_3d());
    let false_jams = pairs().filter(|(a, b)| a.jammed && !flagged_3d(b)).count();
    let missed = pairs().filter(|(a, b)| !a.jammed && flagged_3d(b)).count();
    (false_jams, missed)
}

/// The share of the suite's root pushes that neither model flags on which
/// a 2D model leaves the same obstacles in Π(X) as 3D.
fn same_region(two: &[Outcome]) -> (f64, usize) {
    let three = suite_3d();
    let (mut same, mut n) = (0, 0);
    for ((c, a), b) in common::suite_candidates().iter().zip(two).zip(three) {
        if a.jammed || flagged_3d(b) {
            continue;
        }
        n += 1;
        same += usize::from(
            path_region(c.scene, &a.end).obstacles == path_region(c.scene, &b.end).obstacles,
        );
    }
    (same as f64 / n.max(1) as f64, n)
}

#[test]
fn the_kernel_keeps_the_path_regions_obstacles_as_often_as_rapier2d() {
    let (kernel, kn) = same_region(common::suite_exact());
    let (rapier, rn) = same_region(common::suite_rapier());
    println!("same Π(X) as 3D: kernel {kernel:.4} of {kn}, rapier2d {rapier:.4} of {rn}");
    assert!(kn > 500 && rn > 500, "{kn} and {rn} unflagged pushes");
    assert!(
        kernel >= rapier - 0.01,
        "the kernel keeps 3D's Π(X) obstacles on {kernel} of its unflagged pushes, rapier2d on {rapier}"
    );
}

#[test]
fn the_kernel_jams_no_more_pushes_that_3d_passes_than_rapier2d() {
    // A wedge the grip holds is tested again with Coulomb's μ; judged by the
    // grip alone the kernel flagged several times rapier2d's false jams.
    let (kernel, kernel_missed) = jam_errors(common::suite_exact());
    let (rapier, rapier_missed) = jam_errors(common::suite_rapier());
    println!(
        "jams 3D passes: kernel {kernel}, rapier2d {rapier}; 3D flags missed: kernel {kernel_missed}, rapier2d {rapier_missed}"
    );
    assert!(
        kernel <= rapier,
        "the kernel jams {kernel} pushes 3D passes, rapier2d {rapier}"
    );
    assert!(
        kernel + kernel_missed <= rapier + rapier_missed,
        "the kernel's jam flags differ from 3D's on {} pushes, rapier2d's on {}",
        kernel + kernel_missed,
        rapier + rapier_missed
    );
}
