//! Steps 3, 4 and 6's per-pixel masks on the device (`shaders/pixel_masks.wgsl`, mirrored by
//! `cpu::pixel_masks`): LSPD's sharpness masks, SD_k and, on frames without a background
//! update, T_c in one pass before the duplicate test ([`PixelMasks`]); on update frames T_c
//! after the smoothing ([`SubtractDdt`], the shader's `subtract_ddt` entry).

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
        /// Whether `main` also computes T_c.
        pub subtract: u32,
        pub mask_words: u32,
        pub sd_offset: u32,
        pub sharp_offset: u32,
        pub temporal_offset: u32,
        pub pad0: u32,
        pub pad1: u32,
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
    fn new(b: &Builder, subtract: bool) -> Self {
        let (cfg, res) = (b.config, b.res);
        let g = &cfg.gauss;
        Self {
            frame: res.geometry,
            has_previous: 0,
            subtract: subtract as u32,
            mask_words: res.geometry.mask_words(),
            sd_offset: res.arena.sd,
            sharp_offset: res.arena.sharp,
            temporal_offset: res.arena.temporal,
            pad0: 0,
            pad1: 0,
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

/// The pixel masks before the duplicate test: passes per [with the subtraction][parity].
pub struct PixelMasks {
    params: [(Params, wgpu::Buffer); 2],
    passes: [[Pass; 2]; 2],
}

impl PixelMasks {
    pub fn new(b: &Builder) -> Self {
        let res = b.res;
        let (plane, mask) = (res.geometry.plane_traffic(), res.geometry.mask_traffic());
        let params = [false, true].map(|subtract| {
            let p = Params::new(b, subtract);
            (p, b.uniform("pixel_masks params", &p))
        });
        // I_k, I_{k−1} in; SD and five sharp masks out; with the subtraction B̃ in and five
        // T_c out too.
        let passes = [0, 1].map(|subtract| {
            [0, 1].map(|c| {
                b.pass(
                    "pixel_masks",
                    &DEF,
                    "main",
                    &params[subtract].1,
                    &[
                        &res.filtered[c],
                        &res.filtered[1 - c],
                        &res.smoothed,
                        &res.masks,
                        &res.counts,
                    ],
                    b.mask_groups(1),
                    10 * plane + 6 * mask + subtract as u64 * (5 * plane + 5 * mask),
                )
            })
        });
        Self { params, passes }
    }

    /// The subtraction joins this pass unless the frame updates the background first.
    fn subtract_early(frame: &FrameCtx) -> usize {
        !frame.update as usize
    }
}

impl Step for PixelMasks {
    fn passes<'a>(&'a self, frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        out.push(&self.passes[Self::subtract_early(frame)][frame.cur]);
    }

    fn prepare(&self, queue: &wgpu::Queue, frame: &FrameCtx) {
        let (params, buffer) = &self.params[Self::subtract_early(frame)];
        let params = Params {
            has_previous: frame.has_previous as u32,
            ..*params
        };
        queue.write_buffer(buffer, 0, bytemuck::bytes_of(&params));
    }
}

/// T_c after the smoothing, on update frames: one pass per parity.
pub struct SubtractDdt {
    passes: [Pass; 2],
}

impl SubtractDdt {
    pub fn new(b: &Builder) -> Self {
        let res = b.res;
        let (plane, mask) = (res.geometry.plane_traffic(), res.geometry.mask_traffic());
        let params = b.uniform("subtract_ddt params", &Params::new(b, false));
        Self {
            passes: [0, 1].map(|c| {
                b.pass(
                    "subtract_ddt",
                    &DEF,
                    "subtract_ddt",
                    &params,
                    &[
                        &res.filtered[c],
                        &res.filtered[1 - c],
                        &res.smoothed,
                        &res.masks,
                        &res.counts,
                    ],
                    b.mask_groups(PLANES as u32),
                    // I_k, B̃ in; five T_c out.
                    10 * plane + 5 * mask,
                )
            }),
        }
    }
}

impl Step for SubtractDdt {
    fn passes<'a>(&'a self, frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        if frame.update {
            out.push(&self.passes[frame.cur]);
        }
    }
}
