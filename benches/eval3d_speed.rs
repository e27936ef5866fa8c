//! The 3D evaluator's speed against real time: every root candidate push of
//! the suite replayed on one thread, simulated arm time over wall time.
//! `cargo bench --bench eval3d_speed`
use std::time::Instant;

use phpush::scene::{load_scene, scene_files};
use phpush::sim::{Rapier3dSim, polyline_length};

fn main() {
    let scenes: Vec<_> = scene_files(&["scenes".into()])
        .expect("scenes/")
        .iter()
        .map(|f| load_scene(f).expect("a bundled scene"))
        .collect();
    let candidates = phpush::planner::root_candidates(&scenes);
    let sim = Rapier3dSim::default();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a thread pool");
    let mut ratios = Vec::new();
    let (mut arm_s, mut wall_s) = (0.0, 0.0);
    pool.install(|| {
        for c in &candidates {
            let job = c.job();
            let t = Instant::now();
            let _ = sim.rollout(&job);
            let wall = t.elapsed().as_secs_f64();
            let arm = polyline_length(job.path) / job.scene.arm.speed;
            ratios.push(arm / wall);
            arm_s += arm;
            wall_s += wall;
        }
    });
    ratios.sort_by(f64::total_cmp);
    println!(
        "{} pushes on one thread: {:.0} s of arm time in {:.2} s of wall time, {:.0}x real time overall, median push {:.0}x, slowest push {:.0}x",
        candidates.len(),
        arm_s,
        wall_s,
        arm_s / wall_s,
        ratios[ratios.len() / 2],
        ratios[0]
    );
}
