//! The kernel's buffers, sized for the largest batch so far, and readback.

use wgpu::util::DeviceExt;

use super::layout::{GpuJob, GpuParams, GpuResult};
use crate::error::{Error, Result};

/// A batch flattened for upload.
#[derive(Default)]
pub(super) struct Packed {
    pub(super) jobs: Vec<GpuJob>,
    pub(super) discs: Vec<[f32; 2]>,
    pub(super) waypoints: Vec<[f32; 2]>,
}

/// The kernel's bindings and their readback copies, sized for the largest
/// batch so far.
pub(super) struct Buffers {
    jobs: usize,
    discs: usize,
    waypoints: usize,
    pub(super) params: wgpu::Buffer,
    pub(super) job_buf: wgpu::Buffer,
    pub(super) discs_in: wgpu::Buffer,
    pub(super) wp_buf: wgpu::Buffer,
    pub(super) discs_out: wgpu::Buffer,
    pub(super) results: wgpu::Buffer,
    pub(super) discs_read: wgpu::Buffer,
    pub(super) results_read: wgpu::Buffer,
    pub(super) bind_group: wgpu::BindGroup,
}

/// The kernel's bindings: the uniform parameters, three inputs, two outputs.
pub(super) fn bind_group_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    let storage = |read_only| wgpu::BufferBindingType::Storage { read_only };
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("push_sim"),
        entries: &[
            entry(0, wgpu::BufferBindingType::Uniform),
            entry(1, storage(true)),
            entry(2, storage(true)),
            entry(3, storage(true)),
            entry(4, storage(false)),
            entry(5, storage(false)),
        ],
    })
}

impl Buffers {
    /// Whether `p` fits in these buffers.
    pub(super) fn fit(&self, p: &Packed) -> bool {
        self.jobs >= p.jobs.len()
            && self.discs >= p.discs.len()
            && self.waypoints >= p.waypoints.len()
    }

    /// Buffers for `p`, with headroom so a slowly growing search does not
    /// reallocate every layer.
    pub(super) fn new(d: &wgpu::Device, layout: &wgpu::BindGroupLayout, p: &Packed) -> Self {
        let grow = |n: usize| (n.max(1) * 5 / 4).next_power_of_two();
        let (jobs, discs, waypoints) = (
            grow(p.jobs.len()),
            grow(p.discs.len()),
            grow(p.waypoints.len()),
        );
        let storage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
        let out = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC;
        let read = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
        let buf = |label, size: usize, usage| {
            d.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size as u64,
                usage,
                mapped_at_creation: false,
            })
        };
        let params = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("params"),
            contents: bytemuck::bytes_of(&GpuParams::default()),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let job_buf = buf("jobs", jobs * std::mem::size_of::<GpuJob>(), storage);
        let discs_in = buf("discs_in", discs * 8, storage);
        let wp_buf = buf("waypoints", waypoints * 8, storage);
        let discs_out = buf("discs_out", discs * 8, out);
        let results = buf("results", jobs * std::mem::size_of::<GpuResult>(), out);
        let discs_read = buf("discs_read", discs * 8, read);
        let results_read = buf(
            "results_read",
            jobs * std::mem::size_of::<GpuResult>(),
            read,
        );
        let bind_group = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("push_sim"),
            layout,
            entries: &[&params, &job_buf, &discs_in, &wp_buf, &discs_out, &results]
                .iter()
                .enumerate()
                .map(|(i, b)| wgpu::BindGroupEntry {
                    binding: i as u32,
                    resource: b.as_entire_binding(),
                })
                .collect::<Vec<_>>(),
        });
        Buffers {
            jobs,
            discs,
            waypoints,
            params,
            job_buf,
            discs_in,
            wp_buf,
            discs_out,
            results,
            discs_read,
            results_read,
            bind_group,
        }
    }
}

/// Maps `bytes` of a readback buffer, copies them out and unmaps it.
pub(super) fn read_back<T: bytemuck::Pod>(
    device: &wgpu::Device,
    buf: &wgpu::Buffer,
    bytes: u64,
) -> Result<Vec<T>> {
    if bytes == 0 {
        return Ok(Vec::new());
    }
    let (tx, rx) = std::sync::mpsc::channel();
    buf.map_async(wgpu::MapMode::Read, 0..bytes, move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| Error::Simulator(format!("waiting for the GPU failed: {e}")))?;
    rx.recv()
        .map_err(|_| Error::Simulator("the GPU readback never completed".into()))?
        .map_err(|e| Error::Simulator(format!("mapping the GPU results failed: {e}")))?;
    let data = {
        let view = buf
            .get_mapped_range(0..bytes)
            .map_err(|e| Error::Simulator(format!("reading the GPU results failed: {e}")))?;
        bytemuck::cast_slice(&view).to_vec()
    };
    buf.unmap();
    Ok(data)
}
