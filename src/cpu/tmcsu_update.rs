//! The TMCSU selective background update (METHOD.md step 6; thesis 3.7.1, Eq. 3.6,
//! Tables 4.11, 4.13), one plane at a time.
//!
//! On update frames (k mod m = 0, decided by the caller) the sample
//! X(p) = I_k(p) where F_k(p) = 0, B(p) where F_k(p) = 1 is pushed into an expanding FIFO
//! buffer of at most n samples (blocked pixels never bring foreground in; while B is undefined
//! they bring 0). Then every unblocked pixel takes the median of its buffered samples plus w_b
//! copies of its old B; blocked pixels keep B. An even count takes the lower middle
//! (**pinned**).
//!
//! Beyond the thesis (its 6.4; `[background]`, off by default):
//! - **Motion-aware update.** The thesis proposes to block the update only while the ROV is
//!   still. While the net moves across the pixels, the buffered samples see it at different
//!   places, so their median is the water behind it without any blocking; on a dense net the
//!   blocking filter (LSPD, SD) instead blocks almost every pixel and B never comes up. So an
//!   update frame samples without the blocking filter when the net's measured displacement
//!   since the last update frame ([`BackgroundState::moving`]: the sum of the accepted frames'
//!   net motion, lost frames counting 0) is at least `unblock_motion_percent` of a mesh pitch.
//! - **The shortest half while moving** (`shortest_half`). Unblocked, the samples of a
//!   pixel are the water and the threads at different places of the net, and after the
//!   blur the threads and their edges spread over a range of values on one side of the
//!   water: on a dense net the median then leans to them (B̃ between the water and the
//!   threads, and the water through the meshes and tears is marked by T_c). The middle of the
//!   shortest window holding a majority of the sorted samples ([`shortest_half`], the
//!   "shorth") is the water's tight cluster whichever side the threads are on.
//! - **Reset after persistent overshoot.** The thesis drops an overshooting T_c; when B_c is
//!   wrong (a scene or light change, a model built while blocked) it stays dropped for good.
//!   Once T_c was dropped in `reset_after` consecutive accepted frames and the plane's buffer
//!   is full (the model had its n samples), the next update frame resets the plane: B_c = 0 (undefined) and its buffer emptied, so it comes up again from
//!   the samples that follow.
//!
//! On the device the state ([`BackgroundState`]) lives in kept counts slots, updated for
//! each accepted frame by `background_state.wgsl`'s `background_step`, which the next
//! frame's frame_error `main` takes.

use std::collections::VecDeque;

use crate::config::BackgroundConfig;
use crate::contract::NetMotion;
use crate::frame::{BitMask, Plane, PLANES};

/// The expanding FIFO buffer of one plane: grows to `capacity` samples, then drops the oldest.
#[derive(Clone, Debug)]
pub struct SampleBuffer {
    capacity: usize,
    samples: VecDeque<Plane>,
}

impl SampleBuffer {
    pub fn new(capacity: usize) -> Self {
        Self {
            capacity,
            samples: VecDeque::with_capacity(capacity),
        }
    }

    pub fn len(&self) -> usize {
        self.samples.len()
    }

    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    pub fn push(&mut self, sample: Plane) {
        if self.samples.len() == self.capacity {
            self.samples.pop_front();
        }
        self.samples.push_back(sample);
    }

    pub fn samples(&self) -> impl Iterator<Item = &Plane> {
        self.samples.iter()
    }

    /// Empties the buffer (a reset).
    pub fn clear(&mut self) {
        self.samples.clear();
    }
}

/// Largest accumulated displacement kept, pixels each way (beyond it the net surely moved;
/// it keeps the squared distance in a u32 and each component in an i16 on the device).
pub const MAX_ACCUMULATED: i32 = 400;

/// Most consecutive dropped frames counted (the device keeps the count in 16 bits).
pub const MAX_STREAK: u32 = 0xffff;

/// The displacement that unblocks, hundredths of a pixel: `percent` of a mesh pitch given in
/// 1/16 px (rounded down).
pub fn unblock_hundredths(percent: u32, pitch16: u32) -> u32 {
    percent * pitch16 / 16
}

/// What the motion-aware update and the reset keep between accepted frames.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BackgroundState {
    /// The net's displacement summed over the accepted frames since the last update frame.
    pub accumulated: (i32, i32),
    /// Per plane, the consecutive accepted frames (up to this one) T_c was dropped.
    pub streak: [u32; PLANES],
}

/// A frame's net motion as the accumulation counts it: lost motion is no motion.
fn counted(motion: &NetMotion) -> (i32, i32) {
    if motion.lost {
        (0, 0)
    } else {
        (motion.dx, motion.dy)
    }
}

fn accumulate(a: (i32, i32), m: (i32, i32)) -> (i32, i32) {
    let c = |v: i32| v.clamp(-MAX_ACCUMULATED, MAX_ACCUMULATED);
    (c(a.0 + m.0), c(a.1 + m.1))
}

impl BackgroundState {
    /// Whether the net moved enough since the last update frame, this frame's motion included:
    /// |d|·100 ≥ `threshold_hundredths` (= percent · pitch), compared squared.
    pub fn moving(&self, motion: &NetMotion, threshold_hundredths: u32) -> bool {
        let (x, y) = accumulate(self.accumulated, counted(motion));
        (x * x + y * y) as u32 * 10_000 >= threshold_hundredths * threshold_hundredths
    }

    /// Which planes this update frame resets: T_c dropped `reset_after` frames in a row
    /// while the plane's buffer is full (`buffered` samples since its last reset, of
    /// `capacity`), so a model that is still coming up is never reset.
    pub fn resets(
        &self,
        cfg: &BackgroundConfig,
        buffered: [usize; PLANES],
        capacity: usize,
    ) -> [bool; PLANES] {
        std::array::from_fn(|c| {
            cfg.reset_after > 0 && self.streak[c] >= cfg.reset_after && buffered[c] >= capacity
        })
    }

    /// The end of an accepted frame: the displacement restarts after an update frame, else
    /// adds this frame's; each plane's streak counts this frame's drop (from 0 after a reset).
    pub fn end_frame(
        &mut self,
        update: bool,
        motion: &NetMotion,
        dropped: &[bool; PLANES],
        reset: &[bool; PLANES],
    ) {
        self.accumulated = if update {
            (0, 0)
        } else {
            accumulate(self.accumulated, counted(motion))
        };
        for c in 0..PLANES {
            let before = if reset[c] { 0 } else { self.streak[c] };
            self.streak[c] = if dropped[c] {
                (before + 1).min(MAX_STREAK)
            } else {
                0
            };
        }
    }
}

/// Lower median: the element at (len − 1) / 2 of the sorted values.
pub fn lower_median(values: &mut [u8]) -> u8 {
    values.sort_unstable();
    values[(values.len() - 1) / 2]
}

/// The middle of the shortest half: of the sorted values, the first window of
/// ⌊len/2⌋ + 1 consecutive ones (a majority) with the smallest range, and its lower middle
/// element.
pub fn shortest_half(values: &mut [u8]) -> u8 {
    values.sort_unstable();
    let h = values.len() / 2 + 1;
    let mut best = 0;
    for i in 1..=values.len() - h {
        if values[i + h - 1] - values[i] < values[best + h - 1] - values[best] {
            best = i;
        }
    }
    values[best + (h - 1) / 2]
}

/// One update of one plane's background (call only when k mod m = 0); `blocking` is `None`
/// when the motion-aware update samples unblocked, and then `shortest_half` takes
/// [`shortest_half`] in place of the median.
pub fn tmcsu_update(
    filtered: &Plane,
    blocking: Option<&BitMask>,
    buffer: &mut SampleBuffer,
    background: &mut Plane,
    preservation: u32,
    shortest_half: bool,
) {
    let estimate = if shortest_half && blocking.is_none() {
        self::shortest_half
    } else {
        lower_median
    };
    let (w, h) = (filtered.width, filtered.height);
    let blocked = |x, y| blocking.is_some_and(|b| b.get(x, y));
    let mut sample = Plane::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let v = if blocked(x, y) {
                background.get(x, y)
            } else {
                filtered.get(x, y)
            };
            sample.set(x, y, v);
        }
    }
    buffer.push(sample);
    let mut values = Vec::with_capacity(buffer.len() + preservation as usize);
    for y in 0..h {
        for x in 0..w {
            if blocked(x, y) {
                continue;
            }
            values.clear();
            values.extend(buffer.samples().map(|s| s.get(x, y)));
            values.extend(std::iter::repeat_n(
                background.get(x, y),
                preservation as usize,
            ));
            background.set(x, y, estimate(&mut values));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(v: u8) -> Plane {
        Plane::from_vec(2, 1, vec![v; 2])
    }

    /// Threads darker than the water (118–122), spread by the blur: the median leans to them
    /// (119, the water's low end), the shortest half is inside the water's cluster; with them
    /// brighter the same from the other side; the first window on a tie; one and two samples.
    #[test]
    fn shortest_half_is_the_water_cluster_on_either_side() {
        let mut dark = [40, 70, 95, 118, 120, 120, 121, 122, 119, 121];
        assert_eq!(lower_median(&mut dark.clone()), 119);
        assert_eq!(shortest_half(&mut dark), 120);
        let mut bright = [200, 170, 145, 122, 120, 120, 119, 118, 121, 119];
        assert_eq!(lower_median(&mut bright.clone()), 120);
        assert_eq!(shortest_half(&mut bright), 119);
        // Windows of 3 with ranges 3, 3 and 2: the last, [4, 5, 6].
        assert_eq!(shortest_half(&mut [1, 2, 4, 5, 6]), 5);
        // [10, 12] and [12, 14] tie at 2: the first, its lower middle.
        assert_eq!(shortest_half(&mut [10, 12, 14]), 10);
        assert_eq!(shortest_half(&mut [7]), 7);
        assert_eq!(shortest_half(&mut [9, 3]), 3);
    }

    /// Against the definition over all multisets of small values and lengths 1..=6.
    #[test]
    fn shortest_half_matches_its_definition() {
        fn definition(v: &[u8]) -> u8 {
            let mut s = v.to_vec();
            s.sort();
            let h = s.len() / 2 + 1;
            let range = |i: usize| s[i + h - 1] - s[i];
            let min = (0..=s.len() - h).map(range).min().unwrap();
            let first = (0..=s.len() - h).find(|&i| range(i) == min).unwrap();
            s[first + (h - 1) / 2]
        }
        for len in 1..=6u32 {
            for code in 0..5u32.pow(len) {
                let v: Vec<u8> = (0..len)
                    .map(|i| (code / 5u32.pow(i) % 5 * 3) as u8)
                    .collect();
                assert_eq!(shortest_half(&mut v.clone()), definition(&v), "{v:?}");
            }
        }
    }

    #[test]
    fn lower_median_of_even_counts() {
        assert_eq!(lower_median(&mut [4, 1, 3, 2]), 2);
        assert_eq!(lower_median(&mut [9, 7]), 7);
        assert_eq!(lower_median(&mut [5, 1, 3]), 3);
        assert_eq!(lower_median(&mut [8]), 8);
    }

    #[test]
    fn expanding_fifo_first_nth_and_overflow() {
        let mut b = SampleBuffer::new(3);
        assert!(b.is_empty());
        b.push(flat(1));
        assert_eq!(b.len(), 1);
        b.push(flat(2));
        b.push(flat(3));
        assert_eq!(b.len(), 3);
        b.push(flat(4)); // n+1-th sample drops the oldest.
        assert_eq!(b.len(), 3);
        let v: Vec<u8> = b.samples().map(|s| s.get(0, 0)).collect();
        assert_eq!(v, vec![2, 3, 4]);
    }

    #[test]
    fn first_updates_with_undefined_background() {
        // w_b = 2 copies of B = 0 dominate until enough samples arrive:
        // {100,0,0} → 0; {100,100,0,0} → lower middle 0; {100,100,100,0,0} → 100.
        let no_block = BitMask::new(2, 1);
        let mut buf = SampleBuffer::new(10);
        let mut bg = Plane::new(2, 1);
        for expect in [0, 0, 100] {
            tmcsu_update(&flat(100), Some(&no_block), &mut buf, &mut bg, 2, false);
            assert_eq!(bg.get(0, 0), expect);
        }
    }

    #[test]
    fn blocked_pixels_keep_and_push_background() {
        let mut buf = SampleBuffer::new(10);
        let mut bg = flat(40);
        let block = BitMask::from_fn(2, 1, |x, _| x == 1);
        tmcsu_update(&flat(200), Some(&block), &mut buf, &mut bg, 0, false);
        // Unblocked pixel: median of {200} = 200. Blocked pixel kept 40 and pushed 40.
        assert_eq!(bg.data, vec![200, 40]);
        let pushed: Vec<u8> = buf.samples().next().unwrap().data.clone();
        assert_eq!(pushed, vec![200, 40]);
    }

    #[test]
    fn preservation_weights_the_old_background() {
        let no_block = BitMask::new(2, 1);
        let mut buf = SampleBuffer::new(10);
        let mut bg = flat(10);
        // Samples {50} + 2 × {10} → sorted {10,10,50} → 10.
        tmcsu_update(&flat(50), Some(&no_block), &mut buf, &mut bg, 2, false);
        assert_eq!(bg.get(0, 0), 10);
        // Samples {50,50} + {10,10} → lower middle 10; third 50 → {10,10,50,50,50} → 50.
        tmcsu_update(&flat(50), Some(&no_block), &mut buf, &mut bg, 2, false);
        assert_eq!(bg.get(0, 0), 10);
        tmcsu_update(&flat(50), Some(&no_block), &mut buf, &mut bg, 2, false);
        assert_eq!(bg.get(0, 0), 50);
    }

    #[test]
    fn moving_at_exactly_the_threshold_and_lost_motion_counts_nothing() {
        let m = |dx, lost| NetMotion {
            dx,
            dy: 0,
            confidence: 500,
            lost,
            ..Default::default()
        };
        // 50 % of an 18 px pitch = 9 px.
        let t = unblock_hundredths(50, 18 * 16);
        assert_eq!(t, 900);
        let s = BackgroundState {
            accumulated: (5, 0),
            ..Default::default()
        };
        assert!(s.moving(&m(4, false), t));
        assert!(!s.moving(&m(3, false), t));
        assert!(!s.moving(&m(4, true), t));
        // Diagonal: (6, 6) is 8.49 px, (7, 6) 9.22 px.
        let d = |x, y| BackgroundState {
            accumulated: (x, y),
            ..Default::default()
        };
        assert!(!d(6, 6).moving(&NetMotion::LOST, t));
        assert!(d(7, -6).moving(&NetMotion::LOST, t));
        // The sum is clamped, not wrapped.
        assert!(d(MAX_ACCUMULATED, 0).moving(&m(i32::MAX / 2, false), t));
    }

    #[test]
    fn streaks_reset_and_the_displacement_restarts_after_an_update() {
        let cfg = BackgroundConfig {
            reset_after: 2,
            ..Default::default()
        };
        let mut s = BackgroundState::default();
        let step = NetMotion {
            dx: 3,
            dy: -1,
            confidence: 500,
            lost: false,
            ..Default::default()
        };
        let dropped = [true, false, true, true, true];
        s.end_frame(false, &step, &dropped, &[false; PLANES]);
        s.end_frame(false, &step, &dropped, &[false; PLANES]);
        assert_eq!(s.accumulated, (6, -2));
        assert_eq!(s.streak, [2, 0, 2, 2, 2]);
        // Only planes with a full buffer (4 of 4) are reset.
        assert_eq!(
            s.resets(&cfg, [4, 4, 3, 4, 4], 4),
            [true, false, false, true, true]
        );
        let off = BackgroundConfig::default();
        assert_eq!(s.resets(&off, [4; PLANES], 4), [false; PLANES]);
        // A reset plane counts its streak from this frame.
        s.end_frame(true, &step, &dropped, &[true, false, false, false, false]);
        assert_eq!(s.accumulated, (0, 0));
        assert_eq!(s.streak, [1, 0, 3, 3, 3]);
    }
}
