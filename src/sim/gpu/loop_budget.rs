//! How many loop iterations the push kernel may need, for llvmpipe's sake.
//!
//! llvmpipe (lavapipe) ends every loop of a shader invocation once that
//! invocation has run 65,535 loop iterations in all, every loop counted
//! together (Mesa's `LP_MAX_TGSI_LOOP_ITERATIONS`), and then goes on with
//! wrong values and no error. Hardware GPUs have no such limit. The host uses
//! this bound to keep the jobs that could exceed it off a software adapter:
//! they run on the kernel's exact CPU copy instead.

use crate::sim::Job;

/// Loop iterations llvmpipe allows one shader invocation, all loops together.
pub const LLVMPIPE_LOOP_LIMIT: u64 = 65_535;

/// An upper bound on the loop iterations one invocation of the kernel runs
/// for `job` with `wg` invocations per workgroup: every arm step counted as a
/// substep with contact and every relaxation pass run. It follows the loops
/// of `shaders/push_sim.wgsl` one for one; the GPU tests check it on
/// lavapipe against the kernel's exact copy.
pub fn kernel_loop_bound(job: &Job, wg: u32, iterations: u32, max_step: f64) -> u64 {
    let discs = job.start.obstacles.len() as u64 + 1;
    let per_lane = discs.div_ceil(u64::from(wg.max(1)));
    // A relaxation pass: the pass itself, then per disc of this invocation
    // one correction (a loop over every disc) and one apply.
    let pass = 1 + per_lane * (1 + discs) + per_lane;
    let substep = 1 + per_lane + u64::from(iterations) * pass;
    let substeps: u64 = job
        .path
        .windows(2)
        .map(|w| (((w[1] - w[0]).length() / max_step).ceil().max(0.0) as u64).saturating_add(1))
        .fold(0, u64::saturating_add);
    // The loads and stores of the discs, and one iteration per segment.
    (2 * per_lane + job.path.len() as u64).saturating_add(substeps.saturating_mul(substep))
}
