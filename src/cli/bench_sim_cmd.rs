use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use serde_json::json;

use phpush::backend::{BackendChoice, select_with_width};
use phpush::error::Error;
use phpush::planner::root_candidates;
use phpush::scene::{load_scene, scene_files};
use phpush::sim::{Job, PhysicsParams};

/// Simulator throughput on a batch of N candidate pushes drawn from the suite
/// (every root candidate of every scene, repeated to fill the batch).
#[derive(clap::Args, Debug)]
pub struct Args {
    /// auto, cpu (rapier2d) or gpu (WGSL).
    #[arg(long, value_enum, default_value = "auto")]
    backend: BackendChoice,
    /// Jobs per batch.
    #[arg(long, default_value_t = 1024)]
    batch: usize,
    /// Where the pushes come from.
    #[arg(long, default_value = "scenes")]
    scenes: PathBuf,
    /// Timed repetitions after one warm-up batch; the median is reported.
    #[arg(long, default_value_t = 5)]
    repeat: usize,
    /// Invocations per workgroup for the WGSL kernel (1 to 256), instead of
    /// the adapter's own (32 on GPUs, 8 on llvmpipe); gpu backend only.
    #[arg(long, value_name = "N")]
    workgroup_size: Option<u32>,
    /// Print the throughput as one JSON document.
    #[arg(long)]
    json: bool,
}

/// Largest batch: about 4 GB of per-job state on the CPU side (0.9 kB a job,
/// measured at 10⁵ jobs), which a 24 GiB machine holds; 10⁸ jobs would not.
const MAX_BATCH: usize = 1 << 22;
/// Most timed repetitions: the median settles long before.
const MAX_REPEAT: usize = 1000;

pub fn run(a: Args) -> phpush::Result<ExitCode> {
    if a.batch == 0 || a.repeat == 0 {
        return Err(Error::Input(
            "--batch and --repeat must be at least 1".into(),
        ));
    }
    if a.repeat > MAX_REPEAT {
        return Err(Error::Input(format!(
            "--repeat must be at most {MAX_REPEAT}, got {}",
            a.repeat
        )));
    }
    if a.batch > MAX_BATCH {
        return Err(Error::Input(format!(
            "--batch must be at most {MAX_BATCH}, got {}",
            a.batch
        )));
    }
    let scenes = scene_files(std::slice::from_ref(&a.scenes))?
        .iter()
        .map(|f| load_scene(f))
        .collect::<phpush::Result<Vec<_>>>()?;
    let pool = root_candidates(&scenes);
    if pool.is_empty() {
        return Err(Error::invalid(
            &a.scenes,
            "no scene there has a candidate push",
        ));
    }
    let jobs: Vec<Job> = pool.iter().cycle().take(a.batch).map(|c| c.job()).collect();
    let backend = select_with_width(a.backend, PhysicsParams::default(), a.workgroup_size)?;
    say!(
        "bench-sim",
        "backend: {} ({}); {}",
        backend.info.kind,
        backend.info.adapter,
        backend.info.reason
    );
    let warm = backend.sim.run(&jobs)?;
    // Where one batch's computed substeps ran (the device split is cumulative).
    let split = backend.sim.device_split();
    let substeps: u64 = warm.iter().map(|o| o.substeps).sum();
    let executed: u64 = warm.iter().map(|o| o.executed_substeps).sum();
    let mut times = Vec::with_capacity(a.repeat);
    for _ in 0..a.repeat {
        let t = Instant::now();
        backend.sim.run(&jobs)?;
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let seconds = times[times.len() / 2];
    let doc = json!({
        "backend": backend.info.kind,
        "adapter": backend.info.adapter,
        "jobs": a.batch,
        "substeps": substeps,
        "seconds": seconds,
        "rollouts_per_s": a.batch as f64 / seconds,
        "substeps_per_s": substeps as f64 / seconds,
        "executed_substeps": executed,
        "executed_substeps_per_s": executed as f64 / seconds,
        "executed_substeps_on_cpu_copy": split.map(|s| s.cpu_copy),
    });
    if let Some(s) = split.filter(|s| s.cpu_copy > 0) {
        say!(
            "bench-sim",
            "{:.1}% of the computed substeps ran on the CPU copy of the kernel (jobs too big for a workgroup, or with a substep past llvmpipe's loop limit)",
            100.0 * s.cpu_copy as f64 / (s.device + s.cpu_copy).max(1) as f64
        );
    }
    if a.json {
        super::print_json(&doc)?;
    } else {
        super::out::line(format_args!(
            "{} ({}): {} jobs, {} substeps ({} computed) in {:.4} s: {:.0} rollouts/s, {:.3e} substeps/s ({:.3e} computed)",
            backend.info.kind,
            backend.info.adapter,
            a.batch,
            substeps,
            executed,
            seconds,
            a.batch as f64 / seconds,
            substeps as f64 / seconds,
            executed as f64 / seconds
        ))?;
    }
    Ok(ExitCode::SUCCESS)
}
