//! The WGSL kernel: validated by naga with no adapter, host structs that match
//! it, and on a real adapter (lavapipe in CI) the same answers as the exact
//! CPU copy of the model, agreement with rapier, planning parity end to end,
//! backend choice and the CPU fallback on a lost device.
#![cfg(feature = "gpu")]
use crate::common;

use common::suite;
use phpush::scene::{Scene, load_scene, scene_files};
use phpush::sim::PhysicsDraw;
use phpush::sim::gpu::{AdapterChoice, GpuJob, GpuParams, GpuResult, PUSH_SIM_WGSL};
use phpush::sim::{GpuSim, Job, PhysicsParams, QuasiStaticSim, Simulator};

#[test]
fn shader_parses_and_validates_with_naga() {
    let _serial = serial();
    let module = naga::front::wgsl::parse_str(PUSH_SIM_WGSL).expect("WGSL parses");
    let mut v = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    );
    v.validate(&module).expect("WGSL validates");
}

#[test]
fn host_structs_match_the_wgsl_layout() {
    let _serial = serial();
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

/// Held by every GPU test: lavapipe spreads each dispatch over every core,
/// so GPU tests run one at a time (run side by side they took no less
/// time), and the time-limit test, which calibrates on one search and then
/// times another, is not skewed by another's dispatches in between.
fn serial() -> std::sync::MutexGuard<'static, ()> {
    static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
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

/// The most a disc may end apart on the kernel and on its exact CPU copy:
/// nothing on a software adapter (llvmpipe computes in the copy's order, in
/// IEEE f32), 0.1 mm on a hardware GPU, whose driver may fuse a*b+c (SPIR-V
/// allows it).
fn copy_tolerance(gpu: &GpuSim) -> f64 {
    if gpu.device_type() == wgpu::DeviceType::Cpu {
        0.0
    } else {
        1e-4
    }
}

/// How far apart two rollouts of the same job leave their furthest disc (m).
fn end_difference(g: &phpush::sim::Outcome, w: &phpush::sim::Outcome) -> f64 {
    g.end.furthest_from(&w.end)
}

/// The kernel with its default workgroups on [`common::suite_jobs`], run
/// once for the tests that compare it with something else.
fn suite_on_gpu(gpu: &GpuSim) -> &'static [phpush::sim::Outcome] {
    static ON_GPU: std::sync::OnceLock<Vec<phpush::sim::Outcome>> = std::sync::OnceLock::new();
    ON_GPU.get_or_init(|| gpu.run(&common::suite_jobs()).unwrap())
}

fn jobs_of<'a>(candidates: &'a [phpush::planner::Candidate]) -> Vec<Job<'a>> {
    candidates.iter().map(|c| c.job()).collect()
}

#[test]
fn kernel_matches_the_exact_cpu_copy_on_the_suite() {
    let _serial = serial();
    let Some(gpu) = gpu() else { return };
    let jobs = common::suite_jobs();
    assert!(jobs.iter().all(|j| gpu.runs_on_device(j)));
    let want = common::suite_exact();
    let got = gpu.run(&jobs).unwrap();
    // The kernel ran every suite job to its end.
    assert_eq!(gpu.cpu_copy_jobs(), 0);
    let jams = got.iter().filter(|o| o.jammed).count();
    assert!(jams > 0, "the suite's candidates include jams");
    assert_eq!(got.len(), jobs.len());
    // A hardware driver may fuse a*b+c (SPIR-V allows it), which can move the
    // count of skipped contact-free substeps, floor(gap / step), by one at a
    // boundary. lavapipe does not, so there the counts must match exactly.
    let software = gpu.device_type() == wgpu::DeviceType::Cpu;
    let slack = if software { 0 } else { 2 };
    let mut worst = 0.0f64;
    let mut other_counts = 0;
    for (g, w) in got.iter().zip(want) {
        for (a, b) in std::iter::once((&g.end.target, &w.end.target))
            .chain(g.end.obstacles.iter().zip(&w.end.obstacles))
        {
            worst = worst.max(a.distance(*b));
        }
        assert_eq!(
            (g.left_shelf, g.arm_hit_wall, g.non_finite, g.jammed),
            (w.left_shelf, w.arm_hit_wall, w.non_finite, w.jammed)
        );
        assert!(
            g.substeps.abs_diff(w.substeps) <= slack,
            "substeps {} vs {}",
            g.substeps,
            w.substeps
        );
        assert!(g.executed_substeps.abs_diff(w.executed_substeps) <= slack);
        assert!(g.executed_substeps <= g.substeps);
        other_counts += usize::from(g.substeps != w.substeps);
    }
    println!(
        "{} jobs on {} ({} jammed): worst disc difference {:.2e} m, {} substep counts differ",
        jobs.len(),
        gpu.info().adapter,
        jams,
        worst,
        other_counts
    );
    assert!(worst <= copy_tolerance(&gpu), "worst difference {worst} m");
}

#[test]
fn batches_larger_than_before_grow_the_buffers_and_repeat_exactly() {
    let _serial = serial();
    let Some(gpu) = gpu() else { return };
    let jobs = common::suite_jobs();
    let small = gpu.run(&jobs[..3]).unwrap();
    let big = gpu.run(&jobs[..400]).unwrap();
    let again = gpu.run(&jobs[..3]).unwrap();
    assert_eq!(small, again);
    assert_eq!(&big[..3], &small[..]);
    assert!(gpu.run(&[]).unwrap().is_empty());
}

#[test]
fn kernel_agrees_with_rapier_on_which_obstacles_leave_the_region() {
    let _serial = serial();
    let Some(gpu) = gpu() else { return };
    let jobs = common::suite_jobs();
    let g = suite_on_gpu(&gpu);
    let r = common::suite_rapier();
    let (mut agree, mut diff, mut count) = (0usize, 0.0f64, 0usize);
    for (job, (a, b)) in jobs.iter().zip(g.iter().zip(r)) {
        let region = phpush::region::path_region(job.scene, job.start);
        let out = |c: &phpush::scene::Config| -> Vec<bool> {
            region
                .obstacles
                .iter()
                .map(|&i| !region.contains(c.obstacles[i]))
                .collect()
        };
        agree += usize::from(out(&a.end) == out(&b.end));
        for (x, y) in a.end.obstacles.iter().zip(&b.end.obstacles) {
            diff += x.distance(*y);
            count += 1;
        }
    }
    let rate = agree as f64 / jobs.len() as f64;
    let same_jam = g
        .iter()
        .zip(r)
        .filter(|(a, b)| a.jammed == b.jammed)
        .count();
    let jam_rate = same_jam as f64 / jobs.len() as f64;
    println!(
        "kernel vs rapier over {} root pushes: {:.1}% agree on which obstacles end outside Π, mean position difference {:.1} mm; {:.1}% the same jam flag",
        jobs.len(),
        100.0 * rate,
        1e3 * diff / count as f64,
        100.0 * jam_rate
    );
    assert!(rate >= 0.9, "agreement {rate}");
    assert!(jam_rate >= 0.9, "jam flags agree on {jam_rate}");
}

#[test]
fn phis_planned_on_the_gpu_succeeds_in_3d_like_phis_planned_on_the_cpu() {
    let _serial = serial();
    use phpush::execute::{ExecuteParams, execute};
    use phpush::planner::{PlanSettings, planner_by_name};
    let Some(gpu) = gpu() else { return };
    let scenes: Vec<Scene> = scene_files(&["scenes/papallas".into()])
        .unwrap()
        .iter()
        .map(|f| load_scene(f).unwrap())
        .collect();
    let rapier = phpush::sim::RapierSim::default();
    // Judged by the reference physics: the kernel and rapier2d are two
    // planning models of it.
    let reference = phpush::sim::Rapier3dSim::default();
    let successes = |sim: &dyn Simulator| {
        let phis = planner_by_name("phis+").unwrap();
        scenes
            .iter()
            .filter(|s| {
                let plan = phis.plan(s, sim, &PlanSettings::default()).unwrap();
                execute(s, &plan.actions, &reference, &ExecuteParams::default()).success
            })
            .count()
    };
    let (on_gpu, on_cpu) = (successes(&gpu), successes(&rapier));
    println!(
        "papallas, PHIS+ executed in 3D: planned on the GPU {on_gpu}/10, on the CPU {on_cpu}/10"
    );
    assert!(
        on_gpu + 1 >= on_cpu,
        "GPU-planned {on_gpu}/10 vs CPU-planned {on_cpu}/10"
    );
}

#[test]
fn backend_choice_follows_the_design() {
    let _serial = serial();
    use phpush::backend::{BackendChoice, select};
    let cpu = select(BackendChoice::Cpu, PhysicsParams::default()).unwrap();
    assert_eq!(cpu.info.kind.as_str(), "cpu");
    let auto = select(BackendChoice::Auto, PhysicsParams::default()).unwrap();
    assert!(!auto.info.reason.is_empty());
    let hardware = phpush::sim::gpu::list_adapters()
        .iter()
        .any(|a| a.device_type != wgpu::DeviceType::Cpu);
    assert_eq!(
        auto.is_gpu(),
        hardware,
        "auto chose {} because {}",
        auto.info.kind,
        auto.info.reason
    );
    if gpu().is_some() {
        let forced = select(BackendChoice::Gpu, PhysicsParams::default()).unwrap();
        assert!(forced.is_gpu());
    }
}

#[test]
fn a_lost_device_falls_back_to_the_cpu_with_the_same_model() {
    let _serial = serial();
    use phpush::backend::Fallback;
    let Some(gpu) = gpu() else { return };
    let scenes = suite();
    let candidates = phpush::planner::root_candidates(&scenes[..5]);
    let jobs = jobs_of(&candidates);
    let want = QuasiStaticSim::default().run(&jobs).unwrap();
    gpu.inject_device_loss();
    assert!(gpu.run(&jobs).unwrap_err().to_string().contains("lost"));
    let fb = Fallback::new(gpu, PhysicsParams::default());
    let got = fb.run(&jobs).unwrap();
    assert!(fb.fell_back());
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g.end, w.end);
    }
}

#[test]
fn batches_beyond_a_dispatch_are_split_with_the_same_results() {
    let _serial = serial();
    let Some(gpu) = gpu() else { return };
    // 300 jobs in dispatches of 7: 43 dispatches, the last one short.
    let jobs = &common::suite_jobs()[..300];
    let whole = &suite_on_gpu(&gpu)[..300];
    gpu.limit_jobs_per_dispatch(7);
    let split = gpu.run(jobs).unwrap();
    assert_eq!(whole, &split[..]);
}

#[test]
fn more_than_65535_jobs_use_a_2d_dispatch_and_keep_their_order() {
    let _serial = serial();
    use glam::DVec2;
    let Some(gpu) = gpu() else { return };
    let scene = load_scene("scenes/fig1/fig1.json".as_ref()).unwrap();
    // A one-waypoint path moves nothing, so job k must come back exactly as sent.
    let starts: Vec<_> = (0..70_000)
        .map(|k| {
            let mut start = scene.config();
            start.target.x = 0.3 + (k % 1000) as f64 * 1e-4;
            start.obstacles[0].y = 0.2 + (k / 1000) as f64 * 1e-3;
            start
        })
        .collect();
    let path = [DVec2::new(-0.05, 0.29)];
    let jobs: Vec<Job> = starts
        .iter()
        .map(|start| Job {
            scene: &scene,
            start,
            path: &path,
            heading: DVec2::X,
            physics: PhysicsDraw::NOMINAL,
            grasp: None,
        })
        .collect();
    let out = gpu.run(&jobs).unwrap();
    assert_eq!(out.len(), jobs.len());
    for (j, o) in jobs.iter().zip(&out) {
        assert!((o.end.target - j.start.target).length() < 1e-6);
        assert!((o.end.obstacles[0] - j.start.obstacles[0]).length() < 1e-6);
    }
}

/// Seeded valid scenes of odd shapes: 5 cm to 3 m shelves, 2 mm to 8 cm
/// discs, up to 40 obstacles, plus crowds of 100 and 255 obstacles (a full
/// workgroup) and 300 (past it: the host runs those on the CPU copy).
fn odd_scenes() -> Vec<Scene> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let mut scenes = Vec::new();
    for k in 0..60 {
        let wanted = match k {
            0 => 100,
            1 => 255,
            2 => 300,
            _ => rng.random_range(0..40),
        };
        let crowd = wanted > 40;
        let (depth, width): (f64, f64) = if crowd {
            (3.0, 3.0)
        } else {
            (rng.random_range(0.05..3.0), rng.random_range(0.05..3.0))
        };
        let r: f64 = if crowd {
            0.03
        } else {
            rng.random_range(0.002f64..0.08)
                .min(depth / 4.0)
                .min(width / 4.0)
        };
        let mut at = || {
            [
                rng.random_range(r..depth - r),
                rng.random_range(r..width - r),
            ]
        };
        let target = at();
        let mut obstacles: Vec<[f64; 2]> = Vec::new();
        for _ in 0..20 * wanted {
            if obstacles.len() == wanted {
                break;
            }
            let p = at();
            let clear = |q: &[f64; 2]| (p[0] - q[0]).hypot(p[1] - q[1]) > 2.0 * r + 1e-6;
            if clear(&target) && obstacles.iter().all(clear) {
                obstacles.push(p);
            }
        }
        let arm = rng.random_range(0.002..0.06);
        let doc = serde_json::json!({
            "units": "m", "shelf": {"depth": depth, "width": width}, "object_radius": r,
            "target": target, "obstacles": obstacles,
            "arm": {"radius": arm, "gripper_width": 0.018, "speed": 0.1}
        });
        let text = serde_json::to_vec(&doc).unwrap();
        // A few draws are refused (a shelf narrower than the arm's corridor).
        if let Ok(s) = phpush::scene::parse_scene(&text, std::path::Path::new("odd.json")) {
            scenes.push(s);
        }
    }
    scenes
}

#[test]
fn kernel_matches_the_exact_cpu_copy_on_odd_scenes() {
    let _serial = serial();
    let Some(gpu) = gpu() else { return };
    let scenes = odd_scenes();
    for n in [100, 255, 300] {
        assert!(
            scenes.iter().any(|s| s.obstacles.len() == n),
            "a scene of {n}"
        );
    }
    let candidates = phpush::planner::root_candidates(&scenes);
    let jobs = jobs_of(&candidates);
    let want = QuasiStaticSim::default().run(&jobs).unwrap();
    let got = gpu.run(&jobs).unwrap();
    assert_eq!(got.len(), jobs.len());
    let mut worst = 0.0f64;
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g.end.obstacles.len(), w.end.obstacles.len());
        for (a, b) in std::iter::once((&g.end.target, &w.end.target))
            .chain(g.end.obstacles.iter().zip(&w.end.obstacles))
        {
            worst = worst.max(a.distance(*b));
        }
        assert_eq!((g.non_finite, g.jammed), (w.non_finite, w.jammed));
    }
    // The kernel itself must have run many of them, not only the CPU copy,
    // and some with more discs than a workgroup has invocations.
    let on_device = jobs.iter().filter(|j| gpu.runs_on_device(j)).count() - gpu.cpu_copy_jobs();
    let crowded = jobs
        .iter()
        .filter(|j| gpu.runs_on_device(j) && j.start.obstacles.len() >= 32)
        .count();
    println!(
        "{} odd scenes, {} jobs ({} on the device, {} of them of 33 discs or more) on {}: worst disc difference {:.2e} m",
        scenes.len(),
        jobs.len(),
        on_device,
        crowded,
        gpu.info().adapter,
        worst
    );
    assert!(
        on_device * 5 >= jobs.len() * 2,
        "{on_device} of {}",
        jobs.len()
    );
    assert!(crowded > 0);
    assert!(worst <= copy_tolerance(&gpu), "worst difference {worst} m");
}

/// Jobs the kernel pauses, at llvmpipe's loop limit or at a dispatch's
/// substep bound, go on in the next dispatch from where they paused, on the
/// device: the whole rollout must come out as the copy's own, to the bit and
/// the substep, and none may finish on the CPU copy. Some of the dense tier's
/// root pushes reach llvmpipe's limit; a bound of 5 substeps pauses most
/// jobs many times.
#[test]
fn paused_rollouts_go_on_on_the_device_exactly() {
    let _serial = serial();
    if gpu().is_none() {
        return;
    }
    let files = phpush::scene::scene_files(&[std::path::PathBuf::from("scenes/dense")]).unwrap();
    let scenes: Vec<Scene> = files
        .iter()
        .map(|f| phpush::scene::load_scene(f).unwrap())
        .collect();
    let candidates = phpush::planner::root_candidates(&scenes);
    let jobs = jobs_of(&candidates);
    let want = QuasiStaticSim::default().run(&jobs).unwrap();
    for bound in [PhysicsParams::default().dispatch_substeps, 5] {
        let params = PhysicsParams {
            dispatch_substeps: bound,
            ..PhysicsParams::default()
        };
        let gpu = GpuSim::new(params, AdapterChoice::Any).unwrap();
        let got = gpu.run(&jobs).unwrap();
        let split = phpush::sim::Simulator::device_split(&gpu).unwrap();
        println!(
            "{} dense-tier jobs on {}, at most {bound} substeps a dispatch: {} resumes, {} jobs on the CPU copy",
            jobs.len(),
            gpu.info().adapter,
            gpu.resumes(),
            gpu.cpu_copy_jobs()
        );
        assert_eq!(gpu.cpu_copy_jobs(), 0);
        assert_eq!(split.cpu_copy, 0, "{split:?}");
        let software = gpu.device_type() == wgpu::DeviceType::Cpu;
        if software || bound == 5 {
            assert!(gpu.resumes() > 0, "no job paused at {bound} substeps");
        }
        // A hardware GPU may fuse a*b+c: there the kernel's own answers only
        // have to be within the copy's tolerance.
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            if !software {
                let worst = end_difference(g, w);
                assert!(worst <= copy_tolerance(&gpu), "job {k}: {worst} m");
                continue;
            }
            assert_eq!(g.end, w.end, "job {k}: end state");
            assert_eq!(
                (g.substeps, g.executed_substeps, g.jammed),
                (w.substeps, w.executed_substeps, w.jammed),
                "job {k}: substeps and jam"
            );
        }
    }
}

/// A seeded shelf of 60 obstacles in front of a deep target: PHIS+ needs
/// about a second of lavapipe to search it through.
fn dense_scene() -> Scene {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(100);
    let (r, d, w) = (0.03, 1.2, 0.8);
    let mut pts = vec![[1.15, 0.4]];
    while pts.len() < 61 {
        let p = [rng.random_range(r..d - 0.12), rng.random_range(r..w - r)];
        if pts
            .iter()
            .all(|q: &[f64; 2]| (p[0] - q[0]).hypot(p[1] - q[1]) >= 2.0 * r + 0.002)
        {
            pts.push(p);
        }
    }
    let doc = serde_json::json!({
        "units": "m", "shelf": {"depth": d, "width": w}, "object_radius": r,
        "target": pts[0], "obstacles": pts[1..]
    });
    phpush::scene::parse_scene(&serde_json::to_vec(&doc).unwrap(), "dense.json".as_ref()).unwrap()
}

#[test]
fn phis_on_the_gpu_keeps_its_time_limit() {
    let _serial = serial();
    use phpush::planner::{Budget, PlanSettings, planner_by_name};
    let Some(warm) = gpu() else { return };
    let scene = dense_scene();
    let settings = |time| PlanSettings {
        budget: Budget {
            time,
            max_nodes: usize::MAX,
            max_depth: 40,
        },
        uncertainty: phpush::uncertainty::Uncertainty::new(0.005, 0.005).unwrap(),
        robust: phpush::planner::RobustParams {
            particles: 2,
            ..Default::default()
        },
        ..PlanSettings::default()
    };
    // Robust PHIS, whose layers are the largest: phis+ now stops soon
    // after its first plan (branch and bound), in about as long as a fresh
    // simulator takes for its first layer, which no limit can cut.
    let phis = planner_by_name("rphis").unwrap();
    let free = phis
        .plan(
            &scene,
            &warm,
            &settings(std::time::Duration::from_secs(300)),
        )
        .unwrap();
    // A third of the whole search, so the limit binds on any device.
    let limit = free.planning_time / 3;
    if limit < std::time::Duration::from_millis(100) {
        println!(
            "skipping: the whole search takes only {:?} here",
            free.planning_time
        );
        return;
    }
    // A fresh simulator: the first layer must be timed before it is cut.
    let gpu = GpuSim::new(PhysicsParams::default(), AdapterChoice::Any).unwrap();
    let t = std::time::Instant::now();
    let limited = phis.plan(&scene, &gpu, &settings(limit)).unwrap();
    let took = t.elapsed();
    println!(
        "rphis on a dense shelf, {}: {:?} and {} nodes in a {:?} limit, {:?} and {} nodes without",
        gpu.info().adapter,
        took,
        limited.nodes_expanded,
        limit,
        free.planning_time,
        free.nodes_expanded
    );
    // A dispatch under way when the limit passes is not cut, and a host
    // busy with other tests stretches it: a fixed slack beside the 10%
    // (still well under the free search's three limits).
    let slack = std::time::Duration::from_millis(100);
    assert!(took <= limit.mul_f64(1.1) + slack, "{took:?} for {limit:?}");
    assert!(limited.nodes_expanded < free.nodes_expanded);
}

#[test]
fn every_workgroup_width_matches_the_exact_copy() {
    let _serial = serial();
    if gpu().is_none() {
        return;
    }
    // Every eighth suite scene and the odd ones (up to 300 obstacles, more
    // discs than a workgroup): the width changes how discs share invocations.
    let mut scenes: Vec<Scene> = suite().into_iter().step_by(8).collect();
    scenes.extend(odd_scenes());
    let candidates = phpush::planner::root_candidates(&scenes);
    let jobs = jobs_of(&candidates);
    let want = QuasiStaticSim::default().run(&jobs).unwrap();
    // 32, what GPUs run, is checked above on the same jobs; 8 and 64 put
    // more and fewer discs on an invocation.
    for wg in [8, 64] {
        let gpu =
            GpuSim::with_workgroup_size(PhysicsParams::default(), AdapterChoice::Any, Some(wg))
                .unwrap();
        let got = gpu.run(&jobs).unwrap();
        let worst = got
            .iter()
            .zip(&want)
            .map(|(g, w)| end_difference(g, w))
            .fold(0.0, f64::max);
        let on_device = jobs.iter().filter(|j| gpu.runs_on_device(j)).count() - gpu.cpu_copy_jobs();
        println!(
            "workgroups of {wg}: {on_device} of {} jobs on the device, worst disc difference {worst:.2e} m",
            jobs.len()
        );
        assert!(
            worst <= copy_tolerance(&gpu),
            "workgroups of {wg}: {worst} m"
        );
    }
    let bad = GpuSim::with_workgroup_size(PhysicsParams::default(), AdapterChoice::Any, Some(0));
    assert!(bad.is_err());
}

/// A constant of the kernel, read from its source so the test follows it.
fn kernel_const(name: &str) -> f64 {
    let line = PUSH_SIM_WGSL
        .lines()
        .find(|l| l.starts_with(&format!("const {name}:")))
        .unwrap_or_else(|| panic!("const {name} in the kernel"));
    let value = line.split('=').nth(1).unwrap().trim().trim_end_matches(';');
    value.trim_end_matches('u').parse().unwrap()
}

/// Discs packed so close that their neighbour lists overflow (the kernel then
/// checks every disc for them), pushed far past the lists' skin so the lists
/// are rebuilt: the kernel must still be the CPU copy (to the bit on
/// lavapipe). A 2 cm arm beside 5 mm discs also checks that the copy sums
/// the arm's reach in f32 as the kernel does: the f64 sum rounded is an ulp
/// off, and the two parted by 1.3e-5 m.
#[test]
fn crowded_discs_past_the_neighbour_lists_match_the_exact_copy() {
    let _serial = serial();
    let Some(gpu) = gpu() else { return };
    let (r, spacing) = (0.005, 0.0106);
    let mut obstacles = Vec::new();
    for a in 0..4 {
        for b in 0..12 {
            obstacles.push([0.15 + a as f64 * spacing, 0.22 + b as f64 * spacing]);
        }
    }
    let doc = serde_json::json!({
        "units": "m", "shelf": {"depth": 0.6, "width": 0.6}, "object_radius": r,
        "target": [0.5, 0.3], "obstacles": obstacles,
        "arm": {"radius": 0.02, "gripper_width": 0.018, "speed": 0.1}
    });
    let text = serde_json::to_vec(&doc).unwrap();
    let scene = phpush::scene::parse_scene(&text, std::path::Path::new("crowd.json")).unwrap();
    // Some disc has more neighbours within 2r + SKIN than a list holds.
    let reach = 2.0 * r + kernel_const("SKIN");
    let most = obstacles
        .iter()
        .map(|p| {
            obstacles
                .iter()
                .filter(|q| (p[0] - q[0]).hypot(p[1] - q[1]) < reach)
                .count()
                - 1
        })
        .max()
        .unwrap();
    assert!(most as f64 > kernel_const("LIST_MAX"), "{most} neighbours");
    let candidates = phpush::planner::root_candidates(std::slice::from_ref(&scene));
    let jobs = jobs_of(&candidates);
    let want = QuasiStaticSim::default().run(&jobs).unwrap();
    let got = gpu.run(&jobs).unwrap();
    // The pushes carry discs past the skin, so their lists are rebuilt.
    let carried = want
        .iter()
        .flat_map(|w| w.end.obstacles.iter().zip(&scene.obstacles))
        .map(|(a, b)| a.distance((*b).into()))
        .fold(0.0, f64::max);
    assert!(carried > 2.0 * kernel_const("SKIN"), "carried {carried} m");
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        let worst = end_difference(g, w);
        assert!(worst <= copy_tolerance(&gpu), "job {k}: {worst} m");
        assert_eq!(g.jammed, w.jammed, "job {k}: jam");
    }
    println!(
        "{} pushes through {} crowded discs ({most} neighbours at most), carried up to {carried:.3} m: the kernel matches the copy",
        jobs.len(),
        obstacles.len()
    );
}

#[test]
fn a_batch_of_mixed_physics_on_the_kernel_matches_its_copy_job_by_job() {
    let _serial = serial();
    let Some(gpu) = gpu() else { return };
    let frictions = [1.0, 0.5, 1.5];
    let jobs: Vec<Job> = common::suite_jobs()
        .into_iter()
        .step_by(10)
        .flat_map(|j| {
            frictions.map(|contact_friction| Job {
                physics: PhysicsDraw {
                    contact_friction,
                    ..PhysicsDraw::NOMINAL
                },
                ..j
            })
        })
        .collect();
    let got = gpu.run(&jobs).unwrap();
    let copy = phpush::sim::QuasiStaticSim::default();
    let mut differ = 0;
    for (k, (j, g)) in jobs.iter().zip(&got).enumerate() {
        let w = copy.run(std::slice::from_ref(j)).unwrap().remove(0);
        assert!(end_difference(g, &w) <= copy_tolerance(&gpu), "job {k}");
        assert_eq!(g.jammed, w.jammed, "job {k}");
        differ += usize::from(k % 3 != 0 && g.end != got[k - k % 3].end);
    }
    assert!(
        differ > 0,
        "the job's friction changed nothing on the kernel"
    );
}

/// Every pick the gripper and suction can make at the root of the random
/// and dense scenes, each again from a start with its cylinder 2.5 cm across
/// the lane (the tool closes on nothing) and with a cylinder set in its lane
/// (the arm pushes it on the way in), and every root push again once the
/// first blocker is picked (a removed obstacle).
fn pick_jobs() -> Vec<(Scene, phpush::scene::Config, phpush::planner::Action)> {
    use phpush::analysis::{Analysis, TopologyParams};
    use phpush::planner::{Action, PrimitiveSet, candidate_actions, pick_actions};
    let files = phpush::scene::scene_files(&[
        std::path::PathBuf::from("scenes/random"),
        std::path::PathBuf::from("scenes/dense"),
    ])
    .unwrap();
    let mut out = Vec::new();
    for (k, f) in files.iter().enumerate().filter(|(k, _)| k % 5 == 0) {
        let mut s = phpush::scene::load_scene(f).unwrap();
        if k % 2 == 1 {
            s.arm.tool = phpush::scene::Tool::Suction;
        }
        let c = s.config();
        let an = Analysis::new(&s, &c, &TopologyParams::default());
        for a in pick_actions(&s, &c, &an, &Default::default()) {
            let object = a.objects[0];
            let mut aside = c.clone();
            aside.obstacles[object].y += 0.025;
            let mut in_lane = c.clone();
            let other = (0..c.obstacles.len()).find(|&i| i != object);
            if let Some(i) = other {
                in_lane.obstacles[i] = a.waypoints[1] - a.heading * 0.12;
            }
            let mut picked = c.clone();
            picked.remove(object, glam::DVec2::from(s.arm.place_point()));
            let pan = Analysis::new(&s, &picked, &TopologyParams::default());
            let pushes: Vec<Action> = candidate_actions(&s, &picked, &pan, PrimitiveSet::Plus)
                .into_iter()
                .take(3)
                .collect();
            out.push((s.clone(), c.clone(), a.clone()));
            out.push((s.clone(), aside, a.clone()));
            out.push((s.clone(), in_lane, a));
            out.extend(pushes.into_iter().map(|p| (s.clone(), picked.clone(), p)));
        }
    }
    out
}

#[test]
fn picks_on_the_kernel_match_its_copy_held_disc_and_all() {
    let _serial = serial();
    let Some(gpu) = gpu() else { return };
    let cases = pick_jobs();
    let jobs: Vec<Job> = cases.iter().map(|(s, c, a)| a.job(s, c)).collect();
    assert!(jobs.iter().all(|j| gpu.runs_on_device(j)));
    let want = QuasiStaticSim::default().run(&jobs).unwrap();
    let (picks, held, missed, pushed) = want.iter().zip(&jobs).fold((0, 0, 0, 0), |n, (o, j)| {
        let pick = j.grasp.is_some();
        (
            n.0 + usize::from(pick),
            n.1 + usize::from(pick && !o.missed_grasp),
            n.2 + usize::from(o.missed_grasp),
            n.3 + usize::from(pick && o.moved.len() > 1),
        )
    });
    println!(
        "{} jobs, {picks} picks: {held} held, {missed} closed on nothing, {pushed} pushed another",
        jobs.len()
    );
    assert!(held > 20 && missed > 20 && pushed > 10);
    let software = gpu.device_type() == wgpu::DeviceType::Cpu;
    // Each run whole, then each paused every few hundred loops and gone on
    // with by the next dispatch, held disc and all; a substep that alone
    // needs more loops than that goes on on the CPU copy.
    for cap in [0, 400] {
        gpu.limit_loops(cap);
        let before = (gpu.resumes(), gpu.cpu_copy_jobs());
        let got = gpu.run(&jobs).unwrap();
        let resumes = gpu.resumes() - before.0;
        let on_copy = gpu.cpu_copy_jobs() - before.1;
        gpu.limit_loops(0);
        println!(
            "at most {cap} loops a dispatch: {resumes} resumes, {on_copy} jobs finished on the CPU copy"
        );
        assert!(cap == 0 || (resumes > 0 && on_copy > 0), "at {cap} loops");
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_eq!(g.end.removed, w.end.removed, "job {k}");
            assert_eq!(g.missed_grasp, w.missed_grasp, "job {k}");
            assert_eq!(g.failure(), w.failure(), "job {k}");
            if software {
                assert_eq!(g.end, w.end, "job {k}");
                assert_eq!(
                    (g.substeps, g.executed_substeps),
                    (w.substeps, w.executed_substeps)
                );
            } else {
                assert!(end_difference(g, w) <= copy_tolerance(&gpu), "job {k}");
            }
        }
    }
}
