//! Planar frames: the shelf frame and the rotated frame of a tilted path region.

use glam::DVec2;

/// A rigid frame in the shelf plane: `local = R(−angle)·(world − origin)`.
///
/// The straight path region uses the shelf frame itself; a tilted one uses a
/// frame whose x axis runs along the line ℓ of Algorithm 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Where the local origin sits, in shelf coordinates.
    pub origin: DVec2,
    /// Angle of the local x axis from the shelf x axis (rad, counter-clockwise).
    pub angle: f64,
}

impl Frame {
    /// The shelf frame itself.
    pub const SHELF: Frame = Frame {
        origin: DVec2::ZERO,
        angle: 0.0,
    };

    /// Shelf coordinates to local ones.
    pub fn to_local(&self, p: DVec2) -> DVec2 {
        DVec2::from_angle(-self.angle).rotate(p - self.origin)
    }

    /// Local coordinates to shelf ones.
    pub fn to_world(&self, p: DVec2) -> DVec2 {
        DVec2::from_angle(self.angle).rotate(p) + self.origin
    }

    /// The local +x axis in shelf coordinates: the arm's heading.
    pub fn heading(&self) -> DVec2 {
        DVec2::from_angle(self.angle)
    }
}

/// An axis-aligned rectangle, `[xmin, ymin, xmax, ymax]` in some frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Lower corner.
    pub min: DVec2,
    /// Upper corner.
    pub max: DVec2,
}

impl Rect {
    /// The smallest rectangle holding every point; `None` for no points.
    pub fn bounding(points: impl IntoIterator<Item = DVec2>) -> Option<Rect> {
        points.into_iter().fold(None, |acc, p| {
            Some(match acc {
                None => Rect { min: p, max: p },
                Some(r) => Rect {
                    min: r.min.min(p),
                    max: r.max.max(p),
                },
            })
        })
    }

    /// The centre point.
    pub fn centre(&self) -> DVec2 {
        (self.min + self.max) * 0.5
    }

    /// `[xmin, ymin, xmax, ymax]`, the JSON form.
    pub fn to_array(&self) -> [f64; 4] {
        [self.min.x, self.min.y, self.max.x, self.max.y]
    }
}
