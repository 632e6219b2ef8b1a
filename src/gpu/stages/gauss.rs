//! Steps 1–2 on the device (`shaders/gauss.wgsl`, mirrored by `cpu::colour` then
//! `cpu::gauss`): the RGB frame converted to five planes as it is read, then the pinned 3×3
//! integer Gaussian, into the filtered half that receives I_k (`counts::STATE_CUR`).

use crate::gpu::plan::{Builder, FrameCtx, Pass, Step};
use crate::gpu::resources::{groups, Geometry};
use crate::gpu::shader::{uniform, Bind, StageDef, Uniform};

/// Rows per invocation (the shader's `ROWS`): longer slides re-read fewer halo rows.
pub const ROWS: u32 = 8;

pub const DEF: StageDef = StageDef {
    name: "gauss",
    wgsl: include_str!("../../../shaders/gauss.wgsl"),
    includes: &["common", "gauss4", "colour"],
    entry_points: &["main"],
    bindings: &[Bind::Uniform, Bind::Read, Bind::ReadWrite, Bind::Read],
    consts: &[],
    uniforms: || vec![Params::layout(), Geometry::layout()],
    constants: |_| vec![("ROWS", ROWS as f64)],
    zero_workgroup_memory: true,
};

uniform! {
    pub struct Params {
        pub frame: Geometry,
        pub corner: u32,
        pub edge: u32,
        pub centre: u32,
        pub pad: u32,
    }
}

/// One pass, into the half the frame state names.
pub struct Gauss {
    pass: Pass,
}

impl Gauss {
    pub fn new(b: &Builder) -> Self {
        let (res, g) = (b.res, &b.config.gauss);
        let geo = res.geometry;
        let params = b.uniform(
            "gauss params",
            &Params {
                frame: geo,
                corner: g.corner,
                edge: g.edge,
                centre: g.centre,
                pad: 0,
            },
        );
        // Reads the RGB frame (3 bytes a pixel), writes five planes.
        let bytes = 3 * geo.plane_traffic() + 5 * geo.plane_traffic();
        let size = [
            groups(geo.plane_row_words, 8),
            groups(geo.height.div_ceil(ROWS), 8),
            1,
        ];
        Self {
            pass: b.pass(
                "gauss",
                &DEF,
                "main",
                &params,
                &[&res.rgb, &res.filtered, &res.counts],
                size,
                bytes,
            ),
        }
    }
}

impl Step for Gauss {
    fn passes<'a>(&'a self, _frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        out.push(&self.pass);
    }
}
