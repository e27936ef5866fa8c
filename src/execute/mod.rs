//! Executing plans on an evaluator (the 3D reference physics, or rapier2d)
//! and judging the episode as docs/design.md defines it: once on the nominal
//! world, in seeded trials under [`Uncertainty`], and closed-loop, replanning
//! from a noisy observation after every push.

mod closed_loop;
mod episode;
mod observe;
mod trials;

pub use closed_loop::closed_loop;
pub use observe::{EpisodeObserver, Recorder};
pub use trials::{Loop, Replanner, TrialSettings, Trials, run_trials, run_trials_observed};

use crate::planner::Action;
use crate::rules::{Failure, Rules};
use crate::scene::{Config, Scene};
use crate::sim::{Evaluator, EvaluatorChoice, Outcome};
use crate::uncertainty::Uncertainty;
use episode::Run;

/// Noise and thresholds of one execution.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExecuteParams {
    /// The world's pose noise, the arm's actuation noise and the world's model noise.
    pub noise: Uncertainty,
    /// Seed of this execution's draws.
    pub seed: u64,
    /// The rules the episode is judged by.
    pub rules: Rules,
}

/// What happened when a plan was replayed.
#[derive(Clone, Debug)]
pub struct Execution {
    /// The episode met every condition of success.
    pub success: bool,
    /// The configuration after each executed push.
    pub states: Vec<Config>,
    /// What each executed push did (jams, stalls, topples among it).
    pub outcomes: Vec<Outcome>,
    /// The pushes executed, in order (a closed loop's come from its replans).
    pub actions: Vec<Action>,
    /// Plans made after the first (closed loop only).
    pub replans: usize,
    /// Which evaluator judged it (`"2d"` or `"3d"`).
    pub evaluator: EvaluatorChoice,
    /// Arm path length / speed, including the final reach (s).
    pub execution_time: f64,
    /// Why the episode failed, if it did.
    pub failure: Option<Failure>,
}

/// Replays `actions` on `sim` in a world drawn from `p.noise` with `p.seed`,
/// and judges the episode.
pub fn execute(
    scene: &Scene,
    actions: &[Action],
    sim: &dyn Evaluator,
    p: &ExecuteParams,
) -> Execution {
    execute_observed(scene, actions, sim, p, None)
}

/// As [`execute`], watched by `observer`.
pub fn execute_observed<'a>(
    scene: &'a Scene,
    actions: &[Action],
    sim: &'a dyn Evaluator,
    p: &ExecuteParams,
    observer: Option<Box<dyn EpisodeObserver + 'a>>,
) -> Execution {
    let mut run = Run::new(scene, sim, p).observed(observer);
    for a in actions {
        if !run.push(a) {
            break;
        }
    }
    run.finish()
}
