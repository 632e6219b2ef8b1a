//! Real-texture mode: the net is a real photograph (e.g. `shared/data/real-net/`) instead of
//! the rendered mesh. The camera pans and zooms over it as over the synthetic net, one texel
//! per net unit, sampled bilinearly; the image is mirrored at its edges so a pan can run
//! forever without a seam in the pattern. Tears show the water behind the net, estimated from
//! the image: per 8-texel grid node, the mean colour of the 3–15th percentile of a 49 × 49
//! window ordered by redness (red minus the mean of green and blue), interpolated bilinearly.
//! Water absorbs red first, so the open water between the threads is the least red part of an
//! underwater image, while threads and algae lit by the ROV's lamp reflect it (in both real
//! frames the openings are teal and the threads olive to yellow).

use std::path::Path;

use crate::error::{Error, Result};

/// Grid step and window half-size of the water estimate, texels.
const WATER_STEP: usize = 8;
const WATER_HALF: usize = 24;

/// Colour distance from the local water estimate from which a texel counts as thread (for
/// [`super::SynthClip::foreground`], an estimate: the photograph has no ground truth).
const THREAD_CONTRAST: f64 = 40.0;

pub(super) struct Texture {
    width: usize,
    height: usize,
    rgb: Vec<[f32; 3]>,
    /// The water estimate on the grid, `grid_w` × `grid_h` nodes.
    water: Vec<[f64; 3]>,
    grid_w: usize,
    grid_h: usize,
}

/// How red a colour is against its green and blue.
fn redness(c: [f64; 3]) -> f64 {
    c[0] - 0.5 * (c[1] + c[2])
}

/// Index `i` into `0..n` of the image mirrored at its edges (period 2n).
fn mirror(i: i64, n: usize) -> usize {
    let n = n as i64;
    let k = i.rem_euclid(2 * n);
    (if k >= n { 2 * n - 1 - k } else { k }) as usize
}

impl Texture {
    /// Reads an image file (any format the `image` crate reads).
    pub(super) fn load(path: &Path) -> Result<Self> {
        let img = image::open(path)
            .map_err(|e| Error::Input(format!("texture {}: {e}", path.display())))?
            .into_rgb8();
        let (w, h) = (img.width() as usize, img.height() as usize);
        if w < 2 || h < 2 {
            return Err(Error::Input(format!(
                "texture {}: {w}x{h} is too small to pan over",
                path.display()
            )));
        }
        Ok(Self::from_rgb(w, h, img.as_raw()))
    }

    /// A texture from packed RGB8 rows.
    pub(super) fn from_rgb(width: usize, height: usize, data: &[u8]) -> Self {
        let rgb: Vec<[f32; 3]> = data
            .chunks_exact(3)
            .map(|c| [c[0] as f32, c[1] as f32, c[2] as f32])
            .collect();
        let (grid_w, grid_h) = (
            width.div_ceil(WATER_STEP) + 1,
            height.div_ceil(WATER_STEP) + 1,
        );
        let mut water = Vec::with_capacity(grid_w * grid_h);
        let mut window: Vec<(f64, [f64; 3])> = Vec::new();
        for gy in 0..grid_h {
            for gx in 0..grid_w {
                let (cx, cy) = (gx * WATER_STEP, gy * WATER_STEP);
                window.clear();
                for y in cy.saturating_sub(WATER_HALF)..(cy + WATER_HALF + 1).min(height) {
                    for x in cx.saturating_sub(WATER_HALF)..(cx + WATER_HALF + 1).min(width) {
                        let c = rgb[y * width + x].map(f64::from);
                        window.push((redness(c), c));
                    }
                }
                window.sort_by(|a, b| a.0.total_cmp(&b.0));
                let band = &window[window.len() * 3 / 100
                    ..(window.len() * 15 / 100).max(window.len() * 3 / 100 + 1)];
                let mut sum = [0.0; 3];
                for (_, c) in band {
                    for ch in 0..3 {
                        sum[ch] += c[ch];
                    }
                }
                water.push(sum.map(|s| s / band.len() as f64));
            }
        }
        Self {
            width,
            height,
            rgb,
            water,
            grid_w,
            grid_h,
        }
    }

    pub(super) fn size(&self) -> [usize; 2] {
        [self.width, self.height]
    }

    /// The image's colour at net point `p` (texel (i, j) covers [i, i + 1) × [j, j + 1)),
    /// bilinear, mirrored at the edges.
    #[inline]
    pub(super) fn sample(&self, p: [f64; 2]) -> [f64; 3] {
        let (tx, ty) = (p[0] - 0.5, p[1] - 0.5);
        let (fx, fy) = (tx.floor(), ty.floor());
        let (ax, ay) = (tx - fx, ty - fy);
        let (ix, iy) = (fx as i64, fy as i64);
        let (x0, x1) = (mirror(ix, self.width), mirror(ix + 1, self.width));
        let (y0, y1) = (mirror(iy, self.height), mirror(iy + 1, self.height));
        let at = |x: usize, y: usize| self.rgb[y * self.width + x];
        let (a, b, c, d) = (at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1));
        let mut out = [0.0; 3];
        for ch in 0..3 {
            let top = a[ch] as f64 + (b[ch] as f64 - a[ch] as f64) * ax;
            let bottom = c[ch] as f64 + (d[ch] as f64 - c[ch] as f64) * ax;
            out[ch] = top + (bottom - top) * ay;
        }
        out
    }

    /// The estimated water colour behind the net at net point `p`.
    #[inline]
    pub(super) fn water(&self, p: [f64; 2]) -> [f64; 3] {
        // Mirror continuously (period 2 × size), then interpolate between grid nodes.
        let reflect = |u: f64, n: usize| {
            let n = n as f64;
            let m = u.rem_euclid(2.0 * n);
            if m > n {
                2.0 * n - m
            } else {
                m
            }
        };
        let gx = (reflect(p[0], self.width) / WATER_STEP as f64).min((self.grid_w - 1) as f64);
        let gy = (reflect(p[1], self.height) / WATER_STEP as f64).min((self.grid_h - 1) as f64);
        let (x0, y0) = (gx.floor() as usize, gy.floor() as usize);
        let (x1, y1) = ((x0 + 1).min(self.grid_w - 1), (y0 + 1).min(self.grid_h - 1));
        let (ax, ay) = (gx - x0 as f64, gy - y0 as f64);
        let at = |x: usize, y: usize| self.water[y * self.grid_w + x];
        let (a, b, c, d) = (at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1));
        let mut out = [0.0; 3];
        for ch in 0..3 {
            let top = a[ch] + (b[ch] - a[ch]) * ax;
            let bottom = c[ch] + (d[ch] - c[ch]) * ax;
            out[ch] = top + (bottom - top) * ay;
        }
        out
    }

    /// Whether colour `c` looks like thread rather than the local `water`.
    #[inline]
    pub(super) fn is_thread(&self, c: [f64; 3], water: [f64; 3]) -> bool {
        let d = [c[0] - water[0], c[1] - water[1], c[2] - water[2]];
        (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() > THREAD_CONTRAST
    }

    /// Mean of the water estimate over the image.
    pub(super) fn mean_water(&self) -> [f64; 3] {
        let mut sum = [0.0; 3];
        for c in &self.water {
            for ch in 0..3 {
                sum[ch] += c[ch];
            }
        }
        sum.map(|s| s / self.water.len() as f64)
    }

    /// Mean colour of the image.
    pub(super) fn mean(&self) -> [f64; 3] {
        let mut sum = [0.0; 3];
        for c in &self.rgb {
            for ch in 0..3 {
                sum[ch] += c[ch] as f64;
            }
        }
        sum.map(|s| s / self.rgb.len() as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampling_is_bilinear_and_mirrored_without_seams() {
        // A 3 × 2 texture: texel centres are exact, between them linear, across an edge the
        // image continues mirrored.
        let data = [
            10, 0, 0, 20, 0, 0, 40, 0, 0, 10, 100, 0, 20, 100, 0, 40, 100, 0,
        ];
        let t = Texture::from_rgb(3, 2, &data);
        assert_eq!(t.sample([0.5, 0.5])[0], 10.0);
        assert_eq!(t.sample([2.5, 1.5]), [40.0, 100.0, 0.0]);
        assert_eq!(t.sample([1.0, 0.5])[0], 15.0);
        assert_eq!(t.sample([0.5, 1.0])[1], 50.0);
        // Mirrored: texel 3 is texel 2, texel −1 is texel 0, the period is 6.
        assert_eq!(t.sample([3.5, 0.5])[0], 40.0);
        assert_eq!(t.sample([-0.5, 0.5])[0], 10.0);
        assert_eq!(t.sample([6.5, 0.5]), t.sample([0.5, 0.5]));
        assert_eq!(t.sample([-600.25, 7.75]), t.sample([-0.25, 7.75]));
        for x in [-3.0, 0.0, 3.0, 6.0] {
            let (a, b) = (t.sample([x - 1e-6, 0.7]), t.sample([x + 1e-6, 0.7]));
            assert!((a[0] - b[0]).abs() < 1e-3, "seam at {x}");
        }
    }

    #[test]
    fn water_is_the_least_red_part_between_the_threads() {
        // Olive threads every 10 texels over teal water with a left-right gradient.
        let (w, h) = (80, 60);
        let mut data = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let thread = x % 10 < 3 || y % 10 < 3;
                let water = 40 + x as u8 / 2;
                data.extend(if thread {
                    [200, 200, 120]
                } else {
                    [10, water, water]
                });
            }
        }
        let t = Texture::from_rgb(w, h, &data);
        for x in [12.0, 40.0, 70.0] {
            let c = t.water([x, 30.0]);
            let want = 40.0 + x / 2.0;
            assert!((c[1] - want).abs() < 12.0, "at {x}: {c:?}, want ≈ {want}");
            assert!(c[0] < 20.0);
        }
        assert!(t.is_thread([200.0, 200.0, 120.0], t.water([5.0, 5.0])));
        assert!(!t.is_thread(t.water([5.0, 5.0]), t.water([5.0, 5.0])));
    }
}
