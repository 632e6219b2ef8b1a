//! The evidence stage on the device (`shaders/evidence.wgsl`, mirrored by
//! [`crate::cpu::evidence`]): after the damage mask, E_k from damage_k, the net motion that
//! `net_motion` left in the counts and E_(k−1). The two evidence maps are the halves of
//! [`Resources::evidence`](crate::gpu::resources::Resources) and swap roles on accepted
//! frames, as the filtered planes do (`counts::STATE_CUR`); a skipped frame's indirect size is
//! zero, so the history stays. No pass and no buffers when `confirm.enabled` is false.
//!
//! The pass also applies two other stages' gates, per 16×16 tile, without either being
//! expanded to a mask first (one dispatch each saved): the assessable stage's tile words
//! ([`super::assessable`], its `tiles` pass) and the appearance check's gate, which it judges
//! itself from the appearance tile sums (`shaders/appearance_gate.wgsl`, [`appearance::Rule`]):
//! an invocation takes one evidence word through a tile's 16 rows, so it takes its tile's
//! gates once (each tile judged by its four word columns: sharing one judgment through
//! workgroup memory and a barrier was dearer on llvmpipe, shaders/README.md). Their rules stay those stages' (their shaders and CPU mirrors); only where
//! they run moved.

use wgpu::util::DeviceExt;

use super::{appearance, assessable};
use crate::config::Config;
use crate::contract::NetMotion;
use crate::cpu::evidence::EvidenceParams;
use crate::error::{Error, Result};
use crate::frame::{BitMask, Plane};
use crate::gpu::counts;
use crate::gpu::plan::{Builder, FrameCtx, Pass, Step};
use crate::gpu::resources::groups;
use crate::gpu::shader::{no_constants, uniform, Bind, Stage, StageDef, Uniform};

pub const DEF: StageDef = StageDef {
    name: "evidence",
    wgsl: include_str!("../../../shaders/evidence.wgsl"),
    includes: &["appearance_gate"],
    entry_points: &["main"],
    bindings: &[
        Bind::Uniform,
        Bind::Read,
        Bind::Read,
        Bind::ReadWrite,
        Bind::Read,
        Bind::Read,
    ],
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
        /// Bit 0: damage_k counts only on assessable tiles (binding 4 from word
        /// `assessable_at`); bit 1: only on tiles that pass the appearance check (the tile
        /// sums at binding 5).
        pub gate: u32,
        pub assessable_at: u32,
        /// The tile grid and the appearance rule ([`appearance::Rule`]).
        pub tiles_x: u32,
        pub tiles_y: u32,
        pub tolerance: u32,
        pub reach: u32,
        pub min_reference: u32,
        /// The centre of the motion's rotation and scale (`EvidenceParams::centre`).
        pub centre_x: i32,
        pub centre_y: i32,
    }
}

/// Invocations per workgroup along x (the shader's `@workgroup_size`); along y, one
/// invocation per tile row of `TILE` rows.
const GROUP: u32 = 64;
const TILE: u32 = 16;

// Both gates' tiles are 16×16.
const _: () = assert!(
    crate::cpu::appearance::TILE == TILE as usize && crate::cpu::assessable::TILE == TILE as usize
);

impl Params {
    /// Damage at word `damage_offset` of its buffer; the gates where given: the assessable
    /// tiles from word `assessable_at` of theirs, the appearance rule over its tile sums;
    /// `motion`: whether net_motion runs.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        width: usize,
        height: usize,
        p: &EvidenceParams,
        damage_offset: u32,
        assessable_at: Option<u32>,
        appearance: Option<appearance::Rule>,
        motion: bool,
    ) -> Self {
        let rule = appearance.unwrap_or_default();
        Self {
            width: width as u32,
            height: height as u32,
            s4: width.div_ceil(4) as u32,
            s32: BitMask::stride_for(width) as u32,
            damage_offset,
            motion: motion as u32,
            keep: (1u32 << p.window) - 1,
            gate: assessable_at.is_some() as u32 | (appearance.is_some() as u32) << 1,
            assessable_at: assessable_at.unwrap_or(0),
            tiles_x: width.div_ceil(TILE as usize) as u32,
            tiles_y: height.div_ceil(TILE as usize) as u32,
            tolerance: rule.tolerance,
            reach: rule.reach,
            min_reference: rule.min_reference,
            centre_x: p.centre.0,
            centre_y: p.centre.1,
        }
    }

    /// Workgroups of one dispatch: evidence words of a row by tile rows.
    pub fn groups(&self) -> (u32, u32, u32) {
        (groups(self.s4, GROUP), groups(self.height, TILE), 1)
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
        let (w, h) = (g.width as usize, g.height as usize);
        let rule = res
            .appearance_tiles
            .as_ref()
            .map(|_| appearance::Rule::new(&cfg.appearance, w, h));
        let params = Params::new(
            w,
            h,
            &EvidenceParams::new(cfg.confirm.window, w, h),
            res.arena.damage,
            res.assess_tiles
                .as_ref()
                .map(|_| assessable::assessable_at(w, h)),
            rule,
            cfg.motion.enabled,
        );
        let buffer = b.uniform("evidence params", &params);
        let (x, y, z) = params.groups();
        // damage_k in, E_(k−1) in, E_k out; per invocation (an evidence word of a tile row)
        // one assessable tile word, and one judgment of its tile's appearance.
        let invocations = (params.s4 * params.tiles_y) as u64;
        let assess_bytes = res.assess_tiles.as_ref().map_or(0, |_| invocations * 4);
        let appearance_bytes = invocations * rule.map_or(0, |r| r.judgment_bytes());
        let bytes = g.mask_traffic() + 2 * g.plane_traffic() + assess_bytes + appearance_bytes;
        // A gate's binding, when its stage is off, is another read-only buffer.
        let assess = res.assess_tiles.as_ref().unwrap_or(&res.counts);
        let sums = res.appearance_tiles.as_ref().unwrap_or(&res.counts);
        let bufs = [&res.masks, &res.counts, maps, assess, sums];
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

/// Runs the stage once on the device: E_k from damage_k (gated by the assessable tiles where
/// given: one word per 16×16 tile, row-major, 0 = not assessable, as the assessable stage
/// leaves them), the motion (written into a counts buffer as net_motion leaves it) and
/// E_(k−1), read back whole. The appearance gate is tested with its stage
/// (`tests/gpu_stages.rs`).
#[allow(clippy::too_many_arguments)]
pub fn run_once(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    stage: &Stage,
    p: &EvidenceParams,
    damage: &BitMask,
    assessable: Option<&[u32]>,
    motion: &NetMotion,
    previous: &Plane,
) -> Result<Plane> {
    let (w, h) = (damage.width, damage.height);
    let params = Params::new(w, h, p, 0, assessable.map(|_| 0), None, true);
    let mut count_words = vec![0u32; counts::WORDS as usize];
    count_words[counts::MOTION_DX as usize] = motion.dx as u32;
    count_words[counts::MOTION_DY as usize] = motion.dy as u32;
    count_words[counts::MOTION_CONFIDENCE as usize] =
        motion.confidence as u32 | (motion.lost as u32) << 16;
    count_words[counts::MOTION_SCALE as usize] = motion.scale as u32;
    count_words[counts::MOTION_ROTATION as usize] = motion.rotation as u32;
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
    let counts_buf = init("counts", bytemuck::cast_slice(&count_words), storage);
    let tiles_buf = assessable.map(|t| init("assessable tiles", bytemuck::cast_slice(t), storage));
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
    // Gates off: another read-only buffer in their bindings.
    let tiles = tiles_buf.as_ref().unwrap_or(&counts_buf);
    let bind = stage.bind(
        device,
        &[
            &uniform,
            &damage_buf,
            &counts_buf,
            &maps,
            tiles,
            &counts_buf,
        ],
    );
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
