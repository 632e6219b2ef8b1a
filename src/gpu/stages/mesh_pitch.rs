//! Mesh pitch on the device (beyond the thesis, its 6.2; `shaders/mesh_pitch.wgsl`, mirrored
//! by `cpu::mesh_pitch`): LSPD_k's autocorrelation along rows, columns and diagonals at two
//! scales (LSPD_k and its 4×4 OR-pooled copy, built once per frame by `pool` into the stage's
//! buffer beside a padded copy of LSPD_k), then one invocation picks the period, smooths it
//! over the last frames and leaves it in the counts (`counts::PITCH`, kept between frames for
//! the stages that scale with the mesh) — three dispatches, no CPU round trip.
//!
//! With the net motion on (`motion.enabled`, as in every preset) this step records no pass;
//! the net motion's step runs the stage in one dispatch:
//! * its pool pass, which reads LSPD_k in the same 4×4 cells right before, writes this
//!   stage's copies as well (`net_motion.wgsl`'s `pool_pitch`, the layout in
//!   `shaders/pitch_masks.wgsl`; the copies live in
//!   [`Resources::pitch_masks`](crate::gpu::resources::Resources) for that): one read of
//!   LSPD_k and one dispatch fewer;
//! * it records this stage's `correlate` ([`correlate_pass`]) after its `coarse`;
//! * its `refine_pick` runs the pick (`shaders/pitch_pick.wgsl`, which `pick` runs too) after
//!   the net motion's refine, which decides whether the motion holds, as the pick's strays
//!   need: one dispatch fewer. The scores are in `Resources::pitch_scores` for that.
//!
//! With `pitch.thread_sign` the same pool pass copies the V plane's two high-pass signs
//! (which `pixel_masks` writes and counts), the thread mask (the sign with fewer pixels)
//! first, `correlate` scores them as a third and fourth curve set at the fine scale's lags,
//! and `pick` takes the sign's period when LSPD_k's confidence is low and the sign's higher
//! (`cpu::mesh_pitch::pick_with_threads`).

use crate::config::Config;
use crate::contract::MeshPitch;
use crate::cpu::mesh_pitch::{
    PitchParams, CHALLENGER_CONFIDENCE, CHALLENGER_FRAMES, COARSE_MIN_LAG, COARSE_ROW_STEP,
    DENSER_LONGER_PERCENT, DIRECTIONS, HARMONICS, LATTICE_EIGHTHS, MAX_LAGS, MAX_WINDOW, MIN_LAG,
    PARTNER_SHARE, POOL, ROW_STEP, SHORTEST_QUARTERS, SUBPIXEL,
};
use crate::gpu::counts;
use crate::gpu::plan::{Builder, FrameCtx, Pass, Step};
use crate::gpu::resources::{groups, Geometry};
use crate::gpu::shader::{concat_consts, no_constants, uniform, Bind, StageDef, Uniform};

/// The constants `shaders/pitch_pick.wgsl` reads, for each stage that includes it (this one
/// and the net motion, whose `refine_pick` runs the pick).
pub const PICK_CONSTS: [(&str, u32); 13] = [
    ("MIN_LAG", MIN_LAG),
    ("COARSE_MIN_LAG", COARSE_MIN_LAG),
    ("POOL", POOL),
    ("MAX_LAGS", MAX_LAGS),
    ("HARMONICS", HARMONICS),
    ("MAX_WINDOW", MAX_WINDOW),
    ("CHALLENGER_FRAMES", CHALLENGER_FRAMES),
    ("CHALLENGER_CONFIDENCE", CHALLENGER_CONFIDENCE),
    ("SUBPIXEL", SUBPIXEL),
    ("LATTICE_EIGHTHS", LATTICE_EIGHTHS),
    ("SHORTEST_QUARTERS", SHORTEST_QUARTERS),
    ("DENSER_LONGER_PERCENT", DENSER_LONGER_PERCENT),
    ("PARTNER_SHARE", PARTNER_SHARE as u32),
];

const CONSTS: [(&str, u32); 16] = concat_consts(
    [
        ("ROW_STEP", ROW_STEP as u32),
        ("COARSE_ROW_STEP", COARSE_ROW_STEP as u32),
        ("PAD", PAD),
    ],
    PICK_CONSTS,
);

pub const DEF: StageDef = StageDef {
    name: "mesh_pitch",
    wgsl: include_str!("../../../shaders/mesh_pitch.wgsl"),
    includes: &["common", "pitch_masks", "pitch_pick"],
    entry_points: &["pool", "correlate", "pick"],
    bindings: &[
        Bind::Uniform,
        Bind::Read,
        Bind::ReadWrite,
        Bind::ReadWrite,
        Bind::ReadWrite,
    ],
    consts: &CONSTS,
    uniforms: || vec![Params::layout(), Geometry::layout(), PitchPick::layout()],
    constants: no_constants,
    zero_workgroup_memory: true,
};

/// Sampled rows per invocation of the correlate pass.
const BAND_ROWS: u32 = 8;
/// Zero words on either side of each row of the stage's copies of the masks: the largest
/// shift `correlate` reads, MAX_LAGS + 3 px (its last group of 4 lags), stays within them.
pub const PAD: u32 = (MAX_LAGS + 3) / 32 + 1;

/// The pooled mask's width, height and words per row.
fn coarse_size(g: &Geometry) -> (u32, u32, u32) {
    let (width, height) = (g.width.div_ceil(POOL), g.height.div_ceil(POOL));
    (width, height, width.div_ceil(32))
}

/// The thread mask's offset in the net motion's params when there is none.
pub const NO_THREADS: u32 = u32::MAX;

/// Fine-scale masks the stage copies besides LSPD_k when `threads`: the thread mask and the
/// other sign.
fn sides(threads: bool) -> u32 {
    2 * threads as u32
}

/// Words of the stage's copies of the masks (`shaders/pitch_masks.wgsl`): LSPD_k's rows, then
/// the pooled ones, then (`threads`) the thread mask's and the other sign's, each between
/// PAD zero words.
pub fn masks_words(g: &Geometry, threads: bool) -> u32 {
    let (_, coarse_height, coarse_row_words) = coarse_size(g);
    let fine = g.height * (g.mask_row_words + 2 * PAD);
    fine * (1 + sides(threads)) + coarse_height * (coarse_row_words + 2 * PAD)
}

/// Bytes the pooling moves for the copies: LSPD_k's rows written with their padding, the
/// pooled words, and (`threads`) the two signs read and written the same way.
pub fn pool_writes(g: &Geometry, threads: bool) -> u64 {
    let (_, coarse_height, coarse_row_words) = coarse_size(g);
    let fine = 4 * (g.height * (g.mask_row_words + 2 * PAD)) as u64;
    let sign_copies = sides(threads) as u64 * (g.mask_traffic() + fine);
    fine + 4 * (coarse_row_words * coarse_height) as u64 + sign_copies
}

uniform! {
    /// `PitchPick` of `shaders/pitch_pick.wgsl`: what the pick reads (and `correlate` its lags),
    /// nested in this stage's params and in the net motion's, whose `refine_pick` runs it.
    pub struct PitchPick {
        pub fine_lags: u32,
        pub coarse_lags: u32,
        pub min_pixels: u32,
        pub min_confidence: u32,
        pub window: u32,
        /// Strays (`cpu::mesh_pitch::smooth`), judged only when `motion` (the net motion
        /// runs) and it is not lost.
        pub max_jump_percent: u32,
        pub stray_frames: u32,
        pub motion: u32,
        /// Lags of the thread mask (0: none) and the LSPD_k confidence under which its pitch
        /// may replace LSPD_k's (`cpu::mesh_pitch::pick_with_threads`).
        pub thread_lags: u32,
        pub thread_sign_below: u32,
        pub pad0: u32,
        pub pad1: u32,
    }
}

impl PitchPick {
    pub fn new(cfg: &Config, g: &Geometry) -> Self {
        let pp = PitchParams::new(&cfg.pitch, g.width as usize, g.height as usize);
        Self {
            fine_lags: pp.fine_lags,
            coarse_lags: pp.coarse_lags,
            min_pixels: pp.min_pixels,
            min_confidence: pp.min_confidence,
            window: pp.window,
            max_jump_percent: pp.max_jump_percent,
            stray_frames: pp.stray_frames,
            motion: cfg.motion.enabled as u32,
            thread_lags: pp.thread_lags,
            thread_sign_below: pp.thread_sign_below,
            pad0: 0,
            pad1: 0,
        }
    }

    /// u32 words of the scores buffer: three counts per (scale, direction, lag), then the
    /// history ring, its head, fill, frames held off, the strays' reference and the
    /// challenger (pitch, count).
    fn score_words(&self) -> u32 {
        let entries =
            DIRECTIONS.len() as u32 * (self.fine_lags + self.coarse_lags + 2 * self.thread_lags);
        3 * entries + 2 * MAX_WINDOW + 6
    }
}

/// u32 words of the stage's scores buffer ([`Resources::pitch_scores`](crate::gpu::resources::Resources),
/// there because the net motion's `refine_pick` picks from it too).
pub fn score_words(cfg: &Config, g: &Geometry) -> u32 {
    PitchPick::new(cfg, g).score_words()
}

uniform! {
    pub struct Params {
        pub frame: Geometry,
        /// LSPD_k in the mask arena.
        pub lspd_offset: u32,
        pub band_rows: u32,
        pub fine_bands: u32,
        pub coarse_bands: u32,
        /// The pooled mask: width, height, words per row.
        pub coarse_width: u32,
        pub coarse_height: u32,
        pub coarse_row_words: u32,
        /// The V plane's two signs in the arena, which `pool` copies when the pick's
        /// `thread_lags` > 0.
        pub threads_offset: u32,
        pub pick: PitchPick,
    }
}

/// The stage's passes (none when `pitch.enabled` is false, and none either with the net
/// motion on: its step records this stage's `correlate` between its own `coarse` and
/// `refine_pick`, whose pick takes the place of `pick`, and its pool pass writes the copies).
pub struct MeshPitchStep {
    passes: Vec<Pass>,
}

impl MeshPitchStep {
    pub fn new(b: &Builder) -> Self {
        let cfg = b.config;
        let passes = match (cfg.pitch.enabled, cfg.motion.enabled) {
            (true, false) => passes(b, &["pool", "correlate", "pick"]),
            _ => Vec::new(),
        };
        Self { passes }
    }
}

/// The stage's `correlate` pass, which the net motion's step records when both are on.
pub fn correlate_pass(b: &Builder) -> Pass {
    passes(b, &["correlate"]).pop().expect("one pass")
}

/// The stage's passes of `entries`, in that order (`pitch.enabled`).
fn passes(b: &Builder, entries: &[&str]) -> Vec<Pass> {
    let (res, cfg) = (b.res, b.config);
    let g = res.geometry;
    let pick = PitchPick::new(cfg, &g);
    let sampled_rows = g.height.div_ceil(ROW_STEP as u32);
    let fine_bands = sampled_rows.div_ceil(BAND_ROWS);
    let (coarse_width, coarse_height, coarse_row_words) = coarse_size(&g);
    let coarse_sampled = coarse_height.div_ceil(COARSE_ROW_STEP as u32);
    let coarse_bands = coarse_sampled.div_ceil(BAND_ROWS);
    let params = Params {
        frame: g,
        lspd_offset: res.arena.lspd,
        band_rows: BAND_ROWS,
        fine_bands,
        coarse_bands,
        coarse_width,
        coarse_height,
        coarse_row_words,
        threads_offset: res.arena.threads,
        pick,
    };
    let buffer = b.uniform("mesh_pitch params", &params);
    let directions = DIRECTIONS.len() as u32;
    let scores = res
        .pitch_scores
        .as_ref()
        .expect("allocated with pitch.enabled");
    let words = res
        .pitch_masks
        .as_ref()
        .expect("allocated with pitch.enabled");
    let threads = pick.thread_lags > 0;
    let fine_words = g.height * (g.mask_row_words + 2 * PAD) * (1 + sides(threads));
    let coarse_words = coarse_height * (coarse_row_words + 2 * PAD);
    let bufs = [&res.masks, words, scores, &res.counts];
    let pooled = coarse_row_words * coarse_height;
    // LSPD_k in; its copy and the pooled mask out.
    let pool_bytes = g.mask_traffic() + pool_writes(&g, threads);
    // The sampled rows of both scales (and of the two signs), and every row once more as
    // the shifted copy.
    let sampled = sampled_rows * (g.mask_row_words + 2 * PAD) * (1 + sides(threads))
        + coarse_sampled * (coarse_row_words + 2 * PAD);
    let correlate_bytes = 4 * (sampled + fine_words + coarse_words) as u64;
    let groups4 = |lags: u32| lags.div_ceil(4);
    let invocations = directions
        * (groups4(pick.fine_lags) * fine_bands
            + groups4(pick.coarse_lags) * coarse_bands
            + 2 * groups4(pick.thread_lags) * fine_bands);
    entries
        .iter()
        .map(|&entry| {
            let (size, bytes) = match entry {
                "pool" => ([groups(pooled, 64), 1, 1], pool_bytes),
                "correlate" => ([groups(invocations, 64), 1, 1], correlate_bytes),
                "pick" => ([1, 1, 1], pick_bytes(&pick)),
                _ => unreachable!("mesh_pitch has no entry point {entry}"),
            };
            b.pass("mesh_pitch", &DEF, entry, &buffer, &bufs, size, bytes)
        })
        .collect()
}

/// Bytes the pick moves: the scores read and cleared.
pub fn pick_bytes(pick: &PitchPick) -> u64 {
    pick.score_words() as u64 * 8
}

impl Step for MeshPitchStep {
    fn passes<'a>(&'a self, _frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        out.extend(&self.passes);
    }
}

/// The pitch `pick` left in the counts (`None` when the stage is off).
pub fn decode(words: &[u32], enabled: bool) -> Option<MeshPitch> {
    enabled.then(|| MeshPitch {
        pitch16: words[counts::PITCH as usize],
        confidence: words[counts::PITCH_CONFIDENCE as usize] as u16,
        frame_pitch16: words[counts::PITCH_FRAME as usize],
        frame_confidence: words[counts::PITCH_FRAME_CONFIDENCE as usize] as u16,
    })
}
