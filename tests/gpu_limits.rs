//! Frame sizes against adapter limits: 3840×2160 runs and matches the CPU reference; a device
//! whose storage bindings are too small for the frame is refused with a message naming the
//! limit, not a panic.

mod common;

use common::{gpu, net_frame, Rng};
use nettear::cpu::CpuBackend;
use nettear::gpu::GpuBackend;
use nettear::pipeline::{Backend, Want};
use nettear::Config;

#[test]
fn uhd_frames_match_the_reference() {
    let Some(ctx) = gpu() else { return };
    let config = Config::default();
    let mut cpu = CpuBackend::new(&config);
    let mut gpu = GpuBackend::new(&ctx.device, &ctx.queue, &config, None).unwrap();
    let mut rng = Rng(5);
    for i in 0..2 {
        let f = net_frame(3840, 2160, i, &mut rng);
        let want = Want {
            foreground: true,
            stages: false,
        };
        assert_eq!(
            cpu.process(&f, want).unwrap(),
            gpu.process(&f, want).unwrap(),
            "frame {i}"
        );
    }
    assert!(gpu.device_bytes() > 0);
}

#[test]
fn too_small_binding_limit_is_a_clear_error() {
    let Some(ctx) = gpu() else { return };
    // A second device on the same kind of adapter, asking for 1 MiB storage bindings.
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    let adapter = adapters
        .into_iter()
        .find(|a| a.get_info().name == ctx.info.name)
        .expect("the adapter the context opened");
    let limits = wgpu::Limits {
        max_storage_buffer_binding_size: 1 << 20,
        ..Default::default()
    };
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_limits: limits,
        ..Default::default()
    }))
    .unwrap();
    let mut engine = GpuBackend::new(&device, &queue, &Config::default(), None).unwrap();
    let mut rng = Rng(1);
    let err = engine
        .process(&net_frame(1280, 720, 0, &mut rng), Want::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("max_storage_buffer_binding_size"), "{err}");
    assert!(err.contains("1280x720"), "{err}");
}

#[test]
fn adapters_command_lists_the_adapter() {
    let Some(ctx) = gpu() else { return };
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_nettear"))
        .arg("adapters")
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains(&ctx.info.name), "{text}");
}
