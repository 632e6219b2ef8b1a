// Background smoothing (METHOD.md step 6; mirrors src/cpu/median_smooth.rs): the s×s median
// of B with replicated borders, recomputed on update frames only.
//
// Algorithm: threshold decomposition, coarse to fine. With N = s² window values and
// R = (N + 1) / 2, the median m is the largest t with C_t ≥ R, where C_t counts the window
// values ≥ t; so m = #{t in 1..=255 : C_t ≥ R}. For a fixed t, C_t is a box sum, which is
// separable and slides in O(1) per pixel. Sixteen thresholds are counted at once, in the
// sixteen u8 lanes of a vec4<u32>: a value v adds the "thermometer" code of its level q
// (lane j is 1 iff q > j), a dozen integer operations and no memory access.
//   * `coarse`: thresholds 16, 32, …, 256 (q = v >> 4) give c = ⌊m / 16⌋ for every pixel,
//     written to B̃ as a placeholder.
//   * `fine`: thresholds 16b + 1, …, 16b + 16 (q = clamp(v − 16b, 0, 16)) give m − 16b for
//     the pixels whose coarse bin is b. An invocation sweeps once per bin present among its
//     outputs (one or two where the background is smooth), over just the rows holding that
//     bin, highest bin first, and turns those pixels' c into m in place: a finished pixel
//     holds m ≥ 16·b ≥ 16 > every bin still to come (bin 0 comes last), so it is never
//     taken for a later bin's c.
//
// Why this shape: the llvmpipe findings in shaders/README.md (per-lane memory access
// costs ~25 cycles a lane, both `if` sides run, a shared 65535-iteration loop budget); the
// old per-invocation 256-bin histogram spent nearly all its time in per-lane accesses. So each invocation owns a strip of STRIP = 32 output columns over a chunk of rows and
// keeps all of its state in registers (constant indices only, so no scratch memory): the
// sliding column counts of the 32 columns the strip's windows leave at (left) and enter at
// (right), and the box sum of its first output (mid). Per row it loads four runs of 9 words
// (~1.1 loads per pixel), and the row's 32 outputs are one horizontal slide,
// K(x0 + j) = K(x0 + j − 1) + right[j − 1] − left[j − 1], with K in u16 lanes (255² fits).
// The window is a pipeline constant, so its loop bounds and masks fold away; the warm-up
// rows run in a loop of their own without the output code; windows over 32 add one loop
// pass per 32 pixels of the mid run; the engine's chunk heights keep every window within
// the loop budget (src/gpu/stages/median_smooth.rs, `median_loop_iterations`). On real GPUs it is a plain
// register-heavy kernel without barriers.

struct Params {
    frame: Geometry,
    // Strips of STRIP columns per row, rows per chunk, strips × chunks.
    strips: u32,
    chunk_rows: u32,
    lanes: u32,
    pad: u32,
}

// The window s (odd, 1..=255), fixed per pipeline: every loop bound and mask that depends on
// it is then a constant, so the loops for windows over 32 vanish from smaller ones.
override WINDOW: u32 = 31u;
// R, the count a threshold needs: (s² + 1) / 2.
override NEED: u32 = (WINDOW * WINDOW + 1u) / 2u;
// Windows up to 181 have s² < 2^15: the box sums K then run biased by 2^15 − R, so that
// K ≥ R is the top bit of each u16 lane.
override BIASED: bool = WINDOW <= 181u;
override BIAS: u32 = select(0u, (32768u - NEED) * 0x00010001u, BIASED);

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> background: array<u32>;
@group(0) @binding(2) var<storage, read_write> smoothed: array<u32>;

const STRIP: u32 = 32u;
const ONES: u32 = 0x01010101u;
// Bytes 0x7f − j for j = 4k + i: adding q·ONES sets bit 7 of byte j iff q > j (q ≤ 16).
const THERM: vec4<u32> = vec4<u32>(0x7c7d7e7fu, 0x78797a7bu, 0x74757677u, 0x70717273u);
const HALVES: vec4<u32> = vec4<u32>(0x00ff00ffu);

// Column counts of 32 columns: sixteen u8 lanes per column.
alias Cols = array<vec4<u32>, 32>;

// Which sixteen thresholds a sweep counts: q = clamp((v >> shift) − base, 0, 16).
struct Level {
    shift: u32,
    base: i32,
}

struct Lane {
    base: u32,
    x0: i32,
    y0: i32,
    y1: i32,
}

// The thermometer code of byte v: u8 lane j is 1 iff q(v) > j.
fn code(v: u32, lv: Level) -> vec4<u32> {
    let q = u32(clamp(i32(v >> lv.shift) - lv.base, 0, 16));
    return ((vec4<u32>(q * ONES) + THERM) >> vec4<u32>(7u)) & vec4<u32>(ONES);
}

// Low n bytes set (n ≤ 4; two shifts so that n = 4 needs no 32-bit shift).
fn low_bytes(n: u32) -> u32 {
    return ~((0xffffffffu << (4u * n)) << (4u * n));
}

fn raw(row: u32, wa: i32, k: i32) -> u32 {
    return background[row + u32(clamp(wa + k, 0, i32(p.frame.plane_row_words) - 1))];
}

// Pixels c..c+3 of a row from the words holding them (byte shift sh), borders replicated
// from e = (first pixel, last pixel).
fn aligned(lo: u32, hi: u32, sh: u32, c: i32, e: vec2<u32>) -> u32 {
    let w = (lo >> sh) | ((hi << (31u - sh)) << 1u);
    let mlo = low_bytes(u32(clamp(-c, 0, 4)));
    let mhi = ~low_bytes(u32(clamp(i32(p.frame.width) - c, 0, 4)));
    return (w & ~(mlo | mhi)) | ((e.x * ONES) & mlo) | ((e.y * ONES) & mhi);
}

// Pixels xs..xs+31 of a row, four to a word, borders replicated. Word indices are clamped
// to the row, so where a run needs the first pixel its first word is the row's first, and
// where it needs the last its last word is the row's last: the edges come for free.
fn run(row: u32, xs: i32) -> array<u32, 8> {
    let wa = xs >> 2u;
    let sh = u32(xs & 3) * 8u;
    let r0 = raw(row, wa, 0);
    let r1 = raw(row, wa, 1);
    let r2 = raw(row, wa, 2);
    let r3 = raw(row, wa, 3);
    let r4 = raw(row, wa, 4);
    let r5 = raw(row, wa, 5);
    let r6 = raw(row, wa, 6);
    let r7 = raw(row, wa, 7);
    let r8 = raw(row, wa, 8);
    let e = vec2<u32>(r0 & 0xffu, byte_of(r8, (p.frame.width - 1u) & 3u));
    return array<u32, 8>(
        aligned(r0, r1, sh, xs, e),
        aligned(r1, r2, sh, xs + 4, e),
        aligned(r2, r3, sh, xs + 8, e),
        aligned(r3, r4, sh, xs + 12, e),
        aligned(r4, r5, sh, xs + 16, e),
        aligned(r5, r6, sh, xs + 20, e),
        aligned(r6, r7, sh, xs + 24, e),
        aligned(r7, r8, sh, xs + 28, e),
    );
}

// Column i: minus the leaving pixel's code, plus the entering one's (never below 0 or over
// 255: the leaving pixel was counted, and a column holds s ≤ 255 pixels).
fn update(cols: ptr<function, Cols>, i: u32, vi: u32, vo: u32, lv: Level) {
    (*cols)[i] = (*cols)[i] - code(vo, lv) + code(vi, lv);
}

fn update4(cols: ptr<function, Cols>, k: u32, wi: u32, wo: u32, lv: Level) {
    update(cols, 4u * k, wi & 0xffu, wo & 0xffu, lv);
    update(cols, 4u * k + 1u, (wi >> 8u) & 0xffu, (wo >> 8u) & 0xffu, lv);
    update(cols, 4u * k + 2u, (wi >> 16u) & 0xffu, (wo >> 16u) & 0xffu, lv);
    update(cols, 4u * k + 3u, wi >> 24u, wo >> 24u, lv);
}

// As `update`, also summing the codes of the first nmid columns (the mid run) into rin/rout.
fn update_mid(
    cols: ptr<function, Cols>,
    i: u32,
    vi: u32,
    vo: u32,
    lv: Level,
    nmid: u32,
    rin: ptr<function, vec4<u32>>,
    rout: ptr<function, vec4<u32>>,
) {
    let ci = code(vi, lv);
    let co = code(vo, lv);
    (*cols)[i] = (*cols)[i] - co + ci;
    let m = select(vec4<u32>(0u), vec4<u32>(0xffffffffu), i < nmid);
    *rin += ci & m;
    *rout += co & m;
}

fn update4_mid(
    cols: ptr<function, Cols>,
    k: u32,
    wi: u32,
    wo: u32,
    lv: Level,
    nmid: u32,
    rin: ptr<function, vec4<u32>>,
    rout: ptr<function, vec4<u32>>,
) {
    update_mid(cols, 4u * k, wi & 0xffu, wo & 0xffu, lv, nmid, rin, rout);
    update_mid(cols, 4u * k + 1u, (wi >> 8u) & 0xffu, (wo >> 8u) & 0xffu, lv, nmid, rin, rout);
    update_mid(cols, 4u * k + 2u, (wi >> 16u) & 0xffu, (wo >> 16u) & 0xffu, lv, nmid, rin, rout);
    update_mid(cols, 4u * k + 3u, wi >> 24u, wo >> 24u, lv, nmid, rin, rout);
}

// Codes of pixels i..i+3 of a run into rin/rout, those below n only.
fn mid4(
    wi: u32,
    wo: u32,
    i: u32,
    n: u32,
    lv: Level,
    rin: ptr<function, vec4<u32>>,
    rout: ptr<function, vec4<u32>>,
) {
    mid1(wi & 0xffu, wo & 0xffu, i < n, lv, rin, rout);
    mid1((wi >> 8u) & 0xffu, (wo >> 8u) & 0xffu, i + 1u < n, lv, rin, rout);
    mid1((wi >> 16u) & 0xffu, (wo >> 16u) & 0xffu, i + 2u < n, lv, rin, rout);
    mid1(wi >> 24u, wo >> 24u, i + 3u < n, lv, rin, rout);
}

fn mid1(
    vi: u32,
    vo: u32,
    on: bool,
    lv: Level,
    rin: ptr<function, vec4<u32>>,
    rout: ptr<function, vec4<u32>>,
) {
    let m = select(vec4<u32>(0u), vec4<u32>(0xffffffffu), on);
    *rin += code(vi, lv) & m;
    *rout += code(vo, lv) & m;
}

// K += add − sub, sixteen u8 lanes widened into u16 lanes: lo holds lanes 4k and 4k + 2 of
// word k, hi lanes 4k + 1 and 4k + 3 (the order does not matter, only the count below).
fn slide(
    klo: ptr<function, vec4<u32>>,
    khi: ptr<function, vec4<u32>>,
    add: vec4<u32>,
    sub: vec4<u32>,
) {
    *klo = *klo - (sub & HALVES) + (add & HALVES);
    *khi = *khi - ((sub >> vec4<u32>(8u)) & HALVES) + ((add >> vec4<u32>(8u)) & HALVES);
}

// How many of the sixteen u16 lanes reach R.
fn reached(klo: vec4<u32>, khi: vec4<u32>) -> u32 {
    if (BIASED) {
        let top = vec4<u32>(0x00010001u);
        let a = ((klo >> vec4<u32>(15u)) & top) + ((khi >> vec4<u32>(15u)) & top);
        let t = a.x + a.y + a.z + a.w;
        return (t & 0xffffu) + (t >> 16u);
    }
    let n = vec4<u32>(NEED);
    let low = vec4<u32>(0xffffu);
    let one = vec4<u32>(1u);
    let zero = vec4<u32>(0u);
    let a = select(zero, one, (klo & low) >= n) + select(zero, one, (klo >> vec4<u32>(16u)) >= n)
        + select(zero, one, (khi & low) >= n) + select(zero, one, (khi >> vec4<u32>(16u)) >= n);
    return a.x + a.y + a.z + a.w;
}

// Outputs 4k..4k+3 of the row (one byte each), sliding K along.
fn outputs4(
    klo: ptr<function, vec4<u32>>,
    khi: ptr<function, vec4<u32>>,
    left: ptr<function, Cols>,
    right: ptr<function, Cols>,
    k: u32,
) -> u32 {
    let i = 4u * k;
    if (k > 0u) {
        slide(klo, khi, (*right)[i - 1u], (*left)[i - 1u]);
    }
    var w = reached(*klo, *khi);
    slide(klo, khi, (*right)[i], (*left)[i]);
    w |= reached(*klo, *khi) << 8u;
    slide(klo, khi, (*right)[i + 1u], (*left)[i + 1u]);
    w |= reached(*klo, *khi) << 16u;
    slide(klo, khi, (*right)[i + 2u], (*left)[i + 2u]);
    return w | (reached(*klo, *khi) << 24u);
}

// Stores output word k of a row: the coarse pass writes c; the fine pass (a compile-time
// flag: llvmpipe runs both sides of every `if`) turns the bytes holding c = bin into
// 16·bin + count and leaves the others.
fn emit(row: u32, x0: i32, k: u32, w: u32, fine: bool, bin: u32) {
    let wx = u32(x0) / 4u + k;
    let valid = low_bytes(u32(clamp(i32(p.frame.width) - i32(4u * wx), 0, 4)));
    if (fine) {
        if (wx < p.frame.plane_row_words) {
            let old = smoothed[row + wx];
            let x = old ^ (bin * ONES);
            // Exact zero-byte test: bit 7 of a byte set iff that byte of x is 0.
            let z = ~(((x & 0x7f7f7f7fu) + 0x7f7f7f7fu) | x | 0x7f7f7f7fu);
            let take = ((z >> 7u) * 0xffu) & valid;
            smoothed[row + wx] = (old & ~take) | (((bin * 16u) * ONES + w) & take);
        }
    } else if (wx < p.frame.plane_row_words) {
        smoothed[row + wx] = w & valid;
    }
}

// What a sweep counts, and where: its strip and rows, its thresholds, r, and how many of the
// left columns make up the mid run.
struct Sweep {
    ln: Lane,
    lv: Level,
    r: i32,
    nmid: u32,
}

// Moves the windows down one row: row y0 − r + s enters and, where `leaves`, the row 2r + 1
// above it leaves (`leaves` is a compile-time flag, so the warm-up rows skip that half).
// The state: the column counts of the columns the windows leave at (left: x0 − r + i) and
// enter at (right: x0 + r + 1 + i), and the box sum of the strip's first output (mid).
fn advance(
    left: ptr<function, Cols>,
    right: ptr<function, Cols>,
    mlo: ptr<function, vec4<u32>>,
    mhi: ptr<function, vec4<u32>>,
    sw: Sweep,
    s: i32,
    leaves: bool,
) {
    let ln = sw.ln;
    let lv = sw.lv;
    let r = sw.r;
    let h = i32(p.frame.height);
    let xl = ln.x0 - r;
    let xr = ln.x0 + r + 1;
    let yi = ln.y0 - r + s;
    let ri = ln.base + u32(clamp(yi, 0, h - 1)) * p.frame.plane_row_words;
    let li = run(ri, xl);
    let qi = run(ri, xr);
    // Nothing leaves before the first window is full: a zero pixel has the code of nothing.
    var lo = array<u32, 8>();
    var qo = array<u32, 8>();
    var ro = 0u;
    var keep = 0u;
    if (leaves) {
        ro = ln.base + u32(clamp(yi - 2 * r - 1, 0, h - 1)) * p.frame.plane_row_words;
        lo = run(ro, xl);
        qo = run(ro, xr);
        keep = select(0u, 0xffffffffu, s > 2 * r);
    }
    let nmid = sw.nmid;
    var rin = vec4<u32>(0u);
    var rout = vec4<u32>(0u);
    update4_mid(left, 0u, li[0], lo[0] & keep, lv, nmid, &rin, &rout);
    update4_mid(left, 1u, li[1], lo[1] & keep, lv, nmid, &rin, &rout);
    update4_mid(left, 2u, li[2], lo[2] & keep, lv, nmid, &rin, &rout);
    update4_mid(left, 3u, li[3], lo[3] & keep, lv, nmid, &rin, &rout);
    update4_mid(left, 4u, li[4], lo[4] & keep, lv, nmid, &rin, &rout);
    update4_mid(left, 5u, li[5], lo[5] & keep, lv, nmid, &rin, &rout);
    update4_mid(left, 6u, li[6], lo[6] & keep, lv, nmid, &rin, &rout);
    update4_mid(left, 7u, li[7], lo[7] & keep, lv, nmid, &rin, &rout);
    update4(right, 0u, qi[0], qo[0] & keep, lv);
    update4(right, 1u, qi[1], qo[1] & keep, lv);
    update4(right, 2u, qi[2], qo[2] & keep, lv);
    update4(right, 3u, qi[3], qo[3] & keep, lv);
    update4(right, 4u, qi[4], qo[4] & keep, lv);
    update4(right, 5u, qi[5], qo[5] & keep, lv);
    update4(right, 6u, qi[6], qo[6] & keep, lv);
    update4(right, 7u, qi[7], qo[7] & keep, lv);
    // Windows over 32: the rest of the mid run, pixels xl + 32 ..= xl + 2r, 32 at a time.
    for (var c = i32(STRIP); c < 2 * r + 1; c += i32(STRIP)) {
        let n = u32(2 * r + 1 - c);
        let bi = run(ri, xl + c);
        var bo = array<u32, 8>();
        if (leaves) {
            bo = run(ro, xl + c);
        }
        mid4(bi[0], bo[0] & keep, 0u, n, lv, &rin, &rout);
        mid4(bi[1], bo[1] & keep, 4u, n, lv, &rin, &rout);
        mid4(bi[2], bo[2] & keep, 8u, n, lv, &rin, &rout);
        mid4(bi[3], bo[3] & keep, 12u, n, lv, &rin, &rout);
        mid4(bi[4], bo[4] & keep, 16u, n, lv, &rin, &rout);
        mid4(bi[5], bo[5] & keep, 20u, n, lv, &rin, &rout);
        mid4(bi[6], bo[6] & keep, 24u, n, lv, &rin, &rout);
        mid4(bi[7], bo[7] & keep, 28u, n, lv, &rin, &rout);
    }
    // The mid box sum: minus the leaving row, plus the entering one.
    slide(mlo, mhi, rin, rout);
}

// One sweep down rows y0..y1 of a strip, counting one set of sixteen thresholds.
fn sweep(ln: Lane, lv: Level, fine: bool, bin: u32) {
    let r = i32(WINDOW / 2u);
    let sw = Sweep(ln, lv, r, min(WINDOW, STRIP));
    var left: Cols;
    var right: Cols;
    var mlo = vec4<u32>(BIAS);
    var mhi = vec4<u32>(BIAS);
    // Warm-up: rows y0 − r .. y0 + r − 1 enter (none for an idle lane).
    let warm = select(0, 2 * r, ln.y1 > ln.y0);
    for (var s = 0; s < warm; s++) {
        advance(&left, &right, &mlo, &mhi, sw, s, false);
    }
    // Then one row in, one out (none for the first), and a finished row y0 + s − 2r out.
    for (var s = 2 * r; s < ln.y1 - ln.y0 + 2 * r; s++) {
        advance(&left, &right, &mlo, &mhi, sw, s, true);
        let row = ln.base + u32(ln.y0 + s - 2 * r) * p.frame.plane_row_words;
        var klo = mlo;
        var khi = mhi;
        emit(row, ln.x0, 0u, outputs4(&klo, &khi, &left, &right, 0u), fine, bin);
        emit(row, ln.x0, 1u, outputs4(&klo, &khi, &left, &right, 1u), fine, bin);
        emit(row, ln.x0, 2u, outputs4(&klo, &khi, &left, &right, 2u), fine, bin);
        emit(row, ln.x0, 3u, outputs4(&klo, &khi, &left, &right, 3u), fine, bin);
        emit(row, ln.x0, 4u, outputs4(&klo, &khi, &left, &right, 4u), fine, bin);
        emit(row, ln.x0, 5u, outputs4(&klo, &khi, &left, &right, 5u), fine, bin);
        emit(row, ln.x0, 6u, outputs4(&klo, &khi, &left, &right, 6u), fine, bin);
        emit(row, ln.x0, 7u, outputs4(&klo, &khi, &left, &right, 7u), fine, bin);
    }
}

// Byte j of the result is 0xff iff bit j of the 16-bit mask is set.
fn spread(bits: u32) -> vec4<u32> {
    let n = (vec4<u32>(bits) >> vec4<u32>(0u, 4u, 8u, 12u)) & vec4<u32>(0xfu);
    // n · 0x00204081 puts bit i of n at bit 8i, without overlaps.
    return ((n * 0x00204081u) & vec4<u32>(ONES)) * 0xffu;
}

// The set of coarse bins (< 16) in output word k of a row.
fn word_bins(row: u32, x0: i32, k: u32) -> u32 {
    let wx = u32(x0) / 4u + k;
    var w = 0u;
    if (wx < p.frame.plane_row_words) {
        w = smoothed[row + wx];
    }
    let n = clamp(i32(p.frame.width) - i32(4u * wx), 0, 4);
    return select(0u, 1u << (w & 0xffu), n > 0) | select(0u, 1u << ((w >> 8u) & 0xffu), n > 1)
        | select(0u, 1u << ((w >> 16u) & 0xffu), n > 2) | select(0u, 1u << (w >> 24u), n > 3);
}

// Invocation x of plane z: strip x % strips of chunk x / strips.
fn lane(id: vec3<u32>) -> Lane {
    let strip = id.x % p.strips;
    let y0 = (id.x / p.strips) * p.chunk_rows;
    return Lane(
        id.z * p.frame.plane_row_words * p.frame.height,
        i32(strip * STRIP),
        i32(y0),
        i32(min(y0 + p.chunk_rows, p.frame.height)),
    );
}

@compute @workgroup_size(16)
fn coarse(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= p.lanes) {
        return;
    }
    sweep(lane(id), Level(4u, 0), false, 0u);
}

// The coarse bins of the invocations that ran so far: a hint only (see `fine`), so it is
// neither zeroed (the pipeline turns wgpu's zeroing off) nor guarded by a barrier.
var<workgroup> group_bins: atomic<u32>;

@compute @workgroup_size(16)
fn fine(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= p.lanes) {
        return;
    }
    let ln = lane(id);
    // The coarse bins present among this invocation's outputs, and for each bin the first and
    // last row (from y0, < 256) holding it, as sixteen u8 lanes.
    var bins = 0u;
    var first = vec4<u32>(0u);
    var last = vec4<u32>(0u);
    for (var y = ln.y0; y < ln.y1; y++) {
        let row = ln.base + u32(y) * p.frame.plane_row_words;
        let here = word_bins(row, ln.x0, 0u) | word_bins(row, ln.x0, 1u)
            | word_bins(row, ln.x0, 2u) | word_bins(row, ln.x0, 3u) | word_bins(row, ln.x0, 4u)
            | word_bins(row, ln.x0, 5u) | word_bins(row, ln.x0, 6u) | word_bins(row, ln.x0, 7u);
        let at = vec4<u32>(u32(y - ln.y0) * ONES);
        let seen = spread(here);
        let fresh = spread(here & ~bins);
        bins |= here;
        last = (last & ~seen) | (at & seen);
        first = (first & ~fresh) | (at & fresh);
    }
    // Highest bin first (see the header). The lanes of a SIMD group run in step, so if each
    // went through its own bins, one lane's bin 9 would run beside another's bin 8 and the
    // group would pay for both bands in full. So all lanes go through one sequence, the union
    // of their bins, and a lane idles (sweeps no rows) through the bins it lacks. Any set
    // holding the lane's own bins is correct; on llvmpipe, where the SIMD groups of a
    // workgroup without barriers run one after another and each clears the word when done,
    // this is exactly the union over the lane's SIMD group.
    atomicOr(&group_bins, bins);
    var todo = (atomicLoad(&group_bins) & 0xffffu) | bins;
    while (todo != 0u) {
        let b = firstLeadingBit(todo);
        todo &= ~(1u << b);
        let sh = 8u * (b & 3u);
        var sw = Lane(ln.base, ln.x0, 0, 0);
        if ((bins & (1u << b)) != 0u) {
            sw.y0 = ln.y0 + i32((first[b >> 2u] >> sh) & 0xffu);
            sw.y1 = ln.y0 + i32((last[b >> 2u] >> sh) & 0xffu) + 1;
        }
        sweep(sw, Level(0u, i32(16u * b)), true, b);
    }
    atomicStore(&group_bins, 0u);
}
