//! The CPU reference implementation: one module per METHOD.md step, integer-only, as plain as
//! the definitions. Each module has the same stem as its shader in `shaders/` and takes its
//! inputs in the shader's binding order. [`CpuBackend`] runs them in METHOD.md's order and
//! keeps the state between frames; it is the oracle the GPU engine is checked against.

pub mod blocking_filter;
pub mod colour;
pub mod damage;
pub mod ddt;
pub mod foreground;
pub mod gauss;
pub mod lspd;
pub mod median_smooth;
pub mod morphology;
pub mod single_difference;
pub mod subtract_ddt;
pub mod tmcsu_update;

use crate::config::Config;
use crate::error::Result;
use crate::frame::{BitMask, Plane, RgbFrame, PLANES};
use crate::pipeline::{Accepted, Backend, BackendFrame, BackendInfo, Counts, StageImages, Want};
use tmcsu_update::SampleBuffer;

/// Model state carried between accepted frames.
struct State {
    /// k of the next accepted frame.
    k: u64,
    /// I_{k−1}: the last accepted frame's filtered planes.
    previous: Vec<Plane>,
    /// B_c per plane (0 = undefined).
    background: Vec<Plane>,
    /// B̃_c per plane.
    smoothed: Vec<Plane>,
    buffers: Vec<SampleBuffer>,
    /// FG^T_{k−1}.
    temporal_fg: BitMask,
}

/// The CPU reference engine.
pub struct CpuBackend {
    config: Config,
    state: Option<State>,
}

impl CpuBackend {
    pub fn new(config: &Config) -> Self {
        Self {
            config: *config,
            state: None,
        }
    }
}

/// Steps 1–2: the five filtered planes I_k of a frame.
pub fn filtered_planes(frame: &RgbFrame, config: &Config) -> Vec<Plane> {
    colour::colour(frame)
        .iter()
        .map(|p| gauss::gauss(p, &config.gauss))
        .collect()
}

/// Step 11: whether a frame with `motion` set SD pixels is a duplicate of the last accepted one.
pub fn is_duplicate(motion: u64, width: usize, height: usize, percent: u32) -> bool {
    motion * 100 < percent as u64 * (width * height) as u64
}

impl Backend for CpuBackend {
    fn info(&self) -> BackendInfo {
        BackendInfo {
            backend: "cpu".into(),
            adapter: None,
        }
    }

    fn process(&mut self, frame: &RgbFrame, want: Want) -> Result<BackendFrame> {
        let cfg = &self.config;
        let (w, h) = (frame.width, frame.height);
        let filtered = filtered_planes(frame, cfg);
        let sd = match &self.state {
            None => BitMask::new(w, h), // SD_0 = 0; the first frame is always accepted.
            Some(s) => {
                let sd = single_difference::single_difference(
                    &filtered,
                    &s.previous,
                    &cfg.single_difference.thresholds,
                );
                let motion = sd.count();
                if is_duplicate(motion, w, h, cfg.frame_error.duplicate_motion_percent) {
                    return Ok(BackendFrame::Skipped { motion });
                }
                sd
            }
        };
        let t = &cfg.tmcsu;
        let s = self.state.get_or_insert_with(|| State {
            k: 0,
            previous: Vec::new(),
            background: vec![Plane::new(w, h); PLANES],
            smoothed: vec![Plane::new(w, h); PLANES],
            buffers: vec![SampleBuffer::new(t.buffer_size as usize); PLANES],
            temporal_fg: BitMask::new(w, h),
        });
        let k = s.k;
        let lspd = lspd::lspd(&filtered, &cfg.lspd, &cfg.gauss);
        let update = k % t.sampling as u64 == 0;
        let blocking = (update || want.stages)
            .then(|| blocking_filter::blocking_filter(&s.temporal_fg, &sd, &lspd, t));
        if update {
            let blocking = blocking.as_ref().expect("computed on update frames");
            for c in 0..PLANES {
                let before = s.background[c].clone();
                tmcsu_update::tmcsu_update(
                    &filtered[c],
                    blocking,
                    &mut s.buffers[c],
                    &mut s.background[c],
                    t.preservation,
                );
                // B̃ is recomputed only when B changed.
                if s.background[c] != before {
                    s.smoothed[c] =
                        median_smooth::median_smooth(&s.background[c], t.smoothing_window);
                }
            }
        }
        let thresholds = t.thresholds.as_array();
        let temporal: Vec<BitMask> = (0..PLANES)
            .map(|c| subtract_ddt::subtract_ddt(&filtered[c], &s.smoothed[c], thresholds[c]))
            .collect();
        let (fg, temporal_fg, dropped) =
            foreground::foreground(&lspd, &sd, &temporal, t.overshoot_limit_percent);
        let damage = damage::damage(&fg, &cfg.damage);
        let counts = Counts {
            lspd: lspd.count(),
            single_difference: sd.count(),
            foreground: fg.count(),
            damage: damage.count(),
            background_zero: std::array::from_fn(|c| s.background[c].count_eq(0)),
            temporal: std::array::from_fn(|c| temporal[c].count()),
            dropped,
            temporal_foreground: temporal_fg.count(),
        };
        let stages = want.stages.then(|| StageImages {
            filtered: filtered.clone(),
            lspd,
            single_difference: sd,
            blocking: blocking.expect("computed when stages are wanted"),
            background: s.background.clone(),
            smoothed: s.smoothed.clone(),
            temporal,
            temporal_foreground: temporal_fg.clone(),
        });
        s.previous = filtered;
        s.temporal_fg = temporal_fg;
        s.k += 1;
        Ok(BackendFrame::Accepted(Box::new(Accepted {
            k,
            update,
            counts,
            foreground: want.foreground.then_some(fg),
            damage,
            stages,
        })))
    }
}
