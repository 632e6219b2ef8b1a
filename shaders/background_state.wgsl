// The background's kept state (beyond the thesis, [background]; mirrors
// cpu::tmcsu_update::BackgroundState), shared by the two passes that touch it: tmcsu_update's
// `main` reads it on update frames (whether the net moved enough to sample unblocked, which
// planes it resets), and frame_error's `main` steps it at the start of the frame after each
// accepted one (`background_step`), as it steps the frame state: a pending step of the
// accepted frame, taken before anything of the new frame reads it, so the step costs no
// dispatch of its own. Prepended to stages that declare `counts` (atomic).
//
// Kept slots: COUNT_BG_MOTION, the net's displacement since the last update frame (dx, dy as
// i16 halves); COUNT_BG_PLANE + c, the consecutive accepted frames T_c was dropped (low 16
// bits) and the samples buffered since the last reset (high 16 bits).

// Largest accumulated displacement kept, pixels each way (cpu::tmcsu_update::MAX_ACCUMULATED).
const MAX_ACCUMULATED: i32 = 400;
const MAX_STREAK: u32 = 0xffffu;

// The frame's net motion as the accumulation counts it (lost = none).
fn frame_motion() -> vec2<i32> {
    let lost = (atomicLoad(&counts[COUNT_MOTION_CONFIDENCE]) >> 16u) != 0u;
    let m = vec2<i32>(
        bitcast<i32>(atomicLoad(&counts[COUNT_MOTION_DX])),
        bitcast<i32>(atomicLoad(&counts[COUNT_MOTION_DY])),
    );
    return select(m, vec2<i32>(0), lost);
}

// The displacement since the last update frame, from its two i16 halves.
fn accumulated() -> vec2<i32> {
    let w = atomicLoad(&counts[COUNT_BG_MOTION]);
    return vec2<i32>(bitcast<i32>(w << 16u) >> 16u, bitcast<i32>(w) >> 16u);
}

fn accumulate(a: vec2<i32>, m: vec2<i32>) -> vec2<i32> {
    return clamp(a + m, vec2<i32>(-MAX_ACCUMULATED), vec2<i32>(MAX_ACCUMULATED));
}

// Dropped reset_after (0 = never) frames in a row with a full buffer of `slots` (a model
// still coming up is kept).
fn resets(plane: u32, reset_after: u32, slots: u32) -> bool {
    let kept = atomicLoad(&counts[COUNT_BG_PLANE + plane]);
    return reset_after != 0u && (kept & 0xffffu) >= reset_after && (kept >> 16u) >= slots;
}

// The end of an accepted frame (`update`: it updated the background), from its net motion
// and dropped flags (COUNT_MOTION_*, COUNT_DROPPED, still that frame's): the displacement
// restarts after an update frame, else adds this frame's; per plane the dropped streak counts
// this frame (from 0 after a reset) and the buffered samples since the last reset grow by
// this update's (1 after a reset).
fn background_step(update: bool, reset_after: u32, slots: u32) {
    var a = vec2<i32>(0);
    if (!update) {
        a = accumulate(accumulated(), frame_motion());
    }
    atomicStore(&counts[COUNT_BG_MOTION], (bitcast<u32>(a.x) & 0xffffu) | (bitcast<u32>(a.y) << 16u));
    for (var c = 0u; c < 5u; c++) {
        let reset = update && resets(c, reset_after, slots);
        let kept = atomicLoad(&counts[COUNT_BG_PLANE + c]);
        let streak = select(kept & 0xffffu, 0u, reset);
        var fill = kept >> 16u;
        if (update) {
            fill = select(min(fill + 1u, slots), 1u, reset);
        }
        let dropped = atomicLoad(&counts[COUNT_DROPPED + c]) != 0u;
        let s = select(0u, min(streak + 1u, MAX_STREAK), dropped);
        atomicStore(&counts[COUNT_BG_PLANE + c], s | (fill << 16u));
    }
}
