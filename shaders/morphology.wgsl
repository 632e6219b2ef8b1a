// Disc morphology and the binary median (METHOD.md steps 3, 6, 8; mirrors
// src/cpu/morphology.rs). Dilation by the disc of radius r is two passes whose cost does not
// grow with r:
// `column_distance`: per column, the distance to the nearest set pixel, capped at r + 1,
//   from the OR of up to three input masks (optionally complemented, for erosion), one
//   invocation per 8 columns. The downward sweep writes 0 exactly where the input is set, so
//   the upward sweep reads only the distance plane. `column_distance_median` takes the 3×3
//   binary median of one mask instead, computed on the fly (the damage chain's first pass).
// `row_cover`: per row, pixel x′ with distance g ≤ r covers [x′ − w(g), x′ + w(g)],
//   w(g) = ⌊√(r² − g²)⌋; two sweeps find the covered pixels; optionally complemented and
//   counted. Erosion = NOT dilate(NOT X), closing and opening chain these. A job may dilate by
//   D ⊕ D instead (`sum`: the disc added to itself, extent 2r, its half widths from the
//   table's second part): the damage chain's two middle erosions are one such (src/cpu/
//   morphology.rs `erode_twice`).
// `median`: the binary median of one mask (damage chain windows over 3×3).
//
// The distance plane dominates the traffic, so it is as narrow as the cap allows: 4 bits a
// pixel (8 to a word) when cap ≤ 15, else 8 bits (4 to a word); `dbits` chooses. Either way
// one column invocation owns 8 columns: one word of a 4-bit plane, two of an 8-bit one.
//
// Independent dilations (the blocking filter's inner closings) run side by side as z-jobs of
// one dispatch: workgroup z picks the job (input, radius, half widths, distance plane,
// output), so they cost the dispatches of one. Each invocation still runs one sweep pair,
// keeping its loop count (llvmpipe's loop budget, shaders/README.md).
//
// The disc's half widths come from one table of every radius (`discs`), so a job's radius
// may be decided on the device: an `auto_radius` job (damage.radius = "auto") takes R from
// this frame's mesh pitch in the counts (`auto_radius()`, mirroring DamageConfig::scale in
// src/config.rs), and a `record_radius` job's column pass records it in the counts.

struct Job {
    // The shape's extent: the disc's radius, or twice it for D ⊕ D (`sum`).
    r: u32,
    cap: u32,
    // Bits per distance (4 or 8), distance words per row, the plane's first word.
    dbits: u32,
    dwords: u32,
    dist_at: u32,
    n_in: u32,
    invert_in: u32,
    in0: u32,
    in1: u32,
    in2: u32,
    out_offset: u32,
    invert_out: u32,
    count_slot: u32,
    median_size: u32,
    // 1: r, cap, dbits, dwords from the mesh pitch in the counts (`job_at`).
    auto_radius: u32,
    // 1: invocation 0 of the column pass records r in COUNT_DAMAGE_RADIUS.
    record_radius: u32,
    // The shape's half widths start at discs[table]; sum = 1: D ⊕ D.
    table: u32,
    sum: u32,
    pad0: u32,
    pad1: u32,
}

struct Params {
    frame: Geometry,
    // ceil(W/8): column invocations per job.
    column_groups: u32,
    // Rows per column invocation (dispatch y = chunk); see `chunk_rows`.
    chunk_rows: u32,
    // Mask words per row invocation (dispatch y = chunk); see `row_cover`.
    row_chunk_words: u32,
    // damage.radius = "auto": R = radius_permille * pitch / 1000 in [1, radius_most], or
    // radius_fallback below pitch_min_confidence.
    radius_permille: u32,
    radius_fallback: u32,
    pitch_min_confidence: u32,
    radius_most: u32,
    pad0: u32,
    // JOBS and DISC_ROW come from src/gpu/stages/morphology.rs.
    jobs: array<Job, JOBS>,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read_write> masks: array<u32>;
@group(0) @binding(2) var<storage, read_write> dist: array<u32>;
@group(0) @binding(3) var<storage, read_write> counts: array<atomic<u32>>;
// One byte an entry, four to a word (the first in the low byte): w(g) = floor(sqrt(r^2 - g^2))
// at byte r * DISC_ROW + g, every r up to MAX_RADIUS; then D ⊕ D's half widths for g up to 2r
// at byte SUM_AT + r * SUM_ROW + g.
@group(0) @binding(4) var<storage, read> discs: array<u32>;

// R of this frame from the smoothed mesh pitch (1/16 px) and its confidence, and 1 when it
// came from them (else the fallback, 0).
fn auto_radius() -> vec2<u32> {
    let pitch16 = atomicLoad(&counts[COUNT_PITCH]);
    let confidence = atomicLoad(&counts[COUNT_PITCH_CONFIDENCE]);
    if (pitch16 == 0u || confidence < p.pitch_min_confidence) {
        return vec2<u32>(p.radius_fallback, 0u);
    }
    let r = (pitch16 * p.radius_permille + 8000u) / 16000u;
    return vec2<u32>(clamp(r, 1u, max(p.radius_most, 1u)), 1u);
}

// Job z of the dispatch, its radius from the counts when it is auto. The distance plane
// stays 8 bits a pixel then: a width chosen from a value loaded from storage is not known to
// be uniform, and llvmpipe ran both sides of every `dbits` branch (twice the cost).
fn job_at(z: u32) -> Job {
    var job = p.jobs[z];
    if (job.auto_radius != 0u) {
        let r = auto_radius().x;
        job.r = select(r, 2u * r, job.sum != 0u);
        job.cap = job.r + 1u;
        job.table = select(r * DISC_ROW, SUM_AT + r * SUM_ROW, job.sum != 0u);
    }
    return job;
}

// The damage chain's first column pass records R (and whether it came from the pitch).
fn record_radius(job: Job, id: vec3<u32>) {
    if (job.record_radius != 0u && all(id == vec3<u32>(0u))) {
        atomicStore(&counts[COUNT_DAMAGE_RADIUS], job.r);
        atomicStore(&counts[COUNT_DAMAGE_RADIUS_AUTO], select(0u, auto_radius().y, job.auto_radius != 0u));
    }
}

fn input_word(job: Job, y: u32, q: u32) -> u32 {
    let at = y * p.frame.mask_row_words + q;
    var word = masks[job.in0 + at];
    if (job.n_in > 1u) {
        word |= masks[job.in1 + at];
    }
    if (job.n_in > 2u) {
        word |= masks[job.in2 + at];
    }
    if (job.invert_in != 0u) {
        word = ~word;
    }
    return word;
}

// The distances of one invocation's 8 columns: columns 0–3 and 4–7.
struct Dist8 {
    lo: vec4<u32>,
    hi: vec4<u32>,
}

fn dist_step(d: vec4<u32>, on: vec4<bool>, cap: u32) -> vec4<u32> {
    return select(min(d + vec4<u32>(1u), vec4<u32>(cap)), vec4<u32>(0u), on);
}

// One step of a column sweep: 0 where the input bit (bits 0–7) is set, else one more than the
// row before, capped.
fn column_step(job: Job, d: Dist8, bits: u32) -> Dist8 {
    let b = vec4<u32>(bits);
    let one = vec4<u32>(1u);
    let lo = ((b >> vec4<u32>(0u, 1u, 2u, 3u)) & one) == one;
    let hi = ((b >> vec4<u32>(4u, 5u, 6u, 7u)) & one) == one;
    return Dist8(dist_step(d.lo, lo, job.cap), dist_step(d.hi, hi, job.cap));
}

// The distance words of columns 8·wx.. in row y.
fn dist_at(job: Job, y: u32, wx: u32) -> u32 {
    return job.dist_at + y * job.dwords + wx * (job.dbits >> 2u);
}

fn dist_store(job: Job, at: u32, d: Dist8) {
    if (job.dbits == 4u) {
        let v = (d.lo << vec4<u32>(0u, 4u, 8u, 12u)) | (d.hi << vec4<u32>(16u, 20u, 24u, 28u));
        dist[at] = v.x | v.y | v.z | v.w;
    } else {
        dist[at] = pack4(d.lo);
        dist[at + 1u] = pack4(d.hi);
    }
}

fn dist_load(job: Job, at: u32) -> Dist8 {
    if (job.dbits == 4u) {
        let w = vec4<u32>(dist[at]);
        let m = vec4<u32>(15u);
        return Dist8((w >> vec4<u32>(0u, 4u, 8u, 12u)) & m, (w >> vec4<u32>(16u, 20u, 24u, 28u)) & m);
    }
    return Dist8(unpack4(dist[at]), unpack4(dist[at + 1u]));
}

// Column passes split the height into chunks of `chunk_rows` rows, one invocation each, so
// that a large GPU gets many more invocations than columns. Distances are capped at
// cap = r + 1, so set pixels more than r rows away only ever give the cap: a sweep started
// r rows before its chunk, at d = cap, reaches the chunk exactly as a sweep over the whole
// column would. The halo rows are read, never written.
struct Chunk {
    y0: u32,
    y1: u32,
    // First row of the downward sweep, one past the last of the upward sweep.
    start: u32,
    end: u32,
}

fn chunk_rows(job: Job, chunk: u32) -> Chunk {
    let y0 = chunk * p.chunk_rows;
    let y1 = min(y0 + p.chunk_rows, p.frame.height);
    return Chunk(y0, y1, y0 - min(y0, job.r), min(y1 + job.r, p.frame.height));
}

// The upward sweep from the rows below the chunk (their input: those rows belong to another
// invocation), then over the chunk, where the downward sweep wrote 0 exactly where the input
// is set, so it reads only the distance plane.
fn column_up(job: Job, wx: u32, c: Chunk, median: bool) {
    var d = Dist8(vec4<u32>(job.cap), vec4<u32>(job.cap));
    let zero = vec4<u32>(0u);
    let q = wx >> 2u;
    let shift = (wx & 3u) * 8u;
    for (var yy = i32(c.end) - 1; yy >= i32(c.y1); yy--) {
        var bits = 0u;
        if (median) {
            bits = majority9(row_sum(job.in0, yy - 1, q), row_sum(job.in0, yy, q), row_sum(job.in0, yy + 1, q));
        } else {
            bits = input_word(job, u32(yy), q);
        }
        d = column_step(job, d, bits >> shift);
    }
    for (var yy = i32(c.y1) - 1; yy >= i32(c.y0); yy--) {
        let at = dist_at(job, u32(yy), wx);
        let down = dist_load(job, at);
        d = Dist8(dist_step(d.lo, down.lo == zero, job.cap), dist_step(d.hi, down.hi == zero, job.cap));
        dist_store(job, at, Dist8(min(d.lo, down.lo), min(d.hi, down.hi)));
    }
}

@compute @workgroup_size(64)
fn column_distance(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(workgroup_id) group: vec3<u32>,
) {
    let wx = id.x;
    if (wx >= p.column_groups) {
        return;
    }
    let job = job_at(group.z);
    record_radius(job, id);
    let c = chunk_rows(job, id.y);
    let q = wx >> 2u;
    let shift = (wx & 3u) * 8u;
    var d = Dist8(vec4<u32>(job.cap), vec4<u32>(job.cap));
    for (var y = c.start; y < c.y1; y++) {
        d = column_step(job, d, input_word(job, y, q) >> shift);
        if (y >= c.y0) {
            dist_store(job, dist_at(job, y, wx), d);
        }
    }
    column_up(job, wx, c, false);
}

// Per-pixel sums of three horizontal neighbours in one row (clamped, replicated borders) of
// mask `base` around word q: ones = bit 0 of the sum, twos = bit 1.
struct RowSum {
    ones: u32,
    twos: u32,
}

fn row_sum(base: u32, y: i32, q: u32) -> RowSum {
    let row = mask_row(base, p.frame.width, p.frame.height, p.frame.mask_row_words, q, y);
    let l = mask_row_shifted(row, p.frame.width, q, -1);
    let c = mask_row_shifted(row, p.frame.width, q, 0);
    let r = mask_row_shifted(row, p.frame.width, q, 1);
    return RowSum(l ^ c ^ r, (l & c) | (l & r) | (c & r));
}

// At least 5 of the 9 set, bit-sliced: with O = Σ ones and T = Σ twos (each 0..3) the count
// is O + 2T = o0 + 2·u0 + 4·(u1 + t1), where u = o1 + t0.
fn majority9(a: RowSum, b: RowSum, c: RowSum) -> u32 {
    let o0 = a.ones ^ b.ones ^ c.ones;
    let o1 = (a.ones & b.ones) | (a.ones & c.ones) | (b.ones & c.ones);
    let t0 = a.twos ^ b.twos ^ c.twos;
    let t1 = (a.twos & b.twos) | (a.twos & c.twos) | (b.twos & c.twos);
    let u0 = o1 ^ t0;
    let u1 = o1 & t0;
    return (u1 & t1) | ((u1 ^ t1) & (u0 | o0));
}

// column_distance of the 3×3 binary median of mask in0 (the damage chain's first pass), the
// median computed on the fly from three row sums that slide down with y: no median pass, no
// median mask, and no loops beyond the sweeps (llvmpipe's loop budget).
@compute @workgroup_size(64)
fn column_distance_median(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    if (wx >= p.column_groups) {
        return;
    }
    let job = job_at(0u);
    record_radius(job, id);
    let c = chunk_rows(job, id.y);
    let q = wx >> 2u;
    let shift = (wx & 3u) * 8u;
    var above = row_sum(job.in0, i32(c.start) - 1, q);
    var centre = row_sum(job.in0, i32(c.start), q);
    var below = row_sum(job.in0, i32(c.start) + 1, q);
    var d = Dist8(vec4<u32>(job.cap), vec4<u32>(job.cap));
    for (var y = c.start; y < c.y1; y++) {
        d = column_step(job, d, majority9(above, centre, below) >> shift);
        if (y >= c.y0) {
            dist_store(job, dist_at(job, y, wx), d);
        }
        above = centre;
        centre = below;
        below = row_sum(job.in0, i32(y) + 2, q);
    }
    column_up(job, wx, c, true);
}

fn half_width(job: Job, g: u32) -> u32 {
    let i = job.table + g;
    return (discs[i >> 2u] >> ((i & 3u) * 8u)) & 0xffu;
}

// Row passes split each row into chunks of `row_chunk_words` mask words, one invocation each
// (dispatch y = chunk), for the same reason as the column chunks: an interval reaches at most
// r pixels from where it starts, so sweeps started r pixels outside the chunk are exact.
@compute @workgroup_size(64)
fn row_cover(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(workgroup_id) group: vec3<u32>,
) {
    let y = id.x;
    if (y >= p.frame.height) {
        return;
    }
    let job = job_at(group.z);
    let row = job.out_offset + y * p.frame.mask_row_words;
    let drow = job.dist_at + y * job.dwords;
    let dmask = (1u << job.dbits) - 1u;
    let x0 = id.y * p.row_chunk_words * 32u;
    let x1 = min(x0 + p.row_chunk_words * 32u, p.frame.width);
    // One distance word serves `per` = 8 (or 4) pixels; the sweeps go a distance word at a
    // time, so loads and stores are not masked per pixel (llvmpipe runs both sides of an
    // `if`). Starting at a word boundary only adds real pixels to the halo.
    let per = 32u / job.dbits;
    // Left to right: the rightmost pixel reached by an interval starting at or left of x.
    let first = (x0 - min(x0, job.r)) / per;
    let last = (x1 - 1u) / per;
    var reach = -1;
    var word = 0u;
    for (var dw = first; dw <= last; dw++) {
        let d = dist[drow + dw];
        let base = dw * per;
        for (var i = 0u; i < min(per, p.frame.width - base); i++) {
            let x = base + i;
            let g = (d >> (i * job.dbits)) & dmask;
            if (g <= job.r) {
                reach = max(reach, i32(x + half_width(job, g)));
            }
            if (reach >= i32(x) && x >= x0) {
                word |= 1u << (x & 31u);
            }
        }
        let end_x = min(base + per, p.frame.width);
        if (((end_x & 31u) == 0u || end_x == p.frame.width) && end_x > x0) {
            masks[row + ((end_x - 1u) >> 5u)] = word;
            word = 0u;
        }
    }
    // Right to left: the leftmost pixel reached by an interval starting at or right of x.
    let top = (min(x1 + job.r, p.frame.width) - 1u) / per;
    let bottom = x0 / per;
    var reach_left = i32(p.frame.width) + 1;
    var total = 0u;
    word = 0u;
    for (var dw = i32(top); dw >= i32(bottom); dw--) {
        let d = dist[drow + u32(dw)];
        let base = u32(dw) * per;
        for (var i = i32(min(per, p.frame.width - base)) - 1; i >= 0; i--) {
            let x = base + u32(i);
            let g = (d >> (u32(i) * job.dbits)) & dmask;
            if (g <= job.r) {
                reach_left = min(reach_left, i32(x) - i32(half_width(job, g)));
            }
            if (reach_left <= i32(x) && x < x1) {
                word |= 1u << (x & 31u);
            }
        }
        if ((base & 31u) == 0u && base < x1) {
            var out = word | masks[row + (base >> 5u)];
            if (job.invert_out != 0u) {
                out = ~out & valid_bits(base >> 5u, p.frame.width);
            }
            masks[row + (base >> 5u)] = out;
            total += countOneBits(out);
            word = 0u;
        }
    }
    if (job.count_slot != 0xffffffffu && total != 0u) {
        atomicAdd(&counts[job.count_slot], total);
    }
}

@compute @workgroup_size(8, 8)
fn median(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y = id.y;
    if (wx >= p.frame.mask_row_words || y >= p.frame.height) {
        return;
    }
    let job = p.jobs[0];
    masks[job.out_offset + y * p.frame.mask_row_words + wx] =
        binary_median_word(job.in0, p.frame.width, p.frame.height, p.frame.mask_row_words, wx, y, job.median_size);
}
