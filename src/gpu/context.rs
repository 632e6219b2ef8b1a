//! Adapter and device selection. The engine itself takes `&Device, &Queue`, so tests and
//! benches choose the adapter; this module is what the CLI uses to pick one.

use crate::error::{Error, Result};

/// An opened GPU device with what the user should see about it.
pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
}

fn instance() -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
}

/// A one-line description of an adapter: name, backend and driver.
pub fn describe(info: &wgpu::AdapterInfo) -> String {
    let driver = [info.driver.as_str(), info.driver_info.as_str()]
        .iter()
        .filter(|s| !s.is_empty())
        .copied()
        .collect::<Vec<_>>()
        .join(" ");
    format!(
        "{} ({:?}, {:?}, {driver})",
        info.name, info.backend, info.device_type
    )
}

/// Every adapter wgpu can see (honours `WGPU_BACKEND`).
pub fn adapters() -> Vec<wgpu::AdapterInfo> {
    pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()))
        .iter()
        .map(|a| a.get_info())
        .collect()
}

impl GpuContext {
    /// Opens the adapter whose name contains `name` (case-insensitive), or the best one:
    /// discrete, then integrated, then virtual, then software (lavapipe); Vulkan, Metal or
    /// DX12 before OpenGL.
    pub fn new(name: Option<&str>) -> Result<Self> {
        let mut found = pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()));
        if found.is_empty() {
            return Err(Error::Gpu(
                "no GPU adapter found. Install a Vulkan driver (for a software one: \
                 apt-get install mesa-vulkan-drivers) or use --backend cpu"
                    .into(),
            ));
        }
        if let Some(name) = name {
            let all: Vec<String> = found.iter().map(|a| a.get_info().name).collect();
            found.retain(|a| {
                a.get_info()
                    .name
                    .to_lowercase()
                    .contains(&name.to_lowercase())
            });
            if found.is_empty() {
                return Err(Error::Gpu(format!(
                    "no adapter matches {name:?}; available: {}",
                    all.join(", ")
                )));
            }
        }
        let rank = |t: wgpu::DeviceType| match t {
            wgpu::DeviceType::DiscreteGpu => 0,
            wgpu::DeviceType::IntegratedGpu => 1,
            wgpu::DeviceType::VirtualGpu => 2,
            wgpu::DeviceType::Cpu => 3,
            wgpu::DeviceType::Other => 4,
        };
        // Among equals, a native API before OpenGL (which exposes the same driver again).
        found.sort_by_key(|a| {
            let info = a.get_info();
            (rank(info.device_type), info.backend == wgpu::Backend::Gl)
        });
        let adapter = found.remove(0);
        let info = adapter.get_info();
        let offered = adapter.limits();
        // WebGPU's defaults, which embedded Vulkan GPUs meet; larger storage bindings only
        // where the adapter offers them (they let bigger frames fit).
        let limits = wgpu::Limits {
            max_storage_buffer_binding_size: offered.max_storage_buffer_binding_size,
            max_buffer_size: offered.max_buffer_size,
            ..Default::default()
        };
        let optional =
            wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::TIMESTAMP_QUERY_INSIDE_PASSES;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("nettear"),
            required_features: adapter.features() & optional,
            required_limits: limits,
            ..Default::default()
        }))
        .map_err(|e| Error::Gpu(format!("cannot open {}: {e}", describe(&info))))?;
        Ok(Self {
            device,
            queue,
            info,
        })
    }
}
