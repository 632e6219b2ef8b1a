// The TMCSU selective background update (METHOD.md step 6; mirrors src/cpu/tmcsu_update.rs).
// One dispatch updates a group of planes (z), planes `plane` .. whose rings share one buffer
// (all five, unless a plane's ring is too large for that). Per pixel: the sample
// X = B where blocked else I goes into ring slot `slot`; unblocked pixels take the lower
// median of the `len` buffered samples plus w_b copies of the old B, selected without
// sorting by a search on counts, two bits per sweep of the ring. Zero (undefined) pixels
// of B are counted. The slot, the samples buffered before this one, which filtered half
// holds I_k and whether this frame updates are frame state on the device (COUNT_STATE_*).
//
// Beyond the thesis ([background], mirrors cpu::tmcsu_update::BackgroundState): with
// motion_aware the sample ignores the blocking filter when the net's displacement since the
// last update frame (kept in COUNT_BG_MOTION, plus this frame's motion) reaches
// unblock_percent of a mesh pitch, and with shortest_half such an unblocked update takes the
// middle of the shortest half of the samples instead of their median; with reset_after a
// plane whose T_c was dropped that many frames in a row with a full buffer (COUNT_BG_PLANE)
// starts again from B = 0 and only this frame's sample. Those slots, and the functions that
// read them, are in background_state.wgsl: frame_error's `main` steps them after each
// accepted frame.

struct Params {
    frame: Geometry,
    plane: u32,
    preservation: u32,
    blocking_offset: u32,
    // n, the ring's slots per plane (tmcsu.buffer_size).
    slots: u32,
    // background.motion_aware (0/1) and its threshold, % of a mesh pitch.
    motion_aware: u32,
    unblock_percent: u32,
    // background.reset_after (0 = never).
    reset_after: u32,
    // The mesh pitch until one is measured, 1/16 px (background.fallback_pitch).
    fallback_pitch16: u32,
    // background.shortest_half (0/1).
    shortest_half: u32,
}

// The mesh pitch the threshold is measured in, 1/16 px: the smoothed measured pitch once
// mesh_pitch has one (0 while none, or with that stage off), else the fallback.
fn pitch16() -> u32 {
    let measured = atomicLoad(&counts[COUNT_PITCH]);
    return select(p.fallback_pitch16, measured, measured != 0u);
}

// Whether the net moved at least unblock_percent of a pitch (cpu::tmcsu_update::
// unblock_hundredths), compared squared in hundredths of a pixel.
fn moving() -> bool {
    let d = accumulate(accumulated(), frame_motion());
    let t = p.unblock_percent * pitch16() / 16u;
    return u32(d.x * d.x + d.y * d.y) * 10000u >= t * t;
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> filtered: array<u32>;
@group(0) @binding(2) var<storage, read> masks: array<u32>;
@group(0) @binding(3) var<storage, read_write> ring: array<u32>;
@group(0) @binding(4) var<storage, read_write> background: array<u32>;
@group(0) @binding(5) var<storage, read_write> counts: array<atomic<u32>>;

// The samples sorted, four pixels at once (`shortest_half`).
var<private> sorted: array<vec4<u32>, SHORTEST_HALF_SAMPLES>;

// The middle of the shortest half of the len samples, this frame's `sample` and the ring's
// len − 1 before it (cpu::tmcsu_update::shortest_half): sorted by insertion (each sample
// carried up through the sorted ones, the smaller kept in place), then the first window of
// len/2 + 1 consecutive ones with the smallest range, and its lower middle element.
fn shortest_half(sample: vec4<u32>, ring_at: u32, slot: u32, len: u32, plane_words: u32) -> vec4<u32> {
    sorted[0] = sample;
    for (var i = 1u; i < len; i++) {
        let j = select(slot - i, slot + p.slots - i, i > slot);
        var v = unpack4(ring[ring_at + j * plane_words]);
        for (var k = 0u; k < i; k++) {
            let s = sorted[k];
            sorted[k] = min(s, v);
            v = max(s, v);
        }
        sorted[i] = v;
    }
    let h = len / 2u + 1u;
    var best = sorted[h - 1u] - sorted[0];
    var value = sorted[(h - 1u) / 2u];
    for (var i = 1u; i + h <= len; i++) {
        let range = sorted[i + h - 1u] - sorted[i];
        let shorter = range < best;
        best = select(best, range, shorter);
        value = select(value, sorted[i + (h - 1u) / 2u], shorter);
    }
    return value;
}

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
    let image = filtered[atomicLoad(&counts[COUNT_STATE_CUR]) * 5u * plane_words + at];
    let slot = atomicLoad(&counts[COUNT_STATE_RING_SLOT]);
    let reset = resets(plane, p.reset_after, p.slots);
    // A reset plane starts from B = 0 and only this frame's sample.
    let old = select(background[at], 0u, reset);
    var len = min(atomicLoad(&counts[COUNT_STATE_RING_FILL]) + 1u, p.slots);
    if (p.reset_after != 0u) {
        len = min((atomicLoad(&counts[COUNT_BG_PLANE + plane]) >> 16u) + 1u, p.slots);
        len = select(len, 1u, reset);
    }
    let x0 = wx * 4u;
    var blocked = masks[p.blocking_offset + y * p.frame.mask_row_words + (x0 >> 5u)] >> (x0 & 31u);
    let unblocked = p.motion_aware != 0u && moving();
    if (unblocked) {
        blocked = 0u;
    }
    let lanes = vec4<u32>(0u, 1u, 2u, 3u);
    let keep = ((vec4<u32>(blocked) >> lanes) & vec4<u32>(1u)) == vec4<u32>(1u);
    let b = unpack4(old);
    let sample = select(unpack4(image), b, keep);
    ring[ring_at + slot * plane_words] = pack4(sample);
    var estimate = vec4<u32>(0u);
    if (unblocked && p.shortest_half != 0u) {
        estimate = shortest_half(sample, ring_at, slot, len, plane_words);
    } else {
        // The lower median of the len samples and w_b copies of the old B, four pixels at
        // once: the largest v with count(values < v) ≤ (count − 1)/2, found from the top two
        // bits at a time (three candidates per sweep), so the ring is swept four times rather
        // than eight.
        let wanted = vec4<u32>((len + p.preservation - 1u) / 2u);
        let one = vec4<u32>(1u);
        let zero = vec4<u32>(0u);
        for (var shift = 6i; shift >= 0; shift -= 2) {
            let c1 = estimate | vec4<u32>(1u << u32(shift));
            let c2 = estimate | vec4<u32>(2u << u32(shift));
            let c3 = estimate | vec4<u32>(3u << u32(shift));
            let w = vec4<u32>(p.preservation);
            // The old B's copies and the new sample (from registers), then the ring's others.
            var n1 = select(zero, w, b < c1) + select(zero, one, sample < c1);
            var n2 = select(zero, w, b < c2) + select(zero, one, sample < c2);
            var n3 = select(zero, w, b < c3) + select(zero, one, sample < c3);
            // The len − 1 samples before this one, newest first (all of the ring once full).
            for (var i = 1u; i < len; i++) {
                let j = select(slot - i, slot + p.slots - i, i > slot);
                let v = unpack4(ring[ring_at + j * plane_words]);
                n1 += select(zero, one, v < c1);
                n2 += select(zero, one, v < c2);
                n3 += select(zero, one, v < c3);
            }
            estimate = select(estimate, c1, n1 <= wanted);
            estimate = select(estimate, c2, n2 <= wanted);
            estimate = select(estimate, c3, n3 <= wanted);
        }
    }
    let inside = vec4<u32>(x0) + lanes < vec4<u32>(p.frame.width);
    let value = select(b, estimate, !keep & inside);
    let zeros = dot(select(vec4<u32>(0u), vec4<u32>(1u), (value == vec4<u32>(0u)) & inside), vec4<u32>(1u));
    background[at] = pack4(value);
    if (zeros != 0u) {
        atomicAdd(&counts[COUNT_BZERO + plane], zeros);
    }
    if (wx == 0u && y == 0u) {
        if (reset) {
            atomicOr(&counts[COUNT_BG_RESET], 1u << plane);
        }
        if (unblocked && plane == 0u) {
            atomicStore(&counts[COUNT_BG_UNBLOCKED], 1u);
        }
    }
}
