//! A PHIM search's life: its start, the phis+ warm start, the phases
//! it steps through, the goals it keeps and its plan.

use super::*;

impl<'a> PhimSearch<'a> {
    /// A search from the scene's initial configuration; `gpu` sizes the
    /// default batch.
    pub fn new(scene: &'a Scene, settings: PlanSettings, gpu: bool) -> Self {
        let params = settings.phim;
        let floor = params.noise_floor.max(0.0);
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
}

impl PhimSearch<'_> {
    /// The warm start's next batch while it runs (`Some(n)`, n > 0); once
    /// it ends, keeps its plan for the validation and gives `None`.
    pub(super) fn expand_warm(&mut self) -> Option<usize> {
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

    pub(super) fn noisy(&self) -> bool {
        !self.model.noise.is_exact()
    }

    /// [`PhimParams::model_error`] on a particle's push from `before` to
    /// `after`; none when the search plans the nominal exactly.
    pub(super) fn model_error(
        &self,
        before: &Config,
        after: &mut Config,
        rng: &mut rand_chacha::ChaCha8Rng,
    ) {
        if self.noisy() {
            let sigma = self.settings.phim.model_error.max(0.0);
            crate::uncertainty::model_error(self.scene, before, after, sigma, rng);
        }
    }

    /// The pushes from the root to `n`, with the state after each.
    pub(super) fn path_to(&self, mut n: usize) -> (Vec<Action>, Vec<Config>) {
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
    pub(super) fn end_state(&self, state: &Config, cost: f64, at: DVec2) -> EndState {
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
    pub(super) fn record_goal(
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
    pub(super) fn keep(&mut self, found: Found) {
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
    pub(super) fn should_stop(&mut self) -> bool {
        let budget = self.settings.budget;
        let out = self.clock.expired()
            || self.expanded() >= budget.max_nodes
            || self.iterations >= self.params.iterations;
        if out {
            self.budget_hit = true;
        }
        out || (self.best.is_some() && self.since_better >= self.params.patience)
    }

    pub(super) fn expanded(&self) -> usize {
        self.nodes.iter().filter(|n| n.expanded).count()
    }

    /// Prepares the current phase's work; 0 when it moved on without any.
    pub(super) fn prepare(&mut self) -> usize {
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
            .map(|w| {
                let (start, physics) = &self.starts[w.start];
                Job {
                    scene: self.scene,
                    start,
                    path: &w.path,
                    heading: w.heading,
                    physics: *physics,
                    grasp: w.grasp,
                }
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

    fn charge(&mut self, spent: std::time::Duration) {
        self.clock.charge(spent);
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
            probability_3d: None,
        }
    }
}
