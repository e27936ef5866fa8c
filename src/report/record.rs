use std::collections::BTreeMap;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::planner::{Action, Primitive, Status};
use crate::push::Direction;
use crate::scene::Config;
use crate::sim::{BackendInfo, Grasp, Outcome};

/// One solve, judged: what `phpush solve --json` prints and what each line
/// of a bench results file holds (every field, with units:
/// `docs/results.md`). Fields are only ever added, so older lines still
/// read.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolveReport {
    /// The scene file, as given.
    pub scene: String,
    /// The planner's name.
    pub planner: String,
    /// How planning ended.
    pub status: Status,
    /// The nominal execution met every rule on [`SolveReport::evaluator`].
    pub success: bool,
    /// The first rule it broke.
    pub failure: Option<String>,
    /// The pushes, in order.
    pub actions: Vec<ActionReport>,
    /// Wall-clock planning time (s).
    pub planning_time_s: f64,
    /// Simulated arm time of the whole episode (s); not wall time.
    pub execution_time_s: f64,
    /// Search nodes expanded (greedy planners: pushes chosen).
    pub nodes_expanded: usize,
    /// Candidate pushes the planner's simulator rejected, by reason.
    pub rejected_pushes: BTreeMap<String, usize>,
    /// Robust planners: the share of their particles the plan brings to the goal.
    pub plan_probability: Option<f64>,
    /// A plan checked in 3D (`--verify`): the share of 3D worlds (the
    /// planner's particles' noise, or the nominal world) it succeeded on
    /// before it was returned; absent for a plan not checked.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan_probability_3d: Option<f64>,
    /// The simulator the planner planned on.
    pub backend: BackendInfo,
    /// Which physics judged `success`: `"3d"` or `"2d"`.
    pub evaluator: String,
    /// The nominal execution judged by both evaluators.
    pub verdicts: Verdicts,
    /// What produced this report.
    pub run: RunRecord,
    /// The scene's content hash ([`crate::scene::Scene::content_hash`]).
    pub scene_hash: String,
    /// The noise of the trials.
    pub noise: NoiseLevel,
    /// The trials replanned after every push.
    pub closed_loop: bool,
    /// Search iterations (PHIM only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iterations: Option<usize>,
    /// Rollouts simulated (PHIM only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rollouts: Option<usize>,
    /// The trials, when there were any (noise or a closed loop).
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub trials: Option<TrialReport>,
    /// Bench only: the scene's folder, which keys the table's rows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub folder: Option<String>,
    /// Bench with `--shard K/N` only: the shard that wrote the line.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<String>,
}

/// One push of a report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActionReport {
    /// The primitive.
    pub primitive: Primitive,
    /// The persistent radius r of the cluster pushed (m; `None`: the whole region).
    pub radius: Option<f64>,
    /// Obstacle indices the push aims at.
    pub objects: Vec<usize>,
    /// Sweep direction in Π(X)'s frame.
    pub direction: Option<Direction>,
    /// Unit direction of the arm link into the shelf.
    #[serde(default)]
    pub heading: [f64; 2],
    /// Tip waypoints (shelf frame, m).
    pub waypoints: Vec<[f64; 2]>,
    /// The configuration after the push on the evaluator (`None`: not executed).
    pub state_after: Option<StateReport>,
    /// The push jammed a cylinder (2D evaluator).
    #[serde(default)]
    pub jammed: bool,
    /// The 3D arm passed its force limit and retracted.
    #[serde(default)]
    pub stalled: bool,
    /// The rule this push broke on the evaluator.
    #[serde(default)]
    pub failure: Option<String>,
    /// A pick's grasp: the tool closes on `object` with the tip at
    /// waypoint `at` (the grasp pose, with `heading`); absent for a push.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grasp: Option<Grasp>,
    /// A pick whose tool closed on nothing on the evaluator.
    #[serde(default, skip_serializing_if = "is_false")]
    pub missed_grasp: bool,
}

/// A configuration in a report.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StateReport {
    /// Obstacle centres (m).
    pub obstacles: Vec<[f64; 2]>,
    /// Target centre (m).
    pub target: [f64; 2],
    /// Obstacles picked off the shelf by then (their `obstacles` entry is
    /// where they were set down).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub removed: Vec<usize>,
}

/// One evaluator's verdict on the nominal execution.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    /// Every rule met.
    pub success: bool,
    /// The first rule broken.
    pub failure: Option<String>,
}

/// The verdicts of both evaluators.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Verdicts {
    /// rapier3d, the reference physics.
    #[serde(rename = "3d")]
    pub three_d: Verdict,
    /// rapier2d.
    #[serde(rename = "2d")]
    pub two_d: Verdict,
}

/// σ_p and σ_a of the trials (m), and their model noise F.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NoiseLevel {
    /// σ_p, on every cylinder's x and y.
    pub pose: f64,
    /// σ_a, on every arm waypoint in the shelf.
    pub actuation: f64,
    /// F, the relative spread of each world's frictions, mass and push
    /// height; absent when 0, as in lines from before it existed.
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub model: f64,
}

fn is_zero_f64(v: &f64) -> bool {
    *v == 0.0
}

/// What produced a report, and a fingerprint of it that a resume or a
/// merge compares.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// 16 hex digits over `settings` as JSON.
    pub fingerprint: String,
    /// The settings.
    pub settings: RunFields,
}

/// Every setting that changes a plan or a verdict, but the noise and the
/// loop (a result's key holds those).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunFields {
    /// phpush's version.
    pub version: String,
    /// The planning backend, `cpu` or `gpu`.
    pub backend: String,
    /// The evaluator, `3d` or `2d`.
    pub evaluator: String,
    /// Planning budget (s).
    pub time_limit_s: f64,
    /// Most search nodes.
    pub max_nodes: usize,
    /// Most pushes.
    pub max_depth: usize,
    /// Seed of the sampling planners and the noise.
    pub seed: u64,
    /// Largest allowed target displacement (m).
    pub max_target_shift: f64,
    /// Particles per belief (robust planners).
    pub particles: usize,
    /// Share of particles the robust planners must bring to the goal.
    pub confidence: f64,
    /// Beam width of the robust search.
    pub beam: usize,
    /// Clearance beyond Π(X)'s edge the improved planners aim for (m).
    pub clearance: f64,
    /// Trials per plan under noise.
    pub trials: usize,
    /// PHIM's leaves per iteration; absent (0) for the backend's default.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub batch: usize,
    /// rapier2d's discs could spin; absent when they could not.
    #[serde(default, skip_serializing_if = "is_false")]
    pub disc_spin: bool,
    /// The 3D evaluator's time step (s); absent in lines from before it was
    /// recorded, whose reference read the arm's force over one step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eval_dt_s: Option<f64>,
    /// The model noise the robust planners' particles draw, where it is not
    /// the trials' (`--belief-model-noise`); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub belief_model_noise: Option<f64>,
    /// `"3d"` when every plan was checked in 3D before it was returned,
    /// `"auto"` when the plans of the planners the table marks were (the
    /// default); absent when none was, and in lines from before the check.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verify: Option<String>,
    /// `--verify-attempts` where it is not the default; absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verify_attempts: Option<usize>,
    /// `"push,pick"` when the improved planners could pick as well as
    /// push; absent when they only push.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub primitives: Option<String>,
    /// The tool `--tool` gave every scene's arm; absent without it (each
    /// scene's own `arm.tool`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tool: Option<crate::scene::Tool>,
}

fn is_zero(v: &usize) -> bool {
    *v == 0
}

fn is_false(v: &bool) -> bool {
    !*v
}

impl RunFields {
    /// The record with its fingerprint.
    pub fn record(self) -> RunRecord {
        let text = serde_json::to_string(&self).unwrap_or_default();
        RunRecord {
            fingerprint: crate::hash::hex_digest(text.as_bytes()),
            settings: self,
        }
    }
}

/// The trials of a plan under noise.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrialReport {
    /// Executions under independent noise.
    pub trials: usize,
    /// Of them, the ones that met every rule.
    pub successes: usize,
    /// `successes / trials`.
    pub success_rate: f64,
    /// The failed trials by reason.
    pub trial_failures: BTreeMap<String, usize>,
    /// Pushes over all trials.
    pub pushes_executed: usize,
    /// Closed loop: plans made after the first, over all trials.
    pub replans: usize,
}

/// A serde enum's name as a result line writes it (`"reverse-sweep"`,
/// `"solved"`); empty for a value that is not a unit variant.
pub fn variant_name<T: Serialize>(v: &T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

fn pair(p: DVec2) -> [f64; 2] {
    [p.x, p.y]
}

pub(crate) fn point(p: [f64; 2]) -> DVec2 {
    DVec2::new(p[0], p[1])
}

impl StateReport {
    /// A configuration's report.
    pub fn new(c: &Config) -> Self {
        StateReport {
            obstacles: c.obstacles.iter().copied().map(pair).collect(),
            target: pair(c.target),
            removed: c.removed.clone(),
        }
    }

    /// The configuration.
    pub fn config(&self) -> Config {
        Config {
            obstacles: self.obstacles.iter().copied().map(point).collect(),
            target: point(self.target),
            removed: self.removed.clone(),
        }
    }
}

impl ActionReport {
    /// A push, with the state after it and its outcome where it was executed.
    pub fn new(a: &Action, state: Option<&Config>, out: Option<&Outcome>) -> Self {
        ActionReport {
            primitive: a.primitive,
            radius: a.radius,
            objects: a.objects.clone(),
            direction: a.direction,
            heading: pair(a.heading),
            waypoints: a.waypoints.iter().copied().map(pair).collect(),
            state_after: state.map(StateReport::new),
            jammed: out.is_some_and(|o| o.jammed),
            stalled: out.is_some_and(|o| o.stalled),
            failure: out.and_then(Outcome::failure).map(|f| f.to_string()),
            grasp: a.grasp,
            missed_grasp: out.is_some_and(|o| o.missed_grasp),
        }
    }

    /// The push as an [`Action`] again, to replay or export.
    pub fn action(&self) -> Action {
        Action {
            primitive: self.primitive,
            radius: self.radius,
            objects: self.objects.clone(),
            direction: self.direction,
            waypoints: self.waypoints.iter().copied().map(point).collect(),
            heading: point(self.heading),
            grasp: self.grasp,
        }
    }
}

impl SolveReport {
    /// The success rate under noise, where trials ran.
    pub fn success_rate(&self) -> Option<f64> {
        self.trials.as_ref().map(|t| t.success_rate)
    }

    /// The report as one line of JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }
}
