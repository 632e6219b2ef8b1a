//! The TMCSU selective background update (METHOD.md step 6; thesis 3.7.1, Eq. 3.6,
//! Tables 4.11, 4.13), one plane at a time.
//!
//! On update frames (k mod m = 0, decided by the caller) the sample
//! X(p) = I_k(p) where F_k(p) = 0, B(p) where F_k(p) = 1 is pushed into an expanding FIFO
//! buffer of at most n samples (blocked pixels never bring foreground in; while B is undefined
//! they bring 0). Then every unblocked pixel takes the median of its buffered samples plus w_b
//! copies of its old B; blocked pixels keep B. An even count takes the lower middle
//! (**pinned**).

use std::collections::VecDeque;

use crate::frame::{BitMask, Plane};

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
}

/// Lower median: the element at (len − 1) / 2 of the sorted values.
pub fn lower_median(values: &mut [u8]) -> u8 {
    values.sort_unstable();
    values[(values.len() - 1) / 2]
}

/// One update of one plane's background (call only when k mod m = 0).
pub fn tmcsu_update(
    filtered: &Plane,
    blocking: &BitMask,
    buffer: &mut SampleBuffer,
    background: &mut Plane,
    preservation: u32,
) {
    let (w, h) = (filtered.width, filtered.height);
    let mut sample = Plane::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let v = if blocking.get(x, y) {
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
            if blocking.get(x, y) {
                continue;
            }
            values.clear();
            values.extend(buffer.samples().map(|s| s.get(x, y)));
            values.extend(std::iter::repeat_n(
                background.get(x, y),
                preservation as usize,
            ));
            background.set(x, y, lower_median(&mut values));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(v: u8) -> Plane {
        Plane::from_vec(2, 1, vec![v; 2])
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
            tmcsu_update(&flat(100), &no_block, &mut buf, &mut bg, 2);
            assert_eq!(bg.get(0, 0), expect);
        }
    }

    #[test]
    fn blocked_pixels_keep_and_push_background() {
        let mut buf = SampleBuffer::new(10);
        let mut bg = flat(40);
        let block = BitMask::from_fn(2, 1, |x, _| x == 1);
        tmcsu_update(&flat(200), &block, &mut buf, &mut bg, 0);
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
        tmcsu_update(&flat(50), &no_block, &mut buf, &mut bg, 2);
        assert_eq!(bg.get(0, 0), 10);
        // Samples {50,50} + {10,10} → lower middle 10; third 50 → {10,10,50,50,50} → 50.
        tmcsu_update(&flat(50), &no_block, &mut buf, &mut bg, 2);
        assert_eq!(bg.get(0, 0), 10);
        tmcsu_update(&flat(50), &no_block, &mut buf, &mut bg, 2);
        assert_eq!(bg.get(0, 0), 50);
    }
}
