//! A PHIS search's life: its root, its layers in rounds, the nodes it
//! settles, and its plan.

use super::*;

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

    pub(super) fn with_model(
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
            rejected: crate::planner::Rejections::new(),
            done_at: None,
            reached: std::collections::HashMap::from([(state_key(&scene.config()), 0.0)]),
            floor,
            shortcut: None,
            shorten: true,
            rollouts: 0,
            past: Vec::new(),
        }
    }
}

impl PhisSearch<'_> {
    /// Moves the next round of screened candidates to `pending`, the
    /// cheapest first, leaving out those a goal already found beats;
    /// returns the number of jobs.
    pub(super) fn next_round(&mut self) -> usize {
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

    /// Makes the finished candidates of a layer its nodes, in the order
    /// they were made, whichever round simulated them. A state reached
    /// again at no less cost has nothing new below it, but a goal is kept:
    /// nothing is searched below it, and its particles, not its mean, say
    /// what it is worth (and [`PhisSearch::bound`] counted on it).
    pub(super) fn settle(&mut self) {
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
                    .entry(crate::planner::Rejection::TooLikelyToFail)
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
                    .entry(crate::planner::Rejection::NoFewerBlockers)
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
            let an = if self.robust {
                let topology = &self.settings.topology;
                node.belief.analysis(self.scene, topology, &self.model).0
            } else {
                Analysis::new(self.scene, &node.belief.nominal, &self.settings.topology)
            };
            let (cost, at) = (node.cost, node.at);
            // Each node draws its pushes' actuation noise from its own seed,
            // so the draws do not depend on how layers are batched.
            let mut rng = self.seeds.rng(Stream::Particles, 1 + node.id);
            let nominal = &node.belief.nominal;
            for a in self
                .model
                .candidates_at(node.depth, self.scene, nominal, &an, self.set)
            {
                let (child, end) = (cost + a.cost(at, &self.scene.arm), a.end(at));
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
                    crate::planner::note(&mut self.rejected, first);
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

    fn charge(&mut self, spent: std::time::Duration) {
        self.clock.charge(spent);
    }

    fn pass_over(&mut self, plans: &[Vec<Action>]) -> bool {
        self.past = plans.to_vec();
        true
    }

    fn finish(self: Box<Self>) -> Plan {
        let solved = self.solved();
        let status = match (solved, self.budget_hit) {
            (Some(_), _) => Status::Solved,
            (None, true) => Status::Budget,
            (None, false) => Status::Infeasible,
        };
        let answer = solved.or(self.likely);
        let shorter = (self.shortcut.as_ref().and_then(Shortcut::result))
            .filter(|(actions, _)| !self.past.contains(actions));
        let mut plan = Plan {
            status,
            actions: self.answer_actions(answer),
            nodes_expanded: self.expanded,
            planning_time: self.done_at.unwrap_or_else(|| self.clock.elapsed()),
            rejected: self.rejected,
            probability: self.robust.then(|| answer.map_or(0.0, |f| f.rating.share)),
            iterations: None,
            rollouts: None,
            probability_3d: None,
        };
        shortcut::adopt(&mut plan, shorter);
        plan
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::noisy;
    use super::*;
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
