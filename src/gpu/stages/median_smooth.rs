//! Step 6's background smoothing on the device (`shaders/median_smooth.wgsl`, mirrored by
//! `cpu::median_smooth`): B̃_c, the s×s median of B_c, on update frames, in a coarse and a
//! fine pass. Each invocation smooths a strip of 32 columns over a chunk of rows.

use crate::frame::PLANES;
use crate::gpu::plan::{Builder, FrameCtx, Pass, Step};
use crate::gpu::resources::{groups, Geometry};
use crate::gpu::shader::{uniform, Bind, StageDef, Uniform};

pub const DEF: StageDef = StageDef {
    name: "median_smooth",
    wgsl: include_str!("../../../shaders/median_smooth.wgsl"),
    includes: &["common"],
    entry_points: &["coarse", "fine"],
    bindings: &[Bind::Uniform, Bind::Read, Bind::ReadWrite],
    consts: &[],
    uniforms: || vec![Params::layout(), Geometry::layout()],
    // The window is a pipeline constant, so the shader's loop bounds fold away.
    constants: |config| vec![("WINDOW", config.tmcsu.smoothing_window as f64)],
    // The shader's one workgroup word is only a hint that needs no zeroing (and so no
    // barrier; see the shader).
    zero_workgroup_memory: false,
};

uniform! {
    pub struct Params {
        pub frame: Geometry,
        /// Strips of 32 columns per row.
        pub strips: u32,
        pub chunk_rows: u32,
        /// Strips × chunks: invocations per plane.
        pub lanes: u32,
        pub pad: u32,
    }
}

/// How the smoothing passes split a plane: strips of 32 columns, chunks of at most
/// [`MedianGeometry::max_chunk_rows`] rows, one invocation each.
pub struct MedianGeometry {
    pub strips: u32,
    pub chunk_rows: u32,
    pub lanes: u32,
}

impl MedianGeometry {
    /// Each chunk re-reads the 2r rows above it, so chunks are tall, but short enough that
    /// the fine pass stays within llvmpipe's loop budget (`median_loop_iterations`) and
    /// numbers its rows in a u8.
    pub fn max_chunk_rows(window: u32) -> u32 {
        if window < 128 {
            192
        } else {
            64
        }
    }

    pub fn new(width: u32, height: u32, window: u32) -> Self {
        let chunks = height.div_ceil(Self::max_chunk_rows(window)).max(1);
        // Evened out: 360 rows are two chunks of 180.
        let chunk_rows = height.div_ceil(chunks).max(1);
        let strips = width.div_ceil(32);
        Self {
            strips,
            chunk_rows,
            lanes: strips * height.div_ceil(chunk_rows),
        }
    }
}

/// The most loop iterations one invocation of the fine smoothing pass can run, for a window
/// and chunk height: every loop, including each loop's final, exiting pass. llvmpipe (and so
/// lavapipe) silently ends every loop of a shader once 65535 iterations in all have run
/// (shaders/README.md), so this must stay below that. The worst case has all 16 coarse bins
/// spanning the whole chunk.
#[cfg(test)]
fn median_loop_iterations(window: u32, chunk_rows: u32) -> u32 {
    let r2 = window - 1;
    // Windows over 32 add a loop over the rest of the mid run, 32 pixels a pass.
    let blocks = window.saturating_sub(32).div_ceil(32);
    let per_row = 1 + blocks + 1;
    let sweep = (r2 + 1) + (chunk_rows + 1) + (r2 + chunk_rows) * per_row;
    (chunk_rows + 1) + 17 + 16 * sweep
}

/// The coarse pass, then the fine pass.
pub struct MedianSmooth {
    passes: [Pass; 2],
}

impl MedianSmooth {
    pub fn new(b: &Builder) -> Self {
        let res = b.res;
        let geo = res.geometry;
        let ms = MedianGeometry::new(geo.width, geo.height, b.config.tmcsu.smoothing_window);
        let params = b.uniform(
            "median_smooth params",
            &Params {
                frame: geo,
                strips: ms.strips,
                chunk_rows: ms.chunk_rows,
                lanes: ms.lanes,
                pad: 0,
            },
        );
        let plane = geo.plane_traffic();
        // B in, coarse bins out; B in, coarse bins in (twice), medians out.
        let passes = [
            ("coarse", 5 * plane + 5 * plane),
            ("fine", 5 * plane + 10 * plane + 5 * plane),
        ];
        Self {
            passes: passes.map(|(entry, bytes)| {
                b.pass(
                    "median_smooth",
                    &DEF,
                    entry,
                    &params,
                    &[&res.background, &res.smoothed],
                    [groups(ms.lanes, 16), 1, PLANES as u32],
                    bytes,
                )
            }),
        }
    }
}

impl Step for MedianSmooth {
    fn passes<'a>(&'a self, frame: &FrameCtx, out: &mut Vec<&'a Pass>) {
        if frame.update {
            out.extend(&self.passes);
        }
    }

    fn update_only(&self, _frame: &FrameCtx) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every window fits llvmpipe's loop budget at the chunk heights used, for every frame
    /// height.
    #[test]
    fn median_smoothing_fits_the_llvmpipe_loop_budget() {
        for window in (1..=crate::config::MAX_SMOOTHING_WINDOW).step_by(2) {
            let most = MedianGeometry::max_chunk_rows(window);
            assert!(most <= 256, "rows are numbered in a u8");
            for h in [1, 2, 63, 64, 65, 127, 128, 129, 360, 720, 2160] {
                assert!(MedianGeometry::new(64, h, window).chunk_rows <= most);
            }
            let iterations = median_loop_iterations(window, most);
            assert!(
                iterations < 60_000,
                "window {window}: {iterations} loop iterations"
            );
        }
    }
}
