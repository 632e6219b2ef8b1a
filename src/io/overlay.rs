//! The operator overlay: the input frame with damage tinted red, each damage region outlined
//! and its centroid marked with a cross. A pure function of its inputs, integer-only, so it
//! is easy to test and gives the same picture for the CPU and GPU engines.
//!
//! With confirmation on ([`overlay_confirmed`]) only confirmed damage is drawn solid, with its
//! site id beside it; the thesis's unconfirmed candidates are thin outlines.

use crate::frame::{BitMask, RgbFrame};
use crate::regions::Region;
use crate::sites::Confirmation;

/// Colour confirmed damage is blended with (three quarters).
pub const CONFIRMED: [u8; 3] = [255, 0, 0];
/// Outline of thesis damage regions that are not confirmed.
pub const CANDIDATE: [u8; 3] = [255, 160, 0];
/// Site ids.
pub const LABEL: [u8; 3] = [255, 255, 255];

/// 3×5 digit glyphs, one row per 3 bits, top row first.
const DIGITS: [[u8; 5]; 10] = [
    [7, 5, 5, 5, 7],
    [2, 6, 2, 2, 7],
    [7, 1, 7, 4, 7],
    [7, 1, 3, 1, 7],
    [5, 5, 7, 1, 1],
    [7, 4, 7, 1, 7],
    [7, 4, 7, 5, 7],
    [7, 1, 1, 1, 1],
    [7, 5, 7, 5, 7],
    [7, 5, 7, 1, 7],
];

/// What was not assessed (issue 13) is shown darkened to a third and tinted blue, so damage
/// drawn there still shows but plainly outside the net that could be judged.
pub fn shade_unassessed(img: &mut RgbFrame, assessable: &BitMask) {
    assert_eq!(
        (img.width, img.height),
        (assessable.width, assessable.height)
    );
    let w = img.width;
    for (i, px) in img.data.chunks_exact_mut(3).enumerate() {
        if !assessable.get(i % w, i / w) {
            px[0] /= 3;
            px[1] /= 3;
            px[2] = px[2] / 3 + 60;
        }
    }
}

/// Pixels of `mask` with a 4-neighbour outside it (or the frame).
fn is_edge(mask: &BitMask, x: usize, y: usize) -> bool {
    let (w, h) = (mask.width as isize, mask.height as isize);
    [(-1, 0), (1, 0), (0, -1), (0, 1)].iter().any(|(dx, dy)| {
        let (nx, ny) = (x as isize + dx, y as isize + dy);
        nx < 0 || ny < 0 || nx >= w || ny >= h || !mask.get(nx as usize, ny as usize)
    })
}

/// The overlay with confirmation: confirmed damage tinted solid with an outline and its site
/// id (digits at twice the glyph size above its box), unconfirmed thesis regions as outlines.
pub fn overlay_confirmed(
    frame: &RgbFrame,
    damage: &BitMask,
    regions: &[Region],
    confirmation: &Confirmation,
) -> RgbFrame {
    let conf = &confirmation.confirmed;
    assert_eq!((frame.width, frame.height), (damage.width, damage.height));
    assert_eq!((conf.width, conf.height), (damage.width, damage.height));
    let (w, h) = (frame.width, frame.height);
    let mut out = frame.clone();
    let put = |out: &mut RgbFrame, x: usize, y: usize, c: [u8; 3]| {
        let i = 3 * (y * w + x);
        out.data[i..i + 3].copy_from_slice(&c);
    };
    for (r, status) in regions.iter().zip(&confirmation.regions) {
        if status.confirmed {
            continue;
        }
        let [x0, y0, x1, y1] = r.bbox;
        for y in y0..=y1 {
            for x in x0..=x1 {
                if damage.get(x, y) && is_edge(damage, x, y) && !conf.get(x, y) {
                    put(&mut out, x, y, CANDIDATE);
                }
            }
        }
    }
    for y in 0..h {
        for x in 0..w {
            if conf.get(x, y) {
                let c = if is_edge(conf, x, y) {
                    OUTLINE
                } else {
                    let p = frame.pixel(x, y);
                    let blend = |c: usize| ((p[c] as u16 + 3 * CONFIRMED[c] as u16) / 4) as u8;
                    [blend(0), blend(1), blend(2)]
                };
                put(&mut out, x, y, c);
            }
        }
    }
    for (r, site) in &confirmation.confirmed_regions {
        let text = site.to_string();
        // Above the box, or inside its top when there is no room.
        let (x0, y0) = (
            r.bbox[0],
            r.bbox[1].checked_sub(12).unwrap_or(r.bbox[1] + 1),
        );
        for (i, ch) in text.bytes().enumerate() {
            let glyph = DIGITS[(ch - b'0') as usize];
            for (gy, bits) in glyph.iter().enumerate() {
                for gx in 0..3 {
                    if bits >> (2 - gx) & 1 == 0 {
                        continue;
                    }
                    for (sx, sy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let (x, y) = (x0 + 8 * i + 2 * gx + sx, y0 + 2 * gy + sy);
                        if x < w && y < h {
                            put(&mut out, x, y, LABEL);
                        }
                    }
                }
            }
        }
    }
    out
}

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
    fn confirmed_solid_with_site_id_candidates_outlined() {
        use crate::sites::RegionStatus;
        let frame = grey(40, 30);
        // Two thesis regions; the right one is confirmed as site 7.
        let damage = BitMask::from_fn(40, 30, |x, y| {
            (2..8).contains(&x) && (15..21).contains(&y)
                || (20..30).contains(&x) && (14..24).contains(&y)
        });
        let r = regions(&damage);
        let confirmed = BitMask::from_fn(40, 30, |x, y| x >= 20 && damage.get(x, y));
        let c = Confirmation {
            // Raster order: the right region starts a row higher.
            regions: vec![
                RegionStatus {
                    confirmed: true,
                    site: Some(7),
                },
                RegionStatus::default(),
            ],
            confirmed_regions: vec![(regions(&confirmed)[0].clone(), 7)],
            confirmed,
        };
        let out = overlay_confirmed(&frame, &damage, &r, &c);
        // The candidate: outline only, inside untouched.
        assert_eq!(out.pixel(2, 15), CANDIDATE);
        assert_eq!(out.pixel(4, 17), frame.pixel(4, 17));
        // The confirmed region: outline, solid tint inside.
        assert_eq!(out.pixel(20, 14), OUTLINE);
        let p = frame.pixel(25, 19);
        assert_eq!(out.pixel(25, 19)[2], ((p[2] as u16) / 4) as u8);
        // "7" at twice the glyph size above the box (y 2..12): its top row is set.
        assert_eq!(out.pixel(20, 2), LABEL);
        assert_eq!(out.pixel(24, 3), LABEL);
        assert_eq!(out.pixel(20, 6), frame.pixel(20, 6));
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
