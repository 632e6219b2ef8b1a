//! Randomness: splitmix64, a stream per scene part, stateless hashes for per-pixel values;
//! and the small maths of the per-pixel loops (fast floor and sine, smoothstep, coverage).

use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// splitmix64's finaliser: a well-mixed hash of `z`.
pub(super) fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

pub(super) struct Rng(u64);

impl Rng {
    /// Stream `part` of `seed`.
    pub(super) fn new(seed: u64, part: u64) -> Self {
        Rng(mix(seed ^ mix(part.wrapping_add(0x5851_F42D_4C95_7F2D))))
    }

    pub(super) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix(self.0)
    }

    /// Uniform in [0, 1).
    pub(super) fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub(super) fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    pub(super) fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    pub(super) fn sign(&mut self) -> f64 {
        if self.chance(0.5) {
            1.0
        } else {
            -1.0
        }
    }
}

/// Smooth value noise in [0, 1] with unit cells.
pub(super) fn value_noise(seed: u64, x: f64, y: f64) -> f64 {
    let (fx, fy) = (floor_fast(x), floor_fast(y));
    let (ix, iy) = (fx as i64, fy as i64);
    let corner = |dx: i64, dy: i64| {
        let h = mix(seed
            ^ ((ix + dx) as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ ((iy + dy) as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F));
        (h >> 11) as f64 / (1u64 << 53) as f64
    };
    let s = |t: f64| t * t * (3.0 - 2.0 * t);
    let (tx, ty) = (s(x - fx), s(y - fy));
    let top = corner(0, 0) + (corner(1, 0) - corner(0, 0)) * tx;
    let bottom = corner(0, 1) + (corner(1, 1) - corner(0, 1)) * tx;
    top + (bottom - top) * ty
}

/// `f64::floor` for the per-pixel loops, where the std one is a libm call on baseline x86-64.
#[inline]
pub(super) fn floor_fast(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// `sin` for the per-pixel loops: reduced to [-π/2, π/2], then Taylor to x¹¹ (error < 1e-7).
#[inline]
pub(super) fn sin_fast(x: f64) -> f64 {
    let y = x - TAU * floor_fast(x * (1.0 / TAU) + 0.5);
    let y = if y > FRAC_PI_2 {
        PI - y
    } else if y < -FRAC_PI_2 {
        -PI - y
    } else {
        y
    };
    let y2 = y * y;
    y * (1.0
        + y2 * (-1.0 / 6.0
            + y2 * (1.0 / 120.0
                + y2 * (-1.0 / 5040.0 + y2 * (1.0 / 362_880.0 - y2 / 39_916_800.0)))))
}

pub(super) fn smoothstep(lo: f64, hi: f64, x: f64) -> f64 {
    let t = ((x - lo) / (hi - lo)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

pub(super) fn lerp3(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
    ]
}

/// Area coverage of a pixel by a band: `half` = half width and `dist` = distance of the pixel
/// centre from the band's axis, both in pixels (a box-filter approximation).
#[inline]
pub(super) fn band_coverage(half: f64, dist: f64) -> f64 {
    (half + 0.5 - dist).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_maths_match_std() {
        for i in -2000..2000 {
            let x = i as f64 * 0.7371;
            assert!((sin_fast(x) - x.sin()).abs() < 1e-7, "sin {x}");
            assert_eq!(floor_fast(x * 0.1), (x * 0.1).floor(), "floor {x}");
        }
    }
}
