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
    /// Height of the arm capsule's axis above the floor in the 3D evaluator
    /// (m); `None` (the default) is half the cylinders' height. A pushed
    /// cylinder slides, and does not tip, while μ·z < r.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub push_height: Option<f64>,
    /// Contact force at which the 3D evaluator's arm stalls, as a compliant
    /// arm does (N).
    pub max_force: f64,
}

impl Default for Arm {
    fn default() -> Self {
        Arm {
            radius: 0.04,
            gripper_width: 0.018,
            speed: 0.1,
            push_height: None,
            max_force: 20.0,
        }
    }
}

impl Arm {
    /// True when every field has its default value, so files stay minimal.
    pub fn is_default(&self) -> bool {
        *self == Arm::default()
    }

    /// The push height for cylinders of height `object_height` (m).
    pub fn push_height_for(&self, object_height: f64) -> f64 {
        self.push_height.unwrap_or(object_height / 2.0)
    }
}
