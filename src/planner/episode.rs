use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::belief::Belief;
use super::{Action, Clock, Plan, PlanSettings, Rejections, Status};
use crate::reach::is_goal_with;
use crate::scene::{Config, Scene};

/// What a one-push-at-a-time planner knows of the world between pushes: a
/// configuration (PHIA, PHIA+, OOA, random, GRTC) or a belief (`rphia`).
pub(crate) trait EpisodeState: Clone {
    /// At the goal with Π(X) widened by `clearance`, as the planner judges it.
    fn at_goal(&self, scene: &Scene, settings: &PlanSettings, clearance: f64) -> bool;
}

impl EpisodeState for Config {
    fn at_goal(&self, scene: &Scene, _: &PlanSettings, clearance: f64) -> bool {
        is_goal_with(scene, self, clearance)
    }
}

/// A belief is at the goal when the plan works in the exact world and the
/// share of its particles at the goal meets the confidence.
impl EpisodeState for Belief {
    fn at_goal(&self, scene: &Scene, settings: &PlanSettings, clearance: f64) -> bool {
        self.exact_at_goal(scene) && self.goal_share(scene, clearance) >= settings.robust.confidence
    }
}

/// What a one-push-at-a-time planner carries from push to push: the state,
/// the pushes so far, the budgets and the seeded sampler.
pub(crate) struct Episode<'a, S = Config> {
    pub scene: &'a Scene,
    pub settings: &'a PlanSettings,
    pub clock: Clock,
    pub rng: ChaCha8Rng,
    pub state: S,
    pub actions: Vec<Action>,
    pub nodes: usize,
    pub rejected: Rejections,
    /// The widened Π(X) the episode aims to clear (0: the rule's).
    pub clearance: f64,
    /// How many pushes first met the rule's goal, short of the clearance,
    /// and the state they left: the plan to fall back on.
    fallback: Option<(usize, S)>,
}

impl<'a> Episode<'a> {
    /// An episode from the scene's initial configuration.
    pub fn new(scene: &'a Scene, settings: &'a PlanSettings, clearance: f64) -> Self {
        Episode::from_state(scene, settings, clearance, scene.config())
    }
}

impl<'a, S: EpisodeState> Episode<'a, S> {
    /// An episode from `state`.
    pub fn from_state(
        scene: &'a Scene,
        settings: &'a PlanSettings,
        clearance: f64,
        state: S,
    ) -> Self {
        Episode {
            scene,
            settings,
            clock: Clock::start(settings.budget.time),
            rng: ChaCha8Rng::seed_from_u64(super::scene_seed(scene, settings.seed)),
            state,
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
        let (scene, settings) = (self.scene, self.settings);
        if self.state.at_goal(scene, settings, self.clearance) {
            self.fallback = None;
            return Some(Status::Solved);
        }
        if self
            .fallback
            .as_ref()
            .is_some_and(|(k, _)| self.actions.len() > *k)
        {
            return Some(Status::Budget);
        }
        if self.fallback.is_none() && self.state.at_goal(scene, settings, 0.0) {
            self.fallback = Some((self.actions.len(), self.state.clone()));
        }
        let b = &settings.budget;
        if self.clock.expired() || self.nodes >= b.max_nodes || self.actions.len() >= b.max_depth {
            return Some(Status::Budget);
        }
        self.nodes += 1;
        None
    }

    /// Takes `action`, which led to `state`.
    pub fn advance(&mut self, action: Action, state: S) {
        self.actions.push(action);
        self.state = state;
    }

    /// The plan; with a fallback, the rule's plan, solved.
    pub fn finish(self, status: Status) -> Plan {
        self.finish_with_state(status).0
    }

    /// [`Episode::finish`], with the state the plan leaves.
    pub fn finish_with_state(mut self, mut status: Status) -> (Plan, S) {
        if let Some((k, state)) = self.fallback.take() {
            self.actions.truncate(k);
            self.state = state;
            status = Status::Solved;
        }
        let plan = Plan {
            status,
            actions: self.actions,
            nodes_expanded: self.nodes,
            planning_time: self.clock.elapsed(),
            rejected: self.rejected,
            probability: None,
            iterations: None,
            rollouts: None,
            probability_3d: None,
        };
        (plan, self.state)
    }
}
