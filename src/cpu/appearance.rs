//! The appearance check (issue 10, part 3, "Beyond the thesis, 2"): damage candidates that do
//! not look like the water seen through the mesh around them give no confirmation evidence.
//!
//! A tear is a hole in the net: what the thesis's damage mask finds there is the water behind
//! it, the same water that shows through the intact mesh openings around it. A marker plate, a
//! buoy or a tether fixed to the net is smooth (no LSPD), moves with the net (no SD, no
//! T_c on a moving ROV), holds the disc and so is damage, and it stays put in net coordinates
//! like a tear, so the confirmation rule confirms it; but its colour is not the water's. The
//! rule compares the two on 16×16 tiles of I_k's R, G and B (the filtered planes), so that it
//! is a few integer sums per tile on the device:
//!
//! ```text
//! candidates  = damage_k ∧ ¬FG_k        (what the damage shows: water through a tear, or the object)
//! water       = ¬damage_k ∧ ¬FG_k       (background that does not hold the disc: the mesh openings)
//! tile t:  n_c, Σ_c R, G, B   over the candidates of the 3×3 tiles around t
//!          n_w, Σ_w R, G, B   over the water of the (2·reach + 1)² tiles around t
//! gate(t) = n_c = 0                                                (nothing to judge)
//!        ∨ (n_w ≥ min_reference
//!           ∧ max over R, G, B of |⌊Σ_c/n_c⌋ − ⌊Σ_w/n_w⌋| ≤ tolerance)
//! ```
//!
//! gate_k sets every pixel of a tile whose gate holds; the evidence stage counts damage_k ∧
//! gate_k. The candidates are pooled over 3×3 tiles so that a tile holding a sliver of an
//! object's outline (or of water beside it) is judged with the rest of the object; the water
//! comes from farther (reach 2: 80×80 px) so that a tile inside a plate still sees openings.
//! Where no water is seen around (fewer than `min_reference` pixels: a frame all damage, open
//! water past the net's edge, the middle of an object larger than the reach) the candidates
//! cannot be a view through the net and are rejected. B̃ is not used: on a still camera an
//! object fixed to the net is sampled into the background like the water (README).
//!
//! Integer-only; `shaders/appearance.wgsl` computes the same tile sums on the device, and the
//! evidence pass judges the same gate from them (`shaders/appearance_gate.wgsl`), applying
//! it per tile without writing gate_k out.

use crate::config::AppearanceConfig;
use crate::frame::{BitMask, Plane};

/// Tile side, pixels (half a mask word: a word's gate is two tiles' decisions).
pub const TILE: usize = 16;
/// Largest `appearance.reach`, tiles (sums stay far inside a u32).
pub const MAX_REACH: u32 = 4;

/// One tile's sums: pixel count, then Σ R, Σ G, Σ B, of the candidates and of the water.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TileSums {
    pub candidates: [u32; 4],
    pub water: [u32; 4],
}

/// Tiles across and down a `width`×`height` frame.
pub fn tiles(width: usize, height: usize) -> (usize, usize) {
    (width.div_ceil(TILE), height.div_ceil(TILE))
}

/// Each tile's sums, row-major, from I_k's R, G, B (`planes[0..3]`), FG_k and damage_k.
pub fn tile_sums(planes: &[Plane], fg: &BitMask, damage: &BitMask) -> Vec<TileSums> {
    let (w, h) = (damage.width, damage.height);
    let (tx, ty) = tiles(w, h);
    let mut out = vec![TileSums::default(); tx * ty];
    for y in 0..h {
        for x in 0..w {
            if fg.get(x, y) {
                continue;
            }
            let t = &mut out[(y / TILE) * tx + x / TILE];
            let sums = if damage.get(x, y) {
                &mut t.candidates
            } else {
                &mut t.water
            };
            sums[0] += 1;
            for c in 0..3 {
                sums[1 + c] += planes[c].get(x, y) as u32;
            }
        }
    }
    out
}

/// Whether the candidates around tile (`tx`, `ty`) look like the water around it.
pub fn looks_like_water(
    cfg: &AppearanceConfig,
    sums: &[TileSums],
    (tiles_x, tiles_y): (usize, usize),
    (tx, ty): (usize, usize),
) -> bool {
    let around = |reach: usize, pick: fn(&TileSums) -> &[u32; 4]| {
        let mut total = [0u32; 4];
        for y in ty.saturating_sub(reach)..(ty + reach + 1).min(tiles_y) {
            for x in tx.saturating_sub(reach)..(tx + reach + 1).min(tiles_x) {
                for (t, v) in total.iter_mut().zip(pick(&sums[y * tiles_x + x])) {
                    *t += v;
                }
            }
        }
        total
    };
    let c = around(1, |s| &s.candidates);
    if c[0] == 0 {
        return true;
    }
    let water = around(cfg.reach as usize, |s| &s.water);
    if water[0] < cfg.min_reference {
        return false;
    }
    (1..4).all(|i| (c[i] / c[0]).abs_diff(water[i] / water[0]) <= cfg.tolerance)
}

/// gate_k from I_k (R, G, B first), FG_k and damage_k, in the shader's binding order.
pub fn appearance(
    cfg: &AppearanceConfig,
    planes: &[Plane],
    fg: &BitMask,
    damage: &BitMask,
) -> BitMask {
    let (w, h) = (damage.width, damage.height);
    let grid = tiles(w, h);
    let sums = tile_sums(planes, fg, damage);
    let ok: Vec<bool> = (0..grid.0 * grid.1)
        .map(|i| looks_like_water(cfg, &sums, grid, (i % grid.0, i / grid.0)))
        .collect();
    BitMask::from_fn(w, h, |x, y| ok[(y / TILE) * grid.0 + x / TILE])
}

#[cfg(test)]
mod tests {
    use super::*;

    const WATER: [u8; 3] = [30, 100, 120];

    /// A 96×64 scene: a net of threads every 16 px (FG), water between them, and a 32×32
    /// hole at (16, 16) showing `inside` (damage, not FG).
    fn scene(inside: [u8; 3]) -> (Vec<Plane>, BitMask, BitMask) {
        let (w, h) = (96, 64);
        let hole = |x: usize, y: usize| (16..48).contains(&x) && (16..48).contains(&y);
        let thread = |x: usize, y: usize| !hole(x, y) && (x % 16 < 2 || y % 16 < 2);
        let planes = (0..3)
            .map(|c| {
                let data = (0..w * h)
                    .map(|i| {
                        let (x, y) = (i % w, i / w);
                        if hole(x, y) {
                            inside[c]
                        } else if thread(x, y) {
                            200
                        } else {
                            WATER[c]
                        }
                    })
                    .collect();
                Plane::from_vec(w, h, data)
            })
            .collect();
        (
            planes,
            BitMask::from_fn(w, h, thread),
            BitMask::from_fn(w, h, hole),
        )
    }

    fn cfg() -> AppearanceConfig {
        AppearanceConfig {
            enabled: true,
            ..AppearanceConfig::default()
        }
    }

    #[test]
    fn water_through_a_hole_passes_and_a_plate_does_not() {
        let (planes, fg, damage) = scene([32, 96, 125]);
        assert_eq!(appearance(&cfg(), &planes, &fg, &damage).count(), 96 * 64);
        let (planes, fg, damage) = scene([45, 50, 50]);
        let gate = appearance(&cfg(), &planes, &fg, &damage);
        // Every tile within one tile of the plate sees its candidates: rejected.
        for (x, y) in [(16, 16), (47, 47), (0, 0), (63, 63)] {
            assert!(!gate.get(x, y), "({x},{y})");
        }
        // Farther, nothing to judge.
        assert!(gate.get(80, 10) && gate.get(70, 63));
    }

    #[test]
    fn the_tolerance_is_on_the_largest_channel_difference() {
        // The hole's mean blue is 24 above the water's: in at 24, out at 23.
        let (planes, fg, damage) = scene([30, 100, 144]);
        let mut c = cfg();
        assert!(appearance(&c, &planes, &fg, &damage).get(20, 20));
        c.tolerance = 23;
        assert!(!appearance(&c, &planes, &fg, &damage).get(20, 20));
    }

    #[test]
    fn no_water_around_rejects() {
        // All damage: nothing to compare with.
        let (w, h) = (40, 40);
        let planes = vec![Plane::from_vec(w, h, vec![100; w * h]); 3];
        let all = BitMask::new(w, h).not();
        let gate = appearance(&cfg(), &planes, &BitMask::new(w, h), &all);
        assert_eq!(gate.count(), 0);
        // Water enough in reach: judged (and alike).
        let part = BitMask::from_fn(w, h, |x, _| x < 20);
        let gate = appearance(&cfg(), &planes, &BitMask::new(w, h), &part);
        assert_eq!(gate.count(), (w * h) as u64);
        let mut c = cfg();
        c.min_reference = 20 * 40 + 1;
        assert_eq!(
            appearance(&c, &planes, &BitMask::new(w, h), &part).count(),
            0
        );
    }

    #[test]
    fn sums_split_candidates_water_and_foreground() {
        let (w, h) = (20, 3);
        let planes: Vec<Plane> = (0..3)
            .map(|c| Plane::from_vec(w, h, (0..w * h).map(|i| (i + c) as u8).collect()))
            .collect();
        let fg = BitMask::from_fn(w, h, |x, _| x == 0);
        let damage = BitMask::from_fn(w, h, |x, y| x < 2 && y == 1);
        let s = tile_sums(&planes, &fg, &damage);
        assert_eq!(s.len(), 2);
        // Candidate: (1, 1) alone, pixel 21.
        assert_eq!(s[0].candidates, [1, 21, 22, 23]);
        // Water: the rest of x 1..16 but (1, 1): 15·3 − 1 = 44 pixels.
        assert_eq!(s[0].water[0], 44);
        assert_eq!(s[1].water[0], 12);
        assert_eq!(s[1].candidates, [0; 4]);
    }
}
