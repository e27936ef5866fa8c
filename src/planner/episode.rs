use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{Action, Clock, Plan, PlanSettings, Rejections, Status};
use crate::reach::{is_goal, is_goal_with};
use crate::scene::{Config, Scene};

/// What a one-push-at-a-time planner carries from push to push: the
/// configuration, the pushes so far, the budgets and the seeded sampler.
pub(crate) struct Episode<'a> {
    pub scene: &'a Scene,
    pub settings: &'a PlanSettings,
    pub clock: Clock,
    pub rng: ChaCha8Rng,
    pub cfg: Config,
    pub actions: Vec<Action>,
    pub nodes: usize,
    pub rejected: Rejections,
    /// The widened Π(X) the episode aims to clear (0: the rule's).
    pub clearance: f64,
    /// How many pushes first met the rule's goal, short of the clearance:
    /// the plan to fall back on.
    fallback: Option<usize>,
}

impl<'a> Episode<'a> {
    pub fn new(scene: &'a Scene, settings: &'a PlanSettings, clearance: f64) -> Self {
        Episode {
            scene,
            settings,
            clock: Clock::start(settings.budget.time),
            rng: ChaCha8Rng::seed_from_u64(super::scene_seed(scene, settings.seed)),
            cfg: scene.config(),
            actions: Vec::new(),
            nodes: 0,
            rejected: Rejections::new(),
            clearance,
            fallback: None,
        }
    }

    /// `Some` when the episode ends before another push (the goal is reached
    /// or a budget ran out); otherwise counts the node about to be expanded.
    ///
    /// Past the rule's goal the episode pushes once more for the clearance,
    /// and falls back to the rule's plan when that does not get there.
    pub fn stop(&mut self) -> Option<Status> {
        if is_goal_with(self.scene, &self.cfg, self.clearance) {
            self.fallback = None;
            return Some(Status::Solved);
        }
        if self.fallback.is_some_and(|k| self.actions.len() > k) {
            return Some(Status::Budget);
        }
        if self.fallback.is_none() && is_goal(self.scene, &self.cfg) {
            self.fallback = Some(self.actions.len());
        }
        let b = &self.settings.budget;
        if self.clock.expired() || self.nodes >= b.max_nodes || self.actions.len() >= b.max_depth {
            return Some(Status::Budget);
        }
        self.nodes += 1;
        None
    }

    /// Takes `action`, which led to `cfg`.
    pub fn advance(&mut self, action: Action, cfg: Config) {
        self.actions.push(action);
        self.cfg = cfg;
    }

    /// The plan; with a fallback, the rule's plan, solved.
    pub fn finish(mut self, mut status: Status) -> Plan {
        if let Some(k) = self.fallback {
            self.actions.truncate(k);
            status = Status::Solved;
        }
        Plan {
            status,
            actions: self.actions,
            nodes_expanded: self.nodes,
            planning_time: self.clock.elapsed(),
            rejected: self.rejected,
            probability: None,
            iterations: None,
            rollouts: None,
        }
    }
}
