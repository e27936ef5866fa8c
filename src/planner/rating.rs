//! How the planners rank what they found: a plan under a belief
//! ([`Rating`], PHIS, `rphis`' shortcut and `rphia`'s), a plan found in the
//! nominal world ([`NominalRating`], PHIM's search), and a greedy step's
//! outcome ([`StepRating`], PHIA+ and `rphia`). PHIM's final choice among
//! its validated plans is a rule over the set, not a pairwise ranking (the
//! fewest pushes within a few particles of the likeliest), and stays with
//! its validation (`phim/validation.rs`).

use super::belief::{Belief, Model};
use super::plans::plan_cost;
use super::{Action, Primitive};
use crate::scene::Scene;

/// The share of pushes on whose outcome the 2D model and the 3D world
/// agree (measured in BENCHMARKS.md, "The 2D models against the 3D
/// evaluator"): among plans short of the confidence, a plan's particles
/// count for this much less with every push, so a long plan must be
/// clearly likelier than a short one in the model to be taken.
pub(crate) const PUSH_TRUST: f64 = 0.95;

/// Where a plan ranks first, the best last.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Tier {
    /// Short of the confidence, or failing in the exact world.
    Short,
    /// Meets the confidence by the rule only, or only by a push closer to
    /// a wall than the model's margin: the plan to fall back on.
    Fallback,
    /// A goal: meets the confidence with the model's clearance.
    Goal,
}

/// How a plan rates on a belief, in the order a PHIS search ranks its
/// answers: a goal that meets the confidence, then the fallback that meets
/// it by the rule only, then the likeliest plan, each tier by its own key.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Rating {
    /// Where it ranks first.
    pub tier: Tier,
    /// The plan works in the exact world.
    pub exact: bool,
    /// Share of the particles at the goal with the model's clearance (a
    /// goal) or by the rule (the others).
    pub share: f64,
    /// [`Model::wall_clearance`] of its pushes.
    pub wall: f64,
    /// Its arm path, reach included (m).
    pub cost: f64,
    /// Its pushes.
    pub pushes: usize,
    /// It picks an obstacle off the shelf.
    pub picks: bool,
}

impl Rating {
    /// Rates `actions`, whose pushes left `belief`.
    pub fn new(scene: &Scene, model: &Model, actions: &[&Action], belief: &Belief) -> Self {
        let wall = model.wall_clearance(scene, actions.iter().copied());
        let cost = plan_cost(scene, actions.iter().copied(), &belief.nominal);
        let picks = actions.iter().any(|a| a.primitive == Primitive::Pick);
        Self::of(scene, model, belief, wall, cost, actions.len(), picks)
    }

    /// Rates a plan of `pushes` pushes that left `belief`, with arm path
    /// `cost` and wall clearance `wall`, `picks` if one of them is a pick.
    pub fn of(
        scene: &Scene,
        model: &Model,
        belief: &Belief,
        wall: f64,
        cost: f64,
        pushes: usize,
        picks: bool,
    ) -> Self {
        let exact = belief.exact_at_goal(scene);
        let rule = belief.goal_share(scene, 0.0);
        let clear = if model.clearance > 0.0 {
            belief.goal_share(scene, model.clearance)
        } else {
            rule
        };
        let (tier, share) = if exact && model.confident(clear, wall) {
            (Tier::Goal, clear)
        } else if exact && rule >= model.confidence {
            (Tier::Fallback, rule)
        } else {
            (Tier::Short, rule)
        };
        Rating {
            tier,
            exact,
            share,
            wall,
            cost,
            pushes,
            picks,
        }
    }

    /// Ranks above `o` as a PHIS search ranks its answers: by tier; a goal
    /// or a fallback by the wall clearance it keeps, then the cheaper;
    /// short of the confidence those that work in the exact world first,
    /// then the share discounted by `trust` a push, then the cheaper.
    ///
    /// A pick clears what it takes by any clearance, so a plan that picks
    /// would always outrank a fallback that only pushes: it does only where
    /// it is cheaper. A pick is taken where it pays, not where a sweep that
    /// meets the rule does the job in less time.
    pub fn beats(&self, o: &Rating, trust: f64) -> bool {
        if self.picks != o.picks && self.tier.min(o.tier) == Tier::Fallback {
            let (pick, push) = if self.picks { (self, o) } else { (o, self) };
            if pick.tier == Tier::Goal && push.cost <= pick.cost {
                return !self.picks;
            }
        }
        if self.tier != o.tier {
            return self.tier > o.tier;
        }
        if self.tier > Tier::Short {
            let w = self.wall - o.wall;
            return w > 1e-6 || (w > -1e-6 && self.cost < o.cost);
        }
        let t = |r: &Rating| r.share * trust.powi(r.pushes as i32);
        (self.exact, t(self), -self.cost) > (o.exact, t(o), -o.cost)
    }
}

/// How a plan found in the nominal world rates, as PHIM's search keeps its
/// best: the clearance first, then the fewest pushes, then the shortest
/// arm path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct NominalRating {
    /// It ends with Π(X) clear by the clearance.
    pub clear: bool,
    /// Its pushes.
    pub pushes: usize,
    /// Its arm path, the final reach left out (m).
    pub cost: f64,
}

impl NominalRating {
    /// The order, the best first.
    pub fn order(&self, o: &NominalRating) -> std::cmp::Ordering {
        (!self.clear, self.pushes)
            .cmp(&(!o.clear, o.pushes))
            .then(self.cost.total_cmp(&o.cost))
    }
}

/// How the outcome of one greedy step rates: PHIA+ takes the first best
/// candidate by it, and `rphia` the same over a belief (with one exact
/// particle the two agree).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct StepRating {
    /// The step breaks no rule in the exact world.
    pub exact: bool,
    /// At least the confidence's share of the particles stays alive.
    pub safe: bool,
    /// Obstacles left in Π(X), then in its band widened by the clearance
    /// (means over the particles).
    pub left: [f64; 2],
    /// Share of the particles alive.
    pub alive: f64,
}

impl StepRating {
    /// Ranks above `o`: one that breaks no rule in the exact world before
    /// one that does; then safe before unsafe; among safe ones fewer
    /// obstacles left in Π(X), then in its clearance; among unsafe ones
    /// more particles alive.
    pub fn beats(&self, o: &StepRating) -> bool {
        if self.exact != o.exact {
            return self.exact;
        }
        match (self.safe, o.safe) {
            (true, false) => true,
            (false, true) => false,
            (true, true) => self.left < o.left,
            (false, false) => self.alive > o.alive,
        }
    }
}

/// The first best of `items` by `rate`, in their order.
pub(crate) fn first_best<T>(
    items: impl IntoIterator<Item = T>,
    rate: impl Fn(&T) -> StepRating,
) -> Option<T> {
    items
        .into_iter()
        .map(|t| (rate(&t), t))
        .reduce(|x, y| if y.0.beats(&x.0) { y } else { x })
        .map(|(_, t)| t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rating(tier: u8, exact: bool, share: f64, wall: f64, cost: f64, pushes: usize) -> Rating {
        let tier = [Tier::Short, Tier::Fallback, Tier::Goal][tier as usize];
        Rating {
            tier,
            exact,
            share,
            wall,
            cost,
            pushes,
            picks: false,
        }
    }

    #[test]
    fn ratings_rank_as_the_search_ranks_its_answers() {
        let trust = 0.95;
        let goal = rating(2, true, 0.9, 0.02, 3.0, 2);
        let fallback = rating(1, true, 1.0, 0.02, 1.0, 1);
        assert!(goal.beats(&fallback, trust) && !fallback.beats(&goal, trust));
        // A goal or a fallback: the wall clearance, then the cheaper.
        let closer = rating(2, true, 1.0, 0.01, 1.0, 1);
        assert!(goal.beats(&closer, trust));
        let cheaper = rating(2, true, 0.9, 0.02, 2.0, 1);
        assert!(cheaper.beats(&goal, trust) && !goal.beats(&cheaper, trust));
        // Short of the confidence: the exact world first, then the share
        // discounted a push (0.75 × 0.95⁹ = 0.47 < 0.625 × 0.95³ = 0.54).
        let long = rating(0, true, 0.75, 0.0, 5.0, 9);
        let short = rating(0, true, 0.625, 0.0, 6.0, 3);
        assert!(short.beats(&long, trust) && !long.beats(&short, trust));
        let fails_there = rating(0, false, 0.875, 0.0, 1.0, 1);
        assert!(short.beats(&fails_there, trust));
        assert!(!short.beats(&short, trust), "a tie is not an improvement");
    }

    #[test]
    fn a_goal_that_picks_beats_a_fallback_that_pushes_only_where_it_is_cheaper() {
        let trust = 0.95;
        let pick = |cost| Rating {
            picks: true,
            ..rating(2, true, 1.0, 0.02, cost, 2)
        };
        let sweep = rating(1, true, 1.0, 0.02, 2.0, 1);
        assert!(sweep.beats(&pick(3.0), trust) && !pick(3.0).beats(&sweep, trust));
        assert!(pick(1.5).beats(&sweep, trust) && !sweep.beats(&pick(1.5), trust));
        // A goal that only pushes still outranks the fallback at any cost.
        let push_goal = rating(2, true, 1.0, 0.02, 3.0, 2);
        assert!(push_goal.beats(&sweep, trust));
        // A fallback that picks is no better for it.
        let pick_fallback = Rating {
            picks: true,
            ..rating(1, true, 1.0, 0.02, 1.0, 1)
        };
        assert!(push_goal.beats(&pick_fallback, trust));
    }
}
