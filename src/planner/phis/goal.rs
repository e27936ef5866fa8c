//! PHIS's goal test and its answers: a goal, the fallback and the
//! likeliest plan, ranked by [`Rating`], and the shortcut of the answer.

use super::*;

impl PhisSearch<'_> {
    /// The cost of a candidate's child as a goal, if it is one the layer's
    /// tests will take ([`PhisSearch::settle`]) and find: it meets the
    /// confidence with the model's clearance and wall margin, and works in
    /// the exact world. The best plan will cost no more.
    pub(super) fn goal_cost(
        &self,
        p: &Pending,
        belief: &Belief,
        progress: [f64; 3],
    ) -> Option<f64> {
        let parent = &self.nodes[p.node];
        let taken = self.promising(belief)
            && (self.set != PrimitiveSet::Plus || progress < parent.progress);
        if !taken || !belief.exact_at_goal(self.scene) || self.passed_over(Some(&p.action), p.node)
        {
            return None;
        }
        let path = std::iter::once(&p.action).chain(self.actions_to(p.node));
        let wall = self.model.wall_clearance(self.scene, path);
        let share = belief.goal_share(self.scene, self.model.clearance);
        self.model
            .confident(share, wall)
            .then(|| with_reach(self.scene, p.cost, p.end, &belief.nominal))
    }

    /// A belief can still give a better plan than the ones found: one that
    /// keeps enough of its particles alive, and no plan that fails in the
    /// exact world beats one that works there.
    pub(super) fn promising(&self, belief: &Belief) -> bool {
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
    pub(super) fn goal_test(&mut self, n: usize) -> bool {
        let node = &self.nodes[n];
        let cost = with_reach(self.scene, node.cost, node.at, &node.belief.nominal);
        let wall = self.wall_clearance(n);
        let picks = self.actions_to(n).any(|a| a.primitive == Primitive::Pick);
        let rating = Rating::of(
            self.scene,
            &self.model,
            &node.belief,
            wall,
            cost,
            node.depth,
            picks,
        );
        if rating.share <= 0.0 || (rating.tier > Tier::Short && self.passed_over(None, n)) {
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

    /// The answer so far: the goal, or the fallback where it beats the goal
    /// ([`Rating::beats`]: a goal that picks and costs more).
    pub(super) fn solved(&self) -> Option<Found> {
        match (self.best, self.fallback) {
            (Some(b), Some(f)) if f.rating.beats(&b.rating, PUSH_TRUST) => Some(f),
            (b, f) => b.or(f),
        }
    }

    /// The pushes on the way to node `n`, the last first.
    pub(super) fn actions_to(&self, n: usize) -> impl Iterator<Item = &Action> {
        std::iter::successors(Some(n), |&k| self.nodes[k].parent)
            .filter_map(|k| self.nodes[k].action.as_ref())
    }

    /// The plan to node `n`, then `last`, is one the search passes over.
    fn passed_over(&self, last: Option<&Action>, n: usize) -> bool {
        self.past.iter().any(|plan| {
            // The way to `n` runs from the node up, the plan from the root.
            let mut up = last.into_iter().chain(self.actions_to(n));
            plan.iter().rev().all(|a| up.next() == Some(a)) && up.next().is_none()
        })
    }

    /// [`Model::wall_clearance`] of the pushes on the way to node `n`.
    pub(super) fn wall_clearance(&self, n: usize) -> f64 {
        self.model.wall_clearance(self.scene, self.actions_to(n))
    }

    /// The pushes to `answer`, in order.
    pub(super) fn answer_actions(&self, answer: Option<Found>) -> Vec<Action> {
        let mut actions: Vec<Action> = answer
            .map(|f| self.actions_to(f.node).cloned().collect())
            .unwrap_or_default();
        actions.reverse();
        actions
    }

    /// At the end of a robust search under noise, starts shortcutting its
    /// answer if that has two pushes or more; returns the first jobs, 0
    /// when there is nothing to shortcut (the search is over).
    pub(super) fn start_shortcut(&mut self) -> usize {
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

#[cfg(test)]
mod tests {
    use super::super::fixtures::noisy;
    use super::*;
    use crate::reach::is_goal_with;
    use crate::scene::toy_scene;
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
            node.belief.physics = vec![crate::sim::PhysicsDraw::NOMINAL; 16];
            node.belief.drawn = 16;
            node.belief.nominal = clear.clone();
            node.belief.exact = crate::planner::belief::Exact::Alive(clear.clone());
            search.nodes.push(node);
            assert!(!search.goal_test(search.nodes.len() - 1), "depth {depth}");
        }
        assert_eq!(search.likely.map(|l| l.rating.pushes), Some(3));
    }
}
