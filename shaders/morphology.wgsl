// Disc morphology and the binary median (METHOD.md steps 3, 6, 8; mirrors
// src/cpu/morphology.rs). Dilation by the disc of radius r is two passes whose cost does not
// grow with r:
// `column_distance`: per column, the distance to the nearest set pixel, capped at r + 1,
//   from the OR of up to three input masks (optionally complemented, for erosion), one
//   invocation per 4 columns (one word of the u8 distance plane). The downward sweep writes 0
//   exactly where the input is set, so the upward sweep reads only the distance plane.
//   `column_distance_median` takes the 3×3 binary median of one mask instead, computed on the
//   fly: the damage chain's first pass, with no median pass or mask before it.
// `row_cover`: per row, pixel x′ with distance g ≤ r covers [x′ − w(g), x′ + w(g)],
//   w(g) = ⌊√(r² − g²)⌋; two sweeps find the covered pixels; optionally complemented and
//   counted. Erosion = NOT dilate(NOT X), closing and opening chain these.
// `median`: the binary median of one mask (damage chain windows over 3×3).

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

// One step of a column sweep for four columns: 0 where the input bit is set, else one more
// than the row before, capped.
fn column_step(d: vec4<u32>, bits: u32) -> vec4<u32> {
    let on = ((vec4<u32>(bits) >> vec4<u32>(0u, 1u, 2u, 3u)) & vec4<u32>(1u)) == vec4<u32>(1u);
    return select(min(d + vec4<u32>(1u), vec4<u32>(p.cap)), vec4<u32>(0u), on);
}

// The upward sweep. The downward sweep wrote 0 exactly where the input is set, so it reads
// only the distance plane, not the input again.
fn column_up(wx: u32) {
    var d = vec4<u32>(p.cap);
    for (var yy = i32(p.height) - 1; yy >= 0; yy--) {
        let at = u32(yy) * p.s4 + wx;
        let down = unpack4(dist[at]);
        d = select(min(d + vec4<u32>(1u), vec4<u32>(p.cap)), vec4<u32>(0u), down == vec4<u32>(0u));
        dist[at] = pack4(min(d, down));
    }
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
        d = column_step(d, input_word(y, q) >> shift);
        dist[y * p.s4 + wx] = pack4(d);
    }
    column_up(wx);
}

// Per-pixel sums of three horizontal neighbours in one row (clamped, replicated borders) of
// mask in0 around word q: ones = bit 0 of the sum, twos = bit 1.
struct RowSum {
    ones: u32,
    twos: u32,
}

fn row_sum(y: i32, q: u32) -> RowSum {
    let row = mask_row(p.in0, p.width, p.height, p.s32, q, y);
    let l = mask_row_shifted(row, p.width, q, -1);
    let c = mask_row_shifted(row, p.width, q, 0);
    let r = mask_row_shifted(row, p.width, q, 1);
    return RowSum(l ^ c ^ r, (l & c) | (l & r) | (c & r));
}

// At least 5 of the 9 set, bit-sliced: with O = Σ ones and T = Σ twos (each 0..3) the count
// is O + 2T = o0 + 2·u0 + 4·(u1 + t1), where u = o1 + t0.
fn majority9(a: RowSum, b: RowSum, c: RowSum) -> u32 {
    let o0 = a.ones ^ b.ones ^ c.ones;
    let o1 = (a.ones & b.ones) | (a.ones & c.ones) | (b.ones & c.ones);
    let t0 = a.twos ^ b.twos ^ c.twos;
    let t1 = (a.twos & b.twos) | (a.twos & c.twos) | (b.twos & c.twos);
    let u0 = o1 ^ t0;
    let u1 = o1 & t0;
    return (u1 & t1) | ((u1 ^ t1) & (u0 | o0));
}

// column_distance of the 3×3 binary median of mask in0 (the damage chain's first pass), the
// median computed on the fly from three row sums that slide down with y: no median pass, no
// median mask, and no loops beyond the sweeps (llvmpipe's loop budget).
@compute @workgroup_size(64)
fn column_distance_median(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    if (wx >= p.s4) {
        return;
    }
    let x0 = wx * 4u;
    let q = x0 >> 5u;
    let shift = x0 & 31u;
    var above = row_sum(0, q);
    var centre = above;
    var below = row_sum(1, q);
    var d = vec4<u32>(p.cap);
    for (var y = 0u; y < p.height; y++) {
        d = column_step(d, majority9(above, centre, below) >> shift);
        dist[y * p.s4 + wx] = pack4(d);
        above = centre;
        centre = below;
        below = row_sum(i32(y) + 2, q);
    }
    column_up(wx);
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
