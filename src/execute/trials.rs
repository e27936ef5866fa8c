use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::Serialize;

use super::closed_loop::drive;
use super::{ExecuteParams, Execution, Recorder, Run, execute_observed};
use crate::error::Result;
use crate::planner::{Action, PlanSettings, Planner};
use crate::rules::{Failure, Rules};
use crate::scene::Scene;
use crate::sim::{Evaluator, Simulator};
use crate::uncertainty::{NoiseSeeds, Stream, Uncertainty};

/// How a plan is tried under noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrialSettings {
    /// Independent executions, each with its own world and actuation noise.
    pub trials: usize,
    /// The noise of every trial.
    pub noise: Uncertainty,
    /// The rules every trial is judged by.
    pub rules: Rules,
}

impl Default for TrialSettings {
    fn default() -> Self {
        TrialSettings {
            trials: 10,
            noise: Uncertainty::default(),
            rules: Rules::default(),
        }
    }
}

/// What the trials of one plan gave.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Trials {
    /// Executions run.
    pub trials: usize,
    /// Executions that met every condition of success.
    pub successes: usize,
    /// Failed executions by reason.
    pub failures: BTreeMap<Failure, usize>,
    /// Pushes executed, summed over the trials.
    pub pushes: usize,
    /// Plans made after the first, summed over the trials (closed loop).
    pub replans: usize,
}

impl Trials {
    /// successes / trials (0 without trials).
    pub fn success_rate(&self) -> f64 {
        if self.trials == 0 {
            0.0
        } else {
            self.successes as f64 / self.trials as f64
        }
    }

    fn add(&mut self, e: &Execution) {
        self.trials += 1;
        self.successes += e.success as usize;
        if let Some(why) = &e.failure {
            *self.failures.entry(*why).or_default() += 1;
        }
        self.pushes += e.actions.len();
        self.replans += e.replans;
    }
}

/// Open loop (the plan as made), or closed loop ([`closed_loop`](super::closed_loop)).
#[derive(Clone, Copy)]
pub enum Loop<'a> {
    /// Execute the plan's pushes as they are.
    Open,
    /// Replan after every push from a noisy observation.
    Closed(Replanner<'a>),
}

/// The planner a closed loop replans with, on the simulator it plans on.
#[derive(Clone, Copy)]
pub struct Replanner<'a> {
    /// The planner that made the first plan.
    pub planner: &'a dyn Planner,
    /// Its simulator.
    pub sim: &'a dyn Simulator,
    /// Its settings.
    pub settings: &'a PlanSettings,
}

/// Executes `actions` `t.trials` times on `evaluator`, trial k in the world
/// and with the actuation noise of `seeds`' execution draw k, in parallel.
/// A closed loop observes through `seeds`' observation draw k.
pub fn run_trials(
    scene: &Scene,
    actions: &[Action],
    evaluator: &dyn Evaluator,
    seeds: &NoiseSeeds,
    t: &TrialSettings,
    mode: Loop<'_>,
) -> Result<Trials> {
    run_trials_observed(scene, actions, evaluator, seeds, t, mode, None)
}

/// As [`run_trials`], each trial watched by its own observer of `recorder`.
pub fn run_trials_observed(
    scene: &Scene,
    actions: &[Action],
    evaluator: &dyn Evaluator,
    seeds: &NoiseSeeds,
    t: &TrialSettings,
    mode: Loop<'_>,
    recorder: Option<&dyn Recorder>,
) -> Result<Trials> {
    let runs: Vec<Execution> = (0..t.trials as u64)
        .into_par_iter()
        .map(|k| {
            let p = ExecuteParams {
                noise: t.noise,
                seed: seeds.seed(Stream::Execution, k),
                rules: t.rules,
            };
            let observer = recorder.map(|r| r.episode(Some(k)));
            match mode {
                Loop::Closed(r) => {
                    let run = Run::new(scene, evaluator, &p).observed(observer);
                    let mut observe = seeds.rng(Stream::Observation, k);
                    drive(run, scene, actions, r, &p, &mut observe)
                }
                Loop::Open => Ok(execute_observed(scene, actions, evaluator, &p, observer)),
            }
        })
        .collect::<Result<_>>()?;
    let mut out = Trials::default();
    for e in &runs {
        out.add(e);
    }
    Ok(out)
}
