//! The assessable area on the device (`shaders/assessable.wgsl`, mirrored by
//! [`crate::cpu::assessable`]): after LSPD, two passes over 16×16 tiles — one workgroup for
//! the tile rules (LSPD per tile, the seed rule, the enclosed-hole rule, a barrier between
//! them), then the mask into the arena
//! ([`MaskArena::assessable`](crate::gpu::resources::MaskArena)) — which the evidence stage
//! then reads as its gate. No pass when `assess.enabled` is false.

use crate::cpu::assessable::{grid, AssessParams};
use crate::gpu::counts;
use crate::gpu::plan::{Builder, FrameCtx, Pass, Step};
use crate::gpu::resources::Geometry;
use crate::gpu::shader::{no_constants, uniform, Bind, StageDef, Uniform};

pub const DEF: StageDef = StageDef {
    name: "assessable",
    wgsl: include_str!("../../../shaders/assessable.wgsl"),
    includes: &["common"],
    entry_points: &["tiles", "expand"],
    bindings: &[Bind::Uniform, Bind::ReadWrite, Bind::Read, Bind::ReadWrite],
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
        pub out_offset: u32,
        pub window: u32,
        pub density_permille: u32,
        pub occupied_permille: u32,
        pub occupied_percent: u32,
        pub fill: u32,
        pub pitch_slot: u32,
    }
}

/// Words of the tile buffer for a `width`×`height` frame: counts, seeds, assessable tiles.
pub fn tile_words(width: usize, height: usize) -> u32 {
    let (tw, th) = grid(width, height);
    3 * (tw * th) as u32
}

/// The stage's two passes (none when `assess.enabled` is off).
pub struct Assessable {
    passes: Vec<Pass>,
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
            return Self { passes: Vec::new() };
        };
        let g = res.geometry;
        let (tw, th) = grid(g.width as usize, g.height as usize);
        let a = AssessParams::new(&b.config.assess);
        let params = b.uniform(
            "assessable params",
            &Params {
                frame: g,
                tiles_w: tw as u32,
                tiles_h: th as u32,
                lspd_offset: res.arena.lspd,
                out_offset: res.arena.assessable,
                window: a.window,
                density_permille: a.density_permille,
                occupied_permille: a.occupied_permille,
                occupied_percent: a.occupied_percent,
                fill: a.fill,
                pitch_slot: pitch.unwrap_or(counts::NONE),
            },
        );
        let n = (tw * th) as u32;
        let bufs = [&res.masks, &res.counts, tiles];
        let w = (2 * a.window as u64 + 1).pow(2);
        let passes = vec![
            // LSPD in, a count per tile out; the window's counts in, a seed per tile out; up
            // to 4·fill seeds in, one word out, per tile.
            b.pass(
                "assessable",
                &DEF,
                "tiles",
                &params,
                &bufs,
                [1, 1, 1],
                g.mask_traffic() + 4 * n as u64 * (w + 4 * a.fill as u64 + 4),
            ),
            // A tile word per mask word in, the mask out.
            b.pass(
                "assessable",
                &DEF,
                "expand",
                &params,
                &bufs,
                b.mask_groups(1),
                2 * g.mask_traffic(),
            ),
        ];
        Self { passes }
    }
}

impl Step for Assessable {
    fn passes<'a>(&'a self, _frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        out.extend(&self.passes);
    }
}

/// The most loop iterations a lane of `tiles` runs on a `width`×`height` frame with the
/// largest window and hole reach: every loop, each loop's final, exiting pass included.
/// llvmpipe silently ends every loop of an invocation once 65535 iterations in all have run
/// (shaders/README.md), and one workgroup does every tile.
#[cfg(test)]
fn tiles_loop_iterations(width: usize, height: usize) -> u32 {
    use crate::cpu::assessable::{MAX_HOLE, MAX_WINDOW, TILE};
    let (tw, th) = grid(width, height);
    let per_lane = ((tw * th) as u32).div_ceil(LANES);
    let side = 2 * MAX_WINDOW + 1;
    let per_tile = (TILE as u32 + 1) + (side + 1) * (side + 1) + (MAX_HOLE / 32 + 1);
    3 * (per_lane + 1) + per_lane * per_tile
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
