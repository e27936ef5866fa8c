use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use serde_json::{Value, json};

use phpush::backend::{BackendChoice, select};
use phpush::error::Error;
use phpush::execute::{ExecuteParams, Execution, execute};
use phpush::planner::{Action, Budget, Plan, PlanSettings, planner_by_name};
use phpush::scene::{Config, Scene, load_scene};
use phpush::sim::{BackendInfo, EvaluatorChoice, Outcome, PhysicsParams, Simulator};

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
    /// Std. dev. of the initial cylinder positions at execution (m).
    #[arg(long, default_value_t = 0.0)]
    pub pose_noise: f64,
    /// Std. dev. of the executed arm waypoints (m).
    #[arg(long, default_value_t = 0.0)]
    pub actuation_noise: f64,
    /// A push or an episode that moves the target further than this fails (m).
    #[arg(long, default_value_t = 0.05)]
    pub max_target_shift: f64,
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
        ok("pose-noise", self.pose_noise)?;
        ok("actuation-noise", self.actuation_noise)?;
        Ok(PlanSettings {
            budget: Budget {
                time: Duration::from_secs_f64(time),
                max_nodes: self.max_nodes,
                max_depth: self.max_depth,
            },
            max_target_shift: ok("max-target-shift", self.max_target_shift)?,
            seed: self.seed,
            ..PlanSettings::default()
        })
    }

    /// Execution noise from the flags.
    pub fn execute_params(&self) -> ExecuteParams {
        ExecuteParams {
            pose_noise: self.pose_noise,
            actuation_noise: self.actuation_noise,
            seed: self.seed,
            max_target_shift: self.max_target_shift,
        }
    }
}

/// Plans a push sequence for one scene, then executes it on rapier.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scene file.
    scene: PathBuf,
    /// phia, phis, phia+, phis+, ooa, grtc or random.
    #[arg(long, default_value = "phis+")]
    planner: String,
    #[command(flatten)]
    opts: PlanOpts,
    /// Print the DESIGN's solve JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> phpush::Result<ExitCode> {
    let settings = a.opts.settings()?;
    let planner = planner_by_name(&a.planner)?;
    let scene = load_scene(&a.scene)?;
    let backend = select(a.opts.backend, PhysicsParams::default())?;
    eprintln!(
        "backend: {} ({}); {}",
        backend.info.name, backend.info.adapter, backend.info.reason
    );
    let doc = solve_one(
        &scene,
        &a.scene,
        planner.as_ref(),
        backend.sim.as_ref(),
        &backend.info,
        &settings,
        &a.opts,
    )?;
    let success = doc["success"].as_bool() == Some(true);
    if a.json {
        super::print_json(&doc);
    } else {
        println!(
            "{}: {} {} in {} pushes, planning {:.3} s, execution {:.1} s, {} nodes",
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

/// Plans and executes one scene; the DESIGN's solve JSON.
pub fn solve_one(
    scene: &Scene,
    path: &Path,
    planner: &dyn phpush::planner::Planner,
    sim: &dyn Simulator,
    info: &BackendInfo,
    settings: &PlanSettings,
    opts: &PlanOpts,
) -> phpush::Result<Value> {
    let plan = planner.plan(scene, sim, settings)?;
    Ok(report(scene, path, planner.name(), &plan, info, opts))
}

/// Executes `plan` on the chosen evaluator, and on the other one for its
/// verdict too; the DESIGN's solve JSON.
pub fn report(
    scene: &Scene,
    path: &Path,
    planner: &str,
    plan: &Plan,
    info: &BackendInfo,
    opts: &PlanOpts,
) -> Value {
    let params = PhysicsParams::default();
    let run = |e: EvaluatorChoice| {
        execute(
            scene,
            &plan.actions,
            e.evaluator(params).as_ref(),
            &opts.execute_params(),
        )
    };
    let exec = run(opts.evaluator);
    let other = run(opts.evaluator.other());
    let mut doc = solve_json(path, planner, plan, &exec, info);
    let verdict = |e: &Execution| json!({"success": e.success, "failure": e.failure});
    doc["verdicts"] = json!({
        exec.evaluator: verdict(&exec),
        other.evaluator: verdict(&other),
    });
    doc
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
