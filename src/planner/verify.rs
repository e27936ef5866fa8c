//! The 3D check of a plan before it is returned (`--verify 3d`): the plan
//! is executed in the 3D evaluator on worlds drawn as the planner's
//! particles are (poses, actuation and physics; the nominal world alone for
//! a planner without particles), and where too few of them succeed the
//! planner plans again with a wider clearance, up to
//! [`VerifyParams::attempts`] plans in all. The plan returned is the one
//! that succeeds on the largest share, the earlier on a tie; that share is
//! its `plan_probability_3d`.

use rayon::prelude::*;

use super::{Plan, PlanSettings, Planner};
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
    /// Returned as planned (the default).
    #[default]
    None,
    /// Checked in the 3D evaluator ([`verified`]).
    #[cfg_attr(feature = "cli", value(name = "3d"))]
    ThreeD,
}

impl TryFrom<String> for Verify {
    type Error = String;

    fn try_from(s: String) -> std::result::Result<Self, String> {
        match s.as_str() {
            "none" => Ok(Verify::None),
            "3d" => Ok(Verify::ThreeD),
            _ => Err(format!("--verify must be none or 3d, got {s:?}")),
        }
    }
}

/// How plans are checked in 3D before they are returned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VerifyParams {
    /// Worlds a robust planner's plan is executed on.
    pub particles: usize,
    /// Most plans made, the first included.
    pub attempts: usize,
    /// Factor on the clearance of each plan after the first (a clearance
    /// of 0 starts at 1 cm).
    pub widen: f64,
}

impl Default for VerifyParams {
    fn default() -> Self {
        VerifyParams {
            particles: 16,
            attempts: 3,
            widen: 2.0,
        }
    }
}

/// Draws of the check's worlds: the Particles stream past every draw a
/// planner makes of its own.
const WORLDS: u64 = 1 << 50;

/// `first`, the plan `planner` made for `scene`, checked in 3D on
/// `evaluator`, and replaced by a plan made with a wider clearance where
/// that does better; the planning time is the sum over the plans made.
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
    let mut best = (share(&first), first);
    let mut clearance = settings.clearance;
    for _ in 1..params.attempts {
        if best.0 >= wanted || spent >= settings.budget.time {
            break;
        }
        clearance = if clearance > 0.0 {
            clearance * params.widen
        } else {
            0.01
        };
        let wider = PlanSettings {
            clearance,
            ..*settings
        };
        let plan = planner.plan(scene, sim, &wider)?;
        spent += plan.planning_time;
        let s = share(&plan);
        if s > best.0 {
            best = (s, plan);
        }
    }
    let (s, mut plan) = best;
    plan.planning_time = spent;
    plan.probability_3d = Some(s);
    Ok(plan)
}
