//! The 3D check of a plan before it is returned (`--verify`: by default
//! `phis+`'s and `phia+`'s, with `3d` every planner's): the plan is
//! executed in the 3D evaluator on worlds drawn as the planner's particles
//! are (poses, actuation and physics; the nominal world alone for a planner
//! without particles), and where too few of them succeed the planner goes
//! on to its next goal (a search, [`Planner::plan_past`]) or, where it has
//! none, plans again with a wider clearance, up to
//! [`VerifyParams::attempts`] plans in all. A planner that may pick whose
//! plans all fall short tries last the plan that picks every blocker
//! ([`super::OoaPick`]'s): a pick carries one cylinder out along a lane and
//! relies far less on how pushed groups slide than any sweep does. The plan
//! returned is the one that succeeds on the largest share, the earlier on a
//! tie; that share is its `plan_probability_3d`.

use rayon::prelude::*;

use super::{Action, Plan, PlanSettings, Planner, Status};
use crate::error::Result;
use crate::execute::{ExecuteParams, execute};
use crate::scene::Scene;
use crate::sim::{Evaluator, Simulator};
use crate::uncertainty::{Stream, Uncertainty};

/// Whether plans are checked before they are returned (`--verify`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(try_from = "String")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Verify {
    /// The planners the table marks ([`super::PlannerSpec::checked`]:
    /// `phis+` and `phia+`, whose check is one nominal 3D execution, and
    /// `rphis` and `rphia`, whose check on 16 particle worlds gives the
    /// share their `plan_probability_3d` forecasts trials by) are checked,
    /// the rest returned as planned: the paper's planners and the baselines
    /// stay as published, and PHIM, whose rollouts already replay its best
    /// plans, is checked when asked (BENCHMARKS.md, "Checked in 3D before it
    /// is returned", measures them).
    #[default]
    Auto,
    /// Every plan returned as planned.
    None,
    /// Every plan checked in the 3D evaluator ([`verified`]).
    #[cfg_attr(feature = "cli", value(name = "3d"))]
    ThreeD,
}

impl Verify {
    /// Every choice, in the order `--verify` lists them.
    const ALL: [Verify; 3] = [Verify::Auto, Verify::None, Verify::ThreeD];

    /// Whether the plans of the planner called `planner` are checked.
    pub fn checks(self, planner: &str) -> bool {
        match self {
            Verify::Auto => super::planner_spec(planner).is_ok_and(|s| s.checked),
            Verify::None => false,
            Verify::ThreeD => true,
        }
    }

    /// Its name on the command line and in results.
    pub fn name(self) -> &'static str {
        match self {
            Verify::Auto => "auto",
            Verify::None => "none",
            Verify::ThreeD => "3d",
        }
    }
}

impl TryFrom<String> for Verify {
    type Error = String;

    fn try_from(s: String) -> std::result::Result<Self, String> {
        Verify::ALL
            .into_iter()
            .find(|v| v.name() == s)
            .ok_or_else(|| format!("--verify must be auto, none or 3d, got {s:?}"))
    }
}

/// How plans are checked in 3D before they are returned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VerifyParams {
    /// Worlds a robust planner's plan is executed on.
    pub particles: usize,
    /// Most plans made, the first included.
    pub attempts: usize,
    /// Factor on the clearance of a plan made again where the planner has
    /// no next goal (a clearance of 0 starts at 1 cm).
    pub widen: f64,
    /// Each plan after the first may expand this many times the nodes the
    /// first did (and at least [`VerifyParams::least_nodes`]): a search
    /// that passes over its cheapest goals is no longer cut short by them,
    /// and a node budget, unlike a time one, gives the same plans on any
    /// machine.
    pub effort: f64,
    /// The fewest nodes a later plan may expand.
    pub least_nodes: usize,
}

impl Default for VerifyParams {
    fn default() -> Self {
        VerifyParams {
            particles: 16,
            attempts: 6,
            widen: 2.0,
            effort: 4.0,
            least_nodes: 20,
        }
    }
}

/// Draws of the check's worlds: the Particles stream past every draw a
/// planner makes of its own.
const WORLDS: u64 = 1 << 50;

/// `first`, the plan `planner` made for `scene`, checked in 3D on
/// `evaluator`, and replaced by its next goal's plan, or one made with a
/// wider clearance, where that does better; the planning time is the sum
/// over the plans made.
pub fn verified(
    planner: &dyn Planner,
    scene: &Scene,
    sim: &dyn Simulator,
    settings: &PlanSettings,
    first: Plan,
    evaluator: &dyn Evaluator,
    params: &VerifyParams,
) -> Result<Plan> {
    let seeds = super::belief::particle_seeds(scene, settings, planner.name());
    let robust = first.probability.is_some();
    let (worlds, noise) = if robust {
        (params.particles.max(1), settings.uncertainty)
    } else {
        (1, Uncertainty::default())
    };
    let wanted = if robust {
        settings.robust.confidence
    } else {
        1.0
    };
    let share = |plan: &Plan| {
        let ok: usize = (0..worlds)
            .into_par_iter()
            .map(|j| {
                let p = ExecuteParams {
                    noise,
                    seed: seeds.seed(Stream::Particles, WORLDS + j as u64),
                    rules: settings.rules,
                };
                usize::from(execute(scene, &plan.actions, evaluator, &p).success)
            })
            .sum();
        ok as f64 / worlds as f64
    };
    let mut spent = first.planning_time;
    let mut past = vec![first.actions.clone()];
    let mut at = *settings;
    let nodes = (first.nodes_expanded as f64 * params.effort).ceil() as usize;
    at.budget.max_nodes = at.budget.max_nodes.min(nodes.max(params.least_nodes));
    // A plan its planner did not solve on its own model is returned as it
    // is: no other goal or wider clearance is within its reach either.
    let solved = first.status == Status::Solved;
    let mut best = (share(&first), first);
    for _ in 1..params.attempts {
        if !solved || best.0 >= wanted || spent >= settings.budget.time {
            break;
        }
        at.budget.time = settings.budget.time.saturating_sub(spent);
        let plan = next_plan(planner, scene, sim, &mut at, &past, params, &mut spent)?;
        past.push(plan.actions.clone());
        let s = share(&plan);
        if s > best.0 {
            best = (s, plan);
        }
    }
    if settings.picks && best.0 < wanted && spent < settings.budget.time {
        at.budget.time = settings.budget.time.saturating_sub(spent);
        let picks = super::OoaPick.plan(scene, sim, &at)?;
        spent += picks.planning_time;
        if picks.status == Status::Solved {
            let s = share(&picks);
            if s > best.0 {
                best = (s, picks);
            }
        }
    }
    let (s, mut plan) = best;
    plan.planning_time = spent;
    plan.probability_3d = Some(s);
    Ok(plan)
}

/// The plan after `past`: the planner's next goal at the settings `at`,
/// or where it has none, a plan with `at`'s clearance widened (and kept
/// wider for the attempts after). Adds its planning time to `spent`.
fn next_plan(
    planner: &dyn Planner,
    scene: &Scene,
    sim: &dyn Simulator,
    at: &mut PlanSettings,
    past: &[Vec<Action>],
    params: &VerifyParams,
    spent: &mut std::time::Duration,
) -> Result<Plan> {
    if let Some(next) = planner.plan_past(scene, sim, at, past).transpose()? {
        *spent += next.planning_time;
        if next.status == Status::Solved {
            return Ok(next);
        }
    }
    at.clearance = if at.clearance > 0.0 {
        at.clearance * params.widen
    } else {
        0.01
    };
    let plan = planner
        .plan_past(scene, sim, at, past)
        .unwrap_or_else(|| planner.plan(scene, sim, at))?;
    *spent += plan.planning_time;
    Ok(plan)
}
