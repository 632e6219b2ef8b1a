//! Image types shared by the CPU reference and the GPU engine (METHOD.md, "Data").
//!
//! * [`RgbFrame`]: an 8-bit RGB input frame, interleaved `R,G,B`, row-major.
//! * [`Plane`]: one u8 plane (R, G, B, S or V, filtered planes, backgrounds), row-major.
//! * [`BitMask`]: a binary image packed 32 pixels to a `u32`, the layout the GPU uses too:
//!   each row starts on a word boundary (`stride = ceil(W/32)` words), pixel `x` of row `y` is
//!   bit `x % 32` (LSB first) of word `y * stride + x / 32`. Padding bits past the last column
//!   are always 0, so whole-mask equality and popcounts need no masking.

/// Number of planes per frame, in channel order R, G, B, S, V (METHOD.md, "Data").
pub const PLANES: usize = 5;
/// Plane names in channel order, used for config keys, file names and reports.
pub const PLANE_NAMES: [&str; PLANES] = ["r", "g", "b", "s", "v"];

/// An 8-bit RGB frame, `data.len() == 3 * width * height`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbFrame {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
}

impl RgbFrame {
    /// Wraps interleaved RGB bytes; panics if the length does not match (a programming error).
    pub fn new(width: usize, height: usize, data: Vec<u8>) -> Self {
        assert_eq!(data.len(), 3 * width * height, "RGB frame length");
        Self {
            width,
            height,
            data,
        }
    }

    pub fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        let i = 3 * (y * self.width + x);
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }
}

/// A u8 image plane, row-major, `data.len() == width * height`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Plane {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
}

impl Plane {
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            data: vec![0; width * height],
        }
    }

    pub fn from_vec(width: usize, height: usize, data: Vec<u8>) -> Self {
        assert_eq!(data.len(), width * height, "plane length");
        Self {
            width,
            height,
            data,
        }
    }

    #[inline]
    pub fn get(&self, x: usize, y: usize) -> u8 {
        self.data[y * self.width + x]
    }

    /// Reads with clamped (replicated) coordinates, the border rule of every filter.
    #[inline]
    pub fn get_clamped(&self, x: isize, y: isize) -> u8 {
        let x = x.clamp(0, self.width as isize - 1) as usize;
        let y = y.clamp(0, self.height as isize - 1) as usize;
        self.data[y * self.width + x]
    }

    #[inline]
    pub fn set(&mut self, x: usize, y: usize, v: u8) {
        self.data[y * self.width + x] = v;
    }

    /// Number of pixels equal to `v`.
    pub fn count_eq(&self, v: u8) -> u64 {
        self.data.iter().filter(|&&p| p == v).count() as u64
    }
}

/// A binary image, 32 pixels to a `u32` word, rows word-aligned (see the module docs).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BitMask {
    pub width: usize,
    pub height: usize,
    /// Words per row: `ceil(width / 32)`.
    pub stride: usize,
    pub words: Vec<u32>,
}

impl BitMask {
    /// Words per row for a given width.
    pub fn stride_for(width: usize) -> usize {
        width.div_ceil(32)
    }

    /// An all-zero mask.
    pub fn new(width: usize, height: usize) -> Self {
        let stride = Self::stride_for(width);
        Self {
            width,
            height,
            stride,
            words: vec![0; stride * height],
        }
    }

    /// Wraps packed words (e.g. read back from the GPU); padding bits must already be 0.
    pub fn from_words(width: usize, height: usize, words: Vec<u32>) -> Self {
        let stride = Self::stride_for(width);
        assert_eq!(words.len(), stride * height, "mask length");
        let m = Self {
            width,
            height,
            stride,
            words,
        };
        debug_assert!(m.padding_is_clear(), "mask padding bits set");
        m
    }

    /// Builds a mask from a predicate on coordinates.
    pub fn from_fn(width: usize, height: usize, mut f: impl FnMut(usize, usize) -> bool) -> Self {
        let mut m = Self::new(width, height);
        for y in 0..height {
            for x in 0..width {
                if f(x, y) {
                    m.set(x, y, true);
                }
            }
        }
        m
    }

    #[inline]
    pub fn get(&self, x: usize, y: usize) -> bool {
        (self.words[y * self.stride + x / 32] >> (x % 32)) & 1 == 1
    }

    #[inline]
    pub fn set(&mut self, x: usize, y: usize, v: bool) {
        let w = &mut self.words[y * self.stride + x / 32];
        let bit = 1u32 << (x % 32);
        if v {
            *w |= bit;
        } else {
            *w &= !bit;
        }
    }

    /// Number of set pixels.
    pub fn count(&self) -> u64 {
        self.words.iter().map(|w| w.count_ones() as u64).sum()
    }

    /// Pixel-wise OR into `self`.
    pub fn or_assign(&mut self, other: &BitMask) {
        assert_eq!((self.width, self.height), (other.width, other.height));
        for (a, b) in self.words.iter_mut().zip(&other.words) {
            *a |= b;
        }
    }

    /// Pixel-wise AND into `self`.
    pub fn and_assign(&mut self, other: &BitMask) {
        assert_eq!((self.width, self.height), (other.width, other.height));
        for (a, b) in self.words.iter_mut().zip(&other.words) {
            *a &= b;
        }
    }

    /// Pixel-wise complement (padding stays 0).
    pub fn not(&self) -> BitMask {
        let mut out = self.clone();
        let last = self.last_word_mask();
        for row in out.words.chunks_mut(self.stride.max(1)) {
            for w in row.iter_mut() {
                *w = !*w;
            }
            if let Some(w) = row.last_mut() {
                *w &= last;
            }
        }
        out
    }

    /// Valid-bit mask of the last word of each row.
    pub fn last_word_mask(&self) -> u32 {
        match self.width % 32 {
            0 => u32::MAX,
            r => (1u32 << r) - 1,
        }
    }

    fn padding_is_clear(&self) -> bool {
        let last = self.last_word_mask();
        self.stride == 0
            || self
                .words
                .chunks(self.stride)
                .all(|row| row.last().is_none_or(|w| w & !last == 0))
    }

    /// 8-bit image, 255 = set, for PNG output.
    pub fn to_luma(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.width * self.height);
        for y in 0..self.height {
            for x in 0..self.width {
                out.push(if self.get(x, y) { 255 } else { 0 });
            }
        }
        out
    }

    /// Inverse of [`BitMask::to_luma`]: any non-zero byte is set.
    pub fn from_luma(width: usize, height: usize, data: &[u8]) -> Self {
        assert_eq!(data.len(), width * height);
        Self::from_fn(width, height, |x, y| data[y * width + x] != 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bitmask_layout_is_row_aligned_lsb_first() {
        let mut m = BitMask::new(33, 2);
        assert_eq!(m.stride, 2);
        m.set(0, 0, true);
        m.set(32, 0, true);
        m.set(1, 1, true);
        assert_eq!(m.words, vec![1, 1, 2, 0]);
        assert_eq!(m.count(), 3);
        assert!(m.get(32, 0) && !m.get(31, 0));
    }

    #[test]
    fn not_keeps_padding_clear() {
        let m = BitMask::new(35, 3).not();
        assert_eq!(m.count(), 35 * 3);
        assert_eq!(m.words[1], 0b111);
        assert_eq!(m.not().count(), 0);
    }

    #[test]
    fn clamped_reads_replicate_borders() {
        let p = Plane::from_vec(2, 2, vec![1, 2, 3, 4]);
        assert_eq!(p.get_clamped(-5, -1), 1);
        assert_eq!(p.get_clamped(9, 0), 2);
        assert_eq!(p.get_clamped(1, 7), 4);
    }

    #[test]
    fn luma_round_trip() {
        let m = BitMask::from_fn(37, 5, |x, y| (x * 7 + y) % 3 == 0);
        assert_eq!(BitMask::from_luma(37, 5, &m.to_luma()), m);
    }
}
