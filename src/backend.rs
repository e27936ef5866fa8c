//! Choosing the simulator backend, as docs/design.md fixes it, and falling back to
//! the CPU when the GPU fails mid-run.

#[cfg(feature = "gpu")]
use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::{Error, Result};
#[cfg(feature = "gpu")]
use crate::sim::gpu::{AdapterChoice, list_adapters};
use crate::sim::{BackendInfo, PhysicsParams, RapierSim, Simulator};
#[cfg(feature = "gpu")]
use crate::sim::{GpuSim, Job, Outcome, QuasiStaticSim};

/// What the user asked for with `--backend`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(try_from = "String")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum BackendChoice {
    /// The GPU when wgpu finds a non-CPU adapter, otherwise rapier2d.
    Auto,
    /// rapier2d on the CPU.
    Cpu,
    /// The WGSL kernel, even on a software adapter.
    Gpu,
}

impl std::str::FromStr for BackendChoice {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "auto" => Ok(BackendChoice::Auto),
            "cpu" => Ok(BackendChoice::Cpu),
            "gpu" => Ok(BackendChoice::Gpu),
            _ => Err(format!("--backend must be auto, cpu or gpu, got {s:?}")),
        }
    }
}

impl TryFrom<String> for BackendChoice {
    type Error = String;

    fn try_from(s: String) -> std::result::Result<Self, String> {
        s.parse()
    }
}

/// A simulator and why it was chosen.
pub struct Backend {
    /// The simulator.
    pub sim: Box<dyn Simulator>,
    /// Its name, adapter and the reason it was chosen.
    pub info: BackendInfo,
}

impl Backend {
    /// True when the simulator is the WGSL kernel.
    pub fn is_gpu(&self) -> bool {
        self.info.kind == crate::sim::BackendKind::Gpu
    }
}

/// Builds the backend for `choice`.
pub fn select(choice: BackendChoice, params: PhysicsParams) -> Result<Backend> {
    select_with_width(choice, params, None)
}

/// As [`select`], with the kernel's workgroups `width` invocations wide
/// instead of the adapter's own (`--backend gpu` only).
pub fn select_with_width(
    choice: BackendChoice,
    params: PhysicsParams,
    width: Option<u32>,
) -> Result<Backend> {
    if width.is_some() && choice != BackendChoice::Gpu {
        return Err(Error::Input("--workgroup-size needs --backend gpu".into()));
    }
    match choice {
        BackendChoice::Cpu => Ok(cpu(params, "--backend cpu")),
        BackendChoice::Gpu => forced_gpu(params, width),
        BackendChoice::Auto => Ok(auto(params)),
    }
}

#[cfg(feature = "gpu")]
fn forced_gpu(params: PhysicsParams, width: Option<u32>) -> Result<Backend> {
    let flag = match width {
        Some(w) => format!("--backend gpu --workgroup-size {w}"),
        None => "--backend gpu".into(),
    };
    match GpuSim::with_workgroup_size(params, AdapterChoice::Any, width) {
        Ok(g) => Ok(gpu(g, params, &flag)),
        Err(e) if width.is_some() => Err(Error::Input(format!("{flag}: {e}"))),
        Err(e) => Err(Error::Input(format!("{flag}: {e}; use --backend cpu"))),
    }
}

#[cfg(not(feature = "gpu"))]
fn forced_gpu(_: PhysicsParams, _: Option<u32>) -> Result<Backend> {
    Err(Error::Input(
        "--backend gpu: this phpush was built without its `gpu` feature; use --backend cpu".into(),
    ))
}

#[cfg(feature = "gpu")]
fn auto(params: PhysicsParams) -> Backend {
    match GpuSim::new(params, AdapterChoice::Hardware) {
        Ok(g) => gpu(g, params, "auto: wgpu found a hardware adapter"),
        Err(_) => {
            let software: Vec<String> = list_adapters()
                .into_iter()
                .filter(|a| a.device_type == wgpu::DeviceType::Cpu)
                .map(|a| a.name)
                .collect();
            let why = if software.is_empty() {
                "auto: wgpu found no adapter, so rapier2d runs on the CPU".to_string()
            } else {
                format!(
                    "auto: only a software adapter ({}) was found, so rapier2d runs on the CPU",
                    software.join(", ")
                )
            };
            cpu(params, &why)
        }
    }
}

#[cfg(not(feature = "gpu"))]
fn auto(params: PhysicsParams) -> Backend {
    cpu(
        params,
        "auto: built without the `gpu` feature, so rapier2d runs on the CPU",
    )
}

fn cpu(params: PhysicsParams, reason: &str) -> Backend {
    let sim = RapierSim::new(params);
    let mut info = sim.info();
    info.reason = reason.into();
    Backend {
        sim: Box::new(sim),
        info,
    }
}

#[cfg(feature = "gpu")]
fn gpu(g: GpuSim, params: PhysicsParams, reason: &str) -> Backend {
    let mut info = g.info();
    info.reason = reason.into();
    Backend {
        sim: Box::new(Fallback::new(g, params)),
        info,
    }
}

/// The GPU simulator, which on any GPU error warns once and from then on runs
/// the same model on the CPU, so a run never dies with its device.
#[cfg(feature = "gpu")]
pub struct Fallback {
    gpu: GpuSim,
    cpu: QuasiStaticSim,
    failed: AtomicBool,
}

#[cfg(feature = "gpu")]
impl Fallback {
    /// Wraps `gpu`.
    pub fn new(gpu: GpuSim, params: PhysicsParams) -> Self {
        Fallback {
            gpu,
            cpu: QuasiStaticSim { params },
            failed: AtomicBool::new(false),
        }
    }

    /// The wrapped GPU simulator (for fault injection in tests).
    pub fn gpu(&self) -> &GpuSim {
        &self.gpu
    }

    /// True once a GPU error has sent the work to the CPU.
    pub fn fell_back(&self) -> bool {
        self.failed.load(Ordering::SeqCst)
    }

    fn fall_back(&self, e: &crate::error::Error) {
        crate::log::note(
            "gpu",
            format!("warning: {e}; continuing on the CPU with the same model"),
        );
        self.failed.store(true, Ordering::SeqCst);
    }
}

#[cfg(feature = "gpu")]
impl Simulator for Fallback {
    fn info(&self) -> BackendInfo {
        self.gpu.info()
    }

    fn device_split(&self) -> Option<crate::sim::DeviceSplit> {
        self.gpu.device_split()
    }

    fn run_within(
        &self,
        jobs: &[Job],
        deadline: std::time::Instant,
    ) -> Result<Vec<Option<Outcome>>> {
        if !self.fell_back() {
            match self.gpu.run_within(jobs, deadline) {
                Ok(out) => return Ok(out),
                Err(e) => self.fall_back(&e),
            }
        }
        self.cpu.run_within(jobs, deadline)
    }

    fn run(&self, jobs: &[Job]) -> Result<Vec<Outcome>> {
        if !self.fell_back() {
            match self.gpu.run(jobs) {
                Ok(out) => return Ok(out),
                Err(e) => self.fall_back(&e),
            }
        }
        self.cpu.run(jobs)
    }
}
