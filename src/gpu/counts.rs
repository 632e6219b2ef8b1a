//! The counts buffer: one u32 slot per integer result a frame produces on the device (set
//! pixels, the accept flag, overshoot drops). Slots are named here once; every shader gets
//! them as `COUNT_<NAME>` constants ([`super::shader::generated_wgsl`]).

use crate::contract::Counts;

pub const SD: u32 = 0;
pub const LSPD: u32 = 1;
pub const FG: u32 = 2;
pub const DAMAGE: u32 = 3;
pub const FGT: u32 = 4;
/// 1 when frame_error accepted the frame.
pub const ACCEPT: u32 = 5;
/// T_c per plane (five slots).
pub const TEMPORAL: u32 = 8;
/// Overshoot exclusion per plane (five slots).
pub const DROPPED: u32 = 13;
/// The net motion's result: dx, dy (i32 bits), confidence | lost << 16.
pub const MOTION_DX: u32 = 18;
pub const MOTION_DY: u32 = 19;
pub const MOTION_CONFIDENCE: u32 = 20;
/// The net motion's scale change and rotation (i32 bits, 1/65536 a frame; 0 without
/// `motion.similarity`), per frame: only the evidence pass of the same frame reads them.
pub const MOTION_SCALE: u32 = 30;
pub const MOTION_ROTATION: u32 = 31;
/// The mesh pitch of this frame's own measurement: pitch in 1/16 px, confidence (permille).
pub const PITCH_FRAME: u32 = 21;
pub const PITCH_FRAME_CONFIDENCE: u32 = 22;
/// The V plane's S ≤ −t and S ≥ t pixels (`pitch.thread_sign` = t; `shaders/pixel_masks.wgsl`
/// counts them, the mesh pitch's copy takes the side with fewer: the threads).
pub const THREADS_DARK: u32 = 32;
pub const THREADS_BRIGHT: u32 = 33;
/// R of the damage disc on this frame, and 1 when it came from the mesh pitch
/// (`damage.radius = "auto"`; `shaders/morphology.wgsl` writes both).
pub const DAMAGE_RADIUS: u32 = 36;
pub const DAMAGE_RADIUS_AUTO: u32 = 37;
/// The frame state, kept between frames on the device (so that several frames can be in
/// flight without the CPU knowing which were accepted). An accepted frame leaves its step
/// pending ([`STATE_PENDING`]); the next frame's frame_error `main` applies it, so the passes
/// after it read the slots as they are and the passes before it (gauss, pixel_masks) apply
/// the pending step to what they read.
/// Which half of the filtered planes, the evidence maps and the motion history receives the
/// next accepted frame's (0/1; the other half holds the last accepted frame's).
pub const STATE_CUR: u32 = 23;
/// k mod m of the next accepted frame (0: it updates the background).
pub const STATE_PHASE: u32 = 24;
/// The ring slot the next update's sample goes into (samples pushed mod n).
pub const STATE_RING_SLOT: u32 = 25;
/// Samples in the rings, at most n (tmcsu.buffer_size).
pub const STATE_RING_FILL: u32 = 26;
/// 1 when the last frame was accepted and the step of the four slots above has not been
/// taken yet (frame_error's `main` takes it at the start of the next frame).
pub const STATE_PENDING: u32 = 27;
/// Slots of the frame state, from [`STATE_CUR`] on.
pub const STATE_WORDS: u32 = 5;
/// Per plane, pixels with B_c = 0 (five slots). Kept between frames: B changes only on
/// update frames, where frame_error resets them and tmcsu_update recounts.
pub const BZERO: u32 = 48;
/// The smoothed mesh pitch (1/16 px, 0 = none yet) and its confidence (permille), kept
/// between frames: what later stages read (`shaders/mesh_pitch.wgsl` writes them on every
/// accepted frame when `pitch.enabled`; 0 otherwise).
pub const PITCH: u32 = 53;
pub const PITCH_CONFIDENCE: u32 = 54;
/// 1 when this frame's background update sampled without the blocking filter (the net moved).
pub const BG_UNBLOCKED: u32 = 28;
/// Bit c set when this frame's update reset plane c's background model.
pub const BG_RESET: u32 = 29;
/// The net's displacement since the last update frame (kept): dx, dy as i16 halves.
pub const BG_MOTION: u32 = 56;
/// Per plane (five slots, kept): consecutive accepted frames T_c was dropped (low 16 bits)
/// and the samples buffered since the last reset (high 16 bits).
pub const BG_PLANE: u32 = 57;
/// With `assess.overshoot_inside`: per plane, T_c's pixels in the assessable area (five
/// slots), and the area's pixels (`shaders/assessable.wgsl` counts them for the foreground's
/// overshoot exclusion).
pub const TEMPORAL_INSIDE: u32 = 38;
pub const ASSESSED: u32 = 43;
/// Size of the buffer.
pub const WORDS: u32 = 64;
/// The per-frame slots the background's end-of-frame step reads ([`DROPPED`] to
/// [`MOTION_CONFIDENCE`]): that step of an accepted frame is taken by the next frame's
/// frame_error `main` (`shaders/background_state.wgsl`), which zeroes them after it, so the
/// engine's clear before a frame leaves them.
pub const CARRIED: u32 = DROPPED;
pub const CARRIED_WORDS: u32 = MOTION_CONFIDENCE + 1 - DROPPED;
/// The per-frame part the engine clears before each frame, as byte ranges: every slot below
/// [`BZERO`] but the frame state and the [`CARRIED`] ones; the slots from [`BZERO`] on are
/// state kept between frames.
pub const CLEARED: [(u64, u64); 3] = [
    (0, CARRIED as u64 * 4),
    (
        (CARRIED + CARRIED_WORDS) as u64 * 4,
        (STATE_CUR - CARRIED - CARRIED_WORDS) as u64 * 4,
    ),
    (
        (STATE_CUR + STATE_WORDS) as u64 * 4,
        (BZERO - STATE_CUR - STATE_WORDS) as u64 * 4,
    ),
];
/// A dilation that counts nothing.
pub const NONE: u32 = u32::MAX;

/// The slots as the shaders name them.
pub const SLOTS: &[(&str, u32)] = &[
    ("SD", SD),
    ("LSPD", LSPD),
    ("FG", FG),
    ("DAMAGE", DAMAGE),
    ("FGT", FGT),
    ("ACCEPT", ACCEPT),
    ("TEMPORAL", TEMPORAL),
    ("DROPPED", DROPPED),
    ("MOTION_DX", MOTION_DX),
    ("MOTION_DY", MOTION_DY),
    ("MOTION_CONFIDENCE", MOTION_CONFIDENCE),
    ("MOTION_SCALE", MOTION_SCALE),
    ("MOTION_ROTATION", MOTION_ROTATION),
    ("PITCH_FRAME", PITCH_FRAME),
    ("PITCH_FRAME_CONFIDENCE", PITCH_FRAME_CONFIDENCE),
    ("THREADS_DARK", THREADS_DARK),
    ("THREADS_BRIGHT", THREADS_BRIGHT),
    ("BZERO", BZERO),
    ("PITCH", PITCH),
    ("PITCH_CONFIDENCE", PITCH_CONFIDENCE),
    ("BG_UNBLOCKED", BG_UNBLOCKED),
    ("BG_RESET", BG_RESET),
    ("BG_MOTION", BG_MOTION),
    ("BG_PLANE", BG_PLANE),
    ("TEMPORAL_INSIDE", TEMPORAL_INSIDE),
    ("ASSESSED", ASSESSED),
    ("DAMAGE_RADIUS", DAMAGE_RADIUS),
    ("DAMAGE_RADIUS_AUTO", DAMAGE_RADIUS_AUTO),
    ("STATE_CUR", STATE_CUR),
    ("STATE_PHASE", STATE_PHASE),
    ("STATE_RING_SLOT", STATE_RING_SLOT),
    ("STATE_RING_FILL", STATE_RING_FILL),
    ("STATE_PENDING", STATE_PENDING),
];

/// The contract's counts from the buffer's words.
pub fn decode(words: &[u32]) -> Counts {
    let at = |slot: u32| words[slot as usize] as u64;
    Counts {
        lspd: at(LSPD),
        single_difference: at(SD),
        foreground: at(FG),
        damage: at(DAMAGE),
        background_zero: std::array::from_fn(|c| at(BZERO + c as u32)),
        temporal: std::array::from_fn(|c| at(TEMPORAL + c as u32)),
        dropped: std::array::from_fn(|c| at(DROPPED + c as u32) == 1),
        temporal_foreground: at(FGT),
        background_unblocked: at(BG_UNBLOCKED) == 1,
        background_reset: std::array::from_fn(|c| at(BG_RESET) >> c & 1 == 1),
        radius: at(DAMAGE_RADIUS),
        radius_auto: at(DAMAGE_RADIUS_AUTO) == 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::PLANES;

    /// Slot ranges do not overlap, and the kept ones lie past the cleared part.
    #[test]
    fn slots_are_disjoint_and_fit() {
        let wide = [TEMPORAL, DROPPED, TEMPORAL_INSIDE, BZERO, BG_PLANE];
        let mut used = vec![false; WORDS as usize];
        for &(name, slot) in SLOTS {
            let len = if wide.contains(&slot) { PLANES } else { 1 };
            for (s, taken) in used.iter_mut().enumerate().skip(slot as usize).take(len) {
                assert!(!*taken, "{name} overlaps at {s}");
                *taken = true;
            }
        }
        assert!(BZERO as usize + PLANES <= WORDS as usize);
        assert!(DROPPED as usize + PLANES <= BZERO as usize);
        assert!(BG_PLANE as usize + PLANES <= WORDS as usize);
        // The frame state is all its slots and none is cleared per frame.
        let state = STATE_CUR..STATE_CUR + STATE_WORDS;
        assert_eq!(STATE_PENDING + 1, state.end);
        for (at, bytes) in CLEARED {
            let (from, to) = (at as u32 / 4, (at + bytes) as u32 / 4);
            assert!(to <= BZERO && (to <= state.start || from >= state.end));
        }
        // Nor are the carried ones, which frame_error zeroes.
        let carried = CARRIED..CARRIED + CARRIED_WORDS;
        assert_eq!(carried, DROPPED..MOTION_CONFIDENCE + 1);
        assert_eq!((MOTION_DX, MOTION_DY), (DROPPED + 5, DROPPED + 6));
        for (at, bytes) in CLEARED {
            let (from, to) = (at as u32 / 4, (at + bytes) as u32 / 4);
            assert!(to <= carried.start || from >= carried.end);
        }
        let cleared: u64 = CLEARED.iter().map(|(_, bytes)| bytes).sum();
        assert_eq!(cleared, (BZERO - STATE_WORDS - CARRIED_WORDS) as u64 * 4);
    }
}
