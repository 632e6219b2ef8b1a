//! The operator overlay: the input frame with damage tinted red, each damage region outlined
//! and its centroid marked with a cross. A pure function of its inputs, integer-only, so it
//! is easy to test and gives the same picture for the CPU and GPU engines.

use crate::frame::{BitMask, RgbFrame};
use crate::regions::Region;

/// Colour damage pixels are blended with (half and half).
pub const TINT: [u8; 3] = [255, 0, 0];
/// Colour of region outlines: damage pixels with a 4-neighbour outside the damage (or the frame).
pub const OUTLINE: [u8; 3] = [255, 255, 0];
/// Colour of the centroid crosses.
pub const CROSS: [u8; 3] = [0, 255, 255];
/// Arm length of a centroid cross, in pixels.
pub const CROSS_ARM: isize = 3;

/// Draws the overlay; `damage` must have the frame's size.
pub fn overlay(frame: &RgbFrame, damage: &BitMask, regions: &[Region]) -> RgbFrame {
    assert_eq!((frame.width, frame.height), (damage.width, damage.height));
    let (w, h) = (frame.width, frame.height);
    let mut out = frame.clone();
    let mut put = |x: usize, y: usize, c: [u8; 3]| {
        let i = 3 * (y * w + x);
        out.data[i..i + 3].copy_from_slice(&c);
    };
    for y in 0..h {
        for x in 0..w {
            if damage.get(x, y) {
                let p = frame.pixel(x, y);
                let blend = |c: usize| ((p[c] as u16 + TINT[c] as u16) / 2) as u8;
                put(x, y, [blend(0), blend(1), blend(2)]);
            }
        }
    }
    let inside = |x: isize, y: isize| {
        x >= 0
            && y >= 0
            && (x as usize) < w
            && (y as usize) < h
            && damage.get(x as usize, y as usize)
    };
    for r in regions {
        let [x0, y0, x1, y1] = r.bbox;
        for y in y0..=y1.min(h.saturating_sub(1)) {
            for x in x0..=x1.min(w.saturating_sub(1)) {
                let (xi, yi) = (x as isize, y as isize);
                let edge = [(-1, 0), (1, 0), (0, -1), (0, 1)]
                    .iter()
                    .any(|(dx, dy)| !inside(xi + dx, yi + dy));
                if damage.get(x, y) && edge {
                    put(x, y, OUTLINE);
                }
            }
        }
    }
    for r in regions {
        let (cx, cy) = (
            r.centroid[0].round() as isize,
            r.centroid[1].round() as isize,
        );
        for d in -CROSS_ARM..=CROSS_ARM {
            for (x, y) in [(cx + d, cy), (cx, cy + d)] {
                if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
                    put(x as usize, y as usize, CROSS);
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::regions::regions;

    fn grey(w: usize, h: usize) -> RgbFrame {
        let data = (0..w * h)
            .flat_map(|i| [(i % 200) as u8, 100, 50])
            .collect();
        RgbFrame::new(w, h, data)
    }

    #[test]
    fn tint_only_where_damage() {
        let frame = grey(20, 10);
        let damage = BitMask::from_fn(20, 10, |x, y| (3..9).contains(&x) && (2..6).contains(&y));
        let out = overlay(&frame, &damage, &[]);
        for y in 0..10 {
            for x in 0..20 {
                let (p, q) = (frame.pixel(x, y), out.pixel(x, y));
                if damage.get(x, y) {
                    assert_eq!(q, [((p[0] as u16 + 255) / 2) as u8, 50, 25], "({x},{y})");
                } else {
                    assert_eq!(q, p, "({x},{y}) changed outside damage");
                }
            }
        }
    }

    #[test]
    fn outline_and_cross_mark_each_region() {
        let frame = grey(30, 20);
        let damage = BitMask::from_fn(30, 20, |x, y| (5..16).contains(&x) && (4..15).contains(&y));
        let r = regions(&damage);
        let out = overlay(&frame, &damage, &r);
        // Corners and edges of the square are outlined, the centroid (10, 9) is crossed.
        assert_eq!(out.pixel(5, 4), OUTLINE);
        assert_eq!(out.pixel(15, 9), OUTLINE);
        assert_eq!(out.pixel(10, 9), CROSS);
        assert_eq!(out.pixel(10 + CROSS_ARM as usize, 9), CROSS);
        assert_eq!(out.pixel(10, 9 - CROSS_ARM as usize), CROSS);
        // Interior away from the cross is tinted, outside untouched.
        assert_eq!(out.pixel(7, 6)[1], frame.pixel(7, 6)[1] / 2);
        assert_eq!(out.pixel(20, 2), frame.pixel(20, 2));
    }

    #[test]
    fn cross_near_the_border_is_clipped() {
        let frame = grey(4, 4);
        let damage = BitMask::from_fn(4, 4, |x, y| x == 0 && y == 0);
        let out = overlay(&frame, &damage, &regions(&damage));
        assert_eq!(out.pixel(0, 0), CROSS);
        assert_eq!(out.pixel(3, 0), CROSS);
    }
}
