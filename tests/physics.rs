//! The rapier backend: pushes do what a push should, rest stays rest, walls hold,
//! and results do not depend on the thread count.
use crate::common;

use common::scene;
use glam::DVec2;
use phpush::push::paper_push;
use phpush::region::path_region;
use phpush::scene::{Config, Scene, load_scene, scene_files};
use phpush::sim::PhysicsDraw;
use phpush::sim::{Job, Outcome, RapierSim, Simulator};

/// The paper push of a scene's root: its start, waypoints and heading.
struct Case<'a> {
    scene: &'a Scene,
    start: Config,
    path: Vec<DVec2>,
    heading: DVec2,
}

fn paper_case(s: &Scene) -> Case<'_> {
    let start = s.config();
    let region = path_region(s, &start);
    let push = paper_push(s, &start, &region, None).expect("a blocker");
    Case {
        scene: s,
        start,
        path: push.waypoints,
        heading: region.frame.heading(),
    }
}

impl Case<'_> {
    fn job(&self) -> Job<'_> {
        Job {
            scene: self.scene,
            start: &self.start,
            path: &self.path,
            heading: self.heading,
            physics: PhysicsDraw::NOMINAL,
            grasp: None,
        }
    }
}

fn run(s: &Scene) -> Outcome {
    RapierSim::default()
        .run(&[paper_case(s).job()])
        .unwrap()
        .remove(0)
}

#[test]
fn lone_disc_is_swept_out_of_the_corridor() {
    let s = scene([0.5, 0.3], &[[0.25, 0.31]]);
    let out = run(&s);
    assert_eq!(out.moved, vec![0]);
    assert!(!out.broke_rule());
    let region = path_region(&s, &out.end);
    assert!(
        region.obstacles.is_empty(),
        "ended at {}",
        out.end.obstacles[0]
    );
    assert!(out.end.target.distance(DVec2::new(0.5, 0.3)) < 1e-3);
}

#[test]
fn three_touching_discs_all_leave_the_corridor() {
    let s = scene([0.5, 0.3], &[[0.25, 0.27], [0.25, 0.33], [0.302, 0.30]]);
    let out = run(&s);
    assert_eq!(out.moved, vec![0, 1, 2]);
    let region = path_region(&s, &out.end);
    assert!(
        region.obstacles.is_empty(),
        "left in Π: {:?}",
        region.obstacles
    );
}

#[test]
fn discs_at_rest_stay_at_rest() {
    // The arm sweeps one disc; the others are far from its path.
    let s = scene([0.5, 0.3], &[[0.25, 0.31], [0.5, 0.1], [0.55, 0.5]]);
    let out = run(&s);
    assert_eq!(out.moved, vec![0]);
    for i in [1, 2] {
        assert_eq!(out.end.obstacles[i], s.config().obstacles[i]);
    }
}

#[test]
fn walls_hold_on_every_paper_push_of_the_suite() {
    let sim = RapierSim::default();
    let scenes: Vec<Scene> = scene_files(&["scenes/papallas".into(), "scenes/fig1".into()])
        .unwrap()
        .iter()
        .map(|f| load_scene(f).unwrap())
        .collect();
    let cases: Vec<Case> = scenes.iter().map(paper_case).collect();
    let jobs: Vec<Job> = cases.iter().map(Case::job).collect();
    for (job, out) in jobs.iter().zip(sim.run(&jobs).unwrap()) {
        assert!(!out.arm_hit_wall && !out.non_finite);
        let (r, s) = (job.scene.object_radius, job.scene);
        // A jammed push stops at the step whose contact depth passed
        // jam_depth, read one arm step after it happened.
        let p = phpush::sim::PhysicsParams::default();
        let allowed = if out.jammed {
            p.jam_depth + s.arm.speed * p.dt
        } else {
            1e-3
        };
        for p in std::iter::once(&out.end.target).chain(&out.end.obstacles) {
            let depth = [r - p.y, p.y + r - s.shelf.width, p.x + r - s.shelf.depth];
            let worst = depth.into_iter().fold(f64::MIN, f64::max);
            assert!(
                worst < allowed,
                "{}: a disc is {:.2} mm into a wall",
                s.name,
                worst * 1e3
            );
        }
    }
}

#[test]
fn identical_for_one_and_two_threads() {
    let scenes: Vec<Scene> = scene_files(&["scenes/random".into()])
        .unwrap()
        .iter()
        .take(8)
        .map(|f| load_scene(f).unwrap())
        .collect();
    let cases: Vec<Case> = scenes.iter().map(paper_case).collect();
    let jobs: Vec<Job> = cases.iter().map(Case::job).collect();
    let sim = RapierSim::default();
    let with = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| sim.run(&jobs).unwrap())
    };
    assert_eq!(with(1), with(2));
}
