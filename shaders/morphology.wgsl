// Disc morphology and the binary median (METHOD.md steps 3, 6, 8; mirrors
// src/cpu/morphology.rs). Dilation by the disc of radius r is two passes whose cost does not
// grow with r:
// `column_distance`: per column, the distance to the nearest set pixel, capped at r + 1,
//   from the OR of up to three input masks (optionally complemented, for erosion), one
//   invocation per 4 columns (one word of the u8 distance plane).
// `row_cover`: per row, pixel x′ with distance g ≤ r covers [x′ − w(g), x′ + w(g)],
//   w(g) = ⌊√(r² − g²)⌋; two sweeps find the covered pixels; optionally complemented and
//   counted. Erosion = NOT dilate(NOT X), closing and opening chain these.
// `median`: the binary median of one mask (damage chain).

struct Params {
    width: u32,
    height: u32,
    s4: u32,
    s32: u32,
    r: u32,
    cap: u32,
    n_in: u32,
    invert_in: u32,
    in0: u32,
    in1: u32,
    in2: u32,
    out_offset: u32,
    invert_out: u32,
    count_slot: u32,
    median_size: u32,
    pad: u32,
    // w(g) for g = 0..=127, four to a vector.
    half: array<vec4<u32>, 32>,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read_write> masks: array<u32>;
@group(0) @binding(2) var<storage, read_write> dist: array<u32>;
@group(0) @binding(3) var<storage, read_write> counts: array<atomic<u32>>;

fn input_word(y: u32, q: u32) -> u32 {
    let at = y * p.s32 + q;
    var word = masks[p.in0 + at];
    if (p.n_in > 1u) {
        word |= masks[p.in1 + at];
    }
    if (p.n_in > 2u) {
        word |= masks[p.in2 + at];
    }
    if (p.invert_in != 0u) {
        word = ~word;
    }
    return word;
}

@compute @workgroup_size(64)
fn column_distance(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    if (wx >= p.s4) {
        return;
    }
    let x0 = wx * 4u;
    let q = x0 >> 5u;
    let shift = x0 & 31u;
    var d = vec4<u32>(p.cap);
    for (var y = 0u; y < p.height; y++) {
        let bits = input_word(y, q) >> shift;
        for (var i = 0u; i < 4u; i++) {
            d[i] = select(min(d[i] + 1u, p.cap), 0u, ((bits >> i) & 1u) == 1u);
        }
        dist[y * p.s4 + wx] = d.x | (d.y << 8u) | (d.z << 16u) | (d.w << 24u);
    }
    d = vec4<u32>(p.cap);
    for (var yy = i32(p.height) - 1; yy >= 0; yy--) {
        let y = u32(yy);
        let bits = input_word(y, q) >> shift;
        let down = dist[y * p.s4 + wx];
        var packed = 0u;
        for (var i = 0u; i < 4u; i++) {
            d[i] = select(min(d[i] + 1u, p.cap), 0u, ((bits >> i) & 1u) == 1u);
            packed |= min(d[i], byte_of(down, i)) << (8u * i);
        }
        dist[y * p.s4 + wx] = packed;
    }
}

fn half_width(g: u32) -> u32 {
    return p.half[g >> 2u][g & 3u];
}

@compute @workgroup_size(64)
fn row_cover(@builtin(global_invocation_id) id: vec3<u32>) {
    let y = id.x;
    if (y >= p.height) {
        return;
    }
    let row = p.out_offset + y * p.s32;
    let drow = y * p.s4;
    // Left to right: the rightmost pixel reached by an interval starting at or left of x.
    // One distance word serves four pixels.
    var reach = -1;
    var word = 0u;
    var d = 0u;
    for (var x = 0u; x < p.width; x++) {
        if ((x & 3u) == 0u) {
            d = dist[drow + (x >> 2u)];
        }
        let g = byte_of(d, x & 3u);
        if (g <= p.r) {
            reach = max(reach, i32(x + half_width(g)));
        }
        if (reach >= i32(x)) {
            word |= 1u << (x & 31u);
        }
        if ((x & 31u) == 31u || x + 1u == p.width) {
            masks[row + (x >> 5u)] = word;
            word = 0u;
        }
    }
    // Right to left: the leftmost pixel reached by an interval starting at or right of x.
    var reach_left = i32(p.width) + 1;
    var total = 0u;
    d = dist[drow + ((p.width - 1u) >> 2u)];
    for (var xx = i32(p.width) - 1; xx >= 0; xx--) {
        let x = u32(xx);
        if ((x & 3u) == 3u) {
            d = dist[drow + (x >> 2u)];
        }
        let g = byte_of(d, x & 3u);
        if (g <= p.r) {
            reach_left = min(reach_left, xx - i32(half_width(g)));
        }
        if (reach_left <= xx) {
            word |= 1u << (x & 31u);
        }
        if ((x & 31u) == 0u) {
            var out = word | masks[row + (x >> 5u)];
            if (p.invert_out != 0u) {
                out = ~out & valid_bits(x >> 5u, p.width);
            }
            masks[row + (x >> 5u)] = out;
            total += countOneBits(out);
            word = 0u;
        }
    }
    if (p.count_slot != 0xffffffffu && total != 0u) {
        atomicAdd(&counts[p.count_slot], total);
    }
}

@compute @workgroup_size(8, 8)
fn median(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y = id.y;
    if (wx >= p.s32 || y >= p.height) {
        return;
    }
    masks[p.out_offset + y * p.s32 + wx] =
        binary_median_word(p.in0, p.width, p.height, p.s32, wx, y, p.median_size);
}
