//! Net motion on the device (beyond the thesis, its 6.4; `shaders/net_motion.wgsl`, mirrored
//! by `cpu::net_motion`): LSPD_k pooled, every coarse shift scored against LSPD_{k−1}'s pooled
//! mask, then one workgroup picks, refines at full resolution and writes the result into the
//! counts (and the prior for the next frame) — three dispatches, no CPU round trip.
//!
//! The pool pass also makes LSPD_k (`shaders/lspd_word.wgsl`, the LSPD stage's word, from the
//! five sharpness masks), so with the net motion on the LSPD stage records no pass
//! ([`super::lspd`]): the pass that reads LSPD_k right after it is made computes it instead,
//! one dispatch fewer every frame.
//!
//! With the mesh pitch on, this step runs that stage too ([`super::mesh_pitch`], which then
//! records no pass), in one dispatch instead of three:
//! * the pool pass is the shader's `pool_pitch`, which also writes the mesh pitch's copies of
//!   LSPD_k (`shaders/pitch_masks.wgsl`): both stages pool LSPD_k in 4×4 cells right after it
//!   is made, so one pass reads it for both;
//! * the mesh pitch's `correlate` runs after `coarse`;
//! * the last pass is `refine_pick`: the refine, then the mesh pitch's pick
//!   (`shaders/pitch_pick.wgsl`), which needs to know whether this frame's motion holds.

use crate::contract::NetMotion;
use crate::cpu::mesh_pitch::POOL;
use crate::cpu::net_motion::{
    MotionParams, CELL, SIDE_RADIUS, SIDE_ROWS, WINDOW_MAX_ROWS, WINDOW_MAX_WORDS,
};
use crate::gpu::counts;
use crate::gpu::plan::{Builder, FrameCtx, Pass, Step};
use crate::gpu::resources::{groups, Geometry};
use crate::gpu::shader::{concat_consts, no_constants, uniform, Bind, StageDef, Uniform};
use crate::gpu::stages::mesh_pitch;

// With the mesh pitch's pick (`refine_pick`), sized as in its own stage.
const CONSTS: [(&str, u32); 19] = concat_consts(
    [
        ("CELL", CELL as u32),
        ("SIDE_ROWS", SIDE_ROWS as u32),
        ("PAD", mesh_pitch::PAD),
        ("NO_THREADS", mesh_pitch::NO_THREADS),
        ("WINDOW_MAX_WORDS", WINDOW_MAX_WORDS as u32),
        ("WINDOW_MAX_ROWS", WINDOW_MAX_ROWS as u32),
    ],
    mesh_pitch::PICK_CONSTS,
);

pub const DEF: StageDef = StageDef {
    name: "net_motion",
    wgsl: include_str!("../../../shaders/net_motion.wgsl"),
    includes: &[
        "common",
        "mask_read",
        "lspd_word",
        "pitch_masks",
        "pitch_pick",
    ],
    entry_points: &["pool", "pool_pitch", "coarse", "refine", "refine_pick"],
    bindings: &[
        Bind::Uniform,
        Bind::ReadWrite,
        Bind::ReadWrite,
        Bind::ReadWrite,
        Bind::ReadWrite,
        Bind::ReadWrite,
        Bind::ReadWrite,
    ],
    consts: &CONSTS,
    uniforms: || {
        vec![
            Params::layout(),
            Geometry::layout(),
            mesh_pitch::PitchPick::layout(),
        ]
    },
    constants: no_constants,
    zero_workgroup_memory: true,
};

// `pool_pitch` pools the mesh pitch's cells where it pools its own.
const _: () = assert!(CELL == POOL as usize);
// `refine`'s side windows: its 13×13 shifts, 52 lanes and `side` counts are sized by it.
const _: () = assert!(SIDE_RADIUS == 6);

/// Rows of the pooled masks per invocation of the coarse pass.
const BAND_ROWS: u32 = 32;

uniform! {
    pub struct Params {
        pub frame: Geometry,
        /// LSPD_k in the mask arena.
        pub lspd_offset: u32,
        /// The five sharpness masks LSPD_k is made from (`mask_words` apart) and its median.
        pub sharp_offset: u32,
        pub mask_words: u32,
        pub median_size: u32,
        /// The pooled masks: width, height (cells), words per row.
        pub pooled_width: u32,
        pub pooled_height: u32,
        pub pooled_row_words: u32,
        /// Coarse search radius, cells.
        pub rc: i32,
        pub pool_min: u32,
        pub tie_permille: u32,
        pub min_pixels: u32,
        pub min_confidence: u32,
        pub side_min_pixels: u32,
        pub has_previous: u32,
        pub band_rows: u32,
        /// The similarity's side windows (`cpu::net_motion::side_windows`): first words and
        /// width in words (0: none).
        pub side_left: u32,
        pub side_right: u32,
        pub side_words: u32,
        /// The mesh pitch's thread mask pair in the arena, copied by `pool_pitch`
        /// ([`mesh_pitch::NO_THREADS`]: none).
        pub threads_offset: u32,
        pub pad0: u32,
        /// The mesh pitch's pick, which `refine_pick` runs.
        pub pitch: mesh_pitch::PitchPick,
    }
}

/// The stage's buffers and passes (none when `motion.enabled` is false).
pub struct NetMotionStep {
    params: Params,
    buffer: wgpu::Buffer,
    passes: Vec<Pass>,
}

impl NetMotionStep {
    pub fn new(b: &Builder) -> Self {
        let (res, cfg) = (b.res, b.config);
        let g = res.geometry;
        let mp = MotionParams::new(&cfg.motion, g.width as usize, g.height as usize);
        let cell = CELL as u32;
        let (pw, ph) = (g.width.div_ceil(cell), g.height.div_ceil(cell));
        let prw = pw.div_ceil(32);
        let params = Params {
            frame: g,
            lspd_offset: res.arena.lspd,
            sharp_offset: res.arena.sharp,
            mask_words: g.mask_words(),
            median_size: cfg.lspd.median_size,
            pooled_width: pw,
            pooled_height: ph,
            pooled_row_words: prw,
            rc: mp.rc,
            pool_min: mp.pool_min,
            tie_permille: mp.tie_permille,
            min_pixels: mp.min_pixels,
            min_confidence: cfg.motion.min_confidence,
            side_min_pixels: mp.side_min_pixels,
            has_previous: 0,
            band_rows: BAND_ROWS,
            side_left: mp.sides.map_or(0, |s| s.left as u32),
            side_right: mp.sides.map_or(0, |s| s.right as u32),
            side_words: mp.sides.map_or(0, |s| s.words as u32),
            threads_offset: if cfg.pitch.threads() {
                res.arena.threads
            } else {
                mesh_pitch::NO_THREADS
            },
            pad0: 0,
            pitch: mesh_pitch::PitchPick::new(cfg, &g),
        };
        let buffer = b.uniform("net_motion params", &params);
        let mut passes = Vec::new();
        if cfg.motion.enabled {
            let storage = |label, words: u32| {
                b.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size: words as u64 * 4,
                    usage: wgpu::BufferUsages::STORAGE,
                    mapped_at_creation: false,
                })
            };
            // LSPD_k and LSPD_{k−1}, then both pooled masks.
            let history = storage("motion history", 2 * g.mask_words() + 2 * prw * ph);
            let n = (2 * mp.rc + 1) as u32;
            // Three counts per coarse shift, then the prior.
            let scores = storage("motion scores", 3 * n * n + 2);
            // `pool` and `refine` leave bindings 5 and 6 alone: placeholder words without
            // the mesh pitch.
            let placeholder;
            let (pitch_masks, pitch_scores) = match (&res.pitch_masks, &res.pitch_scores) {
                (Some(masks), Some(scores)) => (masks, scores),
                _ => {
                    placeholder = storage("no mesh pitch", 1);
                    (&placeholder, &placeholder)
                }
            };
            let bufs = [
                &res.masks,
                &history,
                &scores,
                &res.counts,
                pitch_masks,
                pitch_scores,
            ];
            let mask = g.mask_traffic();
            let pooled = (prw * ph) as u64 * 4;
            let pitch = cfg.pitch.enabled;
            let (pool, pitch_bytes) = match pitch {
                true => (
                    "pool_pitch",
                    mesh_pitch::pool_writes(&g, cfg.pitch.threads()),
                ),
                false => ("pool", 0),
            };
            let lanes = n.div_ceil(16) * n * ph.div_ceil(BAND_ROWS);
            let pass = |entry, groups, bytes| {
                b.pass("net_motion", &DEF, entry, &buffer, &bufs, groups, bytes)
            };
            passes = vec![
                // The five sharpness masks in, LSPD_k, its copy and pooled mask out (and the
                // mesh pitch's).
                pass(
                    pool,
                    [groups(prw, 8), groups(ph, 8), 1],
                    7 * mask + pooled + pitch_bytes,
                ),
                // Both pooled masks in.
                pass("coarse", [groups(lanes, 64), 1, 1], 2 * pooled),
            ];
            if pitch {
                passes.push(mesh_pitch::correlate_pass(b));
            }
            // The central quarter of both LSPD masks in, twice (and the side windows); the
            // mesh pitch's scores read and cleared.
            passes.push(match pitch {
                true => pass(
                    "refine_pick",
                    [1, 1, 1],
                    mask + mesh_pitch::pick_bytes(&params.pitch),
                ),
                false => pass("refine", [1, 1, 1], mask),
            });
        }
        Self {
            params,
            buffer,
            passes,
        }
    }
}

impl Step for NetMotionStep {
    fn passes<'a>(&'a self, _frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        out.extend(&self.passes);
    }

    fn prepare(&self, queue: &wgpu::Queue, frame: &FrameCtx) {
        if !self.passes.is_empty() {
            let params = Params {
                has_previous: frame.has_previous as u32,
                ..self.params
            };
            queue.write_buffer(&self.buffer, 0, bytemuck::bytes_of(&params));
        }
    }
}

/// The motion `refine` left in the counts (lost when the stage is off).
pub fn decode(words: &[u32], enabled: bool) -> NetMotion {
    if !enabled {
        return NetMotion::LOST;
    }
    let confidence = words[counts::MOTION_CONFIDENCE as usize];
    NetMotion {
        dx: words[counts::MOTION_DX as usize] as i32,
        dy: words[counts::MOTION_DY as usize] as i32,
        confidence: (confidence & 0xffff) as u16,
        lost: confidence >> 16 == 1,
        scale: words[counts::MOTION_SCALE as usize] as i32,
        rotation: words[counts::MOTION_ROTATION as usize] as i32,
    }
}
