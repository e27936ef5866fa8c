//! The transition model: what a batch of arm pushes does to the cylinders.
//!
//! One trait, [`Simulator`], takes a *batch* of [`Job`]s (a configuration and an
//! arm polyline each) and returns one [`Outcome`] per job. A PHIS layer across
//! every scene of a run is one call. Planning backends: [`RapierSim`]
//! (rapier2d) on the CPU and the WGSL kernel on the GPU. Plans are judged by
//! an [`Evaluator`]: [`Rapier3dSim`], the reference physics, or rapier2d.

mod approach;
mod arm_force;
#[cfg(feature = "gpu")]
pub mod gpu;
mod hold;
mod kind;
mod path;
mod physics_draw;
pub mod quasi_static;
mod rapier;
mod rapier3d;

pub use approach::{APPROACH_MARGIN, Approach};
pub use arm_force::ArmForce;
#[cfg(feature = "gpu")]
pub use gpu::GpuSim;
pub use hold::{Grasp, PRESSED, config_from_discs, disc_slot, present_discs};
pub use kind::BackendKind;
pub use path::{PathSampler, polyline_length};
pub use physics_draw::PhysicsDraw;
pub use quasi_static::QuasiStaticSim;
pub use rapier::RapierSim;
pub use rapier3d::{BACK_OFF, FRAME_RATE, Frame3, Pose3, Rapier3dSim, TOPPLE_ANGLE};

use std::time::Instant;

use glam::DVec2;
use serde::Serialize;

use crate::error::Result;
use crate::rules::Failure;
use crate::scene::{Config, Scene};
use crate::walls::arm_clearance;

/// A disc whose centre moved less than this did not move (m).
pub const MOVE_TOL: f64 = 1e-4;

/// Physical constants shared by both backends, with documented defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicsParams {
    /// Mass of every cylinder (kg).
    pub disc_mass: f64,
    /// Coulomb friction coefficient between a cylinder and the shelf floor.
    pub floor_friction: f64,
    /// Friction coefficient of cylinder–cylinder and arm–cylinder contacts.
    pub contact_friction: f64,
    /// Gravity (m/s²); with `floor_friction` it sets the sliding deceleration μg.
    pub gravity: f64,
    /// rapier2d's time step (s).
    pub dt: f64,
    /// The 3D evaluator's time step (s): the reference's own, chosen where
    /// its verdicts have converged in the step (docs/physics.md, "The
    /// step").
    pub eval_dt: f64,
    /// How long the 3D evaluator's arm averages its contact force over
    /// before it compares it with `arm.max_force` (s): the filter of a
    /// compliant arm's force reading, so the stall does not depend on
    /// `eval_dt`.
    pub force_window: f64,
    /// Longest the discs may coast after the arm stops (s).
    pub settle_time: f64,
    /// Longest arm advance per GPU substep (m).
    pub max_step: f64,
    /// Projection iterations per GPU substep.
    pub iterations: u32,
    /// A cylinder still deeper than this into the arm, a wall or another
    /// cylinder after a step's contact solve has been jammed (m).
    pub jam_depth: f64,
    /// Most projection passes of a round the kernel takes in a substep
    /// whose residual overlap exceeds `jam_depth`, to tell a long pushed
    /// chain (which relaxes) from a jam (which does not); a round that
    /// stalls with the grip gets a second with the friction alone
    /// (docs/physics.md, "Planning: the 2D backends").
    pub jam_iterations: u32,
    /// Most substeps the kernel computes for one job in one dispatch. A job
    /// with more pauses there and the next dispatch goes on from its state
    /// on the device, to the same result, so no dispatch runs long enough
    /// to meet a GPU driver's watchdog (a few seconds on common drivers;
    /// one substep of a 255-disc job is at most 32 relaxation passes).
    pub dispatch_substeps: u32,
    /// Whether rapier2d's discs may spin about their axes, slowed by the
    /// floor's friction torque (`spin_friction`·μ_f·m·g·r). On by default:
    /// the 3D evaluator's cylinders turn as they roll on each other, and
    /// `cargo bench --bench model_gap` measures spinning discs nearer to it
    /// than fixed headings (BENCHMARKS.md, "The 2D models against the 3D
    /// evaluator"). The kernel's discs carry no orientation, but a contact's
    /// friction turns them by [`PhysicsParams::centre_slip`] when on.
    pub disc_spin: bool,
    /// The floor's friction torque on a spinning rapier2d disc over
    /// μ_f·m·g·r: 2/3 for the uniform pressure of a flat base, 1 for a base
    /// that bears on its rim (the 3D evaluator's: parry takes a cylinder's
    /// cap for the square inscribed in its rim). `cargo bench --bench
    /// model_gap` with `GAP_SPIN_FRICTION` measures both (BENCHMARKS.md,
    /// "The 2D models against the 3D evaluator"). The kernel's floor is
    /// [`PhysicsParams::lead_load`]'s.
    pub spin_friction: f64,
    /// The share of a pushed cylinder's weight its leading edge bears, in
    /// the kernel's floor model: the rest bears evenly on the rim of its
    /// base (the 3D evaluator's base, and a can's or a bottle's). The arm and
    /// its neighbours push a cylinder at mid-height, so the floor's friction
    /// tips its pressure towards the way it slides; a cylinder loaded at its
    /// leading edge turns less ([`PhysicsParams::centre_slip`]) and takes
    /// less force to drag sideways ([`PhysicsParams::grip`]). 0 for a level
    /// load; `cargo bench --bench model_gap` with `GAP_LEAD_LOAD` measures
    /// it against the 3D evaluator (docs/physics.md, "The kernel").
    pub lead_load: f64,
}

impl Default for PhysicsParams {
    fn default() -> Self {
        PhysicsParams {
            disc_mass: 0.25,
            floor_friction: 0.4,
            contact_friction: 0.3,
            gravity: 9.81,
            dt: 1.0 / 60.0,
            eval_dt: 1.0 / 240.0,
            force_window: 0.04,
            settle_time: 0.5,
            max_step: 0.002,
            iterations: 2,
            jam_depth: 0.002,
            jam_iterations: 32,
            dispatch_substeps: 1024,
            disc_spin: true,
            spin_friction: 2.0 / 3.0,
            lead_load: 0.25,
        }
    }
}

impl PhysicsParams {
    /// The share of a contact's tangential slip that friction takes out of
    /// a disc's centre in the kernel, the rest turning the disc: for a disc
    /// that slides quasi-statically on the floor, pushed at the rim behind
    /// it, with a share w = `lead_load` of its weight on its leading edge
    /// and the rest even on its rim, (1 + 3w) / (3 + 5w) (the torque balance
    /// of docs/physics.md, "The kernel"); 1 when discs do not spin.
    pub fn centre_slip(&self) -> f64 {
        if self.disc_spin {
            let w = self.lead_load;
            (1.0 + 3.0 * w) / (3.0 + 5.0 * w)
        } else {
            1.0
        }
    }

    /// How far a contact's friction can drag a disc sideways in the kernel,
    /// per unit of the push along its normal, over the friction
    /// coefficient: a disc loaded at its leading edge turns about it, so a
    /// sideways force moves it further than it would a disc that only
    /// slides, (1 + 3w) / ((1 − w)(1 + 2w)) with w = `lead_load`; 1 when
    /// discs do not spin.
    pub fn grip(&self) -> f64 {
        if self.disc_spin {
            let w = self.lead_load;
            (1.0 + 3.0 * w) / ((1.0 - w) * (1.0 + 2.0 * w))
        } else {
            1.0
        }
    }
}

/// One rollout: the arm follows `path` (tip waypoints, shelf frame) with its
/// link pointing back along `heading`, starting from `start`. A job borrows
/// its configuration and path, so the candidates of one node share them.
#[derive(Clone, Copy, Debug)]
pub struct Job<'a> {
    /// The scene (shelf, radii, arm).
    pub scene: &'a Scene,
    /// Where every cylinder is before the push.
    pub start: &'a Config,
    /// Tip waypoints.
    pub path: &'a [DVec2],
    /// Unit heading of the arm link (tip minus tail direction).
    pub heading: DVec2,
    /// This job's world: [`PhysicsDraw::NOMINAL`] but under model noise.
    pub physics: PhysicsDraw,
    /// A pick's grasp: where the tool closes and on which obstacle; `None`
    /// for a push.
    pub grasp: Option<Grasp>,
}

/// What one rollout did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Outcome {
    /// Final obstacle centres (the start, if the state went non-finite).
    #[serde(skip)]
    pub end: Config,
    /// Indices of the obstacles that moved more than [`MOVE_TOL`].
    pub moved: Vec<usize>,
    /// A cylinder left the shelf (over the open edge or through a wall).
    pub left_shelf: bool,
    /// The arm capsule touched a wall somewhere along the path.
    pub arm_hit_wall: bool,
    /// The state went non-finite (NaN or infinite); `end` is then `start`.
    pub non_finite: bool,
    /// A cylinder stayed deeper than `jam_depth` into the arm, a wall or
    /// another cylinder after a contact solve: a rigid arm would have jammed
    /// it. The rollout stops there, so `end` is the state at the jam.
    pub jammed: bool,
    /// The 3D evaluator's arm passed `arm.max_force` and stalled (it backed
    /// off and retracted); never set by the 2D backends.
    pub stalled: bool,
    /// A cylinder tilted more than 30° (3D evaluator only).
    pub toppled: bool,
    /// A cylinder fell off the shelf: its centre ended below the floor's
    /// top (3D evaluator only).
    pub fell: bool,
    /// Simulation steps taken. The quasi-static model counts the
    /// contact-free substeps it skips (exactly) here too, and rapier2d the
    /// steps of the arm's approach it need not take ([`Approach`]).
    pub substeps: u64,
    /// Simulation steps computed: `substeps` less the skipped ones.
    pub executed_substeps: u64,
    /// A pick whose tool closed on nothing: the cylinder was not within its
    /// reach at the grasp ([`Grasp::captures`]), and stays on the shelf.
    pub missed_grasp: bool,
}

impl Outcome {
    /// Builds the outcome of a rollout from its start and end states.
    /// Discs that moved less than [`MOVE_TOL`] keep their start position
    /// exactly, so float noise never reads as a change of configuration.
    pub fn from_states(job: &Job, end: Config, substeps: u64) -> Outcome {
        Outcome::from_run(job, end, substeps, None)
    }

    /// [`Outcome::from_states`] of a pick whose tool held its cylinder at
    /// `held` from the tip (`None`: it closed on nothing): the cylinder is
    /// set down at `arm.place` and removed, and a wall it touched on the
    /// way is the arm's.
    pub fn from_run(job: &Job, mut end: Config, substeps: u64, held: Option<DVec2>) -> Outcome {
        let finite = end.target.is_finite() && end.present().all(|(_, p)| p.is_finite());
        let mut moved = Vec::new();
        if finite {
            for (i, s) in job.start.present() {
                let e = &mut end.obstacles[i];
                if e.distance(s) > MOVE_TOL {
                    moved.push(i);
                } else {
                    *e = s;
                }
            }
            if end.target.distance(job.start.target) <= MOVE_TOL {
                end.target = job.start.target;
            }
        } else {
            end = job.start.clone();
        }
        let hold = job.grasp.zip(held.filter(|_| finite));
        if let Some((g, _)) = hold {
            end.remove(g.object, DVec2::from(job.scene.arm.place_point()));
        }
        let left_shelf = finite
            && std::iter::once(end.target)
                .chain(end.present().map(|(_, p)| p))
                .any(|p| off_shelf(job.scene, p));
        let held_hit_wall = hold.is_some_and(|(g, off)| held_hits_wall(job, g.at, off));
        Outcome {
            end,
            moved,
            left_shelf,
            arm_hit_wall: arm_hits_wall(job) || held_hit_wall,
            non_finite: !finite,
            jammed: false,
            stalled: false,
            toppled: false,
            fell: false,
            substeps,
            executed_substeps: substeps,
            missed_grasp: job.grasp.is_some() && held.is_none(),
        }
    }

    /// True when the push broke a rule: anything left the shelf, the arm hit a
    /// wall or jammed a cylinder, a cylinder toppled, or the state went
    /// non-finite. A stall alone breaks none: the push is judged from where
    /// the arm backed off.
    pub fn broke_rule(&self) -> bool {
        self.failure().is_some()
    }

    /// The first rule the push broke, as planners and execution report it.
    pub fn failure(&self) -> Option<Failure> {
        if self.non_finite {
            Some(Failure::NonFinite)
        } else if self.fell {
            Some(Failure::Fell)
        } else if self.left_shelf {
            Some(Failure::LeftShelf)
        } else if self.arm_hit_wall {
            Some(Failure::ArmHitWall)
        } else if self.jammed {
            Some(Failure::Jammed)
        } else if self.toppled {
            Some(Failure::Toppled)
        } else {
            None
        }
    }
}

/// A centre over the open edge (the cylinder falls), or beyond a wall's face
/// (it went through the wall).
fn off_shelf(scene: &Scene, p: DVec2) -> bool {
    p.x < 0.0 || p.x > scene.shelf.depth || p.y < 0.0 || p.y > scene.shelf.width
}

/// The arm moves by translations, so checking each waypoint is exact: along
/// a translation the clearance to a convex wall is concave.
fn arm_hits_wall(job: &Job) -> bool {
    job.path
        .iter()
        .any(|&p| arm_clearance(job.scene, p, job.heading) < 0.0)
}

/// Whether a held cylinder, `offset` from the tip from waypoint `from` on,
/// is carried into a wall: deeper into one at some waypoint than it stood
/// when taken. A cylinder resting against a wall stands in it by the
/// physics' contact penetration, and drawn out along the wall it only
/// slides there; carried towards the wall it cuts in. Exact at the
/// waypoints, as the walls are convex and it moves in straight lines
/// between them.
fn held_hits_wall(job: &Job, from: usize, offset: DVec2) -> bool {
    let s = job.scene;
    let r = s.object_radius;
    let depth = |c: DVec2| {
        (r - c.y)
            .max(c.y - (s.shelf.width - r))
            .max(c.x - (s.shelf.depth - r))
    };
    let Some(&taken) = job.path.get(from) else {
        return false;
    };
    let allowed = depth(taken + offset).max(0.0) + WALL_TOL;
    job.path.iter().skip(from).any(|&w| {
        let c = w + offset;
        c.x >= 0.0 && depth(c) > allowed
    })
}

/// How far a held cylinder may press into a wall before it has touched it
/// (m): float noise on a cylinder carried along a wall.
const WALL_TOL: f64 = 1e-6;

/// The physics that replays a plan to judge it.
pub trait Evaluator: Send + Sync {
    /// Which evaluator it is.
    fn kind(&self) -> EvaluatorChoice;
    /// One push from its start configuration.
    fn replay(&self, job: &Job) -> Outcome;
    /// As [`Evaluator::replay`], handing `frame` the bodies as the push
    /// goes, for a recording; an evaluator without 3D bodies hands none.
    fn replay_observed(&self, job: &Job, frame: &mut dyn FnMut(&Frame3)) -> Outcome {
        let _ = frame;
        self.replay(job)
    }
}

impl Evaluator for RapierSim {
    fn kind(&self) -> EvaluatorChoice {
        EvaluatorChoice::TwoD
    }
    fn replay(&self, job: &Job) -> Outcome {
        self.rollout(job)
    }
}

impl Evaluator for Rapier3dSim {
    fn kind(&self) -> EvaluatorChoice {
        EvaluatorChoice::ThreeD
    }
    fn replay(&self, job: &Job) -> Outcome {
        self.rollout(job)
    }
    fn replay_observed(&self, job: &Job, frame: &mut dyn FnMut(&Frame3)) -> Outcome {
        self.rollout_observed(job, Some(frame))
    }
}

/// Which evaluator judges executed plans.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(try_from = "String")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum EvaluatorChoice {
    /// rapier2d, the planners' own CPU physics.
    #[serde(rename = "2d")]
    #[cfg_attr(feature = "cli", value(name = "2d"))]
    TwoD,
    /// rapier3d, the reference physics (the default).
    #[default]
    #[serde(rename = "3d")]
    #[cfg_attr(feature = "cli", value(name = "3d"))]
    ThreeD,
}

impl EvaluatorChoice {
    /// The evaluator itself.
    pub fn evaluator(self, params: PhysicsParams) -> Box<dyn Evaluator> {
        match self {
            EvaluatorChoice::TwoD => Box::new(RapierSim::new(params)),
            EvaluatorChoice::ThreeD => Box::new(Rapier3dSim::new(params)),
        }
    }

    /// The other one.
    pub fn other(self) -> Self {
        match self {
            EvaluatorChoice::TwoD => EvaluatorChoice::ThreeD,
            EvaluatorChoice::ThreeD => EvaluatorChoice::TwoD,
        }
    }

    /// `"2d"` or `"3d"`, as results record it.
    pub fn as_str(self) -> &'static str {
        match self {
            EvaluatorChoice::TwoD => "2d",
            EvaluatorChoice::ThreeD => "3d",
        }
    }
}

impl std::str::FromStr for EvaluatorChoice {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "3d" => Ok(EvaluatorChoice::ThreeD),
            "2d" => Ok(EvaluatorChoice::TwoD),
            _ => Err(format!("--evaluator must be 3d or 2d, got {s:?}")),
        }
    }
}

impl TryFrom<String> for EvaluatorChoice {
    type Error = String;

    fn try_from(s: String) -> std::result::Result<Self, String> {
        s.parse()
    }
}

impl std::fmt::Display for EvaluatorChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Where a device backend's computed substeps ran.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DeviceSplit {
    /// Computed on the device.
    pub device: u64,
    /// Computed on the CPU copy: jobs too big for a workgroup, and the rest
    /// of those with a substep that alone passes llvmpipe's loop limit.
    pub cpu_copy: u64,
}

/// Which backend runs, on which adapter, and why it was chosen.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct BackendInfo {
    /// Which simulator it is (`name` in JSON).
    #[serde(rename = "name")]
    pub kind: BackendKind,
    /// The adapter (GPU) or the CPU engine.
    pub adapter: String,
    /// Why this backend was chosen.
    pub reason: String,
}

/// A transition model over batches of jobs.
pub trait Simulator: Send + Sync {
    /// Which backend this is.
    fn info(&self) -> BackendInfo;
    /// Substeps computed so far on the device, and on a CPU copy of its
    /// model where the device could not finish a job; `None` for a backend
    /// with no device.
    fn device_split(&self) -> Option<DeviceSplit> {
        None
    }
    /// Runs every job; the outcomes are in job order.
    fn run(&self, jobs: &[Job]) -> Result<Vec<Outcome>>;

    /// Runs the batch, but jobs not started by `deadline` come back as `None`,
    /// so a time limit holds inside a wide batch. By default the batch goes
    /// in chunks with the deadline checked between them; a backend whose
    /// whole batch is one fast dispatch overrides this to run it at once.
    fn run_within(&self, jobs: &[Job], deadline: Instant) -> Result<Vec<Option<Outcome>>> {
        let chunk = 2 * rayon::current_num_threads().max(1);
        let mut out = Vec::with_capacity(jobs.len());
        for part in jobs.chunks(chunk) {
            if Instant::now() >= deadline {
                out.resize(jobs.len(), None);
                break;
            }
            out.extend(self.run(part)?.into_iter().map(Some));
        }
        Ok(out)
    }
}
