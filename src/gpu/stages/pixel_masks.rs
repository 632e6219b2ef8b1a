//! Steps 3, 4 and 6's per-pixel masks on the device (`shaders/pixel_masks.wgsl`, mirrored by
//! `cpu::pixel_masks`): LSPD's sharpness masks, SD_k and, on frames without a background
//! update, T_c in one pass before the duplicate test ([`PixelMasks`]); on update frames T_c
//! after the smoothing ([`SubtractDdt`], the shader's `subtract_ddt` entry). Whether a frame
//! updates, and which filtered half holds I_k, the shader reads from the frame state
//! (`main`, before frame_error, with the last accepted frame's pending step applied). With
//! the mesh pitch's thread mask on, `main` also writes the V plane's two high-pass signs.

use crate::config::PlaneThresholds;
use crate::frame::PLANES;
use crate::gpu::plan::{Builder, FrameCtx, Pass, Step};
use crate::gpu::resources::Geometry;
use crate::gpu::shader::{no_constants, uniform, Bind, StageDef, Uniform};

pub const DEF: StageDef = StageDef {
    name: "pixel_masks",
    wgsl: include_str!("../../../shaders/pixel_masks.wgsl"),
    includes: &["common", "gauss4"],
    entry_points: &["main", "subtract_ddt"],
    bindings: &[
        Bind::Uniform,
        Bind::Read,
        Bind::Read,
        Bind::Read,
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
        pub has_previous: u32,
        /// m, tmcsu.sampling.
        pub sampling: u32,
        pub mask_words: u32,
        pub sd_offset: u32,
        pub sharp_offset: u32,
        pub temporal_offset: u32,
        /// The V plane's two signs for the mesh pitch's thread mask (`cpu::mesh_pitch::threads`).
        pub threads_offset: u32,
        /// `pitch.thread_sign` with the mesh pitch on; 0: no thread mask.
        pub thread_sign: u32,
        pub corner: u32,
        pub edge: u32,
        pub centre: u32,
        pub pad2: u32,
        /// Per plane (lower, upper, 0, 0).
        pub th_sd: [[u32; 4]; PLANES],
        pub th_lspd: [[u32; 4]; PLANES],
        pub th_temporal: [[u32; 4]; PLANES],
    }
}

/// DDT thresholds as the shader's `array<vec4<u32>, 5>`.
fn thresholds(t: &PlaneThresholds) -> [[u32; 4]; PLANES] {
    t.as_array().map(|d| [d.lower, d.upper, 0, 0])
}

impl Params {
    fn new(b: &Builder) -> Self {
        let (cfg, res) = (b.config, b.res);
        let g = &cfg.gauss;
        Self {
            frame: res.geometry,
            has_previous: 0,
            sampling: cfg.tmcsu.sampling,
            mask_words: res.geometry.mask_words(),
            sd_offset: res.arena.sd,
            sharp_offset: res.arena.sharp,
            temporal_offset: res.arena.temporal,
            threads_offset: res.arena.threads,
            thread_sign: if cfg.pitch.threads() {
                cfg.pitch.thread_sign
            } else {
                0
            },
            corner: g.corner,
            edge: g.edge,
            centre: g.centre,
            pad2: 0,
            th_sd: thresholds(&cfg.single_difference.thresholds),
            th_lspd: thresholds(&cfg.lspd.thresholds),
            th_temporal: thresholds(&cfg.tmcsu.thresholds),
        }
    }
}

/// The pixel masks before the duplicate test, with the subtraction unless the frame updates
/// the background first (the shader decides from the frame state).
pub struct PixelMasks {
    params: (Params, wgpu::Buffer),
    pass: Pass,
}

impl PixelMasks {
    pub fn new(b: &Builder) -> Self {
        let res = b.res;
        let (plane, mask) = (res.geometry.plane_traffic(), res.geometry.mask_traffic());
        let p = Params::new(b);
        let params = (p, b.uniform("pixel_masks params", &p));
        // I_k, I_{k−1} in; SD and five sharp masks out; with the subtraction (frames without
        // an update) B̃ in and five T_c out too.
        let subtraction = 5 * plane + 5 * mask;
        // The thread mask's two signs out.
        let threads = if p.thread_sign > 0 { 2 * mask } else { 0 };
        let pass = Pass {
            update_saves: subtraction,
            ..b.pass(
                "pixel_masks",
                &DEF,
                "main",
                &params.1,
                &[
                    &res.filtered,
                    &res.filtered,
                    &res.smoothed,
                    &res.masks,
                    &res.counts,
                ],
                b.mask_groups(1),
                10 * plane + 6 * mask + threads + subtraction,
            )
        };
        Self { params, pass }
    }
}

impl Step for PixelMasks {
    fn passes<'a>(&'a self, _frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        out.push(&self.pass);
    }

    fn prepare(&self, queue: &wgpu::Queue, frame: &FrameCtx) {
        let (params, buffer) = &self.params;
        let params = Params {
            has_previous: frame.has_previous as u32,
            ..*params
        };
        queue.write_buffer(buffer, 0, bytemuck::bytes_of(&params));
    }
}

/// T_c after the smoothing, on update frames.
pub struct SubtractDdt {
    pass: Pass,
}

impl SubtractDdt {
    pub fn new(b: &Builder) -> Self {
        let res = b.res;
        let (plane, mask) = (res.geometry.plane_traffic(), res.geometry.mask_traffic());
        let params = b.uniform("subtract_ddt params", &Params::new(b));
        Self {
            pass: b.pass(
                "subtract_ddt",
                &DEF,
                "subtract_ddt",
                &params,
                &[
                    &res.filtered,
                    &res.filtered,
                    &res.smoothed,
                    &res.masks,
                    &res.counts,
                ],
                b.mask_groups(PLANES as u32),
                // I_k, B̃ in; five T_c out.
                10 * plane + 5 * mask,
            ),
        }
    }
}

impl Step for SubtractDdt {
    fn passes<'a>(&'a self, frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        if frame.update {
            out.push(&self.pass);
        }
    }

    fn update_only(&self, _frame: &FrameCtx) -> bool {
        true
    }
}
