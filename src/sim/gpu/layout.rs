//! Host mirrors of the WGSL structs in `shaders/push_sim.wgsl`.

use bytemuck::{Pod, Zeroable};

/// `Params` (uniform).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuParams {
    /// Jobs in this dispatch.
    pub n_jobs: u32,
    /// Most relaxation passes per substep.
    pub iterations: u32,
    /// Longest arm advance per substep (m).
    pub max_step: f32,
    /// Workgroups along x; the job index is `y · dispatch_x + x`.
    pub dispatch_x: u32,
    /// 1 when this dispatch goes on with the jobs the one before paused
    /// ([`flags::PAUSED`]), from their results and output discs.
    pub resume: u32,
    /// Residual overlap past which a substep has jammed (m).
    pub jam_depth: f32,
    /// Most relaxation passes of a substep with residual overlap.
    pub jam_iterations: u32,
    /// Loop iterations an invocation may run before the job stops with
    /// [`flags::PAUSED`]; 0 for none (hardware adapters).
    pub loop_limit: u32,
    /// Substeps a job may compute in this dispatch before it pauses
    /// ([`flags::PAUSED`]); 0 for no limit.
    pub substep_limit: u32,
    /// [`crate::sim::PhysicsParams::centre_slip`].
    pub centre_slip: f32,
    /// [`crate::sim::PhysicsParams::grip`].
    pub grip: f32,
}

/// `JobDesc`: where a job's discs and waypoints are, and its geometry.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuJob {
    /// First disc in the disc buffers (the target, then the obstacles).
    pub disc_offset: u32,
    /// Discs, target included.
    pub n_discs: u32,
    /// First waypoint.
    pub wp_offset: u32,
    /// Waypoints.
    pub n_wp: u32,
    /// Object radius r.
    pub radius: f32,
    /// Arm capsule radius.
    pub arm_radius: f32,
    /// Shelf depth.
    pub depth: f32,
    /// Shelf width.
    pub width: f32,
    /// Arm heading, x.
    pub heading_x: f32,
    /// Arm heading, y.
    pub heading_y: f32,
    /// Length of the arm link behind the tip.
    pub arm_len: f32,
    /// Tip x at or below which the arm is outside the shelf.
    pub outside_x: f32,
    /// Cylinder–cylinder and arm–cylinder friction of the job's world.
    pub friction: f32,
    /// A pick's disc (its index among the job's discs), or
    /// [`NO_DISC`] for a push.
    pub held: u32,
    /// The waypoint where a pick's tool closes.
    pub grasp_wp: u32,
    /// How far off the arm's axis the tool takes its disc (m).
    pub lateral: f32,
    /// The widest gap between tool and face in which it takes it (m).
    pub grasp_gap: f32,
}

/// [`GpuJob::held`] of a job that holds nothing.
pub const NO_DISC: u32 = u32::MAX;

/// `JobResult`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuResult {
    /// Bit 0 non-finite, 1 left the shelf, 2 arm touched a wall, 3 too many
    /// discs, 4 jammed, 5 paused.
    pub flags: u32,
    /// Substeps the rollout took, the contact-free ones it skipped included.
    pub substeps: u32,
    /// Substeps it computed.
    pub executed: u32,
    /// Under [`flags::PAUSED`], the path segment to go on from.
    pub resume_wp: u32,
    /// Under [`flags::PAUSED`], the substep of that segment to go on from;
    /// the discs are as that substep began.
    pub resume_step: u32,
    /// 1 when the tool holds its disc, at ([`GpuResult::held_x`],
    /// [`GpuResult::held_y`]) from the tip.
    pub holding: u32,
    /// The held disc's offset from the tip, x.
    pub held_x: f32,
    /// The held disc's offset from the tip, y.
    pub held_y: f32,
}

/// Kernel flag bits.
pub mod flags {
    /// The state went non-finite.
    pub const NON_FINITE: u32 = 1;
    /// A disc left the shelf.
    pub const LEFT_SHELF: u32 = 2;
    /// The arm capsule touched a wall.
    pub const ARM_WALL: u32 = 4;
    /// The job had more discs than a workgroup holds; it was not run.
    pub const TOO_MANY: u32 = 8;
    /// A substep's contact solve left an overlap deeper than `jam_depth`;
    /// the rollout stopped there.
    pub const JAMMED: u32 = 16;
    /// The job reached its dispatch's bound (`substep_limit`, or
    /// `loop_limit` on llvmpipe) and stopped there; the next dispatch, with
    /// `resume` set, goes on from its state.
    pub const PAUSED: u32 = 32;
}
