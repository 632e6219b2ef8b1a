// Step 1, colour conversion (METHOD.md; mirrors src/cpu/colour.rs): R, G, B copied,
// V = max, S = 0 if V = 0 else (255·(V − min) + V/2) / V. One invocation per plane word
// (4 pixels), writing that word of all five planes.

struct Params {
    width: u32,
    height: u32,
    s4: u32,
    s32: u32,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> rgb: array<u32>;
@group(0) @binding(2) var<storage, read_write> planes: array<u32>;

fn rgb_byte(i: u32) -> u32 {
    return (rgb[i >> 2u] >> ((i & 3u) * 8u)) & 0xffu;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y = id.y;
    if (wx >= p.s4 || y >= p.height) {
        return;
    }
    var out = array<u32, 5>(0u, 0u, 0u, 0u, 0u);
    for (var i = 0u; i < 4u; i++) {
        let x = wx * 4u + i;
        if (x >= p.width) {
            break;
        }
        let at = 3u * (y * p.width + x);
        let r = rgb_byte(at);
        let g = rgb_byte(at + 1u);
        let b = rgb_byte(at + 2u);
        let v = max(r, max(g, b));
        let mn = min(r, min(g, b));
        var s = 0u;
        if (v > 0u) {
            s = (255u * (v - mn) + v / 2u) / v;
        }
        let sh = 8u * i;
        out[0] |= r << sh;
        out[1] |= g << sh;
        out[2] |= b << sh;
        out[3] |= s << sh;
        out[4] |= v << sh;
    }
    let plane_words = p.s4 * p.height;
    let idx = y * p.s4 + wx;
    for (var c = 0u; c < 5u; c++) {
        planes[c * plane_words + idx] = out[c];
    }
}
