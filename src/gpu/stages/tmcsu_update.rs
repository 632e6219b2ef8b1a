//! Step 6's selective background update on the device (`shaders/tmcsu_update.wgsl`,
//! mirrored by `cpu::tmcsu_update`): on update frames each plane's sample goes into its ring
//! buffer and unblocked pixels of B_c take the lower median of the samples and w_b copies of
//! the old B_c (with `background.shortest_half`, an update unblocked by the net's motion the
//! middle of the shortest half of the samples). One pass per group of planes whose rings share
//! a buffer.
//!
//! With `[background]` on ([`crate::cpu::tmcsu_update`]), the update decides on the device
//! whether the net moved enough to sample unblocked and which planes it resets, from kept
//! counts slots (`shaders/background_state.wgsl`). Their step at the end of each accepted
//! frame is no pass of this stage: the next frame's frame_error `main` takes it, as it takes
//! the frame state's ([`super::frame_error`]; it was a one-invocation pass after the
//! foreground, one dispatch per accepted frame).

use crate::config::SHORTEST_HALF_SAMPLES;
use crate::gpu::plan::{Builder, FrameCtx, Pass, Step};
use crate::gpu::resources::Geometry;
use crate::gpu::shader::{no_constants, uniform, Bind, StageDef, Uniform};

pub const DEF: StageDef = StageDef {
    name: "tmcsu_update",
    wgsl: include_str!("../../../shaders/tmcsu_update.wgsl"),
    includes: &["common", "background_state"],
    entry_points: &["main"],
    bindings: &[
        Bind::Uniform,
        Bind::Read,
        Bind::Read,
        Bind::ReadWrite,
        Bind::ReadWrite,
        Bind::ReadWrite,
    ],
    consts: &[("SHORTEST_HALF_SAMPLES", SHORTEST_HALF_SAMPLES)],
    uniforms: || vec![Params::layout(), Geometry::layout()],
    constants: no_constants,
    zero_workgroup_memory: true,
};

uniform! {
    pub struct Params {
        pub frame: Geometry,
        /// The group's first plane.
        pub plane: u32,
        pub preservation: u32,
        pub blocking_offset: u32,
        /// n, the ring's slots per plane (tmcsu.buffer_size).
        pub slots: u32,
        /// background.motion_aware (0/1).
        pub motion_aware: u32,
        /// background.unblock_motion_percent.
        pub unblock_percent: u32,
        /// background.reset_after (0 = never).
        pub reset_after: u32,
        /// The mesh pitch the threshold is measured in until one is measured, 1/16 px.
        pub fallback_pitch16: u32,
        /// background.shortest_half (0/1).
        pub shortest_half: u32,
    }
}

impl Params {
    fn new(b: &Builder, first_plane: u32) -> Self {
        let (t, bg) = (&b.config.tmcsu, &b.config.background);
        Self {
            frame: b.res.geometry,
            plane: first_plane,
            preservation: t.preservation,
            blocking_offset: b.res.arena.blocking,
            slots: t.buffer_size,
            motion_aware: bg.motion_aware as u32,
            unblock_percent: bg.unblock_motion_percent,
            reset_after: bg.reset_after,
            fallback_pitch16: bg.pitch16(),
            shortest_half: bg.shortest_half as u32,
        }
    }
}

/// One pass per ring group; the ring slot and fill are frame state on the device.
pub struct TmcsuUpdate {
    passes: Vec<Pass>,
}

impl TmcsuUpdate {
    pub fn new(b: &Builder) -> Self {
        let (res, t) = (b.res, &b.config.tmcsu);
        let params: Vec<wgpu::Buffer> = res
            .rings
            .iter()
            .map(|ring| b.uniform("tmcsu_update params", &Params::new(b, ring.first_plane)))
            .collect();
        // Per plane: image, blocking, old B in; sample out; the other samples in; B out.
        let (plane, mask) = (res.geometry.plane_traffic(), res.geometry.mask_traffic());
        let per_plane = plane + mask + plane + plane + (t.buffer_size as u64 - 1) * plane + plane;
        let passes = res
            .rings
            .iter()
            .zip(&params)
            .map(|(ring, p)| {
                b.pass(
                    "tmcsu_update",
                    &DEF,
                    "main",
                    p,
                    &[
                        &res.filtered,
                        &res.masks,
                        &ring.buffer,
                        &res.background,
                        &res.counts,
                    ],
                    b.plane_groups(ring.planes),
                    ring.planes as u64 * per_plane,
                )
            })
            .collect();
        Self { passes }
    }
}

impl Step for TmcsuUpdate {
    fn passes<'a>(&'a self, frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        if frame.update {
            out.extend(&self.passes);
        }
    }

    fn update_only(&self, _frame: &FrameCtx) -> bool {
        true
    }
}
