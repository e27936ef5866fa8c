//! PHIM's rollouts: greedy `phia+` pushes from each expanded child, in
//! its own particle under uncertainty.

use super::*;

impl PhimSearch<'_> {
    /// Queues the next step of every rollout still going; false when none is.
    pub(super) fn rollout_step(&mut self, rollouts: &mut [Rollout]) -> bool {
        let max_depth = self.settings.budget.max_depth;
        for r in rollouts.iter_mut().filter(|r| !r.done) {
            if let Some(a) = r.replay.take() {
                let path = self.model.noise.sample_path(&a.waypoints, &mut r.rng);
                self.share_start(r.state.clone(), r.physics);
                self.queue(path, &a);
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
            if self.settings.picks {
                let noise = self.model.margins_for;
                r.trying
                    .extend(pick_actions(self.scene, &r.state, &an, &noise));
            }
            self.share_start(r.state.clone(), r.physics);
            for a in &r.trying {
                let path = self.model.noise.sample_path(&a.waypoints, &mut r.rng);
                self.queue(path, a);
            }
            if r.trying.is_empty() {
                r.done = true;
            }
        }
        !self.work.is_empty()
    }

    pub(super) fn absorb_rollouts(
        &mut self,
        mut rollouts: Vec<Rollout>,
        outs: Vec<Option<Outcome>>,
    ) {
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
                    r.cost += a.cost(r.at, &self.scene.arm);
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
    pub(super) fn finish_rollouts(&mut self, rollouts: Vec<Rollout>) {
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
}
