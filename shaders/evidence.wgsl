// Damage evidence in net coordinates (issue 9; CPU mirror src/cpu/evidence.rs):
// E_k(x, y) = ((E_(k-1)(source(x, y)) << 1) | damage_k(x, y)) & keep, a source outside the
// frame (or lost motion) giving 0, and damage_k counting only inside the gates of the stages
// that run: the assessable area, the appearance check's gate_k. The motion (dx, dy, lost,
// and the roll and zoom M about the centre c: `source`) is the one net_motion left in the
// counts this frame (lost when that stage is off). One invocation per evidence word (four
// pixels) of a 16-row tile row, its rows in a loop: each source byte from its own word of the
// previous map (with M the four sources need not lie in one row or two words), and the four
// damage bits from one mask word. E_k and E_(k-1) are the two halves of `maps`, E_k in half
// COUNT_STATE_CUR (the frame state, as for the filtered planes).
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
    // The centre c of the motion's rotation and scale.
    centre_x: i32,
    centre_y: i32,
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
    let m = bitcast<i32>(counts[COUNT_MOTION_SCALE]);
    let r = bitcast<i32>(counts[COUNT_MOTION_ROTATION]);
    let lost = p.motion == 0u || (counts[COUNT_MOTION_CONFIDENCE] >> 16u) != 0u;
    let map_words = p.s4 * p.height;
    let cur = counts[COUNT_STATE_CUR];
    let prev = (1u - cur) * map_words;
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
        // The four source bytes (src/cpu/evidence.rs `source`), each from its own word.
        let y1 = i32(y) - dy;
        let v = y1 - p.centre_y;
        var old = 0u;
        for (var i = 0; i < 4; i++) {
            let x1 = x0 + i - dx;
            let u = x1 - p.centre_x;
            let sx = x1 - ((m * u - r * v + 32768) >> 16u);
            let sy = y1 - ((r * u + m * v + 32768) >> 16u);
            let ok = !lost && sx >= 0 && sx < i32(p.width) && sy >= 0 && sy < i32(p.height);
            let cx = u32(clamp(sx, 0, i32(p.width) - 1));
            let cy = u32(clamp(sy, 0, i32(p.height) - 1));
            let byte = (maps[prev + cy * p.s4 + cx / 4u] >> (8u * (cx % 4u))) & 0xffu;
            old |= select(0u, byte, ok) << (8u * u32(i));
        }

        // damage_k at x0..x0+3: four bits of one mask word, spread to bytes.
        let damage = masks[p.damage_offset + y * p.s32 + wx / 8u];
        let bits = (damage >> (4u * (wx % 8u))) & gate;
        let d = (bits & 1u) | ((bits & 2u) << 7u) | ((bits & 4u) << 14u) | ((bits & 8u) << 21u);

        maps[cur * map_words + y * p.s4 + wx] = (((old << 1u) & 0xfefefefeu) | d) & keep & here;
    }
}
