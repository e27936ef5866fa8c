//! Whether the trials a plan fails under noise in 3D are ones its 2D model
//! fails too: each plan is made as `phpush bench` makes it (5 mm of pose
//! and actuation noise, seed 0), and each of its 10 trials is executed with
//! the same draws in 3D (the evaluator) and in rapier2d (the CPU backend's
//! model). A failure both share is one the planner's own model predicts on
//! that draw, so its particles can see it; one only 3D has is the model
//! gap. `cargo bench --bench noise_gap` (dense tier, `phis+` and `phim`,
//! about 2 min on 2 cores); `NOISE_GAP_FOLDERS` and `NOISE_GAP_PLANNERS`
//! (comma-separated) pick others.
use rayon::prelude::*;

use phpush::execute::{ExecuteParams, Execution, execute};
use phpush::planner::{PlanSettings, planner_by_name};
use phpush::region::path_region;
use phpush::scene::{Scene, load_scene, scene_files};
use phpush::sim::{Rapier3dSim, RapierSim};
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
        }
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
                max_target_shift: settings.max_target_shift,
            };
            let three = execute(scene, &plan.actions, &Rapier3dSim::default(), &params);
            let two = execute(scene, &plan.actions, &RapierSim::default(), &params);
            Pair {
                ok_3d: three.success,
                ok_2d: two.success,
                depth_3d: depth_in_region(scene, &three),
            }
        })
        .collect()
}

/// For an episode that ended with an obstacle in Π(X): how far inside the
/// band the deepest one lies (mm).
fn depth_in_region(scene: &Scene, e: &Execution) -> Option<f64> {
    if e.failure.as_deref() != Some("the path region is not empty") {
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
