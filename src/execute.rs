//! Executing a plan on an evaluator (the 3D reference physics, or rapier2d),
//! with optional seeded pose and actuation noise, and judging the episode as
//! DESIGN.md defines it.

use glam::DVec2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::planner::Action;
use crate::planner::PlanSettings;
use crate::reach::{reach_is_clear, reach_path};
use crate::region::path_region;
use crate::scene::{Config, Scene};
use crate::sim::{Evaluator, Job, Outcome, polyline_length};
use crate::walls::outside_x;

/// Noise and thresholds of one execution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExecuteParams {
    /// Standard deviation of each cylinder's initial x and y (m).
    pub pose_noise: f64,
    /// Standard deviation of each in-shelf arm waypoint's x and y (m).
    pub actuation_noise: f64,
    /// Seed of both noises.
    pub seed: u64,
    /// Largest allowed target displacement (m).
    pub max_target_shift: f64,
}

impl Default for ExecuteParams {
    fn default() -> Self {
        ExecuteParams {
            pose_noise: 0.0,
            actuation_noise: 0.0,
            seed: 0,
            max_target_shift: PlanSettings::default().max_target_shift,
        }
    }
}

/// What happened when a plan was replayed.
#[derive(Clone, Debug)]
pub struct Execution {
    /// The episode met every condition of success.
    pub success: bool,
    /// The configuration after each executed push.
    pub states: Vec<Config>,
    /// What each executed push did (jams, stalls, topples among it).
    pub outcomes: Vec<Outcome>,
    /// Which evaluator judged it (`"2d"` or `"3d"`).
    pub evaluator: &'static str,
    /// Arm path length / speed, including the final reach (s).
    pub execution_time: f64,
    /// Why the episode failed, if it did.
    pub failure: Option<String>,
}

/// Replays `actions` on `sim` and judges the episode.
pub fn execute(
    scene: &Scene,
    actions: &[Action],
    sim: &dyn Evaluator,
    p: &ExecuteParams,
) -> Execution {
    let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
    let mut cfg = scene.config();
    jitter(
        &mut rng,
        p.pose_noise,
        std::iter::once(&mut cfg.target).chain(&mut cfg.obstacles),
    );
    let start_target = cfg.target;
    let mut at = crate::planner::home_of(scene);
    let mut length = 0.0;
    let mut states = Vec::new();
    let mut outcomes = Vec::new();
    let mut failure = None;
    for a in actions {
        let mut path = a.waypoints.clone();
        let inside = path.iter_mut().filter(|w| w.x > outside_x(scene));
        jitter(&mut rng, p.actuation_noise, inside);
        let job = Job {
            scene,
            start: &cfg,
            path: &path,
            heading: a.heading,
        };
        let out = sim.replay(&job);
        length += a.path_length(at);
        at = a.end(at);
        cfg = out.end.clone();
        states.push(cfg.clone());
        let broke = out.failure();
        outcomes.push(out);
        if let Some(why) = broke {
            failure = Some(why.to_string());
            break;
        }
    }
    let reach = reach_path(scene, &cfg);
    length += at.distance(reach[0]) + polyline_length(&reach);
    if failure.is_none() {
        failure = if !path_region(scene, &cfg).obstacles.is_empty() {
            Some("the path region is not empty".into())
        } else if !reach_is_clear(scene, &cfg) {
            Some("the straight reach collides".into())
        } else if cfg.target.distance(start_target) > p.max_target_shift {
            Some("the target moved too far".into())
        } else {
            None
        };
    }
    Execution {
        success: failure.is_none(),
        states,
        outcomes,
        evaluator: sim.name(),
        execution_time: length / scene.arm.speed,
        failure,
    }
}

fn jitter<'a>(rng: &mut ChaCha8Rng, sigma: f64, points: impl Iterator<Item = &'a mut DVec2>) {
    let Ok(normal) = Normal::new(0.0, sigma) else {
        return;
    };
    if sigma <= 0.0 {
        return;
    }
    for p in points {
        *p += DVec2::new(normal.sample(rng), normal.sample(rng));
    }
}
