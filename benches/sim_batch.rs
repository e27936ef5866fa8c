//! Simulator throughput: batches of 1, 64, 1,024 and 8,192 root candidate
//! pushes from the suite, on rapier2d and on the WGSL kernel (any adapter,
//! lavapipe included; the GPU rows are skipped when wgpu finds none).
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use phpush::planner::root_candidates;
use phpush::scene::{Scene, load_scene, scene_files};
use phpush::sim::gpu::AdapterChoice;
use phpush::sim::{GpuSim, Job, Outcome, PhysicsParams, QuasiStaticSim, RapierSim, Simulator};

fn suite() -> Vec<Scene> {
    scene_files(&["scenes".into()])
        .expect("scenes/")
        .iter()
        .map(|f| load_scene(f).expect("valid scene"))
        .collect()
}

fn sim_batch(c: &mut Criterion) {
    let scenes = suite();
    let pool = root_candidates(&scenes);
    let mut backends: Vec<(&str, Box<dyn Simulator>)> =
        vec![("cpu", Box::new(RapierSim::new(PhysicsParams::default())))];
    match GpuSim::new(PhysicsParams::default(), AdapterChoice::Any) {
        Ok(g) => backends.push(("gpu", Box::new(g))),
        Err(e) => eprintln!("no GPU rows: {e}"),
    }
    let mut group = c.benchmark_group("sim_batch");
    group.sample_size(10);
    for n in [1usize, 64, 1024, 8192] {
        let jobs: Vec<Job> = pool.iter().cycle().take(n).map(|c| c.job()).collect();
        group.throughput(Throughput::Elements(n as u64));
        for (name, sim) in &backends {
            group.bench_with_input(BenchmarkId::new(*name, n), &jobs, |b, jobs| {
                b.iter(|| sim.run(jobs).expect("rollouts"))
            });
        }
    }
    group.finish();
}

/// The host's check of a batch's end states (`Outcome::from_states`, f64),
/// which the GPU backend runs on every kernel result: on a fast GPU it costs
/// about as much per rollout as the kernel does.
fn host_check(c: &mut Criterion) {
    let scenes = suite();
    let pool = root_candidates(&scenes);
    let n = 8192;
    let jobs: Vec<Job> = pool.iter().cycle().take(n).map(|c| c.job()).collect();
    let ends: Vec<_> = QuasiStaticSim::default()
        .run(&jobs[..pool.len()])
        .expect("rollouts")
        .into_iter()
        .map(|o| o.end)
        .collect();
    let mut group = c.benchmark_group("host_check");
    group.throughput(Throughput::Elements(n as u64));
    group.bench_function("from_states_8192", |b| {
        b.iter(|| {
            jobs.iter()
                .zip(ends.iter().cycle())
                .map(|(j, e)| Outcome::from_states(j, e.clone(), 0))
                .filter(|o| o.broke_rule())
                .count()
        })
    });
    group.finish();
}

criterion_group!(benches, sim_batch, host_check);
criterion_main!(benches);
