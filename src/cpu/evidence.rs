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
//! history). With the net's roll and zoom measured (`motion.similarity`: M, centre c,
//! [`crate::contract::NetMotion`]) the source is the net point that moved to (x, y), to first
//! order in M:
//!
//! ```text
//! (x', y') = (x − dx, y − dy),  (u, v) = (x', y') − c
//! source = (x' − ⌊(scale·u − rotation·v + 2^15) / 2^16⌋, y' − ⌊(rotation·u + scale·v + 2^15) / 2^16⌋)
//! ```
//!
//! (M = 0: the translation exactly). Carried by the translation alone, a tear 200 px from the
//! centre of a view that rolls 1° a frame drifts 3.5 px a frame across its own evidence, and
//! the confirmation, which asks for a footprint that stays put, waits for the roll to turn.
//!
//! When the motion is lost (no previous frame, view covered) the history restarts:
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
    /// The centre c of the motion's rotation and scale
    /// ([`crate::cpu::net_motion::similarity_centre`]).
    pub centre: (i32, i32),
}

impl EvidenceParams {
    /// For a frame of `width`×`height`.
    pub fn new(window: u32, width: usize, height: usize) -> Self {
        Self {
            window,
            centre: crate::cpu::net_motion::similarity_centre(width, height),
        }
    }
}

/// The pixel of E_(k−1) whose net point `motion` moved to (x, y) (module docs).
pub fn source(p: &EvidenceParams, motion: &NetMotion, x: i32, y: i32) -> (i32, i32) {
    let (x1, y1) = (x - motion.dx, y - motion.dy);
    let (u, v) = (x1 - p.centre.0, y1 - p.centre.1);
    let (m, r) = (motion.scale, motion.rotation);
    (
        x1 - ((m * u - r * v + (1 << 15)) >> 16),
        y1 - ((r * u + m * v + (1 << 15)) >> 16),
    )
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
            let (sx, sy) = source(p, motion, x as i32, y as i32);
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
            ..NetMotion::default()
        }
    }

    fn params(window: u32) -> EvidenceParams {
        EvidenceParams {
            window,
            centre: (0, 0),
        }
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

    /// A damage blob on a net that rolls 1° a frame about the centre, 150 px out: carried
    /// with the rotation its point keeps all its frames; by the translation alone it does not.
    #[test]
    fn history_follows_a_rolling_net() {
        let (w, h) = (320, 200);
        let c = (160, 100);
        let theta = 1f64.to_radians();
        let rolled = NetMotion {
            rotation: (theta * 65536.0).round() as i32,
            ..moved(0, 0)
        };
        let blob = |k: i32| {
            let a = theta * k as f64;
            let (bx, by) = (c.0 as f64 + 150.0 * a.cos(), c.1 as f64 + 150.0 * a.sin());
            BitMask::from_fn(w, h, |x, y| {
                (x as f64 - bx).powi(2) + (y as f64 - by).powi(2) <= 9.0
            })
        };
        let p = EvidenceParams {
            window: 8,
            centre: c,
        };
        let (mut with, mut without) = (Plane::new(w, h), Plane::new(w, h));
        for k in 0..6 {
            with = evidence(&p, &blob(k), None, &rolled, &with);
            without = evidence(&p, &blob(k), None, &moved(0, 0), &without);
        }
        let a = theta * 5.0;
        let (x, y) = (
            (c.0 as f64 + 150.0 * a.cos()).round() as usize,
            (c.1 as f64 + 150.0 * a.sin()).round() as usize,
        );
        assert_eq!(with.get(x, y), 0b111111);
        assert!(
            without.get(x, y).count_ones() < 4,
            "{:b}",
            without.get(x, y)
        );
    }

    /// `source` inverts the similarity it carries by to a pixel over a frame, for roll and
    /// zoom well past the side windows' reach (up to 3° and 5 % a frame) and shifts up to
    /// 40 px.
    #[test]
    fn the_source_inverts_the_motion() {
        let c = (320, 180);
        let p = EvidenceParams {
            window: 4,
            centre: c,
        };
        for (scale, rotation, dx, dy) in [
            (0.0, 3f64.to_radians(), 0, 0),
            (0.05, 0.0, 17, -5),
            (-0.04, -2f64.to_radians(), -40, 33),
        ] {
            let m = NetMotion {
                scale: (scale * 65536.0) as i32,
                rotation: (rotation * 65536.0) as i32,
                ..moved(dx, dy)
            };
            for y in (0..360).step_by(23) {
                for x in (0..640).step_by(29) {
                    let (u, v) = ((x - c.0) as f64, (y - c.1) as f64);
                    let q = (
                        x as f64 + dx as f64 + scale * u - rotation * v,
                        y as f64 + dy as f64 + rotation * u + scale * v,
                    );
                    let (sx, sy) = source(&p, &m, q.0.round() as i32, q.1.round() as i32);
                    assert!(
                        (sx - x).abs() <= 1 && (sy - y).abs() <= 1,
                        "{m:?} ({x},{y}) -> ({sx},{sy})"
                    );
                }
            }
        }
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
