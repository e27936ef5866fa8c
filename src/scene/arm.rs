use serde::{Deserialize, Serialize};

/// What the arm holds a cylinder with for a pick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Tool {
    /// Parallel fingers `arm.gripper_width` thick, opening at most
    /// `arm.gripper_aperture`: they need room beside the cylinder.
    #[default]
    Gripper,
    /// A cup at the tip that holds a cylinder by the face it reaches.
    Suction,
}

impl Tool {
    /// `"gripper"` or `"suction"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Tool::Gripper => "gripper",
            Tool::Suction => "suction",
        }
    }
}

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
    /// What a pick holds a cylinder with.
    pub tool: Tool,
    /// Widest opening of the gripper's fingers (m).
    pub gripper_aperture: f64,
    /// Time to close or to open the tool (s); a pick pays it twice.
    pub grasp_time: f64,
    /// Where a picked cylinder is set down, outside the shelf (shelf frame,
    /// m); `None` (the default) is [`DEFAULT_PLACE`], beside the open edge.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub place: Option<[f64; 2]>,
}

/// The default place of a picked cylinder: 15 cm in front of the open edge
/// and 10 cm beyond the S wall's line, where a table beside the shelf is.
pub const DEFAULT_PLACE: [f64; 2] = [-0.15, -0.10];

impl Default for Arm {
    fn default() -> Self {
        Arm {
            radius: 0.04,
            gripper_width: 0.018,
            speed: 0.1,
            push_height: None,
            max_force: 20.0,
            tool: Tool::Gripper,
            gripper_aperture: 0.10,
            grasp_time: 2.0,
            place: None,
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

    /// Where a picked cylinder is set down (shelf frame, m).
    pub fn place_point(&self) -> [f64; 2] {
        self.place.unwrap_or(DEFAULT_PLACE)
    }
}
