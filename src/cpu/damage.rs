//! Step 8, damage detection (METHOD.md; thesis 3.10, Fig. 3.18, Table 5.1):
//! M = binary median of FG_k; C = close_R(M); O = open_R(C) with the same disc;
//! damage_k = NOT O. Background that still holds a disc of radius R after closing is damage.

use crate::config::DamageConfig;
use crate::cpu::morphology::{binary_median, close, open};
use crate::frame::BitMask;

/// damage_k from FG_k.
pub fn damage(foreground: &BitMask, cfg: &DamageConfig) -> BitMask {
    let m = binary_median(foreground, cfg.median_size);
    open(&close(&m, cfg.radius), cfg.radius).not()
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
        assert_eq!(damage(&net(163, 123, 20, 3, None), &cfg).count(), 0);
    }

    #[test]
    fn a_hole_larger_than_the_disc_is_found() {
        let cfg = Config::default().damage;
        let d = damage(&net(163, 123, 20, 3, Some((40, 30, 60))), &cfg);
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

    #[test]
    fn empty_foreground_is_all_damage_and_full_is_none() {
        let cfg = Config::default().damage;
        assert_eq!(damage(&BitMask::new(50, 40), &cfg).count(), 2000);
        assert_eq!(damage(&BitMask::new(50, 40).not(), &cfg).count(), 0);
    }
}
