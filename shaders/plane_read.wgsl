// Reading u8 planes from `planes_in` with replicated borders, a word (four pixels) at a
// time, as the rows the 3×3 Gaussian (gauss4.wgsl) takes. Prepended to stages that declare
// `planes_in`.

// Row y around plane word wx: the word's pixels (c) and their left (l) and right (r)
// neighbours, coordinates clamped to the image.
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
