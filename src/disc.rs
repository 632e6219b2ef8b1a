//! Disc geometry both engines use (METHOD.md steps 3, 6 and 8; thesis 2.4): the disc of
//! radius r is every (dx, dy) with dx² + dy² ≤ r² (**pinned**). The CPU morphology
//! ([`crate::cpu::morphology`]) and the GPU's (uploaded as a table by
//! `gpu::stages::morphology`) read its half widths from here.

/// The disc's half width at each height: `w[g] = ⌊√(r² − g²)⌋` for g = 0..=r.
pub fn disc_half_widths(r: u32) -> Vec<u32> {
    (0..=r).map(|g| (r * r - g * g).isqrt()).collect()
}

/// Number of pixels in the disc of radius r.
pub fn disc_area(r: u32) -> u64 {
    disc_half_widths(r)
        .iter()
        .enumerate()
        .map(|(g, &w)| (2 * w as u64 + 1) * if g == 0 { 1 } else { 2 })
        .sum()
}
