//! The evidence stage on the device (`shaders/evidence.wgsl`, mirrored by
//! [`crate::cpu::evidence`]): typed uniforms, pass recording, and a one-frame runner.
//!
//! Not yet a step of the engine's [`Plan`](crate::gpu::plan::Plan): it needs the net motion
//! on the device (the motion stage) and the evidence map resident between frames. Until then
//! the pipeline carries the evidence with the CPU mirror, and `tests/gpu_evidence.rs` checks
//! this stage frame by frame against it.

use wgpu::util::DeviceExt;

use crate::config::Config;
use crate::cpu::evidence::EvidenceParams;
use crate::error::{Error, Result};
use crate::frame::{BitMask, Plane};
use crate::gpu::shader::{no_constants, uniform, Bind, Stage, StageDef, Uniform};

pub const DEF: StageDef = StageDef {
    name: "evidence",
    wgsl: include_str!("../../../shaders/evidence.wgsl"),
    includes: &[],
    entry_points: &["main"],
    bindings: &[Bind::Uniform, Bind::Read, Bind::Read, Bind::ReadWrite],
    consts: &[],
    uniforms: || vec![Params::layout()],
    constants: no_constants,
    zero_workgroup_memory: true,
};

uniform! {
    /// `Params` of `shaders/evidence.wgsl`.
    pub struct Params {
        pub width: u32,
        pub height: u32,
        pub s4: u32,
        pub s32: u32,
        pub dx: i32,
        pub dy: i32,
        pub lost: u32,
        pub keep: u32,
    }
}

/// Invocations per workgroup along x (the shader's `@workgroup_size`).
const GROUP: u32 = 64;

impl Params {
    pub fn new(width: usize, height: usize, p: &EvidenceParams) -> Self {
        Self {
            width: width as u32,
            height: height as u32,
            s4: width.div_ceil(4) as u32,
            s32: BitMask::stride_for(width) as u32,
            dx: p.dx,
            dy: p.dy,
            lost: p.lost as u32,
            keep: (1u32 << p.window) - 1,
        }
    }

    /// Workgroups of one dispatch: evidence words of a row by rows.
    pub fn groups(&self) -> (u32, u32, u32) {
        (self.s4.div_ceil(GROUP), self.height, 1)
    }
}

/// A u8 plane as the device holds it: rows of ceil(W/4) words, padding bytes 0.
pub fn pack_plane(p: &Plane) -> Vec<u32> {
    let s4 = p.width.div_ceil(4);
    let mut out = vec![0u32; s4 * p.height];
    for y in 0..p.height {
        for x in 0..p.width {
            out[y * s4 + x / 4] |= (p.get(x, y) as u32) << (8 * (x % 4));
        }
    }
    out
}

/// The inverse of [`pack_plane`].
pub fn unpack_plane(words: &[u32], width: usize, height: usize) -> Plane {
    let s4 = width.div_ceil(4);
    Plane::from_vec(
        width,
        height,
        (0..width * height)
            .map(|i| (words[(i / width) * s4 + (i % width) / 4] >> (8 * (i % width % 4))) as u8)
            .collect(),
    )
}

/// Records one evidence pass into `pass`.
pub fn record(pass: &mut wgpu::ComputePass<'_>, stage: &Stage, bind: &wgpu::BindGroup, p: &Params) {
    pass.set_pipeline(stage.pipeline("main"));
    pass.set_bind_group(0, bind, &[]);
    let (x, y, z) = p.groups();
    pass.dispatch_workgroups(x, y, z);
}

/// Runs the stage once on the device: E_k from damage_k and E_(k−1), read back whole.
pub fn run_once(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    stage: &Stage,
    p: &EvidenceParams,
    damage: &BitMask,
    previous: &Plane,
) -> Result<Plane> {
    let (w, h) = (damage.width, damage.height);
    let params = Params::new(w, h, p);
    let init = |label: &str, contents: &[u8], usage| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents,
            usage,
        })
    };
    let storage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC;
    let uniform = init(
        "evidence params",
        bytemuck::bytes_of(&params),
        wgpu::BufferUsages::UNIFORM,
    );
    let damage_buf = init("damage", bytemuck::cast_slice(&damage.words), storage);
    let prev_buf = init(
        "previous evidence",
        bytemuck::cast_slice(&pack_plane(previous)),
        storage,
    );
    let bytes = (params.s4 * params.height) as u64 * 4;
    let out = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("evidence"),
        size: bytes,
        usage: storage,
        mapped_at_creation: false,
    });
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("evidence staging"),
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bind = stage.bind(device, &[&uniform, &damage_buf, &prev_buf, &out]);
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        record(&mut pass, stage, &bind, &params);
    }
    enc.copy_buffer_to_buffer(&out, 0, &staging, 0, bytes);
    queue.submit([enc.finish()]);
    let slice = staging.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| Error::Gpu(format!("waiting for the evidence pass: {e}")))?;
    let view = slice
        .get_mapped_range()
        .map_err(|e| Error::Gpu(format!("reading the evidence back: {e}")))?;
    let words: &[u32] = bytemuck::cast_slice(&view);
    Ok(unpack_plane(words, w, h))
}

/// Compiles the stage.
pub fn build(device: &wgpu::Device) -> Result<Stage> {
    Stage::build(device, DEF, &Config::default()).map_err(Error::Gpu)
}
