//! Overshoot exclusion and the foreground (METHOD.md steps 6–7; thesis 3.9, 3.9.3, 4.9,
//! Fig. 3.15, 3.17): drop T_c from the OR when more than L % of its pixels are set
//! (count·100 > L·W·H); FG^T_k = OR of the remaining T_c; FG_k = LSPD_k ∪ SD_k ∪ FG^T_k.
//!
//! Beyond the thesis (`assess.overshoot_inside`): the share is judged inside the assessable
//! area, |T_c ∧ A|·100 > L·|A| (the frame's share when A is empty). The thesis's frames show
//! net everywhere; where part of a frame shows no net (water beyond the net's edge, a
//! blurred far side), that part matches any background and keeps the frame's share of a
//! plane under L while its background no longer describes the net, so T_c floods the net
//! and the tears in it (README, "Assessable area and coverage").
//!
//! Beyond the thesis (`tmcsu.min_defined_percent`): T_c is also dropped while B_c is defined
//! (≠ 0) for less than that share of the frame. The thesis subtracts B = 0 where B is
//! undefined, which marks every pixel at least the upper threshold bright, and so drops a
//! mostly undefined plane by its overshoot; a plane whose DDT marks too little against 0 (T_S
//! with its upper threshold at 70, `--preset adaptive`) was kept and marked the water where
//! B was still undefined (README, "Background on a moving ROV").

use crate::config::TmcsuConfig;
use crate::cpu::assessable::InsideCounts;
use crate::frame::{BitMask, PLANES};

/// The overshoot exclusion's limits, in percent: of T_c's share
/// (`tmcsu.overshoot_limit_percent`) and of B_c's defined share (`tmcsu.min_defined_percent`,
/// 0 = none).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Overshoot {
    pub limit_percent: u32,
    pub min_defined_percent: u32,
}

impl Overshoot {
    pub fn new(t: &TmcsuConfig) -> Self {
        Self {
            limit_percent: t.overshoot_limit_percent,
            min_defined_percent: t.min_defined_percent,
        }
    }
}

/// Whether overshoot exclusion drops a plane with `count` set pixels out of `pixels`.
#[inline]
pub fn overshoots(count: u64, pixels: u64, limit_percent: u32) -> bool {
    count * 100 > limit_percent as u64 * pixels
}

/// FG_k, FG^T_k and which planes were dropped; `inside`: judged inside the assessable area;
/// `background_zero`: per plane the pixels with B_c = 0, and T_c is dropped while they are
/// more than (100 − `min_defined_percent`) % of the frame.
/// `net_difference` (SD'_k, `single_difference.follow_net`) takes SD_k's place once every
/// plane's T_c is in use: before the thesis's model is up SD_k fills the holes its mask shows
/// in the moving net, fixed in the image, which SD'_k would leave (with one plane up and the
/// others still undefined or overshooting, `dense` seed 5's first frames confirmed two such
/// holes as sites).
pub fn foreground(
    lspd: &BitMask,
    single_difference: &BitMask,
    net_difference: Option<&BitMask>,
    temporal: &[BitMask],
    limits: Overshoot,
    inside: Option<&InsideCounts>,
    background_zero: &[u64; PLANES],
) -> (BitMask, BitMask, [bool; PLANES]) {
    let frame = (lspd.width * lspd.height) as u64;
    let inside = inside.filter(|a| a.pixels > 0);
    let pixels = inside.map_or(frame, |a| a.pixels);
    let mut dropped = [false; PLANES];
    let mut temporal_fg = BitMask::new(lspd.width, lspd.height);
    for (c, t) in temporal.iter().enumerate() {
        let count = inside.map_or_else(|| t.count(), |a| a.temporal[c]);
        let defined = frame - background_zero[c];
        dropped[c] = overshoots(count, pixels, limits.limit_percent)
            || defined * 100 < limits.min_defined_percent as u64 * frame;
        if !dropped[c] {
            temporal_fg.or_assign(t);
        }
    }
    let mut fg = temporal_fg.clone();
    fg.or_assign(lspd);
    let settled = dropped.iter().all(|d| !d);
    fg.or_assign(
        net_difference
            .filter(|_| settled)
            .unwrap_or(single_difference),
    );
    (fg, temporal_fg, dropped)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lim(limit_percent: u32, min_defined_percent: u32) -> Overshoot {
        Overshoot {
            limit_percent,
            min_defined_percent,
        }
    }

    /// The planes dropped, with LSPD_k and SD_k empty.
    fn dropped(
        temporal: &[BitMask],
        limits: Overshoot,
        inside: Option<&InsideCounts>,
        background_zero: &[u64; PLANES],
    ) -> [bool; PLANES] {
        let empty = BitMask::new(temporal[0].width, temporal[0].height);
        foreground(
            &empty,
            &empty,
            None,
            temporal,
            limits,
            inside,
            background_zero,
        )
        .2
    }

    #[test]
    fn drops_exactly_the_planes_over_the_limit() {
        // 10×10 = 100 pixels, L = 70: 70 set stays, 71 set is dropped.
        let n = |count: usize| BitMask::from_fn(10, 10, |x, y| y * 10 + x < count);
        let temporal = vec![n(70), n(71), n(0), n(100), n(5)];
        let empty = BitMask::new(10, 10);
        let (fg, fgt, dropped) = foreground(
            &empty,
            &empty,
            None,
            &temporal,
            lim(70, 0),
            None,
            &[0; PLANES],
        );
        assert_eq!(dropped, [false, true, false, true, false]);
        assert_eq!(fgt, n(70));
        assert_eq!(fg, n(70));
    }

    #[test]
    fn foreground_is_the_union() {
        let a = BitMask::from_fn(8, 2, |x, _| x == 0);
        let b = BitMask::from_fn(8, 2, |x, _| x == 7);
        let t = BitMask::from_fn(8, 2, |x, y| x == 3 && y == 1);
        let empty = BitMask::new(8, 2);
        let temporal = vec![
            t.clone(),
            empty.clone(),
            empty.clone(),
            empty.clone(),
            empty,
        ];
        let (fg, _, dropped) = foreground(&a, &b, None, &temporal, lim(70, 0), None, &[0; PLANES]);
        assert_eq!(dropped, [false; 5]);
        assert_eq!(fg.count(), 5);
        assert!(fg.get(0, 1) && fg.get(7, 0) && fg.get(3, 1));
    }

    /// Judged inside the area, a plane covering 80 % of it is dropped although it covers
    /// only 40 % of the frame; an empty area judges the frame.
    #[test]
    fn inside_the_area_the_share_is_of_the_area() {
        let half = BitMask::from_fn(10, 10, |x, _| x < 5);
        let t = BitMask::from_fn(10, 10, |x, y| x < 5 && y < 8);
        let temporal = vec![t.clone(), t.clone(), t.clone(), t.clone(), t];
        let empty = BitMask::new(10, 10);
        let inside = crate::cpu::assessable::inside_counts(&temporal, &half);
        let frame = dropped(&temporal, lim(70, 0), None, &[0; PLANES]);
        let area = dropped(&temporal, lim(70, 0), Some(&inside), &[0; PLANES]);
        assert_eq!((frame, area), ([false; 5], [true; 5]));
        let none = crate::cpu::assessable::inside_counts(&temporal, &empty);
        let fallback = dropped(&temporal, lim(30, 0), Some(&none), &[0; PLANES]);
        assert_eq!(fallback, [true; 5], "40 % of the frame > 30 %");
    }

    /// SD'_k replaces SD_k only once every plane's T_c is in use: before the model is up
    /// SD_k fills the holes the moving net leaves.
    #[test]
    fn the_net_difference_waits_for_the_model() {
        let sd = BitMask::from_fn(8, 2, |x, _| x < 4);
        let net_sd = BitMask::from_fn(8, 2, |x, _| x == 7);
        let empty = BitMask::new(8, 2);
        let full = BitMask::from_fn(8, 2, |_, _| true);
        let flooded = vec![full.clone(), full.clone(), full.clone(), full.clone(), full];
        let (fg, _, dropped) = foreground(
            &empty,
            &sd,
            Some(&net_sd),
            &flooded,
            lim(70, 0),
            None,
            &[0; PLANES],
        );
        assert_eq!((fg, dropped), (sd.clone(), [true; 5]));
        let mut one_up = flooded.clone();
        one_up[2] = empty.clone();
        let (fg, _, _) = foreground(
            &empty,
            &sd,
            Some(&net_sd),
            &one_up,
            lim(70, 0),
            None,
            &[0; PLANES],
        );
        assert_eq!(fg, sd, "one plane in use of five");
        let quiet = vec![empty.clone(); PLANES];
        let (fg, _, _) = foreground(
            &empty,
            &sd,
            Some(&net_sd),
            &quiet,
            lim(70, 0),
            None,
            &[0; PLANES],
        );
        assert_eq!(fg, net_sd);
    }

    #[test]
    fn limit_zero_drops_any_set_plane_and_hundred_none() {
        assert!(overshoots(1, 100, 0) && !overshoots(0, 100, 0));
        assert!(!overshoots(100, 100, 100));
    }

    /// With `min_defined_percent` a plane is dropped while its background is defined for
    /// less than that share of the frame, however little of it T_c marks; exactly at the
    /// share it is kept, and 0 drops nothing for it.
    #[test]
    fn a_plane_whose_background_is_mostly_undefined_is_dropped() {
        let empty = BitMask::new(10, 10);
        let temporal = vec![empty.clone(); PLANES];
        // B_c = 0 at 51, 50, 0, 100 and 49 of the 100 pixels.
        let zero = [51, 50, 0, 100, 49];
        let got = dropped(&temporal, lim(70, 50), None, &zero);
        assert_eq!(got, [true, false, false, true, false]);
        let got = dropped(&temporal, lim(70, 0), None, &zero);
        assert_eq!(got, [false; PLANES]);
        // The overshoot still drops on its own.
        let full = BitMask::from_fn(10, 10, |_, _| true);
        let got = dropped(&vec![full; PLANES], lim(70, 50), None, &[0; PLANES]);
        assert_eq!(got, [true; PLANES]);
    }
}
