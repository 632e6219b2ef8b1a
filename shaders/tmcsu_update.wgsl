// The TMCSU selective background update (METHOD.md step 6; mirrors src/cpu/tmcsu_update.rs).
// One dispatch updates a group of planes (z), planes `plane` .. whose rings share one buffer
// (all five, unless a plane's ring is too large for that). Per pixel: the sample
// X = B where blocked else I goes into ring slot `slot`; unblocked pixels take the lower
// median of the `len` buffered samples plus w_b copies of the old B, selected without
// sorting by a search on counts, two bits per sweep of the ring. Zero (undefined) pixels
// of B are counted.

struct Params {
    frame: Geometry,
    plane: u32,
    slot: u32,
    len: u32,
    preservation: u32,
    blocking_offset: u32,
    // n, the ring's slots per plane (tmcsu.buffer_size).
    slots: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> filtered: array<u32>;
@group(0) @binding(2) var<storage, read> masks: array<u32>;
@group(0) @binding(3) var<storage, read_write> ring: array<u32>;
@group(0) @binding(4) var<storage, read_write> background: array<u32>;
@group(0) @binding(5) var<storage, read_write> counts: array<atomic<u32>>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y = id.y;
    if (wx >= p.frame.plane_row_words || y >= p.frame.height) {
        return;
    }
    let plane_words = p.frame.plane_row_words * p.frame.height;
    let idx = y * p.frame.plane_row_words + wx;
    let plane = p.plane + id.z;
    let at = plane * plane_words + idx;
    // This plane's ring within the group's buffer.
    let ring_at = id.z * p.slots * plane_words + idx;
    let image = filtered[at];
    let old = background[at];
    let x0 = wx * 4u;
    let blocked = masks[p.blocking_offset + y * p.frame.mask_row_words + (x0 >> 5u)] >> (x0 & 31u);
    let lanes = vec4<u32>(0u, 1u, 2u, 3u);
    let keep = ((vec4<u32>(blocked) >> lanes) & vec4<u32>(1u)) == vec4<u32>(1u);
    let b = unpack4(old);
    let sample = select(unpack4(image), b, keep);
    ring[ring_at + p.slot * plane_words] = pack4(sample);
    // The lower median of the len samples and w_b copies of the old B, four pixels at once:
    // the largest v with count(values < v) ≤ (count − 1)/2, found from the top two bits at a
    // time (three candidates per sweep), so the ring is swept four times rather than eight.
    let wanted = vec4<u32>((p.len + p.preservation - 1u) / 2u);
    let one = vec4<u32>(1u);
    let zero = vec4<u32>(0u);
    var median = zero;
    for (var shift = 6i; shift >= 0; shift -= 2) {
        let c1 = median | vec4<u32>(1u << u32(shift));
        let c2 = median | vec4<u32>(2u << u32(shift));
        let c3 = median | vec4<u32>(3u << u32(shift));
        let w = vec4<u32>(p.preservation);
        // The old B's copies and the new sample (from registers), then the ring's others.
        var n1 = select(zero, w, b < c1) + select(zero, one, sample < c1);
        var n2 = select(zero, w, b < c2) + select(zero, one, sample < c2);
        var n3 = select(zero, w, b < c3) + select(zero, one, sample < c3);
        for (var j = 0u; j < p.len; j++) {
            if (j != p.slot) {
                let v = unpack4(ring[ring_at + j * plane_words]);
                n1 += select(zero, one, v < c1);
                n2 += select(zero, one, v < c2);
                n3 += select(zero, one, v < c3);
            }
        }
        median = select(median, c1, n1 <= wanted);
        median = select(median, c2, n2 <= wanted);
        median = select(median, c3, n3 <= wanted);
    }
    let inside = vec4<u32>(x0) + lanes < vec4<u32>(p.frame.width);
    let value = select(b, median, !keep & inside);
    let zeros = dot(select(vec4<u32>(0u), vec4<u32>(1u), (value == vec4<u32>(0u)) & inside), vec4<u32>(1u));
    background[at] = pack4(value);
    if (zeros != 0u) {
        atomicAdd(&counts[COUNT_BZERO + plane], zeros);
    }
}
