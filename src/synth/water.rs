//! Open water: a smooth gradient fixed in image coordinates (ambient light) with a slow
//! brightness drift.

use std::f64::consts::TAU;

use super::rng::Rng;

/// Open water: a smooth gradient in image coordinates with a slow brightness drift.
pub(super) struct Water {
    pub(super) top: [f64; 3],
    pub(super) bottom: [f64; 3],
    pub(super) tilt: f64,
    drift_amp: f64,
    drift_period: f64,
    drift_phase: f64,
}

impl Water {
    pub(super) fn new(rng: &mut Rng) -> Self {
        let k = rng.range(0.85, 1.15);
        let top = [
            34.0 * k,
            rng.range(95.0, 115.0) * k,
            rng.range(115.0, 135.0) * k,
        ];
        let dim = rng.range(0.75, 0.85);
        Self {
            top,
            bottom: [top[0] * dim * 0.9, top[1] * dim, top[2] * dim],
            tilt: rng.range(-0.12, 0.12),
            drift_amp: rng.range(0.02, 0.04),
            drift_period: rng.range(200.0, 400.0),
            drift_phase: rng.range(0.0, TAU),
        }
    }

    pub(super) fn drift(&self, t: f64) -> f64 {
        1.0 + self.drift_amp * (TAU * t / self.drift_period + self.drift_phase).sin()
    }
}
