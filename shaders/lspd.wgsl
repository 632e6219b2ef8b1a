// Step 3, LSPD (METHOD.md; mirrors src/cpu/lspd.rs). `sharp`: per plane (z) and mask word,
// S = I − G⊗I (the step-2 Gaussian again) and DDT into one sharp mask per plane. `median_or`: the binary median of each
// plane's sharp mask, ORed over the planes → LSPD_k, counted.

struct Params {
    width: u32,
    height: u32,
    s4: u32,
    s32: u32,
    corner: u32,
    edge: u32,
    centre: u32,
    median_size: u32,
    sharp_offset: u32,
    lspd_offset: u32,
    mask_words: u32,
    pad: u32,
    th: array<vec4<u32>, 5>,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> planes_in: array<u32>;
@group(0) @binding(2) var<storage, read_write> masks: array<u32>;
@group(0) @binding(3) var<storage, read_write> counts: array<atomic<u32>>;

@compute @workgroup_size(8, 8)
fn sharp(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y = i32(id.y);
    if (wx >= p.s32 || id.y >= p.height) {
        return;
    }
    let c = id.z;
    let base = c * p.s4 * p.height;
    var word = 0u;
    // The mask word's 32 pixels are eight plane words.
    for (var k = 0u; k < 8u; k++) {
        let pw = wx * 8u + k;
        if (pw >= p.s4) {
            break;
        }
        let t = row3(base, p.width, p.height, p.s4, pw, y - 1);
        let m = row3(base, p.width, p.height, p.s4, pw, y);
        let b = row3(base, p.width, p.height, p.s4, pw, y + 1);
        let blurred = gauss4(t, m, b, p.corner, p.edge, p.centre);
        let f = vec4<i32>(m.c) - vec4<i32>(blurred);
        word |= bits4(ddt4(f, p.th[c].x, p.th[c].y)) << (4u * k);
    }
    word &= valid_bits(wx, p.width);
    masks[p.sharp_offset + c * p.mask_words + id.y * p.s32 + wx] = word;
}

@compute @workgroup_size(8, 8)
fn median_or(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y = id.y;
    if (wx >= p.s32 || y >= p.height) {
        return;
    }
    var word = 0u;
    for (var c = 0u; c < 5u; c++) {
        let base = p.sharp_offset + c * p.mask_words;
        word |= binary_median_word(base, p.width, p.height, p.s32, wx, y, p.median_size);
    }
    masks[p.lspd_offset + y * p.s32 + wx] = word;
    if (word != 0u) {
        atomicAdd(&counts[COUNT_LSPD], countOneBits(word));
    }
}
