//! Step 3's last part on the device (`shaders/lspd.wgsl`, mirrored by `cpu::lspd::median_or`):
//! the binary median of each plane's sharpness mask, ORed into LSPD_k and counted. A pass of
//! its own only with the net motion off: otherwise the net motion's pool pass, which reads
//! LSPD_k right after it is made, makes it ([`super::net_motion`]; the word is
//! `shaders/lspd_word.wgsl` for both).

use crate::gpu::plan::{Builder, FrameCtx, Pass, Step};
use crate::gpu::resources::Geometry;
use crate::gpu::shader::{no_constants, uniform, Bind, StageDef, Uniform};

pub const DEF: StageDef = StageDef {
    name: "lspd",
    wgsl: include_str!("../../../shaders/lspd.wgsl"),
    includes: &["common", "mask_read", "lspd_word"],
    entry_points: &["median_or"],
    bindings: &[Bind::Uniform, Bind::ReadWrite, Bind::ReadWrite],
    consts: &[],
    uniforms: || vec![Params::layout(), Geometry::layout()],
    constants: no_constants,
    zero_workgroup_memory: true,
};

uniform! {
    pub struct Params {
        pub frame: Geometry,
        pub median_size: u32,
        pub sharp_offset: u32,
        pub lspd_offset: u32,
        pub mask_words: u32,
    }
}

pub struct Lspd {
    pass: Option<Pass>,
}

impl Lspd {
    pub fn new(b: &Builder) -> Self {
        let res = b.res;
        let params = b.uniform(
            "lspd params",
            &Params {
                frame: res.geometry,
                median_size: b.config.lspd.median_size,
                sharp_offset: res.arena.sharp,
                lspd_offset: res.arena.lspd,
                mask_words: res.geometry.mask_words(),
            },
        );
        let mask = res.geometry.mask_traffic();
        Self {
            // Five sharp masks in, LSPD out.
            pass: (!b.config.motion.enabled).then(|| {
                b.pass(
                    "lspd",
                    &DEF,
                    "median_or",
                    &params,
                    &[&res.masks, &res.counts],
                    b.mask_groups(1),
                    5 * mask + mask,
                )
            }),
        }
    }
}

impl Step for Lspd {
    fn passes<'a>(&'a self, _frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        out.extend(&self.pass);
    }
}
