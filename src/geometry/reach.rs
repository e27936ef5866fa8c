//! The final straight reach to the target, and the goal test every planner
//! and the executor share, each through one [`Corridor`].

use glam::DVec2;

use super::Corridor;
use crate::scene::{Config, Scene};

/// The reach as tip waypoints ([`Corridor::reach`]).
pub fn reach_path(scene: &Scene, config: &Config) -> Vec<DVec2> {
    Corridor::new(scene, config).reach.to_vec()
}

/// True when the end of the straight reach touches no obstacle and no wall
/// ([`Corridor::reach_is_clear`]).
pub fn reach_is_clear(scene: &Scene, config: &Config) -> bool {
    Corridor::new(scene, config).reach_is_clear()
}

/// The obstacles the arm capsule touches at the end of the straight reach
/// ([`Corridor::reach_blockers`]).
pub fn reach_blockers(scene: &Scene, config: &Config) -> Vec<usize> {
    Corridor::new(scene, config).reach_blockers().to_vec()
}

/// The goal: Π(X) is empty and the straight reach is collision-free.
pub fn is_goal(scene: &Scene, config: &Config) -> bool {
    is_goal_with(scene, config, 0.0)
}

/// The goal with Π(X) widened by `clearance`
/// ([`super::region::path_region_with`], [`Corridor::blocked`]).
pub fn is_goal_with(scene: &Scene, config: &Config, clearance: f64) -> bool {
    Corridor::new(scene, config).blocked(clearance).is_none()
}

/// The arm's start: outside the shelf on the initial centre line.
pub fn home(scene: &Scene) -> DVec2 {
    Corridor::new(scene, &scene.config()).reach[0]
}
