//! Single differencing in net coordinates on the device (`shaders/net_difference.wgsl`,
//! mirrored by [`crate::cpu::net_difference`]): after the net motion, SD'_k from I_k, I_(k−1)
//! and the motion `net_motion` left in the counts. No pass of its own: the foreground pass
//! computes it where it takes it ([`super::foreground`], which includes the shader), keeps it
//! in [`MaskArena::net_difference`](crate::gpu::resources::MaskArena) (the stage image, the
//! parity tests) and reads it in place of SD_k once every plane's T_c is in use; it was a pass
//! before the foreground, one dispatch a frame with `single_difference.follow_net` on. Which
//! filtered half holds I_k the shader reads from the frame state (`counts::STATE_CUR`).

use crate::config::SingleDifferenceConfig;
use crate::frame::PLANES;
use crate::gpu::resources::Geometry;
use crate::gpu::shader::uniform;

uniform! {
    /// `NetDifference` of `shaders/net_difference.wgsl`, nested in the foreground's `Params`.
    pub struct NetDifference {
        pub plane_words: u32,
        /// Where SD'_k is kept; [`crate::gpu::counts::NONE`] with `follow_net` off.
        pub out_offset: u32,
        pub motion: u32,
        pub pad: u32,
        /// Per plane (lower, upper, 0, 0).
        pub th: [[u32; 4]; PLANES],
    }
}

impl NetDifference {
    /// With `follow_net` off, out_offset NONE: the foreground takes SD_k.
    pub fn new(
        frame: Geometry,
        out_offset: u32,
        motion: bool,
        sd: &SingleDifferenceConfig,
    ) -> Self {
        Self {
            plane_words: frame.plane_words(),
            out_offset: if sd.follow_net {
                out_offset
            } else {
                crate::gpu::counts::NONE
            },
            motion: motion as u32,
            pad: 0,
            th: sd.thresholds.as_array().map(|d| [d.lower, d.upper, 0, 0]),
        }
    }
}
