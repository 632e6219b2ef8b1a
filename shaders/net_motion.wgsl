// Net motion (beyond the thesis, its 6.4; mirrors src/cpu/net_motion.rs): the shift that best
// overlays LSPD_{k−1} on LSPD_k, coarse to fine, decided on the device. Three entry points,
// one dispatch each (all indirect: a skipped frame runs none):
//   pool:   LSPD_k made (lspd_word.wgsl, from the five sharpness masks: the LSPD stage
//           records no pass of its own then), written and counted, copied into the history
//           slot `cur` (the frame state's COUNT_STATE_CUR, as for the filtered planes) and
//           pooled into cells of 4×4 pixels
//           (set when at least pool_min are set), one invocation per pooled word; the
//           coarse counts cleared. With the mesh pitch on, its entry point `pool_pitch`
//           takes the place of `pool` and also writes the mesh pitch's copies of LSPD_k
//           (pitch_masks.wgsl: the words as read, and their OR over the same 4×4 cells),
//           which the mesh pitch's own `pool` pass would otherwise read LSPD_k again for.
//   coarse: every shift of up to rc cells each way over the whole pooled masks: |A∧B|, |A|,
//           |B| of the overlap, added into `scores`; one
//           invocation per 16 shifts of dx, one dy and one band of rows.
//   refine: one workgroup (`refine_pick` with the mesh pitch on: then the mesh pitch's pick
//           after it, pitch_pick.wgsl): the coarse pick (near-ties go to the shift nearest
//           the prior), the shifts within ±2 pixels of it and of the prior at full resolution on the central
//           half of the frame, the final pick, its confidence, the result in `counts` and the
//           prior for the next frame; then (`motion.similarity`) the shifts within ±6 pixels
//           of that pick on two side windows, whose difference gives the roll and zoom.
// Shifts of a row are read from three consecutive words (`shifted`), so any dx works.

struct Params {
    frame: Geometry,
    lspd_offset: u32,
    // The five sharpness masks LSPD_k is made from, mask_words apart, and its median size.
    sharp_offset: u32,
    mask_words: u32,
    median_size: u32,
    // The pooled masks: width, height (cells), words per row.
    pooled_width: u32,
    pooled_height: u32,
    pooled_row_words: u32,
    rc: i32,
    pool_min: u32,
    tie_permille: u32,
    min_pixels: u32,
    min_confidence: u32,
    // min_pixels for a side window of the similarity.
    side_min_pixels: u32,
    // Whether there is a k−1.
    has_previous: u32,
    // Rows per band of the coarse pass.
    band_rows: u32,
    // The similarity's side windows (src/cpu/net_motion.rs `side_windows`): first mask word of
    // the left and the right one, words each (0: no similarity).
    side_left: u32,
    side_right: u32,
    side_words: u32,
    // The V plane's two signs in the arena, which `pool_pitch` copies for the
    // mesh pitch (pitch_masks.wgsl); NO_THREADS: none.
    threads_offset: u32,
    pad0: u32,
    // The mesh pitch's pick, which `refine_pick` runs (pitch_pick.wgsl).
    pitch: PitchPick,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read_write> masks: array<u32>;
// LSPD history (two frames), then the pooled history (two frames).
@group(0) @binding(2) var<storage, read_write> history: array<u32>;
// 3 counts per coarse shift (dy major), then the prior (dx, dy as i32 bits).
@group(0) @binding(3) var<storage, read_write> scores: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> counts: array<atomic<u32>>;
// The mesh pitch's copies of LSPD_k (pitch_masks.wgsl), written by `pool_pitch` only (a
// placeholder word without the mesh pitch).
@group(0) @binding(5) var<storage, read_write> pitch_words: array<u32>;
// The mesh pitch's scores (its correlate pass's counts, then its history ring), which
// `refine_pick` picks from; a placeholder word without the mesh pitch.
@group(0) @binding(6) var<storage, read_write> pitch_scores: array<atomic<u32>>;

const FINE_RADIUS: i32 = 2;
const WG: u32 = 64u;

// Which history slot receives frame k (the other holds k − 1).
fn cur_slot() -> u32 {
    return atomicLoad(&counts[COUNT_STATE_CUR]);
}

fn lspd_slot(slot: u32) -> u32 {
    return slot * p.frame.mask_row_words * p.frame.height;
}

fn pooled_slot(slot: u32) -> u32 {
    return 2u * p.frame.mask_row_words * p.frame.height + slot * p.pooled_row_words * p.pooled_height;
}

fn n_shifts() -> u32 {
    let n = u32(2 * p.rc + 1);
    return n * n;
}

// Word q of row y of a mask (0 outside the row).
fn fetch(base: u32, stride: u32, y: u32, q: i32) -> u32 {
    if (q < 0 || u32(q) >= stride) {
        return 0u;
    }
    return history[base + y * stride + u32(q)];
}

// Valid-bit mask of word q of a row of `width` pixels (0 outside the row).
fn valid_at(q: i32, width: u32) -> u32 {
    if (q < 0) {
        return 0u;
    }
    return valid_bits(u32(q), width);
}

// Bits t..t+31 (t in 0..63) of the 96-bit run a | b << 32 | c << 64, for four t at once.
fn shifted(a: u32, b: u32, c: u32, t: vec4<u32>) -> vec4<u32> {
    let hi = t >= vec4<u32>(32u);
    let lo_word = select(vec4<u32>(a), vec4<u32>(b), hi);
    let hi_word = select(vec4<u32>(b), vec4<u32>(c), hi);
    let s = t & vec4<u32>(31u);
    let joined = (lo_word >> s) | (hi_word << (vec4<u32>(32u) - s));
    return select(joined, lo_word, s == vec4<u32>(0u));
}

fn dice(and_: u32, a: u32, b: u32) -> u32 {
    return ratio16(and_, (a + b + 1u) / 2u);
}

// Set pixels of each 4-pixel group of a word, one count per byte for the even and the odd
// groups.
fn nibble_counts(x: u32) -> vec2<u32> {
    var v = x - ((x >> 1u) & 0x55555555u);
    v = (v & 0x33333333u) + ((v >> 2u) & 0x33333333u);
    return vec2<u32>(v & 0x0f0f0f0fu, (v >> 4u) & 0x0f0f0f0fu);
}

// Pools the pooled word at (wx, cy) into the history; with `pitch` (a literal at each entry
// point, so the compiler drops the unused side) the mesh pitch's copies of the same 16 LSPD_k
// words (and of the V plane's two signs) too (mesh_pitch.wgsl's `pool` for the pooled word at the
// same place: CELL = POOL).
fn pool_word(id: vec3<u32>, groups: vec3<u32>, pitch: bool) {
    // This frame's coarse counts start at 0 (the prior after them stays).
    let row = 8u * groups.x;
    for (var i = id.y * row + id.x; i < 3u * n_shifts(); i += row * 8u * groups.y) {
        atomicStore(&scores[i], 0u);
    }
    let wx = id.x;
    let cy = id.y;
    if (wx >= p.pooled_row_words || cy >= p.pooled_height) {
        return;
    }
    // The pooled word holds cells 32·wx.. : pixels 128·wx.., mask words 4·wx..4·wx + 3.
    let threads = pitch && p.threads_offset != NO_THREADS;
    var threads_at = vec2<u32>(0u);
    if (threads) {
        threads_at = pitch_threads_source(p.frame, p.threads_offset);
    }
    var word = 0u;
    var or_word = 0u;
    var lspd_count = 0u;
    for (var j = 0u; j < 4u; j++) {
        let q = 4u * wx + j;
        if (q >= p.frame.mask_row_words) {
            break;
        }
        var sum = vec2<u32>(0u);
        var or_ = 0u;
        for (var r = 0u; r < CELL; r++) {
            let y = CELL * cy + r;
            if (y >= p.frame.height) {
                break;
            }
            let m = lspd_word(p.frame, p.sharp_offset, p.mask_words, p.median_size, q, y);
            masks[p.lspd_offset + y * p.frame.mask_row_words + q] = m;
            lspd_count += countOneBits(m);
            history[lspd_slot(cur_slot()) + y * p.frame.mask_row_words + q] = m;
            if (pitch) {
                pitch_words[pitch_fine_row(p.frame, y) + q] = m;
                if (threads) {
                    let at = y * p.frame.mask_row_words + q;
                    let w = p.pooled_row_words;
                    let h = p.pooled_height;
                    let thread_row = pitch_threads_row(p.frame, w, h, 0u, y);
                    let other_row = pitch_threads_row(p.frame, w, h, 1u, y);
                    pitch_words[thread_row + q] = masks[threads_at.x + at];
                    pitch_words[other_row + q] = masks[threads_at.y + at];
                }
            }
            or_ |= m;
            sum += nibble_counts(m);
        }
        or_word |= squeeze4(or_) << (8u * j);
        // Cell 8j + 2i is byte i of sum.x, cell 8j + 2i + 1 byte i of sum.y.
        for (var i = 0u; i < 4u; i++) {
            let e = (sum.x >> (8u * i)) & 0xffu;
            let o = (sum.y >> (8u * i)) & 0xffu;
            word |= select(0u, 1u, e >= p.pool_min) << (8u * j + 2u * i);
            word |= select(0u, 1u, o >= p.pool_min) << (8u * j + 2u * i + 1u);
        }
    }
    if (lspd_count != 0u) {
        atomicAdd(&counts[COUNT_LSPD], lspd_count);
    }
    history[pooled_slot(cur_slot()) + cy * p.pooled_row_words + wx] = word & valid_bits(wx, p.pooled_width);
    if (pitch) {
        pitch_words[pitch_coarse_row(p.frame, p.pooled_row_words, cy) + wx] = or_word;
    }
}

@compute @workgroup_size(8, 8)
fn pool(@builtin(global_invocation_id) id: vec3<u32>,
        @builtin(num_workgroups) groups: vec3<u32>) {
    pool_word(id, groups, false);
}

// `pool` and the mesh pitch's pooling in one pass, when both stages are on.
@compute @workgroup_size(8, 8)
fn pool_pitch(@builtin(global_invocation_id) id: vec3<u32>,
              @builtin(num_workgroups) groups: vec3<u32>) {
    pool_word(id, groups, true);
}

// Accumulated counts of four shifts.
struct Acc {
    and_: vec4<u32>,
    a: vec4<u32>,
    b: vec4<u32>,
}

// Adds the prev word `pw` (word wx) against the current row's words from q0 on (a, b, c)
// at shift offsets t, with `va`, `vb`, `vc` the valid bits of those words and `vw` of wx.
fn acc_word(acc: Acc, pw: u32, vw: u32, a: u32, b: u32, c: u32, va: u32, vb: u32, vc: u32,
            t: vec4<u32>, live: vec4<bool>) -> Acc {
    let s = shifted(a, b, c, t) & vec4<u32>(vw);
    let v = shifted(va, vb, vc, t);
    let prev = vec4<u32>(pw);
    var r = acc;
    r.and_ += select(vec4<u32>(0u), countOneBits(prev & s), live);
    r.a += select(vec4<u32>(0u), countOneBits(prev & v), live);
    r.b += select(vec4<u32>(0u), countOneBits(s), live);
    return r;
}

@compute @workgroup_size(64)
fn coarse(@builtin(global_invocation_id) id: vec3<u32>) {
    // Lanes in order of dx group, then dy, then band (neighbouring lanes share their rows).
    let n = u32(2 * p.rc + 1);
    let groups = (n + 15u) / 16u;
    let group = id.x % groups;
    let dyi = (id.x / groups) % n;
    let band = id.x / (groups * n);
    if (band * p.band_rows >= p.pooled_height) {
        return;
    }
    let dy = i32(dyi) - p.rc;
    let d0 = i32(16u * group) - p.rc;
    // Words from q0 = floor(d0 / 32) hold every shift of the group: offsets t = d0 + j − 32·q0.
    let q0 = d0 >> 5u;
    let t0 = vec4<u32>(u32(d0 - 32 * q0)) + vec4<u32>(0u, 1u, 2u, 3u);
    let first = vec4<u32>(16u * group) + vec4<u32>(0u, 1u, 2u, 3u);
    let n4 = vec4<u32>(n);
    var acc0 = Acc(vec4<u32>(0u), vec4<u32>(0u), vec4<u32>(0u));
    var acc1 = acc0;
    var acc2 = acc0;
    var acc3 = acc0;
    let prev = pooled_slot(1u - cur_slot());
    let cur = pooled_slot(cur_slot());
    let y0 = band * p.band_rows;
    let y1 = min(y0 + p.band_rows, p.pooled_height);
    for (var y = y0; y < y1; y++) {
        let ty = i32(y) + dy;
        if (ty < 0 || ty >= i32(p.pooled_height)) {
            continue;
        }
        var a = fetch(cur, p.pooled_row_words, u32(ty), q0);
        var b = fetch(cur, p.pooled_row_words, u32(ty), q0 + 1);
        var va = valid_at(q0, p.pooled_width);
        var vb = valid_at(q0 + 1, p.pooled_width);
        for (var wx = 0u; wx < p.pooled_row_words; wx++) {
            let q = i32(wx) + q0 + 2;
            let c = fetch(cur, p.pooled_row_words, u32(ty), q);
            let vc = valid_at(q, p.pooled_width);
            let pw = history[prev + y * p.pooled_row_words + wx];
            let vw = valid_bits(wx, p.pooled_width);
            acc0 = acc_word(acc0, pw, vw, a, b, c, va, vb, vc, t0, first < n4);
            acc1 = acc_word(acc1, pw, vw, a, b, c, va, vb, vc, t0 + 4u, first + 4u < n4);
            acc2 = acc_word(acc2, pw, vw, a, b, c, va, vb, vc, t0 + 8u, first + 8u < n4);
            acc3 = acc_word(acc3, pw, vw, a, b, c, va, vb, vc, t0 + 12u, first + 12u < n4);
            a = b;
            b = c;
            va = vb;
            vb = vc;
        }
    }
    let accs = array<Acc, 4>(acc0, acc1, acc2, acc3);
    for (var g = 0u; g < 4u; g++) {
        for (var k = 0u; k < 4u; k++) {
            let dxi = 16u * group + 4u * g + k;
            if (dxi < n) {
                let s = 3u * (dyi * n + dxi);
                atomicAdd(&scores[s], accs[g].and_[k]);
                atomicAdd(&scores[s + 1u], accs[g].a[k]);
                atomicAdd(&scores[s + 2u], accs[g].b[k]);
            }
        }
    }
}

// The counts of the shifts (d0 + j, dy), j in 0..16 in four groups of four, of the previous
// LSPD's rows y0..y1, words wx0..wx1 (a window), against LSPD_k: group 0 all live, group 1
// where `live1`, groups 2 and 3 (the last with one live) only with `four`, a literal at each
// call, so the compiler drops them from the central window's looks, which score 5 shifts.
fn window_counts(wx0: u32, wx1: u32, y0: u32, y1: u32, dy: i32, d0: i32, live1: vec4<bool>,
                 four: bool) -> array<Acc, 4> {
    let q0 = d0 >> 5u;
    let t = vec4<u32>(u32(d0 - 32 * q0)) + vec4<u32>(0u, 1u, 2u, 3u);
    let live3 = vec4<bool>(true, false, false, false);
    var acc0 = Acc(vec4<u32>(0u), vec4<u32>(0u), vec4<u32>(0u));
    var acc1 = acc0;
    var acc2 = acc0;
    var acc3 = acc0;
    let prev = lspd_slot(1u - cur_slot());
    let cur = lspd_slot(cur_slot());
    for (var y = y0; y < y1; y++) {
        let ty = i32(y) + dy;
        if (ty < 0 || ty >= i32(p.frame.height)) {
            continue;
        }
        let qs = i32(wx0) + q0;
        var a = fetch(cur, p.frame.mask_row_words, u32(ty), qs);
        var b = fetch(cur, p.frame.mask_row_words, u32(ty), qs + 1);
        var va = valid_at(qs, p.frame.width);
        var vb = valid_at(qs + 1, p.frame.width);
        for (var wx = wx0; wx < wx1; wx++) {
            let q = i32(wx) + q0 + 2;
            let c = fetch(cur, p.frame.mask_row_words, u32(ty), q);
            let vc = valid_at(q, p.frame.width);
            let pw = history[prev + y * p.frame.mask_row_words + wx];
            let vw = valid_bits(wx, p.frame.width);
            acc0 = acc_word(acc0, pw, vw, a, b, c, va, vb, vc, t, vec4<bool>(true));
            acc1 = acc_word(acc1, pw, vw, a, b, c, va, vb, vc, t + 4u, live1);
            if (four) {
                acc2 = acc_word(acc2, pw, vw, a, b, c, va, vb, vc, t + 8u, vec4<bool>(true));
                acc3 = acc_word(acc3, pw, vw, a, b, c, va, vb, vc, t + 12u, live3);
            }
            a = b;
            b = c;
            va = vb;
            vb = vc;
        }
    }
    return array<Acc, 4>(acc0, acc1, acc2, acc3);
}

var<workgroup> coarse_pick: vec2<i32>;
// 3 counts for each of 25 shifts around the coarse pick, then 25 around the prior.
var<workgroup> fine: array<atomic<u32>, 150>;
// The final pick (x, y) and whether it is lost, for the side windows.
var<workgroup> final_pick: vec3<i32>;
// 3 counts for each of the 13×13 shifts of the left side window, then the right one's
// (SIDE_RADIUS = src/cpu/net_motion.rs `SIDE_RADIUS`, checked in src/gpu/stages/net_motion.rs).
var<workgroup> side: array<atomic<u32>, 1014>;
const SIDE_RADIUS: i32 = 6;
const SIDE_SPAN: u32 = 13u;
const SIDE_SHIFTS: u32 = 169u;

fn prior_shift() -> vec2<i32> {
    let at = 3u * n_shifts();
    return vec2<i32>(bitcast<i32>(atomicLoad(&scores[at])), bitcast<i32>(atomicLoad(&scores[at + 1u])));
}

// The first best of the 25 shifts of `look` around `centre`, dy major: (Dice, dx, dy, where
// its counts are in `fine`).
fn best_around(look: u32, centre: vec2<i32>) -> vec4<i32> {
    var best = 0u;
    var pick = 0u;
    for (var i = 0u; i < 25u; i++) {
        let f = 75u * look + 3u * i;
        let s = dice(atomicLoad(&fine[f]), atomicLoad(&fine[f + 1u]), atomicLoad(&fine[f + 2u]));
        if (i == 0u || s > best) {
            best = s;
            pick = i;
        }
    }
    return vec4<i32>(i32(best), centre.x + i32(pick % 5u) - FINE_RADIUS,
                     centre.y + i32(pick / 5u) - FINE_RADIUS, i32(75u * look + 3u * pick));
}

// The central half of the frame, at most WINDOW_MAX_WORDS x WINDOW_MAX_ROWS (generated from
// Rust), in whole mask words (src/cpu/net_motion.rs `central_window`: why the cap).

fn window_words() -> vec2<u32> {
    let half = max(p.frame.mask_row_words / 2u, 1u);
    let words = min(half, WINDOW_MAX_WORDS);
    let wx0 = p.frame.mask_row_words / 4u + (half - words) / 2u;
    return vec2<u32>(wx0, min(wx0 + words, p.frame.mask_row_words));
}

fn window_rows() -> vec2<u32> {
    let half = max(p.frame.height / 2u, 1u);
    let rows = min(half, WINDOW_MAX_ROWS);
    let y0 = p.frame.height / 4u + (half - rows) / 2u;
    return vec2<u32>(y0, y0 + rows);
}

fn span(lo: u32, hi: u32, size: u32, d: i32) -> u32 {
    return u32(max(min(i32(hi), i32(size) - d) - max(i32(lo), -d), 0));
}

// Pixels of the central window whose target under shift d lies inside the frame.
fn overlap(d: vec2<i32>) -> u32 {
    let wx = window_words();
    let wy = window_rows();
    return span(32u * wx.x, min(32u * wx.y, p.frame.width), p.frame.width, d.x)
        * span(wy.x, wy.y, p.frame.height, d.y);
}

// Confidence in permille (src/cpu/net_motion.rs `confidence`): Dice above chance.
fn confidence(and_: u32, a: u32, b: u32, n: u32) -> u32 {
    if (a + b < 2u * p.min_pixels) {
        return 0u;
    }
    return confidence_above(and_, a, b, n);
}

fn confidence_above(and_: u32, a: u32, b: u32, n: u32) -> u32 {
    if (n == 0u) {
        return 0u;
    }
    let d = dice(and_, a, b);
    let ra = ratio16(a, n) >> 1u;
    let rb = ratio16(b, n) >> 1u;
    if (ra + rb == 0u) {
        return 0u;
    }
    let c = 2u * (2u * ra * rb / (ra + rb));
    if (d <= c || c >= 65536u) {
        return 0u;
    }
    return 1000u * (d - c) / (65536u - c);
}

@compute @workgroup_size(64)
fn refine(@builtin(local_invocation_index) lane: u32) {
    refine_lanes(lane);
}

// `refine`, then the mesh pitch's pick (pitch_pick.wgsl), which needs this frame's motion
// (whether it holds) and the mesh pitch's correlate pass, recorded between `coarse` and this
// one: the pick needs no dispatch of its own.
@compute @workgroup_size(64)
fn refine_pick(@builtin(local_invocation_index) lane: u32) {
    refine_lanes(lane);
    storageBarrier();
    if (lane == 0u) {
        pk = p.pitch;
        pitch_pick();
    }
}

fn refine_lanes(lane: u32) {
    let n = u32(2 * p.rc + 1);
    if (lane == 0u) {
        // The coarse pick (src/cpu/net_motion.rs `pick_coarse`), the prior in cells.
        let prior = (prior_shift() + vec2<i32>(2)) >> vec2<u32>(2u);
        var best = 0u;
        var sum = 0u;
        for (var i = 0u; i < n * n; i++) {
            let d = dice(atomicLoad(&scores[3u * i]), atomicLoad(&scores[3u * i + 1u]),
                         atomicLoad(&scores[3u * i + 2u]));
            best = max(best, d);
            sum += d;
        }
        let floor = best - best / 1000u * p.tie_permille;
        var pick_dist = 0xffffffffu;
        var pick_s = 0u;
        var pick = 0u;
        for (var i = 0u; i < n * n; i++) {
            let s = dice(atomicLoad(&scores[3u * i]), atomicLoad(&scores[3u * i + 1u]),
                         atomicLoad(&scores[3u * i + 2u]));
            let e = vec2<i32>(i32(i % n) - p.rc, i32(i / n) - p.rc) - prior;
            let dist = u32(e.x * e.x + e.y * e.y);
            if (s >= floor && (dist < pick_dist || (dist == pick_dist && s > pick_s))) {
                pick_dist = dist;
                pick_s = s;
                pick = i;
            }
        }
        coarse_pick = i32(CELL) * vec2<i32>(i32(pick % n) - p.rc, i32(pick / n) - p.rc);
    }
    for (var i = lane; i < 150u; i += WG) {
        atomicStore(&fine[i], 0u);
    }
    for (var i = lane; i < 6u * SIDE_SHIFTS; i += WG) {
        atomicStore(&side[i], 0u);
    }
    // Lanes: 2 sets (around the coarse pick, around the prior) × 5 rows of shifts × 6 bands
    // of the central window's rows; each lane all 5 dx of its dy.
    let picked = workgroupUniformLoad(&coarse_pick);
    let look = lane / 30u;
    let dyi = lane % 5u;
    let band = (lane % 30u) / 5u;
    let centre = select(picked, prior_shift(), look == 1u);
    if (look < 2u) {
        let dy = centre.y + i32(dyi) - FINE_RADIUS;
        let d0 = centre.x - FINE_RADIUS;
        let wy0 = window_rows().x;
        let rows = window_rows().y - wy0;
        let y0 = wy0 + band * rows / 6u;
        let y1 = wy0 + (band + 1u) * rows / 6u;
        let counts4 = window_counts(window_words().x, window_words().y, y0, y1, dy, d0,
                                    vec4<bool>(true, false, false, false), false);
        let acc = counts4[0];
        let acc4 = counts4[1];
        for (var k = 0u; k < 5u; k++) {
            let f = 75u * look + 3u * (dyi * 5u + k);
            var c = vec3<u32>(acc4.and_.x, acc4.a.x, acc4.b.x);
            if (k < 4u) {
                c = vec3<u32>(acc.and_[k], acc.a[k], acc.b[k]);
            }
            atomicAdd(&fine[f], c.x);
            atomicAdd(&fine[f + 1u], c.y);
            atomicAdd(&fine[f + 2u], c.z);
        }
    }
    workgroupBarrier();
    if (lane == 0u) {
        // The prior's look wins near-ties.
        let coarse = best_around(0u, picked);
        let near = best_around(1u, prior_shift());
        var best = coarse;
        if (u32(near.x) >= u32(coarse.x) - u32(coarse.x) / 1000u * p.tie_permille) {
            best = near;
        }
        var pick = best.yz;
        let f = u32(best.w);
        var conf = confidence(atomicLoad(&fine[f]), atomicLoad(&fine[f + 1u]),
                              atomicLoad(&fine[f + 2u]), overlap(pick));
        if (p.has_previous == 0u) {
            pick = vec2<i32>(0);
            conf = 0u;
        }
        let lost = p.has_previous == 0u || conf < p.min_confidence;
        atomicStore(&counts[COUNT_MOTION_DX], bitcast<u32>(pick.x));
        atomicStore(&counts[COUNT_MOTION_DY], bitcast<u32>(pick.y));
        atomicStore(&counts[COUNT_MOTION_CONFIDENCE], conf | select(0u, 0x10000u, lost));
        if (!lost) {
            let at = 3u * n_shifts();
            atomicStore(&scores[at], bitcast<u32>(pick.x));
            atomicStore(&scores[at + 1u], bitcast<u32>(pick.y));
        }
        final_pick = vec3<i32>(pick, select(0, 1, lost));
    }
    similarity(lane);
}

// The side windows' counts around the final pick: lanes 2 windows × 13 rows of shifts × 2
// bands of the central window's rows, each all 13 dx of its dy (four groups of four, the
// last with one live).
fn side_counts(lane: u32, pick: vec2<i32>) {
    let look = lane / (2u * SIDE_SPAN);
    let dyi = lane % SIDE_SPAN;
    let band = (lane % (2u * SIDE_SPAN)) / SIDE_SPAN;
    if (look >= 2u || p.side_words == 0u) {
        return;
    }
    let dy = pick.y + i32(dyi) - SIDE_RADIUS;
    let wx0 = select(p.side_left, p.side_right, look == 1u);
    let wy0 = side_rows().x;
    let rows = side_rows().y - wy0;
    let y0 = wy0 + band * rows / 2u;
    let y1 = wy0 + (band + 1u) * rows / 2u;
    let accs = window_counts(wx0, wx0 + p.side_words, y0, y1, dy, pick.x - SIDE_RADIUS,
                             vec4<bool>(true), true);
    for (var k = 0u; k < SIDE_SPAN; k++) {
        let f = 3u * (look * SIDE_SHIFTS + dyi * SIDE_SPAN + k);
        let g = accs[k / 4u];
        atomicAdd(&side[f], g.and_[k % 4u]);
        atomicAdd(&side[f + 1u], g.a[k % 4u]);
        atomicAdd(&side[f + 2u], g.b[k % 4u]);
    }
}

// The middle SIDE_ROWS rows of the central window's (src/cpu/net_motion.rs `side_rows`).
fn side_rows() -> vec2<u32> {
    let w = window_rows();
    let rows = min(w.y - w.x, SIDE_ROWS);
    let s0 = w.x + (w.y - w.x - rows) / 2u;
    return vec2<u32>(s0, s0 + rows);
}

// The shift of side window `look` (src/cpu/net_motion.rs `similarity`): among those within
// tie_permille of the best Dice the nearest the central pick, then the higher Dice, then
// the first (dy major); and its confidence: (dx, dy, conf).
fn side_pick(look: u32, pick: vec2<i32>) -> vec3<i32> {
    var best = 0u;
    for (var i = 0u; i < SIDE_SHIFTS; i++) {
        let f = 3u * (look * SIDE_SHIFTS + i);
        best = max(best, dice(atomicLoad(&side[f]), atomicLoad(&side[f + 1u]), atomicLoad(&side[f + 2u])));
    }
    let floor = best - best / 1000u * p.tie_permille;
    var pick_dist = 0xffffffffu;
    var pick_s = 0u;
    var at = 0u;
    for (var i = 0u; i < SIDE_SHIFTS; i++) {
        let f = 3u * (look * SIDE_SHIFTS + i);
        let s = dice(atomicLoad(&side[f]), atomicLoad(&side[f + 1u]), atomicLoad(&side[f + 2u]));
        let e = vec2<i32>(i32(i % SIDE_SPAN), i32(i / SIDE_SPAN)) - vec2<i32>(SIDE_RADIUS);
        let dist = u32(e.x * e.x + e.y * e.y);
        if (s >= floor && (dist < pick_dist || (dist == pick_dist && s > pick_s))) {
            pick_dist = dist;
            pick_s = s;
            at = i;
        }
    }
    let d = pick + vec2<i32>(i32(at % SIDE_SPAN), i32(at / SIDE_SPAN)) - vec2<i32>(SIDE_RADIUS);
    let wx0 = select(p.side_left, p.side_right, look == 1u);
    let wy = side_rows();
    let n = span(32u * wx0, min(32u * (wx0 + p.side_words), p.frame.width), p.frame.width, d.x)
        * span(wy.x, wy.y, p.frame.height, d.y);
    let f = 3u * (look * SIDE_SHIFTS + at);
    let conf = side_confidence(atomicLoad(&side[f]), atomicLoad(&side[f + 1u]),
                               atomicLoad(&side[f + 2u]), n);
    return vec3<i32>(d, i32(conf));
}

// `confidence` with the side windows' min_pixels.
fn side_confidence(and_: u32, a: u32, b: u32, n: u32) -> u32 {
    if (a + b < 2u * p.side_min_pixels) {
        return 0u;
    }
    return confidence_above(and_, a, b, n);
}

// The similarity (src/cpu/net_motion.rs `similarity`): scale and rotation in 1/65536 from the
// side windows' shifts, 0 within a pixel of each other, when a side is not confident or the
// motion is lost.
fn similarity(lane: u32) {
    let picked = workgroupUniformLoad(&final_pick);
    side_counts(lane, picked.xy);
    workgroupBarrier();
    if (lane == 0u) {
        var scale = 0;
        var rotation = 0;
        if (picked.z == 0 && p.side_words != 0u) {
            let l = side_pick(0u, picked.xy);
            let r = side_pick(1u, picked.xy);
            if (u32(l.z) >= p.min_confidence && u32(r.z) >= p.min_confidence) {
                let distance = 32 * i32(p.side_right - p.side_left);
                let d = r.xy - l.xy;
                scale = select(d.x * 65536 / distance, 0, abs(d.x) <= 1);
                rotation = select(d.y * 65536 / distance, 0, abs(d.y) <= 1);
            }
        }
        atomicStore(&counts[COUNT_MOTION_SCALE], bitcast<u32>(scale));
        atomicStore(&counts[COUNT_MOTION_ROTATION], bitcast<u32>(rotation));
    }
}
