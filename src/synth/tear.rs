//! Tears: polygons in net coordinates whose threads are missing (the thesis's kinds, Section
//! 1.4, Fig. 1.3), with ragged edges, placed where the camera looks in the middle of the clip.

use std::f64::consts::{PI, TAU};

use super::camera::{Camera, View};
use super::rng::Rng;
use super::{SynthParams, TearInfo, TearKind};
use crate::frame::BitMask;

const TEAR_KINDS: [TearKind; 3] = [TearKind::Hole, TearKind::LTear, TearKind::Vertical];

pub(super) struct Tear {
    pub(super) info: TearInfo,
    poly: Vec<[f64; 2]>,
}

impl Tear {
    pub(super) fn new(
        rng: &mut Rng,
        kind: TearKind,
        centre: [f64; 2],
        placed_at_frame: usize,
    ) -> Self {
        let local: Vec<[f64; 2]> = match kind {
            TearKind::Hole => {
                let r0 = rng.range(28.0, 42.0);
                let ph: Vec<f64> = (0..3).map(|_| rng.range(0.0, TAU)).collect();
                (0..48)
                    .map(|i| {
                        let a = TAU * i as f64 / 48.0;
                        let r = r0
                            * (1.0
                                + 0.16 * (2.0 * a + ph[0]).sin()
                                + 0.09 * (3.0 * a + ph[1]).sin()
                                + 0.05 * (5.0 * a + ph[2]).sin());
                        [r * a.cos(), r * a.sin()]
                    })
                    .collect()
            }
            TearKind::LTear => {
                let (l1, l2, w) = (
                    rng.range(80.0, 120.0),
                    rng.range(70.0, 110.0),
                    rng.range(38.0, 48.0),
                );
                let l = [[0.0, 0.0], [l1, 0.0], [l1, w], [w, w], [w, l2], [0.0, l2]];
                let (cx, cy) = (l1 / 3.0, l2 / 3.0);
                let a = rng.range(0.0, TAU);
                let (c, s) = (a.cos(), a.sin());
                l.iter()
                    .map(|&[x, y]| [c * (x - cx) - s * (y - cy), s * (x - cx) + c * (y - cy)])
                    .collect()
            }
            TearKind::Vertical => {
                let (h, w) = (rng.range(110.0, 150.0), rng.range(44.0, 56.0));
                let side = |t: f64| w / 2.0 * (PI * t).sin().powf(0.6);
                let n = 24;
                let right = (0..=n).map(|i| {
                    let t = i as f64 / n as f64;
                    [side(t), h * (t - 0.5)]
                });
                let left = (1..n).rev().map(|i| {
                    let t = i as f64 / n as f64;
                    [-side(t), h * (t - 0.5)]
                });
                right.chain(left).collect()
            }
        };
        let poly = roughen(rng, &local)
            .into_iter()
            .map(|[x, y]| [x + centre[0], y + centre[1]])
            .collect::<Vec<_>>();
        let mut bbox = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for &[x, y] in &poly {
            bbox = [
                bbox[0].min(x),
                bbox[1].min(y),
                bbox[2].max(x),
                bbox[3].max(y),
            ];
        }
        Tear {
            info: TearInfo {
                kind,
                centre,
                bbox,
                placed_at_frame,
                visible: Vec::new(),
                in_full_view: Vec::new(),
            },
            poly,
        }
    }

    /// Sets the pixels of `mask` whose centres lie inside the polygon seen through `view`
    /// (even-odd rule, one scanline per row).
    pub(super) fn rasterise(&self, view: &View, mask: &mut BitMask) {
        let img: Vec<[f64; 2]> = self.poly.iter().map(|&p| view.to_image(p)).collect();
        // Part of it behind an oblique camera: far out of view.
        if img.iter().any(|p| p[0].is_nan()) {
            return;
        }
        let (lo, hi) = img
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[1]), hi.max(p[1]))
            });
        let rows =
            lo.ceil().max(0.0) as usize..(hi.floor() + 1.0).clamp(0.0, mask.height as f64) as usize;
        let mut xs = Vec::new();
        for y in rows {
            let yf = y as f64;
            xs.clear();
            for (i, &[xi, yi]) in img.iter().enumerate() {
                let [xj, yj] = img[(i + img.len() - 1) % img.len()];
                if (yi > yf) != (yj > yf) {
                    xs.push(xi + (yf - yi) * (xj - xi) / (yj - yi));
                }
            }
            xs.sort_by(f64::total_cmp);
            // Pixel x is inside iff an odd number of crossings lie right of it.
            for pair in xs.chunks_exact(2) {
                let from = pair[0].ceil().max(0.0) as usize;
                let to = pair[1].ceil().clamp(0.0, mask.width as f64) as usize;
                for x in from..to {
                    mask.set(x, y, true);
                }
            }
        }
    }

    /// Whether the whole polygon lies inside the `w` × `h` frame seen through `view`.
    pub(super) fn inside(&self, view: &View, w: usize, h: usize) -> bool {
        self.poly.iter().all(|&p| {
            let [x, y] = view.to_image(p);
            x >= 0.0 && y >= 0.0 && x <= w as f64 - 1.0 && y <= h as f64 - 1.0
        })
    }

    /// Even-odd point-in-polygon test in net coordinates, the reference for `rasterise`.
    #[cfg(test)]
    pub(super) fn contains(&self, p: [f64; 2]) -> bool {
        let b = &self.info.bbox;
        if p[0] < b[0] || p[0] > b[2] || p[1] < b[1] || p[1] > b[3] {
            return false;
        }
        let mut inside = false;
        let mut j = self.poly.len() - 1;
        for i in 0..self.poly.len() {
            let ([xi, yi], [xj, yj]) = (self.poly[i], self.poly[j]);
            if (yi > p[1]) != (yj > p[1]) && p[0] < xi + (p[1] - yi) * (xj - xi) / (yj - yi) {
                inside = !inside;
            }
            j = i;
        }
        inside
    }

    /// Whether `bbox` grown by `margin` overlaps the other's.
    fn near(&self, other: &Tear, margin: f64) -> bool {
        let (a, b) = (&self.info.bbox, &other.info.bbox);
        a[0] - margin < b[2] && b[0] - margin < a[2] && a[1] - margin < b[3] && b[1] - margin < a[3]
    }
}

/// The tears of a clip: each where the camera looks at a moment in the middle of the clip,
/// apart from the others (by two mesh pitches); kinds cycle from a seeded start so three tears
/// show all three kinds.
pub(super) fn place_tears(
    rng: &mut Rng,
    params: &SynthParams,
    camera: &Camera,
    pitch: f64,
) -> Vec<Tear> {
    let (w, h, frames) = (params.width, params.height, params.frames);
    let first_kind = (rng.next() % 3) as usize;
    let mut tears: Vec<Tear> = Vec::new();
    for j in 0..params.tears {
        let kind = TEAR_KINDS[(first_kind + j) % 3];
        let mut tear = None;
        for _ in 0..100 {
            let t = (frames as f64 * (0.4 + 0.35 * (j as f64 + rng.unit()) / params.tears as f64))
                .floor();
            let view = camera.view(t, w, h);
            let centre = view.to_net(
                rng.range(0.3, 0.7) * w as f64,
                rng.range(0.3, 0.7) * h as f64,
            );
            let candidate = Tear::new(rng, kind, centre, t as usize);
            let clear = tears.iter().all(|o| !candidate.near(o, 2.0 * pitch));
            tear = Some(candidate);
            if clear {
                break;
            }
        }
        tears.extend(tear);
    }
    tears
}

/// Ragged edges: splits polygon edges into ~6-unit pieces and jitters the new vertices.
fn roughen(rng: &mut Rng, poly: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for (i, &a) in poly.iter().enumerate() {
        let b = poly[(i + 1) % poly.len()];
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy);
        let pieces = (len / 6.0).ceil().max(1.0) as usize;
        for k in 0..pieces {
            let t = k as f64 / pieces as f64;
            let j = if k == 0 { 0.0 } else { rng.range(-1.5, 1.5) };
            out.push([a[0] + dx * t - dy / len * j, a[1] + dy * t + dx / len * j]);
        }
    }
    out
}
