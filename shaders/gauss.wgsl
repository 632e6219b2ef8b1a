// Step 2, noise reduction (METHOD.md; mirrors src/cpu/gauss.rs): the pinned 3×3 integer
// Gaussian, out = (Σ w·I + 512) >> 10, replicated borders. One invocation per plane word
// (4 pixels); z = plane.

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
@group(0) @binding(1) var<storage, read> src: array<u32>;
@group(0) @binding(2) var<storage, read_write> dst: array<u32>;

fn px(base: u32, x: i32, y: i32) -> u32 {
    let xc = u32(clamp(x, 0, i32(p.width) - 1));
    let yc = u32(clamp(y, 0, i32(p.height) - 1));
    return byte_of(src[base + yc * p.s4 + (xc >> 2u)], xc & 3u);
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y = i32(id.y);
    if (wx >= p.s4 || id.y >= p.height) {
        return;
    }
    let base = id.z * p.s4 * p.height;
    var out = 0u;
    for (var i = 0u; i < 4u; i++) {
        let x = wx * 4u + i;
        if (x >= p.width) {
            break;
        }
        let xi = i32(x);
        let corners = px(base, xi - 1, y - 1) + px(base, xi + 1, y - 1)
            + px(base, xi - 1, y + 1) + px(base, xi + 1, y + 1);
        let edges = px(base, xi, y - 1) + px(base, xi - 1, y) + px(base, xi + 1, y)
            + px(base, xi, y + 1);
        let sum = p.corner * corners + p.edge * edges + p.centre * px(base, xi, y);
        out |= ((sum + 512u) >> 10u) << (8u * i);
    }
    dst[base + id.y * p.s4 + wx] = out;
}
