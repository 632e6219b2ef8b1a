//! Net motion (beyond the thesis; its section 6.4): the displacement of the net from the
//! previous accepted frame to this one, by coarse-to-fine binary correlation of LSPD masks.
//! Mirrors `shaders/net_motion.wgsl`, one function per entry point, inputs in binding order.
//!
//! The thesis proposes tracking "the motion of the whole foreground" so that a damage point
//! can be kept only where it "appeared at the same relative position over several previous
//! frames". LSPD_k marks the net's threads (and ropes, algae, textured fish) and ignores
//! smooth fish, open water and flicker (it is a local contrast, not a level), so the shift
//! that best overlays LSPD_{k−1} on LSPD_k is the net's motion.
//!
//! 1. [`pool`]: LSPD_k reduced to cells of [`CELL`]×[`CELL`] pixels, a cell set when at least
//!    `pool_min` of its pixels are (popcount pooling).
//! 2. [`coarse_scores`]: every shift of up to `rc` cells each way scored on the whole pooled
//!    masks: the overlap's AND popcount and both masks' popcounts ([`Score`]).
//! 3. [`refine`]: the shifts within ±[`FINE_RADIUS`] pixels of the coarse pick
//!    ([`pick_coarse`]) and of the prior scored at full resolution on the central half of
//!    the frame, at most 320×180 px (where zoom and roll move the net least against the
//!    centre, whose displacement is the one reported), then the final pick and its
//!    confidence; then ([`similarity`], `motion.similarity`) the shifts around that pick on
//!    two side windows, whose difference is the net's roll and zoom, for the evidence to be
//!    carried with.
//!
//! A shift is scored by Dice, 2·|A∧B| / (|A| + |B|) over the overlap, in 1/65536 ([`dice`]).
//! The net is periodic: a shift by one mesh pitch matches almost as well as the true one, so
//! among near-ties (within `tie_permille` of the best coarse score) the shift nearest the
//! previous motion wins (the camera's velocity changes little from frame to frame).
//! Confidence ([`confidence`]) is how far the final shift's Dice stands above what two
//! unrelated masks of the same densities would score, 0 when the masks are nearly empty (no
//! texture, view covered).
//!
//! Measured (`examples/motion_eval.rs`, 640×360, 14 scene runs × 3 seeds × 39 steps of the
//! synthetic generator: pans, fast pans of 40 px a frame, hover then pan, flicker, smooth and
//! textured fish against, across and with the net, many fish, zoom, roll of 1° a frame):
//! error of the integer shift against the true displacement at the centre, median 0.48 px,
//! 95th percentile 0.70 px, none lost; fails on a mesh alias when the prior is wrong (the first step of a
//! fast pan: 19.6 px off once in 117 steps) and degrades past ±2 % zoom a frame (2.5 %: p95
//! 2.6 px). The README has the table.

use crate::contract::NetMotion;
use crate::frame::BitMask;

/// Pixels per coarse cell side.
pub const CELL: usize = 4;
/// Full-resolution refinement around the coarse pick, pixels each way (covers a cell).
pub const FINE_RADIUS: i32 = 2;
/// Largest coarse search radius, cells: the device's pick walks all (2·rc + 1)² shifts twice
/// in one invocation, within llvmpipe's loop budget (shaders/README.md). Reached only past
/// 4032 px wide at the largest `motion.search_radius`.
pub const MAX_RC: i32 = 63;

/// The per-frame-size parameters of the stage (the shader's `Params`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MotionParams {
    /// Coarse search radius in cells.
    pub rc: i32,
    /// Set pixels a cell needs to be set.
    pub pool_min: u32,
    /// Near-tie tolerance of the coarse pick, permille of the best score.
    pub tie_permille: u32,
    /// Fewest set pixels (on average of both masks in the central window) for any confidence.
    pub min_pixels: u32,
    /// The side windows of the similarity ([`similarity`]; none: `motion.similarity` off, or
    /// the frame too narrow).
    pub sides: Option<SideWindows>,
    /// [`Self::min_pixels`] for one side window.
    pub side_min_pixels: u32,
}

impl MotionParams {
    /// From the config for a `width`-pixel-wide frame: the radius is in pixels at 640 wide
    /// and scales with the width.
    pub fn new(cfg: &crate::config::MotionConfig, width: usize, height: usize) -> Self {
        let radius_px = (cfg.search_radius as usize * width).div_ceil(640);
        let (x0, x1, y0, y1) = central_window(width, height);
        let permille = |area: usize| (area as u64 * cfg.min_texture_permille as u64 / 1000) as u32;
        let sides = cfg.similarity.then(|| side_windows(width)).flatten();
        Self {
            rc: (radius_px.div_ceil(CELL) as i32).min(MAX_RC),
            pool_min: cfg.pool_min,
            tie_permille: cfg.tie_permille,
            min_pixels: permille((x1 - x0) * (y1 - y0)),
            sides,
            side_min_pixels: sides.map_or(0, |s| {
                let (s0, s1) = side_rows(width, height);
                permille(32 * s.words * (s1 - s0))
            }),
        }
    }
}

/// One shift's overlap counts: |A∧B|, |A| and |B| over the overlap (A = previous, B = current).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Score {
    pub and: u32,
    pub a: u32,
    pub b: u32,
}

/// `num · 65536 / den` for `num ≤ den < 2^24`, in two 8-bit steps so no intermediate passes
/// 32 bits (the shader has no u64); 0 when `den` is 0.
pub fn ratio16(num: u32, den: u32) -> u32 {
    if den == 0 {
        return 0;
    }
    let hi = (num << 8) / den;
    let rem = (num << 8) % den;
    (hi << 8) | ((rem << 8) / den)
}

/// Dice of a shift in 1/65536.
pub fn dice(s: Score) -> u32 {
    ratio16(s.and, (s.a + s.b).div_ceil(2))
}

/// Step 1: LSPD_k pooled into cells of CELL×CELL pixels (partial cells at the right and
/// bottom count their pixels inside the frame).
pub fn pool(lspd: &BitMask, pool_min: u32) -> BitMask {
    let (w, h) = (lspd.width.div_ceil(CELL), lspd.height.div_ceil(CELL));
    BitMask::from_fn(w, h, |cx, cy| {
        let mut n = 0;
        for y in CELL * cy..(CELL * cy + CELL).min(lspd.height) {
            for x in CELL * cx..(CELL * cx + CELL).min(lspd.width) {
                n += lspd.get(x, y) as u32;
            }
        }
        n >= pool_min
    })
}

/// The counts of shift (dx, dy) over the pixels (x, y) of `prev` in columns `x0..x1`, rows
/// `y0..y1` whose target (x + dx, y + dy) lies inside `cur`.
fn shift_score(
    prev: &BitMask,
    cur: &BitMask,
    (dx, dy): (i32, i32),
    (x0, x1, y0, y1): (usize, usize, usize, usize),
) -> Score {
    let mut s = Score::default();
    for y in y0..y1 {
        let ty = y as i32 + dy;
        if ty < 0 || ty >= cur.height as i32 {
            continue;
        }
        for x in x0..x1 {
            let tx = x as i32 + dx;
            if tx < 0 || tx >= cur.width as i32 {
                continue;
            }
            let (p, c) = (prev.get(x, y), cur.get(tx as usize, ty as usize));
            s.and += (p && c) as u32;
            s.a += p as u32;
            s.b += c as u32;
        }
    }
    s
}

/// Step 2: the score of every coarse shift, `dy` major, each from −rc to rc.
pub fn coarse_scores(prev: &BitMask, cur: &BitMask, rc: i32) -> Vec<Score> {
    let all = (0, prev.width, 0, prev.height);
    (-rc..=rc)
        .flat_map(|dy| (-rc..=rc).map(move |dx| (dx, dy)))
        .map(|d| shift_score(prev, cur, d, all))
        .collect()
}

/// The coarse pick: among the shifts within `tie_permille` of the best Dice, the one nearest
/// `prior` (in cells), then the higher score, then the first. Returns (dx, dy) in cells.
pub fn pick_coarse(scores: &[Score], p: &MotionParams, prior: (i32, i32)) -> (i32, i32) {
    pick_near(scores, p.rc, p.tie_permille, prior)
}

/// Of the scores of every shift within `radius` each way (dy major), the index of the pick
/// (the rule of [`pick_coarse`]) as (dx, dy).
fn pick_near(scores: &[Score], radius: i32, tie_permille: u32, prior: (i32, i32)) -> (i32, i32) {
    let n = 2 * radius + 1;
    let d: Vec<u32> = scores.iter().map(|&s| dice(s)).collect();
    let best = d.iter().copied().max().unwrap_or(0);
    let floor = best - best / 1000 * tie_permille;
    let mut pick = (u32::MAX, 0, 0usize);
    for (i, &s) in d.iter().enumerate() {
        if s < floor {
            continue;
        }
        let (dx, dy) = (i as i32 % n - radius, i as i32 / n - radius);
        let dist = ((dx - prior.0).pow(2) + (dy - prior.1).pow(2)) as u32;
        if dist < pick.0 || (dist == pick.0 && s > pick.1) {
            pick = (dist, s, i);
        }
    }
    let i = pick.2 as i32;
    (i % n - radius, i / n - radius)
}

/// Most mask words and rows of the central window: the central half of a 640×360 frame.
/// Roll moves a net point at distance r from the centre by r·θ against a shift, 2.8 px at
/// 160 px for 1°, about an LSPD band; on the central half of a 1280×720 frame it would be
/// twice that, and a rolling ROV's steps were lost there (6 of 14 at 1° a frame).
pub const WINDOW_MAX_WORDS: usize = 10;
pub const WINDOW_MAX_ROWS: usize = 180;

/// The central half of a frame, at most [`WINDOW_MAX_WORDS`] × [`WINDOW_MAX_ROWS`], in whole
/// mask words: columns, rows (in pixels).
fn central_window(width: usize, height: usize) -> (usize, usize, usize, usize) {
    let stride = BitMask::stride_for(width);
    let (half_words, half_rows) = ((stride / 2).max(1), (height / 2).max(1));
    let (words, rows) = (
        half_words.min(WINDOW_MAX_WORDS),
        half_rows.min(WINDOW_MAX_ROWS),
    );
    let wx0 = stride / 4 + (half_words - words) / 2;
    let wx1 = (wx0 + words).min(stride);
    let y0 = height / 4 + (half_rows - rows) / 2;
    (32 * wx0, (32 * wx1).min(width), y0, y0 + rows)
}

/// The centre c of the central window, in pixels: where (dx, dy) is the displacement, and the
/// centre of the similarity's rotation and scale.
pub fn similarity_centre(width: usize, height: usize) -> (i32, i32) {
    let (x0, x1, y0, y1) = central_window(width, height);
    (((x0 + x1) / 2) as i32, ((y0 + y1) / 2) as i32)
}

/// Words of each side window of the similarity (96 px), and the distance between their
/// centres (448 px): at 1° of roll a frame the sides' outer edges (272 px from the centre)
/// move 4.7 px against the centre, at 2 % of zoom 5.4 px, within [`SIDE_RADIUS`]; wider
/// apart they would leave it, and the jitter of the integer shifts (±1 px, [`similarity`])
/// is 0.13° of roll at this distance.
pub const SIDE_WORDS: usize = 3;
pub const SIDE_SEPARATION_WORDS: usize = 14;
/// Shifts of a side window scored around the central window's shift, pixels each way.
pub const SIDE_RADIUS: i32 = 6;
/// Rows of the side windows: the middle ones of the central window's. Roll turns the
/// threads of a window against each other: over 96 rows 0.8° moves its top and bottom rows
/// by ±0.7 px, over the central window's 180 rows by ±1.3 px, and a thin thread's
/// correlation peak flattens into that of an alias (measured on clean diamond nets).
pub const SIDE_ROWS: usize = 96;
/// Narrowest frame with side windows, in mask words (289 px).
pub const SIDE_MIN_WORDS: usize = 10;

/// The side windows' rows: the middle [`SIDE_ROWS`] of the central window's.
fn side_rows(width: usize, height: usize) -> (usize, usize) {
    let (_, _, y0, y1) = central_window(width, height);
    let rows = (y1 - y0).min(SIDE_ROWS);
    let s0 = y0 + (y1 - y0 - rows) / 2;
    (s0, s0 + rows)
}

/// The similarity's side windows: the first mask word of the left and the right one, their
/// width in words; both span the middle rows of the central window's ([`SIDE_ROWS`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SideWindows {
    pub left: usize,
    pub right: usize,
    pub words: usize,
}

/// Side windows of [`SIDE_WORDS`] (at most a fifth of the row) whose centres lie
/// [`SIDE_SEPARATION_WORDS`] apart (at most the row less a window), centred in the row.
pub fn side_windows(width: usize) -> Option<SideWindows> {
    let stride = BitMask::stride_for(width);
    if stride < SIDE_MIN_WORDS {
        return None;
    }
    let words = SIDE_WORDS.min(stride / 5);
    let separation = SIDE_SEPARATION_WORDS.min(stride - words);
    let left = (stride - separation - words) / 2;
    Some(SideWindows {
        left,
        right: left + separation,
        words,
    })
}

/// Pixels of the central window whose target under shift `d` lies inside the frame.
fn overlap(width: usize, height: usize, d: (i32, i32)) -> u32 {
    overlap_in(central_window(width, height), width, height, d)
}

/// Pixels of a window whose target under shift `d` lies inside the frame.
fn overlap_in(
    (x0, x1, y0, y1): (usize, usize, usize, usize),
    width: usize,
    height: usize,
    d: (i32, i32),
) -> u32 {
    let span = |lo: usize, hi: usize, size: usize, d: i32| {
        let lo = (lo as i32).max(-d);
        let hi = (hi as i32).min(size as i32 - d);
        (hi - lo).max(0) as u32
    };
    span(x0, x1, width, d.0) * span(y0, y1, height, d.1)
}

/// Confidence in permille of a shift's counts over `overlap` pixels: how far its Dice D
/// stands above the Dice C two unrelated masks of the same densities would have,
/// 1000·(D − C)/(1 − C); 0 when fewer than `min_pixels` are set in either mask on average.
pub fn confidence(s: Score, overlap: u32, min_pixels: u32) -> u32 {
    if s.a + s.b < 2 * min_pixels || overlap == 0 {
        return 0;
    }
    let d = dice(s);
    // Densities in 1/32768, so that their product fits 32 bits.
    let (ra, rb) = (ratio16(s.a, overlap) >> 1, ratio16(s.b, overlap) >> 1);
    if ra + rb == 0 {
        return 0;
    }
    let c = 2 * (2 * ra * rb / (ra + rb));
    if d <= c || c >= 65536 {
        return 0;
    }
    1000 * (d - c) / (65536 - c)
}

/// Step 3: the coarse pick refined at full resolution, and the result. `prior` is the
/// previous motion in pixels; `has_previous` is false on the first frame (then the result is
/// lost). `min_confidence` in permille.
pub fn refine(
    scores: &[Score],
    prev_lspd: &BitMask,
    cur_lspd: &BitMask,
    p: &MotionParams,
    prior: (i32, i32),
    has_previous: bool,
    min_confidence: u32,
) -> NetMotion {
    if !has_previous {
        return NetMotion::LOST;
    }
    let cell = CELL as i32;
    let prior_cells = ((prior.0 + cell / 2) >> 2, (prior.1 + cell / 2) >> 2);
    let (cx, cy) = pick_coarse(scores, p, prior_cells);
    let (w, h) = (prev_lspd.width, prev_lspd.height);
    let window = central_window(w, h);
    // The best of the shifts within ±FINE_RADIUS of a centre: (Dice, dx, dy, counts), the
    // first best in dy-major order.
    let best_around = |(x, y): (i32, i32)| {
        let mut pick = (0u32, 0, 0, Score::default());
        for dy in -FINE_RADIUS..=FINE_RADIUS {
            for dx in -FINE_RADIUS..=FINE_RADIUS {
                let d = (x + dx, y + dy);
                let counts = shift_score(prev_lspd, cur_lspd, d, window);
                let s = dice(counts);
                if (dx, dy) == (-FINE_RADIUS, -FINE_RADIUS) || s > pick.0 {
                    pick = (s, d.0, d.1, counts);
                }
            }
        }
        pick
    };
    // Around the coarse pick and around the prior: the coarse level's cells see a shift
    // that is not a whole number of cells less well than a mesh pitch's alias that is, so
    // the prior gets its own full-resolution look and wins near-ties again.
    let coarse = best_around((cell * cx, cell * cy));
    let near = best_around(prior);
    let pick = if near.0 >= coarse.0 - coarse.0 / 1000 * p.tie_permille {
        near
    } else {
        coarse
    };
    let confidence = confidence(pick.3, overlap(w, h, (pick.1, pick.2)), p.min_pixels);
    let lost = confidence < min_confidence;
    let (scale, rotation) = if lost {
        (0, 0)
    } else {
        similarity(prev_lspd, cur_lspd, p, (pick.1, pick.2), min_confidence)
    };
    NetMotion {
        dx: pick.1,
        dy: pick.2,
        confidence: confidence as u16,
        lost,
        scale,
        rotation,
    }
}

/// Step 3, continued: the net's rotation and scale change from the shifts of the two side
/// windows ([`side_windows`]). Each window's shift is picked from those within
/// [`SIDE_RADIUS`] of the central window's `shift` as the coarse pick is (`pick_near`):
/// among the shifts within `tie_permille` of its best Dice, the one nearest `shift`, then
/// the higher Dice, then the first in dy-major order (a diamond mesh of pitch p repeats
/// every (p/2, p/2), which can fall inside the search; the true shift is the nearer). Over the distance s between
/// the windows' centres, the left's shift (lx, ly) and the right's (rx, ry) give
/// scale = (rx − lx)·65536/s and rotation = (ry − ly)·65536/s (truncated), a difference of
/// at most 1 px counting as 0 (the integer shifts' own jitter: a net that neither rolls nor
/// zooms keeps the translation exactly). (0, 0) when either window's confidence is below
/// `min_confidence` (a side covered, or out of the net) or without side windows.
pub fn similarity(
    prev_lspd: &BitMask,
    cur_lspd: &BitMask,
    p: &MotionParams,
    shift: (i32, i32),
    min_confidence: u32,
) -> (i32, i32) {
    let Some(sides) = p.sides else {
        return (0, 0);
    };
    let (w, h) = (prev_lspd.width, prev_lspd.height);
    let (y0, y1) = side_rows(w, h);
    let look = |first: usize| {
        let window = (32 * first, (32 * (first + sides.words)).min(w), y0, y1);
        let scores: Vec<Score> = (-SIDE_RADIUS..=SIDE_RADIUS)
            .flat_map(|dy| (-SIDE_RADIUS..=SIDE_RADIUS).map(move |dx| (dx, dy)))
            .map(|(dx, dy)| shift_score(prev_lspd, cur_lspd, (shift.0 + dx, shift.1 + dy), window))
            .collect();
        let (dx, dy) = pick_near(&scores, SIDE_RADIUS, p.tie_permille, (0, 0));
        let n = 2 * SIDE_RADIUS + 1;
        let counts = scores[((dy + SIDE_RADIUS) * n + dx + SIDE_RADIUS) as usize];
        let d = (shift.0 + dx, shift.1 + dy);
        let c = confidence(counts, overlap_in(window, w, h, d), p.side_min_pixels);
        (d, c)
    };
    let ((l, lc), (r, rc)) = (look(sides.left), look(sides.right));
    if lc < min_confidence || rc < min_confidence {
        return (0, 0);
    }
    let distance = 32 * (sides.right - sides.left) as i32;
    let per_frame = |d: i32| {
        if d.abs() <= 1 {
            0
        } else {
            d * 65536 / distance
        }
    };
    (per_frame(r.0 - l.0), per_frame(r.1 - l.1))
}

/// Net motion from LSPD_{k−1} (with its pooled mask) to LSPD_k, the three steps in order.
/// Returns the motion and LSPD_k's pooled mask (the next frame's previous one).
pub fn net_motion(
    prev: Option<(&BitMask, &BitMask)>,
    cur_lspd: &BitMask,
    p: &MotionParams,
    prior: (i32, i32),
    min_confidence: u32,
) -> (NetMotion, BitMask) {
    let cur_pooled = pool(cur_lspd, p.pool_min);
    let motion = match prev {
        Some((prev_lspd, prev_pooled)) => {
            let scores = coarse_scores(prev_pooled, &cur_pooled, p.rc);
            refine(&scores, prev_lspd, cur_lspd, p, prior, true, min_confidence)
        }
        None => refine(&[], cur_lspd, cur_lspd, p, prior, false, min_confidence),
    };
    (motion, cur_pooled)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    #[test]
    fn the_central_window_is_the_central_half_up_to_its_cap() {
        for width in 1..=1400 {
            let stride = BitMask::stride_for(width);
            for height in (1..=800).step_by(7) {
                let (x0, x1, y0, y1) = central_window(width, height);
                // The central half, as it was before the cap, in whole words.
                let (hx0, hy0) = (32 * (stride / 4), height / 4);
                let hx1 = (32 * (stride / 4 + (stride / 2).max(1)).min(stride)).min(width);
                let hy1 = hy0 + (height / 2).max(1);
                if stride / 2 <= WINDOW_MAX_WORDS && height / 2 <= WINDOW_MAX_ROWS {
                    assert_eq!((x0, x1, y0, y1), (hx0, hx1, hy0, hy1), "{width}x{height}");
                    continue;
                }
                assert!(
                    hx0 <= x0 && x0 < x1 && x1 <= hx1,
                    "{width}x{height} columns"
                );
                assert!(hy0 <= y0 && y0 < y1 && y1 <= hy1, "{width}x{height} rows");
                assert!(x0 % 32 == 0 && x1 - x0 <= 32 * WINDOW_MAX_WORDS);
                assert!(y1 - y0 <= WINDOW_MAX_ROWS);
                // Centred: as much of the half on either side, to a word or a row.
                let (half, words) = ((stride / 2).max(1), (x1 - x0).div_ceil(32));
                let left = (x0 - hx0) / 32;
                assert!(left.abs_diff(half - words - left) <= 1, "{width}x{height}");
                assert!((y0 - hy0).abs_diff(hy1 - y1) <= 1, "{width}x{height}");
            }
        }
    }

    #[test]
    fn ratio16_is_exact() {
        for (n, d) in [
            (0, 1),
            (1, 1),
            (1, 2),
            (1, 3),
            (5, 7),
            (65535, 65536),
            (1 << 20, (1 << 23) - 1),
        ] {
            assert_eq!(
                ratio16(n, d) as u64,
                ((n as u64) << 16) / d as u64,
                "{n}/{d}"
            );
        }
        assert_eq!(ratio16(0, 0), 0);
    }

    /// The refine invocation's loops (lane 0: both walks over the coarse shifts and the two
    /// 25-shift picks; its own band of the central window at 3840×2160) stay within
    /// llvmpipe's 65535 iterations.
    #[test]
    fn refine_fits_the_llvmpipe_loop_budget() {
        let cfg = crate::config::Config::default()
            .with_overrides(&[format!(
                "motion.search_radius={}",
                crate::config::MAX_MOTION_RADIUS
            )])
            .unwrap();
        let p = MotionParams::new(&cfg.motion, 8000, 4500);
        assert_eq!(p.rc, MAX_RC);
        let n = (2 * p.rc + 1) as u32;
        let (w, h) = (3840u32, 2160u32);
        let (rows, words) = ((h / 2).div_ceil(6) + 1, w.div_ceil(32) / 2 + 1);
        // Then the side windows: half the central rows of one window, and both picks.
        let side = (SIDE_ROWS as u32 / 2 + 1) * (SIDE_WORDS as u32 + 1) + 4 * 170 + 14;
        let iterations = 2 * (n * n + 1) + 2 * 26 + 6 + rows * (words + 1) + side;
        assert!(iterations < 60_000, "{iterations}");
    }

    #[test]
    fn pooling_counts_cells_and_partial_cells() {
        // 10×6: cells of 4×4, the last column and row partial (2 wide, 2 tall).
        let m = BitMask::from_fn(10, 6, |x, y| (x < 2 && y < 2) || (x >= 8 && y >= 4));
        let pooled = pool(&m, 4);
        assert_eq!((pooled.width, pooled.height), (3, 2));
        let set: Vec<(usize, usize)> = (0..2)
            .flat_map(|y| (0..3).map(move |x| (x, y)))
            .filter(|&(x, y)| pooled.get(x, y))
            .collect();
        assert_eq!(set, [(0, 0), (2, 1)]);
        assert_eq!(pool(&m, 5).count(), 0);
    }

    /// An irregular net: threads every `pitch` pixels, wavy, with knots and a few blobs,
    /// seen from `offset` (the net moved by −offset).
    fn net(w: usize, h: usize, pitch: i64, offset: (i64, i64)) -> BitMask {
        BitMask::from_fn(w, h, |x, y| {
            let (u, v) = (x as i64 + offset.0, y as i64 + offset.1);
            let wave = ((u * 7 + v * 3).rem_euclid(41) < 9) as i64;
            let thread = (u + wave).rem_euclid(pitch) < 3 || (v - wave).rem_euclid(pitch) < 3;
            let blob = (u / 23 * 31 + v / 19 * 17).rem_euclid(13) == 0;
            thread ^ blob
        })
    }

    fn run(prev: &BitMask, cur: &BitMask, prior: (i32, i32)) -> NetMotion {
        let cfg = Config::default();
        let p = MotionParams::new(&cfg.motion, prev.width, prev.height);
        let prev_pooled = pool(prev, p.pool_min);
        net_motion(
            Some((prev, &prev_pooled)),
            cur,
            &p,
            prior,
            cfg.motion.min_confidence,
        )
        .0
    }

    #[test]
    fn shifts_of_an_irregular_net_are_found_to_the_pixel() {
        // 640 wide: the search reaches 40 px.
        let (w, h) = (640, 160);
        let prev = net(w, h, 17, (0, 0));
        for (dx, dy) in [
            (0, 0),
            (1, -1),
            (5, 3),
            (-13, 7),
            (33, -9),
            (-40, -38),
            (38, 29),
        ] {
            let cur = net(w, h, 17, (-dx, -dy));
            let m = run(&prev, &cur, (dx as i32, dy as i32));
            assert_eq!((m.dx, m.dy), (dx as i32, dy as i32), "{m:?}");
            assert!(!m.lost && m.confidence > 300, "{m:?}");
        }
    }

    #[test]
    fn near_ties_of_a_periodic_net_go_to_the_prior() {
        // A perfectly periodic grid: shifts by a whole pitch match as well; the motion
        // nearest the previous one is taken.
        let grid = |o: (i64, i64)| {
            BitMask::from_fn(160, 96, |x, y| {
                (x as i64 + o.0).rem_euclid(16) < 3 || (y as i64 + o.1).rem_euclid(16) < 3
            })
        };
        let (prev, cur) = (grid((0, 0)), grid((-6, 0)));
        assert_eq!(
            (run(&prev, &cur, (6, 0)).dx, run(&prev, &cur, (6, 0)).dy),
            (6, 0)
        );
        assert_eq!(run(&prev, &cur, (-10, 0)).dx, -10);
    }

    /// A net of `pitch` px threads turned by `roll` radians and scaled by `scale` about
    /// (cx, cy), moved by `shift`.
    fn turned(
        w: usize,
        h: usize,
        roll: f64,
        scale: f64,
        shift: (f64, f64),
        diamond: bool,
    ) -> BitMask {
        let (cx, cy) = (w as f64 / 2.0 + 7.0, h as f64 / 2.0 - 3.0);
        BitMask::from_fn(w, h, |x, y| {
            let (u, v) = (x as f64 - cx - shift.0, y as f64 - cy - shift.1);
            let (c, s) = (roll.cos(), roll.sin());
            let (nx, ny) = ((u * c + v * s) / scale, (-u * s + v * c) / scale);
            let (nx, ny) = if diamond {
                (nx + ny, nx - ny)
            } else {
                (nx, ny)
            };
            nx.rem_euclid(19.0) < 2.5 || ny.rem_euclid(19.0) < 2.5
        })
    }

    /// Roll up to 1° and zoom up to 2 % a frame (the net motion's targets), square and
    /// diamond nets of thin (2.5 px) threads, at 640×360: the similarity within 0.2° and
    /// 0.5 % of the truth (a turn of +x towards +y is positive), except on diamonds that roll
    /// 0.7° or more while zooming 2 %: there a side window's threads move ±1 px against each
    /// other, the true shift's peak is as low as the ridge a diamond's threads make along
    /// their own direction, and the roll comes out wrong (or the translation is lost). The
    /// test keeps that corner as it fails.
    #[test]
    fn similarity_measures_roll_and_zoom() {
        let (w, h) = (640, 360);
        let mut wrong = Vec::new();
        for diamond in [false, true] {
            for roll_tenths in [-10, -7, -3, 0, 4, 8, 10] {
                for zoom_permille in [-20, -8, 0, 10, 20] {
                    let roll = (roll_tenths as f64 / 10.0).to_radians();
                    let zoom = 1.0 + zoom_permille as f64 / 1000.0;
                    let prev = turned(w, h, 0.0, 1.0, (0.0, 0.0), diamond);
                    let cur = turned(w, h, roll, zoom, (3.0, -2.0), diamond);
                    let m = run(&prev, &cur, (3, -2));
                    let (r, z) = (m.rotation as f64 / 65536.0, m.scale as f64 / 65536.0);
                    if (r - roll).abs() > 0.2f64.to_radians() || (z - (zoom - 1.0)).abs() > 0.005 {
                        wrong.push(format!(
                            "diamond {diamond} roll {roll_tenths} zoom {zoom_permille}: {m:?}"
                        ));
                    }
                }
            }
        }
        let corner = |w: &String| {
            w.starts_with("diamond true")
                && (w.contains("zoom 20:") || w.contains("zoom -20:"))
                && ["roll -10 ", "roll -7 ", "roll 8 ", "roll 10 "]
                    .iter()
                    .any(|r| w.contains(r))
        };
        assert!(wrong.iter().all(corner), "{wrong:#?}");
    }

    #[test]
    fn nothing_to_correlate_is_lost() {
        let (w, h) = (96, 64);
        let empty = BitMask::new(w, h);
        let m = run(&empty, &empty, (0, 0));
        assert!(m.lost && m.confidence == 0, "{m:?}");
        // Too sparse to trust: a 2×2 dot is 4 of the central window's 1024 pixels, under
        // min_texture_permille (10).
        let dot = BitMask::from_fn(w, h, |x, y| x / 2 == 10 && y / 2 == 10);
        assert!(run(&dot, &dot, (0, 0)).lost);
        // The first frame has no previous one.
        let cfg = Config::default();
        let p = MotionParams::new(&cfg.motion, w, h);
        let (first, _) = net_motion(None, &net(w, h, 17, (0, 0)), &p, (0, 0), 0);
        assert_eq!(first, NetMotion::LOST);
    }
}
