//! Step 3, LSPD — the local sharpness point detector (METHOD.md; thesis 3.6, 4.3, Table 4.1).
//! Per filtered plane: S = I − G⊗I (the same 3×3 Gaussian as step 2), DDT with the LSPD
//! thresholds (pinned default 6/6), then the binary median (pinned 5 of 9). The five planes are
//! ORed into LSPD_k. On the GPU the sharpness masks are made in `pixel_masks` (with the
//! other per-pixel masks of the frame) and `lspd.wgsl` is [`median_or`].

use crate::config::{GaussConfig, LspdConfig};
use crate::cpu::{ddt::ddt, gauss::gauss, morphology::binary_median};
use crate::frame::{BitMask, Plane};

/// One plane's sharpness mask: S = I − G⊗I, DDT (before the median).
pub fn sharp_mask(filtered: &Plane, t: crate::config::Ddt, gauss_w: &GaussConfig) -> BitMask {
    let blurred = gauss(filtered, gauss_w);
    BitMask::from_fn(filtered.width, filtered.height, |x, y| {
        ddt(filtered.get(x, y) as i32 - blurred.get(x, y) as i32, t)
    })
}

/// LSPD of one plane.
pub fn lspd_plane(
    filtered: &Plane,
    t: crate::config::Ddt,
    gauss_w: &GaussConfig,
    size: u32,
) -> BitMask {
    binary_median(&sharp_mask(filtered, t, gauss_w), size)
}

/// LSPD_k from the five sharpness masks: each one's binary median, ORed (the GPU's
/// `median_or`; the masks come from `pixel_masks`).
pub fn median_or(sharp: &[BitMask], size: u32) -> BitMask {
    let mut out = BitMask::new(sharp[0].width, sharp[0].height);
    for mask in sharp {
        out.or_assign(&binary_median(mask, size));
    }
    out
}

/// LSPD_k: the OR over the five filtered planes.
pub fn lspd(filtered: &[Plane], cfg: &LspdConfig, gauss_w: &GaussConfig) -> BitMask {
    let sharp: Vec<BitMask> = filtered
        .iter()
        .zip(cfg.thresholds.as_array())
        .map(|(plane, t)| sharp_mask(plane, t, gauss_w))
        .collect();
    median_or(&sharp, cfg.median_size)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Config;

    #[test]
    fn flat_planes_have_no_sharp_points() {
        let cfg = Config::default();
        let planes: Vec<Plane> = (0..5)
            .map(|c| Plane::from_vec(9, 9, vec![c * 40; 81]))
            .collect();
        assert_eq!(lspd(&planes, &cfg.lspd, &cfg.gauss).count(), 0);
    }

    #[test]
    fn a_thread_edge_is_sharp_and_isolated_noise_is_not() {
        let cfg = Config::default();
        // A vertical bright line 2 px wide: S is strongly positive on it and negative beside it.
        let mut p = Plane::from_vec(12, 12, vec![50; 144]);
        for y in 0..12 {
            p.set(5, y, 200);
            p.set(6, y, 200);
        }
        let m = lspd_plane(&p, cfg.lspd.thresholds.r, &cfg.gauss, 3);
        assert!((0..12).all(|y| m.get(5, y) && m.get(6, y)));
        assert!(!m.get(0, 5) && !m.get(11, 5));
        // One noisy pixel: sharp by itself, removed by the median.
        let mut q = Plane::from_vec(12, 12, vec![50; 144]);
        q.set(6, 6, 90);
        assert_eq!(
            lspd_plane(&q, cfg.lspd.thresholds.r, &cfg.gauss, 3).count(),
            0
        );
    }

    #[test]
    fn planes_are_ored() {
        let cfg = Config::default();
        let mut planes: Vec<Plane> = (0..5)
            .map(|_| Plane::from_vec(10, 10, vec![50; 100]))
            .collect();
        for y in 0..10 {
            planes[3].set(2, y, 250);
            planes[3].set(3, y, 250);
        }
        let single = lspd_plane(&planes[3], cfg.lspd.thresholds.s, &cfg.gauss, 3);
        assert!(single.count() > 0);
        assert_eq!(lspd(&planes, &cfg.lspd, &cfg.gauss), single);
    }
}
