//! Background smoothing (METHOD.md step 6; thesis 3.7.1, Table 4.10): B̃ = the s×s median of B,
//! s = 31 by default (the thesis's 30 rounded up to an odd window, **pinned**), replicated
//! borders. The window count s² is odd, so the median is the middle value.
//!
//! The reference slides a 256-bin histogram along each row (Huang's algorithm) and tracks the
//! median from one pixel to the next, so the cost per pixel is O(s) instead of O(s² log s).
//! A brute-force sort checks it in the tests.

use crate::frame::Plane;

/// The s×s median of a plane (s odd), replicated borders.
pub fn median_smooth(background: &Plane, window: u32) -> Plane {
    let (w, h) = (background.width as isize, background.height as isize);
    let half = (window / 2) as isize;
    let rank = window * window / 2; // 0-based rank of the middle value
    let mut out = Plane::new(background.width, background.height);
    for y in 0..h {
        let mut hist = [0u32; 256];
        // m = the median so far, `below` = how many window values are < m.
        let (mut m, mut below) = (0usize, 0u32);
        // Adds (+1) or removes (−1) one clamped column of the window.
        let column = |hist: &mut [u32; 256], below: &mut u32, m: usize, x: isize, add: bool| {
            let xx = x.clamp(0, w - 1);
            for yy in y - half..=y + half {
                let v = background.get_clamped(xx, yy) as usize;
                if add {
                    hist[v] += 1;
                    *below += (v < m) as u32;
                } else {
                    hist[v] -= 1;
                    *below -= (v < m) as u32;
                }
            }
        };
        for x in -half..=half {
            column(&mut hist, &mut below, m, x, true);
        }
        for x in 0..w {
            if x > 0 {
                column(&mut hist, &mut below, m, x - half - 1, false);
                column(&mut hist, &mut below, m, x + half, true);
            }
            while below > rank {
                m -= 1;
                below -= hist[m];
            }
            while below + hist[m] <= rank {
                below += hist[m];
                m += 1;
            }
            out.set(x as usize, y as usize, m as u8);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(p: &Plane, window: u32) -> Plane {
        let half = (window / 2) as isize;
        let mut out = Plane::new(p.width, p.height);
        for y in 0..p.height as isize {
            for x in 0..p.width as isize {
                let mut v = Vec::new();
                for dy in -half..=half {
                    for dx in -half..=half {
                        v.push(p.get_clamped(x + dx, y + dy));
                    }
                }
                v.sort_unstable();
                out.set(x as usize, y as usize, v[v.len() / 2]);
            }
        }
        out
    }

    fn noise(w: usize, h: usize, seed: u32, levels: u32) -> Plane {
        let mut s = seed | 1;
        Plane::from_vec(
            w,
            h,
            (0..w * h)
                .map(|_| {
                    s ^= s << 13;
                    s ^= s >> 17;
                    s ^= s << 5;
                    (s % levels) as u8
                })
                .collect(),
        )
    }

    #[test]
    fn all_small_sizes_against_brute_force() {
        for w in 1..=8 {
            for h in 1..=8 {
                for window in [1, 3, 5, 7] {
                    let p = noise(w, h, (w * 31 + h * 7 + window as usize) as u32, 256);
                    assert_eq!(
                        median_smooth(&p, window),
                        brute(&p, window),
                        "{w}x{h} s{window}"
                    );
                }
            }
        }
    }

    #[test]
    fn default_window_on_a_larger_plane() {
        for (levels, seed) in [(256, 3), (4, 5), (2, 9)] {
            let p = noise(45, 38, seed, levels);
            assert_eq!(median_smooth(&p, 31), brute(&p, 31), "levels {levels}");
        }
    }

    #[test]
    fn undefined_pixels_are_smoothed_away() {
        // A few zero (undefined) pixels in a flat background disappear.
        let mut p = Plane::from_vec(40, 40, vec![120; 1600]);
        for i in 0..30 {
            p.set(i, i, 0);
        }
        assert!(median_smooth(&p, 31).data.iter().all(|&v| v == 120));
    }
}
