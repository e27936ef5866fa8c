use std::collections::{HashMap, HashSet};

use glam::DVec2;

use super::belief::{Model, particle_seeds};
use super::phis::PhisSearch;
use super::plans::{arm_path, leave_one_out, state_key, with_reach};
use super::{
    Action, Clock, Plan, PlanSettings, PrimitiveSet, Rejections, Search, Status, Transition,
    candidate_actions, judge, note,
};
use crate::analysis::Analysis;
use crate::reach::{home, is_goal_with, reach_blockers};
use crate::region::path_region_with;
use crate::scene::{Config, Scene};
use crate::sim::{Job, Outcome};
use crate::uncertainty::{NoiseSeeds, Stream};

/// Tunables of PHIM, with their defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhimParams {
    /// Leaves selected per iteration (virtual loss keeps them apart); 0
    /// picks by backend: 8 on the CPU, 64 on the GPU.
    pub batch: usize,
    /// PUCT's exploration constant c.
    pub exploration: f64,
    /// Reward each pending visit counts as while its iteration runs.
    pub virtual_loss: f64,
    /// Greedy pushes a rollout makes past the expanded child.
    pub rollout_depth: usize,
    /// Reward lost per second of simulated arm time of a successful plan.
    pub time_cost: f64,
    /// Weight of the blockers removed from Π(X), for a rollout short of the goal.
    pub dispersion: f64,
    /// Most iterations.
    pub iterations: usize,
    /// Iterations without a better plan, once one is found, before stopping.
    pub patience: usize,
    /// Plans replayed on every particle at the end, under uncertainty.
    pub validate: usize,
    /// Whether those plans' variants with one push left out are replayed
    /// too, so a push a later one makes needless is dropped.
    pub shorten: bool,
    /// The least pose and actuation noise PHIM plans against (m): its own
    /// 2D model is not the world, so a plan that only works in the exact
    /// nominal is not wanted even when no noise is given. 0 plans the
    /// nominal exactly.
    pub model_noise: f64,
    /// σ of the error the 2D model makes on every cylinder a push moves
    /// (m), drawn on each particle after each simulated push of its
    /// rollouts and of the validation, never on the nominal world. The 2D
    /// model is within a few millimetres of the 3D world on most pushed
    /// cylinders and centimetres off on some (BENCHMARKS.md, "The 2D models
    /// against the 3D evaluator"); a plan that needs a cylinder to end just
    /// so, or needs more pushes, carries more of it. 0 turns it off.
    pub model_error: f64,
    /// Whether the validation also replays the plan `phis+` makes, told
    /// of the noise PHIM plans against (a warm start, searched before the
    /// tree on the same simulator batches): where the tree finds no plan
    /// as likely as that one, PHIM returns it.
    pub seed_with_phis: bool,
    /// How many particles' worth of share (of [`PlanSettings::particles`])
    /// a plan with fewer pushes may fall short of the likeliest validated
    /// plan and still be chosen over it: a plan that needs more pushes must
    /// be clearly more robust to be worth them.
    pub fewer_pushes_within: f64,
}

impl Default for PhimParams {
    fn default() -> Self {
        PhimParams {
            batch: 0,
            exploration: 1.0,
            virtual_loss: 1.0,
            rollout_depth: 2,
            time_cost: 0.005,
            dispersion: 0.3,
            iterations: 48,
            patience: 6,
            validate: 8,
            shorten: true,
            model_noise: 0.005,
            model_error: 0.005,
            seed_with_phis: true,
            fewer_pushes_within: 2.0,
        }
    }
}

impl PhimParams {
    /// The batch on a backend: [`PhimParams::batch`], or its default.
    pub fn batch_for(&self, gpu: bool) -> usize {
        match (self.batch, gpu) {
            (0, false) => 8,
            (0, true) => 64,
            (b, _) => b,
        }
    }
}

/// PUCT's score of a child: its mean value, with `pending` visits counted
/// as `virtual_loss` each, plus c · prior · √(parent visits) / (1 + visits).
/// An unvisited child's mean is `fpu` (its parent's mean).
pub fn puct(child: &EdgeStats, parent_visits: f64, fpu: f64, p: &PhimParams) -> f64 {
    let n = child.visits + child.pending;
    let q = if n > 0.0 {
        (child.value - p.virtual_loss * child.pending) / n
    } else {
        fpu
    };
    q + p.exploration * child.prior * parent_visits.max(1.0).sqrt() / (1.0 + n)
}

/// What PUCT reads of a tree edge.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EdgeStats {
    /// Completed visits.
    pub visits: f64,
    /// Sum of their rewards.
    pub value: f64,
    /// Visits selected in this iteration and not yet backed up.
    pub pending: f64,
    /// The prior of the push.
    pub prior: f64,
}

impl EdgeStats {
    /// The mean value, 0 before any visit.
    pub fn mean(&self) -> f64 {
        if self.visits > 0.0 {
            self.value / self.visits
        } else {
            0.0
        }
    }
}

/// How good a simulated episode is, in [0, 1]: 0 when a push broke a rule;
/// for a goal, 1 (0.9 when Π(X) is clear only by the rule, not with the
/// clearance) minus `time_cost` per second of arm time `seconds`; short of
/// the goal, `dispersion` × the share of the root's blockers no longer in
/// the way.
pub fn reward(end: &EndState, p: &PhimParams) -> f64 {
    match *end {
        EndState::Failed => 0.0,
        EndState::Goal { clear, seconds } => {
            let base = if clear { 1.0 } else { 0.9 };
            (base - p.time_cost * seconds).max(0.05)
        }
        EndState::Short { removed, root } => p.dispersion * removed as f64 / root.max(1) as f64,
    }
}

/// How a rollout ended, for [`reward`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EndState {
    /// A push broke a rule.
    Failed,
    /// The goal, with the clearance or by the rule only, after `seconds` of arm time.
    Goal {
        /// Π(X) is clear with the planner's clearance.
        clear: bool,
        /// Simulated arm time of the episode, final reach included (s).
        seconds: f64,
    },
    /// Short of the goal.
    Short {
        /// Root blockers fewer now.
        removed: usize,
        /// Blockers at the root.
        root: usize,
    },
}

#[derive(Clone, Debug)]
struct Node {
    state: Config,
    parent: Option<usize>,
    action: Option<Action>,
    depth: usize,
    /// Arm path length so far (m).
    cost: f64,
    at: DVec2,
    children: Vec<usize>,
    expanded: bool,
    stats: EdgeStats,
    /// Blockers left (Π(X) by the rule, or the reach's).
    blockers: usize,
    /// Blockers left with the clearance.
    wide: usize,
    /// A nominal goal: not expanded.
    goal: bool,
}

/// One simulator job the search owns until its outcome comes back; its
/// start is shared by every candidate pushed from the same configuration.
struct Work {
    /// Index into [`PhimSearch::starts`].
    start: usize,
    path: Vec<DVec2>,
    heading: DVec2,
}

/// A leaf being expanded this iteration: its candidates, in work order.
struct Expanding {
    leaf: usize,
    actions: Vec<Action>,
}

/// Expansions in flight, with the priors of their candidates.
type Expansions = Vec<(Expanding, Vec<f64>)>;

/// A rollout in flight.
struct Rollout {
    /// The tree node the reward is backed up from.
    node: usize,
    /// The leaf whose iteration this is (its path holds the virtual loss).
    leaf: usize,
    state: Config,
    cost: f64,
    at: DVec2,
    depth: usize,
    steps: usize,
    actions: Vec<Action>,
    /// The state after each of `actions`.
    states: Vec<Config>,
    /// The first step replays the child's push on a particle.
    replay: Option<Action>,
    /// That replay has run.
    replayed: bool,
    failed: bool,
    done: bool,
    /// Candidates of the step in flight.
    trying: Vec<Action>,
    /// This rollout's particle draws.
    rng: rand_chacha::ChaCha8Rng,
}

/// A plan found, with what ranks it.
#[derive(Clone, Debug)]
struct Found {
    actions: Vec<Action>,
    /// The nominal state the search recorded after each push.
    states: Vec<Config>,
    clear: bool,
    cost: f64,
}

impl Found {
    /// The search's ranking: the clearance first, then the fewest pushes,
    /// then the shortest arm path.
    fn rank(&self, o: &Found) -> std::cmp::Ordering {
        (!self.clear, self.actions.len())
            .cmp(&(!o.clear, o.actions.len()))
            .then(self.cost.total_cmp(&o.cost))
    }

    fn better_than(&self, o: &Found) -> bool {
        self.rank(o).is_lt()
    }
}

/// A validated plan's particles: replayed, at the goal by the rule, and at
/// the goal with Π(X) clear by the clearance.
#[derive(Clone, Copy, Debug, Default)]
struct Share {
    particles: usize,
    rule: usize,
    clear: usize,
}

/// A plan replayed on one particle at the end.
struct Check {
    plan: usize,
    state: Config,
    step: usize,
    failed: bool,
    /// The nominal world, without noise.
    exact: bool,
    /// A plan found with one push left out ([`PhimSearch::shortened`]).
    variant: bool,
    rng: rand_chacha::ChaCha8Rng,
    /// The state after each push so far (kept in the nominal world only: a
    /// shortened plan's recorded states are these).
    states: Vec<Config>,
}

enum Phase {
    Select,
    Expand(Expansions),
    Rollout(Vec<Rollout>),
    Validate(Vec<Check>),
    Done,
}

/// PHIM (after Vieira et al., arXiv 2210.01283): Monte-Carlo tree search
/// over the pushes of the improved primitive set at every r in R_{ν,h},
/// guided by the persistence diagram, on leaf-parallel simulator batches.
///
/// Each iteration selects [`PhimParams::batch`] leaves by PUCT with virtual
/// loss, simulates every candidate push of each as one batch (the leaves'
/// children), then rolls out from the best child of each by the greedy
/// `phia+` rule ([`PhimParams::rollout_depth`] pushes, each step one
/// batch), and backs the rollout's reward ([`reward`]) up the path. Under
/// uncertainty the candidates also hold `rphis`'s sweeps with wider margins,
/// and every rollout runs in its own particle (the child's push replayed
/// from a noisy copy of its parent, with actuation noise), so a node's value
/// estimates its chance of success; the best plans found, and their
/// variants with one push left out ([`PhimParams::shorten`]), are then
/// replayed on [`PlanSettings::particles`] worlds each, the nominal one
/// first, and the likeliest that works in the nominal world is returned (the
/// fewest pushes within [`PhimParams::fewer_pushes_within`] particles of
/// it), with its probability. A
/// plan's share there is of the particles that reach the goal by every rule
/// but the walls, times the chance that its arm keeps off the walls under
/// the actuation noise ([`crate::walls::wall_survival`]), which is known
/// exactly and so is not left to the draws. When none
/// works there, the likeliest is returned with status infeasible. The
/// plan `phis+` makes, told of the same noise, is searched first on the
/// same batches and replayed with them ([`PhimParams::seed_with_phis`]).
///
/// PHIM plans against at least [`PhimParams::model_noise`] even when no
/// noise is given: its 2D model is not the world.
///
/// The prior of a push at radius r is the persistence of the clustering it
/// pushes: the length of the radius interval over which CC(X, r) stays as
/// it is (the gap from r to the next H0 death; the essential class, r past
/// every death, gets the largest finite death), shared equally by the
/// primitives at that radius. Well-separated clusters are tried first.
///
/// The search is a state machine ([`Search`]), so a bench can put the
/// batches of many scenes into one simulator call.
pub struct PhimSearch<'a> {
    scene: &'a Scene,
    settings: PlanSettings,
    params: PhimParams,
    batch: usize,
    model: Model,
    seeds: NoiseSeeds,
    clock: Clock,
    nodes: Vec<Node>,
    phase: Phase,
    work: Vec<Work>,
    /// The start configurations of `work`'s jobs, one per configuration.
    starts: Vec<Config>,
    root_blockers: usize,
    found: Vec<Found>,
    best: Option<usize>,
    iterations: usize,
    since_better: usize,
    rollouts: usize,
    budget_hit: bool,
    rejected: Rejections,
    /// Share of particles the chosen plan brought to the goal.
    probability: Option<f64>,
    chosen: Option<usize>,
    /// The chosen plan fails in the nominal world (no validated plan
    /// works there): returned as the likeliest, not as a solution.
    chosen_fails: bool,
    done_at: Option<std::time::Duration>,
    reached: HashSet<Vec<[i64; 2]>>,
    /// The `phis+` search of [`PhimParams::seed_with_phis`] while it runs.
    warm: Option<Box<PhisSearch<'a>>>,
    /// Its plan, replayed with the tree's best in the validation.
    warm_plan: Option<Found>,
}

fn blockers(scene: &Scene, c: &Config, clearance: f64) -> usize {
    let region = path_region_with(scene, c, clearance).obstacles.len();
    if region > 0 {
        region
    } else {
        reach_blockers(scene, c).len()
    }
}

/// The PH prior of each action ([`PhimSearch`]), normalised to sum to 1.
fn priors(an: &Analysis, actions: &[Action]) -> Vec<f64> {
    let last = an.deaths.last().copied().unwrap_or(1.0);
    let gap = |r: Option<f64>| match r {
        Some(r) => an
            .deaths
            .iter()
            .find(|&&d| d > r)
            .map_or(last, |&d| d - r)
            .max(1e-6),
        None => 1.0,
    };
    let mut per_radius: HashMap<u64, usize> = HashMap::new();
    for a in actions {
        *per_radius
            .entry(a.radius.unwrap_or(-1.0).to_bits())
            .or_default() += 1;
    }
    let w: Vec<f64> = actions
        .iter()
        .map(|a| gap(a.radius) / per_radius[&a.radius.unwrap_or(-1.0).to_bits()] as f64)
        .collect();
    let sum: f64 = w.iter().sum();
    w.iter().map(|x| x / sum).collect()
}

impl<'a> PhimSearch<'a> {
    /// A search from the scene's initial configuration; `gpu` sizes the
    /// default batch.
    pub fn new(scene: &'a Scene, settings: PlanSettings, gpu: bool) -> Self {
        let params = settings.phim;
        let floor = params.model_noise.max(0.0);
        let mut planned = settings;
        planned.uncertainty.pose = planned.uncertainty.pose.max(floor);
        planned.uncertainty.actuation = planned.uncertainty.actuation.max(floor);
        let model = Model::robust(&planned);
        let state = scene.config();
        let root_blockers = blockers(scene, &state, 0.0);
        let root = Node {
            goal: is_goal_with(scene, &state, 0.0),
            wide: blockers(scene, &state, settings.clearance),
            blockers: root_blockers,
            state,
            parent: None,
            action: None,
            depth: 0,
            cost: 0.0,
            at: home(scene),
            children: Vec::new(),
            expanded: false,
            stats: EdgeStats {
                prior: 1.0,
                ..EdgeStats::default()
            },
        };
        let mut s = PhimSearch {
            scene,
            settings,
            params,
            batch: params.batch_for(gpu).max(1),
            model,
            seeds: particle_seeds(scene, &settings, "phim"),
            clock: Clock::start(settings.budget.time),
            reached: HashSet::from([state_key(&root.state)]),
            nodes: vec![root],
            phase: Phase::Select,
            work: Vec::new(),
            starts: Vec::new(),
            root_blockers,
            found: Vec::new(),
            best: None,
            iterations: 0,
            since_better: 0,
            rollouts: 0,
            budget_hit: false,
            rejected: Rejections::new(),
            probability: None,
            chosen: None,
            chosen_fails: false,
            done_at: None,
            warm: (params.seed_with_phis && !planned.uncertainty.is_exact())
                .then(|| Box::new(PhisSearch::new(scene, planned, PrimitiveSet::Plus))),
            warm_plan: None,
        };
        if s.nodes[0].goal {
            let end = s.end_state(&s.nodes[0].state, 0.0, s.nodes[0].at);
            s.record_goal((Vec::new(), Vec::new()), end, 0.0);
        }
        s
    }

    /// The warm start's next batch while it runs (`Some(n)`, n > 0); once
    /// it ends, keeps its plan for the validation and gives `None`.
    fn expand_warm(&mut self) -> Option<usize> {
        let n = self.warm.as_mut()?.expand();
        if n > 0 {
            return Some(n);
        }
        let plan = self.warm.take()?.finish();
        if plan.status == Status::Solved && !plan.actions.is_empty() {
            let cost = arm_path(self.scene, &plan.actions).0;
            self.warm_plan = Some(Found {
                actions: plan.actions,
                states: Vec::new(),
                clear: false,
                cost,
            });
        }
        None
    }

    fn noisy(&self) -> bool {
        !self.model.noise.is_exact()
    }

    /// [`PhimParams::model_error`] on a particle's push from `before` to
    /// `after`; none when the search plans the nominal exactly.
    fn model_error(&self, before: &Config, after: &mut Config, rng: &mut rand_chacha::ChaCha8Rng) {
        if self.noisy() {
            let sigma = self.settings.phim.model_error.max(0.0);
            crate::uncertainty::model_error(self.scene, before, after, sigma, rng);
        }
    }

    /// The pushes from the root to `n`, with the state after each.
    fn path_to(&self, mut n: usize) -> (Vec<Action>, Vec<Config>) {
        let (mut actions, mut states) = (Vec::new(), Vec::new());
        while let (Some(a), Some(p)) = (&self.nodes[n].action, self.nodes[n].parent) {
            actions.push(a.clone());
            states.push(self.nodes[n].state.clone());
            n = p;
        }
        actions.reverse();
        states.reverse();
        (actions, states)
    }

    /// The states the search recorded after each push of the plan it
    /// returns (call once [`Search::expand`] returned 0).
    pub fn predicted_states(&self) -> Option<&[Config]> {
        self.chosen.map(|c| self.found[c].states.as_slice())
    }

    /// How an episode at `state`, after `cost` metres of arm path ending at
    /// `at`, ends: a goal (with its arm time) or short of one.
    fn end_state(&self, state: &Config, cost: f64, at: DVec2) -> EndState {
        if !is_goal_with(self.scene, state, 0.0) {
            let left = blockers(self.scene, state, 0.0);
            return EndState::Short {
                removed: self.root_blockers.saturating_sub(left),
                root: self.root_blockers,
            };
        }
        let clearance = self.settings.clearance;
        let length = with_reach(self.scene, cost, at, state);
        EndState::Goal {
            clear: clearance <= 0.0 || is_goal_with(self.scene, state, clearance),
            seconds: length / self.scene.arm.speed,
        }
    }

    /// Keeps `actions` (with the `states` after them) as a plan if they end
    /// at a nominal goal (`end`), after `cost` metres of arm path.
    fn record_goal(
        &mut self,
        (actions, states): (Vec<Action>, Vec<Config>),
        end: EndState,
        cost: f64,
    ) {
        if let EndState::Goal { clear, .. } = end {
            self.keep(Found {
                actions,
                states,
                clear,
                cost,
            });
        }
    }

    /// Adds a plan found, and notes whether it beats the best so far.
    fn keep(&mut self, found: Found) {
        if self.found.iter().any(|f| f.actions == found.actions) {
            return;
        }
        let better = self.best.is_none_or(|b| found.better_than(&self.found[b]));
        self.found.push(found);
        if better {
            self.best = Some(self.found.len() - 1);
            self.since_better = 0;
        }
    }

    /// Whether the search should stop before another iteration.
    fn should_stop(&mut self) -> bool {
        let budget = self.settings.budget;
        let out = self.clock.expired()
            || self.expanded() >= budget.max_nodes
            || self.iterations >= self.params.iterations;
        if out {
            self.budget_hit = true;
        }
        out || (self.best.is_some() && self.since_better >= self.params.patience)
    }

    fn expanded(&self) -> usize {
        self.nodes.iter().filter(|n| n.expanded).count()
    }

    /// The next leaf by PUCT, skipping `closed` subtrees (pending leaves,
    /// goals, nodes at the depth limit, and subtrees with nothing open).
    fn descend(&mut self, closed: &mut HashSet<usize>) -> Option<usize> {
        'restart: loop {
            if closed.contains(&0) {
                return None;
            }
            let mut n = 0;
            loop {
                let node = &self.nodes[n];
                if !node.expanded {
                    if node.goal || node.depth >= self.settings.budget.max_depth {
                        self.budget_hit |= !node.goal;
                        closed.insert(n);
                        continue 'restart;
                    }
                    return Some(n);
                }
                let parent_visits = node.stats.visits + node.stats.pending;
                let fpu = node.stats.mean();
                let next = node
                    .children
                    .iter()
                    .copied()
                    .filter(|c| !closed.contains(c))
                    .map(|c| {
                        (
                            c,
                            puct(&self.nodes[c].stats, parent_visits, fpu, &self.params),
                        )
                    })
                    .fold(None::<(usize, f64)>, |best, (c, u)| match best {
                        Some((_, bu)) if bu >= u => best,
                        _ => Some((c, u)),
                    });
                match next {
                    Some((c, _)) => n = c,
                    None => {
                        closed.insert(n);
                        continue 'restart;
                    }
                }
            }
        }
    }

    fn add_pending(&mut self, mut n: usize, d: f64) {
        loop {
            self.nodes[n].stats.pending += d;
            match self.nodes[n].parent {
                Some(p) => n = p,
                None => return,
            }
        }
    }

    /// Backs `r` up from `from` to the root, and lifts the virtual loss of
    /// `leaf`'s path.
    fn backup(&mut self, from: usize, leaf: usize, r: f64) {
        let mut n = from;
        loop {
            self.nodes[n].stats.visits += 1.0;
            self.nodes[n].stats.value += r;
            match self.nodes[n].parent {
                Some(p) => n = p,
                None => break,
            }
        }
        self.add_pending(leaf, -1.0);
    }

    /// Queues `start` as the start of the jobs [`PhimSearch::queue`] adds next.
    fn share_start(&mut self, start: Config) {
        self.starts.push(start);
    }

    /// Queues a job from the last shared start.
    fn queue(&mut self, path: Vec<DVec2>, heading: DVec2) {
        self.work.push(Work {
            start: self.starts.len() - 1,
            path,
            heading,
        });
    }

    /// Starts an iteration: selects the leaves and queues every candidate
    /// push of each.
    fn start_iteration(&mut self) {
        if self.should_stop() {
            self.start_validation();
            return;
        }
        let mut closed = HashSet::new();
        let mut leaves = Vec::new();
        while leaves.len() < self.batch {
            let Some(leaf) = self.descend(&mut closed) else {
                break;
            };
            closed.insert(leaf);
            self.add_pending(leaf, 1.0);
            leaves.push(leaf);
        }
        if leaves.is_empty() {
            self.start_validation();
            return;
        }
        self.iterations += 1;
        self.since_better += 1;
        let mut expanding = Vec::new();
        for leaf in leaves {
            let state = self.nodes[leaf].state.clone();
            let an = Analysis::new(self.scene, &state, &self.settings.topology);
            let actions = if an.blockers.is_empty() {
                Vec::new()
            } else {
                self.model
                    .candidates(self.scene, &state, &an, PrimitiveSet::Plus)
            };
            let pr = priors(&an, &actions);
            self.share_start(state);
            for a in &actions {
                self.queue(a.waypoints.clone(), a.heading);
            }
            expanding.push((Expanding { leaf, actions }, pr));
        }
        self.phase = Phase::Expand(expanding);
    }

    /// The leaves' children from their outcomes, and a rollout from the
    /// best child of each.
    fn absorb_expansion(&mut self, expanding: Expansions, outs: Vec<Option<Outcome>>) {
        let mut outs = outs.into_iter();
        let mut rollouts = Vec::new();
        for (e, pr) in expanding {
            let leaf = e.leaf;
            self.nodes[leaf].expanded = true;
            let (cost, at, depth) = {
                let n = &self.nodes[leaf];
                (n.cost, n.at, n.depth)
            };
            for (a, prior) in e.actions.into_iter().zip(pr) {
                let Some(out) = outs.next().flatten() else {
                    self.budget_hit = true;
                    continue;
                };
                let Some(c) = note(&mut self.rejected, judge(self.scene, &self.settings, &out))
                else {
                    continue;
                };
                if !self.reached.insert(state_key(&c)) {
                    continue;
                }
                let child_cost = cost + a.path_length(at);
                let child_at = a.end(at);
                let goal = is_goal_with(self.scene, &c, 0.0);
                let node = Node {
                    blockers: blockers(self.scene, &c, 0.0),
                    wide: blockers(self.scene, &c, self.settings.clearance),
                    goal,
                    state: c,
                    parent: Some(leaf),
                    action: Some(a),
                    depth: depth + 1,
                    cost: child_cost,
                    at: child_at,
                    children: Vec::new(),
                    expanded: false,
                    stats: EdgeStats {
                        prior,
                        ..EdgeStats::default()
                    },
                };
                let id = self.nodes.len();
                self.nodes.push(node);
                self.nodes[leaf].children.push(id);
                if goal {
                    let n = &self.nodes[id];
                    let end = self.end_state(&n.state, child_cost, child_at);
                    self.nodes[id].stats.visits = 1.0;
                    self.nodes[id].stats.value = reward(&end, &self.params);
                    let path = self.path_to(id);
                    self.record_goal(path, end, child_cost);
                }
            }
            // The rollout goes on from the child the greedy phia+ rule picks.
            let best = self.nodes[leaf].children.iter().copied().min_by(|&x, &y| {
                let k = |n: &Node| (n.blockers, n.wide);
                let (a, b) = (&self.nodes[x], &self.nodes[y]);
                k(a).cmp(&k(b)).then(a.cost.total_cmp(&b.cost))
            });
            let Some(child) = best else {
                self.backup(leaf, leaf, 0.0);
                continue;
            };
            self.rollouts += 1;
            let n = &self.nodes[child];
            let noisy = self.noisy();
            let mut rng = self.seeds.rng(Stream::Particles, 1 + self.rollouts as u64);
            let state = if noisy {
                let parent = &self.nodes[leaf].state;
                self.model.noise.sample_config(self.scene, parent, &mut rng)
            } else {
                n.state.clone()
            };
            rollouts.push(Rollout {
                node: child,
                leaf,
                state,
                cost: n.cost,
                at: n.at,
                depth: n.depth,
                steps: 0,
                actions: Vec::new(),
                states: Vec::new(),
                replay: noisy.then(|| n.action.clone()).flatten(),
                replayed: !noisy,
                failed: false,
                done: false,
                trying: Vec::new(),
                rng,
            });
        }
        self.phase = Phase::Rollout(rollouts);
    }

    /// Queues the next step of every rollout still going; false when none is.
    fn rollout_step(&mut self, rollouts: &mut [Rollout]) -> bool {
        let max_depth = self.settings.budget.max_depth;
        for r in rollouts.iter_mut().filter(|r| !r.done) {
            if let Some(a) = r.replay.take() {
                let path = self.model.noise.sample_path(&a.waypoints, &mut r.rng);
                self.share_start(r.state.clone());
                self.queue(path, a.heading);
                r.trying = vec![a];
                continue;
            }
            let goal = is_goal_with(self.scene, &r.state, 0.0);
            if goal || r.steps >= self.params.rollout_depth || r.depth >= max_depth {
                r.done = true;
                continue;
            }
            let an = Analysis::new(self.scene, &r.state, &self.settings.topology);
            if an.blockers.is_empty() {
                r.done = true;
                continue;
            }
            r.trying = candidate_actions(self.scene, &r.state, &an, PrimitiveSet::Plus);
            self.share_start(r.state.clone());
            for a in &r.trying {
                let path = self.model.noise.sample_path(&a.waypoints, &mut r.rng);
                self.queue(path, a.heading);
            }
            if r.trying.is_empty() {
                r.done = true;
            }
        }
        !self.work.is_empty()
    }

    fn absorb_rollouts(&mut self, mut rollouts: Vec<Rollout>, outs: Vec<Option<Outcome>>) {
        let mut outs = outs.into_iter();
        for r in rollouts
            .iter_mut()
            .filter(|r| !r.done && !r.trying.is_empty())
        {
            let trying = std::mem::take(&mut r.trying);
            let replay = !r.replayed;
            let mut best: Option<(Action, Config, (usize, usize))> = None;
            for a in trying {
                let Some(out) = outs.next().flatten() else {
                    self.budget_hit = true;
                    continue;
                };
                match judge(self.scene, &self.settings, &out) {
                    Transition::Failed(_) if replay => r.failed = true,
                    Transition::Moved(c) => {
                        let k = (
                            blockers(self.scene, &c, 0.0),
                            blockers(self.scene, &c, self.settings.clearance),
                        );
                        if best.as_ref().is_none_or(|b| k < b.2) {
                            best = Some((a, c, k));
                        }
                    }
                    _ => {}
                }
            }
            if let Some((_, c, _)) = best.as_mut() {
                self.model_error(&r.state, c, &mut r.rng);
            }
            if replay {
                r.replayed = true;
                if let Some((_, c, _)) = best {
                    r.state = c;
                }
                r.done = r.failed;
                continue;
            }
            match best {
                Some((a, c, _)) => {
                    r.cost += a.path_length(r.at);
                    r.at = a.end(r.at);
                    r.states.push(c.clone());
                    r.state = c;
                    r.steps += 1;
                    r.depth += 1;
                    r.actions.push(a);
                }
                None => r.done = true,
            }
        }
        self.phase = Phase::Rollout(rollouts);
    }

    /// Backs up every finished rollout of the iteration.
    fn finish_rollouts(&mut self, rollouts: Vec<Rollout>) {
        for r in rollouts {
            let end = if r.failed {
                EndState::Failed
            } else {
                self.end_state(&r.state, r.cost, r.at)
            };
            let (mut actions, mut states) = self.path_to(r.node);
            actions.extend(r.actions);
            states.extend(r.states);
            if self.noisy() {
                // A goal in the rollout's particle: a candidate plan, which
                // the validation replays on fresh particles.
                if let EndState::Goal { clear, .. } = end {
                    self.keep(Found {
                        actions,
                        states: Vec::new(),
                        clear,
                        cost: r.cost,
                    });
                }
            } else {
                self.record_goal((actions, states), end, r.cost);
            }
            let value = reward(&end, &self.params);
            self.backup(r.node, r.leaf, value);
        }
        self.phase = Phase::Select;
    }

    /// Ends the search: under uncertainty, replays the best plans found on
    /// every particle; otherwise takes the best by its key.
    fn start_validation(&mut self) {
        self.done_at.get_or_insert_with(|| self.clock.elapsed());
        let mut order: Vec<usize> = (0..self.found.len()).collect();
        order.sort_by(|&a, &b| self.found[a].rank(&self.found[b]).then(a.cmp(&b)));
        order.truncate(self.params.validate.max(1));
        if let Some(w) = self.warm_plan.take() {
            match self.found.iter().position(|f| f.actions == w.actions) {
                Some(i) if order.contains(&i) => {}
                Some(i) => order.push(i),
                None => {
                    self.found.push(w);
                    order.push(self.found.len() - 1);
                }
            }
        }
        if order.is_empty() || !self.noisy() {
            self.chosen = self.best;
            self.phase = Phase::Done;
            return;
        }
        // Each plan, and each of its one-push-shorter variants on the
        // particles of the plan it comes from.
        let mut plans: Vec<(usize, usize)> = order.iter().map(|&p| (p, p)).collect();
        for &p in &order {
            for v in self.shortened(p) {
                plans.push((v, p));
            }
        }
        let k = self.settings.particles.max(1);
        let root = self.scene.config();
        let mut checks = Vec::new();
        for &(plan, draws) in &plans {
            for j in 0..k {
                let mut rng = self
                    .seeds
                    .rng(Stream::Particles, (1 << 40) + (draws * k + j) as u64);
                // Particle 0 is the nominal world itself, pushed exactly.
                let state = if j == 0 {
                    root.clone()
                } else {
                    self.model.noise.sample_config(self.scene, &root, &mut rng)
                };
                checks.push(Check {
                    plan,
                    state,
                    step: 0,
                    failed: false,
                    exact: j == 0,
                    variant: plan != draws,
                    rng,
                    states: Vec::new(),
                });
            }
        }
        self.phase = Phase::Validate(checks);
    }

    fn validation_step(&mut self, checks: &mut [Check]) -> bool {
        for c in checks.iter_mut().filter(|c| !c.failed) {
            let plan = &self.found[c.plan].actions;
            if let Some(a) = plan.get(c.step) {
                let path = if c.exact {
                    a.waypoints.clone()
                } else {
                    self.model.noise.sample_path(&a.waypoints, &mut c.rng)
                };
                let heading = a.heading;
                self.share_start(c.state.clone());
                self.queue(path, heading);
            }
        }
        !self.work.is_empty()
    }

    fn absorb_validation(&mut self, mut checks: Vec<Check>, outs: Vec<Option<Outcome>>) {
        let mut outs = outs.into_iter();
        for c in checks.iter_mut().filter(|c| !c.failed) {
            if c.step >= self.found[c.plan].actions.len() {
                continue;
            }
            c.step += 1;
            match outs.next().flatten() {
                None => {
                    self.budget_hit = true;
                    c.failed = true;
                }
                Some(out) => {
                    // Wall touches are counted exactly by the plan's wall
                    // survival (`choose`), not drawn on the particles.
                    let judged = if c.exact {
                        judge(self.scene, &self.settings, &out)
                    } else {
                        self.model.judge(self.scene, &self.settings, &out)
                    };
                    match judged {
                        Transition::Moved(mut s) => {
                            if !c.exact {
                                self.model_error(&c.state, &mut s, &mut c.rng);
                            }
                            c.state = s;
                        }
                        Transition::Unchanged => {}
                        Transition::Failed(_) => c.failed = true,
                    }
                }
            }
            if c.exact {
                c.states.push(c.state.clone());
            }
        }
        self.phase = Phase::Validate(checks);
    }

    /// Adds to the plans found the variants of plan `p` with one push left
    /// out, not found already, and returns their indices. A rollout's greedy
    /// pushes can include one a later push makes needless; validation then
    /// prefers the shorter plan at the same share. Their states and
    /// clearance come from their replay in the nominal world.
    fn shortened(&mut self, p: usize) -> Vec<usize> {
        let actions = self.found[p].actions.clone();
        if !self.params.shorten || actions.len() < 2 {
            return Vec::new();
        }
        let mut added = Vec::new();
        for (_, rest) in leave_one_out(&actions) {
            if self.found.iter().any(|f| f.actions == rest) {
                continue;
            }
            let cost = arm_path(self.scene, &rest).0;
            self.found.push(Found {
                actions: rest,
                states: Vec::new(),
                clear: false,
                cost,
            });
            added.push(self.found.len() - 1);
        }
        added
    }

    /// Each replayed plan's particles at the goal, the plans that reach it
    /// in the nominal world, and the shortened plans. Plans without
    /// recorded states (the shortened ones, and those a rollout found in its
    /// particle) take their states and clearance from their nominal replay.
    fn tally(
        &mut self,
        checks: &[Check],
    ) -> (HashMap<usize, Share>, HashSet<usize>, HashSet<usize>) {
        let clearance = self.settings.clearance;
        for c in checks.iter().filter(|c| c.exact) {
            let f = &mut self.found[c.plan];
            if f.states.is_empty() {
                f.clear = clearance <= 0.0 || is_goal_with(self.scene, &c.state, clearance);
                f.states = c.states.clone();
            }
        }
        let shortened = checks
            .iter()
            .filter(|c| c.variant)
            .map(|c| c.plan)
            .collect();
        let mut share: HashMap<usize, Share> = HashMap::new();
        let mut nominal = HashSet::new();
        for c in checks {
            let e = share.entry(c.plan).or_default();
            e.particles += 1;
            if c.failed || !is_goal_with(self.scene, &c.state, 0.0) {
                continue;
            }
            e.rule += 1;
            if c.exact {
                nominal.insert(c.plan);
            }
            // An obstacle that the 2D model leaves at Π(X)'s edge is often
            // left in it by the 3D world: the share that counts is the one
            // clear by the clearance.
            if clearance <= 0.0 || is_goal_with(self.scene, &c.state, clearance) {
                e.clear += 1;
            }
        }
        (share, nominal, shortened)
    }

    /// The validated plan: of those that reach the goal in the nominal world
    /// (particle 0), and within [`PhimParams::fewer_pushes_within`]
    /// particles of the largest share at the goal with Π(X) clear by the
    /// clearance (times the plan's wall survival), the fewest pushes; of
    /// those, within one particle of the likeliest of as many pushes, the
    /// clearance, then the shortest arm path.
    fn choose(&mut self, checks: Vec<Check>) {
        let (mut share, nominal, shortened) = self.tally(&checks);
        // A plan that fails in the nominal world is kept only when every
        // plan does.
        if !nominal.is_empty() {
            share.retain(|p, _| nominal.contains(p));
        }
        // A shortened plan must work in the nominal world.
        share.retain(|p, _| !shortened.contains(p) || nominal.contains(p));
        // Counted with the clearance unless no particle of any plan is
        // clear by it.
        let by_clearance = share.values().any(|s| s.clear > 0);
        let survival: HashMap<usize, f64> =
            share.keys().map(|&p| (p, self.wall_survival(p))).collect();
        let rate = |p: usize| {
            let s = share[&p];
            let ok = if by_clearance { s.clear } else { s.rule };
            ok as f64 / s.particles as f64 * survival[&p]
        };
        let top = share.keys().map(|&p| rate(p)).fold(0.0, f64::max);
        let particle = 1.0 / self.settings.particles.max(1) as f64;
        let pushes = |p: usize| self.found[p].actions.len();
        // The fewest pushes among the plans within `fewer_pushes_within`
        // particles of the likeliest: a longer plan must be clearly more
        // robust to be worth its pushes.
        let within = self.params.fewer_pushes_within * particle + 1e-9;
        let fewest = share
            .keys()
            .filter(|&&p| rate(p) >= top - within)
            .map(|&p| pushes(p))
            .min();
        let of_fewest = |p: &usize| Some(pushes(*p)) == fewest;
        // Of those plans of that many pushes, the ones within one particle
        // of the likeliest of them (two of the likeliest of all would let
        // in a cheaper but less likely plan of as many pushes), the clear
        // by the clearance first, then the shortest arm path.
        let top_of_fewest = share
            .keys()
            .filter(|p| of_fewest(p))
            .map(|&p| rate(p))
            .fold(0.0, f64::max);
        let mut plans: Vec<usize> = share
            .keys()
            .copied()
            .filter(|&p| rate(p) >= top - within)
            .filter(|p| of_fewest(p) && rate(*p) >= top_of_fewest - particle - 1e-9)
            .collect();
        plans.sort_by(|&a, &b| {
            let (fa, fb) = (&self.found[a], &self.found[b]);
            (!fa.clear)
                .cmp(&!fb.clear)
                .then(fa.cost.total_cmp(&fb.cost))
                .then(a.cmp(&b))
        });
        let best = plans.first().map(|&p| (p, rate(p)));
        self.chosen = best.map(|b| b.0);
        self.chosen_fails = nominal.is_empty();
        self.probability = best.map(|b| b.1);
        self.phase = Phase::Done;
    }

    /// The chance that plan `p`'s arm keeps off the walls under the
    /// actuation noise PHIM plans against ([`Model::keeps_off_walls`]): left
    /// to 16 particles ([`Model::judge`]), the likeliest of several plans
    /// beside a wall is often one whose particles were lucky.
    fn wall_survival(&self, p: usize) -> f64 {
        self.found[p]
            .actions
            .iter()
            .map(|a| self.model.keeps_off_walls(self.scene, a))
            .product()
    }

    /// Prepares the current phase's work; 0 when it moved on without any.
    fn prepare(&mut self) -> usize {
        self.work.clear();
        self.starts.clear();
        match std::mem::replace(&mut self.phase, Phase::Done) {
            Phase::Select => self.start_iteration(),
            // Leaves with no candidate to simulate: expanded with no children.
            Phase::Expand(e) => self.absorb_expansion(e, Vec::new()),
            Phase::Rollout(mut rs) => {
                if self.rollout_step(&mut rs) {
                    self.phase = Phase::Rollout(rs);
                } else {
                    self.finish_rollouts(rs);
                }
            }
            Phase::Validate(mut cs) => {
                if self.validation_step(&mut cs) {
                    self.phase = Phase::Validate(cs);
                } else {
                    self.choose(cs);
                }
            }
            Phase::Done => {}
        }
        self.work.len()
    }
}

impl Search for PhimSearch<'_> {
    fn expand(&mut self) -> usize {
        if let Some(n) = self.expand_warm() {
            return n;
        }
        loop {
            let n = self.prepare();
            if n > 0 || matches!(self.phase, Phase::Done) {
                return n;
            }
        }
    }

    fn jobs(&self) -> Vec<Job<'_>> {
        if let Some(w) = &self.warm {
            return w.jobs();
        }
        self.work
            .iter()
            .map(|w| Job {
                scene: self.scene,
                start: &self.starts[w.start],
                path: &w.path,
                heading: w.heading,
            })
            .collect()
    }

    fn absorb(&mut self, outcomes: Vec<Option<Outcome>>) {
        if let Some(w) = &mut self.warm {
            return w.absorb(outcomes);
        }
        let mut outcomes = outcomes;
        outcomes.resize(self.work.len(), None);
        self.work.clear();
        self.starts.clear();
        match std::mem::replace(&mut self.phase, Phase::Done) {
            Phase::Expand(e) => self.absorb_expansion(e, outcomes),
            Phase::Rollout(rs) => self.absorb_rollouts(rs, outcomes),
            Phase::Validate(cs) => self.absorb_validation(cs, outcomes),
            other => self.phase = other,
        }
    }

    fn deadline(&self) -> std::time::Instant {
        self.clock.deadline()
    }

    fn finish(self: Box<Self>) -> Plan {
        let chosen = self.chosen.map(|c| self.found[c].clone());
        // Anytime: a budget that stopped the search is reported as such,
        // with the best plan found by then.
        let status = match (&chosen, self.budget_hit) {
            (_, true) => Status::Budget,
            (Some(_), false) if !self.chosen_fails => Status::Solved,
            _ => Status::Infeasible,
        };
        let noisy = self.noisy();
        Plan {
            status,
            actions: chosen.map(|f| f.actions).unwrap_or_default(),
            nodes_expanded: self.expanded(),
            planning_time: self.done_at.unwrap_or_else(|| self.clock.elapsed()),
            rejected: self.rejected,
            probability: if noisy { self.probability } else { None },
            iterations: Some(self.iterations),
            rollouts: Some(self.rollouts),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn puct_adds_the_prior_term_to_the_mean_and_counts_pending_visits_as_losses() {
        let p = PhimParams::default();
        let child = EdgeStats {
            visits: 2.0,
            value: 1.5,
            pending: 0.0,
            prior: 0.5,
        };
        // q = 0.75, u = 1 · 0.5 · √4 / 3.
        assert!(close(puct(&child, 4.0, 0.0, &p), 0.75 + 1.0 / 3.0));
        let pending = EdgeStats {
            pending: 1.0,
            ..child
        };
        // q = (1.5 − 1) / 3, u = 0.5 · 2 / 4.
        assert!(close(puct(&pending, 4.0, 0.0, &p), 0.5 / 3.0 + 0.25));
        let fresh = EdgeStats {
            prior: 0.2,
            ..EdgeStats::default()
        };
        assert!(close(puct(&fresh, 9.0, 0.4, &p), 0.4 + 0.2 * 3.0));
    }

    #[test]
    fn rewards_follow_the_documented_formula() {
        let p = PhimParams::default();
        let goal = |clear, seconds| reward(&EndState::Goal { clear, seconds }, &p);
        assert!(close(goal(true, 20.0), 1.0 - 0.005 * 20.0));
        assert!(close(goal(false, 20.0), 0.9 - 0.005 * 20.0));
        assert!(
            close(goal(true, 1e6), 0.05),
            "a goal stays above any failure"
        );
        assert_eq!(reward(&EndState::Failed, &p), 0.0);
        let short = reward(
            &EndState::Short {
                removed: 2,
                root: 5,
            },
            &p,
        );
        assert!(close(short, 0.3 * 0.4));
        assert!(short < goal(false, 100.0));
    }

    fn scene() -> Scene {
        crate::scene::toy_scene([0.5, 0.3], &[[0.25, 0.3]])
    }

    /// A root with two children of known statistics.
    fn toy(s: &Scene) -> PhimSearch<'_> {
        let mut search = PhimSearch::new(s, PlanSettings::default(), false);
        let mut child = |value: f64, visits: f64, prior: f64| {
            let mut n = search.nodes[0].clone();
            n.parent = Some(0);
            n.depth = 1;
            n.goal = false;
            n.expanded = false;
            n.stats = EdgeStats {
                visits,
                value,
                pending: 0.0,
                prior,
            };
            search.nodes.push(n);
            let id = search.nodes.len() - 1;
            search.nodes[0].children.push(id);
        };
        child(0.9, 3.0, 0.5); // q 0.3
        child(1.2, 3.0, 0.5); // q 0.4
        search.nodes[0].expanded = true;
        search.nodes[0].stats.visits = 6.0;
        search
    }

    #[test]
    fn selection_takes_the_best_puct_child_and_virtual_loss_sends_the_next_elsewhere() {
        let s = scene();
        let mut search = toy(&s);
        let mut closed = HashSet::new();
        let first = search.descend(&mut closed);
        assert_eq!(first, Some(2), "the child with the higher mean");
        // Pending on child 2: q = (1.2 − 1) / 4 = 0.05 against 0.3, so the
        // other child goes next even without closing the first.
        search.add_pending(2, 1.0);
        assert_eq!(search.nodes[0].stats.pending, 1.0);
        let second = search.descend(&mut HashSet::new());
        assert_eq!(second, Some(1));
        // Backing up lifts the virtual loss along the whole path.
        search.backup(2, 2, 1.0);
        assert_eq!(search.nodes[2].stats.pending, 0.0);
        assert_eq!(search.nodes[0].stats.pending, 0.0);
        assert_eq!(search.nodes[2].stats.visits, 4.0);
        assert_eq!(search.nodes[0].stats.visits, 7.0);
        assert!(close(search.nodes[2].stats.value, 2.2));
        // A closed subtree is skipped, and with all closed there is no leaf.
        let mut closed = HashSet::from([1, 2]);
        assert_eq!(search.descend(&mut closed), None);
    }

    /// A plan of `pushes` pushes whose every particle ends with the
    /// obstacle `off` beyond the rule's edge of Π(X).
    fn replayed(search: &mut PhimSearch, pushes: usize, off: f64) -> Vec<Check> {
        use rand::SeedableRng;
        let s = search.scene;
        let push = Action {
            primitive: crate::planner::Primitive::Sweep,
            radius: None,
            objects: vec![0],
            direction: None,
            waypoints: vec![
                DVec2::new(-0.05, 0.3),
                DVec2::new(0.3, 0.3 + 0.01 * pushes as f64),
            ],
            heading: DVec2::X,
        };
        let mut end = s.config();
        end.obstacles[0].y = 0.3 + s.corridor_half_width() + off;
        search.found.push(Found {
            actions: vec![push; pushes],
            states: vec![end.clone(); pushes],
            clear: false,
            cost: pushes as f64,
        });
        let plan = search.found.len() - 1;
        (0..search.settings.particles)
            .map(|j| Check {
                plan,
                state: end.clone(),
                step: pushes,
                failed: false,
                exact: j == 0,
                variant: false,
                rng: rand_chacha::ChaCha8Rng::seed_from_u64(j as u64),
                states: vec![end.clone(); pushes],
            })
            .collect()
    }

    #[test]
    fn validation_counts_the_particles_clear_by_the_clearance() {
        let s = scene();
        let choose = |clearance: f64| {
            let settings = PlanSettings {
                clearance,
                ..PlanSettings::default()
            };
            let mut search = PhimSearch::new(&s, settings, false);
            // One push that leaves the obstacle 2 mm past the rule's edge,
            // and two that leave it 2 cm past.
            let mut checks = replayed(&mut search, 1, 0.002);
            checks.extend(replayed(&mut search, 2, 0.02));
            search.choose(checks);
            let chosen = search.chosen.map(|p| search.found[p].actions.len());
            (chosen, search.probability)
        };
        assert_eq!(
            choose(0.01),
            (Some(2), Some(1.0)),
            "only the wider one is clear by 1 cm"
        );
        assert_eq!(
            choose(0.0),
            (Some(1), Some(1.0)),
            "by the rule both are, and one push is fewer"
        );
    }

    #[test]
    fn fewer_pushes_win_within_two_particles_and_as_many_within_one() {
        let s = scene();
        // Plans by pushes, particles at the goal (of 16) and arm path; the
        // chosen plan's pushes and share.
        let choose = |plans: &[(usize, usize, f64)]| {
            let mut search = PhimSearch::new(&s, PlanSettings::default(), false);
            let mut checks = Vec::new();
            for &(pushes, at_goal, cost) in plans {
                let mut c = replayed(&mut search, pushes, 0.02);
                // The nominal world (the first check) stays at the goal.
                for c in c.iter_mut().skip(at_goal) {
                    c.state.obstacles[0].y = 0.3;
                }
                search.found.last_mut().unwrap().cost = cost;
                checks.extend(c);
            }
            search.choose(checks);
            let p = search.chosen.unwrap();
            (search.found[p].actions.len(), search.probability.unwrap())
        };
        assert_eq!(choose(&[(2, 16, 2.0), (1, 14, 1.0)]), (1, 14.0 / 16.0));
        assert_eq!(choose(&[(2, 16, 2.0), (1, 13, 1.0)]), (2, 1.0));
        // Of as many pushes, the shorter arm path within one particle of
        // the likeliest of them, and not within two.
        assert_eq!(choose(&[(1, 16, 2.0), (1, 15, 1.0)]), (1, 15.0 / 16.0));
        assert_eq!(choose(&[(1, 16, 2.0), (1, 14, 1.0)]), (1, 1.0));
        assert_eq!(
            choose(&[(2, 16, 3.0), (1, 16, 2.0), (1, 14, 1.0)]),
            (1, 1.0)
        );
        // Never more than two particles short of the likeliest of all.
        assert_eq!(
            choose(&[(2, 16, 3.0), (1, 14, 2.0), (1, 13, 1.0)]),
            (1, 14.0 / 16.0)
        );
    }

    #[test]
    fn validation_takes_a_plans_wall_touches_by_their_chance() {
        let s = scene();
        let mut search = PhimSearch::new(&s, PlanSettings::default(), false);
        // Two one-push plans that every particle brings to the goal: one
        // mid-shelf, one whose sweep ends 1 mm off the N wall, which 5 mm of
        // actuation noise (PHIM's floor) puts into it on 42% of draws.
        // The flush one comes first, so a tie would go to it.
        let mut checks = replayed(&mut search, 1, 0.02);
        let y = s.shelf.width - s.arm.radius - 0.001;
        search.found[0].actions[0].waypoints[1].y = y;
        checks.extend(replayed(&mut search, 1, 0.02));
        search.choose(checks);
        assert_eq!(search.chosen, Some(1));
        assert_eq!(search.probability, Some(1.0));
        let flush_share = search.wall_survival(0);
        assert!((flush_share - 0.579).abs() < 0.01, "{flush_share}");
        // The flush plan alone is returned with that share.
        let mut search = PhimSearch::new(&s, PlanSettings::default(), false);
        let checks = replayed(&mut search, 1, 0.02);
        search.found[0].actions[0].waypoints[1].y = y;
        search.choose(checks);
        assert_eq!(search.chosen, Some(0));
        assert!((search.probability.unwrap() - flush_share).abs() < 1e-12);
    }

    #[test]
    fn with_no_plan_working_nominally_the_likeliest_found_is_returned_as_infeasible() {
        let s = scene();
        let mut search = PhimSearch::new(&s, PlanSettings::default(), false);
        let blocked = |c: &mut Check| c.state.obstacles[0].y = 0.3;
        // A plan a rollout found in its particle (no recorded states): it
        // fails in the nominal world and on half the particles.
        let mut checks = replayed(&mut search, 1, 0.02);
        search.found[0].states.clear();
        checks.iter_mut().step_by(2).for_each(blocked);
        // A shortened variant that fails nominally: never returned, however
        // likely.
        let mut variant = replayed(&mut search, 2, 0.02);
        variant[0].state.obstacles[0].y = 0.3;
        variant.iter_mut().for_each(|c| c.variant = true);
        checks.extend(variant);
        search.choose(checks);
        assert_eq!(search.chosen, Some(0));
        assert_eq!(search.probability, Some(0.5));
        assert_eq!(Box::new(search).finish().status, Status::Infeasible);
    }

    #[test]
    fn validation_particles_carry_the_model_error_and_the_nominal_world_does_not() {
        let s = scene();
        let replay = |model_error: f64| {
            let mut settings = PlanSettings::default();
            settings.phim.model_error = model_error;
            let mut search = PhimSearch::new(&s, settings, false);
            let start = s.config();
            let mut checks = replayed(&mut search, 1, 0.02);
            let path = vec![
                DVec2::new(-0.05, 0.3),
                DVec2::new(0.2, 0.3),
                DVec2::new(-0.05, 0.3),
            ];
            search.found[0].actions[0].waypoints = path.clone();
            for c in &mut checks {
                (c.state, c.step) = (start.clone(), 0);
                c.states.clear();
            }
            // The model pushes the obstacle 10 cm north on every particle.
            let mut end = start.clone();
            end.obstacles[0].y += 0.1;
            let job = crate::sim::Job {
                scene: &s,
                start: &start,
                path: &path,
                heading: DVec2::X,
            };
            let outs = checks
                .iter()
                .map(|_| Some(Outcome::from_states(&job, end.clone(), 1)))
                .collect();
            search.absorb_validation(checks, outs);
            let Phase::Validate(checks) = std::mem::replace(&mut search.phase, Phase::Done) else {
                panic!("still validating");
            };
            let off: Vec<f64> = checks
                .iter()
                .map(|c| c.state.obstacles[0].distance(end.obstacles[0]))
                .collect();
            off
        };
        let off = replay(0.005);
        assert_eq!(off[0], 0.0, "the nominal world keeps the model's end");
        assert!(
            off[1..].iter().all(|&d| d > 0.0 && d < 0.04),
            "every particle is off by a few σ: {off:?}"
        );
        assert!(replay(0.0).iter().all(|&d| d == 0.0), "0 turns it off");
    }

    #[test]
    fn a_leaf_with_nothing_to_simulate_is_expanded_and_the_search_ends() {
        let s = scene();
        // The tree alone: the warm start would run its own batches first.
        let mut settings = PlanSettings::default();
        settings.phim.seed_with_phis = false;
        let mut search = PhimSearch::new(&s, settings, false);
        // An iteration whose only leaf had no candidate push: no work to run.
        search.phase = Phase::Expand(vec![(
            Expanding {
                leaf: 0,
                actions: Vec::new(),
            },
            Vec::new(),
        )]);
        assert_eq!(search.expand(), 0, "nothing is left to try");
        assert!(search.nodes[0].expanded);
        let plan = Box::new(search).finish();
        assert_eq!(plan.status, Status::Infeasible);
        assert!(plan.actions.is_empty());
    }

    #[test]
    fn priors_favour_the_more_persistent_clustering_and_sum_to_one() {
        let s = scene();
        let mut an = Analysis::new(&s, &s.config(), &crate::analysis::TopologyParams::default());
        an.deaths = vec![0.05, 0.2];
        let at = |r: f64| Action {
            primitive: crate::planner::Primitive::Sweep,
            radius: Some(r),
            objects: vec![0],
            direction: None,
            waypoints: Vec::new(),
            heading: DVec2::X,
        };
        // Gaps: r = 0.1 → 0.2 − 0.1; r = 0.06 → 0.2 − 0.06.
        let p = priors(&an, &[at(0.1), at(0.06)]);
        assert!(close(p[0], 0.1 / 0.24) && close(p[1], 0.14 / 0.24));
        // Past every death: the largest death; two primitives at one radius
        // share its weight.
        let p = priors(&an, &[at(0.5), at(0.06), at(0.06)]);
        assert!(close(p[0], 0.2 / 0.34) && close(p[1], 0.07 / 0.34));
        assert!(close(p.iter().sum::<f64>(), 1.0));
    }
}
