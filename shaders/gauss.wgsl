// Steps 1–2, colour conversion and noise reduction (METHOD.md; mirrors src/cpu/gauss.rs after
// src/cpu/colour.rs, as `cpu::filtered_planes` chains them): the pixels are converted from the RGB frame as they are read
// (colour.wgsl), then the pinned 3×3 integer Gaussian, out = (Σ w·I + 512) >> 10, with
// replicated borders. Fusing the two saves a pass and the raw planes' write and read. One
// invocation per plane word (4 pixels) and ROWS rows of all five planes, sliding three rows
// of six pixels down, so each RGB word is read once per row it serves. I_k goes into the
// filtered planes' half COUNT_STATE_CUR (the frame state; the other half holds I_{k−1}),
// flipped by the last accepted frame's pending step (gauss runs before frame_error takes it).

struct Params {
    frame: Geometry,
    corner: u32,
    edge: u32,
    centre: u32,
    pad: u32,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> rgb: array<u32>;
@group(0) @binding(2) var<storage, read_write> dst: array<u32>;
@group(0) @binding(3) var<storage, read> counts: array<u32>;

// Rows per invocation, set by src/gpu/stages/gauss.rs (ROWS), which sizes the dispatch by it.
override ROWS: u32 = 8u;

// The five planes' rows around a plane word.
struct Rows5 {
    r: Row3,
    g: Row3,
    b: Row3,
    s: Row3,
    v: Row3,
}

// One plane's row from the word's pixels and the pixels beside it: the pixel left of the
// image's first is itself, as is the one right of its last (replicated borders).
fn row_of(px: vec4<u32>, side: vec4<u32>, wx: u32) -> Row3 {
    let before = select(side.x, px.x, wx == 0u);
    var r = vec4<u32>(px.y, px.z, px.w, side.y);
    let last = i32(p.frame.width) - 1 - i32(wx * 4u);
    r = select(r, px, vec4<i32>(0, 1, 2, 3) >= vec4<i32>(last));
    return Row3(vec4<u32>(before, px.x, px.y, px.z), px, r);
}

// Row y (clamped to the image) around plane word wx, converted from RGB.
fn rgb_rows(wx: u32, y: i32) -> Rows5 {
    let row = u32(clamp(y, 0, i32(p.frame.height) - 1)) * 3u * p.frame.plane_row_words;
    let at = row + 3u * wx;
    let px = colour4(rgb[at], rgb[at + 1u], rgb[at + 2u]);
    let side = colour_sides(rgb[row + max(3u * wx, 1u) - 1u], rgb[row + 3u * min(wx + 1u, p.frame.plane_row_words - 1u)]);
    return Rows5(
        row_of(px.r, side.r, wx),
        row_of(px.g, side.g, wx),
        row_of(px.b, side.b, wx),
        row_of(px.s, side.s, wx),
        row_of(px.v, side.v, wx),
    );
}

fn store(half: u32, c: u32, wx: u32, y: u32, t: Row3, m: Row3, b: Row3) {
    let out = valid4(gauss4(t, m, b, p.corner, p.edge, p.centre), wx, p.frame.width);
    dst[half + (c * p.frame.height + y) * p.frame.plane_row_words + wx] = pack4(out);
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y0 = id.y * ROWS;
    if (wx >= p.frame.plane_row_words || y0 >= p.frame.height) {
        return;
    }
    let cur = counts[COUNT_STATE_CUR] ^ counts[COUNT_STATE_PENDING];
    let half = cur * 5u * p.frame.plane_row_words * p.frame.height;
    var t = rgb_rows(wx, i32(y0) - 1);
    var m = rgb_rows(wx, i32(y0));
    for (var y = y0; y < min(y0 + ROWS, p.frame.height); y++) {
        let b = rgb_rows(wx, i32(y) + 1);
        store(half, 0u, wx, y, t.r, m.r, b.r);
        store(half, 1u, wx, y, t.g, m.g, b.g);
        store(half, 2u, wx, y, t.b, m.b, b.b);
        store(half, 3u, wx, y, t.s, m.s, b.s);
        store(half, 4u, wx, y, t.v, m.v, b.v);
        t = m;
        m = b;
    }
}
