//! Damage regions (METHOD.md step 9; thesis 3.10.1): 8-connected components of damage_k with
//! area, centroid and bounding box. Shared by both engines: the GPU engine labels the damage
//! mask it reads back.
//!
//! Regions are numbered in raster order of their first pixel (top row first, then left), so
//! two implementations list them identically.

use serde::Serialize;

use crate::frame::BitMask;

/// One connected damage region. Coordinates are pixels; the bounding box is inclusive.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Region {
    pub id: usize,
    pub area: u64,
    /// Mean x and y of the region's pixels.
    pub centroid: [f64; 2],
    /// `[x_min, y_min, x_max, y_max]`, inclusive.
    pub bbox: [usize; 4],
}

/// Where a damage region lies against the assessable area (issue 13), in `regions.jsonl`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RegionAssess {
    /// It touches the area's border (or lies outside it in part).
    pub edge: bool,
    /// Some pixel of it lies inside the area.
    pub assessed: bool,
}

/// Label of pixels outside every region in [`labelled_regions`].
pub const UNLABELLED: u32 = u32::MAX;

/// Per label of a label image with `count` labels: (whether a pixel of it lies outside `area`
/// or next to a pixel outside it, 4-connected within the frame; whether a pixel of it lies
/// inside `area`). The assessable area's border (issue 13): a region touching it is
/// `"edge"`, one with no pixel inside it was not assessed.
pub fn area_border(labels: &[u32], count: usize, area: &BitMask) -> Vec<(bool, bool)> {
    let (w, h) = (area.width, area.height);
    let mut out = vec![(false, false); count];
    for y in 0..h {
        for x in 0..w {
            let l = labels[y * w + x];
            if l == UNLABELLED {
                continue;
            }
            let o = &mut out[l as usize];
            let inside = area.get(x, y);
            o.1 |= inside;
            o.0 |= !inside
                || (x > 0 && !area.get(x - 1, y))
                || (x + 1 < w && !area.get(x + 1, y))
                || (y > 0 && !area.get(x, y - 1))
                || (y + 1 < h && !area.get(x, y + 1));
        }
    }
    out
}

/// Clears the 8-connected components of `mask` smaller than `min_area` pixels
/// (`damage.min_area`: what counts as a region) and returns how many pixels it cleared.
pub fn drop_small(mask: &mut BitMask, min_area: u64) -> u64 {
    if min_area <= 1 {
        return 0;
    }
    let (labels, found) = labelled_regions(mask);
    if found.iter().all(|r| r.area >= min_area) {
        return 0;
    }
    let mut cleared = 0;
    for (i, &l) in labels.iter().enumerate() {
        if l != UNLABELLED && found[l as usize].area < min_area {
            mask.set(i % mask.width, i / mask.width, false);
            cleared += 1;
        }
    }
    cleared
}

/// 8-connected components of `mask`, in raster order of their first pixel.
pub fn regions(mask: &BitMask) -> Vec<Region> {
    labelled_regions(mask).1
}

/// [`regions`] plus a row-major label image: `labels[y * width + x]` is the region id of a set
/// pixel, [`UNLABELLED`] elsewhere. Scoring ([`crate::eval`]) needs to know which pixel belongs
/// to which region.
pub fn labelled_regions(mask: &BitMask) -> (Vec<u32>, Vec<Region>) {
    let (w, h) = (mask.width, mask.height);
    let mut label = vec![UNLABELLED; w * h];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    for y0 in 0..h {
        for x0 in 0..w {
            if !mask.get(x0, y0) || label[y0 * w + x0] != UNLABELLED {
                continue;
            }
            let id = out.len();
            let (mut area, mut sx, mut sy) = (0u64, 0u64, 0u64);
            let mut bbox = [x0, y0, x0, y0];
            label[y0 * w + x0] = id as u32;
            stack.push((x0, y0));
            while let Some((x, y)) = stack.pop() {
                area += 1;
                sx += x as u64;
                sy += y as u64;
                bbox = [
                    bbox[0].min(x),
                    bbox[1].min(y),
                    bbox[2].max(x),
                    bbox[3].max(y),
                ];
                for ny in y.saturating_sub(1)..=(y + 1).min(h - 1) {
                    for nx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                        if mask.get(nx, ny) && label[ny * w + nx] == UNLABELLED {
                            label[ny * w + nx] = id as u32;
                            stack.push((nx, ny));
                        }
                    }
                }
            }
            out.push(Region {
                id,
                area,
                centroid: [sx as f64 / area as f64, sy as f64 / area as f64],
                bbox,
            });
        }
    }
    (label, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagonal_pixels_join_and_order_is_raster() {
        // Two regions: a diagonal pair (8-connected) at the top left, a 2x2 block lower right.
        let m = BitMask::from_fn(6, 5, |x, y| {
            (x, y) == (0, 0) || (x, y) == (1, 1) || ((3..5).contains(&x) && (3..5).contains(&y))
        });
        let r = regions(&m);
        assert_eq!(r.len(), 2);
        assert_eq!((r[0].area, r[0].bbox), (2, [0, 0, 1, 1]));
        assert_eq!(r[0].centroid, [0.5, 0.5]);
        assert_eq!((r[1].area, r[1].bbox), (4, [3, 3, 4, 4]));
        assert_eq!(r[1].centroid, [3.5, 3.5]);
    }

    #[test]
    fn u_shape_is_one_region() {
        // The scan meets the two arms first; the flood joins them through the bottom.
        let m = BitMask::from_fn(5, 3, |x, y| x == 0 || x == 4 || y == 2);
        let r = regions(&m);
        assert_eq!(r.len(), 1);
        assert_eq!(r[0].area, 9);
    }

    #[test]
    fn labels_name_each_pixels_region() {
        let m = BitMask::from_fn(6, 5, |x, y| (x, y) == (5, 0) || (x < 2 && y > 2));
        let (labels, r) = labelled_regions(&m);
        assert_eq!(r.len(), 2);
        assert_eq!(labels[5], 0);
        assert_eq!(labels[3 * 6], 1);
        assert_eq!(labels[4 * 6 + 1], 1);
        assert_eq!(labels[0], UNLABELLED);
        assert_eq!(
            labels.iter().filter(|&&l| l != UNLABELLED).count() as u64,
            m.count()
        );
    }

    #[test]
    fn small_regions_are_dropped_and_the_rest_kept() {
        // Areas 1, 4 (a 2×2 block) and 6 (a 3×2 block, diagonal neighbours joining it).
        let mut m = BitMask::from_fn(12, 6, |x, y| {
            (x, y) == (0, 0)
                || ((3..5).contains(&x) && y < 2)
                || ((8..11).contains(&x) && (3..5).contains(&y))
        });
        let before = m.clone();
        assert_eq!(drop_small(&mut m, 1), 0);
        assert_eq!(m, before);
        assert_eq!(drop_small(&mut m, 4), 1);
        assert_eq!(
            regions(&m).iter().map(|r| r.area).collect::<Vec<_>>(),
            [4, 6]
        );
        assert_eq!(drop_small(&mut m, 7), 10);
        assert_eq!(m.count(), 0);
    }

    #[test]
    fn empty_mask_has_no_regions() {
        assert!(regions(&BitMask::new(7, 3)).is_empty());
    }
}
