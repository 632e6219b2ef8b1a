//! A thick twisted rope fixed to the net, away from the tears.

use std::f64::consts::{PI, TAU};

use super::camera::{Camera, View};
use super::rng::{band_coverage, sin_fast, Rng};
use super::tear::Tear;
use super::SynthParams;

/// A thick twisted rope fixed to the net: an infinite band in net coordinates.
pub(super) struct Rope {
    point: [f64; 2],
    dir: [f64; 2],
    half: f64,
    colour: [f64; 3],
    twist: f64,
}

impl Rope {
    /// A rope through a point the camera sees later in the clip, clear of every tear and out
    /// of view while the camera settles; `None` if 200 tries find no such place.
    pub(super) fn place(
        rng: &mut Rng,
        params: &SynthParams,
        camera: &Camera,
        tears: &[Tear],
        pitch: f64,
    ) -> Option<Self> {
        let (w, h, frames) = (params.width, params.height, params.frames);
        let clean = camera.clean_frames();
        let early: Vec<View> = (0..clean + 5 * (clean > 0) as usize)
            .step_by(5)
            .map(|t| camera.view(t as f64, w, h))
            .collect();
        let mut rope = None;
        for _ in 0..200 {
            let t = rng.range(0.4, 0.9) * frames as f64;
            let point = camera.view(t, w, h).to_net(
                rng.range(0.1, 0.9) * w as f64,
                rng.range(0.1, 0.9) * h as f64,
            );
            let angle = rng.range(0.0, PI);
            let candidate = Rope {
                point,
                dir: [angle.cos(), angle.sin()],
                half: rng.range(4.5, 7.0),
                colour: [
                    rng.range(95.0, 125.0),
                    rng.range(80.0, 100.0),
                    rng.range(50.0, 70.0),
                ],
                twist: rng.range(9.0, 14.0),
            };
            let margin = candidate.half + pitch;
            let misses = |corners: [[f64; 2]; 4]| {
                let d = corners.map(|c| candidate.offset(c));
                d.iter().all(|&x| x > margin) || d.iter().all(|&x| x < -margin)
            };
            let clear_of_tears = tears.iter().all(|tear| {
                let b = &tear.info.bbox;
                misses([[b[0], b[1]], [b[2], b[1]], [b[0], b[3]], [b[2], b[3]]])
            });
            let (wf, hf) = (w as f64, h as f64);
            let unseen_early = early.iter().all(|v| {
                misses([[0.0, 0.0], [wf, 0.0], [0.0, hf], [wf, hf]].map(|[x, y]| v.to_net(x, y)))
            });
            if clear_of_tears && unseen_early {
                rope = Some(candidate);
                break;
            }
        }
        rope
    }

    /// Signed distance of net point `p` from the rope's axis.
    fn offset(&self, p: [f64; 2]) -> f64 {
        (p[0] - self.point[0]) * -self.dir[1] + (p[1] - self.point[1]) * self.dir[0]
    }

    #[inline]
    pub(super) fn sample(&self, p: [f64; 2], ppu: f64) -> (f64, [f64; 3]) {
        let d = self.offset(p);
        let cov = band_coverage(self.half * ppu, d.abs() * ppu);
        if cov == 0.0 {
            return (0.0, [0.0; 3]);
        }
        let along = (p[0] - self.point[0]) * self.dir[0] + (p[1] - self.point[1]) * self.dir[1];
        let strand = 0.82 + 0.18 * sin_fast(TAU * (along + 0.8 * d) / self.twist);
        let round = 1.0 - 0.35 * (d / self.half).powi(2).min(1.0);
        let k = strand * round;
        (
            cov,
            [self.colour[0] * k, self.colour[1] * k, self.colour[2] * k],
        )
    }
}
