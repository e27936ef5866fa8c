//! The path region Π(X) of Algorithm 1: the corridor the arm must clear.

use glam::DVec2;

use crate::frame::{Frame, Rect};
use crate::scene::{Config, Scene};

/// Membership tolerance, so an obstacle exactly on the band's edge counts as inside.
const EDGE_TOL: f64 = 1e-9;

/// Which case of Algorithm 1 applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Tilt {
    /// The target is more than w from both walls: an axis-aligned corridor.
    Straight,
    /// The target is within w of the N wall: ℓ runs through the S opening corner.
    North,
    /// The target is within w of the S wall: ℓ runs through the N opening corner.
    South,
}

/// Π(X) for one configuration, with the frame in which it is a rectangle.
#[derive(Clone, Debug, PartialEq)]
pub struct PathRegion {
    /// Which case applies.
    pub tilt: Tilt,
    /// The frame in which the region is axis-aligned (the shelf frame when straight).
    pub frame: Frame,
    /// The band in `frame`: x from the gripper to the target, y = target ± w.
    pub band: Rect,
    /// The gripper's start X\[g\], in shelf coordinates (x = 0, on the centre line).
    pub gripper: DVec2,
    /// The target in `frame`.
    pub target_local: DVec2,
    /// Indices of the obstacles whose centres lie in the region.
    pub obstacles: Vec<usize>,
}

impl PathRegion {
    /// Signed incidence angle φ of the region (rad): 0 when straight, > 0 when
    /// it tilts up towards the N wall, < 0 towards the S wall.
    pub fn angle(&self) -> f64 {
        self.frame.angle
    }

    /// The corridor's centre line coordinate in `frame` (c_Π,y).
    pub fn centre_y(&self) -> f64 {
        self.target_local.y
    }

    /// The region as a polygon in shelf coordinates (for pictures and tests).
    pub fn polygon(&self) -> [DVec2; 4] {
        let (a, b) = (self.band.min, self.band.max);
        [
            DVec2::new(a.x, a.y),
            DVec2::new(b.x, a.y),
            DVec2::new(b.x, b.y),
            DVec2::new(a.x, b.y),
        ]
        .map(|p| self.frame.to_world(p))
    }

    /// True when `p` (shelf coordinates) lies in the region, by Algorithm 1's test.
    pub fn contains(&self, p: DVec2) -> bool {
        let q = self.frame.to_local(p);
        q.y >= self.band.min.y - EDGE_TOL
            && q.y <= self.band.max.y + EDGE_TOL
            && q.x >= self.band.min.x - EDGE_TOL
            && q.x < self.band.max.x
    }
}

/// Algorithm 1: the path region of `config`, and the obstacles inside it.
pub fn path_region(scene: &Scene, config: &Config) -> PathRegion {
    path_region_with(scene, config, 0.0)
}

/// Π(X) with its band widened by `clearance` on both sides, in the same
/// frame: an obstacle counts as inside until its centre is `clearance`
/// beyond the rule's edge. The improved planners plan with this, so that a
/// group pushed just out of the rule's band in 2D, which in the world stops
/// a little short, is pushed further.
pub fn path_region_with(scene: &Scene, config: &Config, clearance: f64) -> PathRegion {
    let w = scene.corridor_half_width();
    let width = scene.shelf.width;
    let t = config.target;
    let (tilt, frame, gripper) = if t.y > w && width - t.y > w {
        (Tilt::Straight, Frame::SHELF, DVec2::new(0.0, t.y))
    } else if width - t.y <= t.y {
        let phi = incidence_angle(t, w);
        let frame = Frame {
            origin: DVec2::ZERO,
            angle: phi,
        };
        (Tilt::North, frame, DVec2::new(0.0, w / phi.cos()))
    } else {
        let phi = incidence_angle(DVec2::new(t.x, width - t.y), w);
        let frame = Frame {
            origin: DVec2::new(0.0, width),
            angle: -phi,
        };
        (Tilt::South, frame, DVec2::new(0.0, width - w / phi.cos()))
    };
    let target_local = frame.to_local(t);
    let gripper_local = frame.to_local(gripper);
    let band = Rect {
        min: DVec2::new(gripper_local.x, target_local.y - w - clearance),
        max: DVec2::new(target_local.x, target_local.y + w + clearance),
    };
    let mut region = PathRegion {
        tilt,
        frame,
        band,
        gripper,
        target_local,
        obstacles: Vec::new(),
    };
    region.obstacles = config
        .present()
        .filter(|&(_, p)| region.contains(p))
        .map(|(i, _)| i)
        .collect();
    region
}

/// φ of ℓ through the origin with `t` above it at distance `w`: t.y·cosφ − t.x·sinφ = w.
fn incidence_angle(t: DVec2, w: f64) -> f64 {
    let rho = t.length();
    t.y.atan2(t.x) - (w / rho).clamp(-1.0, 1.0).asin()
}
