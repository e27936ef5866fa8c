//! What the planners compute about a plan: its arm path, its cost with the
//! reach, its variants with one push left out, and the key of a state it
//! reaches.

use glam::DVec2;

use super::Action;
use crate::reach::{home, reach_path};
use crate::scene::{Config, Scene};
use crate::sim::{MOVE_TOL, polyline_length};

/// Metres of arm path of `actions` from the arm's home, and where it ends.
pub(crate) fn arm_path<'a>(
    scene: &Scene,
    actions: impl IntoIterator<Item = &'a Action>,
) -> (f64, DVec2) {
    let mut at = home(scene);
    let mut cost = 0.0;
    for a in actions {
        cost += a.cost(at, &scene.arm);
        at = a.end(at);
    }
    (cost, at)
}

/// `path` metres of arm path that end at `at`, plus the reach into `end`.
pub(crate) fn with_reach(scene: &Scene, path: f64, at: DVec2, end: &Config) -> f64 {
    let reach = reach_path(scene, end);
    path + at.distance(reach[0]) + polyline_length(&reach)
}

/// A plan's arm path from home, the reach into `end` included (m).
pub(crate) fn plan_cost<'a>(
    scene: &Scene,
    actions: impl IntoIterator<Item = &'a Action>,
    end: &Config,
) -> f64 {
    let (cost, at) = arm_path(scene, actions);
    with_reach(scene, cost, at, end)
}

/// `items` with one left out, each in turn, with the index left out; none
/// for fewer than two.
pub(crate) fn leave_one_out<T: Clone>(items: &[T]) -> Vec<(usize, Vec<T>)> {
    if items.len() < 2 {
        return Vec::new();
    }
    (0..items.len())
        .map(|skip| (skip, [&items[..skip], &items[skip + 1..]].concat()))
        .collect()
}

/// A configuration quantised at [`MOVE_TOL`], so a state reached again by
/// another path is known.
pub(crate) fn state_key(c: &Config) -> Vec<[i64; 2]> {
    std::iter::once(&c.target)
        .chain(&c.obstacles)
        .map(|p| {
            [
                (p.x / MOVE_TOL).round() as i64,
                (p.y / MOVE_TOL).round() as i64,
            ]
        })
        .collect()
}
