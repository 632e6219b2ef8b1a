//! Step 4, single differencing (METHOD.md; thesis 3.5, 4.4, Table 4.4): per plane
//! D = I_k − I_{k−1} of the filtered planes, DDT, OR over the planes → SD_k (SD_0 = 0).
//! The same count serves the duplicate-frame test of step 11.

use crate::config::PlaneThresholds;
use crate::cpu::ddt::ddt;
use crate::frame::{BitMask, Plane};

/// SD_k from the current and the previous accepted frame's filtered planes.
pub fn single_difference(
    current: &[Plane],
    previous: &[Plane],
    thresholds: &PlaneThresholds,
) -> BitMask {
    let (w, h) = (current[0].width, current[0].height);
    let t = thresholds.as_array();
    BitMask::from_fn(w, h, |x, y| {
        (0..current.len()).any(|c| {
            ddt(
                current[c].get(x, y) as i32 - previous[c].get(x, y) as i32,
                t[c],
            )
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Config;

    fn planes(v: [u8; 5]) -> Vec<Plane> {
        v.iter()
            .map(|&x| Plane::from_vec(3, 2, vec![x; 6]))
            .collect()
    }

    #[test]
    fn signed_thresholds_per_plane() {
        let t = Config::default().single_difference.thresholds; // R 50/10 ... S 12/50, V 55/12
        let base = planes([100; 5]);
        // R darker by 49: below T_L = 50 → not set; by 50 → set.
        assert_eq!(
            single_difference(&planes([51, 100, 100, 100, 100]), &base, &t).count(),
            0
        );
        assert_eq!(
            single_difference(&planes([50, 100, 100, 100, 100]), &base, &t).count(),
            6
        );
        // S brighter by 49 (T_U = 50) → not set; darker by 12 (T_L = 12) → set.
        assert_eq!(
            single_difference(&planes([100, 100, 100, 149, 100]), &base, &t).count(),
            0
        );
        assert_eq!(
            single_difference(&planes([100, 100, 100, 88, 100]), &base, &t).count(),
            6
        );
        // V brighter by 12 → set.
        assert_eq!(
            single_difference(&planes([100, 100, 100, 100, 112]), &base, &t).count(),
            6
        );
    }

    #[test]
    fn identical_frames_have_no_motion() {
        let t = Config::default().single_difference.thresholds;
        let p = planes([1, 2, 3, 4, 5]);
        assert_eq!(single_difference(&p, &p, &t).count(), 0);
    }
}
