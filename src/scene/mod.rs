//! Shelf scenes: the data model, the JSON file format and its validation.
//!
//! The frame is the shelf frame of docs/design.md: x is depth (0 at the open edge),
//! y is width (S wall at 0, N wall at `shelf.width`), all in metres.

mod arm;
mod load;
mod validate;

pub use arm::{Arm, DEFAULT_PLACE, Tool};
pub use load::{load_scene, parse_scene, scene_files};

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Inner size of the shelf. The open edge is at x = 0.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shelf {
    /// Distance from the open edge to the back wall (m).
    pub depth: f64,
    /// Distance from the S wall to the N wall (m).
    pub width: f64,
}

/// One shelf problem: a target behind upright cylinders of one radius.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Short name, for tables and pictures.
    #[serde(default)]
    pub name: String,
    /// Where the scene came from (free text).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub source: String,
    /// Always `"m"`; anything else is rejected.
    pub units: String,
    /// The shelf's inner size.
    pub shelf: Shelf,
    /// Radius of every cylinder, target included (m).
    pub object_radius: f64,
    /// Height of every cylinder (m); only used for pictures and bookkeeping.
    #[serde(default = "default_height")]
    pub object_height: f64,
    /// Centre of the target cylinder.
    pub target: [f64; 2],
    /// Centres of the movable obstacles. Their positions in this list are
    /// the obstacle indices used everywhere else.
    pub obstacles: Vec<[f64; 2]>,
    /// Robot parameters; missing fields take the defaults of docs/design.md.
    #[serde(default, skip_serializing_if = "Arm::is_default")]
    pub arm: Arm,
    /// Seed of the generator that made this scene, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The generator (and command) that made this scene, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub generator: Option<String>,
    /// Obstacles already picked off the shelf, for a scene made from an
    /// observation mid-plan ([`Scene::with_config`]); never in a file.
    #[serde(skip)]
    pub removed: Vec<usize>,
}

fn default_height() -> f64 {
    0.1
}

/// The positions of every cylinder at one moment: what a push or a pick
/// changes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Config {
    /// Obstacle centres, in scene order. A removed obstacle keeps its slot
    /// and the centre where it was set down.
    pub obstacles: Vec<DVec2>,
    /// Target centre.
    pub target: DVec2,
    /// Scene indices of the obstacles picked off the shelf, ascending: H0,
    /// Π(X), the rules, the physics and the pictures skip them.
    pub removed: Vec<usize>,
}

impl Config {
    /// A configuration with every obstacle on the shelf.
    pub fn new(target: DVec2, obstacles: Vec<DVec2>) -> Self {
        Config {
            obstacles,
            target,
            removed: Vec::new(),
        }
    }

    /// Whether obstacle `i` is still on the shelf.
    pub fn is_present(&self, i: usize) -> bool {
        self.removed.binary_search(&i).is_err()
    }

    /// The obstacles still on the shelf, with their scene indices.
    pub fn present(&self) -> impl Iterator<Item = (usize, DVec2)> + '_ {
        self.obstacles
            .iter()
            .copied()
            .enumerate()
            .filter(|&(i, _)| self.is_present(i))
    }

    /// Takes obstacle `i` off the shelf, set down at `at`.
    pub fn remove(&mut self, i: usize, at: DVec2) {
        if let Err(k) = self.removed.binary_search(&i) {
            self.removed.insert(k, i);
        }
        if let Some(p) = self.obstacles.get_mut(i) {
            *p = at;
        }
    }

    /// The furthest any cylinder on the shelf in both is from where it is
    /// in `other` (m).
    pub fn furthest_from(&self, other: &Config) -> f64 {
        std::iter::once((self.target, other.target))
            .chain(
                self.present()
                    .filter(|&(i, _)| other.is_present(i))
                    .map(|(i, p)| (p, other.obstacles[i])),
            )
            .map(|(a, b)| a.distance(b))
            .fold(0.0, f64::max)
    }
}

impl Scene {
    /// The initial configuration of the scene.
    pub fn config(&self) -> Config {
        Config {
            obstacles: self.obstacles.iter().map(|p| DVec2::from(*p)).collect(),
            target: DVec2::from(self.target),
            removed: self.removed.clone(),
        }
    }

    /// This scene with its cylinders where `c` puts them: what a planner
    /// is given when it replans from an observation.
    pub fn with_config(&self, c: &Config) -> Scene {
        Scene {
            target: c.target.into(),
            obstacles: c.obstacles.iter().map(|&p| p.into()).collect(),
            removed: c.removed.clone(),
            ..self.clone()
        }
    }

    /// A fingerprint of everything the scene holds (16 hex digits), so a
    /// result can be tied to the scene it was computed on.
    pub fn content_hash(&self) -> String {
        crate::hash::hex_digest(serde_json::to_string(self).unwrap_or_default().as_bytes())
    }

    /// Half-width w of the path region: `arm.radius + r`.
    pub fn corridor_half_width(&self) -> f64 {
        self.arm.radius + self.object_radius
    }

    /// The gap threshold h = 1.1·gripper_width + 2r.
    pub fn min_gap(&self) -> f64 {
        1.1 * self.arm.gripper_width + 2.0 * self.object_radius
    }
}

/// A 0.6 m × 0.6 m shelf of 3 cm cylinders with the robot defaults, for the
/// unit tests.
#[cfg(test)]
pub(crate) fn toy_scene(target: [f64; 2], obstacles: &[[f64; 2]]) -> Scene {
    Scene {
        name: "toy".into(),
        source: String::new(),
        units: "m".into(),
        shelf: Shelf {
            depth: 0.6,
            width: 0.6,
        },
        object_radius: 0.03,
        object_height: 0.1,
        target,
        obstacles: obstacles.to_vec(),
        arm: Arm::default(),
        seed: None,
        generator: None,
        removed: Vec::new(),
    }
}
