//! The appearance check on the device (`shaders/appearance.wgsl`, mirrored by
//! [`crate::cpu::appearance`]): after the damage mask, per 16×16 tile the sums of I_k's R, G,
//! B over the candidates and over the water (`tiles`, from the filtered half holding I_k this
//! frame, `counts::STATE_CUR`). The gate itself — each tile judged from the sums around it —
//! has no pass of its own: it is `shaders/appearance_gate.wgsl`, which the evidence pass
//! includes and runs where it reads damage_k ([`super::evidence`], with [`Rule`] in its
//! uniforms), so gate_k is never written out and the frame has one dispatch fewer. No pass
//! and no buffer when `appearance.enabled` is false.

use crate::config::AppearanceConfig;
use crate::cpu::appearance::{tiles, TILE};
use crate::gpu::plan::{Builder, FrameCtx, Pass, Step};
use crate::gpu::resources::{groups, Geometry};
use crate::gpu::shader::{no_constants, uniform, Bind, StageDef, Uniform};

pub const DEF: StageDef = StageDef {
    name: "appearance",
    wgsl: include_str!("../../../shaders/appearance.wgsl"),
    includes: &["common"],
    entry_points: &["tiles"],
    bindings: &[
        Bind::Uniform,
        Bind::Read,
        Bind::Read,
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
    }
}

// The shader's TILE, and the evidence pass's, which applies the gate per 16×16 tile.
const _: () = assert!(TILE == 16);

/// u32 words of the tile sums buffer of a `width`×`height` frame.
pub fn tile_words(width: usize, height: usize) -> u64 {
    let (x, y) = tiles(width, height);
    (x * y * 8) as u64
}

/// The gate's uniforms (`AppearanceRule` of `shaders/appearance_gate.wgsl`), which the
/// evidence pass's `Params` carries.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Rule {
    pub tiles_x: u32,
    pub tiles_y: u32,
    pub tolerance: u32,
    pub reach: u32,
    pub min_reference: u32,
}

impl Rule {
    pub fn new(cfg: &AppearanceConfig, width: usize, height: usize) -> Self {
        let (tx, ty) = tiles(width, height);
        Self {
            tiles_x: tx as u32,
            tiles_y: ty as u32,
            tolerance: cfg.tolerance,
            reach: cfg.reach,
            min_reference: cfg.min_reference,
        }
    }

    /// Bytes of tile sums one judgment of a tile reads: the sums of the up to
    /// (2·reach + 1)² + 9 tiles around it, half of each tile's 8 words.
    pub fn judgment_bytes(&self) -> u64 {
        ((2 * self.reach + 1).pow(2) + 9) as u64 * 16
    }
}

/// The stage's pass: the tile sums.
pub struct Appearance {
    tiles: Option<Pass>,
}

impl Appearance {
    pub fn new(b: &Builder) -> Self {
        let res = b.res;
        let Some(sums) = &res.appearance_tiles else {
            return Self { tiles: None };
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
            },
        );
        let sum_bytes = tile_words(g.width as usize, g.height as usize) * 4;
        // R, G, B of I_k, FG and damage in; the sums out.
        let bytes = 3 * g.plane_traffic() + 2 * g.mask_traffic() + sum_bytes;
        let bufs = [&res.filtered, &res.masks, sums, &res.counts];
        let size = [groups(tx as u32, 8), groups(ty as u32, 8), 1];
        Self {
            tiles: Some(b.pass("appearance", &DEF, "tiles", &params, &bufs, size, bytes)),
        }
    }
}

impl Step for Appearance {
    fn passes<'a>(&'a self, _frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        out.extend(&self.tiles);
    }
}
