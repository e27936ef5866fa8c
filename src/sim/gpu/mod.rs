//! The GPU backend: every job of a batch rolled out by one WGSL dispatch.
//!
//! Device, pipeline and buffers are made once and reused; buffers grow only
//! when a batch is larger than any before. One upload per batch (per chunk,
//! when a batch exceeds the device's limits), then dispatches of at most
//! `PhysicsParams::dispatch_substeps` substeps a job, each going on from
//! the state the one before left on the device, until every job is done.

mod adapter;
mod buffers;
mod context;
mod layout;

pub use adapter::{AdapterChoice, list_adapters};
pub use context::GpuSim;
pub use layout::{GpuJob, GpuParams, GpuResult, NO_DISC, flags};

/// Loop iterations llvmpipe allows one shader invocation, all loops together
/// (Mesa's `LP_MAX_TGSI_LOOP_ITERATIONS`): past it, every loop ends, and the
/// shader goes on with wrong values and no error. Hardware GPUs have no such
/// limit. On a software adapter the kernel tallies its loops and pauses a
/// job at half of this ([`flags::PAUSED`]); the next dispatch goes on. Half,
/// because the tally models llvmpipe's count rather than reading it: on the
/// odd scenes of the GPU tests a tally limit of 40,000 still held at every
/// workgroup width and 65,535 did not.
pub const LLVMPIPE_LOOP_LIMIT: u64 = 65_535;

/// The kernel's WGSL source.
pub const PUSH_SIM_WGSL: &str = include_str!("../../../shaders/push_sim.wgsl");
