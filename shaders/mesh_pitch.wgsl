// Mesh pitch (beyond the thesis, its 6.2; mirrors src/cpu/mesh_pitch.rs): the period of the
// net pattern from the autocorrelation of LSPD_k along rows, columns and both diagonals, at
// two scales (LSPD_k, and its OR over POOL×POOL blocks), decided and smoothed on the device.
// Three entry points, one dispatch each (indirect: a skipped frame runs none):
//   pool:      one invocation per pooled word: the OR of its POOL×POOL block of LSPD_k's
//              words, and those words copied, into `words` (pitch_masks.wgsl: so that
//              `correlate` reads both scales from one buffer, with one load a word and no
//              bounds test). With the net motion on, net_motion's `pool_pitch` writes them
//              while it pools LSPD_k for itself, and this pass is not recorded.
//   correlate: for each scale, direction, lag and band of sampled rows (one in each block of
//              ROW_STEP rows of that scale), |A∧B|, |A|, |B| of the scale's mask against itself
//              shifted by the lag, added into `scores`; one invocation per (group of 4 lags,
//              direction, band), the fine scale's first: the 4 lags share the loads of A.
//   pick:      one invocation: per scale and direction the comb of the Dice over the lags,
//              the strongest period or its lattice partner √2 times shorter, this
//              frame's result and the median over the last `window` frames (strays held
//              off while the net motion holds) into `counts`; then it clears the scores for
//              the next frame.
// With the thread mask (thread_lags > 0, src/cpu/mesh_pitch.rs `threads`), `pool` (or
// `pool_pitch`) copies it and the other sign too, `correlate` scores them as a third and a
// fourth set of curves at the fine scale's geometry after the pooled ones, and `pick`
// measures them with the pooled curves when LSPD_k's confidence is under thread_sign_below,
// taking the sign's pitch when it is higher (src/cpu/mesh_pitch.rs `pick_with_threads`).

struct Params {
    frame: Geometry,
    lspd_offset: u32,
    fine_lags: u32,
    coarse_lags: u32,
    min_pixels: u32,
    min_confidence: u32,
    window: u32,
    // Sampled rows per band of the correlate pass, and the bands of each scale.
    band_rows: u32,
    fine_bands: u32,
    coarse_bands: u32,
    // The pooled mask: width, height and words per row.
    coarse_width: u32,
    coarse_height: u32,
    coarse_row_words: u32,
    // Strays (src/cpu/mesh_pitch.rs `smooth`); `motion`: 1 when the net motion runs.
    max_jump_percent: u32,
    stray_frames: u32,
    motion: u32,
    // The V plane's two signs in the mask arena, the thread mask's lags (0: no thread mask)
    // and the LSPD_k confidence under which it may decide.
    threads_offset: u32,
    thread_lags: u32,
    thread_sign_below: u32,
    pad0: u32,
    pad1: u32,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> masks: array<u32>;
// LSPD_k's rows, then the pooled mask's (then the thread mask's and the other sign's), each
// row between PAD zero words on either side (a shifted word outside the row reads 0;
// pitch_masks.wgsl).
@group(0) @binding(2) var<storage, read_write> words: array<u32>;
// 3 counts per (scale, direction, lag), the fine scale's 4·fine_lags entries first, then the
// pooled 4·coarse_lags, then the thread mask's and the other sign's 4·thread_lags each,
// direction major; then the history ring (pitch, confidence per frame, MAX_WINDOW entries),
// its next slot, how many it holds, the strays in a row and their reference pitch.
@group(0) @binding(3) var<storage, read_write> scores: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> counts: array<atomic<u32>>;

const SQRT2_128: u32 = 181u;

fn direction(d: u32) -> vec2<i32> {
    switch d {
        case 0u: { return vec2<i32>(1, 0); }
        case 1u: { return vec2<i32>(0, 1); }
        case 2u: { return vec2<i32>(1, 1); }
        default: { return vec2<i32>(-1, 1); }
    }
}

fn fine_stride() -> u32 {
    return pitch_fine_stride(p.frame);
}

fn coarse_stride() -> u32 {
    return pitch_coarse_stride(p.coarse_row_words);
}

// Index in `words` of word 0 of row y of LSPD_k, and of the pooled mask (pitch_masks.wgsl).
fn fine_row(y: u32) -> u32 {
    return pitch_fine_row(p.frame, y);
}

fn coarse_row(y: u32) -> u32 {
    return pitch_coarse_row(p.frame, p.coarse_row_words, y);
}

fn threads_row(side: u32, y: u32) -> u32 {
    return pitch_threads_row(p.frame, p.coarse_row_words, p.coarse_height, side, y);
}

// Word q of row y of the pooled mask (src/cpu/mesh_pitch.rs `pool`): the OR of LSPD_k's
// words 4q..4q+3 over rows 4y..4y+3, each squeezed to 8 bits; those words copied as well.
// Without the net motion only: with it, net_motion's `pool_pitch` writes the same words.
@compute @workgroup_size(64)
fn pool(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= p.coarse_row_words * p.coarse_height) {
        return;
    }
    let cq = id.x % p.coarse_row_words;
    let cy = id.x / p.coarse_row_words;
    let threads_at = pitch_threads_source(p.frame, p.threads_offset);
    var out = 0u;
    for (var i = 0u; i < POOL; i++) {
        let q = POOL * cq + i;
        var m = 0u;
        for (var r = 0u; r < POOL; r++) {
            let y = POOL * cy + r;
            if (q < p.frame.mask_row_words && y < p.frame.height) {
                let w = masks[p.lspd_offset + y * p.frame.mask_row_words + q];
                words[fine_row(y) + q] = w;
                m |= w;
                if (p.thread_lags > 0u) {
                    let at = y * p.frame.mask_row_words + q;
                    words[threads_row(0u, y) + q] = masks[threads_at.x + at];
                    words[threads_row(1u, y) + q] = masks[threads_at.y + at];
                }
            }
        }
        out |= squeeze4(m) << (8u * i);
    }
    words[coarse_row(cy) + cq] = out;
}

fn valid_at(q: i32, width: u32) -> u32 {
    if (q < 0) {
        return 0u;
    }
    return valid_bits(u32(q), width);
}

fn valid4(q: vec4<i32>, width: u32) -> vec4<u32> {
    return vec4<u32>(valid_at(q.x, width), valid_at(q.y, width), valid_at(q.z, width),
                     valid_at(q.w, width));
}

// Word q (−PAD ≤ q < row words + PAD) of the rows starting at `row`, one per lag.
fn load4(row: vec4<u32>, q: vec4<i32>) -> vec4<u32> {
    let at = vec4<u32>(vec4<i32>(row) + q);
    return vec4<u32>(words[at.x], words[at.y], words[at.z], words[at.w]);
}

// Bits t..t+31 (t in 0..31) of the 64-bit run a | b << 32, per lag.
fn shifted(a: vec4<u32>, b: vec4<u32>, t: vec4<u32>) -> vec4<u32> {
    return select((a >> t) | (b << ((vec4<u32>(32u) - t) & vec4<u32>(31u))), a, t == vec4<u32>(0u));
}

fn add_counts(entry: u32, live: bool, and_: u32, a: u32, b: u32) {
    if (live) {
        let s = 3u * entry;
        atomicAdd(&scores[s], and_);
        atomicAdd(&scores[s + 1u], a);
        atomicAdd(&scores[s + 2u], b);
    }
}

@compute @workgroup_size(64)
fn correlate(@builtin(global_invocation_id) id: vec3<u32>) {
    let fine_groups = (p.fine_lags + 3u) / 4u;
    let fine = 4u * fine_groups * p.fine_bands;
    let coarse = 4u * ((p.coarse_lags + 3u) / 4u) * p.coarse_bands;
    let pooled = id.x >= fine && id.x < fine + coarse;
    var lags = p.fine_lags;
    var groups = fine_groups;
    var i = id.x;
    var width = p.frame.width;
    var height = p.frame.height;
    var row_words = p.frame.mask_row_words;
    var first_row = fine_row(0u);
    var stride = fine_stride();
    var entry0 = 0u;
    if (pooled) {
        lags = p.coarse_lags;
        groups = (lags + 3u) / 4u;
        i = id.x - fine;
        if (i >= 4u * groups * p.coarse_bands) {
            return;
        }
        width = p.coarse_width;
        height = p.coarse_height;
        row_words = p.coarse_row_words;
        first_row = coarse_row(0u);
        stride = coarse_stride();
        entry0 = 4u * p.fine_lags;
    } else if (id.x >= fine) {
        // The thread mask, then the other sign: the fine scale's geometry, their own rows
        // and entries.
        lags = p.thread_lags;
        groups = (lags + 3u) / 4u;
        let per_side = 4u * groups * p.fine_bands;
        let side = (id.x - fine - coarse) / per_side;
        i = (id.x - fine - coarse) % per_side;
        if (side >= 2u) {
            return;
        }
        first_row = threads_row(side, 0u);
        entry0 = 4u * (p.fine_lags + p.coarse_lags + side * p.thread_lags);
    }
    let per_band = 4u * groups;
    let band = i / per_band;
    let e = i % per_band;
    let d = e / groups;
    // Lags 4g + 1 ..= 4g + 4 of direction d (those past `lags` count nothing).
    let lag = vec4<u32>(4u * (e % groups)) + vec4<u32>(1u, 2u, 3u, 4u);
    let is_lag = lag <= vec4<u32>(lags);
    let dir = direction(d);
    let dx = vec4<i32>(lag) * dir.x;
    let dy = lag * u32(dir.y);
    let q0 = dx >> vec4<u32>(5u);
    let t = vec4<u32>(dx - 32 * q0);
    var and_ = vec4<u32>(0u);
    var a = vec4<u32>(0u);
    var b = vec4<u32>(0u);
    for (var r = 0u; r < p.band_rows; r++) {
        // src/cpu/mesh_pitch.rs `sampled_row`.
        let j = band * p.band_rows + r;
        let y = ROW_STEP * j + (((j * 2654435761u) >> 16u) & (ROW_STEP - 1u));
        let ty = vec4<u32>(y) + dy;
        // The sampled rows grow with r: once a lag's shifted row leaves the mask, it is out.
        let live = is_lag & (ty < vec4<u32>(height));
        if (!any(live)) {
            break;
        }
        let row_a = first_row + y * stride;
        let row_b = vec4<u32>(first_row) + min(ty, vec4<u32>(height - 1u)) * stride;
        // Word q + 1 of the shifted row is word q of the next step: one fetch per step.
        var low = load4(row_b, q0);
        var valid_low = valid4(q0, width);
        for (var wx = 0u; wx < row_words; wx++) {
            let am = vec4<u32>(words[row_a + wx]);
            let q = vec4<i32>(i32(wx)) + q0;
            let high = load4(row_b, q + 1);
            let valid_high = valid4(q + 1, width);
            let bm = shifted(low, high, t);
            let vb = shifted(valid_low, valid_high, t);
            low = high;
            valid_low = valid_high;
            let zero = vec4<u32>(0u);
            and_ += select(zero, countOneBits(am & bm), live);
            a += select(zero, countOneBits(am & vb), live);
            b += select(zero, countOneBits(bm & vec4<u32>(valid_bits(wx, width))), live);
        }
    }
    let entry = entry0 + d * lags + lag.x - 1u;
    add_counts(entry, is_lag.x, and_.x, a.x, b.x);
    add_counts(entry + 1u, is_lag.y, and_.y, a.y, b.y);
    add_counts(entry + 2u, is_lag.z, and_.z, a.z, b.z);
    add_counts(entry + 3u, is_lag.w, and_.w, a.w, b.w);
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

// The Dice of one scale and direction, lag L at index L − 1.
var<private> dv: array<i32, MAX_LAGS>;

// Dice of entry e (src/cpu/net_motion.rs `dice`), in 1/65536.
fn dice_at(e: u32) -> i32 {
    let s = 3u * e;
    let and_ = atomicLoad(&scores[s]);
    let a = atomicLoad(&scores[s + 1u]);
    let b = atomicLoad(&scores[s + 2u]);
    return i32(ratio16(and_, (a + b + 1u) / 2u));
}

// The comb of a period of t4 quarter lags over dv[0..n] (src/cpu/mesh_pitch.rs `comb`):
// (contrast, harmonics); fewer than 2 harmonics: none.
fn comb(n: u32, t4: u32) -> vec2<i32> {
    var contrast = 2147483647;
    var k = 0u;
    var first = 0;
    var second = 0;
    while (k < HARMONICS) {
        let peak_at = ((k + 1u) * t4 + 2u) / 4u;
        if (peak_at + 1u > n) {
            break;
        }
        let valley_at = max(((2u * k + 1u) * t4 + 4u) / 8u, 1u);
        let peak = max(max(dv[peak_at - 2u], dv[peak_at - 1u]), dv[peak_at]);
        if (k == 0u) {
            first = peak;
        } else if (k == 1u) {
            second = peak;
        }
        contrast = min(contrast, peak - dv[valley_at - 1u]);
        k++;
    }
    // A higher peak at 2t than at t: t is a half period (src/cpu/mesh_pitch.rs `comb`).
    if (k >= 2u) {
        contrast -= max(second - first, 0);
    }
    return vec2<i32>(contrast, i32(k));
}

const NO_COMB: i32 = -1073741824;

// src/cpu/mesh_pitch.rs `comb_contrast`.
fn comb_contrast(n: u32, t4: u32, lo4: u32, hi4: u32) -> i32 {
    if (t4 < lo4 || t4 > hi4) {
        return NO_COMB;
    }
    let c = comb(n, t4);
    return select(NO_COMB, c.x, c.y >= 2);
}

// The period of dv[0..n] among t4 = lo4..=hi4 (src/cpu/mesh_pitch.rs `period_within`):
// length in 1/16 lag and contrast; (0, 0) without a positive contrast.
fn period_within(n: u32, lo4_: u32, hi4_: u32) -> vec2<i32> {
    // At least 6: the first peak is searched one lag either side (src/cpu/mesh_pitch.rs).
    let lo4 = max(lo4_, 6u);
    let hi4 = min(hi4_, 2u * n);
    var top = NO_COMB;
    for (var t4 = lo4; t4 <= hi4; t4++) {
        top = max(top, comb_contrast(n, t4, lo4, hi4));
    }
    if (top <= 0) {
        return vec2<i32>(0);
    }
    var t4 = lo4;
    var found = false;
    for (var u = lo4; u <= hi4; u++) {
        let c = comb_contrast(n, u, lo4, hi4);
        if (4 * c >= i32(SHORTEST_QUARTERS) * top && c >= comb_contrast(n, u - 1u, lo4, hi4)
            && c > comb_contrast(n, u + 1u, lo4, hi4)) {
            t4 = u;
            found = true;
            break;
        }
    }
    if (!found) {
        for (var u = lo4; u <= hi4; u++) {
            if (comb_contrast(n, u, lo4, hi4) == top) {
                t4 = u;
                break;
            }
        }
    }
    let r = comb(n, t4);
    if (r.y < 2) {
        return vec2<i32>(0);
    }
    let harmonics = u32(r.y);
    // The last harmonic's peak, refined by a parabola through its neighbours.
    let at = (harmonics * t4 + 2u) / 4u;
    var m = at - 1u;
    for (var l = at; l <= at + 1u; l++) {
        if (dv[l - 1u] > dv[m - 1u]) {
            m = l;
        }
    }
    var lag16 = i32(SUBPIXEL * m);
    if (m >= 2u && m < n) {
        let before = dv[m - 2u];
        let v = dv[m - 1u];
        let after = dv[m];
        let curvature = 2 * v - before - after;
        if (curvature > 0) {
            lag16 += clamp(8 * (after - before) / curvature, -8, 8);
        }
    }
    return vec2<i32>(lag16 / i32(harmonics), r.x);
}

// Loads the Dice of curve c (4·scale + direction) into dv, the fine scale's curves from entry
// fine0 on with fine_n lags each (LSPD_k's or the thread mask's); returns its number of lags.
fn load_curve(c: u32, fine0: u32, fine_n: u32) -> u32 {
    let pooled = c >= 4u;
    let n = select(fine_n, p.coarse_lags, pooled);
    let first = select(fine0, 4u * p.fine_lags, pooled) + (c % 4u) * n;
    for (var i = 0u; i < n; i++) {
        dv[i] = dice_at(first + i);
    }
    return n;
}

// src/cpu/mesh_pitch.rs `length`: 1/16 lag of curve c in 1/16 px.
fn length_of(lag16: u32, c: u32) -> u32 {
    let px = select(lag16, lag16 * POOL, c >= 4u);
    return select(px, (px * SQRT2_128 + 64u) >> 7u, c % 4u >= 2u);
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

// The smoothed pitch and confidence of the ring's first `held` entries (src/cpu/mesh_pitch.rs
// `smoothed`): the lower medians of the confident pitches and of all confidences.
fn smoothed(ring: u32, held: u32) -> vec2<u32> {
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
    return vec2<u32>(lower_median(&pitches, n), lower_median(&confidences, held));
}

// This frame's measurement from the fine curves at entry fine0 (fine_n lags each) and the
// pooled ones (src/cpu/mesh_pitch.rs `pick`): (length, contrast) per scale and direction,
// fine first; (pitch16, confidence).
fn measure(fine0: u32, fine_n: u32) -> vec2<u32> {
    var frame = vec2<u32>(0u);
    // |A| at lag 1 along rows of the fine mask.
    if (atomicLoad(&scores[3u * fine0 + 1u]) >= max(p.min_pixels, 1u)) {
        var periods: array<vec2<i32>, 8>;
        var top = 0;
        var t = 8u;
        for (var c = 0u; c < 8u; c++) {
            let n = load_curve(c, fine0, fine_n);
            let r = period_within(n, 4u * select(MIN_LAG, COARSE_MIN_LAG, c >= 4u), 2u * n);
            let length = length_of(u32(r.x), c);
            periods[c] = vec2<i32>(i32(length), r.y);
            if (length > 0u && r.y > top) {
                top = r.y;
                t = c;
            }
        }
        // The strongest period, then its lattice partner: a period √2 times shorter along the
        // other family of directions at the same scale.
        if (t < 8u) {
            var best = periods[t];
            let partner16 = u32(periods[t].x) * 128u / SQRT2_128;
            let scale = t / 4u;
            for (var d = 0u; d < 4u; d++) {
                if ((d >= 2u) == (t % 4u >= 2u)) {
                    continue;
                }
                var steps16 = partner16;
                if (d >= 2u) {
                    steps16 = partner16 * 128u / SQRT2_128;
                }
                steps16 /= select(1u, POOL, scale == 1u);
                let t4 = steps16 / 4u;
                let c = 4u * scale + d;
                let n = load_curve(c, fine0, fine_n);
                let r = period_within(n, t4 * (8u - LATTICE_EIGHTHS) / 8u, t4 * (8u + LATTICE_EIGHTHS) / 8u);
                if (r.y > 0 && (best.x == periods[t].x || r.y > best.y)) {
                    best = vec2<i32>(i32(length_of(u32(r.x), c)), r.y);
                }
            }
            frame = vec2<u32>(u32(best.x), (u32(best.y) * 1000u) >> 16u);
        }
    }
    return frame;
}

@compute @workgroup_size(1)
fn pick() {
    var frame = measure(0u, p.fine_lags);
    // The sign's, when LSPD_k's is weak (src/cpu/mesh_pitch.rs `pick_with_threads`): the
    // thread mask's, or the other sign's where both are confident and it is longer.
    if (p.thread_lags > 0u && frame.y < p.thread_sign_below) {
        let sparser0 = 4u * (p.fine_lags + p.coarse_lags);
        var by_sign = measure(sparser0, p.thread_lags);
        let other = measure(sparser0 + 4u * p.thread_lags, p.thread_lags);
        if (by_sign.y >= p.min_confidence && other.y >= p.min_confidence
            && other.x * 100u > by_sign.x * DENSER_LONGER_PERCENT) {
            by_sign = other;
        }
        if (by_sign.y > frame.y) {
            frame = by_sign;
        }
    }
    // The history ring (src/cpu/mesh_pitch.rs `smooth`): its next slot, how many it holds,
    // the strays in a row and the reference after it.
    let ring = 12u * (p.fine_lags + p.coarse_lags + 2u * p.thread_lags);
    let at = ring + 2u * MAX_WINDOW;
    var head = atomicLoad(&scores[at]);
    var held = atomicLoad(&scores[at + 1u]);
    // A stray: the net motion holds and a confident pitch is more than max_jump_percent off
    // the reference (the last smoothed pitch, kept over weak frames while the motion holds).
    let last = atomicLoad(&scores[at + 3u]);
    let moving = p.motion != 0u && (atomicLoad(&counts[COUNT_MOTION_CONFIDENCE]) >> 16u) == 0u;
    let jump = max(frame.x, last) - min(frame.x, last);
    let stray = moving && p.max_jump_percent > 0u && last > 0u && frame.x > 0u
        && frame.y >= p.min_confidence && jump * 100u > last * p.max_jump_percent;
    var strays = select(0u, atomicLoad(&scores[at + 2u]) + 1u, stray);
    if (stray && strays >= p.stray_frames) {
        // The pitch did change: start over.
        head = 0u;
        held = 0u;
        strays = 0u;
    }
    if (strays == 0u) {
        atomicStore(&scores[ring + 2u * head], frame.x);
        atomicStore(&scores[ring + 2u * head + 1u], frame.y);
        head = (head + 1u) % p.window;
        held = min(held + 1u, p.window);
    }
    atomicStore(&scores[at], head);
    atomicStore(&scores[at + 1u], held);
    atomicStore(&scores[at + 2u], strays);
    let result = smoothed(ring, held);
    if (result.x > 0u || !moving) {
        atomicStore(&scores[at + 3u], result.x);
    }
    atomicStore(&counts[COUNT_PITCH_FRAME], frame.x);
    atomicStore(&counts[COUNT_PITCH_FRAME_CONFIDENCE], frame.y);
    atomicStore(&counts[COUNT_PITCH], result.x);
    atomicStore(&counts[COUNT_PITCH_CONFIDENCE], result.y);
    for (var i = 0u; i < ring; i++) {
        atomicStore(&scores[i], 0u);
    }
}
