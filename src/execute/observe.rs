//! Watching an episode as it runs, for a recording: the actions in order,
//! the 3D bodies as each one goes, what each did, and the verdict.

use super::Execution;
use crate::planner::Action;
use crate::scene::Config;
use crate::sim::{Frame3, Outcome};

/// What one episode shows as it runs.
pub trait EpisodeObserver: Send {
    /// Action `k` begins from `before`.
    fn action(&mut self, k: usize, a: &Action, before: &Config);
    /// The bodies at an instant of the current action (3D evaluators only).
    fn frame(&mut self, f: &Frame3);
    /// The current action ended with `out`.
    fn outcome(&mut self, out: &Outcome);
    /// The episode's verdict, once the final reach is judged.
    fn finished(&mut self, e: &Execution);
}

/// Where the episodes of one plan's judging go: the nominal one and each
/// trial its own.
pub trait Recorder: Sync {
    /// The observer of the nominal episode (`trial` none) or of trial `k`.
    fn episode(&self, trial: Option<u64>) -> Box<dyn EpisodeObserver + '_>;
}
