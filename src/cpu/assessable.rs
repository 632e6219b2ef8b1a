//! The assessable area (issue 13, beyond the thesis): the pixels of a frame where the net can
//! be seen, so that damage counts only there. The thesis calls any large area without
//! foreground damage and excludes frames without a resolvable net by hand (1.5, Fig. 1.4a);
//! here it is decided per frame, from the net's own evidence, the LSPD pixels (step 3).
//!
//! The frame is cut into tiles of [`TILE`]×[`TILE`] px (tiles at the right and bottom edges
//! are cut by the frame). With c(t) the LSPD pixels of tile t and a(t) its pixels:
//!
//! 1. **Seed.** Over the window of tiles within Chebyshev distance `window` of t (those in
//!    the frame): t is a seed when the window's LSPD pixels are at least `density_permille`
//!    of its pixels *and* at least `occupied_percent` % of its tiles are occupied (c(u) ≥
//!    `occupied_permille` of a(u)). A mesh spreads its edges evenly over the window; one sharp
//!    object (a fish's outline, a plate) fills a few tiles only, blurred or dark water and an
//!    out-of-focus net none. Where the frame's border cuts the window, the window holds only
//!    its tiles in the frame, and the tile must also be occupied itself: at the frame's side
//!    the band of open water past the net's edge had two occupied columns of the three left
//!    in its window and was a seed (with SD in net coordinates nothing else covers that band,
//!    and `net-edge` seed 2 confirmed it as a site); a tear entering the view there is filled
//!    by step 2 instead. The window (80 px by default) is a few mesh pitches wide; with a
//!    measured pitch p the window is ⌈(3p − 16)/32⌉ tiles (1..=[`MAX_WINDOW`]) instead, about
//!    three pitches ([`window_for_pitch`]; the smoothed pitch of `shaders/mesh_pitch.wgsl`,
//!    when `pitch.enabled`).
//! 2. **Enclosed holes.** t is assessable when it is a seed, or when there is a seed within
//!    `fill` tiles of it in at least three of the four directions (left, right, up, down, in
//!    its row and column): a tear is a hole *surrounded by* net, so it stays assessable — also
//!    when it enters the view at the frame's edge or lies against the fading far side of an
//!    oblique wall (net on three sides) — while a net-free band at the frame's side or beyond
//!    the net's edge has net on one side only, and a net-free corner on two, so they are not.
//!    `fill` = ⌈`max_hole`/32⌉ tiles: holes up to `max_hole` px across; with a measured
//!    pitch p, up to `max_hole_pitches`·p px where that is more, at most [`MAX_HOLE`]
//!    ([`fill_for_pitch`]): the tears grow with the mesh as the camera closes in, and a
//!    fixed reach left the middle of a close tear unassessed. (Where the damage
//!    there touches the area's border, confirmation does not judge it: [`crate::sites`].)
//! 3. **Gaps enclosed by the area.** The rule of step 2 once more, over step 2's tiles and
//!    on all four sides: a tile with one of them within reach to its left, right, above and
//!    below is assessable too. The seeds of a tear lie only past the ring of tiles whose
//!    window takes in the tear, and the unseeded rings of two tears close together join: a
//!    tile inside one of them may then find a seed within reach on two sides only, a gap in
//!    the area with the area all around it (the L-shaped tear of `dense` seed 3, 53 px from
//!    a second tear, lost one tile in frames 2–5, and its confirmation waited for the area's
//!    border to leave it). A band without net at the frame's side or beyond the net's
//!    edge, the fading side of an oblique wall or a net-free corner has no area on its open
//!    side, so the reach of step 2 into it does not grow; a hole too wide for step 2 is not
//!    filled either (its middle has step 2's rings beyond reach).
//! 4. The mask: every pixel of an assessable tile.
//!
//! Integer-only; `shaders/assessable.wgsl` computes the same tiles on the device, whose
//! evidence pass reads them as its gate; the host expands them into the same mask
//! (`gpu::stages::assessable::expand`).

use crate::config::AssessConfig;
use crate::frame::{BitMask, PLANES};

/// Tile side, px (half a mask word).
pub const TILE: usize = 16;
/// Largest window radius, tiles.
pub const MAX_WINDOW: u32 = 4;
/// Largest `max_hole`, px, and largest reach of the hole rule.
pub const MAX_HOLE: u32 = 1024;
/// Largest `max_hole_pitches`.
pub const MAX_HOLE_PITCHES: u32 = 64;

/// The uniforms of `shaders/assessable.wgsl` beyond the frame's size.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AssessParams {
    /// Window radius in tiles, when no pitch is known.
    pub window: u32,
    pub density_permille: u32,
    pub occupied_permille: u32,
    pub occupied_percent: u32,
    /// Reach of the hole rule in tiles, when no pitch is known.
    pub fill: u32,
    /// Holes up to this many mesh pitches across, when a pitch is known (0: `fill` alone).
    pub fill_pitches: u32,
}

impl AssessParams {
    pub fn new(c: &AssessConfig) -> Self {
        Self {
            window: c.window,
            density_permille: c.density_permille,
            occupied_permille: c.occupied_permille,
            occupied_percent: c.occupied_percent,
            fill: c.max_hole.div_ceil(32),
            fill_pitches: c.max_hole_pitches,
        }
    }
}

/// The window radius: about three mesh pitches wide, ⌈(3p − 16)/32⌉ tiles, when the pitch p
/// is known (`pitch16`: p in 1/16 px, as the pitch stage leaves it), else the configured one.
pub fn window_for_pitch(p: &AssessParams, pitch16: Option<u32>) -> u32 {
    match pitch16 {
        Some(p16) if p16 > 0 => (3 * p16)
            .saturating_sub(256)
            .div_ceil(512)
            .clamp(1, MAX_WINDOW),
        _ => p.window,
    }
}

/// The reach of the hole rule in tiles: ⌈`fill_pitches`·p/32⌉ (at most [`MAX_HOLE`]/32)
/// when the pitch p is known (`pitch16`: 1/16 px) and that is more than `fill`, else `fill`.
pub fn fill_for_pitch(p: &AssessParams, pitch16: Option<u32>) -> u32 {
    match pitch16 {
        Some(p16) if p16 > 0 && p.fill_pitches > 0 => {
            let by_pitch = (p.fill_pitches * p16).div_ceil(512).min(MAX_HOLE / 32);
            p.fill.max(by_pitch)
        }
        _ => p.fill,
    }
}

/// The tile grid of one frame, row-major: counts, seeds, the tiles of step 2 and the
/// assessable tiles (step 3).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Tiles {
    pub width: usize,
    pub height: usize,
    pub counts: Vec<u32>,
    pub seed: Vec<bool>,
    pub filled: Vec<bool>,
    pub assessable: Vec<bool>,
}

/// Tiles across and down a `w`×`h` frame.
pub fn grid(w: usize, h: usize) -> (usize, usize) {
    (w.div_ceil(TILE), h.div_ceil(TILE))
}

/// Steps 1–3 from LSPD_k (the shader's `tiles` pass; [`assessable`] adds step 4), in
/// the shader's binding order (params, the LSPD mask, the smoothed mesh pitch in 1/16 px
/// from the counts on the device — `None` without the pitch stage or before it has one).
pub fn tiles(p: &AssessParams, lspd: &BitMask, pitch: Option<u32>) -> Tiles {
    let (w, h) = (lspd.width, lspd.height);
    let (tw, th) = grid(w, h);
    let area =
        |tx: usize, ty: usize| ((w - TILE * tx).min(TILE) * (h - TILE * ty).min(TILE)) as u32;
    let mut counts = vec![0u32; tw * th];
    for y in 0..h {
        for x in 0..w {
            counts[(y / TILE) * tw + x / TILE] += lspd.get(x, y) as u32;
        }
    }
    let a = window_for_pitch(p, pitch) as usize;
    let mut seed = vec![false; tw * th];
    for ty in 0..th {
        for tx in 0..tw {
            let (mut sum, mut pixels, mut tiles, mut occupied) = (0u32, 0u32, 0u32, 0u32);
            for uy in ty.saturating_sub(a)..(ty + a + 1).min(th) {
                for ux in tx.saturating_sub(a)..(tx + a + 1).min(tw) {
                    let (c, n) = (counts[uy * tw + ux], area(ux, uy));
                    sum += c;
                    pixels += n;
                    tiles += 1;
                    occupied += (1000 * c >= p.occupied_permille * n) as u32;
                }
            }
            // Where the frame cuts the window, the tile must show net itself.
            let cut = tx < a || ty < a || tx + a >= tw || ty + a >= th;
            let own = 1000 * counts[ty * tw + tx] >= p.occupied_permille * area(tx, ty);
            seed[ty * tw + tx] = 1000 * sum >= p.density_permille * pixels
                && 100 * occupied >= p.occupied_percent * tiles
                && (own || !cut);
        }
    }
    let r = fill_for_pitch(p, pitch) as usize;
    let filled: Vec<bool> = (0..tw * th)
        .map(|i| seed[i] || enclosed(&seed, tw, th, r, i) >= 3)
        .collect();
    let assessable = (0..tw * th)
        .map(|i| filled[i] || enclosed(&filled, tw, th, r, i) == 4)
        .collect();
    Tiles {
        width: tw,
        height: th,
        counts,
        seed,
        filled,
        assessable,
    }
}

/// Of the four sides of tile `i` of a `tw`×`th` grid (left, right, up, down, in its row and
/// column), how many have a tile of `area` within `r` tiles.
fn enclosed(area: &[bool], tw: usize, th: usize, r: usize, i: usize) -> usize {
    let (tx, ty) = (i % tw, i / tw);
    let a = |x: usize, y: usize| area[y * tw + x];
    let sides = [
        (1..=r.min(tx)).any(|k| a(tx - k, ty)),
        (1..=r).take_while(|k| tx + k < tw).any(|k| a(tx + k, ty)),
        (1..=r.min(ty)).any(|k| a(tx, ty - k)),
        (1..=r).take_while(|k| ty + k < th).any(|k| a(tx, ty + k)),
    ];
    sides.iter().filter(|&&side| side).count()
}

/// The assessable mask of a frame from its LSPD_k (step 4 of the module docs).
pub fn assessable(p: &AssessParams, lspd: &BitMask, pitch: Option<u32>) -> BitMask {
    let t = tiles(p, lspd, pitch);
    BitMask::from_fn(lspd.width, lspd.height, |x, y| {
        t.assessable[(y / TILE) * t.width + x / TILE]
    })
}

/// What overshoot exclusion judges inside the assessable area (`assess.overshoot_inside`):
/// the pixels of each T_c in it and its pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct InsideCounts {
    pub temporal: [u64; PLANES],
    pub pixels: u64,
}

/// T_c ∧ A per plane and |A|, for the overshoot exclusion of step 6 judged inside the area.
/// The shader counts them after the tile rules, once T_c is made (its pass follows the
/// background subtraction).
pub fn inside_counts(temporal: &[BitMask], assessable: &BitMask) -> InsideCounts {
    InsideCounts {
        temporal: std::array::from_fn(|c| {
            let mut inside = temporal[c].clone();
            inside.and_assign(assessable);
            inside.count()
        }),
        pixels: assessable.count(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> AssessParams {
        AssessParams::new(&AssessConfig::default())
    }

    /// Threads every `pitch` px, 3 px thick, and their edges only (as LSPD marks a thread).
    fn net_lspd(w: usize, h: usize, pitch: usize, keep: impl Fn(usize, usize) -> bool) -> BitMask {
        BitMask::from_fn(w, h, |x, y| {
            let edge = |v: usize| matches!(v % pitch, 0 | 2);
            keep(x, y) && (edge(x) || edge(y))
        })
    }

    /// Open water past the net's edge at the frame's side is not assessed: where the frame
    /// cuts its window a seed must be occupied itself. The net ends 24 px before the frame's
    /// right edge; the last tile's window holds two occupied columns of three, which alone
    /// made it a seed.
    #[test]
    fn no_seed_past_the_nets_edge_at_the_frames_side() {
        let p = params();
        let side = net_lspd(320, 192, 18, |x, _| x < 296);
        let m = assessable(&p, &side, None);
        assert!(m.get(290, 100));
        assert!((304..320).all(|x| !m.get(x, 100)), "water past the edge");
    }

    #[test]
    fn empty_and_full_frames() {
        let p = params();
        assert_eq!(assessable(&p, &BitMask::new(100, 60), None).count(), 0);
        let net = net_lspd(100, 60, 18, |_, _| true);
        assert_eq!(assessable(&p, &net, None).count(), 6000);
        assert_eq!(assessable(&p, &BitMask::new(1, 1), None).count(), 0);
    }

    #[test]
    fn an_enclosed_tear_stays_and_a_net_free_side_does_not() {
        let p = params();
        let (w, h) = (320, 192);
        // A 64×64 px hole in the middle: net on every side of it.
        let tear = net_lspd(w, h, 18, |x, y| {
            !((128..192).contains(&x) && (64..128).contains(&y))
        });
        let m = assessable(&p, &tear, None);
        assert_eq!(m.count(), (w * h) as u64, "the tear is enclosed");
        // Net on the left 160 px only: the right half has no net beyond it.
        let side = net_lspd(w, h, 18, |x, _| x < 160);
        let m = assessable(&p, &side, None);
        assert!(m.get(10, 10) && m.get(140, 100));
        assert!(
            (190..w).all(|x| !m.get(x, 100)),
            "the net-free side is not assessable"
        );
        // Without the hole rule the tear's middle is not assessable.
        let p0 = AssessParams { fill: 0, ..p };
        assert!(!assessable(&p0, &tear, None).get(160, 96));
        // A tear at the frame's left edge, net on its three other sides, stays; one in the
        // corner (two sides open) does not.
        let at_edge = net_lspd(w, h, 18, |x, y| !(x < 64 && (64..128).contains(&y)));
        assert_eq!(assessable(&p, &at_edge, None).count(), (w * h) as u64);
        let corner = net_lspd(w, h, 18, |x, y| !(x < 64 && y < 64));
        assert!(!assessable(&p, &corner, None).get(8, 8));
        // A tear against a net-free side (net above, below and left of it) stays; the side
        // does not.
        let bay = net_lspd(w, h, 18, |x, y| {
            x < 208 && !((144..208).contains(&x) && (64..128).contains(&y))
        });
        let m = assessable(&p, &bay, None);
        assert!(m.get(170, 96) && !m.get(260, 96) && !m.get(260, 10));
    }

    #[test]
    fn a_gap_between_two_tears_close_together_is_closed() {
        // Two 160×48 px tears 16 px apart: the seeds lie past the ring of tiles whose window
        // takes in either tear, so the tiles between them find seeds above and below only.
        let p = params();
        let (w, h) = (640, 256);
        let tears = net_lspd(w, h, 18, |x, y| {
            let across = (96..256).contains(&x) || (272..432).contains(&x);
            !(across && (96..144).contains(&y))
        });
        let t = tiles(&p, &tears, None);
        let gaps = |area: &[bool]| area.iter().filter(|&&a| !a).count();
        assert!(gaps(&t.filled) > 0, "step 2 leaves a gap between the tears");
        assert_eq!(gaps(&t.assessable), 0, "step 3 closes it");
        // The gap rule does not reach into a net-free side: it has the area on one side.
        let side = net_lspd(w, h, 18, |x, _| x < 320);
        let t = tiles(&p, &side, None);
        assert_eq!(t.assessable, t.filled);
        assert!(!t.assessable[5 * t.width + 30]);
        // Nor further into a net-free bay (net above, below and left of it) than step 2
        // reaches: it has the area on three sides, not four (three would double the reach).
        let bay = net_lspd(w, h, 18, |x, y| !(x >= 464 && (48..208).contains(&y)));
        let t = tiles(&p, &bay, None);
        assert_eq!(t.assessable, t.filled);
        assert!(t.assessable[8 * t.width + 30] && !t.assessable[8 * t.width + 37]);
    }

    #[test]
    fn the_hole_rule_reaches_further_on_a_coarser_mesh() {
        // A net seen from close up (pitch 30 px) with a tear of 300×300 px: 150 px from its
        // middle to the net on every side (more to the nearest seed tiles), past the 128 px
        // of max_hole = 256 for step 2, and step 3 has no tiles of step 2 near enough on all
        // four sides either; within the 14 pitches (420 px) once the pitch is known.
        let p = params();
        let (w, h) = (640, 480);
        let tear = net_lspd(w, h, 30, |x, y| {
            !((170..470).contains(&x) && (90..390).contains(&y))
        });
        let pitch16 = Some(30 * 16);
        assert_eq!(fill_for_pitch(&p, None), 8);
        assert_eq!(fill_for_pitch(&p, pitch16), 14);
        assert!(!assessable(&p, &tear, None).get(320, 240));
        let m = assessable(&p, &tear, pitch16);
        let inside = (90..390).all(|y| (170..470).all(|x| m.get(x, y)));
        assert!(inside, "the close tear is enclosed");
        // The reach is capped at MAX_HOLE, and never below max_hole's.
        let far = AssessParams {
            fill_pitches: 64,
            ..p
        };
        assert_eq!(fill_for_pitch(&far, Some(90 * 16)), MAX_HOLE / 32);
        assert_eq!(fill_for_pitch(&p, Some(8 * 16)), 8);
        let off = AssessParams {
            fill_pitches: 0,
            ..p
        };
        assert_eq!(fill_for_pitch(&off, pitch16), 8);
    }

    #[test]
    fn one_sharp_object_is_not_a_net() {
        // A textured blob of 40×40 px in open water: dense, but in few tiles of its windows.
        let blob = BitMask::from_fn(200, 120, |x, y| {
            (80..120).contains(&x) && (40..80).contains(&y) && (x + y) % 3 == 0
        });
        assert_eq!(assessable(&params(), &blob, None).count(), 0);
    }

    #[test]
    fn the_window_follows_the_pitch() {
        let p = params();
        assert_eq!(window_for_pitch(&p, None), 2);
        assert_eq!(window_for_pitch(&p, Some(0)), 2);
        assert_eq!(window_for_pitch(&p, Some(18 * 16)), 2);
        assert_eq!(window_for_pitch(&p, Some(4 * 16)), 1);
        assert_eq!(window_for_pitch(&p, Some(16 * 16)), 1);
        assert_eq!(window_for_pitch(&p, Some(16 * 16 + 1)), 2);
        assert_eq!(window_for_pitch(&p, Some(40 * 16)), 4);
        assert_eq!(window_for_pitch(&p, Some(500 * 16)), MAX_WINDOW);
    }
}
