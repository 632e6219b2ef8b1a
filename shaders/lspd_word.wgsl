// LSPD_k's word at (wx, y), step 3's last part (METHOD.md; src/cpu/lspd.rs `median_or`): the
// binary median of each plane's sharpness mask (made by pixel_masks.wgsl, the five planes
// `mask_words` apart from `sharp_offset`), ORed over the planes. Included by lspd.wgsl, and
// by net_motion.wgsl, whose pool pass makes LSPD_k itself when the net motion is on (one
// pass fewer); both read the includer's `masks`.

fn lspd_word(g: Geometry, sharp_offset: u32, mask_words: u32, median_size: u32, wx: u32,
             y: u32) -> u32 {
    var word = 0u;
    for (var c = 0u; c < 5u; c++) {
        let base = sharp_offset + c * mask_words;
        word |= binary_median_word(base, g.width, g.height, g.mask_row_words, wx, y, median_size);
    }
    return word;
}
