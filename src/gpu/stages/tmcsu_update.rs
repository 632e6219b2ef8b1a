//! Step 6's selective background update on the device (`shaders/tmcsu_update.wgsl`,
//! mirrored by `cpu::tmcsu_update`): on update frames each plane's sample goes into its ring
//! buffer and unblocked pixels of B_c take the lower median of the samples and w_b copies of
//! the old B_c. One pass per group of planes whose rings share a buffer.
//!
//! With `[background]` on ([`crate::cpu::tmcsu_update`]), the update decides on the device
//! whether the net moved enough to sample unblocked and which planes it resets, from kept
//! counts slots; [`TmcsuState`] (the shader's `state` entry point, one invocation after the
//! foreground) keeps those slots.

use crate::gpu::plan::{Builder, FrameCtx, Pass, Step};
use crate::gpu::resources::Geometry;
use crate::gpu::shader::{no_constants, uniform, Bind, StageDef, Uniform};

pub const DEF: StageDef = StageDef {
    name: "tmcsu_update",
    wgsl: include_str!("../../../shaders/tmcsu_update.wgsl"),
    includes: &["common"],
    entry_points: &["main", "state"],
    bindings: &[
        Bind::Uniform,
        Bind::Read,
        Bind::Read,
        Bind::ReadWrite,
        Bind::ReadWrite,
        Bind::ReadWrite,
    ],
    consts: &[],
    uniforms: || vec![Params::layout(), Geometry::layout()],
    constants: no_constants,
    zero_workgroup_memory: true,
};

uniform! {
    pub struct Params {
        pub frame: Geometry,
        /// The group's first plane.
        pub plane: u32,
        /// The ring slot this frame's sample goes into.
        pub slot: u32,
        /// Samples in the ring after this frame's.
        pub len: u32,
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
        /// For the `state` pass: 1 on update frames.
        pub update: u32,
        /// The mesh pitch the threshold is measured in until one is measured, 1/16 px.
        pub fallback_pitch16: u32,
        pub pad: u32,
    }
}

impl Params {
    fn new(b: &Builder, first_plane: u32) -> Self {
        let (t, bg) = (&b.config.tmcsu, &b.config.background);
        Self {
            frame: b.res.geometry,
            plane: first_plane,
            slot: 0,
            len: 0,
            preservation: t.preservation,
            blocking_offset: b.res.arena.blocking,
            slots: t.buffer_size,
            motion_aware: bg.motion_aware as u32,
            unblock_percent: bg.unblock_motion_percent,
            reset_after: bg.reset_after,
            update: 0,
            fallback_pitch16: bg.pitch16(),
            pad: 0,
        }
    }
}

pub struct TmcsuUpdate {
    /// Per ring group.
    params: Vec<(Params, wgpu::Buffer)>,
    /// Per parity of the filtered buffers, one pass per ring group.
    passes: [Vec<Pass>; 2],
    slots: u64,
}

impl TmcsuUpdate {
    pub fn new(b: &Builder) -> Self {
        let (res, t) = (b.res, &b.config.tmcsu);
        let params: Vec<(Params, wgpu::Buffer)> = res
            .rings
            .iter()
            .map(|ring| {
                let p = Params::new(b, ring.first_plane);
                (p, b.uniform("tmcsu_update params", &p))
            })
            .collect();
        // Per plane: image, blocking, old B in; sample out; the other samples in; B out.
        let (plane, mask) = (res.geometry.plane_traffic(), res.geometry.mask_traffic());
        let per_plane = plane + mask + plane + plane + (t.buffer_size as u64 - 1) * plane + plane;
        let passes = [0, 1].map(|c| {
            res.rings
                .iter()
                .zip(&params)
                .map(|(ring, (_, p))| {
                    b.pass(
                        "tmcsu_update",
                        &DEF,
                        "main",
                        p,
                        &[
                            &res.filtered[c],
                            &res.masks,
                            &ring.buffer,
                            &res.background,
                            &res.counts,
                        ],
                        b.plane_groups(ring.planes),
                        ring.planes as u64 * per_plane,
                    )
                })
                .collect()
        });
        Self {
            params,
            passes,
            slots: t.buffer_size as u64,
        }
    }
}

impl Step for TmcsuUpdate {
    fn passes<'a>(&'a self, frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        if frame.update {
            out.extend(&self.passes[frame.cur]);
        }
    }

    fn prepare(&self, queue: &wgpu::Queue, frame: &FrameCtx) {
        if !frame.update {
            return;
        }
        for (params, buffer) in &self.params {
            let params = Params {
                slot: (frame.pushes % self.slots) as u32,
                len: (frame.pushes + 1).min(self.slots) as u32,
                ..*params
            };
            queue.write_buffer(buffer, 0, bytemuck::bytes_of(&params));
        }
    }
}

/// The end of each accepted frame with `[background]` on: the accumulated displacement and
/// each plane's dropped streak and buffered samples, in the kept counts slots.
pub struct TmcsuState {
    /// On frames that update the background, and on the others; none when it is off.
    passes: Option<[Pass; 2]>,
}

impl TmcsuState {
    pub fn new(b: &Builder) -> Self {
        let res = b.res;
        let passes = b.config.background.enabled().then(|| {
            [1, 0].map(|update| {
                let params = b.uniform(
                    "tmcsu_update state params",
                    &Params {
                        update,
                        ..Params::new(b, 0)
                    },
                );
                let ring = &res.rings[0];
                b.pass(
                    "tmcsu_update",
                    &DEF,
                    "state",
                    &params,
                    &[
                        &res.filtered[0],
                        &res.masks,
                        &ring.buffer,
                        &res.background,
                        &res.counts,
                    ],
                    [1, 1, 1],
                    0,
                )
            })
        });
        Self { passes }
    }
}

impl Step for TmcsuState {
    fn passes<'a>(&'a self, frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        if let Some([update, still]) = &self.passes {
            out.push(if frame.update { update } else { still });
        }
    }
}
