// Damage evidence in net coordinates (issue 9; CPU mirror src/cpu/evidence.rs):
// E_k(x, y) = ((E_(k-1)(x - dx, y - dy) << 1) | damage_k(x, y)) & keep, a source outside the
// frame (or lost motion) giving 0, and damage_k counting only inside the gates of the stages
// that run: the assessable area, the appearance check's gate_k. The motion (dx, dy, lost) is
// the one net_motion left in the counts this frame (lost when that stage is off). One
// invocation per evidence word (four pixels) of a 16-row tile row, its rows in a loop: the
// source bytes come from two neighbouring words of the previous map, funnel-shifted, and the
// four damage bits from one mask word. E_k and E_(k-1) are the two halves of `maps`, E_k in
// half COUNT_STATE_CUR (the frame state, as for the filtered planes).
//
// Both gates are per 16×16 tile, and neither is expanded to a mask: the pass reads the
// assessable stage's tile words (assessable.wgsl `tiles`) and judges the appearance check's
// gate itself (appearance_gate.wgsl, over the sums of appearance.wgsl `tiles`), one dispatch
// each saved. An invocation's four pixels lie in one tile, so it takes both gates once for
// its 16 rows; the four invocations of a tile each judge it (sharing one judgment through
// workgroup memory and a barrier was dearer on llvmpipe, shaders/README.md).

struct Params {
    width: u32,
    height: u32,
    // Words per row of the u8 planes and of the masks.
    s4: u32,
    s32: u32,
    // damage_k in the mask arena, in words.
    damage_offset: u32,
    // 1 when the net_motion stage runs (else the motion is lost).
    motion: u32,
    // 2^window - 1.
    keep: u32,
    // Bit 0: damage counts only on assessable tiles (issue 13); bit 1: only on tiles that
    // pass the appearance check (issue 10).
    gate: u32,
    // The assessable tiles' words in `assess_tiles` (one per tile, row-major; 0 = not).
    assessable_at: u32,
    // The 16×16 tile grid of both gates, and the appearance check's rule.
    tiles_x: u32,
    tiles_y: u32,
    tolerance: u32,
    reach: u32,
    min_reference: u32,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> masks: array<u32>;
@group(0) @binding(2) var<storage, read> counts: array<u32>;
@group(0) @binding(3) var<storage, read_write> maps: array<u32>;
// Bound to another read-only buffer when the gate's stage is off.
@group(0) @binding(4) var<storage, read> assess_tiles: array<u32>;
@group(0) @binding(5) var<storage, read> tile_sums: array<u32>;

const TILE: u32 = 16u;

// Bytes i of a word where `ok` has bit i.
fn byte_mask(ok: u32) -> u32 {
    return select(0u, 0xffu, (ok & 1u) != 0u)
        | select(0u, 0xff00u, (ok & 2u) != 0u)
        | select(0u, 0xff0000u, (ok & 4u) != 0u)
        | select(0u, 0xff000000u, (ok & 8u) != 0u);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let ty = id.y;
    if (wx >= p.s4 || ty * TILE >= p.height) {
        return;
    }
    let x0 = i32(4u * wx);
    // Bytes of this word inside the frame.
    let here = byte_mask(select(0xfu, (1u << (p.width - 4u * wx)) - 1u, 4u * wx + 4u > p.width));

    let dx = bitcast<i32>(counts[COUNT_MOTION_DX]);
    let dy = bitcast<i32>(counts[COUNT_MOTION_DY]);
    let lost = p.motion == 0u || (counts[COUNT_MOTION_CONFIDENCE] >> 16u) != 0u;

    // Four source bytes starting at sx0 = x0 - dx (in row y - dy).
    let sx0 = x0 - dx;
    var in_row = 0u;
    for (var i = 0; i < 4; i++) {
        let sx = sx0 + i;
        in_row |= select(0u, 1u << u32(i), sx >= 0 && sx < i32(p.width));
    }
    let w0 = (sx0 - ((sx0 % 4) + 4) % 4) / 4;
    let shift = u32(sx0 - 4 * w0);
    let map_words = p.s4 * p.height;
    let cur = counts[COUNT_STATE_CUR];
    let last = i32(p.s4) - 1;
    let keep = p.keep * 0x01010101u;

    // The gates of the word's tile: damage_k counts there or nowhere.
    let tx = wx / 4u;
    var open = true;
    if ((p.gate & 1u) != 0u) {
        open = assess_tiles[p.assessable_at + ty * p.tiles_x + tx] != 0u;
    }
    if ((p.gate & 2u) != 0u && open) {
        let rule = AppearanceRule(p.tiles_x, p.tiles_y, p.tolerance, p.reach, p.min_reference);
        open = looks_like_water(rule, tx, ty);
    }
    let gate = select(0u, 0xfu, open);

    for (var y = ty * TILE; y < min(ty * TILE + TILE, p.height); y++) {
        let sy = i32(y) - dy;
        let row_ok = !lost && sy >= 0 && sy < i32(p.height);
        let ok = select(0u, in_row, row_ok);
        let base = (1u - cur) * map_words + u32(clamp(sy, 0, i32(p.height) - 1)) * p.s4;
        let a = maps[base + u32(clamp(w0, 0, last))];
        let b = maps[base + u32(clamp(w0 + 1, 0, last))];
        let hi = select(b << (32u - 8u * shift), 0u, shift == 0u);
        let old = ((a >> (8u * shift)) | hi) & byte_mask(ok);

        // damage_k at x0..x0+3: four bits of one mask word, spread to bytes.
        let damage = masks[p.damage_offset + y * p.s32 + wx / 8u];
        let bits = (damage >> (4u * (wx % 8u))) & gate;
        let d = (bits & 1u) | ((bits & 2u) << 7u) | ((bits & 4u) << 14u) | ((bits & 8u) << 21u);

        maps[cur * map_words + y * p.s4 + wx] = (((old << 1u) & 0xfefefefeu) | d) & keep & here;
    }
}
