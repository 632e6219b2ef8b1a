//! Coverage of the pass (issue 13): the assessable area of every accepted frame accumulated
//! in net coordinates with the measured net motion, so that an analyst sees how much of the
//! net a pass actually assessed ("clean" versus "never looked").
//!
//! Net coordinates are the pixels of a segment's first frame (the reference scale), moved
//! with the net: image (x, y) of a frame shows net point (x − ox, y − oy), (ox, oy) the motion
//! accumulated since the segment began, as [`crate::sites`] keeps it. The net is cut into
//! cells of [`CELL`]×[`CELL`] px; a cell is assessed when, in some frame, the pixel at its
//! centre was in view and assessable. Where the motion is lost (the first frame, a covered
//! view, motion off) net coordinates do not carry on: a new segment starts, numbered like the
//! sites' epochs, and the summary says so. Segments may show the same net twice; their areas
//! are added as they are.

use std::collections::HashSet;

use serde::Serialize;

use crate::contract::NetMotion;
use crate::frame::{BitMask, RgbFrame};
use crate::sites::Site;

/// Side of a coverage cell, px at the reference scale.
pub const CELL: usize = 8;
/// Pixels of `coverage.png` per cell side.
pub const MAP_SCALE: usize = 2;

/// One stretch of the pass with continuous net motion.
#[derive(Clone, Debug, Default)]
pub struct Segment {
    pub first_frame: u64,
    pub last_frame: u64,
    pub frames: u64,
    cells: HashSet<(i64, i64)>,
}

/// The coverage state of a pass.
#[derive(Clone, Debug, Default)]
pub struct Coverage {
    segments: Vec<Segment>,
    offset: [i64; 2],
    /// Σ assessable pixels and Σ pixels over the accepted frames.
    assessable_px: u64,
    pixels: u64,
}

/// One segment as `summary.json` lists it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SegmentSummary {
    pub first_frame: u64,
    pub last_frame: u64,
    pub frames: u64,
    /// Assessed net area, px at the segment's reference scale.
    pub assessed_px: u64,
    /// Its assessed cells' box in net coordinates, `[x0, y0, x1, y1]` inclusive px.
    pub net_box: Option<[i64; 4]>,
}

/// `summary.json`'s `coverage`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CoverageSummary {
    pub cell_px: usize,
    /// Assessed net area over all segments, px at their reference scales.
    pub assessed_px: u64,
    /// The same in mesh openings (pitch² px each), when the mesh pitch is known.
    pub assessed_openings: Option<f64>,
    /// Mean assessable share of the accepted frames, %.
    pub assessable_percent: f64,
    pub segments: Vec<SegmentSummary>,
    /// Times a new segment started after the first (the net motion was lost).
    pub motion_lost: u64,
    pub note: &'static str,
}

impl Segment {
    fn net_box(&self) -> Option<[i64; 4]> {
        let c = CELL as i64;
        let mut it = self.cells.iter();
        let &(x, y) = it.next()?;
        let b = it.fold([x, y, x, y], |b, &(x, y)| {
            [b[0].min(x), b[1].min(y), b[2].max(x), b[3].max(y)]
        });
        Some([b[0] * c, b[1] * c, b[2] * c + c - 1, b[3] * c + c - 1])
    }

    fn assessed_px(&self) -> u64 {
        (self.cells.len() * CELL * CELL) as u64
    }
}

impl Coverage {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds accepted frame `index`, its net motion since the previous accepted frame and its
    /// assessable area.
    pub fn push(&mut self, index: u64, motion: &NetMotion, assessable: &BitMask) {
        if motion.lost || self.segments.is_empty() {
            self.segments.push(Segment {
                first_frame: index,
                ..Segment::default()
            });
            self.offset = [0, 0];
        } else {
            self.offset[0] += motion.dx as i64;
            self.offset[1] += motion.dy as i64;
        }
        let seg = self.segments.last_mut().expect("a segment");
        seg.last_frame = index;
        seg.frames += 1;
        let (w, h) = (assessable.width as i64, assessable.height as i64);
        let [ox, oy] = self.offset;
        let (c, half) = (CELL as i64, CELL as i64 / 2);
        // Cells whose centre (net) lies in the frame (image): 0 ≤ c·cx + half + ox < w.
        let first = |o: i64| (-o - half).div_euclid(c) - 1;
        for cy in first(oy)..=(h - oy).div_euclid(c) + 1 {
            let y = cy * c + half + oy;
            if y < 0 || y >= h {
                continue;
            }
            for cx in first(ox)..=(w - ox).div_euclid(c) + 1 {
                let x = cx * c + half + ox;
                if x >= 0 && x < w && assessable.get(x as usize, y as usize) {
                    seg.cells.insert((cx, cy));
                }
            }
        }
        self.assessable_px += assessable.count();
        self.pixels += (w * h) as u64;
    }

    /// The summary; `pitch`: the mesh pitch in px at the reference scale, when known.
    pub fn summary(&self, pitch: Option<f64>) -> CoverageSummary {
        let segments: Vec<SegmentSummary> = self
            .segments
            .iter()
            .map(|s| SegmentSummary {
                first_frame: s.first_frame,
                last_frame: s.last_frame,
                frames: s.frames,
                assessed_px: s.assessed_px(),
                net_box: s.net_box(),
            })
            .collect();
        let assessed_px = segments.iter().map(|s| s.assessed_px).sum();
        CoverageSummary {
            cell_px: CELL,
            assessed_px,
            assessed_openings: pitch
                .filter(|&p| p > 0.0)
                .map(|p| assessed_px as f64 / (p * p)),
            assessable_percent: if self.pixels == 0 {
                0.0
            } else {
                100.0 * self.assessable_px as f64 / self.pixels as f64
            },
            motion_lost: self.segments.len().saturating_sub(1) as u64,
            segments,
            note: "net coordinates follow the measured net motion; where it is lost a new \
                   segment starts (segments may show the same net twice)",
        }
    }

    /// The coverage map: each segment's assessed cells (green) and the rest of its box (dark),
    /// [`MAP_SCALE`]² pixels per cell, side by side in rows at most 1024 px wide, with the sites of the
    /// segment outlined in red.
    pub fn map(&self, sites: &[Site]) -> RgbFrame {
        const GAP: usize = 4;
        const ROW: usize = 1024;
        const ASSESSED: [u8; 3] = [70, 170, 80];
        const NOT: [u8; 3] = [25, 25, 30];
        const BACK: [u8; 3] = [255, 255, 255];
        const SITE: [u8; 3] = [230, 20, 20];
        let c = CELL as i64;
        // Place each segment: (segment, cell box, x, y).
        let mut placed = Vec::new();
        let (mut x, mut y, mut row_h, mut width) = (GAP, GAP, 0usize, GAP);
        for (i, s) in self.segments.iter().enumerate() {
            let Some(b) = s.net_box() else { continue };
            let cb = [b[0] / c, b[1] / c, b[2] / c, b[3] / c];
            let sw = (cb[2] - cb[0] + 1) as usize * MAP_SCALE;
            let sh = (cb[3] - cb[1] + 1) as usize * MAP_SCALE;
            if x > GAP && x + sw + GAP > ROW {
                (x, y) = (GAP, y + row_h + GAP);
                row_h = 0;
            }
            placed.push((i, cb, x, y));
            x += sw + GAP;
            width = width.max(x);
            row_h = row_h.max(sh);
        }
        let height = y + row_h + GAP;
        let mut out = RgbFrame::new(width, height, BACK.repeat(width * height));
        let mut put = |x: usize, y: usize, col: [u8; 3]| {
            if x < width && y < height {
                let i = 3 * (y * width + x);
                out.data[i..i + 3].copy_from_slice(&col);
            }
        };
        for &(i, cb, px, py) in &placed {
            let s = &self.segments[i];
            for cy in cb[1]..=cb[3] {
                for cx in cb[0]..=cb[2] {
                    let col = if s.cells.contains(&(cx, cy)) {
                        ASSESSED
                    } else {
                        NOT
                    };
                    let (x, y) = ((cx - cb[0]) as usize, (cy - cb[1]) as usize);
                    for (dx, dy) in
                        (0..MAP_SCALE * MAP_SCALE).map(|i| (i % MAP_SCALE, i / MAP_SCALE))
                    {
                        put(px + MAP_SCALE * x + dx, py + MAP_SCALE * y + dy, col);
                    }
                }
            }
            // Sites of this segment (epoch i + 1: the first frame starts epoch 1).
            for site in sites.iter().filter(|s| s.epoch() == i as u32 + 1) {
                let nb = site.net_box();
                let to = |v: i64, lo: i64| MAP_SCALE * (v.div_euclid(c) - lo).max(0) as usize;
                let (x0, y0) = (px + to(nb[0], cb[0]), py + to(nb[1], cb[1]));
                let last = MAP_SCALE - 1;
                let (x1, y1) = (px + to(nb[2], cb[0]) + last, py + to(nb[3], cb[1]) + last);
                for x in x0.saturating_sub(1)..=x1 + 1 {
                    put(x, y0.saturating_sub(1), SITE);
                    put(x, y1 + 1, SITE);
                }
                for y in y0.saturating_sub(1)..=y1 + 1 {
                    put(x0.saturating_sub(1), y, SITE);
                    put(x1 + 1, y, SITE);
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn moved(dx: i32, dy: i32) -> NetMotion {
        NetMotion {
            dx,
            dy,
            confidence: 1000,
            lost: false,
            ..Default::default()
        }
    }

    #[test]
    fn a_pan_adds_the_new_net_and_lost_motion_starts_a_segment() {
        let (w, h) = (64, 32);
        let all = BitMask::from_fn(w, h, |_, _| true);
        let mut cov = Coverage::new();
        cov.push(0, &NetMotion::LOST, &all);
        assert_eq!(cov.summary(None).assessed_px, (w * h) as u64);
        // The net moves 16 px left: 16 px of new net come into view on the right.
        cov.push(1, &moved(-16, 0), &all);
        assert_eq!(cov.summary(None).assessed_px, ((w + 16) * h) as u64);
        // Held still: nothing new.
        cov.push(2, &moved(0, 0), &all);
        let s = cov.summary(Some(8.0));
        assert_eq!(s.assessed_px, ((w + 16) * h) as u64);
        assert_eq!(s.assessed_openings, Some(((w + 16) * h) as f64 / 64.0));
        assert_eq!(
            s.segments[0].net_box,
            Some([0, 0, w as i64 + 15, h as i64 - 1])
        );
        // Lost: a second segment, counted on its own.
        let half = BitMask::from_fn(w, h, |x, _| x < 32);
        cov.push(3, &NetMotion::LOST, &half);
        let s = cov.summary(None);
        assert_eq!((s.segments.len(), s.motion_lost), (2, 1));
        assert_eq!(s.segments[1].assessed_px, (32 * h) as u64);
        assert_eq!(s.assessed_px, ((w + 16) * h + 32 * h) as u64);
        assert_eq!(s.assessable_percent, 100.0 * (3.5 / 4.0));
        let map = cov.map(&[]);
        assert!(map.width >= MAP_SCALE * ((w + 16) / CELL + 32 / CELL));
        // The first segment's top-left cell is assessed (green), drawn at the first gap.
        let green = map.pixel(4, 4);
        assert!(green[1] > green[0] && green[1] > green[2], "{green:?}");
    }

    #[test]
    fn nothing_assessable_is_no_area() {
        let mut cov = Coverage::new();
        let none = BitMask::new(40, 30);
        for i in 0..3 {
            cov.push(i, &moved(3, 1), &none);
        }
        let s = cov.summary(Some(20.0));
        assert_eq!((s.assessed_px, s.assessable_percent), (0, 0.0));
        assert_eq!(s.segments[0].net_box, None);
        let map = cov.map(&[]);
        assert!(map.width > 0 && map.height > 0);
    }
}
