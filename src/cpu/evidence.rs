//! Damage evidence in net coordinates (issue 9, "confirmed damage"; thesis 6.4: keep a point
//! only if it "appeared at the same relative position over several previous frames").
//!
//! The evidence map E_k holds, per pixel, the last `window` accepted frames' damage at the
//! *net position* now seen there: bit 0 is damage_k, bit j is damage_(k−j) carried along with
//! the net motion. With the motion (dx, dy) from frame k−1 to k (a net point at (x, y) in k−1
//! is at (x + dx, y + dy) in k):
//!
//! ```text
//! E_k(x, y) = ((E_(k−1)(x − dx, y − dy) << 1) | damage_k(x, y)) & (2^window − 1)
//! ```
//!
//! where a source outside the frame contributes 0 (net that just came into view has no
//! history). When the motion is lost (no previous frame, view covered) the history restarts:
//! E_k = damage_k. Integer-only; `shaders/evidence.wgsl` computes the same bytes, reading the
//! motion from the counts the net motion stage left on the device.
//!
//! What a region does with its evidence (the confirmation rule, tracks, sites) is per-region
//! bookkeeping in [`crate::sites`].

use crate::contract::NetMotion;
use crate::frame::{BitMask, Plane};

/// Longest evidence window: one byte per pixel.
pub const MAX_WINDOW: u32 = 8;

/// The uniforms of `shaders/evidence.wgsl` beyond the frame's size.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EvidenceParams {
    /// Frames of history kept, 1..=[`MAX_WINDOW`].
    pub window: u32,
}

/// E_k from damage_k and E_(k−1), in the shader's binding order (params, damage and the gate
/// — masks on the device —, the net motion from the previous accepted frame to this one —
/// the counts —, previous). Damage counts only where the gate (the assessable area, issue
/// 13) is set, when there is one. Lost motion (or the first frame) restarts the history.
pub fn evidence(
    p: &EvidenceParams,
    damage: &BitMask,
    gate: Option<&BitMask>,
    motion: &NetMotion,
    previous: &Plane,
) -> Plane {
    let (w, h) = (damage.width, damage.height);
    assert_eq!((previous.width, previous.height), (w, h));
    assert!((1..=MAX_WINDOW).contains(&p.window));
    let keep = ((1u32 << p.window) - 1) as u8;
    let mut out = Plane::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let (sx, sy) = (x as i64 - motion.dx as i64, y as i64 - motion.dy as i64);
            let inside = sx >= 0 && sy >= 0 && (sx as usize) < w && (sy as usize) < h;
            let old = if !motion.lost && inside {
                previous.get(sx as usize, sy as usize)
            } else {
                0
            };
            let d = damage.get(x, y) && gate.is_none_or(|g| g.get(x, y));
            let v = ((old << 1) | d as u8) & keep;
            out.set(x, y, v);
        }
    }
    out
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
        }
    }

    fn params(window: u32) -> EvidenceParams {
        EvidenceParams { window }
    }

    #[test]
    fn history_follows_the_net() {
        // A net point damaged in three frames while the net moves (2, 1) per frame keeps
        // its three bits at the point's new position.
        let (w, h) = (12, 8);
        let mut e = Plane::new(w, h);
        for k in 0..3 {
            let d = BitMask::from_fn(w, h, |x, y| (x, y) == (2 + 2 * k, 1 + k));
            e = evidence(&params(4), &d, None, &moved(2, 1), &e);
        }
        assert_eq!(e.get(6, 3), 0b111);
        assert_eq!(e.data.iter().filter(|&&v| v != 0).count(), 1);
    }

    #[test]
    fn window_limits_the_history_and_lost_restarts_it() {
        let (w, h) = (5, 3);
        let d = BitMask::from_fn(w, h, |x, _| x == 1);
        let mut e = Plane::new(w, h);
        for _ in 0..6 {
            e = evidence(&params(3), &d, None, &moved(0, 0), &e);
        }
        assert_eq!(e.get(1, 0), 0b111);
        let none = BitMask::new(w, h);
        e = evidence(&params(3), &none, None, &moved(0, 0), &e);
        assert_eq!(e.get(1, 1), 0b110);
        let lost = NetMotion::LOST;
        assert_eq!(evidence(&params(3), &d, None, &lost, &e).get(1, 1), 1);
        assert_eq!(
            evidence(&params(3), &none, None, &lost, &e).data,
            vec![0; w * h]
        );
    }

    #[test]
    fn net_entering_the_view_has_no_history() {
        let (w, h) = (6, 4);
        let full = Plane::from_vec(w, h, vec![1; w * h]);
        let none = BitMask::new(w, h);
        let e = evidence(&params(8), &none, None, &moved(-2, 1), &full);
        for y in 0..h {
            for x in 0..w {
                let seen_before = x < w - 2 && y >= 1;
                assert_eq!(e.get(x, y), if seen_before { 2 } else { 0 }, "({x},{y})");
            }
        }
    }
}
