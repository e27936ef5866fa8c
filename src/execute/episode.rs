use glam::DVec2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{EpisodeObserver, ExecuteParams, Execution};
use crate::geometry::Corridor;
use crate::planner::Action;
use crate::rules::Failure;
use crate::scene::{Config, Scene};
use crate::sim::{Evaluator, Job, Outcome, PhysicsDraw, polyline_length};

/// One executed episode in the true world: pushes so far, where the arm is,
/// and the first broken rule.
pub(super) struct Run<'a> {
    scene: &'a Scene,
    sim: &'a dyn Evaluator,
    params: ExecuteParams,
    rng: ChaCha8Rng,
    /// The world as it is (not as anyone observes it).
    pub truth: Config,
    /// Its physics.
    physics: PhysicsDraw,
    start_target: DVec2,
    at: DVec2,
    length: f64,
    states: Vec<Config>,
    outcomes: Vec<Outcome>,
    actions: Vec<Action>,
    failure: Option<Failure>,
    /// Who watches it, for a recording.
    observer: Option<Box<dyn EpisodeObserver + 'a>>,
}

impl<'a> Run<'a> {
    /// A world drawn around the scene's nominal poses.
    pub fn new(scene: &'a Scene, sim: &'a dyn Evaluator, params: &ExecuteParams) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
        let (truth, physics) = params.noise.sample_world(scene, &scene.config(), &mut rng);
        Run {
            physics,
            scene,
            sim,
            params: *params,
            rng,
            start_target: truth.target,
            truth,
            at: crate::reach::home(scene),
            length: 0.0,
            states: Vec::new(),
            outcomes: Vec::new(),
            actions: Vec::new(),
            failure: None,
            observer: None,
        }
    }

    /// The run, watched by `observer`.
    pub fn observed(mut self, observer: Option<Box<dyn EpisodeObserver + 'a>>) -> Self {
        self.observer = observer;
        self
    }

    /// Pushes executed so far.
    pub fn pushes(&self) -> usize {
        self.actions.len()
    }

    /// Executes `a` with actuation noise; false once a rule is broken.
    pub fn push(&mut self, a: &Action) -> bool {
        let path = self.params.noise.sample_path(&a.waypoints, &mut self.rng);
        let job = Job {
            scene: self.scene,
            start: &self.truth,
            path: &path,
            heading: a.heading,
            physics: self.physics,
            grasp: a.grasp,
        };
        let out = match self.observer.as_mut() {
            Some(o) => {
                o.action(self.actions.len(), a, &self.truth);
                let out = self.sim.replay_observed(&job, &mut |f| o.frame(f));
                o.outcome(&out);
                out
            }
            None => self.sim.replay(&job),
        };
        self.length += a.cost(self.at, &self.scene.arm);
        self.at = a.end(self.at);
        self.truth = out.end.clone();
        self.states.push(self.truth.clone());
        self.actions.push(a.clone());
        self.failure = out.failure();
        self.outcomes.push(out);
        self.failure.is_none()
    }

    /// The final reach on the true world, and the verdict.
    pub fn finish(self) -> Execution {
        self.finish_with(0)
    }

    /// As [`Run::finish`], for a closed loop that replanned `replans` times.
    pub fn finish_with(mut self, replans: usize) -> Execution {
        let (scene, cfg) = (self.scene, &self.truth);
        let corridor = Corridor::new(scene, cfg);
        let reach = corridor.reach;
        self.length += self.at.distance(reach[0]) + polyline_length(&reach);
        if self.failure.is_none() {
            self.failure = corridor.verdict(self.start_target, &self.params.rules);
        }
        let e = Execution {
            success: self.failure.is_none(),
            states: self.states,
            outcomes: self.outcomes,
            actions: self.actions,
            replans,
            evaluator: self.sim.kind(),
            execution_time: self.length / scene.arm.speed,
            failure: self.failure,
        };
        if let Some(o) = self.observer.as_mut() {
            o.finished(&e);
        }
        e
    }
}
