//! Confirmed damage and sites (issue 9; thesis 6.4): per-region bookkeeping on the evidence map
//! ([`crate::cpu::evidence`]), shared by both engines like [`crate::regions`].
//!
//! The thesis's damage mask flags fish, smooth objects and flicker in most frames, and it
//! flickers on real tears too. The thesis proposes the cure (6.4): keep a point only if it
//! appeared "at the same relative position over several previous frames"; fish move fast
//! relative to the net. A per-pixel rule strict enough to drop fish drops most tear frames, so
//! the rule here is about *regions in net coordinates*:
//!
//! 1. **Footprints.** The evidence map E_k holds each pixel's damage over the last `window`
//!    accepted frames at the net position seen there now. A footprint is an 8-connected
//!    component of {E_k ≠ 0}: where damage was seen lately, in net coordinates. A tear that
//!    flickers keeps one footprint; a fish leaves a streak.
//! 2. **Stationary.** In a footprint F, the newest frame with damage j₀ frames ago, F is
//!    stationary when for some older frame j with damage in F, `min_frames` frames with
//!    damage from j to j₀ counted, the centre of its damage in frame j lies within
//!    `max_drift_tenths`/10 px per frame (j − j₀ frames) of the centre in frame j₀, both in
//!    net coordinates (E is carried with the net) and both taken over the part of F in view in
//!    all those frames (so a tear coming into view does not seem to move), each of at least
//!    `min_pixels` pixels, damage within `edge_margin` px of the frame's edge left out. The
//!    thesis's morphology makes holes against the edge, fixed in the image: a footprint that
//!    reaches the edge is judged only over spans in which the net crossed the image faster
//!    than 1.5× the drift allowed, and with half that drift, so that such a hole fails (cut by
//!    the view, it drifts across the net at half the pan's speed) while a tear coming into
//!    view, often joined to the edge by such a hole for a few frames, is judged on its part
//!    clear of the edge; while the camera hovers it is not judged (a confirmed tear stays
//!    confirmed as it leaves the view). Likewise, before the thesis's model is up (no plane's
//!    FG^T in use) its mask has holes fixed in the image: a span is judged then only if the
//!    net crossed the image faster than the drift allowed. A fish drifts across the net at its
//!    speed relative to the net whatever its length and however long the thesis flags it; a
//!    tear stays put up to the jitter of its outline. A per-pixel "k of the last n frames"
//!    cannot tell them apart: a fish ℓ px long moving v px a frame covers a net point for ℓ/v
//!    frames, as many as a tear that shows in only some frames.
//! 3. **Tracks.** Footprints are followed from frame to frame by the overlap of their boxes in
//!    net coordinates (image position minus the accumulated motion). A track is confirmed the
//!    first time its footprint is stationary and stays confirmed while it has a footprint
//!    (damage at least once in the last `window` frames): that is what carries a tear through
//!    the frames the thesis mask misses it and through a fish passing over it. It is released
//!    when, over at least half the window, its centre plainly moves across the net (more than
//!    `release_drift_tenths`/10 px a frame), between two frames that show about as much of
//!    it: a slow fish that held still long enough once (a frame that shows only part of a
//!    tear moves its centre without the tear moving).
//!    Like confirming, releasing is not judged while the footprint touches the assessable
//!    area's border, where the gate cuts its evidence: a tear growing past the border as
//!    the camera closes in seems to drift there; nor at the frame's edge when the track was
//!    confirmed clear of it (a tear growing or moving across the edge; the thesis joins it
//!    to its holes against the edge), while one confirmed at the edge is judged there still.
//!    A track passes its site on to one footprint, the one its box overlaps most: scraps of
//!    evidence beside a tear are footprints of their own, not confirmed with it.
//! 4. **Sites.** A confirmed track starts a site, or joins the site of the same epoch whose
//!    net box (grown by `site_margin` px) it meets: a tear that leaves the view and comes back,
//!    or that shows as two pieces, stays one site. Lost motion starts a new epoch (net
//!    coordinates do not carry across it), and tracks restart with the evidence.
//!
//! Confirmed damage of frame k is the union of the confirmed tracks' footprints.

use serde::Serialize;

use crate::config::ConfirmConfig;
use crate::frame::{BitMask, Plane};
use crate::pipeline::NetMotion;
use crate::regions::{area_border, labelled_regions, Region, UNLABELLED};

/// One confirmed site, as `sites.json` lists it. Frames are input indices.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Site {
    pub id: u32,
    /// First frame its track was seen (before confirmation).
    pub first_frame: u64,
    pub last_frame: u64,
    /// Frames in which it had confirmed damage.
    pub frames_seen: u64,
    pub confirmed_frame: u64,
    /// The frame with its largest confirmed area.
    pub best_frame: u64,
    /// `[x0, y0, x1, y1]` in `best_frame`, inclusive.
    pub bbox: [usize; 4],
    /// Confirmed pixels in `best_frame`.
    pub area: u64,
    /// Centre of its box in `best_frame`, in net coordinates (pixels of the first frame of the
    /// epoch, following the measured motion).
    pub net_position: [i64; 2],
    /// With `assess.enabled`: its confirmed damage touched the border of the assessable area
    /// in some frame (issue 13).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub edge: Option<bool>,
    #[serde(skip)]
    epoch: u32,
    #[serde(skip)]
    net_box: [i64; 4],
}

impl Site {
    /// The epoch (net coordinates) it belongs to: 1 for the first frame's, one more after
    /// each lost motion ([`crate::coverage`] numbers its segments so).
    pub fn epoch(&self) -> u32 {
        self.epoch
    }

    /// Its box in net coordinates of its epoch, `[x0, y0, x1, y1]` inclusive.
    pub fn net_box(&self) -> [i64; 4] {
        self.net_box
    }
}

/// How one thesis damage region of a frame came out.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RegionStatus {
    /// Inside confirmed damage.
    pub confirmed: bool,
    /// The site it belongs to, if confirmed.
    pub site: Option<u32>,
}

/// Confirmation of one accepted frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Confirmation {
    /// Confirmed damage: the confirmed footprints.
    pub confirmed: BitMask,
    /// One per thesis damage region, in the regions' order.
    pub regions: Vec<RegionStatus>,
    /// Connected regions of `confirmed`, each with its site.
    pub confirmed_regions: Vec<(Region, u32)>,
}

#[derive(Clone, Debug)]
struct Track {
    net_box: [i64; 4],
    first_frame: u64,
    site: Option<u32>,
    /// Its site was given while its footprint was clear of the frame's edge (a tear seen
    /// whole), not at it.
    clear: bool,
}

/// The rule's state between accepted frames.
#[derive(Clone, Debug)]
pub struct SiteTracker {
    config: ConfirmConfig,
    epoch: u32,
    /// Accumulated motion of this epoch: net coordinates = image coordinates − offset.
    offset: [i64; 2],
    tracks: Vec<Track>,
    sites: Vec<Site>,
    /// The motion of the epoch's last `window` − 1 frames, newest first.
    recent: Vec<[i64; 2]>,
    /// Bit j: the thesis's model was up (FG^T in use) j frames ago.
    settled: u8,
    /// The next frame's assessable area ([`SiteTracker::set_assessable`]).
    assessable: Option<BitMask>,
}

fn intersects(a: &[i64; 4], b: &[i64; 4]) -> bool {
    a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3]
}

fn overlap(a: &[i64; 4], b: &[i64; 4]) -> i64 {
    let w = a[2].min(b[2]) - a[0].max(b[0]) + 1;
    let h = a[3].min(b[3]) - a[1].max(b[1]) + 1;
    w.max(0) * h.max(0)
}

/// Per-footprint sums of the rule.
#[derive(Clone, Copy, Default)]
struct Sums {
    /// OR of E over the footprint.
    frames: u8,
    /// Per older frame j (E's bit j), over the footprint's pixels in view in all of the last
    /// j frames: pixels, Σx, Σy of the newest frame's damage, then of frame j's.
    pairs: [[i64; 6]; 8],
    /// The footprint touches the frame's edge.
    at_edge: bool,
    /// It touches the border of the assessable area: not judged.
    at_border: bool,
}

impl SiteTracker {
    pub fn new(config: &ConfirmConfig) -> Self {
        Self {
            config: *config,
            epoch: 0,
            offset: [0, 0],
            tracks: Vec::new(),
            sites: Vec::new(),
            recent: Vec::new(),
            settled: 0,
            assessable: None,
        }
    }

    /// The assessable area of the next frame ([`SiteTracker::step`]); `None`: no such stage.
    pub fn set_assessable(&mut self, area: Option<BitMask>) {
        self.assessable = area;
    }

    /// The confirmed sites so far, by id.
    pub fn sites(&self) -> &[Site] {
        &self.sites
    }

    /// Confirms frame `index` from its evidence map E_k (already carried with `motion`), its
    /// damage regions and their label image ([`labelled_regions`] of damage_k). `settled`:
    /// the thesis's model is up in this frame (FG^T in use in some plane, not dropped).
    /// Where the assessable stage runs, the next [`SiteTracker::step`] judges with the
    /// frame's assessable area: a footprint touching its border is not judged.
    pub fn step(
        &mut self,
        index: u64,
        motion: NetMotion,
        settled: bool,
        evidence: &Plane,
        regions: &[Region],
        region_labels: &[u32],
    ) -> Confirmation {
        let c = self.config;
        let gate = self.assessable.take();
        let assessable = gate.as_ref();
        let (w, h) = (evidence.width, evidence.height);
        self.settled = self.settled << 1 | settled as u8;
        if motion.lost {
            self.epoch += 1;
            self.offset = [0, 0];
            self.tracks.clear();
            self.recent.clear();
        } else {
            self.offset[0] += motion.dx as i64;
            self.offset[1] += motion.dy as i64;
            self.recent.insert(0, [motion.dx as i64, motion.dy as i64]);
            self.recent.truncate(c.window as usize - 1);
        }
        // views[j]: the pixels of this frame that were in view, `edge_margin` px clear of the
        // edge, in each of the last j frames; shifts[j]: the net's motion from frame j to now.
        let e = c.edge_margin as i64;
        let mut views = vec![[e, e, w as i64 - 1 - e, h as i64 - 1 - e]];
        let mut shifts = vec![[0i64; 2]];
        let mut shift = [0i64; 2];
        for m in &self.recent {
            shift = [shift[0] + m[0], shift[1] + m[1]];
            shifts.push(shift);
            let v = *views.last().expect("one view");
            views.push([
                v[0].max(shift[0]),
                v[1].max(shift[1]),
                v[2].min(w as i64 - 1 + shift[0]),
                v[3].min(h as i64 - 1 + shift[1]),
            ]);
        }
        let held = BitMask::from_fn(w, h, |x, y| evidence.get(x, y) != 0);
        let (labels, footprints) = labelled_regions(&held);
        let mut sums = vec![Sums::default(); footprints.len()];
        for (i, &l) in labels.iter().enumerate() {
            if l != UNLABELLED {
                sums[l as usize].frames |= evidence.data[i];
            }
        }
        for (f, s) in footprints.iter().zip(sums.iter_mut()) {
            let b = f.bbox;
            s.at_edge = b[0] == 0 || b[1] == 0 || b[2] + 1 == w || b[3] + 1 == h;
        }
        if let Some(area) = assessable {
            let border = area_border(&labels, footprints.len(), area);
            for (s, (edge, _)) in sums.iter_mut().zip(border) {
                s.at_border = edge;
            }
        }
        for (i, &l) in labels.iter().enumerate() {
            if l == UNLABELLED {
                continue;
            }
            let s = &mut sums[l as usize];
            let e = evidence.data[i];
            let j0 = s.frames.trailing_zeros();
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            for (j, v) in views.iter().enumerate().skip(j0 as usize + 1) {
                // Outside the view common to frame j and this one: not compared.
                if x < v[0] || x > v[2] || y < v[1] || y > v[3] {
                    break;
                }
                let acc = &mut s.pairs[j];
                if e >> j0 & 1 == 1 {
                    acc[0] += 1;
                    acc[1] += x;
                    acc[2] += y;
                }
                if e >> j & 1 == 1 {
                    acc[3] += 1;
                    acc[4] += x;
                    acc[5] += y;
                }
            }
        }
        let [ox, oy] = self.offset;
        let net_boxes: Vec<[i64; 4]> = footprints
            .iter()
            .map(|f| {
                let b = f.bbox;
                [
                    b[0] as i64 - ox,
                    b[1] as i64 - oy,
                    b[2] as i64 - ox,
                    b[3] as i64 - oy,
                ]
            })
            .collect();
        // overlaps[t][i]: of previous track t's net box with footprint i's.
        let overlaps: Vec<Vec<i64>> = self
            .tracks
            .iter()
            .map(|t| net_boxes.iter().map(|nb| overlap(nb, &t.net_box)).collect())
            .collect();
        // The footprint each previous track continues as: the one its box overlaps most (the
        // first of equals). Only that one takes its site: scraps of evidence beside a tear
        // (old damage a thread apart from this frame's) are footprints of their own, and
        // would otherwise be confirmed with it wherever their boxes meet its box.
        let heirs: Vec<Option<usize>> = overlaps
            .iter()
            .map(|row| {
                let mut heir = None;
                let mut best = 0;
                for (i, &o) in row.iter().enumerate() {
                    if o > best {
                        best = o;
                        heir = Some(i);
                    }
                }
                heir
            })
            .collect();
        let mut next = Vec::with_capacity(footprints.len());
        for (i, (net_box, s)) in net_boxes.iter().zip(&sums).enumerate() {
            let net_box = *net_box;
            // The previous tracks this footprint continues: the best overlap gives its start;
            // its site is that of a confirmed track it is the heir of (the lowest id when two
            // sites merge).
            let mut first_frame = index;
            let mut best = 0;
            let mut site: Option<u32> = None;
            let mut clear = false;
            for ((t, heir), row) in self.tracks.iter().zip(&heirs).zip(&overlaps) {
                let o = row[i];
                if o > 0 {
                    if o > best {
                        best = o;
                        first_frame = t.first_frame;
                    }
                    if *heir == Some(i) {
                        site = match (site, t.site) {
                            (Some(a), Some(b)) => Some(a.min(b)),
                            (a, b) => a.or(b),
                        };
                        clear |= t.site.is_some() && t.clear;
                    }
                }
            }
            let stationary = self.stationary(s, &shifts);
            // A confirmed track that plainly moves across the net (a fish that once held
            // still) is confirmed no longer. Not judged at the assessable area's border, as
            // for confirming: there the gate cuts the evidence frame by frame, so a tear
            // growing past the border (a camera closing in) would seem to drift. Nor at the
            // frame's edge for a track confirmed clear of it: the thesis joins a tear that
            // reaches the edge to its holes against the edge, and cut by the view it seems to
            // drift too; one confirmed at the edge (a hole fixed in the image, confirmed on
            // a pan) is judged there still.
            let held = s.at_border || (s.at_edge && clear);
            if site.is_some() && !held && self.drifting(s) {
                site = None;
                clear = false;
            }
            if site.is_none() && stationary {
                site = Some(self.site_for(&net_box, index, first_frame));
                clear = !s.at_edge;
            }
            next.push(Track {
                net_box,
                first_frame,
                site,
                clear,
            });
        }
        let site_of: Vec<Option<u32>> = next.iter().map(|t| t.site).collect();
        self.tracks = next;

        let confirmed = BitMask::from_fn(w, h, |x, y| {
            let l = labels[y * w + x];
            l != UNLABELLED && site_of[l as usize].is_some()
        });
        // A region's site: that of its first pixel (raster order) in a confirmed footprint.
        // Without a gate on the evidence every damage pixel lies in the one footprint that
        // holds its whole region; a gate (the appearance check) can leave a region outside
        // every footprint, or split it.
        let mut region_status = vec![RegionStatus::default(); regions.len()];
        for (&r, &l) in region_labels.iter().zip(&labels) {
            if r == UNLABELLED || l == UNLABELLED || region_status[r as usize].confirmed {
                continue;
            }
            if let Some(site) = site_of[l as usize] {
                region_status[r as usize] = RegionStatus {
                    confirmed: true,
                    site: Some(site),
                };
            }
        }
        let (clabels, cregions) = labelled_regions(&confirmed);
        let confirmed_regions: Vec<(Region, u32)> = cregions
            .into_iter()
            .map(|r| {
                let p = first_pixel(&clabels, r.id as u32, &r.bbox, w);
                let site = site_of[labels[p] as usize].expect("confirmed pixel has a site");
                (r, site)
            })
            .collect();
        let edges = assessable.map(|area| {
            let border = area_border(&clabels, confirmed_regions.len(), area);
            border.into_iter().map(|(edge, _)| edge).collect::<Vec<_>>()
        });
        self.record(index, &confirmed_regions, edges.as_deref());
        Confirmation {
            confirmed,
            regions: region_status,
            confirmed_regions,
        }
    }

    /// Step 2 of the module docs, in integers: some older frame j, with `min_frames` frames
    /// of damage from it to the newest j₀, has |Σnew/n_new − Σold/n_old| ≤ max_drift/10 ·
    /// (j − j₀) on both axes (multiplied out). A footprint reaching the frame's edge is judged
    /// only over spans in which the net crossed the image at more than 1.5× that drift, with
    /// half the drift allowed: a hole fixed against the edge, cut by the view, seems to drift
    /// at half the pan's speed, too fast to pass; a tear coming into view is judged on its
    /// part clear of the edge.
    fn stationary(&self, s: &Sums, shifts: &[[i64; 2]]) -> bool {
        let c = &self.config;
        if s.at_border {
            return false;
        }
        let j0 = s.frames.trailing_zeros();
        let min_px = c.min_pixels.max(1) as i64;
        (j0 + 1..8).any(|j| {
            let [n_new, sx_new, sy_new, n_old, sx_old, sy_old] = s.pairs[j as usize];
            let frames = (s.frames >> j0 & ((1u16 << (j - j0 + 1)) - 1) as u8).count_ones();
            let limit = c.max_drift_tenths as i64 * (j - j0) as i64 * n_new * n_old;
            // Tenths of a px the net crossed the image from frame j to frame j₀.
            let moved = shifts.get(j as usize).map_or(0, |sj| {
                let sj0 = shifts[j0 as usize];
                10 * (sj[0] - sj0[0]).abs().max((sj[1] - sj0[1]).abs())
            });
            let drift = c.max_drift_tenths as i64 * (j - j0) as i64;
            let panned = 2 * moved > 3 * drift;
            // Before the thesis's model is up its mask has holes fixed in the image; they can
            // be told from tears only while the net moves across the image.
            let span = ((1u16 << (j - j0 + 1)) - 1) as u8;
            let settled = self.settled >> j0 & span == span;
            // Cut by the edge of the common view, a hole fixed in the image seems to drift
            // at half the pan's speed: at the edge the drift allowed is halved.
            let tenths = if s.at_edge { 20 } else { 10 };
            (!s.at_edge || panned)
                && (settled || moved > drift)
                && s.frames >> j & 1 == 1
                && frames >= c.min_frames
                && n_new.min(n_old) >= min_px
                && tenths * (sx_new * n_old - sx_old * n_new).abs() <= limit
                && tenths * (sy_new * n_old - sy_old * n_new).abs() <= limit
        })
    }

    /// Over the longest span of the window (at least half of it), the centre moved more than
    /// `release_drift_tenths`/10 px per frame (0: never), between two frames that show about
    /// as much of the footprint (the smaller at least half the larger): a frame that shows
    /// only part of it (a tear the thesis sees in part, under flicker or a fish passing over
    /// it) says where that part is, not that the footprint moved; a fish that swims on shows
    /// as much of itself in every frame.
    fn drifting(&self, s: &Sums) -> bool {
        let c = &self.config;
        if c.release_drift_tenths == 0 {
            return false;
        }
        let j0 = s.frames.trailing_zeros();
        let j1 = 7 - s.frames.leading_zeros();
        let [n_new, sx_new, sy_new, n_old, sx_old, sy_old] = s.pairs[j1 as usize];
        let limit = c.release_drift_tenths as i64 * (j1 - j0) as i64 * n_new * n_old;
        2 * (j1 - j0) >= c.window
            && n_new.min(n_old) >= c.min_pixels.max(1) as i64
            && 2 * n_new.min(n_old) >= n_new.max(n_old)
            && (10 * (sx_new * n_old - sx_old * n_new).abs() > limit
                || 10 * (sy_new * n_old - sy_old * n_new).abs() > limit)
    }

    /// The site a newly confirmed footprint belongs to: one of this epoch whose net box it
    /// meets (grown by the margin), else a new one.
    fn site_for(&mut self, net_box: &[i64; 4], index: u64, first_frame: u64) -> u32 {
        let m = self.config.site_margin as i64;
        let grown = [
            net_box[0] - m,
            net_box[1] - m,
            net_box[2] + m,
            net_box[3] + m,
        ];
        if let Some(s) = self
            .sites
            .iter()
            .find(|s| s.epoch == self.epoch && intersects(&s.net_box, &grown))
        {
            return s.id;
        }
        let id = self.sites.len() as u32;
        self.sites.push(Site {
            id,
            first_frame,
            last_frame: index,
            frames_seen: 0,
            confirmed_frame: index,
            best_frame: index,
            bbox: [0; 4],
            area: 0,
            net_position: [0, 0],
            edge: None,
            epoch: self.epoch,
            net_box: *net_box,
        });
        id
    }

    /// Updates each site seen in this frame: frames, its box in net coordinates, its best frame.
    /// `edges`: per confirmed region, whether it touches the assessable area's border.
    fn record(&mut self, index: u64, confirmed: &[(Region, u32)], edges: Option<&[bool]>) {
        let [ox, oy] = self.offset;
        for site in &mut self.sites {
            let mine: Vec<&Region> = confirmed
                .iter()
                .filter(|(_, s)| *s == site.id)
                .map(|(r, _)| r)
                .collect();
            if let Some(edges) = edges {
                let touched = confirmed
                    .iter()
                    .zip(edges)
                    .any(|((_, s), &e)| *s == site.id && e);
                site.edge = Some(site.edge.unwrap_or(false) || touched);
            }
            if mine.is_empty() {
                continue;
            }
            let area: u64 = mine.iter().map(|r| r.area).sum();
            let b = mine.iter().fold([usize::MAX, usize::MAX, 0, 0], |b, r| {
                [
                    b[0].min(r.bbox[0]),
                    b[1].min(r.bbox[1]),
                    b[2].max(r.bbox[2]),
                    b[3].max(r.bbox[3]),
                ]
            });
            let nb = [
                b[0] as i64 - ox,
                b[1] as i64 - oy,
                b[2] as i64 - ox,
                b[3] as i64 - oy,
            ];
            site.net_box = [
                site.net_box[0].min(nb[0]),
                site.net_box[1].min(nb[1]),
                site.net_box[2].max(nb[2]),
                site.net_box[3].max(nb[3]),
            ];
            site.last_frame = index;
            site.frames_seen += 1;
            if area > site.area {
                site.area = area;
                site.best_frame = index;
                site.bbox = b;
                site.net_position = [(nb[0] + nb[2]) / 2, (nb[1] + nb[3]) / 2];
            }
        }
    }
}

fn first_pixel(labels: &[u32], id: u32, bbox: &[usize; 4], w: usize) -> usize {
    let y = bbox[1];
    let row = &labels[y * w + bbox[0]..=y * w + bbox[2]];
    y * w
        + bbox[0]
        + row
            .iter()
            .position(|&l| l == id)
            .expect("region has a pixel in its top row")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cpu::evidence::{evidence, EvidenceParams};

    /// Runs the rule over damage masks drawn by `damage(frame)`, the net moving `net` px a
    /// frame; returns the confirmed masks and the sites.
    fn run(
        frames: usize,
        net: (i32, i32),
        lost_at: &[usize],
        damage: impl Fn(usize) -> BitMask,
    ) -> (Vec<BitMask>, Vec<Site>) {
        run_settled_from(frames, net, lost_at, 0, damage)
    }

    /// As [`run`], the thesis's model up from frame `up` on.
    fn run_settled_from(
        frames: usize,
        net: (i32, i32),
        lost_at: &[usize],
        up: usize,
        damage: impl Fn(usize) -> BitMask,
    ) -> (Vec<BitMask>, Vec<Site>) {
        run_gated(frames, net, lost_at, up, damage, |_| None)
    }

    /// As [`run_settled_from`], with the assessable area `area(frame)` (`None`: no such
    /// stage) gating the evidence and given to the tracker, as the engines do.
    fn run_gated(
        frames: usize,
        net: (i32, i32),
        lost_at: &[usize],
        up: usize,
        damage: impl Fn(usize) -> BitMask,
        area: impl Fn(usize) -> Option<BitMask>,
    ) -> (Vec<BitMask>, Vec<Site>) {
        let settled = |i: usize| i >= up;
        let c = ConfirmConfig::default();
        let mut tracker = SiteTracker::new(&c);
        let mut e: Option<Plane> = None;
        let mut out = Vec::new();
        for i in 0..frames {
            let d = damage(i);
            let motion = NetMotion {
                dx: net.0,
                dy: net.1,
                confidence: 1000,
                lost: e.is_none() || lost_at.contains(&i),
                ..NetMotion::default()
            };
            let prev = e.take().unwrap_or_else(|| Plane::new(d.width, d.height));
            let p = EvidenceParams::new(c.window, d.width, d.height);
            let gate = area(i);
            let ev = evidence(&p, &d, gate.as_ref(), &motion, &prev);
            let assessed = |x: usize, y: usize| gate.as_ref().is_none_or(|g| g.get(x, y));
            tracker.set_assessable(gate.clone());
            let (labels, regions) = labelled_regions(&d);
            let conf = tracker.step(i as u64, motion, settled(i), &ev, &regions, &labels);
            assert_eq!(conf.regions.len(), regions.len());
            for (r, s) in regions.iter().zip(&conf.regions) {
                // A confirmed region lies in confirmed damage (where it is assessed).
                let c = r.centroid.map(|v| v as usize);
                if s.confirmed && d.get(c[0], c[1]) && assessed(c[0], c[1]) {
                    assert!(conf.confirmed.get(c[0], c[1]));
                }
            }
            out.push(conf.confirmed);
            e = Some(ev);
        }
        (out, tracker.sites().to_vec())
    }

    /// An ellipse-free stand-in for a thesis damage blob: a `w`×`h` box at (x, y).
    fn blob(x: i32, y: i32, w: i32, h: i32) -> impl Fn(usize, usize) -> bool {
        move |px, py| {
            let (px, py) = (px as i32, py as i32);
            px >= x && px < x + w && py >= y && py < y + h
        }
    }

    #[test]
    fn a_tear_moving_with_the_net_is_confirmed_within_four_frames() {
        // The net pans (-3, 1) a frame; the tear's damage moves with it, every frame.
        let (conf, sites) = run(12, (-3, 1), &[], |i| {
            let i = i as i32;
            BitMask::from_fn(200, 100, blob(120 - 3 * i, 30 + i, 40, 30))
        });
        let first = conf.iter().position(|m| m.count() > 0).unwrap();
        assert!(first < 4, "confirmed at frame {first}");
        assert!(conf[first..].iter().all(|m| m.count() >= 40 * 30));
        assert_eq!(sites.len(), 1);
        assert_eq!(sites[0].confirmed_frame, first as u64);
        assert_eq!(sites[0].first_frame, 0);
        assert_eq!(sites[0].frames_seen, (12 - first) as u64);
    }

    #[test]
    fn a_tear_coming_into_view_joined_to_the_edge_is_confirmed_within_four_frames() {
        // The net pans 2 px a frame to the left; a tear 36 px wide enters at the right and is
        // in full view from frame 19. As the thesis does, its damage stays joined to the edge
        // by a hole fixed in the image while the gap is under 12 px (to frame 24).
        let (conf, sites) = run(40, (-2, 0), &[], |i| {
            let x0 = 200 - 2 * i as i32;
            let right = x0 + 35;
            BitMask::from_fn(200, 100, |x, y| {
                blob(x0, 30, 36, 30)(x, y) || (199 - right <= 12 && blob(right, 35, 200, 20)(x, y))
            })
        });
        let first = conf.iter().position(|m| m.count() > 0).unwrap();
        assert!(first <= 19 + 4, "confirmed at frame {first}");
        assert!(conf[first..].iter().all(|m| m.count() >= 30 * 30));
        assert_eq!(sites.len(), 1);
    }

    #[test]
    fn holes_fixed_against_the_edge_are_never_confirmed() {
        // The thesis's morphology makes holes against the frame's edge, fixed in the image:
        // while the net pans they drift across it; while it is still they are not judged.
        for net in [(-2, 0), (0, 3), (0, 0), (1, 0)] {
            let (conf, sites) = run(24, net, &[], |_| {
                BitMask::from_fn(200, 100, |x, y| {
                    blob(150, 30, 50, 40)(x, y) || blob(0, 0, 60, 25)(x, y)
                })
            });
            assert!(
                conf.iter().all(|m| m.count() == 0),
                "edge hole confirmed with the net moving {net:?}"
            );
            assert!(sites.is_empty());
        }
    }

    #[test]
    fn holes_of_the_warm_up_are_not_confirmed_while_the_camera_hovers() {
        // Before the thesis's model is up (frame 10) its mask shows a hole for frames 2–6,
        // fixed in the image; the camera hovers, so it is fixed on the net too.
        let artefact = |i: usize| (2..7).contains(&i) && i < 10;
        let (conf, sites) = run_settled_from(20, (0, 0), &[], 10, |i| {
            BitMask::from_fn(160, 100, |x, y| artefact(i) && blob(50, 30, 40, 30)(x, y))
        });
        assert!(conf.iter().all(|m| m.count() == 0));
        assert!(sites.is_empty());
        // A tear seen from frame 0 is confirmed once the model is up (hovering), or at once
        // while the net pans.
        let tear = |x: i32| move |_: usize| BitMask::from_fn(160, 100, blob(x, 30, 40, 30));
        let (conf, _) = run_settled_from(20, (0, 0), &[], 10, tear(50));
        let first = conf.iter().position(|m| m.count() > 0).unwrap();
        assert!((10..=12).contains(&first), "hovering: confirmed at {first}");
        let (conf, _) = run_settled_from(20, (-2, 0), &[], 10, |i| tear(100 - 2 * i as i32)(i));
        let first = conf.iter().position(|m| m.count() > 0).unwrap();
        assert!(first < 4, "panning: confirmed at {first}");
    }

    #[test]
    fn fish_moving_relative_to_the_net_are_never_confirmed() {
        // Fish-sized damage (44×14) swimming 4, 6 and 9 px a frame against, across and with
        // the net's pan of 2 px a frame, flagged by the thesis mask in every frame.
        for (vx, vy) in [(-4, 0), (6, 0), (0, 4), (9, 1), (4, 0), (5, 0)] {
            let (conf, sites) = run(24, (2, 0), &[], |i| {
                let i = i as i32;
                BitMask::from_fn(320, 120, blob(140 + vx * i, 50 + vy * i, 44, 14))
            });
            assert!(
                conf.iter().all(|m| m.count() == 0),
                "fish at ({vx}, {vy}) confirmed"
            );
            assert!(sites.is_empty());
        }
    }

    #[test]
    fn a_slow_fish_that_held_still_is_released_once_it_swims_on() {
        // Still for its first 8 frames (confirmed like a tear), then 5 px a frame across the
        // still net (faster than `release_drift_tenths`), clear of the frame's edge.
        let (conf, sites) = run(30, (0, 0), &[], |i| {
            let x = 40 + 5 * i.saturating_sub(8) as i32;
            BitMask::from_fn(240, 100, blob(x, 40, 44, 14))
        });
        assert!(conf[4].count() > 0, "held still: confirmed");
        assert_eq!(sites.len(), 1);
        let released = conf.iter().rposition(|m| m.count() > 0).unwrap();
        assert!(released < 20, "still confirmed at frame {released}");
    }

    #[test]
    fn a_tear_seen_in_part_for_a_few_frames_stays_confirmed() {
        // The net pans 2 px a frame; in frames 12–15 the thesis flags only the tear's left
        // quarter (as under flicker in `flicker` seed 1, or with a fish over the rest): the
        // centre of its damage jumps 30 px, which must not release it.
        let (conf, sites) = run(24, (-2, 0), &[], |i| {
            let x0 = 150 - 2 * i as i32;
            let w = if (12..16).contains(&i) { 20 } else { 80 };
            BitMask::from_fn(240, 100, blob(x0, 30, w, 30))
        });
        let first = conf.iter().position(|m| m.count() > 0).unwrap();
        assert!(first < 4, "confirmed at frame {first}");
        for (i, m) in conf.iter().enumerate().skip(first) {
            assert!(m.count() >= 20 * 30, "released at frame {i}");
        }
        assert_eq!(sites.len(), 1);
    }

    #[test]
    fn scraps_beside_a_confirmed_tear_are_not_confirmed_with_it() {
        // An L-shaped tear moving with the net; for frames 10–12 the thesis also flags a
        // small scrap inside the L's corner, apart from it. Its evidence is a footprint of its
        // own within the tear's box: it is not the tear, and too small to be confirmed.
        let (conf, sites) = run(24, (-2, 0), &[], |i| {
            let x = 120 - 2 * i as i32;
            BitMask::from_fn(200, 100, |px, py| {
                blob(x, 30, 40, 10)(px, py)
                    || blob(x, 30, 10, 40)(px, py)
                    || ((10..13).contains(&i) && blob(x + 22, 52, 10, 10)(px, py))
            })
        });
        let first = conf.iter().position(|m| m.count() > 0).unwrap();
        assert!(first < 4, "confirmed at frame {first}");
        for (i, m) in conf.iter().enumerate().skip(first) {
            let x = (120 - 2 * i as i32) as usize;
            assert!(m.get(x + 5, 35), "tear not confirmed at frame {i}");
            assert!(!m.get(x + 27, 57), "scrap confirmed at frame {i}");
        }
        assert_eq!(sites.len(), 1);
    }

    #[test]
    fn a_tear_leaving_the_view_stays_confirmed_while_the_edge_cuts_it() {
        // The net pans 3 px a frame to the left and takes a tear out of view. Once it comes
        // within 12 px of the edge the thesis joins it to a hole fixed against the edge, long
        // and deeper than `edge_margin` (a disc of R > 16 fits against the edge): joined to
        // that hole its damage's centre jumps, which must not release it.
        let (conf, sites) = run(40, (-3, 0), &[], |i| {
            let x0 = 80 - 3 * i as i32;
            BitMask::from_fn(200, 140, |x, y| {
                blob(x0, 16, 40, 16)(x, y) || (x0 <= 12 && x0 + 40 > 0 && blob(0, 0, 48, 140)(x, y))
            })
        });
        let first = conf.iter().position(|m| m.count() > 0).unwrap();
        assert!(first < 4, "confirmed at frame {first}");
        // Confirmed in every frame in which any of it is in view (x0 + 40 > 0: to frame 39).
        for (i, m) in conf.iter().enumerate().skip(first) {
            assert!(m.count() > 0, "released at frame {i}");
        }
        assert_eq!(sites.len(), 1);
    }

    #[test]
    fn a_tear_cut_by_the_assessable_border_stays_confirmed() {
        // A tall tear, still on a still net, confirmed while the whole frame is assessable.
        // From frame 8 the area's top border comes down 8 px a frame to row 80 (as when the
        // camera closes in and the tear grows past what the hole rule keeps): the gated
        // damage's centre moves 4 px a frame, which must not release it, and where the border
        // cuts it the footprint is not judged again.
        let top = |i: usize| (8 * i.saturating_sub(8)).min(80);
        let tear = |_: usize| BitMask::from_fn(200, 140, blob(70, 20, 60, 100));
        let area = |i: usize| Some(BitMask::from_fn(200, 140, |_, y| y >= top(i)));
        let (conf, sites) = run_gated(30, (0, 0), &[], 0, tear, area);
        let first = conf.iter().position(|m| m.count() > 0).unwrap();
        assert!(first < 4, "confirmed at frame {first}");
        for (i, m) in conf.iter().enumerate().skip(first) {
            assert!(m.count() >= 60 * 40, "released at frame {i}");
        }
        assert_eq!(sites.len(), 1);
    }

    #[test]
    fn flicker_is_tolerated_and_stays_one_site() {
        // The thesis sees the tear in 3 of every 5 frames, and only part of it in some.
        let seen = |i: usize| [true, false, true, true, false][i % 5];
        let (conf, sites) = run(30, (1, -1), &[], |i| {
            let i32_ = i as i32;
            let w = if i % 3 == 0 { 25 } else { 36 };
            BitMask::from_fn(160, 120, |x, y| {
                seen(i) && blob(60 + i32_, 60 - i32_, w, 30)(x, y)
            })
        });
        let first = conf.iter().position(|m| m.count() > 0).unwrap();
        assert!(first <= 7, "confirmed at frame {first}");
        // Confirmed in every later frame, also those the thesis missed.
        assert!(conf[first..].iter().all(|m| m.count() > 0));
        assert_eq!(sites.len(), 1);
    }

    #[test]
    fn a_tear_that_leaves_and_comes_back_is_one_site_and_lost_motion_starts_anew() {
        // In view for frames 0..10 and 22..32 (the thesis blind in between), net still.
        let tear = |i: usize| {
            BitMask::from_fn(100, 80, |x, y| {
                (i < 10 || (22..32).contains(&i)) && blob(30, 20, 30, 30)(x, y)
            })
        };
        let (_, sites) = run(32, (0, 0), &[], tear);
        assert_eq!(sites.len(), 1);
        assert_eq!(sites[0].last_frame, 31);
        // Motion lost while it was away: net coordinates broke, a second site.
        let (_, sites) = run(32, (0, 0), &[16], tear);
        assert_eq!(sites.len(), 2);
    }
}
