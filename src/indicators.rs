//! Frame quality indicators and their running means (METHOD.md step 10; thesis 3.8, Eq. 3.7–3.8).
//!
//! Each indicator is a percentage of set pixels, `Estimate = 100 · count / (W · H)` (Eq. 3.8),
//! with a running mean over Q frames (Eq. 3.7). Eq. 3.7's k is the 1-based count of accepted
//! frames (**pinned**: with a 0-based k the first mean would divide by zero). The counts come
//! from the engine (CPU loops or GPU reductions); everything here is shared, so both engines
//! report identical numbers whenever their counts agree.

use serde::Serialize;

use crate::contract::Counts;
use crate::frame::PLANES;

/// Eq. 3.7: `mean_j = (mean_{j−1}·(j−1) + e)/j` while `j < Q`, else `(mean_{j−1}·(Q−1) + e)/Q`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunningMean {
    mean: f64,
    frames: u64,
}

impl RunningMean {
    pub fn push(&mut self, estimate: f64, q: u64) -> f64 {
        self.frames += 1;
        let j = self.frames;
        self.mean = if j < q {
            (self.mean * (j - 1) as f64 + estimate) / j as f64
        } else {
            (self.mean * (q - 1) as f64 + estimate) / q as f64
        };
        self.mean
    }

    pub fn mean(&self) -> f64 {
        self.mean
    }
}

/// One indicator: this frame's percentage and its running mean.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Indicator {
    pub percent: f64,
    pub mean: f64,
}

/// All indicators of one accepted frame.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Indicators {
    /// LSPD_k: sharpness (3.8.1).
    pub sharpness: Indicator,
    /// SD_k: motion (3.8.2).
    pub motion: Indicator,
    /// FG_k: foreground segmentation amount (3.8.4).
    pub foreground: Indicator,
    /// Per plane, pixels with B_c = 0: background initialisation (3.8.3).
    pub uninitialised: [Indicator; PLANES],
    /// Per plane, T_c: temporal segmentation.
    pub temporal: [Indicator; PLANES],
    /// Per plane, whether overshoot exclusion dropped T_c; the mean is the % of frames dropped.
    pub dropped: [bool; PLANES],
    pub dropped_mean: [f64; PLANES],
    /// damage_k.
    pub damage: Indicator,
}

/// Running-mean state for every indicator.
#[derive(Clone, Debug, Default)]
pub struct IndicatorState {
    q: u64,
    sharpness: RunningMean,
    motion: RunningMean,
    foreground: RunningMean,
    uninitialised: [RunningMean; PLANES],
    temporal: [RunningMean; PLANES],
    dropped: [RunningMean; PLANES],
    damage: RunningMean,
}

/// Eq. 3.8.
pub fn percent(count: u64, pixels: u64) -> f64 {
    100.0 * count as f64 / pixels as f64
}

impl IndicatorState {
    pub fn new(q: u32) -> Self {
        Self {
            q: q as u64,
            ..Default::default()
        }
    }

    /// Folds one accepted frame's counts into the running means.
    pub fn push(&mut self, counts: &Counts, pixels: u64) -> Indicators {
        let q = self.q;
        let one = |m: &mut RunningMean, count: u64| {
            let p = percent(count, pixels);
            Indicator {
                percent: p,
                mean: m.push(p, q),
            }
        };
        let mut out = Indicators {
            sharpness: one(&mut self.sharpness, counts.lspd),
            motion: one(&mut self.motion, counts.single_difference),
            foreground: one(&mut self.foreground, counts.foreground),
            damage: one(&mut self.damage, counts.damage),
            dropped: counts.dropped,
            ..Default::default()
        };
        for c in 0..PLANES {
            out.uninitialised[c] = one(&mut self.uninitialised[c], counts.background_zero[c]);
            out.temporal[c] = one(&mut self.temporal[c], counts.temporal[c]);
            let d = if counts.dropped[c] { 100.0 } else { 0.0 };
            out.dropped_mean[c] = self.dropped[c].push(d, q);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn running_mean_follows_eq_3_7() {
        let mut m = RunningMean::default();
        // j < Q: plain mean of everything so far.
        assert_eq!(m.push(10.0, 3), 10.0);
        assert_eq!(m.push(20.0, 3), 15.0);
        // j = Q: (15·2 + 30)/3 = 20; then a fading memory of Q frames.
        assert_eq!(m.push(30.0, 3), 20.0);
        assert_eq!(m.push(0.0, 3), 40.0 / 3.0);
    }

    #[test]
    fn q_of_one_is_the_estimate() {
        let mut m = RunningMean::default();
        assert_eq!(m.push(7.0, 1), 7.0);
        assert_eq!(m.push(3.0, 1), 3.0);
    }

    #[test]
    fn percent_is_eq_3_8() {
        assert_eq!(percent(25, 100), 25.0);
        assert_eq!(percent(1, 3), 100.0 / 3.0);
    }
}
