//! Whether the trials a plan fails under noise in 3D are ones its 2D model
//! fails too: each plan is made as `phpush bench` makes it (5 mm of pose
//! and actuation noise, seed 0), and each of its 10 trials is executed with
//! the same draws in 3D (the evaluator) and in rapier2d (the CPU backend's
//! model). A failure both share is one the planner's own model predicts on
//! that draw, so its particles can see it; one only 3D has is the model
//! gap. A second table says why the 3D trials failed: where the arm
//! first stalled (on its way into the shelf or in the sweep), and whether
//! the lane it stalled in held a cylinder besides the group it aimed at.
//! `cargo bench --bench noise_gap` (dense tier, `phis+` and `phim`, about
//! 2 min on 2 cores); `NOISE_GAP_FOLDERS` and `NOISE_GAP_PLANNERS`
//! (comma-separated) pick others.
use glam::DVec2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use phpush::execute::{ExecuteParams, Execution, execute};
use phpush::planner::{Action, PlanSettings, planner_by_name};
use phpush::region::path_region;
use phpush::rules::Failure;
use phpush::scene::{Config, Scene, load_scene, scene_files};
use phpush::sim::PhysicsDraw;
use phpush::sim::{Evaluator, Job, Rapier3dSim, RapierSim};
use phpush::uncertainty::{NoiseSeeds, Stream, Uncertainty};

/// σ_p = σ_a (m), as in the BENCHMARKS noise runs.
const SIGMA: f64 = 0.005;
/// Trials a plan, as in those runs.
const TRIALS: u64 = 10;

/// One trial in both worlds.
struct Pair {
    ok_3d: bool,
    ok_2d: bool,
    /// How deep (mm) the deepest obstacle left in Π(X) lies inside it in 3D.
    depth_3d: Option<f64>,
    /// Why the 3D trial failed.
    cause: Option<Cause>,
}

/// Why a trial failed in 3D, by its first stall or its failure.
#[derive(Clone, Copy, PartialEq)]
enum Cause {
    /// The arm first stalled on its way into the shelf along the lane;
    /// `true` when the lane held a cylinder besides the group aimed at.
    StalledIn(bool),
    /// The arm first stalled while sweeping (or retracting).
    StalledSweeping,
    /// No stall; the arm touched a wall.
    Wall,
    /// No stall; obstacles stayed in Π(X), `true` when one of them is
    /// among those the plan aimed at.
    Left(bool),
    /// Anything else (a fall, the target moved, the reach collides).
    Other,
}

fn main() {
    let list = |k: &str, d: &str| -> Vec<String> {
        std::env::var(k)
            .unwrap_or_else(|_| d.into())
            .split(',')
            .map(str::to_string)
            .collect()
    };
    println!(
        "| folder | planner | trials | success in 3D | in 2D, same draws | both fail | only 3D fails | only 2D fails | median depth in Π(X) of 3D's path-region failures (mm) |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|");
    let mut causes = Vec::new();
    for folder in list("NOISE_GAP_FOLDERS", "scenes/dense") {
        let files = scene_files(&[folder.clone().into()]).expect("a scene folder");
        let scenes: Vec<(String, Scene)> = files
            .iter()
            .map(|f| {
                (
                    f.display().to_string(),
                    load_scene(f).expect("a valid scene"),
                )
            })
            .collect();
        for name in list("NOISE_GAP_PLANNERS", "phis+,phim") {
            let pairs: Vec<Pair> = scenes
                .par_iter()
                .flat_map_iter(|(file, scene)| trials(file, scene, &name))
                .collect();
            report(&folder, &name, &pairs);
            causes.push(cause_row(&folder, &name, &pairs));
        }
    }
    println!();
    println!(
        "| folder | planner | trials failed in 3D | first stall on the way in | of which the lane held another cylinder | first stall in the sweep | no stall: touched a wall | no stall: an aimed obstacle left in Π(X) | no stall: only others left | other |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for row in causes {
        println!("{row}");
    }
}

/// Plans `scene` with `planner` as `phpush bench` does under noise, and runs
/// its trials in both worlds.
fn trials(file: &str, scene: &Scene, planner: &str) -> Vec<Pair> {
    let noise = Uncertainty::new(SIGMA, SIGMA).expect("a valid noise");
    let settings = PlanSettings {
        uncertainty: noise,
        ..PlanSettings::default()
    };
    let p = planner_by_name(planner).expect("a known planner");
    let plan = p
        .plan(scene, &RapierSim::default(), &settings)
        .expect("a plan");
    let seeds = NoiseSeeds::new(settings.seed, file, p.name());
    (0..TRIALS)
        .map(|k| {
            let params = ExecuteParams {
                noise,
                seed: seeds.seed(Stream::Execution, k),
                rules: settings.rules,
            };
            let three = execute(scene, &plan.actions, &Rapier3dSim::default(), &params);
            let two = execute(scene, &plan.actions, &RapierSim::default(), &params);
            Pair {
                ok_3d: three.success,
                ok_2d: two.success,
                depth_3d: depth_in_region(scene, &three),
                cause: (!three.success).then(|| cause(scene, &plan.actions, &params, &three)),
            }
        })
        .collect()
}

/// Why the 3D episode `e` of `actions` failed. The executor's draws are
/// made again from its seed, in its order (the world, then each push's
/// path), so each stalled push is replayed on the path the arm was given,
/// one waypoint more at a time, to find the segment it stalled in.
fn cause(scene: &Scene, actions: &[Action], params: &ExecuteParams, e: &Execution) -> Cause {
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let mut before = params.noise.sample_config(scene, &scene.config(), &mut rng);
    let sim = Rapier3dSim::default();
    for (k, (a, out)) in actions.iter().zip(&e.outcomes).enumerate() {
        let path = params.noise.sample_path(&a.waypoints, &mut rng);
        if out.stalled {
            let stalls = |n: usize| {
                let job = Job {
                    scene,
                    start: &before,
                    path: &path[..n],
                    heading: a.heading,
                    physics: PhysicsDraw::NOMINAL,
                    grasp: None,
                };
                sim.replay(&job).stalled
            };
            // The whole path must stall again, or these are not the
            // executor's draws (its draw order changed).
            assert!(
                stalls(path.len()),
                "noise_gap no longer draws as the executor does"
            );
            // Waypoints: home, the lane outside, inserted, swept, retracted;
            // the first two lie outside the shelf.
            return if stalls(3.min(path.len())) {
                Cause::StalledIn(lane_holds_another(scene, &before, a))
            } else {
                Cause::StalledSweeping
            };
        }
        before = e.states[k].clone();
    }
    match e.failure {
        Some(Failure::ArmHitWall) => Cause::Wall,
        Some(Failure::RegionNotEmpty) => {
            // `before` is now the final state.
            let aimed = path_region(scene, &before)
                .obstacles
                .iter()
                .any(|i| actions.iter().any(|a| a.objects.contains(i)));
            Cause::Left(aimed)
        }
        _ => Cause::Other,
    }
}

/// Whether a cylinder of `config` other than those `a` aims at lies in the
/// strip its arm sweeps on the way in (within a + r of the lane, short of
/// the insertion depth): one the arm pushes ahead of it along the lane.
fn lane_holds_another(scene: &Scene, config: &Config, a: &Action) -> bool {
    let (Some(&out), Some(&tip)) = (a.waypoints.get(1), a.waypoints.get(2)) else {
        return false;
    };
    let along = (tip - out).normalize_or_zero();
    let reach = scene.arm.radius + scene.object_radius;
    config.obstacles.iter().enumerate().any(|(i, &c)| {
        let d: DVec2 = c - out;
        let t = d.dot(along);
        !a.objects.contains(&i)
            && t > 0.0
            && t < (tip - out).length()
            && d.perp_dot(along).abs() < reach
    })
}

/// The cause table's row.
fn cause_row(folder: &str, planner: &str, pairs: &[Pair]) -> String {
    let count = |f: &dyn Fn(Cause) -> bool| pairs.iter().filter(|p| p.cause.is_some_and(f)).count();
    format!(
        "| {folder} | {planner} | {} | {} | {} | {} | {} | {} | {} | {} |",
        count(&|_| true),
        count(&|c| matches!(c, Cause::StalledIn(_))),
        count(&|c| c == Cause::StalledIn(true)),
        count(&|c| c == Cause::StalledSweeping),
        count(&|c| c == Cause::Wall),
        count(&|c| c == Cause::Left(true)),
        count(&|c| c == Cause::Left(false)),
        count(&|c| c == Cause::Other),
    )
}

/// For an episode that ended with an obstacle in Π(X): how far inside the
/// band the deepest one lies (mm).
fn depth_in_region(scene: &Scene, e: &Execution) -> Option<f64> {
    if e.failure != Some(Failure::RegionNotEmpty) {
        return None;
    }
    let end = e.states.last()?;
    let region = path_region(scene, end);
    region
        .obstacles
        .iter()
        .map(|&i| {
            let y = region.frame.to_local(end.obstacles[i]).y;
            (y - region.band.min.y).min(region.band.max.y - y) * 1000.0
        })
        .reduce(f64::max)
}

fn report(folder: &str, planner: &str, pairs: &[Pair]) {
    let n = pairs.len().max(1) as f64;
    let count = |f: fn(&Pair) -> bool| pairs.iter().filter(|p| f(p)).count();
    let pct = |k: usize| format!("{:.0}%", 100.0 * k as f64 / n);
    let mut depths: Vec<f64> = pairs.iter().filter_map(|p| p.depth_3d).collect();
    depths.sort_by(f64::total_cmp);
    let median = depths
        .get(depths.len() / 2)
        .map_or("–".into(), |d| format!("{d:.1} (of {})", depths.len()));
    println!(
        "| {folder} | {planner} | {} | {} | {} | {} | {} | {} | {median} |",
        pairs.len(),
        pct(count(|p| p.ok_3d)),
        pct(count(|p| p.ok_2d)),
        count(|p| !p.ok_3d && !p.ok_2d),
        count(|p| !p.ok_3d && p.ok_2d),
        count(|p| p.ok_3d && !p.ok_2d),
    );
}
