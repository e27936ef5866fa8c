//! The stretch of a push before the arm comes near anything it could move.

use glam::DVec2;

use super::{Job, PathSampler};
use crate::walls::{arm_segment, point_segment_distance};

/// Room kept between the arm and every cylinder while its motion is skipped
/// (m), beyond one step: more than rapier's contact prediction distance
/// (2 mm at our length unit), so no contact can have begun.
pub const APPROACH_MARGIN: f64 = 0.005;

/// The arm's approach to the cylinders of a job: the tips along its path
/// before the arm first comes within one step and [`APPROACH_MARGIN`] of a
/// cylinder. While the arm is there, and the cylinders start at rest and
/// apart, nothing in the world can move, so a backend need not step it.
pub struct Approach<'a> {
    job: &'a Job<'a>,
    reach: f64,
}

impl<'a> Approach<'a> {
    /// The approach of `job` for an arm that moves `step` a physics step.
    pub fn new(job: &'a Job<'a>, step: f64) -> Self {
        let s = job.scene;
        Approach {
            job,
            reach: s.object_radius + s.arm.radius + step + APPROACH_MARGIN,
        }
    }

    /// Whether the arm with its tip at `tip` is clear of every cylinder.
    pub fn clear(&self, tip: DVec2) -> bool {
        let (a, b) = arm_segment(self.job.scene, tip, self.job.heading);
        self.discs()
            .all(|c| point_segment_distance(c, a, b) > self.reach)
    }

    /// How many of `tips`' first points a rapier world whose bodies fall
    /// asleep after `sleep_steps` still steps need not step, if it starts
    /// its cylinders asleep: all the points of the approach where it is at
    /// least `sleep_steps` long, since stepped, the cylinders would be
    /// asleep by its end too; none where it is shorter, or where two
    /// cylinders overlap or one is into a wall (as after a push that packed
    /// them), since stepped, the physics would move those apart first.
    pub fn steps_to_skip(&self, tips: PathSampler, sleep_steps: usize) -> usize {
        let steps = tips.take_while(|&t| self.clear(t)).count();
        if steps >= sleep_steps && self.apart() {
            steps
        } else {
            0
        }
    }

    fn discs(&self) -> impl Iterator<Item = DVec2> + '_ {
        let c = self.job.start;
        std::iter::once(c.target).chain(c.present().map(|(_, p)| p))
    }

    /// No cylinder overlaps another or a wall, by any amount: with the
    /// scenes' and the noise model's 1 µm tolerance instead, the unit test's
    /// pushes from packed cylinders end 1.7 mm apart.
    fn apart(&self) -> bool {
        let s = self.job.scene;
        let r = s.object_radius;
        let inside = |c: DVec2| c.x <= s.shelf.depth - r && c.y >= r && c.y <= s.shelf.width - r;
        self.discs()
            .enumerate()
            .all(|(i, a)| inside(a) && self.discs().skip(i + 1).all(|b| a.distance(b) >= 2.0 * r))
    }
}
