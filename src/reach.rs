//! The final straight reach to the target, and the goal test every planner and
//! the executor share.

use glam::{DVec2, Vec2};
use parry2d::math::Pose;
use parry2d::query;
use parry2d::shape::{Ball, Capsule};

use crate::push::outside_on_line;
use crate::region::{path_region, path_region_with};
use crate::scene::{Config, Scene};
use crate::walls::{arm_clearance, arm_segment};

/// The reach as tip waypoints: from outside the shelf on the centre line of
/// Π(X) to the grasp point, one object radius short of the target's centre.
pub fn reach_path(scene: &Scene, config: &Config) -> Vec<DVec2> {
    let region = path_region(scene, config);
    let grasp = config.target - region.frame.heading() * scene.object_radius;
    vec![
        outside_on_line(scene, &region.frame, region.centre_y()),
        grasp,
    ]
}

/// True when the arm capsule at the end of the reach touches no obstacle and
/// no wall. The arm link trails back out of the shelf, so the final pose
/// covers every pose of the straight reach.
pub fn reach_is_clear(scene: &Scene, config: &Config) -> bool {
    let heading = path_region(scene, config).frame.heading();
    let grasp = reach_path(scene, config)[1];
    arm_clearance(scene, grasp, heading) >= 0.0 && reach_blockers(scene, config).is_empty()
}

/// The obstacles the arm capsule touches at the end of the straight reach
/// (checked with parry2d).
pub fn reach_blockers(scene: &Scene, config: &Config) -> Vec<usize> {
    let heading = path_region(scene, config).frame.heading();
    let grasp = reach_path(scene, config)[1];
    let (a, b) = arm_segment(scene, grasp, heading);
    let f = |v: DVec2| Vec2::new(v.x as f32, v.y as f32);
    let arm = Capsule::new(f(a), f(b), scene.arm.radius as f32);
    let disc = Ball::new(scene.object_radius as f32);
    (0..config.obstacles.len())
        .filter(|&i| {
            let pose = Pose::from_translation(f(config.obstacles[i]));
            query::intersection_test(&Pose::IDENTITY, &arm, &pose, &disc)
                .is_ok_and(|hit| hit.intersecting)
        })
        .collect()
}

/// The goal: Π(X) is empty and the straight reach is collision-free.
pub fn is_goal(scene: &Scene, config: &Config) -> bool {
    is_goal_with(scene, config, 0.0)
}

/// The goal with Π(X) widened by `clearance` ([`path_region_with`]).
pub fn is_goal_with(scene: &Scene, config: &Config, clearance: f64) -> bool {
    path_region_with(scene, config, clearance)
        .obstacles
        .is_empty()
        && reach_is_clear(scene, config)
}

/// The arm's start: outside the shelf on the initial centre line.
pub fn home(scene: &Scene) -> DVec2 {
    reach_path(scene, &scene.config())[0]
}
