//! The assessable area on the device (`shaders/assessable.wgsl`, mirrored by
//! [`crate::cpu::assessable`]): after LSPD, one pass over 16×16 tiles — one workgroup for the
//! tile rules (LSPD per tile, the seed rule, the enclosed-hole rule, the gaps it leaves
//! enclosed by the area, a barrier between them)
//! — into the tile buffer ([`Resources::assess_tiles`](crate::gpu::resources::Resources)).
//! The mask, every pixel of an assessable tile, is not expanded on the device (a dispatch
//! saved): the evidence pass reads the assessable tiles as its gate
//! ([`super::evidence`]), and the readback copies them to the host, where [`expand`] makes
//! the mask every reader gets (coverage, sites, region marks, overlay, `--save assessable`).
//! With `assess.overshoot_inside` the same pass counts T_c inside the area for the
//! foreground's overshoot exclusion ([`crate::cpu::assessable::inside_counts`]), so it runs
//! after the background subtraction. No pass when `assess.enabled` is false.

use crate::cpu::assessable::{grid, AssessParams, TILE};
use crate::frame::BitMask;
use crate::gpu::counts;
use crate::gpu::plan::{Builder, FrameCtx, Pass, Step};
use crate::gpu::resources::Geometry;
use crate::gpu::shader::{no_constants, uniform, Bind, StageDef, Uniform};

pub const DEF: StageDef = StageDef {
    name: "assessable",
    wgsl: include_str!("../../../shaders/assessable.wgsl"),
    includes: &["common"],
    entry_points: &["tiles"],
    bindings: &[Bind::Uniform, Bind::Read, Bind::ReadWrite, Bind::ReadWrite],
    consts: &[("LANES", LANES)],
    uniforms: || vec![Params::layout(), Geometry::layout()],
    constants: no_constants,
    zero_workgroup_memory: true,
};

/// Lanes of the single workgroup of the tile rules.
const LANES: u32 = 256;

uniform! {
    /// `Params` of `shaders/assessable.wgsl`.
    pub struct Params {
        pub frame: Geometry,
        pub tiles_w: u32,
        pub tiles_h: u32,
        pub lspd_offset: u32,
        pub window: u32,
        pub density_permille: u32,
        pub occupied_permille: u32,
        pub occupied_percent: u32,
        pub fill: u32,
        pub fill_pitches: u32,
        pub pitch_slot: u32,
        pub inside: u32,
        pub temporal_offset: u32,
        pub mask_words: u32,
    }
}

/// Words of the tile buffer for a `width`×`height` frame: counts, seeds, filled tiles,
/// assessable tiles.
pub fn tile_words(width: usize, height: usize) -> u32 {
    let (tw, th) = grid(width, height);
    4 * (tw * th) as u32
}

/// Where the assessable tiles start in the tile buffer, in words (after counts, seeds and
/// filled tiles).
pub fn assessable_at(width: usize, height: usize) -> u32 {
    3 * tile_words(width, height) / 4
}

// A tile is half a mask word wide: [`expand`] fills 16 bits per tile.
const _: () = assert!(TILE == 16);

/// The assessable mask of a `width`×`height` frame from its assessable tiles (one word per
/// tile, row-major, 0 = not assessable): every pixel of an assessable tile, a mask word's
/// low half from tile 2·wx and its high half from tile 2·wx + 1, padding bits 0.
pub fn expand(tiles: &[u32], width: usize, height: usize) -> BitMask {
    let (tw, _) = grid(width, height);
    let stride = BitMask::stride_for(width);
    let mut words = vec![0u32; stride * height];
    for (y, row) in words.chunks_mut(stride.max(1)).enumerate() {
        let tile_row = &tiles[(y / TILE) * tw..];
        for (wx, word) in row.iter_mut().enumerate() {
            let half = |t: usize| {
                if t < tw && tile_row[t] != 0 {
                    0xffff
                } else {
                    0
                }
            };
            *word = half(2 * wx) | half(2 * wx + 1) << 16;
        }
        if let Some(last) = row.last_mut() {
            *last &= match width % 32 {
                0 => u32::MAX,
                r => (1u32 << r) - 1,
            };
        }
    }
    BitMask::from_words(width, height, words)
}

/// The stage's pass (none when `assess.enabled` is off).
pub struct Assessable {
    pass: Option<Pass>,
}

impl Assessable {
    /// The window follows the smoothed mesh pitch ([`counts::PITCH`]) when the pitch stage
    /// runs.
    pub fn new(b: &Builder) -> Self {
        Self::with_pitch_slot(b, b.config.pitch.enabled.then_some(counts::PITCH))
    }

    /// The passes, the window sized by the pitch (1/16 px) in count slot `pitch` where given.
    pub fn with_pitch_slot(b: &Builder, pitch: Option<u32>) -> Self {
        let res = b.res;
        let Some(tiles) = &res.assess_tiles else {
            return Self { pass: None };
        };
        let g = res.geometry;
        let (tw, th) = grid(g.width as usize, g.height as usize);
        let a = AssessParams::new(&b.config.assess);
        let inside = b.config.assess.overshoot_inside;
        let params = b.uniform(
            "assessable params",
            &Params {
                frame: g,
                tiles_w: tw as u32,
                tiles_h: th as u32,
                lspd_offset: res.arena.lspd,
                window: a.window,
                density_permille: a.density_permille,
                occupied_permille: a.occupied_permille,
                occupied_percent: a.occupied_percent,
                fill: a.fill,
                fill_pitches: a.fill_pitches,
                pitch_slot: pitch.unwrap_or(counts::NONE),
                inside: inside as u32,
                temporal_offset: res.arena.temporal,
                mask_words: g.mask_words(),
            },
        );
        let n = (tw * th) as u32;
        let bufs = [&res.masks, &res.counts, tiles];
        let w = (2 * a.window as u64 + 1).pow(2);
        // LSPD in, a count per tile out; the window's counts in, a seed per tile out; twice up
        // to 4·fill tiles in, one word out, per tile; with `inside`, the five T_c in.
        let pass = b.pass(
            "assessable",
            &DEF,
            "tiles",
            &params,
            &bufs,
            [1, 1, 1],
            (1 + 5 * inside as u64) * g.mask_traffic() + 4 * n as u64 * (w + 8 * a.fill as u64 + 5),
        );
        Self { pass: Some(pass) }
    }
}

impl Step for Assessable {
    fn passes<'a>(&'a self, _frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        out.extend(&self.pass);
    }
}

/// The most loop iterations a lane of `tiles` runs on a `width`×`height` frame with the
/// largest window and hole reach: every loop, each loop's final, exiting pass included.
/// llvmpipe silently ends every loop of an invocation once 65535 iterations in all have run
/// (shaders/README.md), and one workgroup does every tile.
#[cfg(test)]
fn tiles_loop_iterations(width: usize, height: usize) -> u32 {
    use crate::cpu::assessable::{MAX_HOLE, MAX_WINDOW, TILE};
    use crate::frame::PLANES;
    let (tw, th) = grid(width, height);
    let per_lane = ((tw * th) as u32).div_ceil(LANES);
    let side = 2 * MAX_WINDOW + 1;
    // The tile's LSPD rows; the window; the hole rule's reach, twice; the five T_c's rows
    // inside.
    let per_tile = (TILE as u32 + 1)
        + (side + 1) * (side + 1)
        + 2 * (MAX_HOLE / 32 + 1)
        + (PLANES as u32 + 1)
        + PLANES as u32 * (TILE as u32 + 1);
    4 * (per_lane + 1) + per_lane * per_tile
}

#[cfg(test)]
mod tests {
    /// Up to 3840×2160 (the size the other stages' loops are sized for) the tile rules stay
    /// within llvmpipe's loop budget.
    #[test]
    fn tiles_fit_the_llvmpipe_loop_budget() {
        let iterations = super::tiles_loop_iterations(3840, 2160);
        assert!(iterations < 60_000, "{iterations}");
    }
}
