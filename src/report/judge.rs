use crate::error::Result;
use crate::execute::{
    ExecuteParams, Execution, Loop, Recorder, Replanner, TrialSettings, execute_observed,
    run_trials_observed,
};
use crate::planner::verify::{Verify, VerifyParams, verified};
use crate::planner::{Plan, PlanSettings, Planner};
use crate::scene::Scene;
use crate::sim::{BackendInfo, BackendKind, EvaluatorChoice, PhysicsParams, Simulator};
use crate::uncertainty::NoiseSeeds;

use super::record::{
    ActionReport, NoiseLevel, RunFields, SolveReport, TrialReport, Verdict, Verdicts,
};

/// How plans are made and judged: the planner's settings, the trials under
/// noise and the evaluator. The noise of `trials` is the noise the robust
/// planners plan against too ([`RunSettings::new`] keeps them one).
#[derive(Clone, Debug, Default)]
pub struct RunSettings {
    /// The planners' settings.
    pub plan: PlanSettings,
    /// Trials per plan, their noise and the target-shift limit of execution.
    pub trials: TrialSettings,
    /// Trials replan after every push from a noisy observation.
    pub closed_loop: bool,
    /// The physics that judges a plan (the other one gives its verdict too).
    pub evaluator: EvaluatorChoice,
    /// The evaluators' physics.
    pub physics: PhysicsParams,
    /// Which planners' plans are checked in 3D before they are returned
    /// (`--verify`).
    pub verify: Verify,
    /// How they are checked.
    pub verify_params: VerifyParams,
    /// The tool every scene's arm picks with (`--tool`), recorded in the
    /// run; `None` keeps each scene's. [`crate::report::RunOptions::apply_to`]
    /// sets it on the scenes.
    pub tool: Option<crate::scene::Tool>,
}

impl RunSettings {
    /// Settings whose planners and trials share one noise model and one
    /// target-shift limit (those of `trials`).
    pub fn new(
        plan: PlanSettings,
        trials: TrialSettings,
        closed_loop: bool,
        evaluator: EvaluatorChoice,
    ) -> Self {
        RunSettings {
            plan: PlanSettings {
                uncertainty: trials.noise,
                rules: trials.rules,
                ..plan
            },
            trials,
            closed_loop,
            evaluator,
            physics: PhysicsParams::default(),
            verify: Verify::default(),
            verify_params: VerifyParams::default(),
            tool: None,
        }
    }

    /// Whether trials run: with noise, or in a closed loop (without either,
    /// every trial would be the nominal execution).
    pub fn runs_trials(&self) -> bool {
        !self.trials.noise.is_exact() || self.closed_loop
    }

    /// The noise, as a report records it.
    pub fn noise(&self) -> NoiseLevel {
        NoiseLevel {
            pose: self.trials.noise.pose,
            actuation: self.trials.noise.actuation,
            model: self.trials.noise.model,
        }
    }

    /// Every setting that changes a plan or a verdict, for a report's `run`.
    pub fn fields(&self, backend: BackendKind) -> RunFields {
        let s = &self.plan;
        RunFields {
            version: env!("CARGO_PKG_VERSION").into(),
            backend: backend.to_string(),
            evaluator: self.evaluator.to_string(),
            time_limit_s: s.budget.time.as_secs_f64(),
            max_nodes: s.budget.max_nodes,
            max_depth: s.budget.max_depth,
            seed: s.seed,
            max_target_shift: s.rules.max_target_shift,
            particles: s.robust.particles,
            confidence: s.robust.confidence,
            beam: s.robust.beam,
            clearance: s.clearance,
            trials: self.trials.trials,
            batch: s.phim.batch,
            disc_spin: self.physics.disc_spin,
            eval_dt_s: Some(self.physics.eval_dt),
            belief_model_noise: (s.uncertainty.model != self.trials.noise.model)
                .then_some(s.uncertainty.model),
            verify: (self.verify != Verify::None).then(|| self.verify.name().to_string()),
            verify_attempts: (self.verify != Verify::None
                && self.verify_params.attempts != VerifyParams::default().attempts)
                .then_some(self.verify_params.attempts),
            primitives: s.picks.then(|| "push,pick".to_string()),
            tool: self.tool,
        }
    }
}

/// What judging a plan needs besides the plan.
#[derive(Clone, Copy)]
pub struct Context<'a> {
    /// The simulator the planner plans on (a closed loop replans on it).
    pub sim: &'a dyn Simulator,
    /// What that simulator is.
    pub info: &'a BackendInfo,
    /// The settings.
    pub run: &'a RunSettings,
    /// Where the 3D episodes go, when they are recorded (`--record`): the
    /// nominal one and each trial's.
    pub record: Option<&'a dyn Recorder>,
}

/// Executes `plan` nominally on the chosen evaluator, and on the other one
/// for its verdict too, then runs the trials under noise if there are any.
/// `scene_file` names the scene as the user gave it; the trials' seeds
/// derive from its file name.
pub fn judge(
    scene: &Scene,
    scene_file: &str,
    planner: &dyn Planner,
    plan: &Plan,
    ctx: &Context,
) -> Result<SolveReport> {
    let run = ctx.run;
    let nominal = ExecuteParams {
        rules: run.trials.rules,
        ..ExecuteParams::default()
    };
    // Only the 3D episodes are recorded: the 2D ones have no bodies to show.
    let recorder = |e: EvaluatorChoice| ctx.record.filter(|_| e == EvaluatorChoice::ThreeD);
    let exec_on = |e: EvaluatorChoice| {
        let observer = recorder(e).map(|r| r.episode(None));
        let evaluator = e.evaluator(run.physics);
        execute_observed(scene, &plan.actions, evaluator.as_ref(), &nominal, observer)
    };
    let exec = exec_on(run.evaluator);
    let other = exec_on(run.evaluator.other());
    let trials = if run.runs_trials() {
        let mode = if run.closed_loop {
            Loop::Closed(Replanner {
                planner,
                sim: ctx.sim,
                settings: &run.plan,
            })
        } else {
            Loop::Open
        };
        let seeds = NoiseSeeds::new(run.plan.seed, scene_file, planner.name());
        let evaluator = run.evaluator.evaluator(run.physics);
        let t = run_trials_observed(
            scene,
            &plan.actions,
            evaluator.as_ref(),
            &seeds,
            &run.trials,
            mode,
            recorder(run.evaluator),
        )?;
        Some(TrialReport {
            trials: t.trials,
            successes: t.successes,
            success_rate: t.success_rate(),
            trial_failures: t
                .failures
                .iter()
                .map(|(k, v)| (k.to_string(), *v))
                .collect(),
            pushes_executed: t.pushes,
            replans: t.replans,
        })
    } else {
        None
    };
    let verdict = |e: &Execution| Verdict {
        success: e.success,
        failure: e.failure.map(|f| f.to_string()),
    };
    let (three_d, two_d) = if exec.evaluator == EvaluatorChoice::ThreeD {
        (verdict(&exec), verdict(&other))
    } else {
        (verdict(&other), verdict(&exec))
    };
    Ok(SolveReport {
        scene: scene_file.to_string(),
        planner: planner.name().to_string(),
        status: plan.status,
        success: exec.success,
        failure: exec.failure.map(|f| f.to_string()),
        actions: plan
            .actions
            .iter()
            .enumerate()
            .map(|(i, a)| ActionReport::new(a, exec.states.get(i), exec.outcomes.get(i)))
            .collect(),
        planning_time_s: plan.planning_time.as_secs_f64(),
        execution_time_s: exec.execution_time,
        nodes_expanded: plan.nodes_expanded,
        rejected_pushes: plan
            .rejected
            .iter()
            .map(|(k, v)| (k.to_string(), *v))
            .collect(),
        plan_probability: plan.probability,
        plan_probability_3d: plan.probability_3d,
        backend: ctx.info.clone(),
        evaluator: exec.evaluator.to_string(),
        verdicts: Verdicts { three_d, two_d },
        run: run.fields(ctx.info.kind).record(),
        scene_hash: scene.content_hash(),
        noise: run.noise(),
        closed_loop: run.closed_loop,
        iterations: plan.iterations,
        rollouts: plan.rollouts,
        trials,
        folder: None,
        shard: None,
    })
}

/// Plans `scene` with `planner` on `sim` and judges the plan: the whole of
/// `phpush solve`, as a library call.
pub fn solve(
    scene: &Scene,
    scene_file: &str,
    planner: &dyn Planner,
    ctx: &Context,
) -> Result<SolveReport> {
    let plan = planner.plan(scene, ctx.sim, &ctx.run.plan)?;
    let plan = checked(scene, planner, plan, ctx)?;
    judge(scene, scene_file, planner, &plan, ctx)
}

/// `plan` as the run returns it: checked in 3D first where `--verify` says
/// so for this planner ([`verified`]), as planned otherwise.
pub fn checked(scene: &Scene, planner: &dyn Planner, plan: Plan, ctx: &Context) -> Result<Plan> {
    if !ctx.run.verify.checks(planner.name()) {
        return Ok(plan);
    }
    let evaluator = EvaluatorChoice::ThreeD.evaluator(ctx.run.physics);
    verified(
        planner,
        scene,
        ctx.sim,
        &ctx.run.plan,
        plan,
        evaluator.as_ref(),
        &ctx.run.verify_params,
    )
}
