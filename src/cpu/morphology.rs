//! Binary morphology with discs and the binary median (METHOD.md steps 3, 6 and 8; thesis
//! 2.4, 3.10).
//!
//! * The disc of radius r is every (dx, dy) with dx² + dy² ≤ r² (**pinned**).
//! * Dilation treats pixels outside the image as 0 and erosion as 1, so borders never create
//!   or remove structure. Hence erode(X) = NOT dilate(NOT X) with an in-image complement, and
//!   closing and opening reduce to dilations.
//! * Dilation is exact and its cost does not grow with r: per column, the distance to the
//!   nearest set pixel (capped at r + 1); then per row, each pixel x′ with vertical distance
//!   g ≤ r covers [x′ − w(g), x′ + w(g)] where w(g) = ⌊√(r² − g²)⌋ is the disc's half width at
//!   height g, and two sweeps find the covered pixels. The GPU shader runs the same two passes.
//!   The brute-force definition checks it in the tests.
//! * Eroding twice by the disc D is eroding once by D ⊕ D, exactly, borders included
//!   ([`erode_twice`]): the same two passes with D ⊕ D's half widths, whose extent is 2r.
//!   The damage step (close, then open, with the same disc) meets in two such erosions.
//! * The binary median of an odd s×s window is set when at least (s² + 1)/2 pixels are set
//!   (**pinned**: 5 of 9 for 3×3). It is a filter, so it reads outside pixels replicated.

use crate::disc::{disc_half_widths, disc_sum_half_widths};
use crate::frame::BitMask;

/// Vertical distance from each pixel to the nearest set pixel of its column, capped at
/// `cap` (row-major, one u32 per pixel). First of the two dilation passes.
pub fn column_distance(mask: &BitMask, cap: u32) -> Vec<u32> {
    let (w, h) = (mask.width, mask.height);
    let mut dist = vec![cap; w * h];
    for x in 0..w {
        let mut d = cap;
        for y in 0..h {
            d = if mask.get(x, y) { 0 } else { (d + 1).min(cap) };
            dist[y * w + x] = d;
        }
        let mut d = cap;
        for y in (0..h).rev() {
            d = if mask.get(x, y) { 0 } else { (d + 1).min(cap) };
            let i = y * w + x;
            dist[i] = dist[i].min(d);
        }
    }
    dist
}

/// Second dilation pass: a pixel is set when some x′ in its row with column distance
/// g ≤ r lies within the shape's half width `half[g]`, r = `half.len() − 1` (the shape's
/// extent: the disc's radius, or 2r for D ⊕ D).
pub fn row_cover(dist: &[u32], width: usize, height: usize, half: &[u32]) -> BitMask {
    let r = half.len() as u32 - 1;
    let mut out = BitMask::new(width, height);
    for y in 0..height {
        let row = &dist[y * width..(y + 1) * width];
        // Rightmost pixel reached by any interval starting at or left of x.
        let mut reach = -1i64;
        for (x, &g) in row.iter().enumerate() {
            if g <= r {
                reach = reach.max(x as i64 + half[g as usize] as i64);
            }
            if reach >= x as i64 {
                out.set(x, y, true);
            }
        }
        // Leftmost pixel reached by any interval starting at or right of x.
        let mut reach = i64::MAX;
        for (x, &g) in row.iter().enumerate().rev() {
            if g <= r {
                reach = reach.min(x as i64 - half[g as usize] as i64);
            }
            if reach <= x as i64 {
                out.set(x, y, true);
            }
        }
    }
    out
}

/// Dilation by the symmetric shape with half widths `half` (non-increasing in g, so that a
/// column's nearest set pixel decides); outside pixels count as 0.
fn dilate_by(mask: &BitMask, half: &[u32]) -> BitMask {
    let extent = half.len() as u32 - 1;
    row_cover(
        &column_distance(mask, extent + 1),
        mask.width,
        mask.height,
        half,
    )
}

/// Dilation by the disc of radius r; outside pixels count as 0.
pub fn dilate(mask: &BitMask, r: u32) -> BitMask {
    if r == 0 {
        return mask.clone();
    }
    dilate_by(mask, &disc_half_widths(r))
}

/// erode(erode(X, r), r), as one erosion by D ⊕ D. With outside pixels counting as 1 the two
/// agree at the borders too: where a pixel p's D ⊕ D reaches an unset z, p + a = z − b with
/// a, b in D, and moving a and b's coordinates towards each other's side (D is symmetric and
/// shrinks towards its axes) puts p + a between p and z, so inside the image.
pub fn erode_twice(mask: &BitMask, r: u32) -> BitMask {
    if r == 0 {
        return mask.clone();
    }
    dilate_by(&mask.not(), &disc_sum_half_widths(r)).not()
}

/// Erosion by the disc of radius r; outside pixels count as 1.
pub fn erode(mask: &BitMask, r: u32) -> BitMask {
    dilate(&mask.not(), r).not()
}

/// Closing: dilation then erosion.
pub fn close(mask: &BitMask, r: u32) -> BitMask {
    erode(&dilate(mask, r), r)
}

/// Opening: erosion then dilation.
pub fn open(mask: &BitMask, r: u32) -> BitMask {
    dilate(&erode(mask, r), r)
}

/// Binary median of an odd `size`×`size` window with replicated borders: set when at least
/// (size² + 1)/2 of the window is set.
pub fn binary_median(mask: &BitMask, size: u32) -> BitMask {
    let (w, h) = (mask.width as isize, mask.height as isize);
    let half = (size / 2) as isize;
    let need = (size * size).div_ceil(2);
    BitMask::from_fn(mask.width, mask.height, |x, y| {
        let mut set = 0;
        for dy in -half..=half {
            for dx in -half..=half {
                let xx = (x as isize + dx).clamp(0, w - 1) as usize;
                let yy = (y as isize + dy).clamp(0, h - 1) as usize;
                set += mask.get(xx, yy) as u32;
            }
        }
        set >= need
    })
}

#[cfg(test)]
pub(crate) mod brute {
    //! The definitions, pixel by pixel, to check the fast algorithms against.
    use crate::frame::BitMask;

    /// A `w`×`h` test mask from the xorshift32 stream `seed` (advanced once a pixel,
    /// row-major): set where `keep` holds for the state.
    pub fn xorshift_mask(
        w: usize,
        h: usize,
        seed: &mut u32,
        keep: impl Fn(u32) -> bool,
    ) -> BitMask {
        BitMask::from_fn(w, h, |_, _| {
            *seed ^= *seed << 13;
            *seed ^= *seed >> 17;
            *seed ^= *seed << 5;
            keep(*seed)
        })
    }

    pub fn disc(r: u32) -> Vec<(isize, isize)> {
        let r = r as isize;
        let mut d = Vec::new();
        for dy in -r..=r {
            for dx in -r..=r {
                if dx * dx + dy * dy <= r * r {
                    d.push((dx, dy));
                }
            }
        }
        d
    }

    /// Out pixel set if any in-image pixel of the disc around it is set.
    pub fn dilate(mask: &BitMask, r: u32) -> BitMask {
        let d = disc(r);
        let (w, h) = (mask.width as isize, mask.height as isize);
        BitMask::from_fn(mask.width, mask.height, |x, y| {
            d.iter().any(|&(dx, dy)| {
                let (xx, yy) = (x as isize + dx, y as isize + dy);
                (0..w).contains(&xx) && (0..h).contains(&yy) && mask.get(xx as usize, yy as usize)
            })
        })
    }

    /// Out pixel set if every in-image pixel of the disc around it is set.
    pub fn erode(mask: &BitMask, r: u32) -> BitMask {
        let d = disc(r);
        let (w, h) = (mask.width as isize, mask.height as isize);
        BitMask::from_fn(mask.width, mask.height, |x, y| {
            d.iter().all(|&(dx, dy)| {
                let (xx, yy) = (x as isize + dx, y as isize + dy);
                !((0..w).contains(&xx) && (0..h).contains(&yy))
                    || mask.get(xx as usize, yy as usize)
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::disc::disc_area;
    use proptest::prelude::*;

    fn mask_strategy(max: usize) -> impl Strategy<Value = BitMask> {
        (1..=max, 1..=max, 0u8..=100).prop_flat_map(|(w, h, density)| {
            proptest::collection::vec(0u8..100, w * h)
                .prop_map(move |v| BitMask::from_fn(w, h, |x, y| v[y * w + x] < density))
        })
    }

    #[test]
    fn disc_sizes() {
        for (r, n) in [(0, 1), (1, 5), (2, 13), (3, 29), (14, 613)] {
            assert_eq!(disc_area(r), n, "radius {r}");
            assert_eq!(brute::disc(r).len() as u64, n, "brute radius {r}");
        }
    }

    #[test]
    fn single_pixel_dilates_to_the_disc() {
        let mut m = BitMask::new(41, 41);
        m.set(20, 20, true);
        for r in [0, 1, 2, 3, 14] {
            assert_eq!(dilate(&m, r).count(), disc_area(r), "radius {r}");
        }
    }

    #[test]
    fn borders_neither_create_nor_remove() {
        // A full image stays full under erosion (outside = 1), an empty one empty under dilation.
        let full = BitMask::new(13, 7).not();
        assert_eq!(erode(&full, 3), full);
        assert_eq!(open(&full, 3), full);
        let empty = BitMask::new(13, 7);
        assert_eq!(dilate(&empty, 3), empty);
        assert_eq!(close(&empty, 3), empty);
    }

    #[test]
    fn all_small_sizes_against_brute_force() {
        // Every mask size up to 9×9 with a deterministic pattern, radii 0..=4.
        let mut seed = 0x9e37_79b9u32;
        for w in 1..=9 {
            for h in 1..=9 {
                let m = brute::xorshift_mask(w, h, &mut seed, |s| s.is_multiple_of(3));
                for r in 0..=4 {
                    assert_eq!(dilate(&m, r), brute::dilate(&m, r), "dilate {w}x{h} r{r}");
                    assert_eq!(erode(&m, r), brute::erode(&m, r), "erode {w}x{h} r{r}");
                }
            }
        }
    }

    #[test]
    fn the_discs_sum_is_every_a_plus_b() {
        for r in 0..=9 {
            let d = brute::disc(r);
            let mut sum = std::collections::BTreeSet::new();
            for a in &d {
                for b in &d {
                    sum.insert((a.0 + b.0, a.1 + b.1));
                }
            }
            let half = disc_sum_half_widths(r);
            let from_half: std::collections::BTreeSet<(isize, isize)> = (0..=2 * r as isize)
                .flat_map(|g| {
                    let w = half[g as usize] as isize;
                    (-w..=w).flat_map(move |dx| [(dx, g), (dx, -g)])
                })
                .collect();
            assert_eq!(from_half, sum, "radius {r}");
            assert!(
                half.windows(2).all(|p| p[0] >= p[1]),
                "radius {r}: {half:?}"
            );
        }
    }

    #[test]
    fn eroding_twice_is_one_erosion_by_the_sum_at_all_small_sizes() {
        let mut seed = 0x2545_f491u32;
        for w in 1..=9 {
            for h in 1..=9 {
                for density in [2, 5, 9] {
                    let m = brute::xorshift_mask(w, h, &mut seed, |s| s % 10 < density);
                    for r in 0..=4 {
                        let twice = brute::erode(&brute::erode(&m, r), r);
                        assert_eq!(erode_twice(&m, r), twice, "{w}x{h} density {density} r{r}");
                    }
                }
            }
        }
    }

    #[test]
    fn median_majority_and_borders() {
        // A lone pixel vanishes.
        let mut m = BitMask::new(5, 5);
        m.set(2, 2, true);
        assert_eq!(binary_median(&m, 3).count(), 0);
        // A 2×2 block in the corner: at (0, 0) clamping replicates the block, so all 9 taps
        // are set; at (1, 0) and (0, 1) the replicated border row gives 6 of 9; at (1, 1) only
        // the block's own 4 of 9 are set.
        let m = BitMask::from_fn(5, 5, |x, y| x < 2 && y < 2);
        let out = binary_median(&m, 3);
        assert!(out.get(0, 0) && out.get(1, 0) && out.get(0, 1) && !out.get(1, 1));
        assert_eq!(out.count(), 3);
        // Exactly 5 of 9 set → set; 4 of 9 → clear.
        let five = BitMask::from_fn(3, 3, |x, y| (x + 3 * y) < 5);
        assert!(binary_median(&five, 3).get(1, 1));
        let four = BitMask::from_fn(3, 3, |x, y| (x + 3 * y) < 4);
        assert!(!binary_median(&four, 3).get(1, 1));
        // Size 1 is the identity.
        let any = BitMask::from_fn(7, 3, |x, y| (x ^ y) & 1 == 0);
        assert_eq!(binary_median(&any, 1), any);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        #[test]
        fn dilate_and_erode_match_definition(m in mask_strategy(24), r in 0u32..8) {
            prop_assert_eq!(dilate(&m, r), brute::dilate(&m, r));
            prop_assert_eq!(erode(&m, r), brute::erode(&m, r));
        }

        #[test]
        fn erode_twice_matches_two_erosions(m in mask_strategy(40), r in 0u32..10) {
            prop_assert_eq!(erode_twice(&m, r), erode(&erode(&m, r), r));
        }

        #[test]
        fn closing_contains_opening_is_contained(m in mask_strategy(20), r in 0u32..5) {
            let c = close(&m, r);
            let o = open(&m, r);
            for y in 0..m.height {
                for x in 0..m.width {
                    prop_assert!(!m.get(x, y) || c.get(x, y));
                    prop_assert!(!o.get(x, y) || m.get(x, y));
                }
            }
            // Idempotence of closing and opening.
            prop_assert_eq!(close(&c, r), c);
            prop_assert_eq!(open(&o, r), o);
        }

        #[test]
        fn median_matches_counting(m in mask_strategy(16), half in 0u32..3) {
            let size = 2 * half + 1;
            let out = binary_median(&m, size);
            let (w, h) = (m.width as isize, m.height as isize);
            for y in 0..h {
                for x in 0..w {
                    let mut n = 0;
                    for yy in y - half as isize..=y + half as isize {
                        for xx in x - half as isize..=x + half as isize {
                            n += m.get(xx.clamp(0, w - 1) as usize, yy.clamp(0, h - 1) as usize) as u32;
                        }
                    }
                    prop_assert_eq!(out.get(x as usize, y as usize), 2 * n > size * size);
                }
            }
        }
    }
}
