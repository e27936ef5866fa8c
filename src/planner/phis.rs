use glam::DVec2;

use super::greedy::home;
use super::{Action, Clock, Plan, PlanSettings, Planner, PrimitiveSet, Status, judge};
use crate::analysis::Analysis;
use crate::error::Result;
use crate::planner::candidate_actions;
use crate::reach::{is_goal, reach_path};
use crate::scene::{Config, Scene};
use crate::sim::{Job, Outcome, Simulator, polyline_length};

/// PHIS (Algorithm 5): breadth-first over every radius of R_{ν,h}, each layer
/// one simulator batch; the answer is the successful path with the least
/// execution time.
#[derive(Clone, Debug)]
pub struct Phis {
    set: PrimitiveSet,
}

impl Phis {
    /// PHIS over `set`.
    pub fn new(set: PrimitiveSet) -> Self {
        Phis { set }
    }
}

impl Planner for Phis {
    fn name(&self) -> &'static str {
        match self.set {
            PrimitiveSet::Paper => "phis",
            PrimitiveSet::Plus => "phis+",
        }
    }

    fn plan(&self, scene: &Scene, sim: &dyn Simulator, settings: &PlanSettings) -> Result<Plan> {
        let mut search = PhisSearch::new(scene, *settings, self.set);
        while search.expand() > 0 {
            let outcomes = sim.run_within(&search.jobs(), search.clock.deadline())?;
            search.absorb(outcomes);
        }
        Ok(search.finish())
    }
}

#[derive(Clone, Debug)]
struct Node {
    config: Config,
    /// Arm path length so far (m).
    cost: f64,
    /// Where the arm is.
    at: DVec2,
    parent: Option<usize>,
    action: Option<Action>,
    depth: usize,
    /// [`progress`] of `config`, kept so each child compares against it
    /// without recomputing its parent's region and reach.
    progress: (usize, usize),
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
    nodes: Vec<Node>,
    layer: Vec<usize>,
    pending: Vec<(usize, Action)>,
    best: Option<(f64, usize)>,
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

/// How far a configuration is from the goal: obstacles in Π(X), then
/// obstacles on the straight reach.
fn progress(scene: &Scene, c: &Config) -> (usize, usize) {
    let in_region = crate::region::path_region(scene, c).obstacles.len();
    (in_region, crate::reach::reach_blockers(scene, c).len())
}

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
        let config = scene.config();
        let root = Node {
            progress: progress(scene, &config),
            config,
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
            nodes: vec![root],
            layer: vec![0],
            pending: Vec::new(),
            best: None,
            expanded: 0,
            budget_hit: false,
            rejected: super::Rejections::new(),
            done_at: None,
            reached: std::collections::HashMap::from([(state_key(&scene.config()), 0.0)]),
        }
    }

    fn beaten(&self, cost: f64) -> bool {
        self.best.is_some_and(|(b, _)| cost >= b)
    }

    /// Goal-tests the current layer and expands what is left of it; returns
    /// the number of children to simulate, 0 when the search is over.
    pub fn expand(&mut self) -> usize {
        if self.clock.expired() {
            self.budget_hit |= !self.layer.is_empty();
            self.layer.clear();
        }
        let budget = self.settings.budget;
        for n in std::mem::take(&mut self.layer) {
            let node = &self.nodes[n];
            if self.beaten(node.cost) {
                continue;
            }
            if is_goal(self.scene, &node.config) {
                let reach = reach_path(self.scene, &node.config);
                let total = node.cost + node.at.distance(reach[0]) + polyline_length(&reach);
                if !self.beaten(total) {
                    self.best = Some((total, n));
                }
                continue;
            }
            // The clock is checked per node too, so a wide layer cannot overrun it.
            let out_of_time = self.clock.expired();
            if out_of_time || node.depth >= budget.max_depth || self.expanded >= budget.max_nodes {
                self.budget_hit = true;
                continue;
            }
            self.expanded += 1;
            let an = Analysis::new(self.scene, &node.config, &self.settings.topology);
            let (cost, at) = (node.cost, node.at);
            for a in candidate_actions(self.scene, &node.config, &an, self.set) {
                if !self.beaten(cost + a.path_length(at)) {
                    self.pending.push((n, a));
                }
            }
        }
        if self.pending.is_empty() && self.done_at.is_none() {
            self.done_at = Some(self.clock.elapsed());
        }
        self.pending.len()
    }

    /// The simulator jobs of the children [`PhisSearch::expand`] found; they
    /// borrow their parents' configurations.
    pub fn jobs(&self) -> Vec<Job<'_>> {
        self.pending
            .iter()
            .map(|(n, a)| a.job(self.scene, &self.nodes[*n].config))
            .collect()
    }

    /// Takes the outcomes of the last [`PhisSearch::jobs`], in job order;
    /// `None` (or a missing outcome) is a job the time limit cut off.
    pub fn absorb(&mut self, outcomes: Vec<Option<Outcome>>) {
        let pending = std::mem::take(&mut self.pending);
        if outcomes.len() < pending.len() || outcomes.iter().any(Option::is_none) {
            self.budget_hit = true;
        }
        for ((n, a), out) in pending.into_iter().zip(outcomes) {
            let Some(out) = out else { continue };
            if let Some(config) =
                super::note(&mut self.rejected, judge(self.scene, &self.settings, &out))
            {
                let parent = &self.nodes[n];
                // The plus set's many sweeps move clusters about without
                // clearing them; a child that leaves no fewer blockers than
                // its parent is not searched below (the paper set keeps the
                // paper's full tree).
                let reached = progress(self.scene, &config);
                if self.set == PrimitiveSet::Plus && reached >= parent.progress {
                    *self.rejected.entry("no fewer blockers").or_default() += 1;
                    continue;
                }
                let cost = parent.cost + a.path_length(parent.at);
                match self.reached.entry(state_key(&config)) {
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
                    config,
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
    }

    /// The plan: the cheapest successful path found, else why there is none.
    pub fn finish(self) -> Plan {
        let status = match (self.best, self.budget_hit) {
            (Some(_), _) => Status::Solved,
            (None, true) => Status::Budget,
            (None, false) => Status::Infeasible,
        };
        let mut actions = Vec::new();
        let mut cur = self.best.map(|(_, n)| n);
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
        }
    }
}
