//! Frame sizes against adapter limits: 3840×2160 runs and matches the CPU reference; sample
//! rings too large for one binding are split and still match; a device whose storage
//! bindings are too small for the frame is refused with a message naming the limit, not a
//! panic.

mod common;

use common::{gpu, net_frame, Rng};
use nettear::contract::{Backend, Want};
use nettear::cpu::CpuBackend;
use nettear::gpu::GpuBackend;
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

/// A second device on the context's kind of adapter, with storage bindings of `bytes`.
fn device_with_binding_limit(
    ctx: &nettear::gpu::GpuContext,
    bytes: u64,
) -> (wgpu::Device, wgpu::Queue) {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    let adapter = adapters
        .into_iter()
        .find(|a| a.get_info().name == ctx.info.name)
        .expect("the adapter the context opened");
    let limits = wgpu::Limits {
        max_storage_buffer_binding_size: bytes,
        ..Default::default()
    };
    pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_limits: limits,
        ..Default::default()
    }))
    .unwrap()
}

#[test]
fn too_small_binding_limit_is_a_clear_error() {
    let Some(ctx) = gpu() else { return };
    let (device, queue) = device_with_binding_limit(&ctx, 1 << 20);
    let mut engine = GpuBackend::new(&device, &queue, &Config::default(), None).unwrap();
    let mut rng = Rng(1);
    let err = engine
        .process(&net_frame(1280, 720, 0, &mut rng), Want::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("max_storage_buffer_binding_size"), "{err}");
    assert!(err.contains("1280x720"), "{err}");
}

/// Where one binding cannot hold all five planes' sample rings, they are split into groups
/// (here 2 + 2 + 1 planes, one tmcsu_update dispatch each) and still match the reference.
#[test]
fn sample_rings_split_across_bindings_match_the_reference() {
    let Some(ctx) = gpu() else { return };
    let (w, h) = (64, 48);
    let mut config = Config::default();
    config.tmcsu.sampling = 1;
    // One plane's ring: n samples of a plane of w/4 · h words.
    let ring = config.tmcsu.buffer_size as u64 * (w as u64 / 4) * h as u64 * 4;
    let (device, queue) = device_with_binding_limit(&ctx, 2 * ring + ring / 2);
    let mut cpu = CpuBackend::new(&config);
    let mut gpu = GpuBackend::new(&device, &queue, &config, None).unwrap();
    let mut rng = Rng(9);
    let want = Want {
        foreground: true,
        stages: true,
    };
    for i in 0..14 {
        let f = net_frame(w, h, i, &mut rng);
        assert_eq!(
            cpu.process(&f, want).unwrap(),
            gpu.process(&f, want).unwrap(),
            "frame {i}"
        );
    }
    // 5 planes in 3 groups: two more dispatches than with one group.
    assert_eq!(
        gpu.last_stats().dispatches,
        full_dispatches(&ctx, &config, w, h) + 2
    );
}

/// Dispatches of an update frame on the context's own device (all rings in one group).
fn full_dispatches(ctx: &nettear::gpu::GpuContext, config: &Config, w: usize, h: usize) -> u32 {
    let mut gpu = GpuBackend::new(&ctx.device, &ctx.queue, config, None).unwrap();
    let mut rng = Rng(9);
    gpu.process(&net_frame(w, h, 0, &mut rng), Want::default())
        .unwrap();
    gpu.last_stats().dispatches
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
