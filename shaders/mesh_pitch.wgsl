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
//              ROW_STEP rows at the fine scale, every row at the coarse: COARSE_ROW_STEP),
//              |A∧B|, |A|, |B| of the scale's mask against itself
//              shifted by the lag, added into `pitch_scores`; one invocation per (group of 4 lags,
//              direction, band), the fine scale's first: the 4 lags share the loads of A.
//   pick:      one invocation (pitch_pick.wgsl; with the net motion on, net_motion.wgsl's
//              `refine_pick` runs it instead): per scale and direction the comb of the Dice
//              over the lags, the strongest period or its lattice partner √2 times shorter, this
//              frame's result and the median over the last `window` frames (strays held
//              off while the net motion holds) into `counts`; then it clears the pitch_scores for
//              the next frame.
// With the thread mask (thread_lags > 0, src/cpu/mesh_pitch.rs `threads`), `pool` (or
// `pool_pitch`) copies it and the other sign too, `correlate` pitch_scores them as a third and a
// fourth set of curves at the fine scale's geometry after the pooled ones, and `pick`
// measures them with the pooled curves when LSPD_k's confidence is under thread_sign_below,
// taking the sign's pitch when it is higher (src/cpu/mesh_pitch.rs `pick_with_threads`).

struct Params {
    frame: Geometry,
    lspd_offset: u32,
    // Sampled rows per band of the correlate pass, and the bands of each scale.
    band_rows: u32,
    fine_bands: u32,
    coarse_bands: u32,
    // The pooled mask: width, height and words per row.
    coarse_width: u32,
    coarse_height: u32,
    coarse_row_words: u32,
    // The V plane's two signs in the mask arena.
    threads_offset: u32,
    // The lags, the confidence floor, the smoothing and the thread mask's rule
    // (pitch_pick.wgsl), which correlate reads too.
    pick: PitchPick,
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
// its next slot, how many it holds, the frames held off in a row, the strays' reference
// pitch and the challenger (its pitch, how many; src/cpu/mesh_pitch.rs `PitchHistory`).
@group(0) @binding(3) var<storage, read_write> pitch_scores: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> counts: array<atomic<u32>>;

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
                if (p.pick.thread_lags > 0u) {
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
        atomicAdd(&pitch_scores[s], and_);
        atomicAdd(&pitch_scores[s + 1u], a);
        atomicAdd(&pitch_scores[s + 2u], b);
    }
}

@compute @workgroup_size(64)
fn correlate(@builtin(global_invocation_id) id: vec3<u32>) {
    let fine_groups = (p.pick.fine_lags + 3u) / 4u;
    let fine = 4u * fine_groups * p.fine_bands;
    let coarse = 4u * ((p.pick.coarse_lags + 3u) / 4u) * p.coarse_bands;
    let pooled = id.x >= fine && id.x < fine + coarse;
    var lags = p.pick.fine_lags;
    var groups = fine_groups;
    var i = id.x;
    var width = p.frame.width;
    var height = p.frame.height;
    var row_words = p.frame.mask_row_words;
    var first_row = fine_row(0u);
    var stride = fine_stride();
    var entry0 = 0u;
    if (pooled) {
        lags = p.pick.coarse_lags;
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
        entry0 = 4u * p.pick.fine_lags;
    } else if (id.x >= fine) {
        // The thread mask, then the other sign: the fine scale's geometry, their own rows
        // and entries.
        lags = p.pick.thread_lags;
        groups = (lags + 3u) / 4u;
        let per_side = 4u * groups * p.fine_bands;
        let side = (id.x - fine - coarse) / per_side;
        i = (id.x - fine - coarse) % per_side;
        if (side >= 2u) {
            return;
        }
        first_row = threads_row(side, 0u);
        entry0 = 4u * (p.pick.fine_lags + p.pick.coarse_lags + side * p.pick.thread_lags);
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
    // The coarse scale samples every row (COARSE_ROW_STEP): its mask is small.
    let step = select(ROW_STEP, COARSE_ROW_STEP, pooled);
    for (var r = 0u; r < p.band_rows; r++) {
        // src/cpu/mesh_pitch.rs `sampled_row`.
        let j = band * p.band_rows + r;
        let y = step * j + (((j * 2654435761u) >> 16u) & (step - 1u));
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

@compute @workgroup_size(1)
fn pick() {
    pk = p.pick;
    pitch_pick();
}
