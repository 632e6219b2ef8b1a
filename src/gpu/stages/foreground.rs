//! Step 7 and overshoot exclusion on the device (`shaders/foreground.wgsl`, mirrored by
//! `cpu::foreground`): T_c dropped where it covers more than the limit, FG^T_k = ∪ T_c, and
//! FG_k = LSPD_k ∪ SD_k ∪ FG^T_k, counted. With `assess.overshoot_inside` the share is of the
//! assessable area, from the counts the assessable pass left (`counts::TEMPORAL_INSIDE`,
//! `counts::ASSESSED`). With `single_difference.follow_net` the pass computes SD'_k too
//! ([`super::net_difference`]) and takes it in place of SD_k once every plane's T_c is in
//! use. With `tmcsu.min_defined_percent` a plane is also dropped while its B_c is defined for
//! less than that share of the frame (`counts::BZERO`).

use super::net_difference::NetDifference;
use crate::frame::PLANES;
use crate::gpu::plan::{Builder, FrameCtx, Pass, Step};
use crate::gpu::resources::Geometry;
use crate::gpu::shader::{no_constants, uniform, Bind, StageDef, Uniform};

pub const DEF: StageDef = StageDef {
    name: "foreground",
    wgsl: include_str!("../../../shaders/foreground.wgsl"),
    includes: &["common", "net_difference"],
    entry_points: &["main"],
    bindings: &[Bind::Uniform, Bind::ReadWrite, Bind::ReadWrite, Bind::Read],
    consts: &[],
    uniforms: || {
        vec![
            Params::layout(),
            Geometry::layout(),
            NetDifference::layout(),
        ]
    },
    constants: no_constants,
    zero_workgroup_memory: true,
};

uniform! {
    pub struct Params {
        pub frame: Geometry,
        pub pixels: u32,
        /// Overshoot limit, percent of the frame.
        pub limit: u32,
        pub mask_words: u32,
        pub lspd_offset: u32,
        pub sd_offset: u32,
        pub temporal_offset: u32,
        pub fg_offset: u32,
        pub fgt_offset: u32,
        /// 1: judge the share inside the assessable area (`assess.overshoot_inside`).
        pub inside: u32,
        /// `tmcsu.min_defined_percent`: also dropped while B_c is defined for less.
        pub min_defined: u32,
        /// Up to `nd`'s 16-byte alignment.
        pub pad: [u32; 2],
        /// SD'_k, with `single_difference.follow_net`.
        pub nd: NetDifference,
    }
}

pub struct Foreground {
    pass: Pass,
}

impl Foreground {
    pub fn new(b: &Builder) -> Self {
        let (res, at) = (b.res, &b.res.arena);
        let params = b.uniform(
            "foreground params",
            &Params {
                frame: res.geometry,
                pixels: res.geometry.pixels() as u32,
                limit: b.config.tmcsu.overshoot_limit_percent,
                mask_words: res.geometry.mask_words(),
                lspd_offset: at.lspd,
                sd_offset: at.sd,
                temporal_offset: at.temporal,
                fg_offset: at.fg,
                fgt_offset: at.fgt,
                inside: b.config.assess.overshoot_inside as u32,
                min_defined: b.config.tmcsu.min_defined_percent,
                nd: NetDifference::new(
                    res.geometry,
                    at.net_difference,
                    b.config.motion.enabled,
                    &b.config.single_difference,
                ),
                pad: [0; 2],
            },
        );
        let (mask, plane) = (res.geometry.mask_traffic(), res.geometry.plane_traffic());
        // LSPD, SD and five T_c in; FG and FG^T out; with SD'_k both frames' five planes
        // (the source twice where it straddles words) in and SD'_k out.
        let net_sd = if b.config.single_difference.follow_net {
            3 * PLANES as u64 * plane + mask
        } else {
            0
        };
        Self {
            pass: b.pass(
                "foreground",
                &DEF,
                "main",
                &params,
                &[&res.masks, &res.counts, &res.filtered],
                b.mask_groups(1),
                7 * mask + 2 * mask + net_sd,
            ),
        }
    }
}

impl Step for Foreground {
    fn passes<'a>(&'a self, _frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        out.push(&self.pass);
    }
}
