//! Step 1, colour conversion (METHOD.md; thesis 2.1, 4.1): R, G, B copied, V = max(R, G, B),
//! S = 0 if V = 0 else (255·(V − min) + V/2) / V (integer division, **pinned**). Hue is unused.

use crate::frame::{Plane, RgbFrame, PLANES};

/// S and V of one pixel.
#[inline]
pub fn saturation_value(r: u8, g: u8, b: u8) -> (u8, u8) {
    let v = r.max(g).max(b) as u32;
    let min = r.min(g).min(b) as u32;
    // S = 0 where V = 0.
    let s = (255 * (v - min) + v / 2).checked_div(v).unwrap_or(0);
    (s as u8, v as u8)
}

/// The five planes R, G, B, S, V of an RGB frame.
pub fn colour(frame: &RgbFrame) -> [Plane; PLANES] {
    let (w, h) = (frame.width, frame.height);
    let mut planes: [Plane; PLANES] = std::array::from_fn(|_| Plane::new(w, h));
    for (i, px) in frame.data.chunks_exact(3).enumerate() {
        let (s, v) = saturation_value(px[0], px[1], px[2]);
        for (plane, value) in planes.iter_mut().zip([px[0], px[1], px[2], s, v]) {
            plane.data[i] = value;
        }
    }
    planes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_worked_pixels() {
        assert_eq!(saturation_value(0, 0, 0), (0, 0));
        assert_eq!(saturation_value(200, 200, 200), (0, 200));
        assert_eq!(saturation_value(255, 0, 0), (255, 255));
        // V = 100, min = 50: (255·50 + 50) / 100 = 128 (127.5 rounds half up).
        assert_eq!(saturation_value(100, 50, 75), (128, 100));
        // V = 3, min = 1: (510 + 1) / 3 = 170.
        assert_eq!(saturation_value(1, 3, 2), (170, 3));
    }

    #[test]
    fn planes_in_channel_order() {
        let f = RgbFrame::new(2, 1, vec![10, 20, 30, 0, 0, 0]);
        let p = colour(&f);
        assert_eq!(p[0].data, vec![10, 0]);
        assert_eq!(p[1].data, vec![20, 0]);
        assert_eq!(p[2].data, vec![30, 0]);
        assert_eq!(p[3].data, vec![170, 0]); // (255·20 + 15) / 30
        assert_eq!(p[4].data, vec![30, 0]);
    }

    #[test]
    fn exhaustive_against_exact_rounding() {
        // S is 255·(V−min)/V rounded half up, for every (V, min).
        for v in 1..=255u32 {
            for min in 0..=v {
                let (s, vv) = saturation_value(v as u8, min as u8, min as u8);
                let exact2 = 2 * 255 * (v - min); // 2·255·(V−min)/V, compare with 2s ± 1
                assert!(2 * s as u32 * v <= exact2 + v && exact2 < (2 * s as u32 + 1) * v);
                assert_eq!(vv as u32, v);
            }
        }
    }
}
