//! Background subtraction + DDT (METHOD.md step 6; thesis 3.7.1, Table 4.10):
//! T_c = DDT(I_k,c − B̃_c), with the background as it stands after this frame's update.
//!
//! Beyond the thesis (`tmcsu.skip_undefined`, `--preset adaptive`): where the background is
//! undefined (B̃_V = 0) T_c marks nothing. The thesis subtracts B = 0 there, which marks
//! every pixel at least the upper threshold bright, and counts on the overshoot exclusion to
//! drop a plane that is mostly undefined; a plane whose DDT marks too little against 0 to be
//! dropped (T_S with its upper threshold at 70) then marks the water as foreground. V, not
//! B̃_c itself: S = 0 is a defined grey, and every plane is updated at the same pixels.

use crate::config::{Ddt, PlaneThresholds};
use crate::cpu::ddt::ddt;
use crate::frame::{BitMask, Plane, PLANES};

/// T_c of one plane; with `defined` (B̃_V), only where that is not 0.
pub fn subtract_ddt(
    filtered: &Plane,
    smoothed: &Plane,
    t: Ddt,
    defined: Option<&Plane>,
) -> BitMask {
    BitMask::from_fn(filtered.width, filtered.height, |x, y| {
        defined.is_none_or(|v| v.get(x, y) != 0)
            && ddt(filtered.get(x, y) as i32 - smoothed.get(x, y) as i32, t)
    })
}

/// T_c of every plane (the GPU's `subtract_ddt` entry of `pixel_masks.wgsl`, z = plane).
pub fn subtract_ddt_planes(
    filtered: &[Plane],
    smoothed: &[Plane],
    thresholds: &PlaneThresholds,
    skip_undefined: bool,
) -> Vec<BitMask> {
    let defined = skip_undefined.then(|| &smoothed[PLANES - 1]);
    filtered
        .iter()
        .zip(smoothed)
        .zip(thresholds.as_array())
        .map(|((f, s), t)| subtract_ddt(f, s, t, defined))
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
        let t = subtract_ddt(&img, &bg, Ddt::new(30, 7), None);
        assert_eq!(
            (0..4).map(|x| t.get(x, 0)).collect::<Vec<_>>(),
            [true, false, false, true]
        );
    }

    #[test]
    fn undefined_background_makes_bright_pixels_foreground() {
        let bg = Plane::new(3, 1);
        let img = Plane::from_vec(3, 1, vec![0, 9, 10]);
        let t = subtract_ddt(&img, &bg, Ddt::new(30, 10), None);
        assert_eq!(t.count(), 1);
    }

    #[test]
    fn skip_undefined_leaves_the_undefined_background_unmarked() {
        // B̃_V: defined but for pixel 1; B̃_S = 0 at pixel 2 is a defined grey.
        let v = Plane::from_vec(3, 1, vec![40, 0, 40]);
        let s = Plane::from_vec(3, 1, vec![100, 100, 0]);
        let img = Plane::from_vec(3, 1, vec![180, 180, 180]);
        let t = Ddt::new(5, 70);
        let bits = |m: BitMask| (0..3).map(|x| m.get(x, 0)).collect::<Vec<_>>();
        assert_eq!(bits(subtract_ddt(&img, &s, t, None)), [true, true, true]);
        assert_eq!(
            bits(subtract_ddt(&img, &s, t, Some(&v))),
            [true, false, true]
        );
        // Over the planes the test is V's, for every plane.
        let planes = |p: &Plane| vec![p.clone(), p.clone(), p.clone(), p.clone(), v.clone()];
        let th = PlaneThresholds {
            r: t,
            g: t,
            b: t,
            s: t,
            v: Ddt::new(0, 0),
        };
        let masks = subtract_ddt_planes(&planes(&img), &planes(&s), &th, true);
        assert_eq!(bits(masks[3].clone()), [true, false, true]);
        assert_eq!(masks[4].count(), 0);
    }
}
