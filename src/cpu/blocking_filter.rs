//! The TMCSU blocking filter (METHOD.md step 6; thesis Fig. 3.13 unit 2, Table 4.11):
//! F_k = close₃( close₀(FG^T_{k−1}) ∪ close₃(SD_k) ∪ close₁(LSPD_k) ), radii from the config.
//! Pixels under F_k = 1 are kept out of the background update.

use crate::config::TmcsuConfig;
use crate::cpu::morphology::close;
use crate::frame::BitMask;

/// F_k from the previous temporal foreground, this frame's motion and sharpness.
pub fn blocking_filter(
    previous_temporal_fg: &BitMask,
    single_difference: &BitMask,
    lspd: &BitMask,
    cfg: &TmcsuConfig,
) -> BitMask {
    let mut union = close(previous_temporal_fg, cfg.close_previous_fg);
    union.or_assign(&close(single_difference, cfg.close_sd));
    union.or_assign(&close(lspd, cfg.close_lspd));
    close(&union, cfg.close_blocking)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Config;

    #[test]
    fn union_of_closed_inputs_then_closed() {
        let cfg = Config::default().tmcsu;
        let (w, h) = (40, 20);
        let empty = BitMask::new(w, h);
        // Two SD bars with a 3 px gap: close₃ bridges it.
        let sd = BitMask::from_fn(w, h, |x, y| (5..16).contains(&y) && (x <= 10 || x >= 14));
        let f = blocking_filter(&empty, &sd, &empty, &cfg);
        assert!((10..=14).all(|x| f.get(x, 10)));
        // Each input alone reaches F.
        let lone = BitMask::from_fn(w, h, |x, y| (x, y) == (30, 5));
        assert!(blocking_filter(&lone, &empty, &empty, &cfg).get(30, 5));
        assert!(blocking_filter(&empty, &empty, &lone, &cfg).get(30, 5));
        assert_eq!(blocking_filter(&empty, &empty, &empty, &cfg).count(), 0);
    }
}
