//! Which physics a simulator or evaluator is, as results record it.

use serde::{Deserialize, Serialize};

/// Which simulator runs a batch, recorded as the result line's `backend`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum BackendKind {
    /// rapier2d on the CPU.
    #[serde(rename = "cpu")]
    Cpu,
    /// The WGSL kernel.
    #[serde(rename = "gpu")]
    Gpu,
    /// The kernel's model in Rust, the GPU's CPU copy.
    #[serde(rename = "cpu-quasi-static")]
    QuasiStatic,
    /// rapier3d, the reference physics, run as a simulator.
    #[serde(rename = "3d")]
    ThreeD,
}

impl BackendKind {
    /// The name results and messages give it.
    pub fn as_str(self) -> &'static str {
        match self {
            BackendKind::Cpu => "cpu",
            BackendKind::Gpu => "gpu",
            BackendKind::QuasiStatic => "cpu-quasi-static",
            BackendKind::ThreeD => "3d",
        }
    }
}

impl std::fmt::Display for BackendKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}
