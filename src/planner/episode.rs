use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{Action, Clock, Plan, PlanSettings, Rejections, Status};
use crate::reach::is_goal;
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
}

impl<'a> Episode<'a> {
    pub fn new(scene: &'a Scene, settings: &'a PlanSettings) -> Self {
        Episode {
            scene,
            settings,
            clock: Clock::start(settings.budget.time),
            rng: ChaCha8Rng::seed_from_u64(super::scene_seed(scene, settings.seed)),
            cfg: scene.config(),
            actions: Vec::new(),
            nodes: 0,
            rejected: Rejections::new(),
        }
    }

    /// `Some` when the episode ends before another push (the goal is reached
    /// or a budget ran out); otherwise counts the node about to be expanded.
    pub fn stop(&mut self) -> Option<Status> {
        if is_goal(self.scene, &self.cfg) {
            return Some(Status::Solved);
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

    pub fn finish(self, status: Status) -> Plan {
        Plan {
            status,
            actions: self.actions,
            nodes_expanded: self.nodes,
            planning_time: self.clock.elapsed(),
            rejected: self.rejected,
            probability: None,
        }
    }
}
