//! What one configuration leaves of the arm's way in, computed once.

use std::cell::OnceCell;

use glam::{DVec2, Vec2};
use parry2d::math::Pose;
use parry2d::query;
use parry2d::shape::{Ball, Capsule};

use super::push::outside_on_line;
use super::region::{PathRegion, path_region, path_region_with};
use super::walls::{arm_clearance, arm_segment};
use crate::rules::{Failure, Rules};
use crate::scene::{Config, Scene};

/// Π(X) of a configuration and the straight reach into its target, with
/// what the reach touches found once, when first asked.
pub struct Corridor<'a> {
    scene: &'a Scene,
    config: &'a Config,
    /// Π(X) by the rule, and the obstacles in it.
    pub region: PathRegion,
    /// The reach as tip waypoints: from outside the shelf on the centre
    /// line of Π(X) to the grasp point, one object radius short of the
    /// target's centre.
    pub reach: [DVec2; 2],
    reach_blockers: OnceCell<Vec<usize>>,
}

impl<'a> Corridor<'a> {
    /// The corridor of `config`.
    pub fn new(scene: &'a Scene, config: &'a Config) -> Self {
        let region = path_region(scene, config);
        let grasp = config.target - region.frame.heading() * scene.object_radius;
        let reach = [
            outside_on_line(scene, &region.frame, region.centre_y()),
            grasp,
        ];
        Corridor {
            scene,
            config,
            region,
            reach,
            reach_blockers: OnceCell::new(),
        }
    }

    /// The obstacles the arm capsule touches at the end of the straight
    /// reach (checked with parry2d).
    pub fn reach_blockers(&self) -> &[usize] {
        self.reach_blockers.get_or_init(|| {
            let (scene, config) = (self.scene, self.config);
            let (a, b) = arm_segment(scene, self.reach[1], self.region.frame.heading());
            let f = |v: DVec2| Vec2::new(v.x as f32, v.y as f32);
            let arm = Capsule::new(f(a), f(b), scene.arm.radius as f32);
            let disc = Ball::new(scene.object_radius as f32);
            config
                .present()
                .filter(|&(_, p)| {
                    let pose = Pose::from_translation(f(p));
                    query::intersection_test(&Pose::IDENTITY, &arm, &pose, &disc)
                        .is_ok_and(|hit| hit.intersecting)
                })
                .map(|(i, _)| i)
                .collect()
        })
    }

    /// True when the arm capsule at the end of the reach touches no
    /// obstacle and no wall. The arm link trails back out of the shelf, so
    /// the final pose covers every pose of the straight reach.
    pub fn reach_is_clear(&self) -> bool {
        let heading = self.region.frame.heading();
        arm_clearance(self.scene, self.reach[1], heading) >= 0.0 && self.reach_blockers().is_empty()
    }

    /// What keeps the configuration from the goal with Π(X) widened by
    /// `clearance`: an obstacle left in it, else a reach that collides.
    pub fn blocked(&self, clearance: f64) -> Option<Failure> {
        let left = if clearance == 0.0 {
            !self.region.obstacles.is_empty()
        } else {
            !path_region_with(self.scene, self.config, clearance)
                .obstacles
                .is_empty()
        };
        if left {
            Some(Failure::RegionNotEmpty)
        } else if !self.reach_is_clear() {
            Some(Failure::ReachCollides)
        } else {
            None
        }
    }

    /// An episode's verdict on where it ended: [`Corridor::blocked`] by the
    /// rule, else a target further than the rules allow from `start`.
    pub fn verdict(&self, start: DVec2, rules: &Rules) -> Option<Failure> {
        self.blocked(0.0).or_else(|| {
            (self.config.target.distance(start) > rules.max_target_shift)
                .then_some(Failure::TargetMoved)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::toy_scene;

    #[test]
    fn the_verdict_names_the_region_then_the_reach_then_the_target() {
        // 5 mm past Π(X)'s edge (w = 0.07 m): clear by the rule, not by 1 cm.
        let s = toy_scene([0.5, 0.3], &[[0.3, 0.375]]);
        let c = s.config();
        let corridor = Corridor::new(&s, &c);
        assert_eq!(corridor.blocked(0.0), None);
        assert_eq!(corridor.blocked(0.01), Some(Failure::RegionNotEmpty));
        let rules = Rules::default();
        assert_eq!(corridor.verdict(c.target, &rules), None);
        let moved = c.target - DVec2::new(0.0, 0.06);
        assert_eq!(corridor.verdict(moved, &rules), Some(Failure::TargetMoved));
        // In Π(X): the region comes first, whatever the target did.
        let s = toy_scene([0.5, 0.3], &[[0.3, 0.3]]);
        let c = s.config();
        let corridor = Corridor::new(&s, &c);
        assert_eq!(
            corridor.verdict(moved, &rules),
            Some(Failure::RegionNotEmpty)
        );
        assert_eq!(corridor.region.obstacles, vec![0]);
        assert_eq!(corridor.reach[1], c.target - DVec2::X * s.object_radius);
    }
}
