// Reading u8 planes from `planes_in` with replicated borders, a word (four pixels) at a
// time, and the pinned 3×3 Gaussian on them (METHOD.md step 2). Prepended to stages that
// declare `planes_in`. Everything stays in vectors: llvmpipe runs invocations as SIMD lanes,
// where dynamically indexed private arrays would turn into scattered memory.

// Row y around plane word wx: the word's pixels (c) and their left (l) and right (r)
// neighbours, coordinates clamped to the image.
struct Row3 {
    l: vec4<u32>,
    c: vec4<u32>,
    r: vec4<u32>,
}

fn row3(base: u32, w: u32, h: u32, s4: u32, wx: u32, y: i32) -> Row3 {
    let row = base + u32(clamp(y, 0, i32(h) - 1)) * s4;
    let c = unpack4(planes_in[row + wx]);
    let before = select(byte_of(planes_in[row + max(wx, 1u) - 1u], 3u), c.x, wx == 0u);
    let after = byte_of(planes_in[row + min(wx + 1u, s4 - 1u)], 0u);
    var r = vec4<u32>(c.y, c.z, c.w, after);
    // Pixel W − 1 is its own right neighbour.
    let last = i32(w) - 1 - i32(wx * 4u);
    r = select(r, c, vec4<i32>(0, 1, 2, 3) >= vec4<i32>(last));
    return Row3(vec4<u32>(before, c.x, c.y, c.z), c, r);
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
