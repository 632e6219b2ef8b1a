// The mesh pitch's copies of LSPD_k (src/gpu/stages/mesh_pitch.rs, `masks_words`), in one
// buffer: LSPD_k's rows, then the pooled mask's rows (LSPD_k's OR over POOL×POOL blocks,
// `pooled_row_words` words per row), each row between PAD zero words on either side (a
// shifted word outside the row reads 0). mesh_pitch's `correlate` reads them; they are
// written once per frame by mesh_pitch's `pool`, or, when the net motion is on too, by
// net_motion's `pool_pitch` with its own pooling (both pool LSPD_k in 4×4 cells: one read of
// LSPD_k and one dispatch fewer). With the thread mask on (src/cpu/mesh_pitch.rs `threads`),
// its rows follow, laid out as LSPD_k's, copied by the same passes from the V plane's sign
// with fewer pixels (pixel_masks.wgsl counts both), then the other sign's rows, laid out the
// same. Prepended to both stages.

fn pitch_fine_stride(g: Geometry) -> u32 {
    return g.mask_row_words + 2u * PAD;
}

fn pitch_coarse_stride(pooled_row_words: u32) -> u32 {
    return pooled_row_words + 2u * PAD;
}

// Index of word 0 of row y of LSPD_k's copy, and of the pooled mask.
fn pitch_fine_row(g: Geometry, y: u32) -> u32 {
    return y * pitch_fine_stride(g) + PAD;
}

fn pitch_coarse_row(g: Geometry, pooled_row_words: u32, y: u32) -> u32 {
    return g.height * pitch_fine_stride(g) + y * pitch_coarse_stride(pooled_row_words) + PAD;
}

// Bit j of the result: the OR of bits 4j..4j+3 of x (j < 8): a mask word's 8 pooled pixels,
// which pooled word 8·i.. of the pooled row holds for its i-th mask word (src/cpu/mesh_pitch.rs
// `pool`).
fn squeeze4(x: u32) -> u32 {
    var m = x | (x >> 1u);
    m = (m | (m >> 2u)) & 0x11111111u;
    m = (m | (m >> 3u)) & 0x03030303u;
    m = (m | (m >> 6u)) & 0x000f000fu;
    return (m | (m >> 12u)) & 0xffu;
}

// Index of word 0 of row y of the copy of side `side` (0: the thread mask, 1: the other sign;
// after the pooled rows).
fn pitch_threads_row(
    g: Geometry, pooled_row_words: u32, pooled_height: u32, side: u32, y: u32
) -> u32 {
    return (g.height * (1u + side) + y) * pitch_fine_stride(g)
        + pooled_height * pitch_coarse_stride(pooled_row_words) + PAD;
}

// Where in the mask arena the two sides are, (thread mask, other sign): of the V plane's
// S ≤ −t and S ≥ t at `offset`, the thread mask is the one with fewer pixels (the threads
// are narrower than the water between them), S ≤ −t on a tie (src/cpu/mesh_pitch.rs
// `threads`).
fn pitch_threads_source(g: Geometry, offset: u32) -> vec2<u32> {
    let dark = atomicLoad(&counts[COUNT_THREADS_DARK]);
    let bright = atomicLoad(&counts[COUNT_THREADS_BRIGHT]);
    let plane = g.mask_row_words * g.height;
    let dark_first = vec2<u32>(offset, offset + plane);
    return select(dark_first, dark_first.yx, bright < dark);
}
