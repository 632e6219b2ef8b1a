//! Fish: smooth bodies of changing brightness swimming straight across the frame in image
//! coordinates, in front of everything.

use std::f64::consts::TAU;

use super::rng::Rng;

/// A fish in image coordinates, swimming straight across the frame.
pub(super) struct Fish {
    enter: f64,
    start: [f64; 2],
    velocity: [f64; 2],
    a: f64,
    b: f64,
    colour: [f64; 3],
    flicker_amp: f64,
    flicker_period: f64,
    flicker_phase: f64,
}

/// A fish where it is in one frame.
pub(super) struct FishPose {
    centre: [f64; 2],
    cos: f64,
    sin: f64,
    a: f64,
    b: f64,
    colour: [f64; 3],
    pub(super) bbox: [f64; 4],
}

impl Fish {
    /// A fish entering the frame between frames `clean` and `frames`.
    pub(super) fn new(
        rng: &mut Rng,
        clean: usize,
        frames: usize,
        width: usize,
        height: usize,
        scale: f64,
    ) -> Self {
        let dir = rng.sign();
        let speed = rng.range(5.0, 11.0) * scale;
        let a = rng.range(28.0, 48.0) * scale;
        let g = rng.range(100.0, 170.0);
        Self {
            enter: rng.range(clean as f64, frames.max(clean + 1) as f64),
            start: [
                if dir > 0.0 { -a } else { width as f64 + a },
                rng.range(0.15, 0.85) * height as f64,
            ],
            velocity: [dir * speed, rng.range(-1.0, 1.0) * scale],
            a,
            b: a * rng.range(0.28, 0.36),
            colour: [g * 0.88, g * 0.96, g],
            flicker_amp: rng.range(0.2, 0.35),
            flicker_period: rng.range(8.0, 20.0),
            flicker_phase: rng.range(0.0, TAU),
        }
    }

    pub(super) fn pose(&self, t: f64) -> FishPose {
        let dt = t - self.enter;
        let centre = [
            self.start[0] + self.velocity[0] * dt,
            self.start[1] + self.velocity[1] * dt,
        ];
        let speed = self.velocity[0].hypot(self.velocity[1]);
        let k = 1.0 + self.flicker_amp * (TAU * t / self.flicker_period + self.flicker_phase).sin();
        FishPose {
            centre,
            cos: self.velocity[0] / speed,
            sin: self.velocity[1] / speed,
            a: self.a,
            b: self.b,
            colour: [self.colour[0] * k, self.colour[1] * k, self.colour[2] * k],
            bbox: [
                centre[0] - self.a,
                centre[1] - self.a,
                centre[0] + self.a,
                centre[1] + self.a,
            ],
        }
    }
}

impl FishPose {
    /// Coverage (soft edge of about 1.5 px) and colour (darker back, lighter belly) at a pixel.
    #[inline]
    pub(super) fn sample(&self, x: f64, y: f64) -> (f64, [f64; 3]) {
        let (dx, dy) = (x + 0.5 - self.centre[0], y + 0.5 - self.centre[1]);
        let (lx, ly) = (
            self.cos * dx + self.sin * dy,
            -self.sin * dx + self.cos * dy,
        );
        let r = ((lx * lx) / (self.a * self.a) + (ly * ly) / (self.b * self.b)).sqrt();
        let cov = ((1.0 - r) * self.b / 1.5).clamp(0.0, 1.0);
        if cov == 0.0 {
            return (0.0, [0.0; 3]);
        }
        let k = 0.8 + 0.2 * (ly / self.b).clamp(-1.0, 1.0);
        (
            cov,
            [self.colour[0] * k, self.colour[1] * k, self.colour[2] * k],
        )
    }
}
