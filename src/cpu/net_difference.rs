//! Single differencing in net coordinates (beyond the thesis, its 6.4): SD'_k, the frame
//! difference against the previous accepted frame *moved with the measured net motion*, which
//! `single_difference.follow_net` puts in FG_k in place of SD_k once the thesis's model is up
//! (`cpu::foreground`).
//!
//! The thesis's SD_k (step 4) marks what moved between two frames of a still camera: a fish.
//! On a moving ROV the net itself moves across the pixels, and SD_k marks every thread's
//! edges and the holes they pass over: in a pan of 40 px a frame at 640×360 it covers about
//! three quarters of the frame, half of every tear's pixels among them, and the tear no
//! longer holds the disc. With the net's motion (dx, dy) from frame k−1 to k (a net point at
//! (x, y) in k−1 is at (x + dx, y + dy) in k, as for the evidence map):
//!
//! ```text
//! SD'_k(x, y) = OR over the planes c of DDT(I_k,c(x, y) − I_(k−1),c(x − dx, y − dy))
//! ```
//!
//! with step 4's thresholds, a source outside the frame giving 0 (the net just come into view
//! has no previous frame). The net and the water seen through a tear cancel; what moves
//! relative to the net (a fish, drifting debris) remains. When the motion is lost (the first
//! frame, a covered view, `motion.enabled` off) the shift is (0, 0) and SD'_k = SD_k.
//! Integer-only; `shaders/net_difference.wgsl` computes the same mask in the foreground pass,
//! reading the motion from the counts the net motion stage left on the device.

use crate::config::PlaneThresholds;
use crate::contract::NetMotion;
use crate::cpu::ddt::ddt;
use crate::frame::{BitMask, Plane};

/// SD'_k in the shader's binding order: I_k, I_(k−1) (empty before the first accepted frame),
/// SD_k (the masks), the net motion from k−1 to k (the counts), the thresholds (uniforms).
pub fn net_difference(
    current: &[Plane],
    previous: &[Plane],
    single_difference: &BitMask,
    motion: &NetMotion,
    thresholds: &PlaneThresholds,
) -> BitMask {
    if motion.lost || previous.is_empty() {
        return single_difference.clone();
    }
    let (w, h) = (current[0].width, current[0].height);
    let t = thresholds.as_array();
    BitMask::from_fn(w, h, |x, y| {
        let (sx, sy) = (x as i64 - motion.dx as i64, y as i64 - motion.dy as i64);
        if sx < 0 || sy < 0 || sx >= w as i64 || sy >= h as i64 {
            return false;
        }
        (0..current.len()).any(|c| {
            let before = previous[c].get(sx as usize, sy as usize) as i32;
            ddt(current[c].get(x, y) as i32 - before, t[c])
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cpu::single_difference::single_difference;
    use crate::Config;

    /// Five planes of a texture that moves with the net: the value at (x, y) depends on the
    /// net position (x − ox, y − oy).
    fn net(w: usize, h: usize, ox: i64, oy: i64) -> Vec<Plane> {
        (0..5)
            .map(|c| {
                let mut p = Plane::new(w, h);
                for y in 0..h {
                    for x in 0..w {
                        let (u, v) = (x as i64 - ox, y as i64 - oy);
                        let thread = u.rem_euclid(9) < 3 || v.rem_euclid(9) < 3;
                        p.set(x, y, if thread { 200 - 10 * c as u8 } else { 30 });
                    }
                }
                p
            })
            .collect()
    }

    fn moved(dx: i32, dy: i32) -> NetMotion {
        NetMotion {
            dx,
            dy,
            confidence: 900,
            lost: false,
            ..Default::default()
        }
    }

    #[test]
    fn the_net_cancels_and_what_moves_on_it_remains() {
        let t = Config::default().single_difference.thresholds;
        let (w, h) = (40, 30);
        let before = net(w, h, 0, 0);
        let mut now = net(w, h, 5, -2);
        let sd = single_difference(&now, &before, &t);
        assert!(sd.count() > 200, "the moving net fills SD_k");
        let d = net_difference(&now, &before, &sd, &moved(5, -2), &t);
        assert_eq!(d.count(), 0, "moved with the net, nothing differs");
        // A bright 4×4 object that is not on the net.
        for y in 10..14 {
            for x in 20..24 {
                for p in now.iter_mut() {
                    p.set(x, y, 255);
                }
            }
        }
        let sd = single_difference(&now, &before, &t);
        let d = net_difference(&now, &before, &sd, &moved(5, -2), &t);
        assert!(
            d.count() > 0
                && (0..h).all(|y| (0..w).all(|x| !d.get(x, y)
                    || sd.get(x, y)
                    || (20..24).contains(&x) && (10..14).contains(&y)))
        );
        assert!((20..24).any(|x| d.get(x, 12)));
        // The strip that came into view (x < 5, y ≥ h − 2) has no source: 0.
        assert!((0..h).all(|y| (0..5).all(|x| !d.get(x, y))));
        assert!((0..w).all(|x| !d.get(x, h - 1)));
    }

    #[test]
    fn lost_motion_or_no_previous_frame_is_sd() {
        let t = Config::default().single_difference.thresholds;
        let (before, now) = (net(24, 16, 0, 0), net(24, 16, 3, 0));
        let sd = single_difference(&now, &before, &t);
        assert_eq!(net_difference(&now, &before, &sd, &NetMotion::LOST, &t), sd);
        let none = BitMask::new(24, 16);
        assert_eq!(net_difference(&now, &[], &none, &moved(3, 0), &t), none);
        // A zero motion is SD_k itself.
        assert_eq!(net_difference(&now, &before, &sd, &moved(0, 0), &t), sd);
    }
}
