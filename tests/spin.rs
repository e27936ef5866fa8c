//! Discs that may spin (`PhysicsParams::disc_spin`, rapier2d's default): a
//! disc hit off-centre by the arm's rounded tip slides off it on every 2D
//! model, spinning or not; the kernel, whose discs carry no heading, lets a
//! spinning disc roll along the arm where a fixed one is dragged, and still
//! flags the jams and moves the obstacles that spinning rapier2d does on the
//! suite's candidate pushes.
use crate::common;

use common::scene;
use glam::DVec2;
use phpush::scene::{Config, Scene};
use phpush::sim::PhysicsDraw;
use phpush::sim::{Job, Outcome, PhysicsParams, QuasiStaticSim, RapierSim, Simulator};

fn fixed_headings() -> RapierSim {
    RapierSim::new(PhysicsParams {
        disc_spin: false,
        ..PhysicsParams::default()
    })
}

/// A nominal push with the arm's link along +x.
fn push_along_x<'a>(scene: &'a Scene, start: &'a Config, path: &'a [DVec2]) -> Job<'a> {
    Job {
        scene,
        start,
        path,
        heading: DVec2::X,
        physics: PhysicsDraw::NOMINAL,
        grasp: None,
    }
}

/// One disc at (0.3, 0.3), the arm's tip driven 0.2 m along +x from
/// x = 0.1 at lateral offset `offset` from the disc's centre.
fn hit(sim: &dyn Simulator, offset: f64) -> (Scene, Outcome) {
    let s = scene([0.55, 0.3], &[[0.3, 0.3]]);
    let start = s.config();
    let y = 0.3 + offset;
    let path = [DVec2::new(0.1, y), DVec2::new(0.3, y)];
    let job = push_along_x(&s, &start, &path);
    let out = sim.run(&[job]).unwrap().remove(0);
    (s, out)
}

#[test]
fn a_disc_hit_off_centre_slides_off_the_tip_and_one_hit_square_is_carried() {
    let sims: [(&str, Box<dyn Simulator>); 3] = [
        ("rapier2d", Box::new(RapierSim::default())),
        ("rapier2d, fixed headings", Box::new(fixed_headings())),
        ("kernel model", Box::new(QuasiStaticSim::default())),
    ];
    for (name, sim) in &sims {
        let (s, square) = hit(sim.as_ref(), 0.0);
        let moved = square.end.obstacles[0] - DVec2::new(0.3, 0.3);
        assert!(!square.jammed, "{name}");
        // Hit square, the disc goes straight ahead with the tip.
        assert!(moved.x > 0.05 && moved.y.abs() < 0.005, "{name}: {moved}");
        // Hit with the contact normal 53° off the push (tan 53° = 1.3, far
        // outside the friction cone of μ = 0.3): it slides off to the side,
        // about the 0.2·contact it takes to clear the link, and the tip goes
        // past it.
        let contact = s.arm.radius + s.object_radius;
        let (_, glancing) = hit(sim.as_ref(), 0.8 * contact);
        let moved = glancing.end.obstacles[0] - DVec2::new(0.3, 0.3);
        assert!(
            moved.y < -0.15 * contact && moved.x < 0.05,
            "{name}: a glancing hit moved the disc by {moved}"
        );
    }
}

/// How far the kernel's disc at (0.3, 0.3) moves along the arm when the
/// arm's side, beside it, pushes it 3 cm across while sliding 0.6 cm along
/// its length: inside the friction cone (0.2 against μ = 0.3), so the
/// contact sticks.
fn dragged(params: PhysicsParams) -> (f64, f64) {
    let s = scene([0.55, 0.55], &[[0.3, 0.3]]);
    let start = s.config();
    let y = 0.3 + s.arm.radius + s.object_radius + 0.001;
    let path = [DVec2::new(0.45, y), DVec2::new(0.456, y - 0.03)];
    let job = push_along_x(&s, &start, &path);
    let out = QuasiStaticSim { params }.rollout(&job);
    assert!(!out.jammed);
    let moved = out.end.obstacles[0] - DVec2::new(0.3, 0.3);
    (moved.x, -moved.y)
}

#[test]
fn a_spinning_disc_rolls_along_the_arm_where_a_fixed_one_is_dragged() {
    let spun = PhysicsParams::default();
    let (along, across) = dragged(spun);
    let (fixed_along, fixed_across) = dragged(PhysicsParams {
        disc_spin: false,
        ..spun
    });
    // Pushed across by about the 2.9 cm of overlap either way.
    assert!(
        across > 0.025 && fixed_across > 0.025,
        "{across} {fixed_across}"
    );
    // Sticking, a disc that cannot turn goes along with the arm: 0.2 of
    // its push across.
    assert!(
        (fixed_along / fixed_across - 0.2).abs() < 0.03,
        "{fixed_along} along, {fixed_across} across"
    );
    // One that turns goes along by the share its spin leaves.
    let share = spun.centre_slip();
    assert!(share > 0.2 && share < 0.5, "{share}");
    assert!(
        (along / across - 0.2 * share).abs() < 0.03,
        "{along} along, {across} across, for a share of {share}"
    );
}

#[test]
fn the_kernel_agrees_with_spinning_discs_on_the_suite() {
    let jobs = common::suite_jobs();
    let kernel = common::suite_exact();
    let spun = common::suite_rapier();
    let same_jam = kernel
        .iter()
        .zip(spun)
        .filter(|(a, b)| a.jammed == b.jammed)
        .count();
    let same_out = jobs
        .iter()
        .zip(kernel.iter().zip(spun))
        .filter(|(job, (a, b))| {
            let region = phpush::region::path_region(job.scene, job.start);
            let out = |o: &Outcome| -> Vec<bool> {
                region
                    .obstacles
                    .iter()
                    .map(|&i| !region.contains(o.end.obstacles[i]))
                    .collect()
            };
            out(a) == out(b)
        })
        .count();
    let n = jobs.len() as f64;
    println!(
        "{} root pushes, kernel model against spinning rapier2d: the same jam flag on {:.1}%, the same obstacles out of Π on {:.1}%",
        jobs.len(),
        100.0 * same_jam as f64 / n,
        100.0 * same_out as f64 / n
    );
    assert!(same_jam as f64 >= 0.9 * n, "jam flags: {same_jam} of {n}");
    assert!(
        same_out as f64 >= 0.9 * n,
        "obstacles out: {same_out} of {n}"
    );
    // Spinning changes what rapier2d does on some pushes, or the option
    // would be doing nothing.
    let fixed = fixed_headings().run(&jobs).unwrap();
    assert!(fixed.iter().zip(spun).any(|(a, b)| a.end != b.end));
}
