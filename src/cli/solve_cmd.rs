use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use serde_json::{Value, json};

use phpush::backend::{BackendChoice, select};
use phpush::error::Error;
use phpush::execute::{
    ExecuteParams, Execution, Loop, Replanner, TrialSettings, Trials, execute, run_trials,
};
use phpush::planner::{Action, Budget, Plan, PlanSettings, Planner, planner_by_name};
use phpush::scene::{Config, Scene, load_scene};
use phpush::sim::{BackendInfo, EvaluatorChoice, Outcome, PhysicsParams, Simulator};
use phpush::uncertainty::{NoiseSeeds, Uncertainty};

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
    /// Planner settings from the flags; bad numbers are usage errors.
    pub fn settings(&self) -> phpush::Result<PlanSettings> {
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
        let trials = self.trial_settings()?;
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
        Ok(PlanSettings {
            uncertainty: trials.noise,
            particles: self.particles,
            confidence: self.confidence,
            budget: Budget {
                time: Duration::from_secs_f64(time),
                max_nodes: self.max_nodes,
                max_depth: self.max_depth,
            },
            max_target_shift: ok("max-target-shift", self.max_target_shift)?,
            clearance: clearance(self.clearance)?,
            seed: self.seed,
            ..PlanSettings::default()
        })
    }

    /// The trials from the flags; `None` when there is nothing to try (no
    /// noise, open loop): every trial would be the nominal execution.
    pub fn trials(&self) -> Option<TrialSettings> {
        let t = self.trial_settings().ok()?;
        (!t.noise.is_exact() || self.closed_loop).then_some(t)
    }

    fn trial_settings(&self) -> phpush::Result<TrialSettings> {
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
            max_target_shift: self.max_target_shift,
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
    let settings = a.opts.settings()?;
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
        settings: &settings,
        opts: &a.opts,
    };
    let plan = planner.plan(&scene, ctx.sim, &settings)?;
    let doc = report(&scene, &a.scene, planner.as_ref(), &plan, &ctx)?;
    let success = doc["success"].as_bool() == Some(true);
    if a.json {
        super::print_json(&doc);
    } else {
        let under_noise = doc["success_rate"].as_f64().map_or(String::new(), |r| {
            format!(
                ", {:.0}% of {} trials under noise",
                100.0 * r,
                doc["trials"]
            )
        });
        println!(
            "{}: {} {} in {} pushes{under_noise}, planning {:.3} s, execution {:.1} s, {} nodes",
            a.scene.display(),
            a.planner,
            if success { "succeeded" } else { "failed" },
            doc["actions"].as_array().map_or(0, Vec::len),
            doc["planning_time_s"].as_f64().unwrap_or(0.0),
            doc["execution_time_s"].as_f64().unwrap_or(0.0),
            doc["nodes_expanded"],
        );
    }
    Ok(if success {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// What executing and reporting a plan needs besides the plan.
pub struct Context<'a> {
    /// The simulator the planner plans on (a closed loop replans on it).
    pub sim: &'a dyn Simulator,
    /// What that simulator is.
    pub info: &'a BackendInfo,
    /// The planner's settings.
    pub settings: &'a PlanSettings,
    /// The flags.
    pub opts: &'a PlanOpts,
}

/// Executes `plan` nominally on the chosen evaluator, and on the other one
/// for its verdict too, then runs the trials under noise if there are any;
/// the solve JSON.
pub fn report(
    scene: &Scene,
    path: &Path,
    planner: &dyn Planner,
    plan: &Plan,
    ctx: &Context,
) -> phpush::Result<Value> {
    let opts = ctx.opts;
    let params = PhysicsParams::default();
    let nominal = ExecuteParams {
        max_target_shift: opts.max_target_shift,
        ..ExecuteParams::default()
    };
    let run =
        |e: EvaluatorChoice| execute(scene, &plan.actions, e.evaluator(params).as_ref(), &nominal);
    let exec = run(opts.evaluator);
    let other = run(opts.evaluator.other());
    let mut doc = solve_json(path, planner.name(), plan, &exec, ctx.info);
    let verdict = |e: &Execution| json!({"success": e.success, "failure": e.failure});
    doc["verdicts"] = json!({
        exec.evaluator: verdict(&exec),
        other.evaluator: verdict(&other),
    });
    doc["run"] = provenance(opts, ctx.settings, &ctx.info.name);
    doc["scene_hash"] = json!(scene.content_hash());
    doc["noise"] = json!({"pose": opts.pose_noise, "actuation": opts.actuation_noise});
    doc["closed_loop"] = json!(opts.closed_loop);
    if let Some(t) = opts.trials() {
        let mode = if opts.closed_loop {
            Loop::Closed(Replanner {
                planner,
                sim: ctx.sim,
                settings: ctx.settings,
            })
        } else {
            Loop::Open
        };
        let seeds = NoiseSeeds::new(opts.seed, &path.to_string_lossy(), planner.name());
        let evaluator = opts.evaluator.evaluator(params);
        let trials = run_trials(scene, &plan.actions, evaluator.as_ref(), &seeds, &t, mode)?;
        add_trials(&mut doc, &trials);
    }
    Ok(doc)
}

/// What produced a result line, but for its noise and loop (which its key
/// holds): the version, the backend, the evaluator and every setting that
/// changes a plan or a verdict, with a fingerprint of them all. A resume
/// or a merge compares fingerprints.
pub fn provenance(opts: &PlanOpts, settings: &PlanSettings, backend: &str) -> Value {
    let evaluator = opts.evaluator.evaluator(PhysicsParams::default()).name();
    let b = &settings.budget;
    let fields = json!({
        "version": env!("CARGO_PKG_VERSION"),
        "backend": backend,
        "evaluator": evaluator,
        "time_limit_s": b.time.as_secs_f64(),
        "max_nodes": b.max_nodes,
        "max_depth": b.max_depth,
        "seed": settings.seed,
        "max_target_shift": settings.max_target_shift,
        "particles": settings.particles,
        "confidence": settings.confidence,
        "beam": settings.beam,
        "clearance": settings.clearance,
        "trials": opts.trials,
    });
    let fingerprint = phpush::hash::hex_digest(fields.to_string().as_bytes());
    json!({"fingerprint": fingerprint, "settings": fields})
}

/// The trial fields of a result line.
fn add_trials(doc: &mut Value, trials: &Trials) {
    doc["trials"] = json!(trials.trials);
    doc["successes"] = json!(trials.successes);
    doc["success_rate"] = json!(trials.success_rate());
    doc["trial_failures"] = json!(trials.failures);
    doc["pushes_executed"] = json!(trials.pushes);
    doc["replans"] = json!(trials.replans);
}

fn solve_json(
    path: &Path,
    planner: &str,
    plan: &Plan,
    exec: &Execution,
    info: &BackendInfo,
) -> Value {
    let actions: Vec<Value> = plan
        .actions
        .iter()
        .enumerate()
        .map(|(i, a)| action_json(a, exec.states.get(i), exec.outcomes.get(i)))
        .collect();
    json!({
        "scene": path.display().to_string(),
        "planner": planner,
        "status": plan.status,
        "success": exec.success,
        "failure": exec.failure,
        "actions": actions,
        "planning_time_s": plan.planning_time.as_secs_f64(),
        "execution_time_s": exec.execution_time,
        "nodes_expanded": plan.nodes_expanded,
        "rejected_pushes": plan.rejected,
        "plan_probability": plan.probability,
        "backend": info,
        "evaluator": exec.evaluator,
    })
}

fn action_json(a: &Action, state: Option<&Config>, out: Option<&Outcome>) -> Value {
    let pts = |v: &[glam::DVec2]| v.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>();
    json!({
        "primitive": a.primitive,
        "radius": a.radius,
        "objects": a.objects,
        "direction": a.direction,
        "heading": [a.heading.x, a.heading.y],
        "waypoints": pts(&a.waypoints),
        "state_after": state.map(|c| json!({
            "obstacles": pts(&c.obstacles),
            "target": [c.target.x, c.target.y],
        })),
        "jammed": out.is_some_and(|o| o.jammed),
        "stalled": out.is_some_and(|o| o.stalled),
        "failure": out.and_then(Outcome::failure),
    })
}
