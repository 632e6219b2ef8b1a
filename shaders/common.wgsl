// Shared by every stage (prepended by src/gpu/shader.rs). What llvmpipe makes cheap or
// costly, which shapes every shader here, is in shaders/README.md.
//
// Layouts (METHOD.md "Data"; src/frame.rs): a u8 plane is row-major with rows of
// plane_row_words = ceil(W/4) words, pixel x in byte x % 4 of word x / 4; a binary mask has
// rows of mask_row_words = ceil(W/32) words, pixel x in bit x % 32 of word x / 32, padding
// bits 0.

// The frame's size and row strides (src/gpu/resources.rs, `Geometry`): the first member of
// every frame-sized stage's Params.
struct Geometry {
    width: u32,
    height: u32,
    // ceil(W/4): words per row of a u8 plane.
    plane_row_words: u32,
    // ceil(W/32): words per row of a binary mask.
    mask_row_words: u32,
}

// The count slots (COUNT_SD, COUNT_LSPD, ...) are generated from src/gpu/counts.rs and
// prepended to every stage.

// The frame state's k mod m after an accepted frame with k mod m = `phase` (m = `sampling`):
// frame_error takes the step, and the passes before it apply it while it is pending.
fn next_phase(phase: u32, sampling: u32) -> u32 {
    let next = phase + 1u;
    return select(next, 0u, next >= sampling);
}

// METHOD.md step 5: set if (T_L > 0 and f <= -T_L) or (T_U > 0 and f >= T_U).
fn ddt(f: i32, lower: u32, upper: u32) -> bool {
    return (lower > 0u && f <= -i32(lower)) || (upper > 0u && f >= i32(upper));
}

fn byte_of(word: u32, i: u32) -> u32 {
    return (word >> (8u * i)) & 0xffu;
}

// Valid-bit mask of mask word wx in a row of `width` pixels.
fn valid_bits(wx: u32, width: u32) -> u32 {
    let first = wx * 32u;
    if (first + 32u <= width) {
        return 0xffffffffu;
    }
    if (first >= width) {
        return 0u;
    }
    return (1u << (width - first)) - 1u;
}

// The four bytes of a word as a vector, and back.
fn unpack4(word: u32) -> vec4<u32> {
    return (vec4<u32>(word) >> vec4<u32>(0u, 8u, 16u, 24u)) & vec4<u32>(0xffu);
}

fn pack4(v: vec4<u32>) -> u32 {
    return v.x | (v.y << 8u) | (v.z << 16u) | (v.w << 24u);
}

// DDT of four values at once.
fn ddt4(f: vec4<i32>, lower: u32, upper: u32) -> vec4<bool> {
    let lo = (vec4<u32>(lower) > vec4<u32>(0u)) & (f <= vec4<i32>(-i32(lower)));
    let up = (vec4<u32>(upper) > vec4<u32>(0u)) & (f >= vec4<i32>(i32(upper)));
    return lo | up;
}

// Four flags as bits 0..3.
fn bits4(b: vec4<bool>) -> u32 {
    return dot(select(vec4<u32>(0u), vec4<u32>(1u, 2u, 4u, 8u), b), vec4<u32>(1u));
}

// num·65536/den for num ≤ den < 2^24, in two 8-bit steps (src/cpu/net_motion.rs `ratio16`):
// the net motion's Dice and the mesh pitch's.
fn ratio16(num: u32, den: u32) -> u32 {
    if (den == 0u) {
        return 0u;
    }
    let hi = (num << 8u) / den;
    let rem = (num << 8u) % den;
    return (hi << 8u) | ((rem << 8u) / den);
}
