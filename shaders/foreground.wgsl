// Overshoot exclusion and the foreground (METHOD.md steps 6–7; mirrors
// src/cpu/foreground.rs): T_c is dropped when count·100 > L·W·H; FG^T_k = OR of the rest,
// FG_k = LSPD_k ∪ SD_k ∪ FG^T_k. One invocation per mask word; the first also records which
// planes were dropped. With `inside` (assess.overshoot_inside) the share is of the assessable
// area, from the counts of the assessable pass (the frame's when the area is empty). With
// SD'_k (single_difference.follow_net, net_difference.wgsl, computed here and kept) FG_k
// takes it in place of SD_k once every plane's T_c is in use (the thesis's model is up).
// With min_defined (tmcsu.min_defined_percent) T_c is also dropped while B_c is defined for
// less than that % of the frame (tmcsu_update counted its zeros, COUNT_BZERO).

struct Params {
    frame: Geometry,
    pixels: u32,
    limit: u32,
    mask_words: u32,
    lspd_offset: u32,
    sd_offset: u32,
    temporal_offset: u32,
    fg_offset: u32,
    fgt_offset: u32,
    inside: u32,
    min_defined: u32,
    pad: vec2<u32>,
    // SD'_k (single_difference.follow_net), taken in place of SD_k once every plane's T_c is
    // in use; out_offset 0xffffffff: none.
    nd: NetDifference,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read_write> masks: array<u32>;
@group(0) @binding(2) var<storage, read_write> counts: array<atomic<u32>>;
// The filtered planes, both halves (net_difference.wgsl).
@group(0) @binding(3) var<storage, read> filtered: array<u32>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y = id.y;
    if (wx >= p.frame.mask_row_words || y >= p.frame.height) {
        return;
    }
    let at = y * p.frame.mask_row_words + wx;
    let assessed = atomicLoad(&counts[COUNT_ASSESSED]);
    let judged_inside = p.inside != 0u && assessed != 0u;
    let pixels = select(p.pixels, assessed, judged_inside);
    let slot = select(COUNT_TEMPORAL, COUNT_TEMPORAL_INSIDE, judged_inside);
    var fgt = 0u;
    var settled = true;
    for (var c = 0u; c < 5u; c++) {
        let defined = p.pixels - atomicLoad(&counts[COUNT_BZERO + c]);
        let dropped = atomicLoad(&counts[slot + c]) * 100u > p.limit * pixels
            || defined * 100u < p.min_defined * p.pixels;
        if (!dropped) {
            fgt |= masks[p.temporal_offset + c * p.mask_words + at];
        }
        settled = settled && !dropped;
        if (wx == 0u && y == 0u) {
            atomicStore(&counts[COUNT_DROPPED + c], select(0u, 1u, dropped));
        }
    }
    var sd = masks[p.sd_offset + at];
    if (p.nd.out_offset != 0xffffffffu) {
        let net_sd = net_difference(p.nd, wx, y, sd);
        masks[p.nd.out_offset + at] = net_sd;
        sd = select(sd, net_sd, settled);
    }
    let fg = fgt | masks[p.lspd_offset + at] | sd;
    masks[p.fgt_offset + at] = fgt;
    masks[p.fg_offset + at] = fg;
    if (fgt != 0u) {
        atomicAdd(&counts[COUNT_FGT], countOneBits(fgt));
    }
    if (fg != 0u) {
        atomicAdd(&counts[COUNT_FG], countOneBits(fg));
    }
}
