use glam::DVec2;

use super::belief::{Belief, Model, particle_seeds};
use super::plans::{state_key, with_reach};
use super::rating::{PUSH_TRUST, Rating, Tier};
use super::shortcut::{self, Shortcut};
use super::{
    Action, Clock, Plan, PlanSettings, Primitive, PrimitiveSet, Search, Status, Transition, judge,
};
use crate::analysis::Analysis;
use crate::push::Direction;
use crate::reach::home;
use crate::scene::{Config, Scene};
use crate::sim::{Job, Outcome};
use crate::uncertainty::{NoiseSeeds, Stream};
use crate::walls::outside_x;

#[derive(Clone, Debug)]
struct Node {
    belief: Belief,
    /// Arm path length so far (m).
    cost: f64,
    /// Where the arm is.
    at: DVec2,
    parent: Option<usize>,
    action: Option<Action>,
    depth: usize,
    /// The number of the candidate push that made it (the root's is 0),
    /// which seeds its pushes' actuation noise: unlike its place among
    /// the nodes, it does not depend on which of its siblings were
    /// simulated.
    id: u64,
    /// [`Belief::progress`], kept so each child compares against it
    /// without recomputing its parent's region and reach.
    progress: [f64; 3],
}

/// A candidate push of a node, its path on each of the node's alive
/// particles, and the outcomes simulated so far. A robust search screens:
/// it simulates a candidate on its node's first particle, and on the others
/// only if that broke no rule, so pushes that fail outright cost one
/// rollout, not K.
#[derive(Clone, Debug)]
struct Pending {
    node: usize,
    /// The candidates' count when it was made: the order the search made them in.
    id: u64,
    /// The arm path to its child (m).
    cost: f64,
    /// Where the arm is after it.
    end: DVec2,
    action: Action,
    paths: Vec<Vec<DVec2>>,
    done: Vec<Outcome>,
}

impl Pending {
    /// The particles to simulate this round: the first, then the rest.
    fn wanted(&self) -> std::ops::Range<usize> {
        if self.done.is_empty() {
            0..1
        } else {
            self.done.len()..self.paths.len()
        }
    }
}

/// A candidate simulated on all its particles, before it becomes a node:
/// the belief after it, and what the node's tests will ask of it.
#[derive(Clone, Debug)]
struct Finished {
    pending: Pending,
    belief: Belief,
    progress: [f64; 3],
    key: Vec<[i64; 2]>,
    /// [`PhisSearch::goal_cost`].
    goal: Option<f64>,
}

/// How many rounds a layer's screened candidates are simulated in, the
/// cheapest first. A goal found in one round lets the later rounds skip
/// the candidates it already beats ([`ReachFloor`]): on a robust search
/// that finds a one-push plan, most of the root's rollouts. More rounds
/// would make the simulator calls smaller for little more to skip.
const ROUNDS: usize = 4;

/// A node the goal test recorded, and how its plan rates.
#[derive(Clone, Copy, Debug)]
struct Found {
    node: usize,
    rating: Rating,
}

/// PHIS (Algorithm 5): breadth-first over every radius of R_{ν,h}, each layer
/// one simulator batch; the answer is the successful path with the least
/// execution time. Once it has one, a push whose arm path plus the least
/// path left to any goal (the straight line to the grasp point, and at
/// least the reach from outside the shelf) costs as much is not simulated.
///
/// Robust PHIS (`rphis`) searches the same tree over beliefs: every node
/// holds K particles ([`PlanSettings::particles`]) drawn from
/// [`PlanSettings::uncertainty`], each candidate push is simulated on every
/// particle with its own actuation noise, and a node is a goal when the
/// share of particles with an empty Π(X) and a clear reach reaches
/// [`PlanSettings::confidence`]. A candidate is first simulated on one
/// particle, and if it broke no rule there on the rest, in up to four
/// rounds, the cheapest first, so that a goal found in one
/// round spares the later rounds the pushes it beats. Beside the particles it pushes the scene's
/// own poses without noise, in the same batch, and a goal must work there
/// too. It returns the cheapest such plan, and otherwise the most likely
/// one (those that work without noise first, each push discounting its
/// share by 5%), with its probability. Under noise a plan of two pushes or
/// more is then shortcut (`src/planner/shortcut.rs`): replayed on fresh
/// particles with each push left out in turn, it loses the pushes it does
/// not need by that ranking.
///
/// The search is a state machine ([`Search`]), so a bench can put the
/// layers of many scenes into one simulator batch.
pub struct PhisSearch<'a> {
    scene: &'a Scene,
    settings: PlanSettings,
    set: PrimitiveSet,
    clock: Clock,
    model: Model,
    seeds: NoiseSeeds,
    nodes: Vec<Node>,
    layer: Vec<usize>,
    /// Candidates to simulate now.
    pending: Vec<Pending>,
    /// Candidates that passed the screen, to simulate on their other
    /// particles in the next rounds.
    screened: Vec<Pending>,
    /// How many screened candidates a round simulates.
    round: usize,
    /// Candidates simulated on every particle, which become the next
    /// layer's nodes once the layer's last round is in.
    finished: Vec<Finished>,
    /// The cost of a goal among the finished candidates that will be the
    /// best plan or be beaten by it (infinite until one is found).
    bound: f64,
    /// Whether a layer's rounds skip the candidates [`PhisSearch::bound`]
    /// beats (off only to test that skipping them changes no plan).
    skip_beaten: bool,
    /// Candidates made so far.
    made: u64,
    /// The cheapest node that meets the confidence.
    best: Option<Found>,
    /// The cheapest node that meets the confidence by the rule's Π(X) but
    /// not with the model's clearance: the answer when no node does.
    fallback: Option<Found>,
    /// The likeliest node short of the confidence (robust searches only).
    likely: Option<Found>,
    /// Whether the plan reports its probability (`rphis`).
    robust: bool,
    expanded: usize,
    budget_hit: bool,
    rejected: super::Rejections,
    /// When the search ran out of work; in lock-step runs it finishes later.
    done_at: Option<std::time::Duration>,
    /// The cheapest arm path length that reached each configuration (on a
    /// 0.1 mm grid): different pushes often leave the same state, and a
    /// state reached again at no less cost has nothing new below it.
    reached: std::collections::HashMap<Vec<[i64; 2]>, f64>,
    floor: ReachFloor,
    /// The answer's shortcutting, once the search is over (a robust search
    /// under noise with a plan of two pushes or more).
    shortcut: Option<Shortcut<'a>>,
    /// Whether a robust search shortcuts its answer (off only to test it).
    shorten: bool,
    /// Rollouts the search simulated: the shortcut takes no more.
    rollouts: usize,
}

/// [`PhisSearch::push_kind`]'s key.
type PushKind<'a> = (
    Option<usize>,
    Option<Primitive>,
    Option<&'a [usize]>,
    Option<Direction>,
);

/// The least arm path from a point to any goal below the root. The rest of
/// the path ends at the grasp point, one radius short of the target, with
/// the straight reach from outside the shelf (x = [`outside_x`]). A push
/// that moves the target more than [`PlanSettings::max_target_shift`]
/// from the scene's pose breaks a rule, and a particle that nothing moved
/// keeps its drawn pose, so no nominal (a mean of particles) has its
/// target further from the scene's. Once a search has a goal, a push whose
/// path plus this floor already costs as much cannot lead to a better one:
/// branch and bound, the same answer with fewer rollouts.
#[derive(Clone, Copy, Debug)]
struct ReachFloor {
    /// The least length of the straight reach (m).
    reach: f64,
    /// The target's pose in the scene.
    target: DVec2,
    /// How far the grasp point can be from it (m).
    slack: f64,
}

impl ReachFloor {
    fn new(scene: &Scene, settings: &PlanSettings, root: &Belief) -> Self {
        let target = scene.config().target;
        let shift = settings.max_target_shift;
        let drawn = root.alive.iter().map(|c| c.target);
        let nearest_x = drawn.clone().map(|t| t.x).fold(target.x - shift, f64::min);
        let furthest = drawn.map(|t| t.distance(target)).fold(shift, f64::max);
        ReachFloor {
            reach: (nearest_x - scene.object_radius - outside_x(scene)).max(0.0),
            target,
            slack: furthest + scene.object_radius,
        }
    }

    /// From an arm at `at`: no shorter than the straight line to the grasp
    /// point, nor than the reach.
    fn from(&self, at: DVec2) -> f64 {
        self.reach.max(at.distance(self.target) - self.slack)
    }
}

impl<'a> PhisSearch<'a> {
    /// A search from the scene's initial configuration.
    pub fn new(scene: &'a Scene, settings: PlanSettings, set: PrimitiveSet) -> Self {
        let name = if set == PrimitiveSet::Plus {
            "phis+"
        } else {
            "phis"
        };
        let model = match set {
            PrimitiveSet::Paper => Model::exact(),
            PrimitiveSet::Plus => Model::exact_plus(&settings),
        };
        Self::with_model(scene, settings, set, model, name)
    }

    /// A robust PHIS search (`rphis`) over beliefs.
    pub fn robust(scene: &'a Scene, settings: PlanSettings) -> Self {
        let model = Model::robust(&settings);
        Self::with_model(scene, settings, PrimitiveSet::Plus, model, "rphis")
    }

    fn with_model(
        scene: &'a Scene,
        settings: PlanSettings,
        set: PrimitiveSet,
        model: Model,
        name: &str,
    ) -> Self {
        let seeds = particle_seeds(scene, &settings, name);
        let belief = Belief::root(scene, &model, &seeds);
        let floor = ReachFloor::new(scene, &settings, &belief);
        let root = Node {
            progress: belief.progress(scene, model.clearance),
            belief,
            cost: 0.0,
            at: home(scene),
            parent: None,
            action: None,
            depth: 0,
            id: 0,
        };
        PhisSearch {
            scene,
            settings,
            set,
            clock: Clock::start(settings.budget.time),
            model,
            seeds,
            nodes: vec![root],
            layer: vec![0],
            pending: Vec::new(),
            screened: Vec::new(),
            round: 1,
            finished: Vec::new(),
            bound: f64::INFINITY,
            skip_beaten: true,
            made: 0,
            best: None,
            fallback: None,
            likely: None,
            robust: name == "rphis",
            expanded: 0,
            budget_hit: false,
            rejected: super::Rejections::new(),
            done_at: None,
            reached: std::collections::HashMap::from([(state_key(&scene.config()), 0.0)]),
            floor,
            shortcut: None,
            shorten: true,
            rollouts: 0,
        }
    }

    fn beaten(&self, cost: f64) -> bool {
        self.best.is_some_and(|b| cost >= b.rating.cost)
    }

    /// No goal reached over an arm path of `path` so far, ending at `at`,
    /// can beat the best: it still has [`ReachFloor`] to go. A micrometre
    /// is left to rounding, so a near tie is still simulated.
    fn hopeless(&self, path: f64, at: DVec2) -> bool {
        self.beaten(path + self.floor.from(at) - 1e-6)
    }

    /// Moves the next round of screened candidates to `pending`, the
    /// cheapest first, leaving out those a goal already found beats;
    /// returns the number of jobs.
    fn next_round(&mut self) -> usize {
        let mut left = std::mem::take(&mut self.screened);
        if self.skip_beaten {
            let bound = self
                .best
                .map_or(self.bound, |b| b.rating.cost.min(self.bound));
            left.retain(|p| p.cost + self.floor.from(p.end) <= bound + 1e-6);
        }
        left.sort_by(|a, b| a.cost.total_cmp(&b.cost).then(a.id.cmp(&b.id)));
        self.screened = left.split_off(self.round.min(left.len()));
        self.pending = left;
        self.pending.iter().map(|p| p.wanted().len()).sum()
    }

    /// The cost of a candidate's child as a goal, if it is one the layer's
    /// tests will take ([`PhisSearch::settle`]) and find: it meets the
    /// confidence with the model's clearance and wall margin, and works in
    /// the exact world. The best plan will cost no more.
    fn goal_cost(&self, p: &Pending, belief: &Belief, progress: [f64; 3]) -> Option<f64> {
        let parent = &self.nodes[p.node];
        let taken = self.promising(belief)
            && (self.set != PrimitiveSet::Plus || progress < parent.progress);
        if !taken || !belief.exact_at_goal(self.scene) {
            return None;
        }
        let path = std::iter::once(&p.action).chain(self.actions_to(p.node));
        let wall = self.model.wall_clearance(self.scene, path);
        let share = belief.goal_share(self.scene, self.model.clearance);
        self.model
            .confident(share, wall)
            .then(|| self.with_reach(p.cost, p.end, &belief.nominal))
    }

    /// The arm path of a plan that has come `path` to `at` and reaches
    /// into `config` from there.
    fn with_reach(&self, path: f64, at: DVec2, config: &Config) -> f64 {
        with_reach(self.scene, path, at, config)
    }

    /// Makes the finished candidates of a layer its nodes, in the order
    /// they were made, whichever round simulated them. A state reached
    /// again at no less cost has nothing new below it, but a goal is kept:
    /// nothing is searched below it, and its particles, not its mean, say
    /// what it is worth (and [`PhisSearch::bound`] counted on it).
    fn settle(&mut self) {
        let mut finished = std::mem::take(&mut self.finished);
        finished.sort_by_key(|f| f.pending.id);
        for f in finished {
            let Finished {
                pending: p,
                belief,
                progress,
                key,
                goal,
            } = f;
            let parent = &self.nodes[p.node];
            if !self.promising(&belief) {
                *self
                    .rejected
                    .entry(super::Rejection::TooLikelyToFail)
                    .or_default() += 1;
                continue;
            }
            // The plus set's many sweeps move clusters about without
            // clearing them; a child that leaves no fewer blockers than its
            // parent is not searched below (the paper set keeps the paper's
            // full tree).
            if self.set == PrimitiveSet::Plus && progress >= parent.progress {
                *self
                    .rejected
                    .entry(super::Rejection::NoFewerBlockers)
                    .or_default() += 1;
                continue;
            }
            let seen = match self.reached.entry(key) {
                std::collections::hash_map::Entry::Occupied(mut e) => {
                    let seen = *e.get() <= p.cost;
                    if !seen {
                        e.insert(p.cost);
                    }
                    seen
                }
                std::collections::hash_map::Entry::Vacant(e) => {
                    e.insert(p.cost);
                    false
                }
            };
            if seen && goal.is_none() {
                continue;
            }
            let node = Node {
                progress,
                belief,
                cost: p.cost,
                at: p.end,
                parent: Some(p.node),
                depth: parent.depth + 1,
                action: Some(p.action),
                id: p.id,
            };
            self.layer.push(self.nodes.len());
            self.nodes.push(node);
        }
    }

    /// A belief can still give a better plan than the ones found: one that
    /// keeps enough of its particles alive, and no plan that fails in the
    /// exact world beats one that works there.
    fn promising(&self, belief: &Belief) -> bool {
        let alive_share = belief.alive_share();
        match (self.best, self.likely) {
            (Some(_), _) => alive_share >= self.model.confidence && belief.exact_alive(),
            (None, Some(l)) => {
                (belief.exact_alive(), alive_share) > (l.rating.exact, l.rating.share)
            }
            (None, None) => true,
        }
    }

    /// Records `n` if some of its particles are at the goal; true when it
    /// meets the confidence, with the model's clearance or by the rule
    /// alone (a goal: not expanded further; past the rule's goal no push has
    /// anything to clear), and works in the exact world. A node that meets
    /// it by the rule alone, or only by a push closer to a wall than the
    /// model's margin, is the fallback: the search goes one layer deeper
    /// for a plan with the clearance, and returns the fallback when it
    /// finds none. Short of the confidence, or failing in the exact world,
    /// it may be the likeliest plan, those that work in the exact world
    /// first.
    fn goal_test(&mut self, n: usize) -> bool {
        let node = &self.nodes[n];
        let cost = self.with_reach(node.cost, node.at, &node.belief.nominal);
        let wall = self.wall_clearance(n);
        let rating = Rating::of(
            self.scene,
            &self.model,
            &node.belief,
            wall,
            cost,
            node.depth,
        );
        if rating.share <= 0.0 {
            return false;
        }
        // A goal: the cheapest. The fallback: the one that comes least
        // close to a wall, then the cheapest. Short of the confidence: the
        // likeliest (`Rating::beats`).
        let slot = match rating.tier {
            Tier::Goal => &mut self.best,
            Tier::Fallback => &mut self.fallback,
            Tier::Short => &mut self.likely,
        };
        if slot.is_none_or(|f| rating.beats(&f.rating, PUSH_TRUST)) {
            *slot = Some(Found { node: n, rating });
        }
        rating.tier > Tier::Short
    }

    /// The pushes on the way to node `n`, the last first.
    fn actions_to(&self, n: usize) -> impl Iterator<Item = &Action> {
        std::iter::successors(Some(n), |&k| self.nodes[k].parent)
            .filter_map(|k| self.nodes[k].action.as_ref())
    }

    /// [`Model::wall_clearance`] of the pushes on the way to node `n`.
    fn wall_clearance(&self, n: usize) -> f64 {
        self.model.wall_clearance(self.scene, self.actions_to(n))
    }

    /// A node below which no plan is wanted: past the fallback's depth, a
    /// plan with the clearance would cost more than one extra push.
    fn too_deep(&self, depth: usize) -> bool {
        self.best.is_none() && self.fallback.is_some_and(|f| depth > f.rating.pushes)
    }

    /// What node `n`'s last push does, whatever its margins: its parent,
    /// primitive, group and direction.
    fn push_kind(&self, n: usize) -> PushKind<'_> {
        let node = &self.nodes[n];
        let a = node.action.as_ref();
        (
            node.parent,
            a.map(|a| a.primitive),
            a.map(|a| a.objects.as_slice()),
            a.and_then(|a| a.direction),
        )
    }

    /// The nodes of a layer a robust search expands: at most
    /// [`Model::beam`], the likeliest first, then those with the fewest
    /// blockers, then the cheapest, one of each [`PhisSearch::push_kind`]
    /// before a second of any. Cutting a layer makes the search
    /// incomplete, so it counts as a budget.
    fn beam(&mut self, mut open: Vec<usize>) -> Vec<usize> {
        if open.len() <= self.model.beam {
            return open;
        }
        let key = |n: &Node| {
            let [a, b, c] = n.progress;
            [-n.belief.alive_share(), a, b, c, n.cost]
        };
        open.sort_by(|&x, &y| {
            let (kx, ky) = (key(&self.nodes[x]), key(&self.nodes[y]));
            kx.iter()
                .zip(&ky)
                .map(|(a, b)| a.total_cmp(b))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        // The margin copies of a push leave states a few millimetres
        // apart and rank alike, and would fill the beam with one push: each
        // parent's push of a group in a direction gets a place before any
        // gets a second.
        let mut kinds = Vec::new();
        let (first, rest): (Vec<usize>, Vec<usize>) = open.into_iter().partition(|&n| {
            let kind = self.push_kind(n);
            let new = !kinds.contains(&kind);
            if new {
                kinds.push(kind);
            }
            new
        });
        open = first.into_iter().chain(rest).collect();
        open.truncate(self.model.beam);
        self.budget_hit = true;
        open
    }
}

impl<'a> PhisSearch<'a> {
    /// The pushes to `answer`, in order.
    fn answer_actions(&self, answer: Option<Found>) -> Vec<Action> {
        let mut actions: Vec<Action> = answer
            .map(|f| self.actions_to(f.node).cloned().collect())
            .unwrap_or_default();
        actions.reverse();
        actions
    }

    /// At the end of a robust search under noise, starts shortcutting its
    /// answer if that has two pushes or more; returns the first jobs, 0
    /// when there is nothing to shortcut (the search is over).
    fn start_shortcut(&mut self) -> usize {
        let answer = self.best.or(self.fallback).or(self.likely);
        let actions = if self.robust && self.shorten && !self.clock.expired() {
            self.answer_actions(answer)
        } else {
            Vec::new()
        };
        if shortcut::wanted(&self.model, &actions) {
            let mut sc = Shortcut::new(
                self.scene,
                self.settings,
                self.model,
                PUSH_TRUST,
                &self.seeds,
                actions,
                self.rollouts,
            );
            let jobs = sc.expand();
            self.shortcut = Some(sc);
            if jobs > 0 {
                return jobs;
            }
        }
        self.done_at.get_or_insert_with(|| self.clock.elapsed());
        0
    }
}

impl Search for PhisSearch<'_> {
    /// Goal-tests the current layer and expands what is left of it; returns
    /// the number of children to simulate, 0 when the search is over.
    fn expand(&mut self) -> usize {
        if let Some(sc) = &mut self.shortcut {
            if self.clock.expired() {
                sc.stop();
            }
            let jobs = sc.expand();
            if jobs == 0 {
                self.done_at.get_or_insert_with(|| self.clock.elapsed());
            }
            return jobs;
        }
        if self.clock.expired() {
            self.settle();
            self.budget_hit |= !self.layer.is_empty() || !self.screened.is_empty();
            self.layer.clear();
            self.screened.clear();
        }
        let jobs = self.next_round();
        if jobs > 0 {
            return jobs;
        }
        self.settle();
        let budget = self.settings.budget;
        let layer = std::mem::take(&mut self.layer);
        let open: Vec<usize> = layer
            .into_iter()
            .filter(|&n| {
                let node = &self.nodes[n];
                !(self.hopeless(node.cost, node.at) || self.goal_test(n))
            })
            .collect();
        let open: Vec<usize> = open
            .into_iter()
            .filter(|&n| !self.too_deep(self.nodes[n].depth))
            .collect();
        for n in self.beam(open) {
            let node = &self.nodes[n];
            // The clock is checked per node too, so a wide layer cannot overrun it.
            let out_of_time = self.clock.expired();
            if out_of_time || node.depth >= budget.max_depth || self.expanded >= budget.max_nodes {
                self.budget_hit = true;
                continue;
            }
            self.expanded += 1;
            let an = Analysis::new(self.scene, &node.belief.nominal, &self.settings.topology);
            let (cost, at) = (node.cost, node.at);
            // Each node draws its pushes' actuation noise from its own seed,
            // so the draws do not depend on how layers are batched.
            let mut rng = self.seeds.rng(Stream::Particles, 1 + node.id);
            let nominal = &node.belief.nominal;
            for a in self
                .model
                .candidates_at(node.depth, self.scene, nominal, &an, self.set)
            {
                let (child, end) = (cost + a.path_length(at), a.end(at));
                if !self.hopeless(child, end) {
                    let paths = node.belief.paths(&a, &self.model.noise, &mut rng);
                    self.made += 1;
                    self.pending.push(Pending {
                        node: n,
                        id: self.made,
                        cost: child,
                        end,
                        action: a,
                        paths,
                        done: Vec::new(),
                    });
                }
            }
        }
        if self.pending.is_empty() {
            return self.start_shortcut();
        }
        self.pending.iter().map(|p| p.wanted().len()).sum()
    }

    /// The simulator jobs of the children [`PhisSearch::expand`] found; they
    /// borrow their parents' configurations.
    fn jobs(&self) -> Vec<Job<'_>> {
        if let Some(sc) = &self.shortcut {
            return sc.jobs();
        }
        self.pending
            .iter()
            .flat_map(|p| {
                let range = p.wanted();
                let belief = &self.nodes[p.node].belief;
                belief
                    .jobs(self.scene, &p.action, &p.paths)
                    .skip(range.start)
                    .take(range.len())
            })
            .collect()
    }

    /// Takes the outcomes of the last [`PhisSearch::jobs`], in job order;
    /// `None` (or a missing outcome) is a job the time limit cut off.
    fn absorb(&mut self, outcomes: Vec<Option<Outcome>>) {
        if let Some(sc) = &mut self.shortcut {
            sc.absorb(outcomes);
            return;
        }
        self.rollouts += outcomes.len();
        let pending = std::mem::take(&mut self.pending);
        let screening = pending.iter().any(|p| p.done.is_empty());
        let wanted: usize = pending.iter().map(|p| p.wanted().len()).sum();
        if outcomes.len() < wanted || outcomes.iter().any(Option::is_none) {
            self.budget_hit = true;
        }
        let mut outcomes = outcomes.into_iter();
        for mut p in pending {
            let range = p.wanted();
            let outs: Option<Vec<Outcome>> = outcomes.by_ref().take(range.len()).collect();
            let Some(outs) = outs.filter(|o| o.len() == range.len()) else {
                continue;
            };
            p.done.extend(outs);
            if p.done.len() < p.paths.len() {
                let first = judge(self.scene, &self.settings, &p.done[0]);
                if matches!(first, Transition::Failed(_)) {
                    super::note(&mut self.rejected, first);
                } else {
                    self.screened.push(p);
                }
                continue;
            }
            let parent = &self.nodes[p.node];
            let Some(belief) =
                parent
                    .belief
                    .after(self.scene, &self.settings, &p.done, &mut self.rejected)
            else {
                continue;
            };
            let progress = belief.progress(self.scene, self.model.clearance);
            let goal = self.goal_cost(&p, &belief, progress);
            if let Some(cost) = goal {
                self.bound = self.bound.min(cost);
            }
            self.finished.push(Finished {
                key: state_key(&belief.nominal),
                progress,
                belief,
                pending: p,
                goal,
            });
        }
        if screening {
            let rounds = if self.skip_beaten { ROUNDS } else { 1 };
            self.round = self.screened.len().div_ceil(rounds).max(1);
        }
    }

    /// The plan: the cheapest successful path found, else why there is none.
    fn deadline(&self) -> std::time::Instant {
        self.clock.deadline()
    }

    fn finish(self: Box<Self>) -> Plan {
        let solved = self.best.or(self.fallback);
        let status = match (solved, self.budget_hit) {
            (Some(_), _) => Status::Solved,
            (None, true) => Status::Budget,
            (None, false) => Status::Infeasible,
        };
        let answer = solved.or(self.likely);
        let shorter = self.shortcut.as_ref().and_then(Shortcut::result);
        let mut plan = Plan {
            status,
            actions: self.answer_actions(answer),
            nodes_expanded: self.expanded,
            planning_time: self.done_at.unwrap_or_else(|| self.clock.elapsed()),
            rejected: self.rejected,
            probability: self.robust.then(|| answer.map_or(0.0, |f| f.rating.share)),
            iterations: None,
            rollouts: None,
        };
        shortcut::adopt(&mut plan, shorter);
        plan
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::TopologyParams;
    use crate::reach::is_goal_with;
    use crate::scene::toy_scene;
    use crate::uncertainty::Uncertainty;

    /// 5 mm of pose and actuation noise, the robust planners' defaults otherwise.
    fn noisy() -> PlanSettings {
        PlanSettings {
            uncertainty: Uncertainty::new(0.005, 0.005).unwrap(),
            ..PlanSettings::default()
        }
    }

    #[test]
    fn the_beam_takes_one_of_each_push_before_a_second_copy_of_any() {
        let s = toy_scene([0.5, 0.3], &[[0.2, 0.32], [0.3, 0.2]]);
        let settings = PlanSettings {
            particles: 2,
            ..noisy()
        };
        let mut search = PhisSearch::robust(&s, settings);
        let c = s.config();
        let an = Analysis::new(&s, &c, &TopologyParams::default());
        let pushes = super::super::candidate_actions(&s, &c, &an, PrimitiveSet::Plus);
        let other = pushes
            .iter()
            .position(|a| (a.primitive, &a.objects) != (pushes[0].primitive, &pushes[0].objects))
            .expect("two kinds of push");
        // Copies of the first push, all cheaper than the other kind of push.
        let beam = search.model.beam;
        let mut open = Vec::new();
        for (i, a) in std::iter::repeat_n(&pushes[0], beam)
            .chain([&pushes[other]])
            .enumerate()
        {
            let mut child = search.nodes[0].clone();
            child.parent = Some(0);
            child.depth = 1;
            child.cost = i as f64;
            child.action = Some(a.clone());
            open.push(search.nodes.len());
            search.nodes.push(child);
        }
        let kept = search.beam(open.clone());
        assert_eq!(kept.len(), beam);
        assert!(kept.contains(&open[beam]), "{kept:?} of {open:?}");
        assert_eq!(kept[0], open[0]);
    }

    /// Among plans short of the confidence, a long plan must be clearly
    /// likelier than a short one: nine pushes with 12 of 16 particles at
    /// the goal lose to three with 10 (0.75 × 0.95⁹ = 0.47 against
    /// 0.625 × 0.95³ = 0.54), as on random-049, where rphis' particles
    /// once rated a nine-push plan so and its trials reached the goal less
    /// often than a three-push one's.
    #[test]
    fn the_likeliest_plan_is_not_a_long_one_by_a_few_particles() {
        let s = toy_scene([0.5, 0.3], &[[0.25, 0.3]]);
        let settings = noisy();
        let mut search = PhisSearch::robust(&s, settings);
        let blocked = s.config();
        let mut clear = blocked.clone();
        clear.obstacles[0] = DVec2::new(0.25, 0.08);
        let clearance = search.model.clearance;
        assert!(is_goal_with(&s, &clear, clearance) && !is_goal_with(&s, &blocked, 0.0));
        for (depth, at_goal) in [(9, 12), (3, 10)] {
            let mut node = search.nodes[0].clone();
            node.depth = depth;
            node.parent = Some(0);
            let particle = |i| if i < at_goal { &clear } else { &blocked };
            node.belief.alive = (0..16).map(|i| particle(i).clone()).collect();
            node.belief.drawn = 16;
            node.belief.nominal = clear.clone();
            node.belief.exact = super::super::belief::Exact::Alive(clear.clone());
            search.nodes.push(node);
            assert!(!search.goal_test(search.nodes.len() - 1), "depth {depth}");
        }
        assert_eq!(search.likely.map(|l| l.rating.pushes), Some(3));
    }

    /// A robust search run to its end, with the candidates a goal already
    /// beats skipped or not: its plan and the rollouts it asked for.
    fn robust_plan(scene: &Scene, skip_beaten: bool) -> (Plan, usize) {
        robust_plan_with(scene, skip_beaten, true)
    }

    /// [`robust_plan`], with the answer shortcut or not.
    fn robust_plan_with(scene: &Scene, skip_beaten: bool, shorten: bool) -> (Plan, usize) {
        let settings = noisy();
        let sim = crate::sim::RapierSim::default();
        let sim: &dyn crate::sim::Simulator = &sim;
        let mut search = PhisSearch::robust(scene, settings);
        search.skip_beaten = skip_beaten;
        search.shorten = shorten;
        let mut rollouts = 0;
        while search.expand() > 0 {
            let jobs = search.jobs();
            rollouts += jobs.len();
            let outcomes = sim
                .run_within(&jobs, search.clock.deadline())
                .expect("a batch");
            search.absorb(outcomes);
        }
        (Box::new(search).finish(), rollouts)
    }

    /// Three papallas scenes, four random ones whose robust plans are one
    /// push (where most rollouts are skipped) and one whose plan is two,
    /// so that goals found in a round cut a second layer's rounds too.
    #[test]
    fn skipping_the_candidates_a_goal_beats_changes_no_plan() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
        let papallas = ["s2", "s7", "s10"].map(|s| root.join(format!("papallas/{s}.json")));
        let random = ["070", "092", "062", "097", "079"]
            .map(|s| root.join(format!("random/random-{s}.json")));
        let files = papallas.into_iter().chain(random);
        let (mut all, mut skipped) = (0, 0);
        for f in files {
            let scene = crate::scene::load_scene(&f).expect("a bundled scene");
            let (full, n_full) = robust_plan(&scene, false);
            let (fast, n_fast) = robust_plan(&scene, true);
            let name = &scene.name;
            assert_eq!(fast.status, full.status, "{name}");
            assert_eq!(fast.actions, full.actions, "{name}");
            assert_eq!(fast.probability, full.probability, "{name}");
            assert_eq!(fast.nodes_expanded, full.nodes_expanded, "{name}");
            assert!(
                n_fast <= n_full,
                "{name}: {n_fast} rollouts against {n_full}"
            );
            all += n_full;
            skipped += n_full - n_fast;
        }
        assert!(skipped * 10 > all, "{skipped} of {all} rollouts skipped");
    }

    /// On random-057 the search's answer is two pushes, and one of them does
    /// the work of both: the shortcut keeps it alone.
    #[test]
    fn the_robust_plan_loses_a_push_the_other_makes_needless() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
        let f = root.join("random/random-057.json");
        let scene = crate::scene::load_scene(&f).expect("a bundled scene");
        let (long, _) = robust_plan_with(&scene, true, false);
        let (short, _) = robust_plan_with(&scene, true, true);
        assert_eq!(long.actions.len(), 2, "the search's answer");
        assert_eq!(short.actions.len(), 1, "the shortcut plan");
        assert!(long.actions.contains(&short.actions[0]));
        assert_eq!(short.nodes_expanded, long.nodes_expanded);
    }
}
