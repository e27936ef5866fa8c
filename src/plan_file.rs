//! A saved plan: the parts of a `phpush solve --json` document that the
//! pictures and the trajectory export read back, typed. Other fields of the
//! document are ignored, so older and newer outputs both read.

use std::path::Path;

use glam::DVec2;
use serde::Deserialize;

use crate::error::{Error, Result};
use crate::export::{
    Leg, PlannedPush, ShelfPose, Trajectory, check_legs, episode_legs, trajectory,
};
use crate::report::record::point;
use crate::scene::{Config, Scene};

/// A plan as `phpush solve --json` printed it.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
pub struct SavedPlan {
    /// The scene file the plan was made for, as `solve` was given it.
    #[serde(default)]
    pub scene: Option<String>,
    /// The content hash of that scene, when recorded.
    #[serde(default)]
    pub scene_hash: Option<String>,
    /// Whether the plan succeeded when it was executed, when recorded.
    #[serde(default)]
    pub success: Option<bool>,
    /// The pushes, in order.
    pub actions: Vec<SavedAction>,
    /// What produced it, as far as a picture and an export need to know.
    #[serde(default)]
    pub run: SavedRun,
}

/// The part of a plan's `run` record the scene it was made on depends on.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
pub struct SavedRun {
    /// The settings.
    #[serde(default)]
    pub settings: SavedSettings,
}

/// The settings of [`SavedRun`].
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
pub struct SavedSettings {
    /// The tool `--tool` gave every scene's arm, when it was given.
    #[serde(default)]
    pub tool: Option<crate::scene::Tool>,
}

/// One push of a saved plan.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
pub struct SavedAction {
    /// Tip waypoints (shelf frame, m).
    pub waypoints: Vec<[f64; 2]>,
    /// The arm's heading, when recorded.
    #[serde(default)]
    pub heading: Option<[f64; 2]>,
    /// The configuration after the push on the evaluator, when executed.
    #[serde(default)]
    pub state_after: Option<SavedState>,
    /// The push jammed a cylinder.
    #[serde(default)]
    pub jammed: bool,
    /// The 3D evaluator's arm stalled.
    #[serde(default)]
    pub stalled: bool,
    /// A pick's grasp, when the action is a pick.
    #[serde(default)]
    pub grasp: Option<crate::sim::Grasp>,
}

/// A configuration as a saved plan holds it.
pub type SavedState = crate::report::StateReport;

impl SavedAction {
    /// The waypoints as points.
    pub fn points(&self) -> Vec<DVec2> {
        self.waypoints.iter().copied().map(point).collect()
    }

    /// The heading as a vector, when recorded.
    pub fn heading(&self) -> Option<DVec2> {
        self.heading.map(point)
    }
}

impl SavedPlan {
    /// Parses a solve document; the error says what is missing.
    pub fn from_json(text: &str) -> std::result::Result<Self, String> {
        let doc = serde_json::from_str(text).map_err(|e| format!("invalid JSON: {e}"))?;
        Self::from_value(doc)
    }

    /// A solve document already parsed.
    pub fn from_value(doc: serde_json::Value) -> std::result::Result<Self, String> {
        if !doc["actions"].is_array() {
            return Err("no \"actions\" list: is this the output of phpush solve --json?".into());
        }
        let plan: SavedPlan = serde_json::from_value(doc)
            .map_err(|e| format!("is not the output of phpush solve --json ({e})"))?;
        let finite = |p: &[f64; 2]| p.iter().all(|v| v.is_finite());
        for (i, a) in plan.actions.iter().enumerate() {
            if !a.waypoints.iter().all(finite) {
                return Err(format!("action {i}: a waypoint is not finite"));
            }
        }
        Ok(plan)
    }

    /// Reads a solve document from `path`.
    pub fn read(path: &Path) -> Result<Self> {
        let text =
            crate::input::read_text_limited(path, crate::input::MAX_PLAN_BYTES, "plan file")?;
        Self::from_json(&text).map_err(|e| Error::invalid(path, e))
    }

    /// Refuses a plan (read from `plan_path`) made for another scene than
    /// `scene` (read from `scene_path`), when the plan recorded its hash.
    /// The scene is the plan's then: with the tool the plan was made with.
    pub fn check_scene(
        &self,
        plan_path: &Path,
        scene: &mut Scene,
        scene_path: &Path,
    ) -> Result<()> {
        if let Some(t) = self.run.settings.tool {
            scene.arm.tool = t;
        }
        if self
            .scene_hash
            .as_deref()
            .is_some_and(|h| h != scene.content_hash())
        {
            return Err(Error::invalid(
                plan_path,
                format!(
                    "is a plan for another scene than {} (its scene_hash differs)",
                    scene_path.display()
                ),
            ));
        }
        Ok(())
    }

    /// The state after each push, as far as every push has one.
    pub fn states(&self) -> Vec<Config> {
        self.actions
            .iter()
            .map_while(|a| a.state_after.as_ref().map(SavedState::config))
            .collect()
    }

    /// The legs of the whole episode (`docs/export.md`), checked: the plan
    /// must have been executed (a state after every push), have succeeded
    /// unless `allow_failed`, and keep every waypoint in the shelf or its
    /// approach lane with unit headings; the error says what is wrong.
    pub fn legs(&self, scene: &Scene, allow_failed: bool) -> std::result::Result<Vec<Leg>, String> {
        if self.success == Some(false) && !allow_failed {
            return Err(
                "is a plan that failed when it was executed; export it anyway with --allow-failed"
                    .into(),
            );
        }
        let states = self.states();
        if states.len() < self.actions.len() {
            return Err(format!(
                "has {} pushes but states after only {}: export needs an executed plan",
                self.actions.len(),
                states.len()
            ));
        }
        let pushes: Vec<PlannedPush> = self
            .actions
            .iter()
            .map(|s| PlannedPush {
                waypoints: s.points(),
                heading: s.heading(),
                grasp: s.grasp,
            })
            .collect();
        let legs = episode_legs(scene, &pushes, &states);
        let n = self.actions.len();
        let name = |i: usize| {
            if i < n {
                format!("action {i}")
            } else {
                "the final reach".to_string()
            }
        };
        check_legs(scene, &legs, name).map_err(|e| e.to_string())?;
        Ok(legs)
    }

    /// The whole episode as a timed tool-tip trajectory in the robot's base
    /// frame, in memory ([`SavedPlan::legs`], then [`trajectory`]).
    pub fn trajectory(
        &self,
        scene: &Scene,
        pose: ShelfPose,
        rate_hz: f64,
        allow_failed: bool,
    ) -> std::result::Result<Trajectory, String> {
        let legs = self.legs(scene, allow_failed)?;
        trajectory(scene, &legs, pose, rate_hz).map_err(|e| e.to_string())
    }
}
