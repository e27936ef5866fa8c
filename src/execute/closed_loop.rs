use rand_chacha::ChaCha8Rng;

use super::{ExecuteParams, Execution, Replanner, Run};
use crate::error::Result;
use crate::planner::{Action, PlanSettings, Planner};
use crate::reach::is_goal_with;
use crate::scene::{Config, Scene};
use crate::sim::{Evaluator, Simulator};

/// Executes as a robot does: the first push of `first` (planned on the
/// nominal poses), then an observation of the true world through fresh pose
/// noise drawn from `observe`, a new plan from that observation with
/// `planner` on `sim`, its first push, and so on, until the observation
/// clears Π(X) by `settings.clearance`, neither the new plan nor the rest of
/// the last one has a push left, a rule is broken or
/// `settings.budget.max_depth` pushes are spent. The episode is judged on
/// the true world.
///
/// Each new plan may move the target only what the rule has left of its
/// shift since the start, as seen: the rule judges the whole episode's
/// shift, not each plan's.
#[allow(clippy::too_many_arguments)]
pub fn closed_loop(
    scene: &Scene,
    first: &[Action],
    planner: &dyn Planner,
    sim: &dyn Simulator,
    settings: &PlanSettings,
    evaluator: &dyn Evaluator,
    p: &ExecuteParams,
    observe: &mut ChaCha8Rng,
) -> Result<Execution> {
    let r = Replanner {
        planner,
        sim,
        settings,
    };
    drive(Run::new(scene, evaluator, p), scene, first, r, p, observe)
}

/// The loop of [`closed_loop`] on a run already made (watched or not).
pub(super) fn drive(
    mut run: Run<'_>,
    scene: &Scene,
    first: &[Action],
    r: Replanner<'_>,
    p: &ExecuteParams,
    observe: &mut ChaCha8Rng,
) -> Result<Execution> {
    let (planner, sim, settings) = (r.planner, r.sim, r.settings);
    let mut plan = first.to_vec();
    let mut replans = 0;
    while let Some(next) = plan.first() {
        if run.pushes() >= settings.budget.max_depth || !run.push(next) {
            break;
        }
        let seen = p.noise.sample_config(scene, &run.truth, observe);
        // Seen through pose noise, a cylinder just out of Π(X) may be just
        // in it: the loop ends where the view clears the region by the
        // planner's own clearance, and otherwise lets it push on.
        if is_goal_with(scene, &seen, settings.clearance)
            || run.pushes() >= settings.budget.max_depth
        {
            break;
        }
        let replan = planner
            .plan(
                &scene.with_config(&seen),
                sim,
                &shift_left(scene, &seen, settings),
            )?
            .actions;
        replans += 1;
        // A robot whose replan finds nothing from what it sees goes on with
        // the rest of the plan it had (made for a world close to this one)
        // rather than reach into a region it saw blocked.
        plan = if replan.is_empty() {
            plan.split_off(1)
        } else {
            replan
        };
    }
    Ok(run.finish_with(replans))
}

/// `settings` with the target's shift limit less what the observation
/// `seen` says the target has moved from the scene's start.
fn shift_left(scene: &Scene, seen: &Config, settings: &PlanSettings) -> PlanSettings {
    let mut s = *settings;
    let moved = seen.target.distance(scene.config().target);
    s.rules.max_target_shift = (s.rules.max_target_shift - moved).max(0.0);
    s
}
