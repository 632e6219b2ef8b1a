//! The net: square or diamond mesh, anti-aliased, slightly wavy, with knots and algae.

use std::f64::consts::{FRAC_1_SQRT_2, TAU};

use super::rng::{band_coverage, floor_fast, lerp3, sin_fast, smoothstep, value_noise, Rng};
use super::{MeshKind, NetStyle};

/// Net units that algae add to a thread's thickness at most.
const ALGAE: f64 = 2.0;

/// How threads look: the water colour plus a grey offset (white nylon seen through green
/// water), or a fixed grey.
#[derive(Clone, Copy)]
pub(super) enum Tone {
    Light(f64),
    Dark([f64; 3]),
}

pub(super) struct Net {
    pub(super) kind: MeshKind,
    pub(super) pitch: f64,
    inv_pitch: f64,
    pub(super) thread: f64,
    pub(super) tone: Tone,
    wave_amp: f64,
    wave_freq: f64,
    wave_phase: [f64; 2],
    algae_seed: u64,
    algae_threshold: f64,
    algae_colour: [f64; 3],
    shade_seed: u64,
}

impl Net {
    pub(super) fn new(rng: &mut Rng, mesh: Option<MeshKind>, style: NetStyle) -> Self {
        let kind = mesh.unwrap_or(if rng.chance(0.5) {
            MeshKind::Square
        } else {
            MeshKind::Diamond
        });
        let light = rng.chance(0.5);
        let (pitch, thread, tone) = match style {
            NetStyle::Dense => {
                let g = if light {
                    rng.range(145.0, 195.0)
                } else {
                    rng.range(18.0, 32.0)
                };
                let c = if light {
                    [g * 0.95, g, g * 0.95]
                } else {
                    [g * 0.7, g, g * 1.05]
                };
                (rng.range(15.0, 21.0), rng.range(2.2, 3.6), Tone::Dark(c))
            }
            NetStyle::Sparse => {
                let tone = if light {
                    Tone::Light(rng.range(55.0, 85.0))
                } else {
                    let g = rng.range(18.0, 32.0);
                    Tone::Dark([g * 0.7, g, g * 1.05])
                };
                (rng.range(20.0, 24.0), rng.range(1.4, 2.0), tone)
            }
        };
        Self {
            kind,
            pitch,
            inv_pitch: 1.0 / pitch,
            thread,
            tone,
            wave_amp: rng.range(0.3, 0.8),
            wave_freq: TAU / (pitch * rng.range(4.0, 7.0)),
            wave_phase: [rng.range(0.0, TAU), rng.range(0.0, TAU)],
            algae_seed: rng.next(),
            algae_threshold: rng.range(0.55, 0.65),
            algae_colour: [
                rng.range(60.0, 90.0),
                rng.range(105.0, 135.0),
                rng.range(30.0, 55.0),
            ],
            shade_seed: rng.next(),
        }
    }

    /// Thread coverage of the pixel whose centre is net point `p`, and the thread colour there.
    #[inline]
    /// `blur`: defocus, the width in pixels over which an edge is spread (0 = sharp).
    pub(super) fn sample(
        &self,
        p: [f64; 2],
        ppu: f64,
        water: [f64; 3],
        blur: f64,
    ) -> (f64, [f64; 3]) {
        let (a, b) = match self.kind {
            MeshKind::Square => (p[0], p[1]),
            MeshKind::Diamond => ((p[0] + p[1]) * FRAC_1_SQRT_2, (p[0] - p[1]) * FRAC_1_SQRT_2),
        };
        let line = |c: f64| {
            let r = c * self.inv_pitch;
            let f = r - floor_fast(r);
            f.min(1.0 - f) * self.pitch
        };
        let da = line(a - self.wave_amp * sin_fast(b * self.wave_freq + self.wave_phase[0]));
        let db = line(b - self.wave_amp * sin_fast(a * self.wave_freq + self.wave_phase[1]));
        // Knots: discs 1.5 threads across where the threads cross.
        let knot = 0.75 * self.thread * ppu;
        let widest = knot.max((self.thread + ALGAE) * 0.5 * ppu);
        if da.min(db) * ppu >= widest + 0.5 + 0.5 * blur {
            return (0.0, [0.0; 3]);
        }
        // Algae thicken the threads where a two-octave noise field is high.
        let (coarse, fine) = (self.inv_pitch / 3.0, self.inv_pitch / 0.8);
        let n = 0.65 * value_noise(self.algae_seed, a * coarse, b * coarse)
            + 0.35 * value_noise(self.algae_seed ^ 1, a * fine, b * fine);
        let algae = smoothstep(self.algae_threshold, self.algae_threshold + 0.12, n);
        let half = (self.thread + ALGAE * algae) * 0.5 * ppu;
        let coverage = |half: f64, dist: f64| {
            if blur == 0.0 {
                band_coverage(half, dist)
            } else {
                blurred_coverage(half, dist, blur)
            }
        };
        let cov =
            coverage(half, da.min(db) * ppu).max(coverage(knot, (da * da + db * db).sqrt() * ppu));
        if cov == 0.0 {
            return (0.0, [0.0; 3]);
        }
        let shade = 0.9 + 0.2 * value_noise(self.shade_seed, a / 37.0, b / 37.0);
        let base = match self.tone {
            Tone::Light(o) => [
                water[0] + 0.9 * o * shade,
                water[1] + o * shade,
                water[2] + o * shade,
            ],
            Tone::Dark(c) => [c[0] * shade, c[1] * shade, c[2] * shade],
        };
        (cov, lerp3(base, self.algae_colour, algae))
    }
}

/// [`band_coverage`] seen out of focus: the share of a box of width 1 + `blur` pixels around
/// the pixel centre that the band covers (an edge spread over `blur` pixels, a thin thread
/// also losing contrast).
#[inline]
fn blurred_coverage(half: f64, dist: f64, blur: f64) -> f64 {
    let w = 1.0 + blur;
    let overlap = (dist + 0.5 * w).min(half) - (dist - 0.5 * w).max(-half);
    (overlap / w).clamp(0.0, 1.0)
}
