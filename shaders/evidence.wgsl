// Damage evidence in net coordinates (issue 9; CPU mirror src/cpu/evidence.rs):
// E_k(x, y) = ((E_(k-1)(x - dx, y - dy) << 1) | damage_k(x, y)) & keep, a source outside the
// frame (or lost motion) giving 0, and damage_k counting only inside the gates of the stages
// that run: the assessable area, the appearance check's gate_k. The motion (dx, dy, lost) is
// the one net_motion left in the counts this frame (lost when that stage is off). One
// invocation per evidence word (four
// pixels): the source bytes come from two neighbouring words of the previous map,
// funnel-shifted, and the four damage bits from one mask word. E_k and E_(k-1) are the two
// halves of `maps`, E_k in half COUNT_STATE_CUR (the frame state, as for the filtered planes).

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
    // Bit 0: damage counts only where the assessable mask (at gate_offset) is set (issue 13);
    // bit 1: only where the appearance check's gate_k (at appearance_offset) is (issue 10).
    gate: u32,
    gate_offset: u32,
    appearance_offset: u32,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> masks: array<u32>;
@group(0) @binding(2) var<storage, read> counts: array<u32>;
@group(0) @binding(3) var<storage, read_write> maps: array<u32>;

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
    let y = id.y;
    if (wx >= p.s4 || y >= p.height) {
        return;
    }
    let x0 = i32(4u * wx);
    // Bytes of this word inside the frame.
    let here = byte_mask(select(0xfu, (1u << (p.width - 4u * wx)) - 1u, 4u * wx + 4u > p.width));

    let dx = bitcast<i32>(counts[COUNT_MOTION_DX]);
    let dy = bitcast<i32>(counts[COUNT_MOTION_DY]);
    let lost = p.motion == 0u || (counts[COUNT_MOTION_CONFIDENCE] >> 16u) != 0u;

    // Four source bytes starting at sx0 = x0 - dx in row sy.
    let sx0 = x0 - dx;
    let sy = i32(y) - dy;
    let row_ok = !lost && sy >= 0 && sy < i32(p.height);
    var ok = 0u;
    for (var i = 0; i < 4; i++) {
        let sx = sx0 + i;
        ok |= select(0u, 1u << u32(i), sx >= 0 && sx < i32(p.width));
    }
    ok = select(0u, ok, row_ok);
    let w0 = (sx0 - ((sx0 % 4) + 4) % 4) / 4;
    let shift = u32(sx0 - 4 * w0);
    let map_words = p.s4 * p.height;
    let cur = counts[COUNT_STATE_CUR];
    let base = (1u - cur) * map_words + u32(clamp(sy, 0, i32(p.height) - 1)) * p.s4;
    let last = i32(p.s4) - 1;
    let a = maps[base + u32(clamp(w0, 0, last))];
    let b = maps[base + u32(clamp(w0 + 1, 0, last))];
    let hi = select(b << (32u - 8u * shift), 0u, shift == 0u);
    let old = ((a >> (8u * shift)) | hi) & byte_mask(ok);

    // damage_k at x0..x0+3: four bits of one mask word, spread to bytes.
    let m = y * p.s32 + wx / 8u;
    var damage = masks[p.damage_offset + m];
    if ((p.gate & 1u) != 0u) {
        damage &= masks[p.gate_offset + m];
    }
    if ((p.gate & 2u) != 0u) {
        damage &= masks[p.appearance_offset + m];
    }
    let bits = (damage >> (4u * (wx % 8u))) & 0xfu;
    let d = (bits & 1u) | ((bits & 2u) << 7u) | ((bits & 4u) << 14u) | ((bits & 8u) << 21u);

    let keep = p.keep * 0x01010101u;
    maps[cur * map_words + y * p.s4 + wx] = (((old << 1u) & 0xfefefefeu) | d) & keep & here;
}
