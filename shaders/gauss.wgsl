// Step 2, noise reduction (METHOD.md; mirrors src/cpu/gauss.rs): the pinned 3×3 integer
// Gaussian, out = (Σ w·I + 512) >> 10, replicated borders. One invocation per plane word
// (4 pixels) and ROWS rows, sliding three rows of six pixels down; z = plane.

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
@group(0) @binding(1) var<storage, read> planes_in: array<u32>;
@group(0) @binding(2) var<storage, read_write> dst: array<u32>;

const ROWS: u32 = 4u;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y0 = id.y * ROWS;
    if (wx >= p.s4 || y0 >= p.height) {
        return;
    }
    let base = id.z * p.s4 * p.height;
    var t = row3(base, p.width, p.height, p.s4, wx, i32(y0) - 1);
    var m = row3(base, p.width, p.height, p.s4, wx, i32(y0));
    for (var y = y0; y < min(y0 + ROWS, p.height); y++) {
        let b = row3(base, p.width, p.height, p.s4, wx, i32(y) + 1);
        let out = valid4(gauss4(t, m, b, p.corner, p.edge, p.centre), wx, p.width);
        dst[base + y * p.s4 + wx] = pack4(out);
        t = m;
        m = b;
    }
}
