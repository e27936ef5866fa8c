use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use phpush::backend::{BackendChoice, select};
use phpush::error::Error;
use phpush::execute::TrialSettings;
use phpush::planner::{Budget, PlanSettings, planner_by_name};
use phpush::report::{Context, RunSettings, solve};
use phpush::scene::load_scene;
use phpush::sim::{EvaluatorChoice, PhysicsParams};
use phpush::uncertainty::Uncertainty;

/// Options shared by `solve` and `bench`.
#[derive(clap::Args, Debug, Clone)]
pub struct PlanOpts {
    /// Simulator the planner uses: auto picks the GPU on a hardware adapter,
    /// else rapier2d; cpu forces rapier2d; gpu forces the WGSL kernel.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: BackendChoice,
    /// Planning budget per scene and planner (s).
    #[arg(long, default_value_t = 300.0)]
    pub time_limit: f64,
    /// Most search nodes per solve.
    #[arg(long, default_value_t = Budget::default().max_nodes)]
    pub max_nodes: usize,
    /// Most pushes per plan.
    #[arg(long, default_value_t = Budget::default().max_depth)]
    pub max_depth: usize,
    /// Seed of the sampling planners (grtc, random) and of the noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Pose noise σ_p of the trials: std. dev. of every cylinder's x and y
    /// in the true world (m); the planner sees the nominal poses.
    #[arg(long, default_value_t = 0.0)]
    pub pose_noise: f64,
    /// Actuation noise σ_a of the trials: std. dev. of every executed arm
    /// waypoint inside the shelf (m).
    #[arg(long, default_value_t = 0.0)]
    pub actuation_noise: f64,
    /// Executions of each plan under the noise, each in its own seeded world
    /// (run when there is noise or --closed-loop; the nominal execution is
    /// always run as well).
    #[arg(long, default_value_t = TrialSettings::default().trials)]
    pub trials: usize,
    /// Particles per belief of the robust planners (rphia, rphis): each
    /// candidate push is simulated on every one.
    #[arg(long, default_value_t = PlanSettings::default().particles)]
    pub particles: usize,
    /// Share of their particles the robust planners must bring to the goal,
    /// in (0, 1].
    #[arg(long, default_value_t = PlanSettings::default().confidence)]
    pub confidence: f64,
    /// Run the trials as a robot does: execute one push, observe the world
    /// through fresh pose noise, replan from the observation with the same
    /// planner, up to --max-depth pushes in all.
    #[arg(long)]
    pub closed_loop: bool,
    /// A push or an episode that moves the target further than this fails (m).
    #[arg(long, default_value_t = 0.05)]
    pub max_target_shift: f64,
    /// How far beyond Π(X)'s edge (m) the improved planners (phia+, phis+,
    /// rphia, rphis) aim to push what they clear; where no plan gets that
    /// far they take one that meets the rule. 0 plans to the rule itself.
    #[arg(long, default_value_t = PlanSettings::default().clearance)]
    pub clearance: f64,
    /// Physics that judges the executed plan: 3d (rapier3d, the reference:
    /// cylinders that can topple and fall, a force-limited arm) or 2d
    /// (rapier2d). The result records both verdicts.
    #[arg(long, value_enum, default_value = "3d")]
    pub evaluator: EvaluatorChoice,
}

impl PlanOpts {
    /// The run's settings from the flags; bad numbers are usage errors.
    pub fn run_settings(&self) -> phpush::Result<RunSettings> {
        let ok = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(v)
            } else {
                Err(Error::Input(format!(
                    "--{name} must be a finite number ≥ 0, got {v}"
                )))
            }
        };
        let time = ok("time-limit", self.time_limit)?;
        if time > MAX_TIME_LIMIT {
            return Err(Error::Input(format!(
                "--time-limit must be at most {MAX_TIME_LIMIT} s (a year), got {time}"
            )));
        }
        let trials = self.trial_settings(ok("max-target-shift", self.max_target_shift)?)?;
        if self.particles == 0 || self.particles > MAX_PARTICLES {
            return Err(Error::Input(format!(
                "--particles must be between 1 and {MAX_PARTICLES}, got {}",
                self.particles
            )));
        }
        if !(self.confidence > 0.0 && self.confidence <= 1.0) {
            return Err(Error::Input(format!(
                "--confidence must be in (0, 1], got {}",
                self.confidence
            )));
        }
        let plan = PlanSettings {
            particles: self.particles,
            confidence: self.confidence,
            budget: Budget {
                time: Duration::from_secs_f64(time),
                max_nodes: self.max_nodes,
                max_depth: self.max_depth,
            },
            clearance: clearance(self.clearance)?,
            seed: self.seed,
            ..PlanSettings::default()
        };
        Ok(RunSettings::new(
            plan,
            trials,
            self.closed_loop,
            self.evaluator,
        ))
    }

    fn trial_settings(&self, max_target_shift: f64) -> phpush::Result<TrialSettings> {
        let noise = Uncertainty::new(self.pose_noise, self.actuation_noise)
            .map_err(|e| Error::Input(format!("--pose-noise/--actuation-noise: {e}")))?;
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
            max_target_shift,
        })
    }
}

/// `--clearance`, refused past [`MAX_CLEARANCE`]: a corridor that wide
/// would take in the whole shelf.
fn clearance(v: f64) -> phpush::Result<f64> {
    if v.is_finite() && (0.0..=MAX_CLEARANCE).contains(&v) {
        Ok(v)
    } else {
        Err(Error::Input(format!(
            "--clearance must be between 0 and {MAX_CLEARANCE} m, got {v}"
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
/// Most particles per belief: each multiplies every search layer's batch.
const MAX_PARTICLES: usize = 4096;

/// Plans a push sequence for one scene, then executes it on rapier.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scene file (format and frames: docs/scene-format.md).
    scene: PathBuf,
    /// phia, phis, phia+, phis+, rphia, rphis, ooa, grtc or random.
    #[arg(long, default_value = "phis+")]
    planner: String,
    #[command(flatten)]
    opts: PlanOpts,
    /// Print the result as one JSON document (every field, with units:
    /// docs/results.md).
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> phpush::Result<ExitCode> {
    let settings = a.opts.run_settings()?;
    let planner = planner_by_name(&a.planner)?;
    let scene = load_scene(&a.scene)?;
    let backend = select(a.opts.backend, PhysicsParams::default())?;
    say!(
        "solve",
        "backend: {} ({}); {}",
        backend.info.name,
        backend.info.adapter,
        backend.info.reason
    );
    let ctx = Context {
        sim: backend.sim.as_ref(),
        info: &backend.info,
        run: &settings,
    };
    let path = a.scene.display().to_string();
    let r = solve(&scene, &path, planner.as_ref(), &ctx)?;
    if a.json {
        super::print_json(&r);
    } else {
        let under_noise = r.trials.as_ref().map_or(String::new(), |t| {
            format!(
                ", {:.0}% of {} trials under noise",
                100.0 * t.success_rate,
                t.trials
            )
        });
        println!(
            "{}: {} {} in {} pushes{under_noise}, planning {:.3} s, execution {:.1} s, {} nodes",
            a.scene.display(),
            a.planner,
            if r.success { "succeeded" } else { "failed" },
            r.actions.len(),
            r.planning_time_s,
            r.execution_time_s,
            r.nodes_expanded,
        );
    }
    Ok(if r.success {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
