//! Single differencing in net coordinates on the device (`shaders/net_difference.wgsl`,
//! mirrored by [`crate::cpu::net_difference`]): after the net motion, SD'_k from I_k, I_(k−1)
//! and the motion `net_motion` left in the counts, into
//! [`MaskArena::net_difference`](crate::gpu::resources::MaskArena), which the foreground then
//! reads in place of SD_k once some plane's T_c is in use. No pass when
//! `single_difference.follow_net` is off. Which filtered half holds I_k the shader reads from
//! the frame state (`counts::STATE_CUR`).

use crate::config::PlaneThresholds;
use crate::frame::PLANES;
use crate::gpu::plan::{Builder, FrameCtx, Pass, Step};
use crate::gpu::resources::Geometry;
use crate::gpu::shader::{no_constants, uniform, Bind, StageDef, Uniform};

pub const DEF: StageDef = StageDef {
    name: "net_difference",
    wgsl: include_str!("../../../shaders/net_difference.wgsl"),
    includes: &["common"],
    entry_points: &["main"],
    bindings: &[
        Bind::Uniform,
        Bind::Read,
        Bind::Read,
        Bind::ReadWrite,
        Bind::Read,
    ],
    consts: &[],
    uniforms: || vec![Params::layout(), Geometry::layout()],
    constants: no_constants,
    zero_workgroup_memory: false,
};

uniform! {
    /// `Params` of `shaders/net_difference.wgsl`.
    pub struct Params {
        pub frame: Geometry,
        pub plane_words: u32,
        pub sd_offset: u32,
        pub out_offset: u32,
        pub motion: u32,
        /// Per plane (lower, upper, 0, 0).
        pub th: [[u32; 4]; PLANES],
    }
}

impl Params {
    pub fn new(
        frame: Geometry,
        sd_offset: u32,
        out_offset: u32,
        motion: bool,
        t: &PlaneThresholds,
    ) -> Self {
        Self {
            frame,
            plane_words: frame.plane_words(),
            sd_offset,
            out_offset,
            motion: motion as u32,
            th: t.as_array().map(|d| [d.lower, d.upper, 0, 0]),
        }
    }
}

/// The stage's pass (none when off).
pub struct NetDifference {
    pass: Option<Pass>,
}

impl NetDifference {
    pub fn new(b: &Builder) -> Self {
        let (res, cfg) = (b.res, b.config);
        if !cfg.single_difference.follow_net {
            return Self { pass: None };
        }
        let g = res.geometry;
        let params = b.uniform(
            "net_difference params",
            &Params::new(
                g,
                res.arena.sd,
                res.arena.net_difference,
                cfg.motion.enabled,
                &cfg.single_difference.thresholds,
            ),
        );
        // Both frames' five planes (the source twice where it straddles words), SD_k in
        // when the motion is lost, SD'_k out.
        let bytes = 3 * PLANES as u64 * g.plane_traffic() + 2 * g.mask_traffic();
        let bufs = [&res.filtered, &res.filtered, &res.masks, &res.counts];
        Self {
            pass: Some(b.pass(
                "net_difference",
                &DEF,
                "main",
                &params,
                &bufs,
                b.mask_groups(1),
                bytes,
            )),
        }
    }
}

impl Step for NetDifference {
    fn passes<'a>(&'a self, _frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        out.extend(&self.pass);
    }
}
