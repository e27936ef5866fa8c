use serde::{Deserialize, Serialize};

/// The robot as the planner sees it: one capsule that enters from the open edge.
///
/// A scene's `"arm"` object overrides any of these fields.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Arm {
    /// Capsule radius of the arm link and gripper (m).
    pub radius: f64,
    /// Finger width (m); sets the gap threshold h = 1.1·gripper_width + 2r.
    pub gripper_width: f64,
    /// Tip speed (m/s); execution time is path length / speed.
    pub speed: f64,
}

impl Default for Arm {
    fn default() -> Self {
        Arm {
            radius: 0.04,
            gripper_width: 0.018,
            speed: 0.1,
        }
    }
}

impl Arm {
    /// True when every field has its default value, so files stay minimal.
    pub fn is_default(&self) -> bool {
        *self == Arm::default()
    }
}
