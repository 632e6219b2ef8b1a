//! Fish: bodies of changing brightness swimming straight in front of everything, either
//! across the frame in image coordinates ([`FishMotion::Free`], whatever the camera does) or
//! at a set speed relative to the net (against, across or with its motion in the image), so
//! that what moves with the net and what does not is known exactly. They look plain, smooth
//! (no edges inside the body for the method to see) or textured (dark back, light belly,
//! scales, glints).

use std::f64::consts::TAU;

use super::camera::{Camera, View};
use super::rng::{lerp3, sin_fast, smoothstep, value_noise, Rng};
use super::{FishLook, FishMotion};

/// Where a fish is over time.
enum Path {
    /// Image coordinates: the centre is at `start` at time `enter`, moving by `velocity`
    /// pixels per frame.
    Image {
        enter: f64,
        start: [f64; 2],
        velocity: [f64; 2],
    },
    /// Net coordinates: the centre is over net point `meet` at time `t0`, moving by
    /// `velocity` net units per frame relative to the net.
    Net {
        t0: f64,
        meet: [f64; 2],
        velocity: [f64; 2],
    },
}

pub(super) struct Fish {
    path: Path,
    a: f64,
    b: f64,
    colour: [f64; 3],
    flicker_amp: f64,
    flicker_period: f64,
    flicker_phase: f64,
    /// Plain, smooth or textured (never mixed).
    pub(super) look: FishLook,
    /// Free, against, across or with (never mixed).
    pub(super) motion: FishMotion,
    pub(super) speed_vs_pan: Option<f64>,
    glint_seed: u64,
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
    look: FishLook,
    glint_seed: u64,
    t: f64,
}

/// Picks smooth or textured for [`FishLook::Mixed`].
fn resolve_look(rng: &mut Rng, look: FishLook) -> FishLook {
    match look {
        FishLook::Mixed if rng.chance(0.5) => FishLook::Smooth,
        FishLook::Mixed => FishLook::Textured,
        other => other,
    }
}

impl Fish {
    /// A fish crossing the frame in image coordinates, entering between frames `clean` and
    /// `frames`.
    pub(super) fn free(
        rng: &mut Rng,
        clean: usize,
        frames: usize,
        (width, height): (usize, usize),
        scale: f64,
        look: FishLook,
    ) -> Self {
        let dir = rng.sign();
        let speed = rng.range(5.0, 11.0) * scale;
        let a = rng.range(28.0, 48.0) * scale;
        let g = rng.range(100.0, 170.0);
        let mut fish = Self {
            path: Path::Image {
                enter: rng.range(clean as f64, frames.max(clean + 1) as f64),
                start: [
                    if dir > 0.0 { -a } else { width as f64 + a },
                    rng.range(0.15, 0.85) * height as f64,
                ],
                velocity: [dir * speed, rng.range(-1.0, 1.0) * scale],
            },
            a,
            b: a * rng.range(0.28, 0.36),
            colour: [g * 0.88, g * 0.96, g],
            flicker_amp: rng.range(0.2, 0.35),
            flicker_period: rng.range(8.0, 20.0),
            flicker_phase: rng.range(0.0, TAU),
            look,
            motion: FishMotion::Free,
            speed_vs_pan: None,
            glint_seed: 0,
        };
        // Draws for the new looks come last, so plain fish stay as they always were.
        if look != FishLook::Plain {
            fish.look = resolve_look(rng, look);
            fish.glint_seed = rng.next();
        }
        fish
    }

    /// A fish swimming relative to the net at `speed` × the camera's pan speed, in direction
    /// `motion` relative to the net's motion in the image. It is over net point `meet.1` at
    /// time `meet.0`; `None` draws a moment between `clean` and `frames` and a point in view.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn relative(
        rng: &mut Rng,
        camera: &Camera,
        (clean, frames): (usize, usize),
        (width, height): (usize, usize),
        scale: f64,
        look: FishLook,
        motion: FishMotion,
        [lo, hi]: [f64; 2],
        meet: Option<(f64, [f64; 2])>,
    ) -> Self {
        let a = rng.range(28.0, 48.0) * scale;
        let b = a * rng.range(0.28, 0.36);
        let g = rng.range(100.0, 170.0);
        let look = resolve_look(rng, look);
        let motion = match motion {
            FishMotion::Mixed => {
                [FishMotion::Against, FishMotion::Across, FishMotion::With][rng.next() as usize % 3]
            }
            other => other,
        };
        let factor = rng.range(lo, hi);
        // The net moves in the image against the camera's velocity v: "with" the net is −v
        // over the net, "against" it +v.
        let v = camera.velocity();
        let speed = v[0].hypot(v[1]);
        let dir = [v[0] / speed, v[1] / speed];
        let side = rng.sign();
        let along = match motion {
            FishMotion::Against => dir,
            FishMotion::With => [-dir[0], -dir[1]],
            _ => [-dir[1] * side, dir[0] * side],
        };
        let s = factor * speed;
        let (t0, meet) = meet.unwrap_or_else(|| {
            let t0 = rng.range(clean as f64, frames.max(clean + 1) as f64);
            let p = camera.view(t0, width, height).to_net(
                rng.range(0.15, 0.85) * width as f64,
                rng.range(0.15, 0.85) * height as f64,
            );
            (t0, p)
        });
        Self {
            path: Path::Net {
                t0,
                meet,
                velocity: [along[0] * s, along[1] * s],
            },
            a,
            b,
            colour: [g * 0.88, g * 0.96, g],
            flicker_amp: rng.range(0.2, 0.35),
            flicker_period: rng.range(8.0, 20.0),
            flicker_phase: rng.range(0.0, TAU),
            look,
            motion,
            speed_vs_pan: Some(factor),
            glint_seed: rng.next(),
        }
    }

    /// Velocity in pixels per frame: in the image (free), or relative to the net at zoom 1.
    pub(super) fn velocity(&self, scale: f64) -> [f64; 2] {
        match self.path {
            Path::Image { velocity, .. } => velocity,
            Path::Net { velocity, .. } => [velocity[0] * scale, velocity[1] * scale],
        }
    }

    /// Body length, pixels.
    pub(super) fn length(&self) -> f64 {
        2.0 * self.a
    }

    pub(super) fn pose(&self, t: f64, view: &View) -> FishPose {
        let (centre, heading) = match self.path {
            Path::Image {
                enter,
                start,
                velocity,
            } => {
                let dt = t - enter;
                let centre = [start[0] + velocity[0] * dt, start[1] + velocity[1] * dt];
                (centre, velocity)
            }
            Path::Net {
                t0, meet, velocity, ..
            } => {
                let dt = t - t0;
                let p = [meet[0] + velocity[0] * dt, meet[1] + velocity[1] * dt];
                // `to_image` gives the pixel whose centre is p; poses use pixel corners.
                let [x, y] = view.to_image(p);
                let heading = [
                    view.cos * velocity[0] + view.sin * velocity[1],
                    -view.sin * velocity[0] + view.cos * velocity[1],
                ];
                ([x + 0.5, y + 0.5], heading)
            }
        };
        let speed = heading[0].hypot(heading[1]);
        let k = 1.0 + self.flicker_amp * (TAU * t / self.flicker_period + self.flicker_phase).sin();
        FishPose {
            centre,
            cos: heading[0] / speed,
            sin: heading[1] / speed,
            a: self.a,
            b: self.b,
            colour: [self.colour[0] * k, self.colour[1] * k, self.colour[2] * k],
            bbox: [
                centre[0] - self.a,
                centre[1] - self.a,
                centre[0] + self.a,
                centre[1] + self.a,
            ],
            look: self.look,
            glint_seed: self.glint_seed,
            t,
        }
    }
}

impl FishPose {
    /// Coverage (soft edge of about 1.5 px) and colour at a pixel.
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
        let c = self.colour;
        let side = (ly / self.b).clamp(-1.0, 1.0);
        let colour = match self.look {
            // Darker back, lighter belly.
            FishLook::Plain | FishLook::Mixed => {
                let k = 0.8 + 0.2 * side;
                [c[0] * k, c[1] * k, c[2] * k]
            }
            FishLook::Smooth => c,
            FishLook::Textured => {
                // Dark back to light belly, a scale pattern, and glints where the scales
                // catch the light (they move over the body from frame to frame).
                let k = 0.3 + 1.0 * smoothstep(-0.7, 0.5, side);
                let scales = 0.9 + 0.1 * sin_fast(lx * 1.3) * sin_fast(ly * 1.3 + lx * 0.4);
                let body = [
                    (c[0] * k * scales).min(250.0),
                    (c[1] * k * scales).min(250.0),
                    (c[2] * k * scales).min(250.0),
                ];
                let n = value_noise(self.glint_seed, lx / 3.0 + 0.9 * self.t, ly / 3.0);
                lerp3(body, [250.0; 3], smoothstep(0.78, 0.9, n))
            }
        };
        (cov, colour)
    }
}
