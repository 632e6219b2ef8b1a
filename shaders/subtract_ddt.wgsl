// Background subtraction + DDT (METHOD.md step 6; mirrors src/cpu/subtract_ddt.rs):
// T_c = DDT(I_k,c − B̃_c) per plane (z), one invocation per mask word, counted per plane for
// overshoot exclusion and the indicators.

struct Params {
    width: u32,
    height: u32,
    s4: u32,
    s32: u32,
    temporal_offset: u32,
    mask_words: u32,
    pad0: u32,
    pad1: u32,
    th: array<vec4<u32>, 5>,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> filtered: array<u32>;
@group(0) @binding(2) var<storage, read> smoothed: array<u32>;
@group(0) @binding(3) var<storage, read_write> masks: array<u32>;
@group(0) @binding(4) var<storage, read_write> counts: array<atomic<u32>>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y = id.y;
    if (wx >= p.s32 || y >= p.height) {
        return;
    }
    let c = id.z;
    let base = c * p.s4 * p.height;
    var word = 0u;
    for (var i = 0u; i < 32u; i += 4u) {
        let x = wx * 32u + i;
        if (x >= p.width) {
            break;
        }
        let idx = base + y * p.s4 + (x >> 2u);
        let a = filtered[idx];
        let b = smoothed[idx];
        for (var j = 0u; j < 4u && x + j < p.width; j++) {
            if (ddt(i32(byte_of(a, j)) - i32(byte_of(b, j)), p.th[c].x, p.th[c].y)) {
                word |= 1u << (i + j);
            }
        }
    }
    masks[p.temporal_offset + c * p.mask_words + y * p.s32 + wx] = word;
    if (word != 0u) {
        atomicAdd(&counts[COUNT_TEMPORAL + c], countOneBits(word));
    }
}
