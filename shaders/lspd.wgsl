// Step 3, LSPD (METHOD.md; mirrors src/cpu/lspd.rs). `sharp`: per plane (z) and mask word,
// S = I − G⊗I and DDT into one sharp mask per plane. `median_or`: the binary median of each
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
@group(0) @binding(1) var<storage, read> filtered: array<u32>;
@group(0) @binding(2) var<storage, read_write> masks: array<u32>;
@group(0) @binding(3) var<storage, read_write> counts: array<atomic<u32>>;

fn px(base: u32, x: i32, y: i32) -> u32 {
    let xc = u32(clamp(x, 0, i32(p.width) - 1));
    let yc = u32(clamp(y, 0, i32(p.height) - 1));
    return byte_of(filtered[base + yc * p.s4 + (xc >> 2u)], xc & 3u);
}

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
    for (var i = 0u; i < 32u; i++) {
        let x = wx * 32u + i;
        if (x >= p.width) {
            break;
        }
        let xi = i32(x);
        let corners = px(base, xi - 1, y - 1) + px(base, xi + 1, y - 1)
            + px(base, xi - 1, y + 1) + px(base, xi + 1, y + 1);
        let edges = px(base, xi, y - 1) + px(base, xi - 1, y) + px(base, xi + 1, y)
            + px(base, xi, y + 1);
        let centre = px(base, xi, y);
        let blurred = (p.corner * corners + p.edge * edges + p.centre * centre + 512u) >> 10u;
        if (ddt(i32(centre) - i32(blurred), p.th[c].x, p.th[c].y)) {
            word |= 1u << i;
        }
    }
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
