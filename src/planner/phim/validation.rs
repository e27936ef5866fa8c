//! PHIM's validation: the best plans found, and their variants with one
//! push left out, replayed on every particle, and the one chosen.

use super::*;

impl PhimSearch<'_> {
    /// Ends the search: under uncertainty, replays the best plans found on
    /// every particle; otherwise takes the best by its key.
    pub(super) fn start_validation(&mut self) {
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
        let k = self.settings.robust.particles.max(1);
        let root = self.scene.config();
        let mut checks = Vec::new();
        for &(plan, draws) in &plans {
            for j in 0..k {
                let mut rng = self
                    .seeds
                    .rng(Stream::Particles, (1 << 40) + (draws * k + j) as u64);
                // Particle 0 is the nominal world itself, pushed exactly.
                let (state, physics) = if j == 0 {
                    (root.clone(), PhysicsDraw::NOMINAL)
                } else {
                    self.model.noise.sample_world(self.scene, &root, &mut rng)
                };
                checks.push(Check {
                    plan,
                    state,
                    physics,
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

    pub(super) fn validation_step(&mut self, checks: &mut [Check]) -> bool {
        for c in checks.iter_mut().filter(|c| !c.failed) {
            let plan = &self.found[c.plan].actions;
            if let Some(a) = plan.get(c.step) {
                let path = if c.exact {
                    a.waypoints.clone()
                } else {
                    self.model.noise.sample_path(&a.waypoints, &mut c.rng)
                };
                let (heading, grasp) = (a.heading, a.grasp);
                self.share_start(c.state.clone(), c.physics);
                self.queue_path(path, heading, grasp);
            }
        }
        !self.work.is_empty()
    }

    pub(super) fn absorb_validation(&mut self, mut checks: Vec<Check>, outs: Vec<Option<Outcome>>) {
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
    pub(super) fn shortened(&mut self, p: usize) -> Vec<usize> {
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
    pub(super) fn tally(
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
    pub(super) fn choose(&mut self, checks: Vec<Check>) {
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
        let particle = 1.0 / self.settings.robust.particles.max(1) as f64;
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
    pub(super) fn wall_survival(&self, p: usize) -> f64 {
        self.found[p]
            .actions
            .iter()
            .map(|a| self.model.keeps_off_walls(self.scene, a))
            .product()
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::{replayed, scene};
    use super::*;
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
                physics: crate::sim::PhysicsDraw::NOMINAL,
                grasp: None,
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
}
