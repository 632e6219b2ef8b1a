//! Step 11, the duplicate test, on the device (`shaders/frame_error.wgsl`, mirrored by
//! `cpu::frame_error`): one invocation compares SD_k's count with the limit and writes the
//! indirect dispatch sizes of every later pass, their normal sizes on an accepted frame and
//! zero on a skipped one (and on frames without a background update for the passes that run
//! on update frames only). The plan ([`crate::gpu::plan`]) gates its later steps with it.
//!
//! It also owns the frame state on the device (`counts::STATE_*`): which half of the
//! ping-pong buffers receives I_k, k mod m and the rings' slot and fill, read by the passes.
//! An accepted frame leaves its step of the state pending (`counts::STATE_PENDING`) and the
//! next frame's pass takes it before deciding, so the step costs no dispatch of its own; the
//! passes before it (gauss, pixel_masks) apply the pending step to what they read.
//!
//! With `[background]` on, it takes the accepted frame's step of the background's kept
//! state the same way (`shaders/background_state.wgsl`, tmcsu_update's: the net's
//! displacement, each plane's dropped streak and buffered samples), which had a
//! one-invocation pass of its own after the foreground: one dispatch fewer per accepted
//! frame. The step reads that frame's net motion and dropped flags, so those slots
//! ([`counts::CARRIED`]) are zeroed by this pass after it rather than by the engine's clear.

use crate::gpu::counts;
use crate::gpu::plan::{Builder, FrameCtx, Pass, MAX_INDIRECT};
use crate::gpu::shader::{no_constants, uniform, Bind, StageDef, Uniform};

pub const DEF: StageDef = StageDef {
    name: "frame_error",
    wgsl: include_str!("../../../shaders/frame_error.wgsl"),
    includes: &["common", "background_state"],
    entry_points: &["main"],
    bindings: &[Bind::Uniform, Bind::ReadWrite, Bind::ReadWrite],
    consts: &[
        ("MAX_INDIRECT", MAX_INDIRECT as u32),
        ("CARRIED_WORDS", counts::CARRIED_WORDS),
    ],
    uniforms: || vec![Params::layout()],
    constants: no_constants,
    zero_workgroup_memory: true,
};

uniform! {
    pub struct Params {
        pub pixels: u32,
        pub percent: u32,
        pub has_previous: u32,
        /// m, tmcsu.sampling.
        pub sampling: u32,
        /// Entries of `normal` in use.
        pub n_args: u32,
        /// n, tmcsu.buffer_size.
        pub ring_slots: u32,
        /// `[background]` on (0/1): the accepted frame's step of its state is taken here.
        pub background: u32,
        /// background.reset_after.
        pub reset_after: u32,
        /// The indirect passes' sizes in workgroups (x, y, z) and whether they run on
        /// background update frames only (w = 1).
        pub normal: [[u32; 4]; MAX_INDIRECT],
    }
}

pub struct FrameError {
    params: wgpu::Buffer,
    pass: Pass,
    percent: u32,
    pixels: u32,
    sampling: u32,
    ring_slots: u32,
    background: bool,
    reset_after: u32,
}

impl FrameError {
    pub fn new(b: &Builder) -> Self {
        let res = b.res;
        let params = b.uniform(
            "frame_error params",
            &<Params as bytemuck::Zeroable>::zeroed(),
        );
        Self {
            pass: b.pass(
                "frame_error",
                &DEF,
                "main",
                &params,
                &[&res.counts, &res.args],
                [1, 1, 1],
                0,
            ),
            params,
            percent: b.config.frame_error.duplicate_motion_percent,
            pixels: res.geometry.pixels() as u32,
            sampling: b.config.tmcsu.sampling,
            ring_slots: b.config.tmcsu.buffer_size,
            background: b.config.background.enabled(),
            reset_after: b.config.background.reset_after,
        }
    }

    pub fn passes<'a>(&'a self, _frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        out.push(&self.pass);
    }

    /// Writes the frame's decision inputs and the sizes of the passes it gates, every one run
    /// on every accepted frame.
    pub fn write_table(&self, queue: &wgpu::Queue, frame: &FrameCtx, gated: &[&Pass]) {
        let all: Vec<(&Pass, bool)> = gated.iter().map(|&p| (p, false)).collect();
        self.write_gated(queue, frame, &all);
    }

    /// As [`FrameError::write_table`], each pass with whether it runs on background update
    /// frames only.
    pub fn write_gated(&self, queue: &wgpu::Queue, frame: &FrameCtx, gated: &[(&Pass, bool)]) {
        assert!(
            gated.len() <= MAX_INDIRECT,
            "{} indirect passes",
            gated.len()
        );
        let mut params = Params {
            pixels: self.pixels,
            percent: self.percent,
            has_previous: frame.has_previous as u32,
            sampling: self.sampling,
            n_args: gated.len() as u32,
            ring_slots: self.ring_slots,
            background: self.background as u32,
            reset_after: self.reset_after,
            ..bytemuck::Zeroable::zeroed()
        };
        for (slot, (p, update_only)) in params.normal.iter_mut().zip(gated) {
            *slot = [p.groups[0], p.groups[1], p.groups[2], *update_only as u32];
        }
        queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
    }
}
