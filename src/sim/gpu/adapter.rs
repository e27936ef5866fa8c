//! Which wgpu adapter the kernel runs on, and how wide its workgroups are.

use crate::error::{Error, Result};

/// Which adapters a [`super::GpuSim`] may take.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AdapterChoice {
    /// Hardware only (discrete, integrated or virtual GPUs).
    Hardware,
    /// Any adapter, software rasterisers (lavapipe, llvmpipe, WARP) included.
    Any,
}

/// Every adapter wgpu finds, as (name, device type, backend).
pub fn list_adapters() -> Vec<wgpu::AdapterInfo> {
    adapters().iter().map(|a| a.get_info()).collect()
}

fn adapters() -> Vec<wgpu::Adapter> {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    pollster::block_on(instance.enumerate_adapters(wgpu::Backends::PRIMARY))
}

/// Invocations per workgroup. A GPU wants a whole warp. llvmpipe runs a
/// workgroup as 8-wide SIMD vectors and switches between them at every
/// barrier, so one vector suits it best (BENCHMARKS.md as of 99fadd0,
/// "Simulator throughput": 8 against 16 and 32). Fewer would leave lanes idle and put
/// more discs on each invocation, spending llvmpipe's loop budget sooner
/// ([`super::LLVMPIPE_LOOP_LIMIT`]).
pub fn workgroup_size(t: wgpu::DeviceType) -> u32 {
    match t {
        wgpu::DeviceType::Cpu => 8,
        _ => 32,
    }
}

fn rank(t: wgpu::DeviceType) -> u8 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 16,
    }
}

/// The best adapter `choice` allows: discrete, then integrated, virtual and
/// other GPUs, software last; Vulkan first among equals.
pub(super) fn best_adapter(choice: AdapterChoice) -> Result<wgpu::Adapter> {
    let mut adapters = adapters();
    adapters.retain(|a| {
        choice == AdapterChoice::Any || a.get_info().device_type != wgpu::DeviceType::Cpu
    });
    adapters.sort_by_key(|a| {
        let i = a.get_info();
        (rank(i.device_type), i.backend != wgpu::Backend::Vulkan)
    });
    adapters.into_iter().next().ok_or_else(|| {
        Error::Simulator(match choice {
            AdapterChoice::Hardware => "wgpu found no hardware GPU adapter".into(),
            AdapterChoice::Any => {
                "wgpu found no adapter at all (is a Vulkan driver installed?)".into()
            }
        })
    })
}
