//! Step 8, damage detection (METHOD.md; thesis 3.10, Fig. 3.18, Table 5.1):
//! M = binary median of FG_k; C = close_R(M); O = open_R(C) with the same disc;
//! damage_k = NOT O. Background that still holds a disc of radius R after closing is damage.
//! R is `damage.radius`, or with `"auto"` this frame's from the mesh pitch
//! ([`crate::config::DamageConfig::scale`]; README, "Mesh-scale radius").

use crate::config::DamageConfig;
use crate::cpu::morphology::{binary_median, dilate, erode_twice};
use crate::frame::BitMask;

/// damage_k from FG_k with the disc of radius `radius`.
pub fn damage(foreground: &BitMask, cfg: &DamageConfig, radius: u32) -> BitMask {
    let m = binary_median(foreground, cfg.median_size);
    // open(close(M)) = dilate(erode(erode(dilate(M)))): the closing's erosion and the
    // opening's are one erosion by D ⊕ D, as on the device (three dilations, not four).
    dilate(&erode_twice(&dilate(&m, radius), radius), radius).not()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Config;

    /// A net of threads every `pitch` px, `thick` px thick, with a square hole of side `hole`.
    fn net(
        w: usize,
        h: usize,
        pitch: usize,
        thick: usize,
        hole: Option<(usize, usize, usize)>,
    ) -> BitMask {
        BitMask::from_fn(w, h, |x, y| {
            if let Some((hx, hy, side)) = hole {
                if (hx..hx + side).contains(&x) && (hy..hy + side).contains(&y) {
                    return false;
                }
            }
            x % pitch < thick || y % pitch < thick
        })
    }

    #[test]
    fn intact_net_has_no_damage() {
        let cfg = Config::default().damage;
        // Openings 17 px wide cannot hold a disc of radius 14 (29 px across). The image ends on
        // a thread: a mesh cell cut open by the border joins the outside, which dilation treats
        // as background, so a corner cell would be (correctly) reported.
        assert_eq!(damage(&net(163, 123, 20, 3, None), &cfg, 14).count(), 0);
    }

    #[test]
    fn a_hole_larger_than_the_disc_is_found() {
        let cfg = Config::default().damage;
        let d = damage(&net(163, 123, 20, 3, Some((40, 30, 60))), &cfg, 14);
        assert!(d.count() > 0);
        // Everything found lies in the hole or the mesh cells it opened into (one pitch
        // around it), and its centre is found.
        for y in 0..123 {
            for x in 0..163 {
                if d.get(x, y) {
                    assert!(
                        (20..120).contains(&x) && (10..110).contains(&y),
                        "({x},{y})"
                    );
                }
            }
        }
        assert!(d.get(70, 60));
    }

    /// `damage.radius = "auto"` (README, "Mesh-scale radius"): over pitches 8–80 px and
    /// thread widths from 1 px to a fifth of the pitch, R from the pitch fills every intact
    /// opening and finds a missing knot (2×2 openings and the knot's threads gone); the
    /// thesis's fixed R = 14 floods the large meshes and misses the small knots.
    #[test]
    fn radius_from_the_pitch_closes_an_opening_and_finds_a_missing_knot() {
        let mut cfg = Config::default().damage;
        cfg.radius = crate::config::Radius::Auto;
        let (mut flooded, mut missed) = (0, 0);
        for pitch in [8, 9, 10, 12, 15, 16, 20, 24, 31, 32, 40, 48, 56, 64, 72, 80] {
            for thick in [1, 2, (pitch / 5).max(2)] {
                // Five openings each way, the image ending on a thread.
                let size = 5 * pitch + thick;
                let scale = cfg.scale(16 * pitch as u32, 1000, 100, size as u32, size as u32);
                assert!(scale.auto);
                let r = scale.radius;
                let intact = net(size, size, pitch, thick, None);
                assert_eq!(
                    damage(&intact, &cfg, r).count(),
                    0,
                    "pitch {pitch} thread {thick}: R = {r} leaves an intact opening"
                );
                // The knot at (2·pitch, 2·pitch) and the four openings around it.
                let at = pitch + thick;
                let knot = net(size, size, pitch, thick, Some((at, at, 2 * pitch - thick)));
                let found = damage(&knot, &cfg, r);
                assert!(
                    found.get(2 * pitch, 2 * pitch),
                    "pitch {pitch} thread {thick}: R = {r} misses the missing knot"
                );
                flooded += (damage(&intact, &cfg, 14).count() > 0) as u32;
                missed += !damage(&knot, &cfg, 14).get(2 * pitch, 2 * pitch) as u32;
            }
        }
        assert!(flooded > 0 && missed > 0, "{flooded} {missed}");
    }

    #[test]
    fn damage_is_the_opening_of_the_closing() {
        // METHOD.md's definition, literally, on random foregrounds around the nets' density.
        use crate::cpu::morphology::{brute::xorshift_mask, close, open};
        let cfg = Config::default().damage;
        let mut seed = 0x9e37_79b9u32;
        for (w, h, r) in [(40, 30, 3), (61, 47, 5), (90, 70, 14), (33, 80, 9)] {
            for density in [3, 6, 8] {
                let fg = xorshift_mask(w, h, &mut seed, |s| s % 10 < density);
                let m = binary_median(&fg, cfg.median_size);
                let want = open(&close(&m, r), r).not();
                assert_eq!(damage(&fg, &cfg, r), want, "{w}x{h} r{r} density {density}");
            }
        }
    }

    #[test]
    fn empty_foreground_is_all_damage_and_full_is_none() {
        let cfg = Config::default().damage;
        assert_eq!(damage(&BitMask::new(50, 40), &cfg, 14).count(), 2000);
        assert_eq!(damage(&BitMask::new(50, 40).not(), &cfg, 14).count(), 0);
    }
}
