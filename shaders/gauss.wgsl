// Steps 1–2, colour conversion and noise reduction (METHOD.md; mirrors src/cpu/colour.rs and
// src/cpu/gauss.rs): each pixel's plane value is converted from the RGB frame as it is read
// (colour.wgsl), then the pinned 3×3 integer Gaussian, out = (Σ w·I + 512) >> 10, with
// replicated borders. Fusing the two saves a pass and the raw planes' write and read. One
// invocation per plane word (4 pixels) and ROWS rows, sliding three rows of six pixels down;
// z = plane.

struct Params {
    width: u32,
    height: u32,
    s4: u32,
    s32: u32,
    corner: u32,
    edge: u32,
    centre: u32,
    pad: u32,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> rgb: array<u32>;
@group(0) @binding(2) var<storage, read_write> dst: array<u32>;

const ROWS: u32 = 4u;

// Plane c of row y around plane word wx, as plane_read.wgsl's row3 but converted from RGB;
// coordinates clamped to the image.
fn rgb_row3(c: u32, wx: u32, y: i32) -> Row3 {
    let row = u32(clamp(y, 0, i32(p.height) - 1)) * 3u * p.s4;
    let at = row + 3u * wx;
    let px = colour4(c, rgb[at], rgb[at + 1u], rgb[at + 2u]);
    let left = rgb[row + max(3u * wx, 1u) - 1u];
    let right = rgb[row + 3u * min(wx + 1u, p.s4 - 1u)];
    let side = colour2(c, left, right);
    let before = select(side.x, px.x, wx == 0u);
    var r = vec4<u32>(px.y, px.z, px.w, side.y);
    // Pixel W − 1 is its own right neighbour.
    let last = i32(p.width) - 1 - i32(wx * 4u);
    r = select(r, px, vec4<i32>(0, 1, 2, 3) >= vec4<i32>(last));
    return Row3(vec4<u32>(before, px.x, px.y, px.z), px, r);
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y0 = id.y * ROWS;
    if (wx >= p.s4 || y0 >= p.height) {
        return;
    }
    let c = id.z;
    let base = c * p.s4 * p.height;
    var t = rgb_row3(c, wx, i32(y0) - 1);
    var m = rgb_row3(c, wx, i32(y0));
    for (var y = y0; y < min(y0 + ROWS, p.height); y++) {
        let b = rgb_row3(c, wx, i32(y) + 1);
        let out = valid4(gauss4(t, m, b, p.corner, p.edge, p.centre), wx, p.width);
        dst[base + y * p.s4 + wx] = pack4(out);
        t = m;
        m = b;
    }
}
