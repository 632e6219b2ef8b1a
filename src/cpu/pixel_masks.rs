//! The per-pixel masks of a frame (mirrors `shaders/pixel_masks.wgsl`, inputs in its binding
//! order): METHOD.md steps 3 (LSPD's sharpness masks, before their median), 4 (single
//! differencing) and 6's background subtraction, made together because they read the same
//! filtered pixels I_k. The subtraction joins them only on frames without a background
//! update, whose B̃ is final before the frame arrives; update frames subtract after the
//! smoothing ([`subtract_ddt::subtract_ddt_planes`]). It runs before the duplicate test
//! (which needs SD_k), so a skipped frame pays for its other masks too; none is state.
//! With the mesh pitch's thread mask on (`pitch.thread_sign`), the V plane's high-pass S
//! also gives its two signs (S ≤ −t, S ≥ t), from which the pitch takes the threads' side
//! ([`mesh_pitch::threads`](crate::cpu::mesh_pitch::threads)).

use crate::config::{Config, Ddt};
use crate::cpu::{lspd, single_difference, subtract_ddt};
use crate::frame::{BitMask, Plane, PLANES};

/// What the pass makes.
pub struct PixelMasks {
    /// One sharpness mask per plane (LSPD before its median).
    pub sharp: Vec<BitMask>,
    /// SD_k (0 without a previous frame).
    pub single_difference: BitMask,
    /// T_c per plane, when `smoothed` was given.
    pub temporal: Option<Vec<BitMask>>,
    /// The V plane's S ≤ −t and S ≥ t (t = `pitch.thread_sign`), when the mesh pitch
    /// correlates the threads ([`PitchConfig::threads`](crate::config::PitchConfig::threads)).
    pub threads: Option<[BitMask; 2]>,
}

/// The masks of I_k (`current`) against I_{k−1} (`previous`, none for the first frame) and,
/// when given, B̃ (`smoothed`).
pub fn pixel_masks(
    current: &[Plane],
    previous: Option<&[Plane]>,
    smoothed: Option<&[Plane]>,
    config: &Config,
) -> PixelMasks {
    let (w, h) = (current[0].width, current[0].height);
    let sharp = current
        .iter()
        .zip(config.lspd.thresholds.as_array())
        .map(|(plane, t)| lspd::sharp_mask(plane, t, &config.gauss))
        .collect();
    let single_difference = previous.map_or_else(
        || BitMask::new(w, h),
        |previous| {
            single_difference::single_difference(
                current,
                previous,
                &config.single_difference.thresholds,
            )
        },
    );
    let temporal = smoothed.map(|smoothed| {
        subtract_ddt::subtract_ddt_planes(current, smoothed, &config.tmcsu.thresholds)
    });
    let threads = config.pitch.threads().then(|| {
        // The V plane's sharpness mask with one side of the DDT each.
        let (v, t) = (&current[PLANES - 1], config.pitch.thread_sign);
        [Ddt::new(t, 0), Ddt::new(0, t)].map(|side| lspd::sharp_mask(v, side, &config.gauss))
    });
    PixelMasks {
        sharp,
        single_difference,
        temporal,
        threads,
    }
}
