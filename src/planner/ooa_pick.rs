//! `ooa-pick`: the baseline that pushes nothing and picks the blockers of
//! Π(X) off the shelf one at a time, nearest the opening first (or what
//! stands in the lane of one it cannot reach), so the table shows what
//! pushing saves.

use super::episode::Episode;
use super::primitives::{pick_margins, pick_towards};
use super::{Action, Plan, PlanSettings, Planner, Status, judge};
use crate::analysis::Analysis;
use crate::error::Result;
use crate::sim::Simulator;

/// Picks the blocker nearest the opening that the tool can take, or where
/// it has no lane in, the first cylinder in its way ([`pick_towards`]);
/// where it can take neither, the next nearest. Told of noise, its picks
/// keep the margins the mixed planners' do ([`pick_margins`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct OoaPick;

impl Planner for OoaPick {
    fn name(&self) -> &'static str {
        "ooa-pick"
    }

    fn plan(
        &self,
        scene: &crate::scene::Scene,
        sim: &dyn Simulator,
        settings: &PlanSettings,
    ) -> Result<Plan> {
        let mut ep = Episode::new(scene, settings, 0.0);
        let margins = pick_margins(&settings.uncertainty);
        loop {
            if let Some(status) = ep.stop() {
                return Ok(ep.finish(status));
            }
            let an = Analysis::new(scene, &ep.state, &settings.topology);
            let depth = |i: usize| an.region.frame.to_local(ep.state.obstacles[i]).x;
            let mut order = an.blockers.clone();
            order.sort_by(|&a, &b| depth(a).total_cmp(&depth(b)));
            let mut next = None;
            for i in order {
                let Some(pick) = pick_towards(scene, &ep.state, i, margins) else {
                    continue;
                };
                let taken = pick.object;
                let a = Action::from_pick(pick);
                let Some(out) = super::run_by(sim, &[a.job(scene, &ep.state)], &ep.clock)? else {
                    return Ok(ep.finish(Status::Budget));
                };
                let out = &out[0];
                if let Some(c) = super::note(&mut ep.rejected, judge(scene, settings, out))
                    && !c.is_present(taken)
                {
                    next = Some((a, c));
                    break;
                }
            }
            match next {
                Some((a, c)) => ep.advance(a, c),
                None => return Ok(ep.finish(Status::Infeasible)),
            }
        }
    }
}
