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
        // Eight plane words of each plane make the mask word's 32 pixels.
        for (var k = 0u; k < 8u; k++) {
            let pw = wx * 8u + k;
            if (pw >= p.s4) {
                break;
            }
            let idx = y * p.s4 + pw;
            var hit = 0u;
            for (var c = 0u; c < 5u; c++) {
                let a = vec4<i32>(unpack4(current[c * plane_words + idx]));
                let b = vec4<i32>(unpack4(previous[c * plane_words + idx]));
                hit |= bits4(ddt4(a - b, p.th[c].x, p.th[c].y));
            }
            word |= hit << (4u * k);
        }
        word &= valid_bits(wx, p.width);
    }
    masks[p.sd_offset + y * p.s32 + wx] = word;
    if (word != 0u) {
        atomicAdd(&counts[COUNT_SD], countOneBits(word));
    }
}
