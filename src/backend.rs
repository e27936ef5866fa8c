//! Choosing the simulator backend, as DESIGN.md fixes it.

use crate::error::{Error, Result};
use crate::sim::{BackendInfo, PhysicsParams, RapierSim, Simulator};

/// What the user asked for with `--backend`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendChoice {
    /// The GPU when wgpu finds a non-CPU adapter, otherwise rapier2d.
    Auto,
    /// rapier2d on the CPU.
    Cpu,
    /// The WGSL kernel, even on a software adapter.
    Gpu,
}

/// A simulator and why it was chosen.
pub struct Backend {
    /// The simulator.
    pub sim: Box<dyn Simulator>,
    /// Its name, adapter and the reason it was chosen.
    pub info: BackendInfo,
}

/// Builds the backend for `choice`.
pub fn select(choice: BackendChoice, params: PhysicsParams) -> Result<Backend> {
    let cpu = |reason: &str| {
        let sim = RapierSim::new(params);
        let mut info = sim.info();
        info.reason = reason.into();
        Backend {
            sim: Box::new(sim),
            info,
        }
    };
    match choice {
        BackendChoice::Cpu => Ok(cpu("--backend cpu")),
        BackendChoice::Auto => Ok(cpu(
            "auto: this build has no GPU backend yet, so rapier2d runs on the CPU",
        )),
        BackendChoice::Gpu => Err(Error::Input(
            "--backend gpu: this build has no GPU backend yet; use --backend cpu".into(),
        )),
    }
}
