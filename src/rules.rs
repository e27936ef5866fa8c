//! The rules a push and a plan are judged by (docs/design.md, "Rules"), and
//! the ways they fail.

use serde::{Serialize, Serializer};

/// The rules a push and an episode are judged by, the same for planners
/// and executors (docs/design.md, "Rules"): besides these limits, nothing
/// may leave the shelf, the arm may not touch a wall or jam a cylinder,
/// and in 3D no cylinder may topple or fall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rules {
    /// A push or an episode that moves the target further than this from
    /// its start fails (m).
    pub max_target_shift: f64,
}

impl Default for Rules {
    fn default() -> Self {
        Rules {
            max_target_shift: 0.05,
        }
    }
}

/// Why a simulated push was rejected or an executed plan failed. `Display`
/// gives the sentence results record.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Failure {
    /// The state went non-finite (NaN or infinite).
    NonFinite,
    /// A cylinder fell off the shelf (3D).
    Fell,
    /// A cylinder left the shelf over its open edge or through a wall.
    LeftShelf,
    /// The arm capsule touched a wall.
    ArmHitWall,
    /// The arm jammed a cylinder (2D).
    Jammed,
    /// A cylinder tilted past the topple angle (3D).
    Toppled,
    /// The target ended further than the allowed shift from its start.
    TargetMoved,
    /// An obstacle is left in Π(X).
    RegionNotEmpty,
    /// The straight reach into the target collides.
    ReachCollides,
}

impl Failure {
    /// The sentence results record.
    pub fn as_str(self) -> &'static str {
        match self {
            Failure::NonFinite => "non-finite state",
            Failure::Fell => "a cylinder fell off the shelf",
            Failure::LeftShelf => "an object left the shelf",
            Failure::ArmHitWall => "the arm touched a wall",
            Failure::Jammed => "the arm jammed a cylinder",
            Failure::Toppled => "a cylinder toppled",
            Failure::TargetMoved => "the target moved too far",
            Failure::RegionNotEmpty => "the path region is not empty",
            Failure::ReachCollides => "the straight reach collides",
        }
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Serialize for Failure {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}
