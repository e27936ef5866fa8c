use glam::DVec2;

use super::belief::{Belief, Model, particle_seeds};
use super::greedy::home;
use super::{
    Action, Clock, Plan, PlanSettings, Planner, Primitive, PrimitiveSet, Search, Status,
    Transition, judge,
};
use crate::analysis::Analysis;
use crate::error::Result;
use crate::push::Direction;
use crate::reach::reach_path;
use crate::scene::{Config, Scene};
use crate::sim::{Job, Outcome, Simulator, polyline_length};
use crate::uncertainty::{NoiseSeeds, Stream};

/// PHIS (Algorithm 5): breadth-first over every radius of R_{ν,h}, each layer
/// one simulator batch; the answer is the successful path with the least
/// execution time.
///
/// Robust PHIS (`rphis`) searches the same tree over beliefs: every node
/// holds K particles ([`PlanSettings::particles`]) drawn from
/// [`PlanSettings::uncertainty`], each candidate push is simulated on every
/// particle with its own actuation noise, and a node is a goal when the
/// share of particles with an empty Π(X) and a clear reach reaches
/// [`PlanSettings::confidence`]. Beside the particles it pushes the scene's
/// own poses without noise, in the same batch, and a goal must work there
/// too. It returns the cheapest such plan, and otherwise the most likely
/// one (those that work without noise first, each push discounting its
/// share by 5%), with its probability.
#[derive(Clone, Debug)]
pub struct Phis {
    set: PrimitiveSet,
    robust: bool,
}

impl Phis {
    /// PHIS over `set`.
    pub fn new(set: PrimitiveSet) -> Self {
        Phis { set, robust: false }
    }

    /// Robust PHIS over the improved primitive set.
    pub fn robust() -> Self {
        Phis {
            set: PrimitiveSet::Plus,
            robust: true,
        }
    }
}

impl Planner for Phis {
    fn name(&self) -> &'static str {
        match (self.robust, self.set) {
            (true, _) => "rphis",
            (false, PrimitiveSet::Paper) => "phis",
            (false, PrimitiveSet::Plus) => "phis+",
        }
    }

    fn plan(&self, scene: &Scene, sim: &dyn Simulator, settings: &PlanSettings) -> Result<Plan> {
        let mut search = if self.robust {
            PhisSearch::robust(scene, *settings)
        } else {
            PhisSearch::new(scene, *settings, self.set)
        };
        while search.expand() > 0 {
            let outcomes = sim.run_within(&search.jobs(), search.clock.deadline())?;
            search.absorb(outcomes);
        }
        Ok(Box::new(search).finish())
    }
}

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

/// A goal node's share of particles at the goal and its total arm path.
#[derive(Clone, Copy, Debug)]
struct Found {
    share: f64,
    cost: f64,
    node: usize,
    depth: usize,
    /// The plan works in the exact world ([`Belief::exact_at_goal`]).
    exact: bool,
}

/// One PHIS search as a state machine, so a bench can put the layers of many
/// scenes into one simulator batch: call [`PhisSearch::expand`], run its
/// [`PhisSearch::jobs`], hand the outcomes to [`PhisSearch::absorb`], until
/// `expand` finds no more work.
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
    /// particles next round.
    screened: Vec<Pending>,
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
}

/// The share of pushes on whose outcome the 2D model and the 3D world agree
/// (BENCHMARKS.md, "The 2D models against the 3D evaluator": 95% of the
/// suite's root pushes are flagged alike and leave the same obstacles in
/// Π(X)): among plans short of the confidence, a plan's particles count
/// for this much less with every push, so a long plan must be clearly
/// likelier than a short one in the model to be taken.
const PUSH_TRUST: f64 = 0.95;

/// [`PhisSearch::push_kind`]'s key.
type PushKind<'a> = (
    Option<usize>,
    Option<Primitive>,
    Option<&'a [usize]>,
    Option<Direction>,
);

/// A configuration on a grid of [`crate::sim::MOVE_TOL`].
fn state_key(c: &Config) -> Vec<[i64; 2]> {
    let q = |p: &DVec2| {
        let g = crate::sim::MOVE_TOL;
        [(p.x / g).round() as i64, (p.y / g).round() as i64]
    };
    std::iter::once(&c.target)
        .chain(&c.obstacles)
        .map(q)
        .collect()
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
        let root = Node {
            progress: belief.progress(scene, model.clearance),
            belief,
            cost: 0.0,
            at: home(scene),
            parent: None,
            action: None,
            depth: 0,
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
            best: None,
            fallback: None,
            likely: None,
            robust: name == "rphis",
            expanded: 0,
            budget_hit: false,
            rejected: super::Rejections::new(),
            done_at: None,
            reached: std::collections::HashMap::from([(state_key(&scene.config()), 0.0)]),
        }
    }

    fn beaten(&self, cost: f64) -> bool {
        self.best.is_some_and(|b| cost >= b.cost)
    }

    /// A belief can still give a better plan than the ones found: one that
    /// keeps enough of its particles alive, and no plan that fails in the
    /// exact world beats one that works there.
    fn promising(&self, belief: &Belief) -> bool {
        let alive_share = belief.alive_share();
        match (self.best, self.likely) {
            (Some(_), _) => alive_share >= self.model.confidence && belief.exact_alive(),
            (None, Some(l)) => (belief.exact_alive(), alive_share) > (l.exact, l.share),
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
        let exact = node.belief.exact_at_goal(self.scene);
        let clearance = self.model.clearance;
        let rule = node.belief.goal_share(self.scene, 0.0);
        if rule <= 0.0 {
            return false;
        }
        let share = if clearance > 0.0 {
            node.belief.goal_share(self.scene, clearance)
        } else {
            rule
        };
        let reach = reach_path(self.scene, &node.belief.nominal);
        let cost = node.cost + node.at.distance(reach[0]) + polyline_length(&reach);
        let found = |share| Found {
            share,
            cost,
            node: n,
            depth: node.depth,
            exact,
        };
        let confidence = self.model.confidence;
        // Within a micrometre: the margin copies are built to it exactly.
        let wall = self.wall_clearance(n);
        if exact && share >= confidence && wall >= self.model.wall - 1e-6 {
            if !self.beaten(cost) {
                self.best = Some(found(share));
            }
            return true;
        }
        if exact && rule >= confidence {
            // The fallback that comes least close to a wall, then the
            // cheapest: without a wall margin, the cheapest.
            let better = self.fallback.is_none_or(|f| {
                let f_wall = self.wall_clearance(f.node);
                wall > f_wall + 1e-6 || (wall > f_wall - 1e-6 && cost < f.cost)
            });
            if better {
                self.fallback = Some(found(rule));
            }
            return true;
        }
        let trust = |share: f64, depth: usize| share * PUSH_TRUST.powi(depth as i32);
        let better = self.likely.is_none_or(|l| {
            (exact, trust(rule, node.depth), -cost) > (l.exact, trust(l.share, l.depth), -l.cost)
        });
        if better {
            self.likely = Some(found(rule));
        }
        false
    }

    /// [`Model::wall_clearance`] of the pushes on the way to node `n`.
    fn wall_clearance(&self, n: usize) -> f64 {
        let path = std::iter::successors(Some(n), |&k| self.nodes[k].parent)
            .filter_map(|k| self.nodes[k].action.as_ref());
        self.model.wall_clearance(self.scene, path)
    }

    /// A node below which no plan is wanted: past the fallback's depth, a
    /// plan with the clearance would cost more than one extra push.
    fn too_deep(&self, depth: usize) -> bool {
        self.best.is_none() && self.fallback.is_some_and(|f| depth > f.depth)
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

impl Search for PhisSearch<'_> {
    /// Goal-tests the current layer and expands what is left of it; returns
    /// the number of children to simulate, 0 when the search is over.
    fn expand(&mut self) -> usize {
        if self.clock.expired() {
            self.budget_hit |= !self.layer.is_empty() || !self.screened.is_empty();
            self.layer.clear();
            self.screened.clear();
        }
        if !self.screened.is_empty() {
            self.pending = std::mem::take(&mut self.screened);
            return self.pending.iter().map(|p| p.wanted().len()).sum();
        }
        let budget = self.settings.budget;
        let layer = std::mem::take(&mut self.layer);
        let open: Vec<usize> = layer
            .into_iter()
            .filter(|&n| !(self.beaten(self.nodes[n].cost) || self.goal_test(n)))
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
            let mut rng = self.seeds.rng(Stream::Particles, 1 + n as u64);
            let nominal = &node.belief.nominal;
            for a in self
                .model
                .candidates_at(node.depth, self.scene, nominal, &an, self.set)
            {
                if !self.beaten(cost + a.path_length(at)) {
                    let paths = node.belief.paths(&a, &self.model.noise, &mut rng);
                    self.pending.push(Pending {
                        node: n,
                        action: a,
                        paths,
                        done: Vec::new(),
                    });
                }
            }
        }
        if self.pending.is_empty() && self.done_at.is_none() {
            self.done_at = Some(self.clock.elapsed());
        }
        self.pending.iter().map(|p| p.wanted().len()).sum()
    }

    /// The simulator jobs of the children [`PhisSearch::expand`] found; they
    /// borrow their parents' configurations.
    fn jobs(&self) -> Vec<Job<'_>> {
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
        let pending = std::mem::take(&mut self.pending);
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
            let (n, a) = (p.node, p.action);
            let parent = &self.nodes[n];
            let Some(belief) =
                parent
                    .belief
                    .after(self.scene, &self.settings, &p.done, &mut self.rejected)
            else {
                continue;
            };
            if !self.promising(&belief) {
                *self.rejected.entry("too likely to fail").or_default() += 1;
                continue;
            }
            // The plus set's many sweeps move clusters about without
            // clearing them; a child that leaves no fewer blockers than its
            // parent is not searched below (the paper set keeps the paper's
            // full tree).
            let reached = belief.progress(self.scene, self.model.clearance);
            if self.set == PrimitiveSet::Plus && reached >= parent.progress {
                *self.rejected.entry("no fewer blockers").or_default() += 1;
                continue;
            }
            let cost = parent.cost + a.path_length(parent.at);
            match self.reached.entry(state_key(&belief.nominal)) {
                std::collections::hash_map::Entry::Occupied(mut e) => {
                    if *e.get() <= cost {
                        continue;
                    }
                    e.insert(cost);
                }
                std::collections::hash_map::Entry::Vacant(e) => {
                    e.insert(cost);
                }
            }
            let node = Node {
                progress: reached,
                belief,
                cost,
                at: a.end(parent.at),
                parent: Some(n),
                depth: parent.depth + 1,
                action: Some(a),
            };
            self.layer.push(self.nodes.len());
            self.nodes.push(node);
        }
    }

    /// The plan: the cheapest successful path found, else why there is none.
    fn finish(self: Box<Self>) -> Plan {
        let solved = self.best.or(self.fallback);
        let status = match (solved, self.budget_hit) {
            (Some(_), _) => Status::Solved,
            (None, true) => Status::Budget,
            (None, false) => Status::Infeasible,
        };
        let answer = solved.or(self.likely);
        let mut actions = Vec::new();
        let mut cur = answer.map(|f| f.node);
        while let Some(n) = cur {
            if let Some(a) = &self.nodes[n].action {
                actions.push(a.clone());
            }
            cur = self.nodes[n].parent;
        }
        actions.reverse();
        Plan {
            status,
            actions,
            nodes_expanded: self.expanded,
            planning_time: self.done_at.unwrap_or_else(|| self.clock.elapsed()),
            rejected: self.rejected,
            probability: self.robust.then(|| answer.map_or(0.0, |f| f.share)),
            iterations: None,
            rollouts: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::TopologyParams;
    use crate::scene::toy_scene;
    use crate::uncertainty::Uncertainty;

    #[test]
    fn the_beam_takes_one_of_each_push_before_a_second_copy_of_any() {
        let s = toy_scene([0.5, 0.3], &[[0.2, 0.32], [0.3, 0.2]]);
        let settings = PlanSettings {
            uncertainty: Uncertainty::new(0.005, 0.005).unwrap(),
            particles: 2,
            ..PlanSettings::default()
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
}
