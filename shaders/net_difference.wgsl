// Single differencing in net coordinates (beyond the thesis; CPU mirror
// src/cpu/net_difference.rs, which states the rule): SD'_k(x, y) = OR over the planes of
// DDT(I_k(x, y) − I_(k−1)(x − dx, y − dy)) with step 4's thresholds, a source outside the
// frame giving 0, SD'_k = SD_k when the motion is lost. The motion is the one net_motion left
// in the counts this frame. Computed by the foreground pass, which takes it (no dispatch of
// its own): included by foreground.wgsl, it reads the includer's `filtered` (both halves of
// the filtered planes, I_k in half COUNT_STATE_CUR, the frame state) and `counts` (atomic).
// One mask word (32 pixels) per call: per plane, its eight words of I_k and the source words
// of I_(k−1), funnel-shifted.

struct NetDifference {
    // Words of one u8 plane (the five follow one another).
    plane_words: u32,
    // Where SD'_k is kept (the stage image, the parity tests); 0xffffffff: off.
    out_offset: u32,
    // 1 when the net_motion stage runs (else the motion is lost).
    motion: u32,
    pad: u32,
    // Per plane (lower, upper, 0, 0).
    th: array<vec4<u32>, 5>,
}

// SD'_k of mask word (wx, y); `sd`: SD_k's word there.
fn net_difference(q: NetDifference, wx: u32, y: u32, sd: u32) -> u32 {
    let lost = q.motion == 0u || (atomicLoad(&counts[COUNT_MOTION_CONFIDENCE]) >> 16u) != 0u;
    if (lost) {
        return sd;
    }
    let dx = bitcast<i32>(atomicLoad(&counts[COUNT_MOTION_DX]));
    let dy = bitcast<i32>(atomicLoad(&counts[COUNT_MOTION_DY]));
    let sy = i32(y) - dy;
    let cur = atomicLoad(&counts[COUNT_STATE_CUR]);
    let cur_half = cur * 5u * q.plane_words;
    let prev_half = (1u - cur) * 5u * q.plane_words;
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
                let base = c * q.plane_words;
                let a = filtered[prev_half + base + a_at];
                let b = filtered[prev_half + base + b_at];
                let hi = select(b << (32u - 8u * shift), 0u, shift == 0u);
                let before = unpack4((a >> (8u * shift)) | hi);
                let now = unpack4(filtered[cur_half + base + row + pw]);
                bits |= bits4(ddt4(vec4<i32>(now) - vec4<i32>(before), q.th[c].x, q.th[c].y));
            }
            out |= (bits & ok) << (4u * k);
        }
    }
    return out & valid_bits(wx, p.frame.width);
}
