// The appearance check (issue 10, part 3; CPU mirror src/cpu/appearance.rs): gate_k, the
// damage that looks like the water seen through the mesh around it.
//
// `tiles`: one invocation per 16×16 tile, summing count, R, G, B of the candidates
// (damage ∧ ¬FG) and of the water (¬damage ∧ ¬FG), four pixels of a plane word at a time.
// The gate itself, each tile judged from the sums around it, is `looks_like_water` in
// appearance_gate.wgsl, which the evidence pass includes and runs: gate_k is never written.

struct Params {
    frame: Geometry,
    tiles_x: u32,
    tiles_y: u32,
    // Words of one u8 plane (R, G, B follow one another in the filtered buffer).
    plane_words: u32,
    fg_offset: u32,
    damage_offset: u32,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> planes: array<u32>;
@group(0) @binding(2) var<storage, read> masks: array<u32>;
// Per tile: candidates' count, ΣR, ΣG, ΣB, then the water's.
@group(0) @binding(3) var<storage, read_write> tile_sums: array<u32>;
// The frame state: I_k is the filtered planes' half COUNT_STATE_CUR.
@group(0) @binding(4) var<storage, read> counts: array<u32>;

const TILE: u32 = 16u;

// The bytes of `word` whose bits of the 4-bit `m` are set, summed in two 16-bit lanes (bytes
// 0 + 1 low, 2 + 3 high): a tile's row adds at most 4 · 2 · 255 to a lane, its 16 rows 32640.
fn masked_byte_lanes(word: u32, m: u32) -> u32 {
    let spread = (m & 1u) | ((m & 2u) << 7u) | ((m & 4u) << 14u) | ((m & 8u) << 21u);
    let v = word & (spread * 0xffu);
    return (v & 0x00ff00ffu) + ((v >> 8u) & 0x00ff00ffu);
}

fn fold_lanes(lanes: u32) -> u32 {
    return (lanes & 0xffffu) + (lanes >> 16u);
}

// One invocation per tile, its 16 rows summed in registers (no workgroup atomics).
@compute @workgroup_size(8, 8)
fn tiles(@builtin(global_invocation_id) id: vec3<u32>) {
    let tx = id.x;
    let ty = id.y;
    if (tx >= p.tiles_x || ty >= p.tiles_y) {
        return;
    }
    let x0 = tx * TILE;
    let shift = x0 % 32u;
    let left = p.frame.width - x0;
    let inside = select(0xffffu, (1u << left) - 1u, left < TILE);
    // Plane words of the tile's row that hold pixels of the frame.
    let words = min(4u, (left + 3u) / 4u);
    // I_k is the filtered planes' half COUNT_STATE_CUR.
    let half = counts[COUNT_STATE_CUR] * 5u * p.plane_words;
    var n = vec2<u32>(0u);
    var c = vec3<u32>(0u);
    var w = vec3<u32>(0u);
    for (var y = ty * TILE; y < min(ty * TILE + TILE, p.frame.height); y++) {
        let m = y * p.frame.mask_row_words + x0 / 32u;
        let fg = (masks[p.fg_offset + m] >> shift) & 0xffffu;
        let damage = (masks[p.damage_offset + m] >> shift) & 0xffffu;
        let cand = damage & ~fg & inside;
        let water = ~damage & ~fg & inside;
        n += vec2<u32>(countOneBits(cand), countOneBits(water));
        let at = half + y * p.frame.plane_row_words + x0 / 4u;
        for (var i = 0u; i < words; i++) {
            let cm = (cand >> (4u * i)) & 0xfu;
            let wm = (water >> (4u * i)) & 0xfu;
            for (var ch = 0u; ch < 3u; ch++) {
                let word = planes[ch * p.plane_words + at + i];
                c[ch] += masked_byte_lanes(word, cm);
                w[ch] += masked_byte_lanes(word, wm);
            }
        }
    }
    let t = (ty * p.tiles_x + tx) * 8u;
    tile_sums[t] = n.x;
    tile_sums[t + 4u] = n.y;
    for (var ch = 0u; ch < 3u; ch++) {
        tile_sums[t + 1u + ch] = fold_lanes(c[ch]);
        tile_sums[t + 5u + ch] = fold_lanes(w[ch]);
    }
}
