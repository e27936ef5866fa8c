use std::time::Duration;

use serde::Deserialize;

use crate::backend::BackendChoice;
use crate::error::{Error, Result, readable};
use crate::execute::TrialSettings;
use crate::planner::verify::{Verify, VerifyParams};
use crate::planner::{Budget, PhimParams, PlanSettings, RobustParams};
use crate::rules::Rules;
use crate::scene::{Scene, Tool};
use crate::sim::{EvaluatorChoice, PhysicsParams};
use crate::uncertainty::Uncertainty;

use super::RunSettings;

/// The options of a solve or a bench run, as plain numbers: the flags of
/// `phpush solve` and `phpush bench`, and the keyword arguments of the
/// Python `phpush.solve` and `phpush.bench` (deserialized, so an unknown
/// one is an error naming it). [`RunOptions::default`] holds every default
/// once; [`RunOptions::validate`] checks them, with messages that name the
/// flag.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct RunOptions {
    /// Simulator the planner uses: auto picks the GPU on a hardware adapter,
    /// else rapier2d; cpu forces rapier2d; gpu forces the WGSL kernel.
    #[cfg_attr(feature = "cli", arg(long, value_enum, default_value = "auto"))]
    pub backend: BackendChoice,
    /// Planning budget per scene and planner (s).
    #[cfg_attr(feature = "cli", arg(long, default_value_t = RunOptions::default().time_limit))]
    pub time_limit: f64,
    /// Most search nodes per solve.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = RunOptions::default().max_nodes))]
    pub max_nodes: usize,
    /// Most pushes per plan.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = RunOptions::default().max_depth))]
    pub max_depth: usize,
    /// Seed of the sampling planners (grtc, random), of the particles of
    /// rphia, rphis and phim, and of the trials' noise.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = RunOptions::default().seed))]
    pub seed: u64,
    /// Pose noise σ_p of the trials: std. dev. of every cylinder's x and y
    /// in the true world (m); the planner sees the nominal poses.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = RunOptions::default().pose_noise))]
    pub pose_noise: f64,
    /// Actuation noise σ_a of the trials: std. dev. of every executed arm
    /// waypoint inside the shelf (m).
    #[cfg_attr(feature = "cli", arg(long, default_value_t = RunOptions::default().actuation_noise))]
    pub actuation_noise: f64,
    /// Model noise F of the trials and the robust planners' particles: each
    /// world's floor friction, contact friction and cylinder mass are the
    /// nominal times a uniform draw in [1 − F, 1 + F], its push height the
    /// nominal ± up to F·H/2; 0 to 0.5.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = RunOptions::default().model_noise))]
    pub model_noise: f64,
    /// The model noise the robust planners' particles draw, where it should
    /// differ from --model-noise (which sets both by default).
    #[cfg_attr(feature = "cli", arg(long))]
    pub belief_model_noise: Option<f64>,
    /// Executions of each plan under the noise, each in its own seeded world
    /// (run when there is noise or --closed-loop; the nominal execution is
    /// always run as well).
    #[cfg_attr(feature = "cli", arg(long, default_value_t = RunOptions::default().trials))]
    pub trials: usize,
    /// Particles per belief of the robust planners (rphia, rphis): each
    /// candidate push is simulated on every one; phim replays its best
    /// plans on as many worlds.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = RunOptions::default().particles))]
    pub particles: usize,
    /// Share of their particles the robust planners must bring to the goal,
    /// in (0, 1].
    #[cfg_attr(feature = "cli", arg(long, default_value_t = RunOptions::default().confidence))]
    pub confidence: f64,
    /// Run the trials as a robot does: execute one push, observe the world
    /// through fresh pose noise, replan from the observation with the same
    /// planner, up to --max-depth pushes in all.
    #[cfg_attr(feature = "cli", arg(long))]
    pub closed_loop: bool,
    /// A push or an episode that moves the target further than this fails (m).
    #[cfg_attr(feature = "cli", arg(long, default_value_t = RunOptions::default().max_target_shift))]
    pub max_target_shift: f64,
    /// How far beyond Π(X)'s edge (m) the improved planners (phia+, phis+,
    /// rphia, rphis, phim) aim to push what they clear; where no plan gets that
    /// far they take one that meets the rule. 0 plans to the rule itself.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = RunOptions::default().clearance))]
    pub clearance: f64,
    /// Physics that judges the executed plan: 3d (rapier3d, the reference:
    /// cylinders that can topple and fall, a force-limited arm) or 2d
    /// (rapier2d). The result records both verdicts.
    #[cfg_attr(feature = "cli", arg(long, value_enum, default_value = "3d"))]
    pub evaluator: EvaluatorChoice,
    /// PHIM's leaves per iteration, selected apart by virtual loss (0: 2 on
    /// the CPU, 64 on the GPU).
    #[cfg_attr(feature = "cli", arg(long, default_value_t = RunOptions::default().batch))]
    pub batch: usize,
    /// Whether the 2D models' discs may spin: rapier2d's turn, slowed by the
    /// floor's friction torque (planning on the CPU backend and the 2D
    /// verdict), and the kernel's friction leaves the share of a contact's
    /// slip their turn takes (planning on the GPU): on by default, `--disc-spin
    /// false` keeps their headings fixed. `cargo bench --bench model_gap`
    /// measures both against the 3D evaluator.
    #[cfg_attr(
        feature = "cli",
        arg(long, value_name = "BOOL", num_args = 0..=1, default_value_t = RunOptions::default().disc_spin,
            default_missing_value = "true", action = clap::ArgAction::Set)
    )]
    pub disc_spin: bool,
    /// Check plans in 3D before they are returned: a checked plan is
    /// executed on 16 worlds drawn as a robust planner's particles are (the
    /// nominal world for the others) and, where fewer succeed than
    /// --confidence asks (or the nominal fails), the planner goes on to its
    /// next goal or plans again with twice the clearance, up to
    /// --verify-attempts plans, returning the best by that share
    /// (`plan_probability_3d`). auto checks phis+, phia+, rphis and rphia,
    /// 3d every planner, none no planner.
    #[cfg_attr(feature = "cli", arg(long, value_enum, default_value = "auto"))]
    pub verify: Verify,
    /// Most plans a checked planner makes, the first included, before it
    /// returns the best by its 3D share.
    #[cfg_attr(feature = "cli", arg(long, value_name = "N", default_value_t = RunOptions::default().verify_attempts))]
    pub verify_attempts: usize,
    /// The 3D evaluator's time step (s), to check that a verdict has
    /// converged in the step (docs/physics.md, "The step").
    #[cfg_attr(feature = "cli", arg(long, default_value_t = RunOptions::default().eval_dt))]
    pub eval_dt: f64,
    /// What the improved and robust planners (phia+, phis+, rphia, rphis,
    /// phim) may do: push,pick, the default, picks obstacles off the shelf
    /// as well as pushing them, choosing by one cost (arm time plus two
    /// grasp times a pick); push keeps them to pushes.
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            value_enum,
            value_delimiter = ',',
            default_values_t = RunOptions::default().primitives,
            hide_default_value = true
        )
    )]
    #[serde(deserialize_with = "primitive_list")]
    pub primitives: Vec<PrimitiveKind>,
    /// The tool every scene's arm picks with, over the scene's `arm.tool`
    /// (default: the scene's, a gripper unless it says otherwise).
    #[cfg_attr(feature = "cli", arg(long, value_enum))]
    pub tool: Option<Tool>,
}

/// `primitives` as the CLI spells it, `"push,pick"`, or as a list.
fn primitive_list<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<Vec<PrimitiveKind>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Given {
        Text(String),
        List(Vec<PrimitiveKind>),
    }
    match Given::deserialize(d)? {
        Given::List(v) => Ok(v),
        Given::Text(s) => s
            .split(',')
            .map(|k| match k.trim() {
                "push" => Ok(PrimitiveKind::Push),
                "pick" => Ok(PrimitiveKind::Pick),
                other => Err(serde::de::Error::custom(format!(
                    "primitives: unknown primitive {other:?} (push, pick)"
                ))),
            })
            .collect(),
    }
}

/// A kind of action a planner may take (`--primitives`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum PrimitiveKind {
    /// Sweeps and straight pushes.
    Push,
    /// Picking one obstacle off the shelf.
    Pick,
}

impl RunOptions {
    /// Checks every option; a bad one is a usage error that names its flag.
    pub fn validate(&self) -> Result<()> {
        let ok = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(v)
            } else {
                Err(Error::Input(format!(
                    "--{name} must be a finite number ≥ 0, got {}",
                    readable(v)
                )))
            }
        };
        let time = ok("time-limit", self.time_limit)?;
        if time > MAX_TIME_LIMIT {
            return Err(Error::Input(format!(
                "--time-limit must be at most {MAX_TIME_LIMIT} s (a year), got {}",
                readable(time)
            )));
        }
        ok("max-target-shift", self.max_target_shift)?;
        self.belief_noise(self.trial_settings()?.noise)?;
        if self.verify_attempts == 0 || self.verify_attempts > MAX_VERIFY_ATTEMPTS {
            return Err(Error::Input(format!(
                "--verify-attempts must be between 1 and {MAX_VERIFY_ATTEMPTS}, got {}",
                self.verify_attempts
            )));
        }
        if self.particles == 0 || self.particles > MAX_PARTICLES {
            return Err(Error::Input(format!(
                "--particles must be between 1 and {MAX_PARTICLES}, got {}",
                self.particles
            )));
        }
        if !(self.confidence > 0.0 && self.confidence <= 1.0) {
            return Err(Error::Input(format!(
                "--confidence must be in (0, 1], got {}",
                readable(self.confidence)
            )));
        }
        if self.batch > MAX_BATCH {
            return Err(Error::Input(format!(
                "--batch must be at most {MAX_BATCH}, got {}",
                self.batch
            )));
        }
        clearance(self.clearance)?;
        self.physics()?;
        if !self.primitives.contains(&PrimitiveKind::Push) {
            return Err(Error::Input(
                "--primitives must include push (push or push,pick): every planner pushes".into(),
            ));
        }
        Ok(())
    }

    /// `scene` as these options run it: with `--tool`, its arm's tool.
    pub fn apply_to(&self, scene: &mut Scene) {
        if let Some(t) = self.tool {
            scene.arm.tool = t;
        }
    }

    /// The run's settings from the options, once [`RunOptions::validate`]
    /// passes.
    pub fn run_settings(&self) -> Result<RunSettings> {
        self.validate()?;
        let plan = PlanSettings {
            phim: PhimParams {
                batch: self.batch,
                ..PhimParams::default()
            },
            robust: RobustParams {
                particles: self.particles,
                confidence: self.confidence,
                ..RobustParams::default()
            },
            budget: Budget {
                time: Duration::from_secs_f64(self.time_limit),
                max_nodes: self.max_nodes,
                max_depth: self.max_depth,
            },
            clearance: self.clearance,
            seed: self.seed,
            picks: self.primitives.contains(&PrimitiveKind::Pick),
            ..PlanSettings::default()
        };
        let mut run = RunSettings::new(
            plan,
            self.trial_settings()?,
            self.closed_loop,
            self.evaluator,
        );
        run.physics = self.physics()?;
        run.verify = self.verify;
        run.verify_params.attempts = self.verify_attempts;
        run.tool = self.tool;
        run.plan.uncertainty = self.belief_noise(run.plan.uncertainty)?;
        Ok(run)
    }

    /// The physics these options ask for: the defaults, with `disc_spin`
    /// and `eval_dt`.
    pub fn physics(&self) -> Result<PhysicsParams> {
        if !(self.eval_dt.is_finite() && (MIN_EVAL_DT..=MAX_EVAL_DT).contains(&self.eval_dt)) {
            return Err(Error::Input(format!(
                "--eval-dt must be between {MIN_EVAL_DT} s and 1/{:.0} s, got {}",
                1.0 / MAX_EVAL_DT,
                readable(self.eval_dt)
            )));
        }
        Ok(PhysicsParams {
            disc_spin: self.disc_spin,
            eval_dt: self.eval_dt,
            ..PhysicsParams::default()
        })
    }

    /// The particles' noise: the trials' `noise`, with `belief_model_noise`
    /// where it is given.
    fn belief_noise(&self, noise: Uncertainty) -> Result<Uncertainty> {
        match self.belief_model_noise {
            None => Ok(noise),
            Some(f) => noise
                .with_model(f)
                .map_err(|e| Error::Input(format!("--belief-model-noise: {e}"))),
        }
    }

    fn trial_settings(&self) -> Result<TrialSettings> {
        let noise = Uncertainty::new(self.pose_noise, self.actuation_noise)
            .map_err(|e| Error::Input(format!("--pose-noise/--actuation-noise: {e}")))?
            .with_model(self.model_noise)
            .map_err(|e| Error::Input(format!("--model-noise: {e}")))?;
        if self.trials == 0 {
            return Err(Error::Input("--trials must be at least 1".into()));
        }
        if self.trials > MAX_TRIALS {
            return Err(Error::Input(format!(
                "--trials must be at most {MAX_TRIALS}, got {}",
                self.trials
            )));
        }
        Ok(TrialSettings {
            trials: self.trials,
            noise,
            rules: Rules {
                max_target_shift: self.max_target_shift,
            },
        })
    }
}

impl Default for RunOptions {
    fn default() -> Self {
        let plan = PlanSettings::default();
        RunOptions {
            backend: BackendChoice::Auto,
            time_limit: plan.budget.time.as_secs_f64(),
            max_nodes: plan.budget.max_nodes,
            max_depth: plan.budget.max_depth,
            seed: plan.seed,
            pose_noise: plan.uncertainty.pose,
            actuation_noise: plan.uncertainty.actuation,
            model_noise: plan.uncertainty.model,
            belief_model_noise: None,
            trials: TrialSettings::default().trials,
            particles: plan.robust.particles,
            confidence: plan.robust.confidence,
            closed_loop: false,
            max_target_shift: Rules::default().max_target_shift,
            clearance: plan.clearance,
            evaluator: EvaluatorChoice::default(),
            batch: plan.phim.batch,
            disc_spin: PhysicsParams::default().disc_spin,
            eval_dt: PhysicsParams::default().eval_dt,
            verify: Verify::default(),
            verify_attempts: VerifyParams::default().attempts,
            primitives: std::iter::once(PrimitiveKind::Push)
                .chain(plan.picks.then_some(PrimitiveKind::Pick))
                .collect(),
            tool: None,
        }
    }
}

/// `--clearance`, refused past [`MAX_CLEARANCE`]: a corridor that wide
/// would take in the whole shelf.
fn clearance(v: f64) -> Result<f64> {
    if v.is_finite() && (0.0..=MAX_CLEARANCE).contains(&v) {
        Ok(v)
    } else {
        Err(Error::Input(format!(
            "--clearance must be between 0 and {MAX_CLEARANCE} m, got {}",
            readable(v)
        )))
    }
}

/// Widest `--clearance` (m): more than a shelf's width.
const MAX_CLEARANCE: f64 = 1.0;
/// Longest planning budget (s): a year, far past any run, and well inside
/// what a `Duration` holds.
const MAX_TIME_LIMIT: f64 = 3.15e7;
/// Most trials a plan may take: each is a full execution in 3D.
const MAX_TRIALS: usize = 100_000;
/// Most plans `--verify-attempts` lets a checked planner make.
const MAX_VERIFY_ATTEMPTS: usize = 100;
/// Most PHIM leaves per iteration: each costs a batch of candidates.
const MAX_BATCH: usize = 4096;
/// Shortest `--eval-dt` (s): a 20 s push is then 100,000 steps.
const MIN_EVAL_DT: f64 = 2e-4;
/// Longest `--eval-dt` (s): the arm advances 3.3 mm a step at 0.1 m/s.
const MAX_EVAL_DT: f64 = 1.0 / 30.0;
/// Most particles per belief: each multiplies every search layer's batch.
const MAX_PARTICLES: usize = 4096;
