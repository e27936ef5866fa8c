//! A pick's hold: the cylinder the tool closes on goes with the arm.
//!
//! From the grasp waypoint on, the held cylinder is a second body of the
//! arm, at a fixed offset from the tip: what it strikes is pushed, what
//! pins it against a wall jams, and a wall it touches is the arm's. At the
//! end of the path it is set down outside the shelf and leaves the
//! configuration as removed. The tool closes only where the cylinder is
//! within its reach ([`Grasp::captures`]); otherwise the arm withdraws
//! empty, as a robot whose fingers close on air does.

use glam::DVec2;

use crate::scene::{Config, Scene};

/// Where a pick's tool closes, and on what.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Grasp {
    /// Scene index of the obstacle the tool closes on.
    pub object: usize,
    /// Waypoint at which it closes; the path after it carries the cylinder.
    pub at: usize,
    /// How far off the arm's axis the cylinder's centre may be for the tool
    /// to take it (m): the gripper's opening less the cylinder, halved, or
    /// a suction cup's reach across the face.
    pub lateral: f64,
    /// The widest gap between the tool's face and the cylinder's in which
    /// the tool still takes it (m).
    pub gap: f64,
}

/// The tool may close on a cylinder pressed this far into its face (m),
/// as a compliant pad or cup is: a cylinder the arm pushes on its way in
/// stays a little inside its reach in 3D (the contact's penetration and
/// the cylinder's lean), and the tool must still take it.
pub const PRESSED: f64 = 0.005;

impl Grasp {
    /// Whether the tool, its tip at `tip` heading along `heading`, takes a
    /// cylinder centred at `c`. The same test in f32 is in the kernel and
    /// its CPU copy.
    pub fn captures(&self, scene: &Scene, tip: DVec2, heading: DVec2, c: DVec2) -> bool {
        let d = c - tip;
        let along = d.dot(heading) - scene.arm.radius - scene.object_radius;
        let across = d.perp_dot(heading).abs();
        across <= self.lateral && (-PRESSED..=self.gap).contains(&along)
    }
}

/// The discs a backend simulates: the target, then the obstacles still on
/// the shelf, in scene order.
pub fn present_discs(c: &Config) -> impl Iterator<Item = DVec2> + '_ {
    std::iter::once(c.target).chain(c.present().map(|(_, p)| p))
}

/// Where obstacle `object` is in [`present_discs`] of `c`, if on the shelf.
pub fn disc_slot(c: &Config, object: usize) -> Option<usize> {
    c.present().position(|(i, _)| i == object).map(|k| k + 1)
}

/// The configuration a backend's end discs (as [`present_discs`] lists
/// them) stand for, from `start`: removed obstacles stay as they were.
pub fn config_from_discs(start: &Config, discs: impl IntoIterator<Item = DVec2>) -> Config {
    let mut end = start.clone();
    let mut discs = discs.into_iter();
    end.target = discs.next().unwrap_or(DVec2::NAN);
    for ((i, _), p) in start.present().zip(discs) {
        end.obstacles[i] = p;
    }
    end
}
