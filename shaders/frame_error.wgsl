// Step 11, frame error correction (METHOD.md; mirrors src/cpu/frame_error.rs): a frame
// whose motion against the last accepted frame is below the limit (count·100 < percent·W·H)
// is skipped. One invocation decides on the device and writes the indirect dispatch
// arguments of every later pass: their normal sizes when accepted (for passes that run on
// background update frames only, when this frame updates), zero otherwise, so no state
// changes and no CPU round trip is needed. On accepted update frames it also resets the
// background's zero counts, which tmcsu_update recounts.
//
// The frame state (COUNT_STATE_*: which half holds I_k, k mod m, the rings' next slot and
// fill) lives in kept count slots, so the CPU never needs to know whether a frame was
// accepted before recording the next one. An accepted frame's step of it is left pending
// (COUNT_STATE_PENDING) and taken here, at the start of the next frame's `main`, rather than
// by a pass of its own at the end of the accepted frame: the passes after `main` read the
// state as it is; gauss and pixel_masks, which run before it, apply the pending step to
// what they read (cur ^ pending, next_phase).
//
// With [background] on, the accepted frame's step of the background's kept state
// (background_state.wgsl, tmcsu_update's) waits here too, taken before the frame state's
// (it reads that frame's k mod m). It reads that frame's net motion and dropped flags, so
// the engine does not clear those slots (COUNT_DROPPED .. COUNT_MOTION_CONFIDENCE,
// CARRIED_WORDS of them) before a frame: `main` zeroes them after the step, before any
// pass of the new frame writes them.

struct Params {
    pixels: u32,
    percent: u32,
    has_previous: u32,
    // m, tmcsu.sampling: an accepted frame updates the background when k mod m = 0.
    sampling: u32,
    n_args: u32,
    // n, tmcsu.buffer_size: the rings' slots.
    ring_slots: u32,
    // [background] on (0/1), and background.reset_after.
    background: u32,
    reset_after: u32,
    // MAX_INDIRECT comes from src/gpu/plan.rs. w = 1: the pass runs on update frames only.
    normal: array<vec4<u32>, MAX_INDIRECT>,
}

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read_write> counts: array<atomic<u32>>;
@group(0) @binding(2) var<storage, read_write> args: array<u32>;

// Whether this frame, if accepted, updates the background (k mod m = 0).
fn update_frame() -> bool {
    return atomicLoad(&counts[COUNT_STATE_PHASE]) == 0u;
}

// The step of the frame state after an accepted frame: the next one's I_k goes into the
// other half, its k mod m follows, and after an update the rings' next slot and fill move on.
fn step_state() {
    let update = update_frame();
    atomicXor(&counts[COUNT_STATE_CUR], 1u);
    let phase = atomicLoad(&counts[COUNT_STATE_PHASE]);
    atomicStore(&counts[COUNT_STATE_PHASE], next_phase(phase, p.sampling));
    if (update) {
        let slot = atomicLoad(&counts[COUNT_STATE_RING_SLOT]) + 1u;
        atomicStore(&counts[COUNT_STATE_RING_SLOT], select(slot, 0u, slot >= p.ring_slots));
        let fill = atomicLoad(&counts[COUNT_STATE_RING_FILL]);
        atomicStore(&counts[COUNT_STATE_RING_FILL], min(fill + 1u, p.ring_slots));
    }
}

@compute @workgroup_size(1)
fn main() {
    if (atomicLoad(&counts[COUNT_STATE_PENDING]) != 0u) {
        if (p.background != 0u) {
            background_step(update_frame(), p.reset_after, p.ring_slots);
        }
        step_state();
    }
    for (var i = 0u; i < CARRIED_WORDS; i++) {
        atomicStore(&counts[COUNT_DROPPED + i], 0u);
    }
    let sd = atomicLoad(&counts[COUNT_SD]);
    let accept = p.has_previous == 0u || !(sd * 100u < p.percent * p.pixels);
    let update = update_frame();
    atomicStore(&counts[COUNT_ACCEPT], select(0u, 1u, accept));
    // This frame's step waits for the next frame's `main` (its passes read the state first).
    atomicStore(&counts[COUNT_STATE_PENDING], select(0u, 1u, accept));
    if (accept && update) {
        for (var c = 0u; c < 5u; c++) {
            atomicStore(&counts[COUNT_BZERO + c], 0u);
        }
    }
    for (var i = 0u; i < p.n_args; i++) {
        let runs = accept && (p.normal[i].w == 0u || update);
        let n = select(vec3<u32>(0u), p.normal[i].xyz, runs);
        args[3u * i] = n.x;
        args[3u * i + 1u] = n.y;
        args[3u * i + 2u] = n.z;
    }
}
