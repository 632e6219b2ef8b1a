//! Mesh pitch (beyond the thesis, its 6.2 and 6.4: couple the disc to the net distance,
//! measured from the repetitive net texture): the period of the net pattern in pixels per
//! accepted frame, from the autocorrelation of LSPD_k, smoothed over frames, with a
//! confidence. Mirrors `shaders/mesh_pitch.wgsl`, one function per entry point, inputs in
//! binding order.
//!
//! 1. [`correlate`]: for each of four directions (rows, columns and both diagonals) and each
//!    lag L = 1..=`max_lag`, the overlap counts |A∧B|, |A|, |B| of LSPD_k against itself
//!    shifted by L steps of that direction, A over one row in each block of [`ROW_STEP`] (popcounts of
//!    ANDed mask words, as the net motion scores its shifts).
//! 2. [`pick`]: per direction the Dice of each lag ([`net_motion::dice`]); the threads'
//!    own width makes a central lobe at small lags, then the pattern repeats: the period is
//!    the first local maximum whose prominence (its Dice above the lowest Dice at a smaller
//!    lag) is at least half ([`PEAK_QUARTERS`]) the direction's largest, refined to 1/16 lag by a parabola
//!    through it and its neighbours. A diagonal lag is √2 (181/128) pixels long. The pitch
//!    is the shortest period among the directions whose prominence is at least half the
//!    best one: a square mesh repeats along rows and columns every pitch and along the
//!    diagonals every √2 pitches, a diamond mesh the other way round, so the shortest is the
//!    distance between parallel threads (the synthetic generator's `mesh_pitch_px`) for both.
//!    Confidence (permille) = that direction's prominence in thousandths of Dice; 0 when
//!    fewer than `min_texture_permille` of the sampled pixels are set.
//! 3. [`smooth`]: the last `window` frames' measurements; the pitch is the (lower) median of
//!    those with at least `min_confidence`, the confidence the median over all of them, so a
//!    single bad frame neither moves nor drops it.
//!
//! Pitches are in 1/16 px ([`SUBPIXEL`]), 0 = none measured.

use crate::contract::MeshPitch;
use crate::cpu::net_motion::{dice, Score};
use crate::frame::BitMask;

/// Directions of the autocorrelation, one lag step each: rows, columns, the diagonal and the
/// anti-diagonal.
pub const DIRECTIONS: [(i32, i32); 4] = [(1, 0), (0, 1), (1, 1), (-1, 1)];
/// A of the autocorrelation is one row in each block of ROW_STEP rows ([`sampled_row`]; B
/// any row): a quarter of the work, the same period.
pub const ROW_STEP: usize = 4;
/// Smallest lag a period can have (below, the threads' own width dominates).
pub const MIN_LAG: u32 = 3;
/// Most frames the smoothing keeps.
pub const MAX_WINDOW: u32 = 16;
/// Pitches are in 1/SUBPIXEL px.
pub const SUBPIXEL: u32 = 16;
/// A peak counts as the period when its prominence is at least PEAK_QUARTERS/4 of the
/// largest (of the direction, and among directions).
pub const PEAK_QUARTERS: u32 = 2;
/// √2 in 1/128: the length of a diagonal lag.
const SQRT2_128: u32 = 181;

/// The per-frame-size parameters of the stage (the shader's `Params`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PitchParams {
    pub max_lag: u32,
    /// Fewest set pixels among the sampled rows for any confidence (of about W·⌈H/4⌉).
    pub min_pixels: u32,
    pub min_confidence: u32,
    pub window: u32,
}

impl PitchParams {
    pub fn new(cfg: &crate::config::PitchConfig, width: usize, height: usize) -> Self {
        let sampled = width * height.div_ceil(ROW_STEP);
        Self {
            max_lag: cfg.max_lag,
            min_pixels: (sampled as u64 * cfg.min_texture_permille as u64 / 1000) as u32,
            min_confidence: cfg.min_confidence,
            window: cfg.window,
        }
    }
}

/// The sampled row of block `j`: at a pseudo-random offset in the block, so that the sampled
/// rows meet every phase of the mesh (rows at a fixed step would see only some phases of a
/// mesh whose pitch is a multiple of the step, and bias its period).
pub fn sampled_row(j: usize) -> usize {
    ROW_STEP * j + (((j as u32).wrapping_mul(2654435761) >> 16) & 3) as usize
}

/// Bits t..t+31 (t in 0..32) of the 64-bit run a | b << 32.
fn shifted(a: u32, b: u32, t: u32) -> u32 {
    if t == 0 {
        a
    } else {
        (a >> t) | (b << (32 - t))
    }
}

/// Valid-bit mask of mask word `q` of a row of `width` pixels (0 outside the row).
fn valid_bits(q: i64, width: usize) -> u32 {
    if q < 0 {
        return 0;
    }
    let first = q as usize * 32;
    if first + 32 <= width {
        u32::MAX
    } else if first >= width {
        0
    } else {
        (1u32 << (width - first)) - 1
    }
}

/// Step 1: the counts of every direction and lag, direction major: entry
/// `d * max_lag + (L − 1)`. Word by word, as the shader does ([`correlate_brute`] is the
/// definition).
pub fn correlate(lspd: &BitMask, max_lag: u32) -> Vec<Score> {
    let (w, h, stride) = (lspd.width, lspd.height, lspd.stride);
    let word = |y: usize, q: i64| {
        if q < 0 || q >= stride as i64 {
            0
        } else {
            lspd.words[y * stride + q as usize]
        }
    };
    let mut out = Vec::with_capacity(DIRECTIONS.len() * max_lag as usize);
    for (sx, sy) in DIRECTIONS {
        for lag in 1..=max_lag as i32 {
            let (dx, dy) = (sx * lag, sy * lag);
            let (q0, t) = (dx.div_euclid(32) as i64, dx.rem_euclid(32) as u32);
            let mut s = Score::default();
            for y in (0..h.div_ceil(ROW_STEP)).map(sampled_row) {
                let ty = y + dy as usize;
                if ty >= h {
                    continue;
                }
                for wx in 0..stride {
                    let q = wx as i64 + q0;
                    let a = lspd.words[y * stride + wx];
                    let b = shifted(word(ty, q), word(ty, q + 1), t);
                    let vb = shifted(valid_bits(q, w), valid_bits(q + 1, w), t);
                    s.and += (a & b).count_ones();
                    s.a += (a & vb).count_ones();
                    s.b += (b & valid_bits(wx as i64, w)).count_ones();
                }
            }
            out.push(s);
        }
    }
    out
}

/// The definition of [`correlate`], pixel by pixel.
pub fn correlate_brute(lspd: &BitMask, max_lag: u32) -> Vec<Score> {
    let (w, h) = (lspd.width as i32, lspd.height as i32);
    let mut out = Vec::new();
    for (sx, sy) in DIRECTIONS {
        for lag in 1..=max_lag as i32 {
            let mut s = Score::default();
            for y in (0..lspd.height.div_ceil(ROW_STEP)).map(|j| sampled_row(j) as i32) {
                if y >= h {
                    continue;
                }
                for x in 0..w {
                    let (tx, ty) = (x + sx * lag, y + sy * lag);
                    if tx < 0 || tx >= w || ty >= h {
                        continue;
                    }
                    let a = lspd.get(x as usize, y as usize);
                    let b = lspd.get(tx as usize, ty as usize);
                    s.and += (a && b) as u32;
                    s.a += a as u32;
                    s.b += b as u32;
                }
            }
            out.push(s);
        }
    }
    out
}

/// One direction's period: (length in 1/16 px, prominence in 1/65536 of Dice); (0, 0) when
/// it has no local maximum.
pub fn direction_period(scores: &[Score], diagonal: bool) -> (u32, u32) {
    let d: Vec<i32> = scores.iter().map(|&s| dice(s) as i32).collect();
    let n = d.len();
    // Prominence of each local maximum at lag index i (lag i + 1), MIN_LAG..max_lag − 1.
    let mut peaks = Vec::new();
    let mut low = i32::MAX;
    for i in 0..n {
        if i >= 1 && i + 1 < n && i + 1 >= MIN_LAG as usize && d[i] > d[i - 1] && d[i] >= d[i + 1] {
            peaks.push((i, d[i] - low));
        }
        low = low.min(d[i]);
    }
    let top = peaks.iter().map(|&(_, p)| p).max().unwrap_or(0);
    let Some(&(i, prominence)) = peaks
        .iter()
        .find(|&&(_, p)| p > 0 && 4 * p >= PEAK_QUARTERS as i32 * top)
    else {
        return (0, 0);
    };
    // Parabola through lags i, i ± 1: its top at i + (d₊ − d₋) / (2(2d − d₋ − d₊)).
    let curvature = 2 * d[i] - d[i - 1] - d[i + 1];
    let offset = 8 * (d[i + 1] - d[i - 1]) / curvature;
    let lag16 = (SUBPIXEL as i32 * (i as i32 + 1) + offset) as u32;
    let length = if diagonal {
        (lag16 * SQRT2_128 + 64) >> 7
    } else {
        lag16
    };
    (length, prominence as u32)
}

/// Step 2: this frame's pitch (1/16 px) and confidence (permille) from [`correlate`]'s counts.
pub fn pick(scores: &[Score], p: &PitchParams) -> (u32, u32) {
    let lags = p.max_lag as usize;
    // |A| at lag 1 along rows: nearly every set pixel of the sampled rows.
    if scores[0].a < p.min_pixels.max(1) {
        return (0, 0);
    }
    let periods: Vec<(u32, u32)> = (0..DIRECTIONS.len())
        .map(|d| direction_period(&scores[d * lags..(d + 1) * lags], d >= 2))
        .collect();
    let top = periods.iter().map(|&(_, p)| p).max().unwrap_or(0);
    let mut best = (0, 0);
    for &(length, prominence) in &periods {
        if prominence > 0
            && 4 * prominence >= PEAK_QUARTERS * top
            && (best.0 == 0 || length < best.0)
        {
            best = (length, prominence);
        }
    }
    (best.0, (best.1 * 1000) >> 16)
}

/// The lower median (the value at (n − 1) / 2 in ascending order); 0 of nothing.
fn lower_median(mut v: Vec<u32>) -> u32 {
    v.sort_unstable();
    v.get(v.len().saturating_sub(1) / 2).copied().unwrap_or(0)
}

/// Step 3: `history` (the last measurements, oldest first, at most `window`) with this
/// frame's pushed, and the smoothed result.
pub fn smooth(history: &mut Vec<(u32, u32)>, frame: (u32, u32), p: &PitchParams) -> MeshPitch {
    if history.len() == p.window as usize {
        history.remove(0);
    }
    history.push(frame);
    let pitches = history
        .iter()
        .filter(|&&(pitch, conf)| pitch > 0 && conf >= p.min_confidence)
        .map(|&(pitch, _)| pitch)
        .collect();
    MeshPitch {
        pitch16: lower_median(pitches),
        confidence: lower_median(history.iter().map(|&(_, c)| c).collect()) as u16,
        frame_pitch16: frame.0,
        frame_confidence: frame.1 as u16,
    }
}

/// The whole stage on one frame.
pub fn mesh_pitch(lspd: &BitMask, p: &PitchParams, history: &mut Vec<(u32, u32)>) -> MeshPitch {
    let scores = correlate(lspd, p.max_lag);
    smooth(history, pick(&scores, p), p)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square (or diamond) grid of lines `thick` px wide every `pitch` px.
    fn grid(w: usize, h: usize, pitch: f64, thick: f64, diamond: bool) -> BitMask {
        let near = |c: f64| {
            let f = (c / pitch).fract();
            f.min(1.0 - f) * pitch < thick / 2.0
        };
        BitMask::from_fn(w, h, |x, y| {
            let (x, y) = (x as f64 + 0.5, y as f64 + 0.5);
            let (a, b) = if diamond {
                (
                    (x + y) * std::f64::consts::FRAC_1_SQRT_2,
                    (x - y + 1e4) * std::f64::consts::FRAC_1_SQRT_2,
                )
            } else {
                (x, y)
            };
            near(a) || near(b)
        })
    }

    fn params(max_lag: u32) -> PitchParams {
        PitchParams {
            max_lag,
            min_pixels: 10,
            min_confidence: 50,
            window: 5,
        }
    }

    #[test]
    fn word_correlation_is_the_pixel_definition() {
        let mut seed = 7u64;
        for (w, h) in [(1, 1), (31, 5), (32, 9), (33, 17), (70, 13), (100, 40)] {
            let m = BitMask::from_fn(w, h, |_, _| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (seed >> 33).is_multiple_of(3)
            });
            for lag in [1, 5, 40, 80] {
                assert_eq!(
                    correlate(&m, lag),
                    correlate_brute(&m, lag),
                    "{w}x{h} lag {lag}"
                );
            }
        }
    }

    #[test]
    fn finds_square_and_diamond_pitches() {
        for diamond in [false, true] {
            for pitch in [8.0, 11.5, 20.0, 37.0, 80.0] {
                let m = grid(320, 240, pitch, 3.0, diamond);
                let (got, conf) = pick(&correlate(&m, 96), &params(96));
                let err = (got as f64 / 16.0 - pitch).abs() / pitch;
                assert!(
                    err < 0.05 && conf > 100,
                    "diamond {diamond} pitch {pitch}: got {got}/16, confidence {conf}"
                );
            }
        }
    }

    #[test]
    fn no_texture_no_pitch_and_smoothing_ignores_one_bad_frame() {
        let empty = BitMask::new(64, 64);
        assert_eq!(pick(&correlate(&empty, 40), &params(40)), (0, 0));
        let p = params(40);
        let mut h = Vec::new();
        for f in [(320, 300), (330, 300), (0, 0), (325, 290), (900, 10)] {
            smooth(&mut h, f, &p);
        }
        let m = smooth(&mut h, (322, 310), &p);
        // Window 5: (330, 300) (0, 0) (325, 290) (900, 10) (322, 310); the weak 900 is out.
        assert_eq!((m.pitch16, m.confidence), (325, 290));
        assert_eq!((m.frame_pitch16, m.frame_confidence), (322, 310));
    }
}
