//! The GPU backend: every job of a batch rolled out by one WGSL dispatch.
//!
//! Device, pipeline and buffers are made once and reused; buffers grow only
//! when a batch is larger than any before. One upload, one dispatch and one
//! readback per batch (per chunk, when a batch exceeds the device's limits).

mod adapter;
mod buffers;
mod context;
mod layout;
mod loop_budget;

pub use adapter::{AdapterChoice, list_adapters};
pub use context::GpuSim;
pub use layout::{GpuJob, GpuParams, GpuResult, flags};
pub use loop_budget::{LLVMPIPE_LOOP_LIMIT, kernel_loop_bound};

/// The kernel's WGSL source.
pub const PUSH_SIM_WGSL: &str = include_str!("../../../shaders/push_sim.wgsl");
