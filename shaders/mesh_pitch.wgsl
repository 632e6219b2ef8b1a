// Mesh pitch (beyond the thesis, its 6.2; mirrors src/cpu/mesh_pitch.rs): the period of the
// net pattern from the autocorrelation of LSPD_k along rows, columns and both diagonals,
// decided and smoothed on the device. Two entry points, one dispatch each (indirect: a
// skipped frame runs none):
//   correlate: for each direction, lag 1..max_lag and band of sampled rows (one in each block
//              of ROW_STEP rows), |A∧B|, |A|, |B| of LSPD_k against itself shifted by the lag, added into
//              `scores`; one invocation per (lag, direction, band).
//   pick:      one invocation: per direction the first prominent peak of the Dice over the
//              lags, the shortest period of the prominent directions, this frame's result and
//              the median over the last `window` frames into `counts`; then it clears the
//              scores for the next frame.

struct Params {
    frame: Geometry,
    lspd_offset: u32,
    max_lag: u32,
    min_pixels: u32,
    min_confidence: u32,
    window: u32,
    // Sampled rows per band of the correlate pass, and the number of bands.
    band_rows: u32,
    bands: u32,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> masks: array<u32>;
// 3 counts per (direction, lag), direction major; then the history ring (pitch, confidence
// per frame, MAX_WINDOW entries), its next slot and how many it holds.
@group(0) @binding(2) var<storage, read_write> scores: array<atomic<u32>>;
@group(0) @binding(3) var<storage, read_write> counts: array<atomic<u32>>;

const SQRT2_128: u32 = 181u;

fn direction(d: u32) -> vec2<i32> {
    switch d {
        case 0u: { return vec2<i32>(1, 0); }
        case 1u: { return vec2<i32>(0, 1); }
        case 2u: { return vec2<i32>(1, 1); }
        default: { return vec2<i32>(-1, 1); }
    }
}

// Word q of row y of LSPD_k (0 outside the row).
fn fetch(y: u32, q: i32) -> u32 {
    if (q < 0 || u32(q) >= p.frame.mask_row_words) {
        return 0u;
    }
    return masks[p.lspd_offset + y * p.frame.mask_row_words + u32(q)];
}

fn valid_at(q: i32) -> u32 {
    if (q < 0) {
        return 0u;
    }
    return valid_bits(u32(q), p.frame.width);
}

// Bits t..t+31 (t in 0..31) of the 64-bit run a | b << 32.
fn shifted(a: u32, b: u32, t: u32) -> u32 {
    return select((a >> t) | (b << ((32u - t) & 31u)), a, t == 0u);
}

@compute @workgroup_size(64)
fn correlate(@builtin(global_invocation_id) id: vec3<u32>) {
    let per_band = 4u * p.max_lag;
    let band = id.x / per_band;
    if (band >= p.bands) {
        return;
    }
    let e = id.x % per_band;
    let lag = i32(e % p.max_lag) + 1;
    let shift = direction(e / p.max_lag) * lag;
    let q0 = shift.x >> 5u;
    let t = u32(shift.x - 32 * q0);
    var and_ = 0u;
    var a = 0u;
    var b = 0u;
    for (var r = 0u; r < p.band_rows; r++) {
        // src/cpu/mesh_pitch.rs `sampled_row`.
        let j = band * p.band_rows + r;
        let y = ROW_STEP * j + (((j * 2654435761u) >> 16u) & 3u);
        let ty = y + u32(shift.y);
        if (ty >= p.frame.height) {
            break;
        }
        for (var wx = 0u; wx < p.frame.mask_row_words; wx++) {
            let q = i32(wx) + q0;
            let am = masks[p.lspd_offset + y * p.frame.mask_row_words + wx];
            let bm = shifted(fetch(ty, q), fetch(ty, q + 1), t);
            let vb = shifted(valid_at(q), valid_at(q + 1), t);
            and_ += countOneBits(am & bm);
            a += countOneBits(am & vb);
            b += countOneBits(bm & valid_bits(wx, p.frame.width));
        }
    }
    let s = 3u * e;
    atomicAdd(&scores[s], and_);
    atomicAdd(&scores[s + 1u], a);
    atomicAdd(&scores[s + 2u], b);
}

// num·65536/den for num ≤ den < 2^24 (src/cpu/net_motion.rs `ratio16`).
fn ratio16(num: u32, den: u32) -> u32 {
    if (den == 0u) {
        return 0u;
    }
    let hi = (num << 8u) / den;
    let rem = (num << 8u) % den;
    return (hi << 8u) | ((rem << 8u) / den);
}

// Dice of lag index i (lag i + 1) of direction d, in 1/65536.
fn dice_at(d: u32, i: u32) -> i32 {
    let s = 3u * (d * p.max_lag + i);
    let and_ = atomicLoad(&scores[s]);
    let a = atomicLoad(&scores[s + 1u]);
    let b = atomicLoad(&scores[s + 2u]);
    return i32(ratio16(and_, (a + b + 1u) / 2u));
}

// Whether lag index i of direction d is a local maximum in the range a period may have.
fn is_peak(d: u32, i: u32, v: i32) -> bool {
    if (i < 1u || i + 1u >= p.max_lag || i + 1u < MIN_LAG) {
        return false;
    }
    return v > dice_at(d, i - 1u) && v >= dice_at(d, i + 1u);
}

// Direction d's period (src/cpu/mesh_pitch.rs `direction_period`): length in 1/16 px and
// prominence; (0, 0) without a peak.
fn period(d: u32) -> vec2<u32> {
    var top = 0;
    var low = 2147483647;
    for (var i = 0u; i < p.max_lag; i++) {
        let v = dice_at(d, i);
        if (is_peak(d, i, v)) {
            top = max(top, v - low);
        }
        low = min(low, v);
    }
    low = 2147483647;
    var at = 0u;
    var prominence = 0;
    for (var i = 0u; i < p.max_lag; i++) {
        let v = dice_at(d, i);
        if (prominence == 0 && is_peak(d, i, v) && v - low > 0 && 4 * (v - low) >= i32(PEAK_QUARTERS) * top) {
            at = i;
            prominence = v - low;
        }
        low = min(low, v);
    }
    if (prominence == 0) {
        return vec2<u32>(0u);
    }
    let v = dice_at(d, at);
    let before = dice_at(d, at - 1u);
    let after = dice_at(d, at + 1u);
    let offset = 8 * (after - before) / (2 * v - before - after);
    var length = u32(i32(SUBPIXEL) * i32(at + 1u) + offset);
    if (d >= 2u) {
        length = (length * SQRT2_128 + 64u) >> 7u;
    }
    return vec2<u32>(length, u32(prominence));
}

// The lower median of the first n values.
fn lower_median(v: ptr<function, array<u32, MAX_WINDOW>>, n: u32) -> u32 {
    if (n == 0u) {
        return 0u;
    }
    for (var i = 1u; i < n; i++) {
        let x = (*v)[i];
        var j = i;
        while (j > 0u && (*v)[j - 1u] > x) {
            (*v)[j] = (*v)[j - 1u];
            j--;
        }
        (*v)[j] = x;
    }
    return (*v)[(n - 1u) / 2u];
}

@compute @workgroup_size(1)
fn pick() {
    // This frame's measurement (src/cpu/mesh_pitch.rs `pick`).
    var frame = vec2<u32>(0u);
    if (atomicLoad(&scores[1]) >= max(p.min_pixels, 1u)) {
        var periods: array<vec2<u32>, 4>;
        var top = 0u;
        for (var d = 0u; d < 4u; d++) {
            periods[d] = period(d);
            top = max(top, periods[d].y);
        }
        for (var d = 0u; d < 4u; d++) {
            let c = periods[d];
            if (c.y > 0u && 4u * c.y >= PEAK_QUARTERS * top && (frame.x == 0u || c.x < frame.x)) {
                frame = c;
            }
        }
        frame.y = (frame.y * 1000u) >> 16u;
    }
    // The history ring (src/cpu/mesh_pitch.rs `smooth`).
    let ring = 12u * p.max_lag;
    let head = atomicLoad(&scores[ring + 2u * MAX_WINDOW]);
    let held = min(atomicLoad(&scores[ring + 2u * MAX_WINDOW + 1u]) + 1u, p.window);
    atomicStore(&scores[ring + 2u * head], frame.x);
    atomicStore(&scores[ring + 2u * head + 1u], frame.y);
    atomicStore(&scores[ring + 2u * MAX_WINDOW], (head + 1u) % p.window);
    atomicStore(&scores[ring + 2u * MAX_WINDOW + 1u], held);
    var pitches: array<u32, MAX_WINDOW>;
    var confidences: array<u32, MAX_WINDOW>;
    var n = 0u;
    for (var j = 0u; j < held; j++) {
        let pitch = atomicLoad(&scores[ring + 2u * j]);
        let conf = atomicLoad(&scores[ring + 2u * j + 1u]);
        confidences[j] = conf;
        if (pitch > 0u && conf >= p.min_confidence) {
            pitches[n] = pitch;
            n++;
        }
    }
    atomicStore(&counts[COUNT_PITCH_FRAME], frame.x);
    atomicStore(&counts[COUNT_PITCH_FRAME_CONFIDENCE], frame.y);
    atomicStore(&counts[COUNT_PITCH], lower_median(&pitches, n));
    atomicStore(&counts[COUNT_PITCH_CONFIDENCE], lower_median(&confidences, held));
    for (var i = 0u; i < ring; i++) {
        atomicStore(&scores[i], 0u);
    }
}
