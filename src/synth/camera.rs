//! The camera: where it looks on the net in each frame. A slow pan with a slight zoom, roll
//! and wobble; with hovering, almost still at first, then speeding up to the cruise.

use std::f64::consts::{PI, TAU};

use super::rng::{smoothstep, Rng};

/// Frames of one rocking swing ([`super::SynthParams::roll_rate`]).
const ROCK_PERIOD: f64 = 48.0;

/// Slow pan, slight zoom and roll, a little wobble.
pub(super) struct Camera {
    start: [f64; 2],
    /// Cruise velocity, net units per frame.
    velocity: [f64; 2],
    /// The settling phase: `settle` frames at `creep` × the cruise speed, then a linear ramp
    /// to cruise over `ramp` frames.
    settle: f64,
    ramp: f64,
    creep: f64,
    /// Radius of the hovering jitter (thruster corrections), net units.
    jitter: f64,
    hover: bool,
    scale: f64,
    zoom_amp: f64,
    zoom_period: f64,
    roll: f64,
    roll_amp: f64,
    wobble_amp: f64,
    wobble_period: f64,
    phase: f64,
    /// Growth of the image scale per frame, log: the camera approaching (> 0) or receding.
    approach_rate: f64,
    /// The net wall seen at an angle: [`super::SynthParams::oblique`].
    pub(super) oblique: f64,
    /// Rocking: [`super::SynthParams::roll_rate`], radians per frame at the swing's middle.
    pub(super) roll_rate: f64,
}

/// The camera in one frame: image pixel centre ↔ net coordinates.
#[derive(Clone, Copy)]
pub(super) struct View {
    pub(super) centre: [f64; 2],
    pub(super) half: [f64; 2],
    /// Pixels per net unit.
    pub(super) ppu: f64,
    pub(super) cos: f64,
    pub(super) sin: f64,
    /// Perspective of a net wall turned about the vertical axis: image offset x′ (net units
    /// at the centre's scale) shows net offset x′ / (1 + tilt·x′); 0 = facing the net.
    tilt: f64,
}

impl View {
    /// Net coordinates of the centre of pixel (x, y).
    #[inline]
    pub(super) fn to_net(self, x: f64, y: f64) -> [f64; 2] {
        let (mut dx, mut dy) = (
            (x + 0.5 - self.half[0]) / self.ppu,
            (y + 0.5 - self.half[1]) / self.ppu,
        );
        if self.tilt != 0.0 {
            let d = 1.0 + self.tilt * dx;
            (dx, dy) = (dx / d, dy / d);
        }
        [
            self.centre[0] + self.cos * dx - self.sin * dy,
            self.centre[1] + self.sin * dx + self.cos * dy,
        ]
    }

    /// The inverse of [`View::to_net`]: the pixel whose centre is net point `p`, fractional
    /// (NaN for a point behind the camera of an oblique view).
    pub(super) fn to_image(self, p: [f64; 2]) -> [f64; 2] {
        let (du, dv) = (p[0] - self.centre[0], p[1] - self.centre[1]);
        let (mut u, mut v) = (
            self.cos * du + self.sin * dv,
            -self.sin * du + self.cos * dv,
        );
        if self.tilt != 0.0 {
            let d = 1.0 - self.tilt * u;
            if d <= 1e-6 {
                return [f64::NAN; 2];
            }
            (u, v) = (u / d, v / d);
        }
        [
            u * self.ppu + self.half[0] - 0.5,
            v * self.ppu + self.half[1] - 0.5,
        ]
    }

    /// How far pixel column `x` lies towards the far side of an oblique view: 0 at the
    /// centre and on the near side, 1 at the far (right) edge.
    #[inline]
    pub(super) fn far(self, x: f64) -> f64 {
        if self.tilt == 0.0 {
            0.0
        } else {
            ((x + 0.5) / self.half[0] - 1.0).clamp(0.0, 1.0)
        }
    }
}

impl Camera {
    /// A seeded camera; `speed` (net units per frame) replaces the seeded cruise speed; the
    /// image scale grows by `approach` over `frames` frames (< 1: the camera recedes).
    pub(super) fn new(
        rng: &mut Rng,
        scale: f64,
        hover: bool,
        speed: Option<f64>,
        (approach, frames): (f64, usize),
    ) -> Self {
        let seeded = rng.range(1.5, 2.5);
        let speed = speed.unwrap_or(seeded);
        let angle = rng.range(-0.45, 0.45) + if rng.chance(0.5) { 0.0 } else { PI };
        Self {
            start: [rng.range(-5000.0, 5000.0), rng.range(-5000.0, 5000.0)],
            velocity: [speed * angle.cos(), speed * angle.sin()],
            settle: rng.range(14.0, 18.0).round(),
            ramp: rng.range(16.0, 24.0),
            creep: rng.range(0.02, 0.04),
            jitter: rng.range(0.35, 0.5),
            hover,
            scale,
            zoom_amp: rng.range(0.04, 0.08),
            zoom_period: rng.range(150.0, 260.0),
            roll: rng.range(-0.08, 0.08),
            roll_amp: rng.range(0.01, 0.03),
            wobble_amp: rng.range(1.0, 3.0),
            wobble_period: rng.range(40.0, 80.0),
            phase: rng.range(0.0, TAU),
            approach_rate: approach.ln() / frames.saturating_sub(1).max(1) as f64,
            oblique: 0.0,
            roll_rate: 0.0,
        }
    }

    /// Cruise-speed frames travelled by time `t`: ∫ speed / cruise speed.
    fn distance(&self, t: f64) -> f64 {
        if !self.hover {
            return t;
        }
        let (f0, t1, t2) = (self.creep, self.settle, self.settle + self.ramp);
        if t <= t1 {
            f0 * t
        } else if t <= t2 {
            f0 * t + (1.0 - f0) * (t - t1).powi(2) / (2.0 * self.ramp)
        } else {
            f0 * t1 + (1.0 + f0) / 2.0 * self.ramp + (t - t2)
        }
    }

    /// Frames at the start whose view the rope and the fish stay out of (the settling phase
    /// and a little more), so that the background model starts from open water and net.
    pub(super) fn clean_frames(&self) -> usize {
        if self.hover {
            self.settle as usize + 5
        } else {
            0
        }
    }

    /// Frames until the camera cruises (0 without hovering).
    pub(super) fn settle_frames(&self) -> usize {
        if self.hover {
            (self.settle + self.ramp).ceil() as usize
        } else {
            0
        }
    }

    /// Cruise velocity, net units per frame.
    pub(super) fn velocity(&self) -> [f64; 2] {
        self.velocity
    }

    /// Displacement in image pixels, from time `t0` to `t1`, of the net point seen at the
    /// image centre at `t0`: it is at the centre + (dx, dy) at `t1`.
    pub(super) fn motion(&self, t0: f64, t1: f64, width: usize, height: usize) -> [f64; 2] {
        let (from, to) = (self.view(t0, width, height), self.view(t1, width, height));
        let [x, y] = to.to_image(from.centre);
        [x - (from.half[0] - 0.5), y - (from.half[1] - 0.5)]
    }

    pub(super) fn view(&self, t: f64, width: usize, height: usize) -> View {
        let zoom = 1.0 + self.zoom_amp * 0.5 * (1.0 - (TAU * t / self.zoom_period).cos());
        // Rocking swings the roll by ±rate·P/2π over P frames: its rate peaks at `roll_rate`.
        let roll = self.roll
            + self.roll_amp * (TAU * t / (1.7 * self.zoom_period) + self.phase).sin()
            + self.roll_rate * ROCK_PERIOD / TAU * (TAU * t / ROCK_PERIOD + self.phase).sin();
        // While hovering the ROV barely drifts but circles a little (half a pixel a frame, so
        // no frame repeats its predecessor); the slow wobble grows with the speed.
        let moving = if self.hover {
            smoothstep(self.settle, self.settle + self.ramp, t)
        } else {
            1.0
        };
        let calm = self.creep + (1.0 - self.creep) * moving;
        let wobble = calm * self.wobble_amp * (TAU * t / self.wobble_period + self.phase).sin();
        let (jitter, orbit) = ((1.0 - moving) * self.jitter, TAU * t / 4.3 + self.phase);
        let (jx, jy) = (jitter * orbit.cos(), jitter * orbit.sin());
        let d = self.distance(t);
        View {
            centre: [
                self.start[0] + self.velocity[0] * d - self.velocity[1] * wobble / 2.0 + jx,
                self.start[1] + self.velocity[1] * d + wobble + jy,
            ],
            half: [width as f64 / 2.0, height as f64 / 2.0],
            ppu: self.scale * zoom * (self.approach_rate * t).exp(),
            cos: roll.cos(),
            sin: roll.sin(),
            // The local scale goes as (1 + tilt·x′)²: (1 − oblique) × the centre's at the
            // right edge, x′ = half width / ppu.
            tilt: if self.oblique == 0.0 {
                0.0
            } else {
                let ppu = self.scale * zoom * (self.approach_rate * t).exp();
                ((1.0 - self.oblique).sqrt() - 1.0) * ppu / (width as f64 / 2.0)
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A camera that only pans, at `velocity` net units per frame.
    fn pan(velocity: [f64; 2], scale: f64, roll: f64) -> Camera {
        Camera {
            start: [100.0, -40.0],
            velocity,
            settle: 0.0,
            ramp: 1.0,
            creep: 0.0,
            jitter: 0.0,
            hover: false,
            scale,
            zoom_amp: 0.0,
            zoom_period: 200.0,
            roll,
            roll_amp: 0.0,
            wobble_amp: 0.0,
            wobble_period: 50.0,
            phase: 0.0,
            approach_rate: 0.0,
            oblique: 0.0,
            roll_rate: 0.0,
        }
    }

    #[test]
    fn a_pure_pan_moves_the_net_by_minus_velocity_times_ppu() {
        let cam = pan([2.5, -0.75], 1.6, 0.0);
        for t in [0.0, 1.0, 17.0] {
            let [dx, dy] = cam.motion(t, t + 1.0, 640, 360);
            assert!((dx + 2.5 * 1.6).abs() < 1e-9, "dx {dx}");
            assert!((dy - 0.75 * 1.6).abs() < 1e-9, "dy {dy}");
        }
        // Over several frames the displacement adds up.
        let [dx, dy] = cam.motion(3.0, 7.0, 640, 360);
        assert!((dx + 4.0 * 4.0).abs() < 1e-9 && (dy - 4.0 * 1.2).abs() < 1e-9);
        // A rolled camera sees the same pan turned by the roll.
        let roll = 0.3f64;
        let [dx, dy] = pan([2.0, 0.0], 1.0, roll).motion(0.0, 1.0, 320, 240);
        assert!((dx + 2.0 * roll.cos()).abs() < 1e-9 && (dy - 2.0 * roll.sin()).abs() < 1e-9);
    }

    #[test]
    fn motion_tracks_the_centre_point() {
        // Whatever the zoom and roll, the net point at the centre lands where motion says.
        let cam = Camera::new(&mut Rng::new(3, 1), 1.2, true, None, (1.0, 100));
        for t in [0.0, 15.0, 40.0, 90.0] {
            let (a, b) = (cam.view(t, 200, 100), cam.view(t + 1.0, 200, 100));
            let [dx, dy] = cam.motion(t, t + 1.0, 200, 100);
            let back = b.to_net(99.5 + dx, 49.5 + dy);
            assert!((back[0] - a.centre[0]).abs() < 1e-9 && (back[1] - a.centre[1]).abs() < 1e-9);
        }
    }
}
