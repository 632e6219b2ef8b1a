// Single differencing in net coordinates (beyond the thesis; CPU mirror
// src/cpu/net_difference.rs, which states the rule): SD'_k(x, y) = OR over the planes of
// DDT(I_k(x, y) − I_(k−1)(x − dx, y − dy)) with step 4's thresholds, a source outside the
// frame giving 0, SD'_k = SD_k when the motion is lost. The motion is the one net_motion left
// in the counts this frame. One invocation per mask word (32 pixels): per plane, its eight
// words of I_k and the source words of I_(k−1), funnel-shifted. I_k and I_(k−1) are the two
// halves of the filtered planes (`current` and `previous` both bind them), I_k in half
// COUNT_STATE_CUR (the frame state).

struct Params {
    frame: Geometry,
    // Words of one u8 plane (the five follow one another).
    plane_words: u32,
    sd_offset: u32,
    out_offset: u32,
    // 1 when the net_motion stage runs (else the motion is lost).
    motion: u32,
    // Per plane (lower, upper, 0, 0).
    th: array<vec4<u32>, 5>,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> current: array<u32>;
@group(0) @binding(2) var<storage, read> previous: array<u32>;
@group(0) @binding(3) var<storage, read_write> masks: array<u32>;
@group(0) @binding(4) var<storage, read> counts: array<u32>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y = id.y;
    if (wx >= p.frame.mask_row_words || y >= p.frame.height) {
        return;
    }
    let at = y * p.frame.mask_row_words + wx;
    let lost = p.motion == 0u || (counts[COUNT_MOTION_CONFIDENCE] >> 16u) != 0u;
    let dx = bitcast<i32>(counts[COUNT_MOTION_DX]);
    let dy = bitcast<i32>(counts[COUNT_MOTION_DY]);
    let sy = i32(y) - dy;
    if (lost) {
        masks[p.out_offset + at] = masks[p.sd_offset + at];
        return;
    }
    let cur = counts[COUNT_STATE_CUR];
    let cur_half = cur * 5u * p.plane_words;
    let prev_half = (1u - cur) * 5u * p.plane_words;
    var out = 0u;
    if (sy >= 0 && sy < i32(p.frame.height)) {
        let row = y * p.frame.plane_row_words;
        let src_row = u32(sy) * p.frame.plane_row_words;
        let last = i32(p.frame.plane_row_words) - 1;
        let words = min(8u, p.frame.plane_row_words - 8u * wx);
        for (var k = 0u; k < words; k++) {
            let pw = 8u * wx + k;
            // Source bytes sx0 .. sx0 + 3, the ones inside the frame flagged.
            let sx0 = i32(4u * pw) - dx;
            var ok = 0u;
            for (var i = 0; i < 4; i++) {
                let sx = sx0 + i;
                ok |= select(0u, 1u << u32(i), sx >= 0 && sx < i32(p.frame.width));
            }
            let w0 = (sx0 - ((sx0 % 4) + 4) % 4) / 4;
            let shift = u32(sx0 - 4 * w0);
            let a_at = src_row + u32(clamp(w0, 0, last));
            let b_at = src_row + u32(clamp(w0 + 1, 0, last));
            var bits = 0u;
            for (var c = 0u; c < 5u; c++) {
                let base = c * p.plane_words;
                let a = previous[prev_half + base + a_at];
                let b = previous[prev_half + base + b_at];
                let hi = select(b << (32u - 8u * shift), 0u, shift == 0u);
                let before = unpack4((a >> (8u * shift)) | hi);
                let now = unpack4(current[cur_half + base + row + pw]);
                bits |= bits4(ddt4(vec4<i32>(now) - vec4<i32>(before), p.th[c].x, p.th[c].y));
            }
            out |= (bits & ok) << (4u * k);
        }
    }
    masks[p.out_offset + at] = out & valid_bits(wx, p.frame.width);
}
