//! Step 2, noise reduction (METHOD.md; thesis 3.3, 4.2): the pinned 3×3 integer Gaussian
//! (σ = 3), weights corner/edge/centre = 110/116/120 summing to 1024,
//! out = (Σ w·I + 512) >> 10, with replicated borders. LSPD (step 3) reuses it.

use crate::config::GaussConfig;
use crate::frame::Plane;

/// The 3×3 Gaussian of one plane.
pub fn gauss(input: &Plane, weights: &GaussConfig) -> Plane {
    let mut out = Plane::new(input.width, input.height);
    for y in 0..input.height as isize {
        for x in 0..input.width as isize {
            let mut sum = 0u32;
            for dy in -1..=1isize {
                for dx in -1..=1isize {
                    let w = match dx.abs() + dy.abs() {
                        0 => weights.centre,
                        1 => weights.edge,
                        _ => weights.corner,
                    };
                    sum += w * input.get_clamped(x + dx, y + dy) as u32;
                }
            }
            out.set(x as usize, y as usize, ((sum + 512) >> 10) as u8);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Config;

    fn weights() -> GaussConfig {
        Config::default().gauss
    }

    #[test]
    fn flat_plane_is_unchanged() {
        for v in [0u8, 1, 77, 255] {
            let p = Plane::from_vec(4, 3, vec![v; 12]);
            assert_eq!(gauss(&p, &weights()).data, p.data);
        }
    }

    #[test]
    fn impulse_spreads_the_weights() {
        // A 255 impulse in the middle of a 3×3 zero plane: each output is (255·w + 512) >> 10.
        let mut p = Plane::new(3, 3);
        p.set(1, 1, 255);
        let g = gauss(&p, &weights());
        assert_eq!(g.get(1, 1), ((255 * 120 + 512) >> 10) as u8); // 30
        assert_eq!(g.get(1, 0), ((255 * 116 + 512) >> 10) as u8); // 29
        assert_eq!(g.get(0, 0), ((255 * 110 + 512) >> 10) as u8); // 27
    }

    #[test]
    fn borders_replicate() {
        // 1×1: every tap reads the one pixel, so the output equals it.
        let p = Plane::from_vec(1, 1, vec![200]);
        assert_eq!(gauss(&p, &weights()).data, vec![200]);
        // A left column of 255 in a 2-wide plane: at x = 0 the clamped left taps read 255 too.
        let p = Plane::from_vec(2, 1, vec![255, 0]);
        let g = gauss(&p, &weights());
        // x = 0: left column (3 taps, clamped, 2·110 + 116) + centre column (2·116 + 120) = 688·255.
        assert_eq!(g.get(0, 0), ((688 * 255 + 512) >> 10) as u8);
        assert_eq!(g.get(1, 0), ((336 * 255 + 512) >> 10) as u8);
    }
}
