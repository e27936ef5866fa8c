//! PHIM's tree: selection by PUCT with virtual loss, expansion of the
//! selected leaves with their priors, and backup.

use super::*;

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

impl PhimSearch<'_> {
    /// The next leaf by PUCT, skipping `closed` subtrees (pending leaves,
    /// goals, nodes at the depth limit, and subtrees with nothing open).
    pub(super) fn descend(&mut self, closed: &mut HashSet<usize>) -> Option<usize> {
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

    pub(super) fn add_pending(&mut self, mut n: usize, d: f64) {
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
    pub(super) fn backup(&mut self, from: usize, leaf: usize, r: f64) {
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

    /// Queues `start`, in a world of `physics`, as the start of the jobs
    /// [`PhimSearch::queue`] adds next.
    pub(super) fn share_start(&mut self, start: Config, physics: PhysicsDraw) {
        self.starts.push((start, physics));
    }

    /// Queues a job from the last shared start.
    pub(super) fn queue(&mut self, path: Vec<DVec2>, a: &Action) {
        self.queue_path(path, a.heading, a.grasp);
    }

    /// [`PhimSearch::queue`] of `path` with the arm's `heading` and grasp.
    pub(super) fn queue_path(
        &mut self,
        path: Vec<DVec2>,
        heading: DVec2,
        grasp: Option<crate::sim::Grasp>,
    ) {
        self.work.push(Work {
            start: self.starts.len() - 1,
            path,
            heading,
            grasp,
        });
    }

    /// Starts an iteration: selects the leaves and queues every candidate
    /// push of each.
    pub(super) fn start_iteration(&mut self) {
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
            self.share_start(state, PhysicsDraw::NOMINAL);
            for a in &actions {
                self.queue(a.waypoints.clone(), a);
            }
            expanding.push((Expanding { leaf, actions }, pr));
        }
        self.phase = Phase::Expand(expanding);
    }

    /// The leaves' children from their outcomes, and a rollout from the
    /// best child of each.
    pub(super) fn absorb_expansion(&mut self, expanding: Expansions, outs: Vec<Option<Outcome>>) {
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
                let child_cost = cost + a.cost(at, &self.scene.arm);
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
            let (state, physics) = if noisy {
                let parent = &self.nodes[leaf].state;
                self.model.noise.sample_world(self.scene, parent, &mut rng)
            } else {
                (n.state.clone(), PhysicsDraw::NOMINAL)
            };
            rollouts.push(Rollout {
                node: child,
                leaf,
                state,
                physics,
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
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::{close, scene, toy};
    use super::*;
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
            grasp: None,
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
