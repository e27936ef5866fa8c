//! The bound that spares PHIS the pushes a goal already beats: the least
//! arm path left from a node to any goal.

use super::*;

/// The least arm path from a point to any goal below the root. The rest of
/// the path ends at the grasp point, one radius short of the target, with
/// the straight reach from outside the shelf (x = [`outside_x`]). A push
/// that moves the target more than [`crate::rules::Rules::max_target_shift`]
/// from the scene's pose breaks a rule, and a particle that nothing moved
/// keeps its drawn pose, so no nominal (a mean of particles) has its
/// target further from the scene's. Once a search has a goal, a push whose
/// path plus this floor already costs as much cannot lead to a better one:
/// branch and bound, the same answer with fewer rollouts.
#[derive(Clone, Copy, Debug)]
pub(super) struct ReachFloor {
    /// The least length of the straight reach (m).
    reach: f64,
    /// The target's pose in the scene.
    target: DVec2,
    /// How far the grasp point can be from it (m).
    slack: f64,
}

impl ReachFloor {
    pub(super) fn new(scene: &Scene, settings: &PlanSettings, root: &Belief) -> Self {
        let target = scene.config().target;
        let shift = settings.rules.max_target_shift;
        let drawn = root.alive.iter().map(|c| c.target);
        let nearest_x = drawn.clone().map(|t| t.x).fold(target.x - shift, f64::min);
        let furthest = drawn.map(|t| t.distance(target)).fold(shift, f64::max);
        ReachFloor {
            reach: (nearest_x - scene.object_radius - outside_x(scene)).max(0.0),
            target,
            slack: furthest + scene.object_radius,
        }
    }

    /// From an arm at `at`: no shorter than the straight line to the grasp
    /// point, nor than the reach.
    pub(super) fn from(&self, at: DVec2) -> f64 {
        self.reach.max(at.distance(self.target) - self.slack)
    }
}

impl PhisSearch<'_> {
    pub(super) fn beaten(&self, cost: f64) -> bool {
        self.best.is_some_and(|b| cost >= b.rating.cost)
    }

    /// No goal reached over an arm path of `path` so far, ending at `at`,
    /// can beat the best: it still has [`ReachFloor`] to go. A micrometre
    /// is left to rounding, so a near tie is still simulated.
    pub(super) fn hopeless(&self, path: f64, at: DVec2) -> bool {
        self.beaten(path + self.floor.from(at) - 1e-6)
    }
}
