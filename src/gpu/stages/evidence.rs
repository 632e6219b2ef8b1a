//! The evidence stage on the device (`shaders/evidence.wgsl`, mirrored by
//! [`crate::cpu::evidence`]): after the damage mask, E_k from damage_k, the net motion that
//! `net_motion` left in the counts and E_(k−1). The two evidence maps are the halves of
//! [`Resources::evidence`](crate::gpu::resources::Resources) and swap roles on accepted
//! frames, as the filtered planes do (`counts::STATE_CUR`); a skipped frame's indirect size is zero, so the history
//! stays. No pass and no buffers when `confirm.enabled` is false.

use wgpu::util::DeviceExt;

use crate::config::Config;
use crate::contract::NetMotion;
use crate::cpu::evidence::EvidenceParams;
use crate::error::{Error, Result};
use crate::frame::{BitMask, Plane};
use crate::gpu::counts;
use crate::gpu::plan::{Builder, FrameCtx, Pass, Step};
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
        pub damage_offset: u32,
        pub motion: u32,
        pub keep: u32,
        /// Bit 0: the assessable mask gates damage_k (at `gate_offset`); bit 1: the
        /// appearance check's gate_k does (at `appearance_offset`).
        pub gate: u32,
        pub gate_offset: u32,
        pub appearance_offset: u32,
    }
}

/// Invocations per workgroup along x (the shader's `@workgroup_size`).
const GROUP: u32 = 64;

impl Params {
    /// Damage at word `damage_offset` of its buffer; the gates in the same buffer where
    /// given: the assessable mask at `gate_offset`, the appearance check's gate_k at
    /// `appearance_offset`; `motion`: whether net_motion runs.
    pub fn new(
        width: usize,
        height: usize,
        p: &EvidenceParams,
        damage_offset: u32,
        gate_offset: Option<u32>,
        appearance_offset: Option<u32>,
        motion: bool,
    ) -> Self {
        Self {
            width: width as u32,
            height: height as u32,
            s4: width.div_ceil(4) as u32,
            s32: BitMask::stride_for(width) as u32,
            damage_offset,
            motion: motion as u32,
            keep: (1u32 << p.window) - 1,
            gate: gate_offset.is_some() as u32 | (appearance_offset.is_some() as u32) << 1,
            gate_offset: gate_offset.unwrap_or(0),
            appearance_offset: appearance_offset.unwrap_or(0),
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

/// The stage's pass (none when confirmation is off).
pub struct Evidence {
    pass: Option<Pass>,
}

impl Evidence {
    pub fn new(b: &Builder) -> Self {
        let (res, cfg) = (b.res, b.config);
        let Some(maps) = &res.evidence else {
            return Self { pass: None };
        };
        let g = res.geometry;
        let params = Params::new(
            g.width as usize,
            g.height as usize,
            &EvidenceParams {
                window: cfg.confirm.window,
            },
            res.arena.damage,
            cfg.assess.enabled.then_some(res.arena.assessable),
            cfg.appearance.enabled.then_some(res.arena.appearance),
            cfg.motion.enabled,
        );
        let buffer = b.uniform("evidence params", &params);
        let (x, y, z) = params.groups();
        // damage_k (and the gates) in, E_(k−1) in, E_k out.
        let masks_in = 1 + cfg.assess.enabled as u64 + cfg.appearance.enabled as u64;
        let bytes = masks_in * g.mask_traffic() + 2 * g.plane_traffic();
        let bufs = [&res.masks, &res.counts, maps];
        Self {
            pass: Some(b.pass("evidence", &DEF, "main", &buffer, &bufs, [x, y, z], bytes)),
        }
    }
}

impl Step for Evidence {
    fn passes<'a>(&'a self, _frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        out.extend(&self.pass);
    }
}

/// Records one evidence pass into `pass`.
pub fn record(pass: &mut wgpu::ComputePass<'_>, stage: &Stage, bind: &wgpu::BindGroup, p: &Params) {
    pass.set_pipeline(stage.pipeline("main"));
    pass.set_bind_group(0, bind, &[]);
    let (x, y, z) = p.groups();
    pass.dispatch_workgroups(x, y, z);
}

/// Runs the stage once on the device: E_k from damage_k (gated by `gate` where given), the
/// motion (written into a counts buffer as net_motion leaves it) and E_(k−1), read back whole.
#[allow(clippy::too_many_arguments)]
pub fn run_once(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    stage: &Stage,
    p: &EvidenceParams,
    damage: &BitMask,
    gate: Option<&BitMask>,
    motion: &NetMotion,
    previous: &Plane,
) -> Result<Plane> {
    let (w, h) = (damage.width, damage.height);
    // The gate follows damage_k in the masks buffer.
    let gate_offset = gate.map(|_| damage.words.len() as u32);
    let params = Params::new(w, h, p, 0, gate_offset, None, true);
    let mut count_words = vec![0u32; counts::WORDS as usize];
    count_words[counts::MOTION_DX as usize] = motion.dx as u32;
    count_words[counts::MOTION_DY as usize] = motion.dy as u32;
    count_words[counts::MOTION_CONFIDENCE as usize] =
        motion.confidence as u32 | (motion.lost as u32) << 16;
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
    let mut mask_words = damage.words.clone();
    if let Some(g) = gate {
        mask_words.extend_from_slice(&g.words);
    }
    let damage_buf = init("damage", bytemuck::cast_slice(&mask_words), storage);
    let counts_buf = init("counts", bytemuck::cast_slice(&count_words), storage);
    // STATE_CUR = 0: E_k goes into the first half, E_(k−1) comes from the second.
    let bytes = (params.s4 * params.height) as u64 * 4;
    let mut map_words = vec![0u32; (params.s4 * params.height) as usize];
    map_words.extend(pack_plane(previous));
    let maps = init("evidence maps", bytemuck::cast_slice(&map_words), storage);
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("evidence staging"),
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bind = stage.bind(device, &[&uniform, &damage_buf, &counts_buf, &maps]);
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        record(&mut pass, stage, &bind, &params);
    }
    enc.copy_buffer_to_buffer(&maps, 0, &staging, 0, bytes);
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
