// Background smoothing (METHOD.md step 6; mirrors src/cpu/median_smooth.rs): the s×s median
// of B with replicated borders, recomputed on update frames only. Each invocation slides a
// 256-bin histogram along a segment of 64 pixels of one row (z = plane) and tracks the
// median from pixel to pixel, as the reference does.

struct Params {
    width: u32,
    height: u32,
    s4: u32,
    s32: u32,
    window: u32,
    segments: u32,
    pad0: u32,
    pad1: u32,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> background: array<u32>;
@group(0) @binding(2) var<storage, read_write> smoothed: array<u32>;

const SEGMENT: u32 = 64u;

var<private> hist: array<u32, 256>;
var<private> below: u32;
var<private> m: u32;

fn px(base: u32, x: i32, y: i32) -> u32 {
    let xc = u32(clamp(x, 0, i32(p.width) - 1));
    let yc = u32(clamp(y, 0, i32(p.height) - 1));
    return byte_of(background[base + yc * p.s4 + (xc >> 2u)], xc & 3u);
}

// Adds one clamped column x of the window around row y to the histogram (or removes it).
fn column(base: u32, x: i32, y: i32, half: i32, add: bool) {
    for (var yy = y - half; yy <= y + half; yy++) {
        let v = px(base, x, yy);
        if (add) {
            hist[v] += 1u;
            below += select(0u, 1u, v < m);
        } else {
            hist[v] -= 1u;
            below -= select(0u, 1u, v < m);
        }
    }
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let seg = id.x;
    let y = i32(id.y);
    if (seg >= p.segments || id.y >= p.height) {
        return;
    }
    let base = id.z * p.s4 * p.height;
    let half = i32(p.window / 2u);
    let rank = p.window * p.window / 2u;
    for (var v = 0u; v < 256u; v++) {
        hist[v] = 0u;
    }
    below = 0u;
    m = 0u;
    let x0 = i32(seg * SEGMENT);
    for (var x = x0 - half; x <= x0 + half; x++) {
        column(base, x, y, half, true);
    }
    let end = min(u32(x0) + SEGMENT, p.width);
    var word = 0u;
    for (var xu = u32(x0); xu < end; xu++) {
        let x = i32(xu);
        if (xu > u32(x0)) {
            column(base, x - half - 1, y, half, false);
            column(base, x + half, y, half, true);
        }
        while (below > rank) {
            m -= 1u;
            below -= hist[m];
        }
        while (below + hist[m] <= rank) {
            below += hist[m];
            m += 1u;
        }
        word |= m << (8u * (xu & 3u));
        if ((xu & 3u) == 3u || xu + 1u == end) {
            smoothed[base + id.y * p.s4 + (xu >> 2u)] = word;
            word = 0u;
        }
    }
}
