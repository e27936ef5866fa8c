//! PHIM's tunables, its PUCT score and its reward.

/// Tunables of PHIM, with their defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhimParams {
    /// Leaves selected per iteration (virtual loss keeps them apart); 0
    /// picks by backend: 2 on the CPU, 64 on the GPU (where a dispatch
    /// wants thousands of jobs). BENCHMARKS.md ("Speed at scale") has 2
    /// against 8 on the CPU.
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
    pub noise_floor: f64,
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
    /// How many particles' worth of share (of [`crate::planner::RobustParams::particles`])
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
            noise_floor: 0.005,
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
            (0, false) => 2,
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

#[cfg(test)]
mod tests {
    use super::super::fixtures::close;
    use super::*;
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
}
