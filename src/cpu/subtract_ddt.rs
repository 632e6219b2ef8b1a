//! Background subtraction + DDT (METHOD.md step 6; thesis 3.7.1, Table 4.10):
//! T_c = DDT(I_k,c − B̃_c), with the background as it stands after this frame's update.

use crate::config::{Ddt, PlaneThresholds};
use crate::cpu::ddt::ddt;
use crate::frame::{BitMask, Plane};

/// T_c of one plane.
pub fn subtract_ddt(filtered: &Plane, smoothed: &Plane, t: Ddt) -> BitMask {
    BitMask::from_fn(filtered.width, filtered.height, |x, y| {
        ddt(filtered.get(x, y) as i32 - smoothed.get(x, y) as i32, t)
    })
}

/// T_c of every plane (the GPU's `subtract_ddt` entry of `pixel_masks.wgsl`, z = plane).
pub fn subtract_ddt_planes(
    filtered: &[Plane],
    smoothed: &[Plane],
    thresholds: &PlaneThresholds,
) -> Vec<BitMask> {
    filtered
        .iter()
        .zip(smoothed)
        .zip(thresholds.as_array())
        .map(|((f, s), t)| subtract_ddt(f, s, t))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_difference_against_the_background() {
        let bg = Plane::from_vec(4, 1, vec![100; 4]);
        let img = Plane::from_vec(4, 1, vec![70, 71, 106, 107]);
        // R thresholds 30/7: −30 set, −29 not, +6 not, +7 set.
        let t = subtract_ddt(&img, &bg, Ddt::new(30, 7));
        assert_eq!(
            (0..4).map(|x| t.get(x, 0)).collect::<Vec<_>>(),
            [true, false, false, true]
        );
    }

    #[test]
    fn undefined_background_makes_bright_pixels_foreground() {
        let bg = Plane::new(3, 1);
        let img = Plane::from_vec(3, 1, vec![0, 9, 10]);
        let t = subtract_ddt(&img, &bg, Ddt::new(30, 10));
        assert_eq!(t.count(), 1);
    }
}
