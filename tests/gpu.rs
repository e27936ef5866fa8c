//! The WGSL kernel: validated by naga with no adapter, host structs that match
//! it, and on a real adapter (lavapipe in CI) the same answers as the exact
//! CPU copy of the model.
use phpush::analysis::{Analysis, TopologyParams};
use phpush::planner::{PrimitiveSet, candidate_actions};
use phpush::scene::{Scene, load_scene, scene_files};
use phpush::sim::gpu::{AdapterChoice, GpuJob, GpuParams, GpuResult, PUSH_SIM_WGSL};
use phpush::sim::{GpuSim, Job, PhysicsParams, QuasiStaticSim, Simulator};

#[test]
fn shader_parses_and_validates_with_naga() {
    let module = naga::front::wgsl::parse_str(PUSH_SIM_WGSL).expect("WGSL parses");
    let mut v = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    );
    v.validate(&module).expect("WGSL validates");
}

#[test]
fn host_structs_match_the_wgsl_layout() {
    let module = naga::front::wgsl::parse_str(PUSH_SIM_WGSL).unwrap();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let size = |name: &str| {
        let (h, _) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap();
        (
            layouter[h].size as usize,
            layouter[h].alignment.round_up(1) as usize,
        )
    };
    assert_eq!(
        size("Params"),
        (
            std::mem::size_of::<GpuParams>(),
            std::mem::align_of::<GpuParams>()
        )
    );
    assert_eq!(
        size("JobDesc"),
        (
            std::mem::size_of::<GpuJob>(),
            std::mem::align_of::<GpuJob>()
        )
    );
    assert_eq!(
        size("JobResult"),
        (
            std::mem::size_of::<GpuResult>(),
            std::mem::align_of::<GpuResult>()
        )
    );
}

/// The GPU simulator on any adapter, or `None` (with the reason printed) when
/// there is none and PHPUSH_REQUIRE_GPU is not set.
fn gpu() -> Option<GpuSim> {
    match GpuSim::new(PhysicsParams::default(), AdapterChoice::Any) {
        Ok(g) => Some(g),
        Err(e) if std::env::var("PHPUSH_REQUIRE_GPU").as_deref() != Ok("1") => {
            println!("skipping GPU test: {e}");
            None
        }
        Err(e) => panic!("PHPUSH_REQUIRE_GPU=1 but: {e}"),
    }
}

pub fn suite() -> Vec<Scene> {
    scene_files(&["scenes".into()])
        .unwrap()
        .iter()
        .map(|f| load_scene(f).unwrap())
        .collect()
}

/// Every candidate push (plus set) at the root of every scene.
pub fn root_jobs(scenes: &[Scene]) -> Vec<Job<'_>> {
    let params = TopologyParams::default();
    scenes
        .iter()
        .flat_map(|s| {
            let cfg = s.config();
            let an = Analysis::new(s, &cfg, &params);
            candidate_actions(s, &cfg, &an, PrimitiveSet::Plus)
                .into_iter()
                .map(move |a| a.job(s, &cfg))
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn kernel_matches_the_exact_cpu_copy_within_0_1_mm() {
    let Some(gpu) = gpu() else { return };
    let scenes = suite();
    let jobs = root_jobs(&scenes);
    let want = QuasiStaticSim::default().run(&jobs).unwrap();
    let got = gpu.run(&jobs).unwrap();
    assert_eq!(got.len(), jobs.len());
    let mut worst = 0.0f64;
    for (g, w) in got.iter().zip(&want) {
        for (a, b) in std::iter::once((&g.end.target, &w.end.target))
            .chain(g.end.obstacles.iter().zip(&w.end.obstacles))
        {
            worst = worst.max(a.distance(*b));
        }
        assert_eq!(
            (g.left_shelf, g.arm_hit_wall, g.non_finite),
            (w.left_shelf, w.arm_hit_wall, w.non_finite)
        );
        assert_eq!(g.substeps, w.substeps);
    }
    println!(
        "{} jobs on {}: worst disc difference {:.2e} m",
        jobs.len(),
        gpu.info().adapter,
        worst
    );
    assert!(worst <= 1e-4, "worst difference {worst} m");
}

#[test]
fn batches_larger_than_before_grow_the_buffers_and_repeat_exactly() {
    let Some(gpu) = gpu() else { return };
    let scenes = suite();
    let jobs = root_jobs(&scenes);
    let small = gpu.run(&jobs[..3]).unwrap();
    let big = gpu.run(&jobs).unwrap();
    let again = gpu.run(&jobs[..3]).unwrap();
    assert_eq!(small, again);
    assert_eq!(&big[..3], &small[..]);
    assert!(gpu.run(&[]).unwrap().is_empty());
}
