//! Runs a [`Backend`] frame by frame (METHOD.md, "Stages, per accepted frame k").
//!
//! A backend (the CPU reference in [`crate::cpu`] or the GPU engine in [`crate::gpu`], chosen
//! by [`crate::select`]) runs steps 1–8 and 11 on one input frame and hands back what
//! [`crate::contract`] describes. [`Pipeline`] adds what is shared and engine-independent:
//! input numbering, frame-size checks, damage regions (step 9) and the indicators' running
//! means (step 10).

use crate::config::Config;
// The contract's types lived here before src/contract.rs; their old paths keep working.
pub use crate::contract::{
    Accepted, Backend, BackendFrame, BackendInfo, Counts, NetMotion, StageImages, Want,
};
use crate::error::{Error, Result};
use crate::frame::{BitMask, RgbFrame};
use crate::indicators::{IndicatorState, Indicators};
use crate::regions::{regions, Region};

/// The result of one input frame.
#[derive(Clone, Debug)]
pub struct FrameResult {
    /// Input frame index (counts skipped frames too).
    pub index: u64,
    pub skipped: bool,
    /// k for accepted frames.
    pub k: Option<u64>,
    /// Whether the background was updated on this frame.
    pub update: bool,
    /// Set pixels of SD against the last accepted frame (the duplicate test's motion).
    pub motion: u64,
    /// Counts and indicators; `None` for skipped frames.
    pub counts: Option<Counts>,
    pub indicators: Option<Indicators>,
    /// The net's motion since the previous accepted frame; `None` for skipped frames.
    pub net_motion: Option<NetMotion>,
    pub regions: Vec<Region>,
    pub damage: Option<BitMask>,
    pub foreground: Option<BitMask>,
    pub stages: Option<StageImages>,
}

/// Runs a backend over a stream of frames and adds regions and indicators.
pub struct Pipeline {
    backend: Box<dyn Backend>,
    indicators: IndicatorState,
    next_index: u64,
    size: Option<(usize, usize)>,
}

impl Pipeline {
    pub fn new(backend: Box<dyn Backend>, config: &Config) -> Self {
        Self {
            backend,
            indicators: IndicatorState::new(config.indicators.running_mean_frames),
            next_index: 0,
            size: None,
        }
    }

    pub fn info(&self) -> BackendInfo {
        self.backend.info()
    }

    /// Processes one input frame. A frame of another size than the first, or an empty one, is
    /// an error and changes no state.
    pub fn process(&mut self, frame: &RgbFrame, want: Want) -> Result<FrameResult> {
        let index = self.next_index;
        if frame.width == 0 || frame.height == 0 {
            return Err(Error::EmptyFrame { index });
        }
        let (want_w, want_h) = *self.size.get_or_insert((frame.width, frame.height));
        if (frame.width, frame.height) != (want_w, want_h) {
            return Err(Error::FrameSize {
                index,
                want_w,
                want_h,
                got_w: frame.width,
                got_h: frame.height,
            });
        }
        let out = self.backend.process(frame, want)?;
        self.next_index += 1;
        Ok(match out {
            BackendFrame::Skipped { motion } => FrameResult {
                index,
                skipped: true,
                k: None,
                update: false,
                motion,
                counts: None,
                indicators: None,
                net_motion: None,
                regions: Vec::new(),
                damage: None,
                foreground: None,
                stages: None,
            },
            BackendFrame::Accepted(a) => {
                let pixels = (frame.width * frame.height) as u64;
                FrameResult {
                    index,
                    skipped: false,
                    k: Some(a.k),
                    update: a.update,
                    motion: a.counts.single_difference,
                    indicators: Some(self.indicators.push(&a.counts, pixels)),
                    counts: Some(a.counts),
                    net_motion: Some(a.net_motion),
                    regions: regions(&a.damage),
                    damage: Some(a.damage),
                    foreground: a.foreground,
                    stages: a.stages,
                }
            }
        })
    }
}
