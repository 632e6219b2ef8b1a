// The TMCSU selective background update (METHOD.md step 6; mirrors src/cpu/tmcsu_update.rs),
// one plane per dispatch (each plane has its own ring buffer binding). Per pixel: the sample
// X = B where blocked else I goes into ring slot `slot`; unblocked pixels take the lower
// median of the `len` buffered samples plus w_b copies of the old B, found by ranking (at
// most n + w_b values, no sort). Zero (undefined) background pixels are counted.

struct Params {
    width: u32,
    height: u32,
    s4: u32,
    s32: u32,
    plane: u32,
    slot: u32,
    len: u32,
    preservation: u32,
    blocking_offset: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> filtered: array<u32>;
@group(0) @binding(2) var<storage, read> masks: array<u32>;
@group(0) @binding(3) var<storage, read_write> ring: array<u32>;
@group(0) @binding(4) var<storage, read_write> background: array<u32>;
@group(0) @binding(5) var<storage, read_write> counts: array<atomic<u32>>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let wx = id.x;
    let y = id.y;
    if (wx >= p.s4 || y >= p.height) {
        return;
    }
    let plane_words = p.s4 * p.height;
    let idx = y * p.s4 + wx;
    let at = p.plane * plane_words + idx;
    let image = filtered[at];
    let old = background[at];
    let x0 = wx * 4u;
    let blocked = masks[p.blocking_offset + y * p.s32 + (x0 >> 5u)] >> (x0 & 31u);
    var sample = 0u;
    for (var i = 0u; i < 4u; i++) {
        let b = ((blocked >> i) & 1u) == 1u;
        sample |= select(byte_of(image, i), byte_of(old, i), b) << (8u * i);
    }
    ring[p.slot * plane_words + idx] = sample;
    let total = p.len + p.preservation;
    let wanted = (total - 1u) / 2u;
    var updated = 0u;
    var zeros = 0u;
    for (var i = 0u; i < 4u; i++) {
        let x = x0 + i;
        var value = byte_of(old, i);
        if (((blocked >> i) & 1u) == 0u && x < p.width) {
            var vals: array<u32, 64>;
            for (var j = 0u; j < p.len; j++) {
                vals[j] = byte_of(ring[j * plane_words + idx], i);
            }
            // The value whose rank range [less, less_eq) holds the wanted rank.
            let b = value;
            var found = b;
            for (var j = 0u; j <= p.len; j++) {
                let v = select(b, vals[j], j < p.len);
                var less = select(0u, p.preservation, b < v);
                var less_eq = select(0u, p.preservation, b <= v);
                for (var t = 0u; t < p.len; t++) {
                    less += select(0u, 1u, vals[t] < v);
                    less_eq += select(0u, 1u, vals[t] <= v);
                }
                if (less <= wanted && wanted < less_eq) {
                    found = v;
                    break;
                }
            }
            value = found;
        }
        updated |= value << (8u * i);
        zeros += select(0u, 1u, value == 0u && x < p.width);
    }
    background[at] = updated;
    if (zeros != 0u) {
        atomicAdd(&counts[COUNT_BZERO + p.plane], zeros);
    }
}
