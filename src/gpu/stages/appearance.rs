//! The appearance check on the device (`shaders/appearance.wgsl`, mirrored by
//! [`crate::cpu::appearance`]): after the damage mask, per 16×16 tile the sums of I_k's R, G,
//! B over the candidates and over the water (`tiles`, from the filtered half holding I_k this
//! frame, `counts::STATE_CUR`), then gate_k in the mask arena (`gate`), which the evidence stage
//! ANDs into damage_k. No pass and no buffer when `appearance.enabled` is false.

use crate::cpu::appearance::{tiles, TILE};
use crate::gpu::plan::{Builder, FrameCtx, Pass, Step};
use crate::gpu::resources::{groups, Geometry};
use crate::gpu::shader::{no_constants, uniform, Bind, StageDef, Uniform};

pub const DEF: StageDef = StageDef {
    name: "appearance",
    wgsl: include_str!("../../../shaders/appearance.wgsl"),
    includes: &["common"],
    entry_points: &["tiles", "gate"],
    bindings: &[
        Bind::Uniform,
        Bind::Read,
        Bind::ReadWrite,
        Bind::ReadWrite,
        Bind::Read,
    ],
    consts: &[],
    uniforms: || vec![Params::layout(), Geometry::layout()],
    constants: no_constants,
    zero_workgroup_memory: false,
};

uniform! {
    /// `Params` of `shaders/appearance.wgsl`.
    pub struct Params {
        pub frame: Geometry,
        pub tiles_x: u32,
        pub tiles_y: u32,
        pub plane_words: u32,
        pub fg_offset: u32,
        pub damage_offset: u32,
        pub gate_offset: u32,
        pub tolerance: u32,
        pub reach: u32,
        pub min_reference: u32,
    }
}

// The shader's TILE: the gate writes half a mask word per tile.
const _: () = assert!(TILE == 16);

/// u32 words of the tile sums buffer of a `width`×`height` frame.
pub fn tile_words(width: usize, height: usize) -> u64 {
    let (x, y) = tiles(width, height);
    (x * y * 8) as u64
}

/// The stage's passes: the tile sums, then the gate.
pub struct Appearance {
    tiles: Option<Pass>,
    gate: Option<Pass>,
}

impl Appearance {
    pub fn new(b: &Builder) -> Self {
        let (res, cfg) = (b.res, &b.config.appearance);
        let Some(sums) = &res.appearance_tiles else {
            return Self {
                tiles: None,
                gate: None,
            };
        };
        let g = res.geometry;
        let (tx, ty) = tiles(g.width as usize, g.height as usize);
        let params = b.uniform(
            "appearance params",
            &Params {
                frame: g,
                tiles_x: tx as u32,
                tiles_y: ty as u32,
                plane_words: g.plane_words(),
                fg_offset: res.arena.fg,
                damage_offset: res.arena.damage,
                gate_offset: res.arena.appearance,
                tolerance: cfg.tolerance,
                reach: cfg.reach,
                min_reference: cfg.min_reference,
            },
        );
        let sum_bytes = tile_words(g.width as usize, g.height as usize) * 4;
        // R, G, B of I_k, FG and damage in; the sums out.
        let bytes = 3 * g.plane_traffic() + 2 * g.mask_traffic() + sum_bytes;
        let bufs = [&res.filtered, &res.masks, sums, &res.counts];
        let size = [groups(tx as u32, 8), groups(ty as u32, 8), 1];
        let tiles = b.pass("appearance", &DEF, "tiles", &params, &bufs, size, bytes);
        // Every tile's sums read by the up to (2·reach + 1)² + 9 tiles around it; gate out.
        let reads = ((2 * cfg.reach + 1).pow(2) + 9) as u64 * sum_bytes / 2;
        let size = [groups(g.mask_row_words, 8), groups(ty as u32, 8), 1];
        let gate = b.pass(
            "appearance",
            &DEF,
            "gate",
            &params,
            &bufs,
            size,
            reads + g.mask_traffic(),
        );
        Self {
            tiles: Some(tiles),
            gate: Some(gate),
        }
    }
}

impl Step for Appearance {
    fn passes<'a>(&'a self, _frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        out.extend(&self.tiles);
        out.extend(&self.gate);
    }
}
