// Step 4, single differencing (METHOD.md; mirrors src/cpu/single_difference.rs):
// D = I_k − I_{k−1} per filtered plane, DDT, OR → SD_k, counted for the motion indicator
// and the duplicate test. SD_0 = 0 (has_previous = 0). One invocation per mask word.

struct Params {
    width: u32,
    height: u32,
    s4: u32,
    s32: u32,
    has_previous: u32,
    sd_offset: u32,
    pad0: u32,
    pad1: u32,
    th: array<vec4<u32>, 5>,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> current: array<u32>;
@group(0) @binding(2) var<storage, read> previous: array<u32>;
@group(0) @binding(3) var<storage, read_write> masks: array<u32>;
@group(0) @binding(4) var<storage, read_write> counts: array<atomic<u32>>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y = id.y;
    if (wx >= p.s32 || y >= p.height) {
        return;
    }
    var word = 0u;
    if (p.has_previous != 0u) {
        let plane_words = p.s4 * p.height;
        for (var i = 0u; i < 32u; i++) {
            let x = wx * 32u + i;
            if (x >= p.width) {
                break;
            }
            let idx = y * p.s4 + (x >> 2u);
            var hit = false;
            for (var c = 0u; c < 5u; c++) {
                let a = byte_of(current[c * plane_words + idx], x & 3u);
                let b = byte_of(previous[c * plane_words + idx], x & 3u);
                hit = hit || ddt(i32(a) - i32(b), p.th[c].x, p.th[c].y);
            }
            word |= select(0u, 1u << i, hit);
        }
    }
    masks[p.sd_offset + y * p.s32 + wx] = word;
    if (word != 0u) {
        atomicAdd(&counts[COUNT_SD], countOneBits(word));
    }
}
