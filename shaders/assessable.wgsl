// The assessable area (issue 13; CPU mirror src/cpu/assessable.rs, which states the rule), in
// one dispatch: `tiles`, one workgroup of LANES lanes looping over the 16x16 tiles, in four
// phases with a barrier between them: the LSPD pixels per tile, the seed rule over the window
// of tiles, the enclosed-hole rule (net within reach on three sides or four), the same rule
// over its own tiles on all four sides (gaps enclosed by the area). The tile buffer holds
// four arrays of tiles_w * tiles_h words one after another: counts, seeds, filled tiles,
// assessable tiles. The mask (every pixel of an assessable tile) is not expanded on the
// device: the evidence pass reads the assessable tiles as its gate, and the readback takes
// them to the host, which expands them (src/gpu/stages/assessable.rs `expand`). A tile is half a mask
// word wide, so its row of pixels is 16 bits of one word. With `inside` (assess.overshoot_inside)
// the lane that decides a tile also counts the T_c pixels in it when it is assessable, and
// its pixels, for the foreground's overshoot exclusion: the pass runs after the background
// subtraction, so T_c is made by then on every frame.

struct Params {
    frame: Geometry,
    tiles_w: u32,
    tiles_h: u32,
    // LSPD_k in the arena, in words.
    lspd_offset: u32,
    window: u32,
    density_permille: u32,
    occupied_permille: u32,
    occupied_percent: u32,
    fill: u32,
    // Holes up to this many mesh pitches across when the pitch is known (0: fill alone).
    fill_pitches: u32,
    // The count slot holding the smoothed mesh pitch in 1/16 px (0 = none yet), or 0xffffffff
    // when the pitch stage does not run.
    pitch_slot: u32,
    // 1: count T_c and the pixels inside the area (COUNT_TEMPORAL_INSIDE, COUNT_ASSESSED).
    inside: u32,
    // T_0 in the arena, in words, and the words of one mask.
    temporal_offset: u32,
    mask_words: u32,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> masks: array<u32>;
@group(0) @binding(2) var<storage, read_write> counts: array<atomic<u32>>;
@group(0) @binding(3) var<storage, read_write> tile_words: array<u32>;

const SIDE: u32 = 16u;
const MAX_RADIUS: u32 = 4u;
// MAX_HOLE / 32: the largest reach of the hole rule, in tiles.
const MAX_FILL: u32 = 32u;

fn tile_count() -> u32 {
    return p.tiles_w * p.tiles_h;
}

// Pixels of tile (tx, ty) inside the frame.
fn tile_area(tx: u32, ty: u32) -> u32 {
    return min(SIDE, p.frame.width - SIDE * tx) * min(SIDE, p.frame.height - SIDE * ty);
}

// Window radius: about three mesh pitches when the pitch is known, else the configured one.
fn radius() -> u32 {
    if (p.pitch_slot != 0xffffffffu) {
        let pitch16 = atomicLoad(&counts[p.pitch_slot]);
        if (pitch16 > 0u) {
            let three = 3u * pitch16;
            let r = (select(0u, three - 256u, three > 256u) + 511u) / 512u;
            return clamp(r, 1u, MAX_RADIUS);
        }
    }
    return p.window;
}

// Reach of the hole rule in tiles: fill_pitches pitches when the pitch is known and that is
// more than fill, at most MAX_FILL.
fn reach() -> u32 {
    if (p.pitch_slot != 0xffffffffu && p.fill_pitches > 0u) {
        let pitch16 = atomicLoad(&counts[p.pitch_slot]);
        if (pitch16 > 0u) {
            return max(p.fill, min((p.fill_pitches * pitch16 + 511u) / 512u, MAX_FILL));
        }
    }
    return p.fill;
}

// Set pixels of the mask at arena word `mask_at` in tile (tx, ty): 16 bits of a word per row.
fn tile_bits(mask_at: u32, tx: u32, ty: u32) -> u32 {
    let shift = 16u * (tx % 2u);
    let y1 = min(SIDE * ty + SIDE, p.frame.height);
    var c = 0u;
    for (var y = SIDE * ty; y < y1; y++) {
        let word = masks[mask_at + y * p.frame.mask_row_words + tx / 2u];
        c += countOneBits((word >> shift) & 0xffffu);
    }
    return c;
}

// LSPD pixels of tile t.
fn count(t: u32) {
    tile_words[t] = tile_bits(p.lspd_offset, t % p.tiles_w, t / p.tiles_w);
}

// The seed rule of tile t over the counts of its window (radius a), and its own where the
// frame cuts the window.
fn seed(t: u32, a: u32) {
    let n = tile_count();
    let tx = t % p.tiles_w;
    let ty = t / p.tiles_w;
    let x0 = select(0u, tx - a, tx >= a);
    let y0 = select(0u, ty - a, ty >= a);
    let x1 = min(tx + a + 1u, p.tiles_w);
    let y1 = min(ty + a + 1u, p.tiles_h);
    var sum = 0u;
    var pixels = 0u;
    var occupied = 0u;
    for (var uy = y0; uy < y1; uy++) {
        for (var ux = x0; ux < x1; ux++) {
            let c = tile_words[uy * p.tiles_w + ux];
            let area = tile_area(ux, uy);
            sum += c;
            pixels += area;
            occupied += select(0u, 1u, 1000u * c >= p.occupied_permille * area);
        }
    }
    let window_tiles = (x1 - x0) * (y1 - y0);
    // Where the frame cuts the window, the tile itself occupied too (src/cpu/assessable.rs,
    // step 1).
    let cut = tx < a || ty < a || tx + a >= p.tiles_w || ty + a >= p.tiles_h;
    let own = 1000u * tile_words[t] >= p.occupied_permille * tile_area(tx, ty);
    let ok = 1000u * sum >= p.density_permille * pixels
        && 100u * occupied >= p.occupied_percent * window_tiles && (own || !cut);
    tile_words[n + t] = select(0u, 1u, ok);
}

// Tile (tx, ty) of the tile array at word `at` is set.
fn is_set(at: u32, tx: u32, ty: u32) -> bool {
    return tile_words[at + ty * p.tiles_w + tx] != 0u;
}

// How many of the four sides of tile t have a set tile of the array at word `at` within r
// tiles.
fn enclosed(at: u32, t: u32, r: u32) -> u32 {
    let tx = t % p.tiles_w;
    let ty = t / p.tiles_w;
    var left = false;
    var right = false;
    var up = false;
    var down = false;
    for (var k = 1u; k <= r; k++) {
        left = left || (k <= tx && is_set(at, tx - k, ty));
        right = right || (tx + k < p.tiles_w && is_set(at, tx + k, ty));
        up = up || (k <= ty && is_set(at, tx, ty - k));
        down = down || (ty + k < p.tiles_h && is_set(at, tx, ty + k));
    }
    return u32(left) + u32(right) + u32(up) + u32(down);
}

// The enclosed-hole rule of tile t over the seeds, within r tiles.
fn fill(t: u32, r: u32) {
    let n = tile_count();
    let ok = is_set(n, t % p.tiles_w, t / p.tiles_w) || enclosed(n, t, r) >= 3u;
    tile_words[2u * n + t] = select(0u, 1u, ok);
}

// The same rule over the filled tiles, on all four sides: gaps enclosed by the area.
fn close_gaps(t: u32, r: u32) {
    let n = tile_count();
    let tx = t % p.tiles_w;
    let ty = t / p.tiles_w;
    let ok = is_set(2u * n, tx, ty) || enclosed(2u * n, t, r) == 4u;
    tile_words[3u * n + t] = select(0u, 1u, ok);
    if (ok && p.inside != 0u) {
        count_inside(tx, ty);
    }
}

// T_c's pixels in the assessable tile (tx, ty), and its pixels, added to the area's counts.
fn count_inside(tx: u32, ty: u32) {
    atomicAdd(&counts[COUNT_ASSESSED], tile_area(tx, ty));
    for (var c = 0u; c < 5u; c++) {
        let n = tile_bits(p.temporal_offset + c * p.mask_words, tx, ty);
        if (n != 0u) {
            atomicAdd(&counts[COUNT_TEMPORAL_INSIDE + c], n);
        }
    }
}

// One workgroup, so that a barrier orders the phases: storageBarrier() is a control barrier
// that also makes each lane's storage writes before it visible to the workgroup's other lanes
// after it (WGSL's memory model; SPIR-V's OpControlBarrier with workgroup scope and
// storage-buffer memory semantics).
@compute @workgroup_size(LANES)
fn tiles(@builtin(local_invocation_index) lane: u32) {
    let n = tile_count();
    for (var t = lane; t < n; t += LANES) {
        count(t);
    }
    storageBarrier();
    let a = radius();
    for (var t = lane; t < n; t += LANES) {
        seed(t, a);
    }
    storageBarrier();
    let r = reach();
    for (var t = lane; t < n; t += LANES) {
        fill(t, r);
    }
    storageBarrier();
    for (var t = lane; t < n; t += LANES) {
        close_gaps(t, r);
    }
}
