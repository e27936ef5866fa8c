use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::episode::Episode;
use super::primitives::sweep_at;
use super::rating::{StepRating, first_best};
use super::{Action, Plan, PlanSettings, Planner, Primitive, PrimitiveSet, Status, judge};
use crate::analysis::Analysis;
use crate::error::Result;
use crate::planner::{candidate_actions, pick_actions};
use crate::push::{Direction, cluster_push, sweep};
use crate::region::path_region_with;
use crate::scene::{Config, Scene};
use crate::sim::Simulator;
use crate::uncertainty::Uncertainty;

/// OOA's fixed radius: below any centre distance, so every cluster is one object.
pub const OOA_RADIUS: f64 = 0.01;

/// How a greedy planner picks its next push.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GreedyRule {
    /// PHIA (Algorithm 4): r_m = min R_{ν,h}.
    MinRadius,
    /// OOA: r_m = 0.01, one object at a time.
    OneObject,
    /// Random: a seeded random r from R_{ν,h} and a random direction.
    Random,
}

/// One push at a time until Π(X) is empty: PHIA, OOA and the random baseline.
#[derive(Clone, Debug)]
pub struct Greedy {
    rule: GreedyRule,
    set: PrimitiveSet,
}

impl Greedy {
    /// A greedy planner.
    pub fn new(rule: GreedyRule, set: PrimitiveSet) -> Self {
        Greedy { rule, set }
    }

    /// The pushes to try, best first. The paper versions try exactly one;
    /// PHIA+ falls back to the other candidates when the first one fails.
    fn choices(
        &self,
        scene: &Scene,
        cfg: &Config,
        an: &Analysis,
        picks: Option<&Uncertainty>,
        rng: &mut ChaCha8Rng,
    ) -> Vec<Action> {
        match (self.rule, self.set) {
            (GreedyRule::MinRadius, PrimitiveSet::Paper) => sweep_at(scene, cfg, an, an.radii()[0])
                .into_iter()
                .collect(),
            (GreedyRule::MinRadius, PrimitiveSet::Plus) => {
                let mut out = candidate_actions(scene, cfg, an, self.set);
                if let Some(noise) = picks {
                    out.extend(pick_actions(scene, cfg, an, noise));
                }
                out
            }
            (GreedyRule::OneObject, _) => sweep_at(scene, cfg, an, Some(OOA_RADIUS))
                .into_iter()
                .collect(),
            (GreedyRule::Random, _) => {
                let radii = an.radii();
                let r = radii[rng.random_range(0..radii.len())];
                let dir = if rng.random_bool(0.5) {
                    Direction::Up
                } else {
                    Direction::Down
                };
                let heading = an.region.frame.heading();
                cluster_push(scene, cfg, &an.region, &an.blockers, r)
                    .map(|mut p| {
                        p.waypoints = sweep(scene, &an.region, &p.rect, dir);
                        p.direction = dir;
                        Action::from_push(p, Primitive::Sweep, heading)
                    })
                    .into_iter()
                    .collect()
            }
        }
    }
}

impl Planner for Greedy {
    fn name(&self) -> &'static str {
        match (self.rule, self.set) {
            (GreedyRule::MinRadius, PrimitiveSet::Paper) => "phia",
            (GreedyRule::MinRadius, PrimitiveSet::Plus) => "phia+",
            (GreedyRule::OneObject, _) => "ooa",
            (GreedyRule::Random, _) => "random",
        }
    }

    fn plan(&self, scene: &Scene, sim: &dyn Simulator, settings: &PlanSettings) -> Result<Plan> {
        let clearance = match self.set {
            PrimitiveSet::Paper => 0.0,
            PrimitiveSet::Plus => settings.clearance,
        };
        let mut ep = Episode::new(scene, settings, clearance);
        loop {
            if let Some(status) = ep.stop() {
                return Ok(ep.finish(status));
            }
            let an = Analysis::new(scene, &ep.state, &settings.topology);
            if an.blockers.is_empty() {
                // Nothing to push, yet the reach is not clear (a wall): no push helps.
                return Ok(ep.finish(Status::Infeasible));
            }
            let picks = settings.picks.then_some(&settings.uncertainty);
            let tries = self.choices(scene, &ep.state, &an, picks, &mut ep.rng);
            let jobs: Vec<_> = tries.iter().map(|a| a.job(scene, &ep.state)).collect();
            let Some(outcomes) = super::run_by(sim, &jobs, &ep.clock)? else {
                return Ok(ep.finish(Status::Budget));
            };
            // The paper versions try one push; PHIA+ keeps the candidate that
            // leaves the fewest blockers, then the fewest in the clearance
            // (the first such in candidate order).
            let rejected = &mut ep.rejected;
            let moved = tries.into_iter().zip(outcomes).filter_map(|(a, out)| {
                super::note(rejected, judge(scene, settings, &out)).map(|c| (a, c))
            });
            let next = first_best(moved, |(_, c)| {
                let left = |m| path_region_with(scene, c, m).obstacles.len() as f64;
                let rule = left(0.0);
                let wide = if clearance > 0.0 {
                    left(clearance)
                } else {
                    rule
                };
                StepRating {
                    exact: true,
                    safe: true,
                    left: [rule, wide],
                    alive: 1.0,
                }
            });
            match next {
                Some((a, c)) => ep.advance(a, c),
                None => return Ok(ep.finish(Status::Infeasible)),
            }
        }
    }
}
