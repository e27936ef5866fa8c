use crate::planner::PlanSettings;
use crate::rules::Failure;
use crate::scene::{Config, Scene};
use crate::sim::Outcome;

/// What a simulated push means to a planner.
#[derive(Clone, Debug, PartialEq)]
pub enum Transition {
    /// The push broke a rule (something left the shelf, the arm hit a wall or
    /// jammed a cylinder, the state went non-finite, or the target moved too far).
    Failed(Failure),
    /// Nothing moved: a failure in the paper's sense.
    Unchanged,
    /// A new configuration.
    Moved(Config),
}

/// Judges an outcome against the execution rules docs/design.md sets for episodes.
pub fn judge(scene: &Scene, settings: &PlanSettings, out: &Outcome) -> Transition {
    if let Some(why) = out.failure() {
        return Transition::Failed(why);
    }
    let shift = out.end.target.distance(scene.config().target);
    if shift > settings.rules.max_target_shift {
        return Transition::Failed(Failure::TargetMoved);
    }
    if out.moved.is_empty() {
        return Transition::Unchanged;
    }
    Transition::Moved(out.end.clone())
}
