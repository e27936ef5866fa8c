use std::time::Instant;
use phpush::planner::root_candidate_jobs;
use phpush::scene::{load_scene, scene_files};
use phpush::sim::{PhysicsParams, QuasiStaticSim, Simulator, GpuSim, gpu::AdapterChoice};
fn main() {
    let scenes: Vec<_> = scene_files(&["scenes".into()]).unwrap().iter().map(|f| load_scene(f).unwrap()).collect();
    let jobs: Vec<_> = root_candidate_jobs(&scenes).into_iter().cycle().take(1024).collect();
    for it in [0u32, 1, 2, 4] {
        let p = PhysicsParams { iterations: it, ..Default::default() };
        let q = QuasiStaticSim { params: p };
        let t = Instant::now(); q.run(&jobs).unwrap(); let tq = t.elapsed();
        let g = GpuSim::new(p, AdapterChoice::Any).unwrap();
        g.run(&jobs).unwrap();
        let t = Instant::now(); g.run(&jobs).unwrap(); let tg = t.elapsed();
        println!("iters {it}: cpu-ref {:?} gpu {:?}", tq, tg);
    }
}
