// The pinned 3×3 Gaussian (METHOD.md step 2) on four pixels at a time, from three rows of
// six pixels. Everything stays in vectors: llvmpipe runs invocations as SIMD lanes, where
// dynamically indexed private arrays would turn into per-lane memory access (shaders/README.md).

// A row around a plane word: the word's pixels (c) and their left (l) and right (r)
// neighbours.
struct Row3 {
    l: vec4<u32>,
    c: vec4<u32>,
    r: vec4<u32>,
}

// The Gaussian of the four pixels of a word from its rows above (t), at (m) and below (b).
fn gauss4(t: Row3, m: Row3, b: Row3, corner: u32, edge: u32, centre: u32) -> vec4<u32> {
    let corners = t.l + t.r + b.l + b.r;
    let edges = t.c + b.c + m.l + m.r;
    return (corners * corner + edges * edge + m.c * centre + vec4<u32>(512u)) >> vec4<u32>(10u);
}

// Zeroes the bytes of a word past the image's last column.
fn valid4(v: vec4<u32>, wx: u32, w: u32) -> vec4<u32> {
    return select(vec4<u32>(0u), v, vec4<u32>(wx * 4u) + vec4<u32>(0u, 1u, 2u, 3u) < vec4<u32>(w));
}
