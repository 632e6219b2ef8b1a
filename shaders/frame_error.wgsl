// Step 11, frame error correction (METHOD.md; mirrors src/cpu/frame_error.rs): a frame
// whose motion against the last accepted frame is below the limit (count·100 < percent·W·H)
// is skipped. One invocation decides on the device and writes the indirect dispatch
// arguments of every later pass: their normal sizes when accepted, zero when skipped, so no
// state changes and no CPU round trip is needed. On accepted update frames it also resets
// the background's zero counts, which tmcsu_update recounts.

struct Params {
    pixels: u32,
    percent: u32,
    has_previous: u32,
    update: u32,
    n_args: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
    // MAX_INDIRECT comes from src/gpu/plan.rs.
    normal: array<vec4<u32>, MAX_INDIRECT>,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read_write> counts: array<atomic<u32>>;
@group(0) @binding(2) var<storage, read_write> args: array<u32>;

@compute @workgroup_size(1)
fn main() {
    let sd = atomicLoad(&counts[COUNT_SD]);
    let accept = p.has_previous == 0u || !(sd * 100u < p.percent * p.pixels);
    atomicStore(&counts[COUNT_ACCEPT], select(0u, 1u, accept));
    if (accept && p.update != 0u) {
        for (var c = 0u; c < 5u; c++) {
            atomicStore(&counts[COUNT_BZERO + c], 0u);
        }
    }
    for (var i = 0u; i < p.n_args; i++) {
        let n = select(vec3<u32>(0u), p.normal[i].xyz, accept);
        args[3u * i] = n.x;
        args[3u * i + 1u] = n.y;
        args[3u * i + 2u] = n.z;
    }
}
