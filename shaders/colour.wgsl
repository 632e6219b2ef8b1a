// Step 1, colour conversion (METHOD.md; mirrors src/cpu/colour.rs): R, G, B copied,
// V = max, S = 0 if V = 0 else (255·(V − min) + V/2) / V. Not a pass of its own: the
// Gaussian (gauss.wgsl) converts the pixels it reads straight from the RGB frame, so the
// raw planes never go through memory.
//
// The RGB frame is uploaded with rows padded to a multiple of four pixels (3·plane_row_words words), so
// the four pixels of plane word wx are exactly RGB words 3wx .. 3wx + 2.

// The five planes of four pixels.
struct Colour4 {
    r: vec4<u32>,
    g: vec4<u32>,
    b: vec4<u32>,
    s: vec4<u32>,
    v: vec4<u32>,
}

fn colour_of(r: vec4<u32>, g: vec4<u32>, b: vec4<u32>) -> Colour4 {
    let v = max(r, max(g, b));
    let mn = min(r, min(g, b));
    let s = quotient8(vec4<u32>(255u) * (v - mn) + (v >> vec4<u32>(1u)), v);
    return Colour4(r, g, b, s, v);
}

// ⌊a / d⌋ for quotients below 256, and 0 where d = 0: the largest q with q·d ≤ a, bit by
// bit. llvmpipe has no vector division and would divide lane by lane (shaders/README.md); this
// stays in vectors.
fn quotient8(a: vec4<u32>, d: vec4<u32>) -> vec4<u32> {
    var q = vec4<u32>(0u);
    for (var bit = 128u; bit > 0u; bit >>= 1u) {
        let candidate = q | vec4<u32>(bit);
        q = select(q, candidate, (candidate * d <= a) & (d > vec4<u32>(0u)));
    }
    return q;
}

// The four pixels packed in RGB words w0..w2 (r0 g0 b0 r1 | g1 b1 r2 g2 | b2 r3 g3 b3).
fn colour4(w0: u32, w1: u32, w2: u32) -> Colour4 {
    let r = vec4<u32>(w0, w0 >> 24u, w1 >> 16u, w2 >> 8u) & vec4<u32>(0xffu);
    let g = vec4<u32>(w0 >> 8u, w1, w1 >> 24u, w2 >> 16u) & vec4<u32>(0xffu);
    let b = vec4<u32>(w0 >> 16u, w1 >> 8u, w2, w2 >> 24u) & vec4<u32>(0xffu);
    return colour_of(r, g, b);
}

// The pixels left (x) and right (y) of a plane word: the left one's R, G, B in bytes 1..3
// of RGB word `left` (3wx − 1), the right one's in bytes 0..2 of `right` (3wx + 3).
fn colour_sides(left: u32, right: u32) -> Colour4 {
    let r = vec4<u32>(left >> 8u, right, 0u, 0u) & vec4<u32>(0xffu);
    let g = vec4<u32>(left >> 16u, right >> 8u, 0u, 0u) & vec4<u32>(0xffu);
    let b = vec4<u32>(left >> 24u, right >> 16u, 0u, 0u) & vec4<u32>(0xffu);
    return colour_of(r, g, b);
}
