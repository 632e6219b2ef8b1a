//! Disc geometry both engines use (METHOD.md steps 3, 6 and 8; thesis 2.4): the disc of
//! radius r is every (dx, dy) with dx² + dy² ≤ r² (**pinned**). The CPU morphology
//! ([`crate::cpu::morphology`]) and the GPU's (uploaded as a table by
//! `gpu::stages::morphology`) read its half widths from here.

/// The disc's half width at each height: `w[g] = ⌊√(r² − g²)⌋` for g = 0..=r.
pub fn disc_half_widths(r: u32) -> Vec<u32> {
    (0..=r).map(|g| (r * r - g * g).isqrt()).collect()
}

/// The half widths of D ⊕ D, the disc of radius r added to itself (every a + b with a, b in
/// the disc): `w[g] = max w_r(g₁) + w_r(g − g₁)` over the splits g = g₁ + g₂ with
/// 0 ≤ g₁, g₂ ≤ r, for g = 0..=2r. Eroding by it is eroding twice by the disc
/// ([`crate::cpu::morphology::erode_twice`]), which the damage step's closing and opening
/// meet in the middle of.
pub fn disc_sum_half_widths(r: u32) -> Vec<u32> {
    let w = disc_half_widths(r);
    (0..=2 * r)
        .map(|g| {
            (g.saturating_sub(r)..=g.min(r))
                .map(|g1| w[g1 as usize] + w[(g - g1) as usize])
                .max()
                .unwrap_or(0)
        })
        .collect()
}

/// Number of pixels in the disc of radius r.
pub fn disc_area(r: u32) -> u64 {
    disc_half_widths(r)
        .iter()
        .enumerate()
        .map(|(g, &w)| (2 * w as u64 + 1) * if g == 0 { 1 } else { 2 })
        .sum()
}
