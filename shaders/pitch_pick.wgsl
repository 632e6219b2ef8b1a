// The mesh pitch's pick (beyond the thesis, its 6.2; src/cpu/mesh_pitch.rs `pick`, `smooth`),
// included by mesh_pitch.wgsl (its `pick` pass, with the net motion off) and by
// net_motion.wgsl (whose `refine_pick` pass runs it after the net motion's refine, which
// decides whether the motion holds: one dispatch fewer). It reads the includer's
// `pitch_scores` (the correlate pass's counts, then the history ring) and atomic `counts`,
// and `pk`, the includer's copy of the stage's PitchPick uniforms.

struct PitchPick {
    fine_lags: u32,
    coarse_lags: u32,
    min_pixels: u32,
    min_confidence: u32,
    window: u32,
    // Strays (src/cpu/mesh_pitch.rs `smooth`); `motion`: 1 when the net motion runs.
    max_jump_percent: u32,
    stray_frames: u32,
    motion: u32,
    // The thread mask's lags (0: no thread mask) and the LSPD_k confidence under which it
    // may decide.
    thread_lags: u32,
    thread_sign_below: u32,
    pad0: u32,
    pad1: u32,
}

var<private> pk: PitchPick;

const SQRT2_128: u32 = 181u;

// The Dice of one scale and direction, lag L at index L − 1.
var<private> dv: array<i32, MAX_LAGS>;

// Dice of entry e (src/cpu/net_motion.rs `dice`), in 1/65536.
fn dice_at(e: u32) -> i32 {
    let s = 3u * e;
    let and_ = atomicLoad(&pitch_scores[s]);
    let a = atomicLoad(&pitch_scores[s + 1u]);
    let b = atomicLoad(&pitch_scores[s + 2u]);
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
        // The window's largest must be a local maximum, not the top of a slope rising on
        // past its edge.
        let rises_below = dv[peak_at - 2u] == peak && peak_at >= 3u
            && dv[max(peak_at, 3u) - 3u] > peak;
        let rises_above = dv[peak_at - 2u] < peak && dv[peak_at - 1u] < peak && peak_at + 1u < n
            && dv[min(peak_at + 1u, MAX_LAGS - 1u)] > peak;
        if (rises_below || rises_above) {
            contrast = min(contrast, 0);
        }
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
    let n = select(fine_n, pk.coarse_lags, pooled);
    let first = select(fine0, 4u * pk.fine_lags, pooled) + (c % 4u) * n;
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

// The lower median of the first n pitches weighted by their confidences (src/cpu/mesh_pitch.rs
// `weighted_lower_median`): sorted by pitch, the first whose pairs up to it carry at least
// half the total confidence. Ties in pitch may sit in either order: the pitch is the same.
fn weighted_lower_median(
    v: ptr<function, array<u32, MAX_WINDOW>>,
    w: ptr<function, array<u32, MAX_WINDOW>>,
    n: u32,
) -> u32 {
    var total = 0u;
    for (var i = 0u; i < n; i++) {
        total += (*w)[i];
        let x = (*v)[i];
        let y = (*w)[i];
        var j = i;
        while (j > 0u && (*v)[j - 1u] > x) {
            (*v)[j] = (*v)[j - 1u];
            (*w)[j] = (*w)[j - 1u];
            j--;
        }
        (*v)[j] = x;
        (*w)[j] = y;
    }
    var below = 0u;
    for (var i = 0u; i < n; i++) {
        below += (*w)[i];
        if (2u * below >= total) {
            return (*v)[i];
        }
    }
    return 0u;
}

// The smoothed pitch and confidence of the ring's first `held` entries (src/cpu/mesh_pitch.rs
// `smoothed`): the confidence-weighted lower median of the confident pitches, the lower
// median of all confidences.
fn smoothed(ring: u32, held: u32) -> vec2<u32> {
    var pitches: array<u32, MAX_WINDOW>;
    var weights: array<u32, MAX_WINDOW>;
    var confidences: array<u32, MAX_WINDOW>;
    var n = 0u;
    for (var j = 0u; j < held; j++) {
        let pitch = atomicLoad(&pitch_scores[ring + 2u * j]);
        let conf = atomicLoad(&pitch_scores[ring + 2u * j + 1u]);
        confidences[j] = conf;
        if (pitch > 0u && conf >= pk.min_confidence) {
            pitches[n] = pitch;
            weights[n] = conf;
            n++;
        }
    }
    return vec2<u32>(weighted_lower_median(&pitches, &weights, n), lower_median(&confidences, held));
}

// This frame's measurement from the fine curves at entry fine0 (fine_n lags each) and the
// pooled ones (src/cpu/mesh_pitch.rs `pick`): (length, contrast) per scale and direction,
// fine first; (pitch16, confidence).
fn measure(fine0: u32, fine_n: u32) -> vec2<u32> {
    var frame = vec2<u32>(0u);
    // |A| at lag 1 along rows of the fine mask.
    if (atomicLoad(&pitch_scores[3u * fine0 + 1u]) >= max(pk.min_pixels, 1u)) {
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
                // A partner needs 1/PARTNER_SHARE of the strongest contrast.
                if (r.y > 0 && r.y * i32(PARTNER_SHARE) >= periods[t].y
                    && (best.x == periods[t].x || r.y > best.y)) {
                    best = vec2<i32>(i32(length_of(u32(r.x), c)), r.y);
                }
            }
            frame = vec2<u32>(u32(best.x), (u32(best.y) * 1000u) >> 16u);
        }
    }
    return frame;
}

// The pick (src/cpu/mesh_pitch.rs `pick_with_threads`, `smooth`): this frame's period, the
// history ring and the smoothed pitch into `counts`, then the pitch_scores cleared for the next frame.
fn pitch_pick() {
    var frame = measure(0u, pk.fine_lags);
    // The sign's, when LSPD_k's is weak (src/cpu/mesh_pitch.rs `pick_with_threads`): the
    // thread mask's, or the other sign's where both are confident and it is longer.
    if (pk.thread_lags > 0u && frame.y < pk.thread_sign_below) {
        let sparser0 = 4u * (pk.fine_lags + pk.coarse_lags);
        var by_sign = measure(sparser0, pk.thread_lags);
        let other = measure(sparser0 + 4u * pk.thread_lags, pk.thread_lags);
        if (by_sign.y >= pk.min_confidence && other.y >= pk.min_confidence
            && other.x * 100u > by_sign.x * DENSER_LONGER_PERCENT) {
            by_sign = other;
        }
        if (by_sign.y > frame.y) {
            frame = by_sign;
        }
    }
    // The history ring (src/cpu/mesh_pitch.rs `smooth`): its next slot, how many it holds,
    // the frames held off in a row, the reference and the challenger after it.
    let ring = 12u * (pk.fine_lags + pk.coarse_lags + 2u * pk.thread_lags);
    let at = ring + 2u * MAX_WINDOW;
    var head = atomicLoad(&pitch_scores[at]);
    var held = atomicLoad(&pitch_scores[at + 1u]);
    // Held off while the net motion holds: a stray (a confident pitch more than
    // max_jump_percent off the reference, the last smoothed pitch) or a weak frame.
    let last = atomicLoad(&pitch_scores[at + 3u]);
    let moving = pk.motion != 0u && (atomicLoad(&counts[COUNT_MOTION_CONFIDENCE]) >> 16u) == 0u;
    let weak = frame.x == 0u || frame.y < pk.min_confidence;
    let jump = max(frame.x, last) - min(frame.x, last);
    let stray = !weak && last > 0u && jump * 100u > last * pk.max_jump_percent;
    let hold_off = moving && pk.max_jump_percent > 0u && (stray || weak);
    var held_off = select(0u, atomicLoad(&pitch_scores[at + 2u]) + 1u, hold_off);
    // The challenger: the strays in a row shorter than the reference, more confident than
    // the smoothing and than CHALLENGER_CONFIDENCE, within max_jump_percent of the first of
    // them (pitch, how many).
    var first = atomicLoad(&pitch_scores[at + 4u]);
    var challengers = atomicLoad(&pitch_scores[at + 5u]);
    if (hold_off && stray && frame.x < last
        && frame.y > max(smoothed(ring, held).y, CHALLENGER_CONFIDENCE)) {
        let off = max(frame.x, first) - min(frame.x, first);
        if (challengers > 0u && off * 100u <= first * pk.max_jump_percent) {
            challengers++;
        } else {
            first = frame.x;
            challengers = 1u;
        }
    } else if (!hold_off || stray) {
        first = 0u;
        challengers = 0u;
    }
    // As many challengers as the ring holds frames of the pitch they replace, at least 2.
    let challenge = clamp(held, 2u, CHALLENGER_FRAMES);
    let restart = hold_off && (held_off >= pk.stray_frames || challengers >= challenge);
    if (restart) {
        // The pitch did change, or is gone, or a first lock was wrong: start over.
        head = 0u;
        held = 0u;
        held_off = 0u;
        first = 0u;
        challengers = 0u;
    }
    if (held_off == 0u) {
        atomicStore(&pitch_scores[ring + 2u * head], frame.x);
        atomicStore(&pitch_scores[ring + 2u * head + 1u], frame.y);
        head = (head + 1u) % pk.window;
        held = min(held + 1u, pk.window);
    }
    atomicStore(&pitch_scores[at], head);
    atomicStore(&pitch_scores[at + 1u], held);
    atomicStore(&pitch_scores[at + 2u], held_off);
    atomicStore(&pitch_scores[at + 4u], first);
    atomicStore(&pitch_scores[at + 5u], challengers);
    let result = smoothed(ring, held);
    if (result.x > 0u || !moving || restart) {
        atomicStore(&pitch_scores[at + 3u], result.x);
    }
    atomicStore(&counts[COUNT_PITCH_FRAME], frame.x);
    atomicStore(&counts[COUNT_PITCH_FRAME_CONFIDENCE], frame.y);
    atomicStore(&counts[COUNT_PITCH], result.x);
    atomicStore(&counts[COUNT_PITCH_CONFIDENCE], result.y);
    for (var i = 0u; i < ring; i++) {
        atomicStore(&pitch_scores[i], 0u);
    }
}
