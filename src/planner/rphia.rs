use glam::DVec2;

use super::belief::{Belief, Model, particle_seeds};
use super::episode::Episode;
use super::rating::{PUSH_TRUST, StepRating, first_best};
use super::shortcut::{self, Shortcut, shortcut_on};
use super::{Action, Plan, PlanSettings, Planner, PrimitiveSet, Status, Transition, judge, note};
use crate::error::Result;
use crate::scene::Scene;
use crate::sim::{Job, Outcome, Simulator};
use crate::uncertainty::{NoiseSeeds, Stream};

/// Robust PHIA (`rphia`): PHIA+'s greedy step over a belief of K particles.
///
/// Each step generates the improved primitive set's candidates from the
/// belief's nominal (the mean of its alive particles), simulates every
/// candidate on every alive particle with its own actuation noise (in two
/// batches: the first particle, then the rest for the candidates that broke
/// no rule on it), and takes, among the candidates that keep at least
/// [`crate::planner::RobustParams::confidence`] of the particles alive, the one that leaves
/// the fewest obstacles in Π(X) on average; when none keeps that many, the
/// one that keeps the most, never one that breaks a rule in the scene's own
/// poses pushed without noise (simulated beside the particles) over one
/// that does not. It stops when the share of particles at the goal reaches
/// the confidence and the plan works in those poses. Under noise, when the
/// nominal has nothing left in Π(X) but the share falls short, what blocks
/// the particles (the obstacles in Π(X) on any of them and those within
/// [`PlanSettings::clearance`] of the nominal's band: `Belief::analysis`
/// in `src/planner/belief.rs`) is pushed, one push at a time while each
/// raises the share at the goal with the clearance. Under noise a plan of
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
        let root = Belief::root(scene, &model, &seeds);
        let mut ep = Episode::from_state(scene, settings, model.clearance, root);
        let mut rollouts = 0;
        let status = loop {
            if let Some(status) = ep.stop() {
                break status;
            }
            if let Some(status) = step(&mut ep, &model, &seeds, sim, &mut rollouts)? {
                break status;
            }
        };
        let clock = ep.clock;
        let (mut plan, belief) = ep.finish_with_state(status);
        plan.probability = Some(belief.goal_share(scene, 0.0));
        if shortcut::wanted(&model, &plan.actions) {
            let s = Shortcut::new(
                scene,
                *settings,
                model,
                PUSH_TRUST,
                &seeds,
                plan.actions.clone(),
                rollouts,
            );
            let shorter = shortcut_on(sim, &clock, s)?;
            shortcut::adopt(&mut plan, shorter);
        }
        plan.planning_time = clock.elapsed();
        Ok(plan)
    }
}

/// One greedy step over the belief: `None` when a push was taken, or the
/// status the episode ends with.
///
/// Under noise, a nominal with nothing left in Π(X) while too few
/// particles are at the goal has what blocks the particles pushed
/// (`Belief::analysis` in `src/planner/belief.rs`), and the push is kept
/// only if more particles reach the goal with the clearance. (Without
/// noise the one particle is the nominal, and this stays PHIA+.)
fn step(
    ep: &mut Episode<'_, Belief>,
    model: &Model,
    seeds: &NoiseSeeds,
    sim: &dyn Simulator,
    rollouts: &mut usize,
) -> Result<Option<Status>> {
    let (scene, settings) = (ep.scene, ep.settings);
    let belief = &ep.state;
    let (an, clearing) = belief.analysis(scene, &settings.topology, model);
    if an.blockers.is_empty() {
        return Ok(Some(Status::Infeasible));
    }
    let mut rng = seeds.rng(Stream::Particles, 1 + ep.actions.len() as u64);
    let tries = model.candidates(scene, &belief.nominal, &an, PrimitiveSet::Plus);
    let paths: Vec<_> = tries
        .iter()
        .map(|a| belief.paths(a, &model.noise, &mut rng))
        .collect();
    let Some(outcomes) = simulate(ep, &tries, &paths, sim, rollouts)? else {
        return Ok(Some(Status::Budget));
    };
    let belief = &ep.state;
    let rejected = &mut ep.rejected;
    let moved = tries.into_iter().zip(outcomes).filter_map(|(a, outs)| {
        belief
            .after(scene, settings, &outs?, rejected)
            .map(|b| (a, b))
    });
    // The first best in candidate order, as PHIA+ takes it.
    let next = first_best(moved, |(_, b)| {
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
            && b.goal_share(scene, model.clearance) > belief.goal_share(scene, model.clearance)
    };
    match next.filter(|n| !clearing || gain(&n.1)) {
        Some((a, b)) => {
            ep.advance(a, b);
            Ok(None)
        }
        None => Ok(Some(Status::Infeasible)),
    }
}

/// Every candidate on every alive particle, in two batches: the first
/// particle, then the rest for the candidates that broke no rule on it, so
/// a push that fails outright costs one rollout. Each candidate's
/// outcomes (its particles', then the exact world's), `None` for one the
/// screen rejected; `None` when the clock ran out.
fn simulate(
    ep: &mut Episode<'_, Belief>,
    tries: &[Action],
    paths: &[Vec<Vec<DVec2>>],
    sim: &dyn Simulator,
    rollouts: &mut usize,
) -> Result<Option<Vec<Option<Vec<Outcome>>>>> {
    let (scene, settings, belief) = (ep.scene, ep.settings, &ep.state);
    let first: Vec<Job> = tries
        .iter()
        .zip(paths)
        .flat_map(|(a, p)| belief.jobs(scene, a, p).take(1))
        .collect();
    *rollouts += first.len();
    let Some(screen) = super::run_by(sim, &first, &ep.clock)? else {
        return Ok(None);
    };
    let keep: Vec<bool> = screen
        .iter()
        .map(|o| !matches!(judge(scene, settings, o), Transition::Failed(_)))
        .collect();
    for (o, _) in screen.iter().zip(&keep).filter(|(_, k)| !**k) {
        note(&mut ep.rejected, judge(scene, settings, o));
    }
    let rest: Vec<Job> = tries
        .iter()
        .zip(paths)
        .zip(&keep)
        .filter(|(_, k)| **k)
        .flat_map(|((a, p), _)| belief.jobs(scene, a, p).skip(1))
        .collect();
    *rollouts += rest.len();
    let Some(rest) = super::run_by(sim, &rest, &ep.clock)? else {
        return Ok(None);
    };
    let mut rest = rest.into_iter();
    let k = paths.first().map_or(0, Vec::len);
    Ok(Some(
        screen
            .into_iter()
            .zip(&keep)
            .map(|(o, &kept)| {
                kept.then(|| {
                    std::iter::once(o)
                        .chain(rest.by_ref().take(k - 1))
                        .collect()
                })
            })
            .collect(),
    ))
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
