use super::belief::{Belief, Model, particle_seeds};
use super::rating::{PUSH_TRUST, StepRating, first_best};
use super::shortcut::{self, Shortcut, shortcut_on};
use super::{
    Clock, Plan, PlanSettings, Planner, PrimitiveSet, Rejections, Status, Transition, judge, note,
};
use crate::analysis::Analysis;
use crate::error::Result;
use crate::scene::Scene;
use crate::sim::{Job, Simulator};
use crate::uncertainty::Stream;

/// Robust PHIA (`rphia`): PHIA+'s greedy step over a belief of K particles.
///
/// Each step generates the improved primitive set's candidates from the
/// belief's nominal (the mean of its alive particles), simulates every
/// candidate on every alive particle with its own actuation noise (in two
/// batches: the first particle, then the rest for the candidates that broke
/// no rule on it), and takes, among the candidates that keep at least
/// [`PlanSettings::confidence`] of the particles alive, the one that leaves
/// the fewest obstacles in Π(X) on average; when none keeps that many, the
/// one that keeps the most, never one that breaks a rule in the scene's own
/// poses pushed without noise (simulated beside the particles) over one
/// that does not. It stops when the share of particles at the goal reaches
/// the confidence and the plan works in those poses. Under noise, when the
/// nominal has nothing left in Π(X) but the share falls short, the
/// obstacles within [`PlanSettings::clearance`] of Π(X)'s band are pushed
/// as its blockers, one push at a time while each raises the share at the
/// goal with the clearance ([`Analysis::clearing`]). Under noise a plan of
/// two pushes or more is then shortcut as `rphis`' are
/// (`src/planner/shortcut.rs`). With one exact particle this is PHIA+.
#[derive(Clone, Copy, Debug, Default)]
pub struct Rphia;

impl Planner for Rphia {
    fn name(&self) -> &'static str {
        "rphia"
    }

    fn plan(&self, scene: &Scene, sim: &dyn Simulator, settings: &PlanSettings) -> Result<Plan> {
        let model = Model::robust(settings);
        let seeds = particle_seeds(scene, settings, self.name());
        let clock = Clock::start(settings.budget.time);
        let mut belief = Belief::root(scene, &model, &seeds);
        let mut actions = Vec::new();
        let mut rejected = Rejections::new();
        let mut nodes = 0;
        let mut rollouts = 0;
        // Pushes and belief that first met the confidence by the rule's
        // Π(X) but not with the clearance: one more push is tried.
        let mut fallback: Option<(usize, Belief)> = None;
        let status = loop {
            let exact = belief.exact_at_goal(scene);
            if exact && belief.goal_share(scene, model.clearance) >= model.confidence {
                fallback = None;
                break Status::Solved;
            }
            if fallback.as_ref().is_some_and(|(k, _)| actions.len() > *k) {
                break Status::Budget;
            }
            if exact && fallback.is_none() && belief.goal_share(scene, 0.0) >= model.confidence {
                fallback = Some((actions.len(), belief.clone()));
            }
            let b = &settings.budget;
            if clock.expired() || nodes >= b.max_nodes || actions.len() >= b.max_depth {
                break Status::Budget;
            }
            nodes += 1;
            // Under noise, a nominal with nothing left in Π(X) while too
            // few particles are at the goal: push what lies within the
            // clearance of it, and keep the push only if more particles
            // reach the goal with the clearance. (Without noise the one
            // particle is the nominal, and this stays PHIA+.)
            let mut an = Analysis::new(scene, &belief.nominal, &settings.topology);
            let clearing = an.blockers.is_empty() && !model.noise.is_exact();
            if clearing {
                an =
                    Analysis::clearing(scene, &belief.nominal, &settings.topology, model.clearance);
            }
            if an.blockers.is_empty() {
                break Status::Infeasible;
            }
            let mut rng = seeds.rng(Stream::Particles, 1 + actions.len() as u64);
            let tries = model.candidates(scene, &belief.nominal, &an, PrimitiveSet::Plus);
            let paths: Vec<_> = tries
                .iter()
                .map(|a| belief.paths(a, &model.noise, &mut rng))
                .collect();
            // Screen on the first particle, then simulate the survivors on
            // the rest, so a push that fails outright costs one rollout.
            let first: Vec<Job> = tries
                .iter()
                .zip(&paths)
                .flat_map(|(a, p)| belief.jobs(scene, a, p).take(1))
                .collect();
            rollouts += first.len();
            let Some(screen) = super::run_by(sim, &first, &clock)? else {
                break Status::Budget;
            };
            let keep: Vec<bool> = screen
                .iter()
                .map(|o| !matches!(judge(scene, settings, o), Transition::Failed(_)))
                .collect();
            for (o, _) in screen.iter().zip(&keep).filter(|(_, k)| !**k) {
                note(&mut rejected, judge(scene, settings, o));
            }
            let rest: Vec<Job> = tries
                .iter()
                .zip(&paths)
                .zip(&keep)
                .filter(|(_, k)| **k)
                .flat_map(|((a, p), _)| belief.jobs(scene, a, p).skip(1))
                .collect();
            rollouts += rest.len();
            let Some(rest) = super::run_by(sim, &rest, &clock)? else {
                break Status::Budget;
            };
            let mut rest = rest.into_iter();
            // Each candidate's jobs: its particles', then the exact world's.
            let k = paths.first().map_or(0, Vec::len);
            let outcomes: Vec<Option<Vec<_>>> = screen
                .into_iter()
                .zip(&keep)
                .map(|(o, &kept)| {
                    kept.then(|| {
                        std::iter::once(o)
                            .chain(rest.by_ref().take(k - 1))
                            .collect()
                    })
                })
                .collect();
            let next = tries.into_iter().zip(outcomes).filter_map(|(a, outs)| {
                belief
                    .after(scene, settings, &outs?, &mut rejected)
                    .map(|b| (a, b))
            });
            // The first best in candidate order, as PHIA+ takes it.
            let next = first_best(next, |(_, b)| {
                let [rule, wide, _] = b.progress(scene, model.clearance);
                StepRating {
                    exact: b.exact_alive(),
                    safe: b.alive_share() >= model.confidence,
                    left: [rule, wide],
                    alive: b.alive_share(),
                }
            });
            let gain = |b: &Belief| {
                b.exact_at_goal(scene)
                    && b.goal_share(scene, model.clearance)
                        > belief.goal_share(scene, model.clearance)
            };
            let next = next.filter(|n| !clearing || gain(&n.1));
            match next {
                Some((a, b)) => {
                    actions.push(a);
                    belief = b;
                }
                None => break Status::Infeasible,
            }
        };
        let (status, belief) = match fallback {
            Some((k, b)) => {
                actions.truncate(k);
                (Status::Solved, b)
            }
            None => (status, belief),
        };
        let shorter = if shortcut::wanted(&model, &actions) {
            let trust = PUSH_TRUST;
            let s = Shortcut::new(
                scene,
                *settings,
                model,
                trust,
                &seeds,
                actions.clone(),
                rollouts,
            );
            shortcut_on(sim, &clock, s)?
        } else {
            None
        };
        let mut plan = Plan {
            status,
            probability: Some(belief.goal_share(scene, 0.0)),
            iterations: None,
            rollouts: None,
            actions,
            nodes_expanded: nodes,
            planning_time: clock.elapsed(),
            rejected,
        };
        shortcut::adopt(&mut plan, shorter);
        Ok(plan)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reach::{is_goal, is_goal_with};
    use crate::scene::toy_scene;
    use crate::sim::RapierSim;
    use crate::uncertainty::Uncertainty;

    #[test]
    fn a_nominal_clear_by_the_rule_alone_has_what_lies_within_the_clearance_pushed() {
        // The cylinder's centre 5 mm past Π(X)'s edge (w = 0.07 m), inside
        // the 1 cm clearance: clear by the rule, but 5 mm of pose noise puts
        // it back in Π(X) on some particles.
        let s = toy_scene([0.5, 0.3], &[[0.3, 0.375]]);
        let c = s.config();
        assert!(is_goal(&s, &c) && !is_goal_with(&s, &c, 0.01));
        let sim = RapierSim::default();
        let noisy = PlanSettings {
            uncertainty: Uncertainty::new(0.005, 0.005).unwrap(),
            ..PlanSettings::default()
        };
        let plan = Rphia.plan(&s, &sim, &noisy).unwrap();
        assert_eq!(plan.actions.len(), 1, "{:?}", plan.status);
        assert_eq!(plan.actions[0].objects, vec![0]);
        let root = Belief::root(
            &s,
            &Model::robust(&noisy),
            &particle_seeds(&s, &noisy, "rphia"),
        );
        // The plan's probability is its share at the rule's goal.
        assert!(plan.probability.unwrap() > root.goal_share(&s, 0.0));
        // Without noise the one particle is the nominal, and rphia is
        // PHIA+, which has nothing in Π(X) to push.
        let exact = Rphia.plan(&s, &sim, &PlanSettings::default()).unwrap();
        assert!(exact.actions.is_empty());
    }
}
