//! Step 5, double direct thresholding (METHOD.md; thesis 3.4, Eq. 3.2): for a signed value f
//! and magnitudes T_L, T_U ≥ 0, set if (T_L > 0 and f ≤ −T_L) or (T_U > 0 and f ≥ T_U).
//! A threshold of 0 switches its side off (**pinned**). Used by LSPD, single differencing and
//! background subtraction; it has no shader of its own (each shader inlines it).

use crate::config::Ddt;

#[inline]
pub fn ddt(f: i32, t: Ddt) -> bool {
    (t.lower > 0 && f <= -(t.lower as i32)) || (t.upper > 0 && f >= t.upper as i32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_and_around_both_thresholds() {
        let t = Ddt::new(50, 10);
        assert!(ddt(-50, t) && ddt(-51, t) && ddt(-255, t));
        assert!(!ddt(-49, t));
        assert!(ddt(10, t) && ddt(11, t) && ddt(255, t));
        assert!(!ddt(9, t) && !ddt(0, t));
    }

    #[test]
    fn zero_switches_a_side_off() {
        let upper_only = Ddt::new(0, 5);
        assert!(!ddt(0, upper_only) && !ddt(-255, upper_only) && ddt(5, upper_only));
        let lower_only = Ddt::new(5, 0);
        assert!(!ddt(0, lower_only) && !ddt(255, lower_only) && ddt(-5, lower_only));
        let off = Ddt::new(0, 0);
        assert!((-255..=255).all(|f| !ddt(f, off)));
    }

    #[test]
    fn threshold_one_sets_every_nonzero() {
        let t = Ddt::new(1, 1);
        assert!(!ddt(0, t) && ddt(1, t) && ddt(-1, t));
    }
}
