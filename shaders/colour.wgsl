// Step 1, colour conversion (METHOD.md; mirrors src/cpu/colour.rs): R, G, B copied,
// V = max, S = 0 if V = 0 else (255·(V − min) + V/2) / V. Not a pass of its own: the
// Gaussian (gauss.wgsl) converts the pixels it reads straight from the RGB frame, so the
// raw planes never go through memory.
//
// The RGB frame is uploaded with rows padded to a multiple of four pixels (3·s4 words), so
// the four pixels of plane word wx are exactly RGB words 3wx .. 3wx + 2.

// Plane c (0 = R, 1 = G, 2 = B, 3 = S, 4 = V) of four pixels from their R, G, B.
fn channel4(c: u32, r: vec4<u32>, g: vec4<u32>, b: vec4<u32>) -> vec4<u32> {
    if (c == 0u) {
        return r;
    }
    if (c == 1u) {
        return g;
    }
    if (c == 2u) {
        return b;
    }
    let v = max(r, max(g, b));
    if (c == 4u) {
        return v;
    }
    let mn = min(r, min(g, b));
    let s = (vec4<u32>(255u) * (v - mn) + v / vec4<u32>(2u)) / max(v, vec4<u32>(1u));
    return select(s, vec4<u32>(0u), v == vec4<u32>(0u));
}

// Plane c of the four pixels packed in RGB words w0..w2 (r0 g0 b0 r1 | g1 b1 r2 g2 | b2 r3 g3 b3).
fn colour4(c: u32, w0: u32, w1: u32, w2: u32) -> vec4<u32> {
    let r = vec4<u32>(w0, w0 >> 24u, w1 >> 16u, w2 >> 8u) & vec4<u32>(0xffu);
    let g = vec4<u32>(w0 >> 8u, w1, w1 >> 24u, w2 >> 16u) & vec4<u32>(0xffu);
    let b = vec4<u32>(w0 >> 16u, w1 >> 8u, w2, w2 >> 24u) & vec4<u32>(0xffu);
    return channel4(c, r, g, b);
}

// Plane c of the pixels left and right of a plane word: the left one's R, G, B in bytes
// 1..3 of RGB word `left` (3wx − 1), the right one's in bytes 0..2 of `right` (3wx + 3).
fn colour2(c: u32, left: u32, right: u32) -> vec2<u32> {
    let r = vec4<u32>(left >> 8u, right, 0u, 0u) & vec4<u32>(0xffu);
    let g = vec4<u32>(left >> 16u, right >> 8u, 0u, 0u) & vec4<u32>(0xffu);
    let b = vec4<u32>(left >> 24u, right >> 16u, 0u, 0u) & vec4<u32>(0xffu);
    return channel4(c, r, g, b).xy;
}
