// Step 3, LSPD (METHOD.md; mirrors src/cpu/lspd.rs): the binary median of each plane's
// sharpness mask (made by pixel_masks.wgsl), ORed over the planes → LSPD_k, counted. One
// invocation per mask word; the word itself is lspd_word.wgsl's. Recorded only with the net
// motion off: otherwise net_motion.wgsl's pool pass makes LSPD_k as it pools it.

struct Params {
    frame: Geometry,
    median_size: u32,
    sharp_offset: u32,
    lspd_offset: u32,
    mask_words: u32,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read_write> masks: array<u32>;
@group(0) @binding(2) var<storage, read_write> counts: array<atomic<u32>>;

@compute @workgroup_size(8, 8)
fn median_or(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y = id.y;
    if (wx >= p.frame.mask_row_words || y >= p.frame.height) {
        return;
    }
    let word = lspd_word(p.frame, p.sharp_offset, p.mask_words, p.median_size, wx, y);
    masks[p.lspd_offset + y * p.frame.mask_row_words + wx] = word;
    if (word != 0u) {
        atomicAdd(&counts[COUNT_LSPD], countOneBits(word));
    }
}
