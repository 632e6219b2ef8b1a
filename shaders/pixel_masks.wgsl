// The per-pixel masks of a frame, steps 3, 4 and 6 of METHOD.md made together because they
// read the same filtered pixels I_k (mirrors src/cpu/pixel_masks.rs):
// - LSPD's sharpness masks: S = I − G⊗I (the step-2 Gaussian again), DDT, one mask per plane
//   (lspd.wgsl takes their binary median and ORs them);
// - single differencing: D = I_k − I_{k−1}, DDT, ORed over the planes → SD_k, counted for the
//   motion indicator and the duplicate test; SD_0 = 0 (has_previous = 0);
// - background subtraction: T_c = DDT(I_k,c − B̃_c), counted per plane. On frames without a
//   background update (k mod m ≠ 0, COUNT_STATE_PHASE ≠ 0) B̃ is already final when the frame
//   arrives, so `main` does it too; on update frames `subtract_ddt` runs after the smoothing
//   instead.
// I_k and I_{k−1} are the two halves of the filtered planes, I_k in half COUNT_STATE_CUR.
// `main` runs before frame_error (which needs SD_k's count), so a skipped frame pays for its
// other masks too (none is state), and it reads the frame state with the last accepted
// frame's step applied, which frame_error takes only after it (COUNT_STATE_PENDING);
// `subtract_ddt` runs after frame_error and reads the state as it is. One invocation per
// mask word (32 pixels), over the five planes.
// With the mesh pitch's thread mask (thread_sign = t > 0, src/cpu/mesh_pitch.rs `threads`),
// `main` also writes the V plane's S ≤ −t and S ≥ t at threads_offset and counts them: the
// pitch copies the one with fewer pixels.

struct Params {
    frame: Geometry,
    has_previous: u32,
    // m, tmcsu.sampling (for the pending step of k mod m).
    sampling: u32,
    mask_words: u32,
    sd_offset: u32,
    sharp_offset: u32,
    temporal_offset: u32,
    threads_offset: u32,
    // t of the thread mask; 0: none.
    thread_sign: u32,
    corner: u32,
    edge: u32,
    centre: u32,
    pad2: u32,
    th_sd: array<vec4<u32>, 5>,
    th_lspd: array<vec4<u32>, 5>,
    th_temporal: array<vec4<u32>, 5>,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> planes_in: array<u32>;
@group(0) @binding(2) var<storage, read> previous: array<u32>;
@group(0) @binding(3) var<storage, read> smoothed: array<u32>;
@group(0) @binding(4) var<storage, read_write> masks: array<u32>;
@group(0) @binding(5) var<storage, read_write> counts: array<atomic<u32>>;

// Where I_k and I_{k−1} start in the filtered planes (planes_in and previous both bind them).
var<private> cur_half: u32;
var<private> prev_half: u32;

fn find_halves(cur: u32) {
    let planes = 5u * p.frame.plane_row_words * p.frame.height;
    cur_half = cur * planes;
    prev_half = (1u - cur) * planes;
}

// T_c of the mask word at (wx, y), written and counted.
fn store_temporal(c: u32, wx: u32, y: u32, word: u32) {
    masks[p.temporal_offset + c * p.mask_words + y * p.frame.mask_row_words + wx] = word;
    if (word != 0u) {
        atomicAdd(&counts[COUNT_TEMPORAL + c], countOneBits(word));
    }
}

// A row's words around plane word pw (pw − 1, pw, pw + 1, clamped), slid along the row so
// each word is read once.
struct Words3 {
    prev: u32,
    cur: u32,
    next: u32,
}

fn slide(w: Words3, row: u32, pw: u32) -> Words3 {
    return Words3(w.cur, w.next, planes_in[cur_half + row + min(pw + 2u, p.frame.plane_row_words - 1u)]);
}

fn words_row3(w: Words3, pw: u32) -> Row3 {
    let c = unpack4(w.cur);
    let before = select(byte_of(w.prev, 3u), c.x, pw == 0u);
    var r = vec4<u32>(c.y, c.z, c.w, byte_of(w.next, 0u));
    // Pixel W − 1 is its own right neighbour.
    let last = i32(p.frame.width) - 1 - i32(pw * 4u);
    r = select(r, c, vec4<i32>(0, 1, 2, 3) >= vec4<i32>(last));
    return Row3(vec4<u32>(before, c.x, c.y, c.z), c, r);
}

fn words_at(row: u32, pw: u32) -> Words3 {
    let at = cur_half + row;
    return Words3(
        planes_in[at + max(pw, 1u) - 1u],
        planes_in[at + pw],
        planes_in[at + min(pw + 1u, p.frame.plane_row_words - 1u)],
    );
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y = id.y;
    if (wx >= p.frame.mask_row_words || y >= p.frame.height) {
        return;
    }
    // The frame state as frame_error will have it, the pending step taken.
    let pending = atomicLoad(&counts[COUNT_STATE_PENDING]) != 0u;
    let phase = atomicLoad(&counts[COUNT_STATE_PHASE]);
    find_halves(atomicLoad(&counts[COUNT_STATE_CUR]) ^ select(0u, 1u, pending));
    let subtract = select(phase, next_phase(phase, p.sampling), pending) != 0u;
    let valid = valid_bits(wx, p.frame.width);
    let above = u32(max(i32(y) - 1, 0)) * p.frame.plane_row_words;
    let below = min(y + 1u, p.frame.height - 1u) * p.frame.plane_row_words;
    let first = wx * 8u;
    var sd = 0u;
    var dark = 0u;
    var bright = 0u;
    for (var c = 0u; c < 5u; c++) {
        let base = c * p.frame.plane_row_words * p.frame.height;
        var sharp = 0u;
        var temporal = 0u;
        var wt = words_at(base + above, first);
        var wm = words_at(base + y * p.frame.plane_row_words, first);
        var wb = words_at(base + below, first);
        // The mask word's 32 pixels are eight plane words.
        for (var k = 0u; k < 8u; k++) {
            let pw = first + k;
            if (pw >= p.frame.plane_row_words) {
                break;
            }
            let m = words_row3(wm, pw);
            let current = vec4<i32>(m.c);
            let blurred = gauss4(words_row3(wt, pw), m, words_row3(wb, pw), p.corner, p.edge, p.centre);
            let high = current - vec4<i32>(blurred);
            sharp |= bits4(ddt4(high, p.th_lspd[c].x, p.th_lspd[c].y)) << (4u * k);
            if (c == 4u && p.thread_sign != 0u) {
                dark |= bits4(ddt4(high, p.thread_sign, 0u)) << (4u * k);
                bright |= bits4(ddt4(high, 0u, p.thread_sign)) << (4u * k);
            }
            let at = base + y * p.frame.plane_row_words + pw;
            if (p.has_previous != 0u) {
                let d = current - vec4<i32>(unpack4(previous[prev_half + at]));
                sd |= bits4(ddt4(d, p.th_sd[c].x, p.th_sd[c].y)) << (4u * k);
            }
            if (subtract) {
                let d = current - vec4<i32>(unpack4(smoothed[at]));
                temporal |= bits4(ddt4(d, p.th_temporal[c].x, p.th_temporal[c].y)) << (4u * k);
            }
            wt = slide(wt, base + above, pw);
            wm = slide(wm, base + y * p.frame.plane_row_words, pw);
            wb = slide(wb, base + below, pw);
        }
        masks[p.sharp_offset + c * p.mask_words + y * p.frame.mask_row_words + wx] = sharp & valid;
        if (subtract) {
            store_temporal(c, wx, y, temporal & valid);
        }
    }
    if (p.thread_sign != 0u) {
        let at = p.threads_offset + y * p.frame.mask_row_words + wx;
        dark &= valid;
        bright &= valid;
        masks[at] = dark;
        masks[at + p.mask_words] = bright;
        atomicAdd(&counts[COUNT_THREADS_DARK], countOneBits(dark));
        atomicAdd(&counts[COUNT_THREADS_BRIGHT], countOneBits(bright));
    }
    sd &= valid;
    masks[p.sd_offset + y * p.frame.mask_row_words + wx] = sd;
    if (sd != 0u) {
        atomicAdd(&counts[COUNT_SD], countOneBits(sd));
    }
}

// Background subtraction alone, for update frames (z = plane).
@compute @workgroup_size(8, 8)
fn subtract_ddt(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y = id.y;
    if (wx >= p.frame.mask_row_words || y >= p.frame.height) {
        return;
    }
    find_halves(atomicLoad(&counts[COUNT_STATE_CUR]));
    let c = id.z;
    let base = c * p.frame.plane_row_words * p.frame.height;
    var temporal = 0u;
    for (var k = 0u; k < 8u; k++) {
        let pw = wx * 8u + k;
        if (pw >= p.frame.plane_row_words) {
            break;
        }
        let at = base + y * p.frame.plane_row_words + pw;
        let d = vec4<i32>(unpack4(planes_in[cur_half + at])) - vec4<i32>(unpack4(smoothed[at]));
        temporal |= bits4(ddt4(d, p.th_temporal[c].x, p.th_temporal[c].y)) << (4u * k);
    }
    store_temporal(c, wx, y, temporal & valid_bits(wx, p.frame.width));
}
