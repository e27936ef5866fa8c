//! Shortcutting a robust search's plan: leaving out the pushes that the
//! plan's other pushes make needless, judged on fresh particles.

use glam::DVec2;

use super::belief::{Belief, Exact, Model};
use super::plans::leave_one_out;
use super::rating::{Rating, Tier};
use super::{Action, Clock, Plan, PlanSettings, Status, Transition, judge};
use crate::error::Result;
use crate::scene::{Config, Scene};
use crate::sim::PhysicsDraw;
use crate::sim::{Job, Outcome, Simulator};
use crate::uncertainty::{NoiseSeeds, Stream};

/// Where a robust search's plan is rated without each of its pushes in
/// turn: the Particles stream, far past the index of any search node.
const SHORTCUT_DRAWS: u64 = 1 << 48;

/// How many times the search's particles a plan and its variants are
/// replayed on. The search's answer is the best of many plans on its
/// particles, so they overrate it (the winner's curse): fresh draws rate
/// it afresh, and more of them tell apart plans a particle or two apart.
const SHORTCUT_PARTICLES: usize = 4;

/// One subsequence of the plan being replayed: which of its pushes, and
/// each world before its first push and after each push done (the
/// particles, then the exact world); `None` for a world where a push broke
/// a rule.
#[derive(Clone, Debug)]
struct Replay {
    keep: Vec<usize>,
    history: Vec<Vec<Option<Config>>>,
}

impl Replay {
    /// Pushes done.
    fn step(&self) -> usize {
        self.history.len() - 1
    }

    fn worlds(&self) -> &[Option<Config>] {
        self.history.last().map_or(&[], Vec::as_slice)
    }

    /// Pushes left, or none when no world is left to push.
    fn unfinished(&self) -> bool {
        self.step() < self.keep.len() && self.worlds().iter().any(Option::is_some)
    }
}

/// Shortcutting a robust search's plan, as a state machine like the search
/// (expand, jobs, absorb): a plan found by growing a tree can carry a push
/// that a later one makes needless. The plan is replayed on fresh
/// particles, then again with each push left out in turn, every push on
/// each particle with one actuation draw whichever subsequence it is in,
/// so the plans differ only by the pushes they make (and a variant starts
/// from the plan's worlds before the push it leaves out). The best variant
/// that [`Rating::beats`] the plan replaces it, and its own variants are
/// tried next, until none beats it, or until the next round would take
/// more rollouts than are left of its budget.
pub(crate) struct Shortcut<'a> {
    scene: &'a Scene,
    settings: PlanSettings,
    model: Model,
    trust: f64,
    plan: Vec<Action>,
    /// Each push's path on each world: `paths[push][world]`.
    paths: Vec<Vec<Vec<DVec2>>>,
    root: Belief,
    /// The best subsequence so far, replayed, and its rating.
    best: Option<(Replay, Rating)>,
    replays: Vec<Replay>,
    /// A replay the time limit cut off: the best so far stands.
    cut: bool,
    /// Rollouts left: a round that could take more is not started.
    budget: usize,
}

impl<'a> Shortcut<'a> {
    /// Starts replaying `plan` on [`SHORTCUT_PARTICLES`] times the model's
    /// particles, drawn afresh, in at most `budget` rollouts.
    pub fn new(
        scene: &'a Scene,
        settings: PlanSettings,
        model: Model,
        trust: f64,
        seeds: &NoiseSeeds,
        plan: Vec<Action>,
        budget: usize,
    ) -> Self {
        let mut rng = seeds.rng(Stream::Particles, SHORTCUT_DRAWS);
        let nominal = scene.config();
        let particles = (model.particles * SHORTCUT_PARTICLES).max(1);
        let (drawn, physics) = (0..particles)
            .map(|_| model.noise.sample_world(scene, &nominal, &mut rng))
            .unzip();
        let root = Belief::from_worlds(
            drawn,
            physics,
            particles,
            Exact::Alive(nominal.clone()),
            nominal,
        );
        let paths = plan
            .iter()
            .map(|a| root.paths(a, &model.noise, &mut rng))
            .collect();
        // The particles, then the scene's own poses (not the particles'
        // mean, the root's nominal).
        let start = root.alive.iter().cloned().map(Some);
        let exact = std::iter::once(Some(scene.config()));
        let whole = Replay {
            keep: (0..plan.len()).collect(),
            history: vec![start.chain(exact).collect()],
        };
        let mut s = Shortcut {
            scene,
            settings,
            model,
            trust,
            plan,
            paths,
            root,
            best: None,
            replays: Vec::new(),
            cut: false,
            budget,
        };
        s.start(vec![whole]);
        s
    }

    /// Replays `round` next if its rollouts fit in the budget (as many as
    /// if no world were lost on the way).
    fn start(&mut self, round: Vec<Replay>) {
        let most: usize = round
            .iter()
            .map(|r| (r.keep.len() - r.step()) * r.worlds().iter().flatten().count())
            .sum();
        if most <= self.budget {
            self.replays = round;
        }
    }

    /// `r`'s plan with one push left out, each in turn, each from `r`'s
    /// worlds before that push.
    fn variants(r: &Replay) -> Vec<Replay> {
        leave_one_out(&r.keep)
            .into_iter()
            .map(|(skip, keep)| Replay {
                keep,
                history: r.history[..=skip].to_vec(),
            })
            .collect()
    }

    /// Drops the replays in flight: the time limit is up, the best so far
    /// stands.
    pub fn stop(&mut self) {
        self.cut = true;
    }

    /// Jobs of the replays' next pushes; 0 when the shortcutting is over.
    pub fn expand(&mut self) -> usize {
        if self.cut {
            self.replays.clear();
        }
        if !self.replays.iter().any(Replay::unfinished) {
            self.choose();
        }
        self.replays
            .iter()
            .filter(|r| r.unfinished())
            .map(|r| r.worlds().iter().flatten().count())
            .sum()
    }

    /// Rates the finished replays: the first is the plan itself; the best
    /// variant that beats it takes its place, and its own variants are
    /// replayed next.
    fn choose(&mut self) {
        let mut improved = false;
        for r in std::mem::take(&mut self.replays) {
            let rating = self.rate(&r);
            let first = self.best.is_none();
            if first
                || self
                    .best
                    .as_ref()
                    .is_some_and(|(_, b)| rating.beats(b, self.trust))
            {
                improved = true;
                self.best = Some((r, rating));
            }
        }
        if let Some((r, _)) = self.best.as_ref().filter(|_| improved) {
            let round = Self::variants(r);
            self.start(round);
        }
    }

    fn rate(&self, r: &Replay) -> Rating {
        let k = self.root.alive.len();
        let worlds = r.worlds();
        let (alive, physics): (Vec<Config>, Vec<PhysicsDraw>) = worlds[..k]
            .iter()
            .zip(&self.root.physics)
            .filter_map(|(w, p)| Some((w.clone()?, *p)))
            .unzip();
        // The scene's own poses are always replayed (`Shortcut::new`).
        let exact = match worlds.get(k) {
            Some(Some(c)) => Exact::Alive(c.clone()),
            _ => Exact::Failed,
        };
        let belief = Belief::from_worlds(
            alive,
            physics,
            self.root.drawn,
            exact,
            self.root.nominal.clone(),
        );
        let actions: Vec<&Action> = r.keep.iter().map(|&i| &self.plan[i]).collect();
        Rating::new(self.scene, &self.model, &actions, &belief)
    }

    /// The next push of every unfinished replay, on each of its worlds
    /// still alive.
    pub fn jobs(&self) -> Vec<Job<'_>> {
        let mut jobs = Vec::new();
        for r in self.replays.iter().filter(|r| r.unfinished()) {
            let push = r.keep[r.step()];
            let (heading, grasp) = (self.plan[push].heading, self.plan[push].grasp);
            for (w, world) in r.worlds().iter().enumerate() {
                if let Some(start) = world {
                    jobs.push(Job {
                        scene: self.scene,
                        start,
                        path: &self.paths[push][w],
                        heading,
                        // The particles' own worlds, then the scene's
                        // (`Shortcut::new`).
                        physics: self.root.physics.get(w).copied().unwrap_or_default(),
                        grasp,
                    });
                }
            }
        }
        jobs
    }

    /// The outcomes of the last [`Shortcut::jobs`], in job order; a
    /// missing one (the time limit) stops the shortcutting.
    pub fn absorb(&mut self, outcomes: Vec<Option<Outcome>>) {
        let mut outcomes = outcomes.into_iter();
        for r in self.replays.iter_mut().filter(|r| r.unfinished()) {
            let mut next = r.worlds().to_vec();
            for world in next.iter_mut().filter(|w| w.is_some()) {
                let Some(out) = outcomes.next().flatten() else {
                    self.cut = true;
                    return;
                };
                self.budget = self.budget.saturating_sub(1);
                match judge(self.scene, &self.settings, &out) {
                    Transition::Moved(c) => *world = Some(c),
                    Transition::Unchanged => {}
                    Transition::Failed(_) => *world = None,
                }
            }
            r.history.push(next);
        }
    }

    /// The shorter plan kept, and its rating; `None` when no variant beat
    /// the plan, or before the plan itself was rated.
    pub fn result(&self) -> Option<(Vec<Action>, Rating)> {
        let (r, rating) = self.best.as_ref()?;
        (r.keep.len() < self.plan.len()).then(|| {
            let actions = r.keep.iter().map(|&i| self.plan[i].clone()).collect();
            (actions, *rating)
        })
    }
}

/// Whether a robust planner's `plan` is shortcut: under noise (without
/// it the planners are the exact `+` ones), with two pushes or more.
pub(crate) fn wanted(model: &Model, plan: &[Action]) -> bool {
    !model.noise.is_exact() && plan.len() >= 2
}

/// Puts a shortcut's shorter plan, if any, in place of `plan`'s pushes,
/// with its share; one that meets the confidence, if only by the rule, is
/// solved.
pub(crate) fn adopt(plan: &mut Plan, shorter: Option<(Vec<Action>, Rating)>) {
    if let Some((actions, rating)) = shorter {
        plan.actions = actions;
        plan.probability = Some(rating.share);
        if rating.tier > Tier::Short {
            plan.status = Status::Solved;
        }
    }
}

/// Shortcuts `plan` to its end on `sim` (a planner that is no state
/// machine: `rphia`): the shorter plan and its rating, if a variant beats
/// it before `clock` runs out.
pub(crate) fn shortcut_on(
    sim: &dyn Simulator,
    clock: &Clock,
    mut shortcut: Shortcut<'_>,
) -> Result<Option<(Vec<Action>, Rating)>> {
    loop {
        if clock.expired() {
            shortcut.stop();
        }
        if shortcut.expand() == 0 {
            return Ok(shortcut.result());
        }
        let outcomes = sim.run_within(&shortcut.jobs(), clock.deadline())?;
        shortcut.absorb(outcomes);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{Analysis, TopologyParams};
    use crate::planner::{PrimitiveSet, candidate_actions};
    use crate::scene::toy_scene;
    use crate::sim::{RapierSim, Simulator};
    use crate::uncertainty::Uncertainty;

    /// Runs a shortcut to its end on rapier2d.
    fn shortcut(scene: &Scene, plan: Vec<Action>) -> Option<(Vec<Action>, Rating)> {
        shortcut_within(scene, plan, usize::MAX)
    }

    /// [`shortcut`] in at most `budget` rollouts.
    fn shortcut_within(
        scene: &Scene,
        plan: Vec<Action>,
        budget: usize,
    ) -> Option<(Vec<Action>, Rating)> {
        let settings = PlanSettings {
            uncertainty: Uncertainty::new(0.005, 0.005).unwrap(),
            robust: crate::planner::RobustParams {
                particles: 4,
                ..Default::default()
            },
            ..PlanSettings::default()
        };
        let model = Model::robust(&settings);
        let seeds = NoiseSeeds::new(0, &scene.name, "rphis");
        let mut s = Shortcut::new(scene, settings, model, 0.95, &seeds, plan, budget);
        // 16 fresh particles, then the scene's own poses (not their mean).
        if let Some(first) = s.replays.first() {
            let start = first.worlds();
            assert_eq!(start.len(), 4 * SHORTCUT_PARTICLES + 1);
            assert_eq!(start.last(), Some(&Some(scene.config())));
        }
        let sim = RapierSim::default();
        while s.expand() > 0 {
            let outcomes = sim.run(&s.jobs()).expect("a batch");
            s.absorb(outcomes.into_iter().map(Some).collect());
        }
        s.result()
    }

    #[test]
    fn a_push_made_twice_is_left_out_and_a_lone_push_is_kept() {
        let s = toy_scene([0.5, 0.3], &[[0.25, 0.3]]);
        let c = s.config();
        let an = Analysis::new(&s, &c, &TopologyParams::default());
        let push = candidate_actions(&s, &c, &an, PrimitiveSet::Plus).remove(0);
        let (kept, rating) = shortcut(&s, vec![push.clone(), push.clone()]).expect("shorter");
        assert_eq!(kept, vec![push.clone()]);
        assert_eq!(rating.pushes, 1);
        assert!(shortcut(&s, vec![push.clone()]).is_none());
        // The plan's own replay takes 2 × 17 rollouts, its variants 17 more:
        // a budget short of all of them leaves the plan as it is.
        let twice = vec![push.clone(), push];
        assert!(shortcut_within(&s, twice.clone(), 2 * 17).is_none());
        assert!(shortcut_within(&s, twice, 3 * 17).is_some());
    }
}
