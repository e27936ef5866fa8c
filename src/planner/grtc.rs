use glam::DVec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::episode::Episode;
use super::{Action, Plan, PlanSettings, Planner, Primitive, Status, judge};
use crate::error::Result;
use crate::push::LANE_MARGIN;
use crate::region::{PathRegion, path_region};
use crate::scene::{Config, Scene};
use crate::sim::Simulator;
use crate::walls::{arm_clearance, outside_x};

/// The paper's simplified GRTC-Heuristic: push the first blocker on the
/// straight reach along a straight line to a sampled goal outside Π(X).
#[derive(Clone, Debug)]
pub struct Grtc {
    /// Goals sampled per round; each round is one simulator batch.
    pub samples: usize,
    /// Rounds per push before giving up.
    pub rounds: usize,
}

impl Default for Grtc {
    fn default() -> Self {
        Grtc {
            samples: 8,
            rounds: 4,
        }
    }
}

impl Planner for Grtc {
    fn name(&self) -> &'static str {
        "grtc"
    }

    fn plan(&self, scene: &Scene, sim: &dyn Simulator, settings: &PlanSettings) -> Result<Plan> {
        let mut ep = Episode::new(scene, settings, 0.0);
        'push: loop {
            if let Some(status) = ep.stop() {
                return Ok(ep.finish(status));
            }
            let cfg = ep.state.clone();
            let region = path_region(scene, &cfg);
            let Some(&blocker) = region.obstacles.iter().min_by(|&&i, &&j| {
                let u = |k: usize| region.frame.to_local(cfg.obstacles[k]).x;
                u(i).total_cmp(&u(j))
            }) else {
                return Ok(ep.finish(Status::Infeasible));
            };
            for _ in 0..self.rounds {
                let tries: Vec<Action> = (0..self.samples)
                    .filter_map(|_| straight_push(scene, &cfg, &region, blocker, &mut ep.rng))
                    .collect();
                let jobs: Vec<_> = tries.iter().map(|a| a.job(scene, &cfg)).collect();
                let Some(outcomes) = super::run_by(sim, &jobs, &ep.clock)? else {
                    return Ok(ep.finish(Status::Budget));
                };
                let best = tries
                    .into_iter()
                    .zip(outcomes)
                    .filter_map(|(a, out)| {
                        let c = super::note(&mut ep.rejected, judge(scene, settings, &out))?;
                        if path_region(scene, &c).contains(c.obstacles[blocker]) {
                            *ep.rejected
                                .entry(super::Rejection::BlockerStayed)
                                .or_default() += 1;
                            return None;
                        }
                        Some((a.path_length(a.waypoints[0]), a, c))
                    })
                    .min_by(|x, y| x.0.total_cmp(&y.0));
                if let Some((_, a, c)) = best {
                    ep.advance(a, c);
                    continue 'push;
                }
            }
            return Ok(ep.finish(Status::Infeasible));
        }
    }
}

/// A straight push of `blocker` to a random free goal outside Π(X); `None`
/// when the sample is unusable (occupied, inside Π, or the arm would hit a wall).
fn straight_push(
    scene: &Scene,
    cfg: &Config,
    region: &PathRegion,
    blocker: usize,
    rng: &mut ChaCha8Rng,
) -> Option<Action> {
    let (r, a) = (scene.object_radius, scene.arm.radius);
    let (d, w) = (scene.shelf.depth, scene.shelf.width);
    let goal = DVec2::new(rng.random_range(r..d - r), rng.random_range(r..w - r));
    let half = scene.corridor_half_width();
    if (region.frame.to_local(goal).y - region.centre_y()).abs() <= half + r {
        return None;
    }
    let others = std::iter::once(cfg.target)
        .chain(cfg.present().filter(|&(i, _)| i != blocker).map(|(_, p)| p));
    if others.into_iter().any(|p| p.distance(goal) < 2.0 * r) {
        return None;
    }
    let start = cfg.obstacles[blocker];
    let dir = (goal - start).try_normalize()?;
    let pre = start - dir * (r + a + LANE_MARGIN);
    let end = goal - dir * (r + a);
    let heading = DVec2::X;
    if [pre, end]
        .iter()
        .any(|&p| arm_clearance(scene, p, heading) < 0.0)
    {
        return None;
    }
    let out = outside_x(scene);
    Some(Action {
        grasp: None,
        primitive: Primitive::Straight,
        radius: None,
        objects: vec![blocker],
        direction: None,
        waypoints: vec![DVec2::new(out, pre.y), pre, end, DVec2::new(out, end.y)],
        heading,
    })
}
