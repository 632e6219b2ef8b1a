//! Runs a [`Backend`] frame by frame (METHOD.md, "Stages, per accepted frame k").
//!
//! A backend (the CPU reference in [`crate::cpu`] or the GPU engine in [`crate::gpu`], chosen
//! by [`crate::select`]) runs steps 1–8 and 11 on one input frame and hands back what
//! [`crate::contract`] describes. [`Pipeline`] adds what is shared and engine-independent:
//! input numbering, frame-size checks, damage regions (step 9) and the indicators' running
//! means (step 10).

use std::collections::VecDeque;

use crate::config::{Config, DamageConfig};
// The contract's types lived here before src/contract.rs; their old paths keep working.
pub use crate::contract::{
    Accepted, Backend, BackendFrame, BackendInfo, Counts, MeshPitch, NetMotion, StageImages, Want,
};
use crate::coverage::Coverage;
use crate::error::{Error, Result};
use crate::frame::{BitMask, Plane, RgbFrame};
use crate::indicators::{IndicatorState, Indicators};
use crate::regions::{area_border, drop_small, labelled_regions, regions, Region, RegionAssess};
use crate::sites::{Confirmation, Site, SiteTracker};

/// The result of one input frame.
#[derive(Clone, Debug, PartialEq)]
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
    /// The net's motion since the previous accepted frame (the one confirmation used, which
    /// is the oracle's where one is set); `None` for skipped frames.
    pub net_motion: Option<NetMotion>,
    /// The mesh pitch; `None` on skipped frames and when `pitch.enabled` is off.
    pub mesh_pitch: Option<MeshPitch>,
    pub regions: Vec<Region>,
    pub damage: Option<BitMask>,
    /// The assessable area (`assess.enabled`; `None` on skipped frames).
    pub assessable: Option<BitMask>,
    /// Per region, where it lies against the assessable area (with it).
    pub region_assess: Option<Vec<RegionAssess>>,
    pub foreground: Option<BitMask>,
    pub stages: Option<StageImages>,
    /// Confirmed damage and the regions' sites; `None` on skipped frames and when
    /// `confirm.enabled` is off.
    pub confirmation: Option<Confirmation>,
}

/// Net motion per input frame index from outside the engines (a synthetic clip's true path),
/// used instead of the engines' own estimate.
pub type MotionOracle = Box<dyn FnMut(u64) -> NetMotion>;

/// Confirmation state: the site tracker, and with an oracle the evidence map E_(k−1) carried
/// with the oracle's motion (the engine's own follows the measured motion).
struct Confirm {
    window: u32,
    /// E_(k−1) with the oracle's motion (`None` before the first accepted frame).
    evidence: Option<Plane>,
    tracker: SiteTracker,
    oracle: Option<MotionOracle>,
    /// The oracle's motion over skipped frames since the last accepted one.
    pending: [i32; 2],
}

/// Frames in flight by default ([`Pipeline::set_depth`]).
pub const DEFAULT_DEPTH: usize = 3;

/// Runs a backend over a stream of frames and adds regions and indicators.
///
/// Frames go in one at a time with [`Pipeline::process`], or streamed: [`Pipeline::submit`]
/// starts a frame and [`Pipeline::next_result`] returns the oldest one's result, in input
/// order, with at most [`Pipeline::depth`] frames on the backend at once. A result is then
/// ready up to depth − 1 frames after its own was submitted (the latency in frames); what
/// the backend computes does not depend on the depth, so every result equals the
/// one-frame-at-a-time run's.
pub struct Pipeline {
    backend: Box<dyn Backend>,
    indicators: IndicatorState,
    next_index: u64,
    size: Option<(usize, usize)>,
    confirm: Option<Confirm>,
    /// The pass's coverage of the net (`assess.enabled`).
    coverage: Option<Coverage>,
    /// `damage.min_area`: the smallest region (with `pitch.min_confidence`).
    damage: DamageConfig,
    pitch_min_confidence: u32,
    depth: usize,
    /// Submitted frames whose results have not been handed out, oldest first.
    pending: VecDeque<Pending>,
    /// Results received from the backend to make room for a submit, not yet handed out.
    ready: VecDeque<Result<FrameResult>>,
}

/// A frame on the backend: what its result needs from the submit.
struct Pending {
    index: u64,
    pixels: u64,
}

impl Pipeline {
    pub fn new(backend: Box<dyn Backend>, config: &Config) -> Self {
        Self {
            backend,
            indicators: IndicatorState::new(config.indicators.running_mean_frames),
            next_index: 0,
            size: None,
            depth: DEFAULT_DEPTH,
            pending: VecDeque::new(),
            ready: VecDeque::new(),
            confirm: config.confirm.enabled.then(|| Confirm {
                window: config.confirm.window,
                evidence: None,
                tracker: SiteTracker::new(&config.confirm),
                oracle: None,
                pending: [0, 0],
            }),
            coverage: config.assess.enabled.then(Coverage::new),
            damage: config.damage,
            pitch_min_confidence: config.pitch.min_confidence,
        }
    }

    /// The coverage of the pass so far (`assess.enabled`).
    pub fn coverage(&self) -> Option<&Coverage> {
        self.coverage.as_ref()
    }

    /// Takes the net motion from `oracle` (by input frame index) instead of the engine.
    pub fn set_motion_oracle(&mut self, oracle: MotionOracle) {
        if let Some(c) = &mut self.confirm {
            c.oracle = Some(oracle);
        }
    }

    /// The confirmed sites so far (empty when confirmation is off).
    pub fn sites(&self) -> &[Site] {
        self.confirm.as_ref().map_or(&[], |c| c.tracker.sites())
    }

    pub fn info(&self) -> BackendInfo {
        self.backend.info()
    }

    /// The most frames on the backend at once.
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// Keeps at most `depth` (at least 1) frames on the backend from now on.
    pub fn set_depth(&mut self, depth: usize) {
        self.depth = depth.max(1);
    }

    /// Frames submitted whose results [`Pipeline::next_result`] has not returned yet.
    pub fn in_flight(&self) -> usize {
        self.pending.len() + self.ready.len()
    }

    /// Processes one input frame, with nothing else in flight. A frame of another size than
    /// the first, or an empty one, is an error and changes no state.
    pub fn process(&mut self, frame: &RgbFrame, want: Want) -> Result<FrameResult> {
        if self.in_flight() > 0 {
            return Err(Error::InFlight {
                in_flight: self.in_flight(),
            });
        }
        self.submit(frame, want)?;
        self.next_result().ok_or(Error::NothingInFlight)?
    }

    /// Starts one input frame. A frame of another size than the first, or an empty one, is
    /// an error here and changes no state. With [`Pipeline::depth`] frames already on the
    /// backend, the oldest one's result is taken first (and kept for
    /// [`Pipeline::next_result`]), so the backend never holds more than the depth.
    pub fn submit(&mut self, frame: &RgbFrame, want: Want) -> Result<()> {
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
        if self.pending.len() >= self.depth {
            let r = self.receive();
            self.ready.push_back(r);
        }
        self.backend.submit(frame, want)?;
        self.next_index += 1;
        self.pending.push_back(Pending {
            index,
            pixels: (frame.width * frame.height) as u64,
        });
        Ok(())
    }

    /// The result of the oldest submitted frame, in input order, waiting for the backend if
    /// needed; `None` when nothing is in flight. Confirmation, regions and the indicators are
    /// computed here, frame by frame in input order.
    pub fn next_result(&mut self) -> Option<Result<FrameResult>> {
        if let Some(r) = self.ready.pop_front() {
            return Some(r);
        }
        (!self.pending.is_empty()).then(|| self.receive())
    }

    /// Receives the oldest pending frame from the backend and completes its result.
    fn receive(&mut self) -> Result<FrameResult> {
        let Pending { index, pixels } = self.pending.pop_front().ok_or(Error::NothingInFlight)?;
        let out = self.backend.receive()?;
        Ok(match out {
            BackendFrame::Skipped { motion } => {
                if let Some(c) = &mut self.confirm {
                    c.skip(index);
                }
                FrameResult {
                    index,
                    skipped: true,
                    k: None,
                    update: false,
                    motion,
                    counts: None,
                    indicators: None,
                    regions: Vec::new(),
                    damage: None,
                    assessable: None,
                    region_assess: None,
                    foreground: None,
                    stages: None,
                    net_motion: None,
                    mesh_pitch: None,
                    confirmation: None,
                }
            }
            BackendFrame::Accepted(mut a) => {
                // Regions below `damage.min_area` are not damage (nor in its count).
                let (w, h) = (a.damage.width as u32, a.damage.height as u32);
                let m = a.mesh_pitch.unwrap_or_default();
                let min_area = self
                    .damage
                    .scale(
                        m.pitch16,
                        m.confidence.into(),
                        self.pitch_min_confidence,
                        w,
                        h,
                    )
                    .min_area_px;
                a.counts.damage -= drop_small(&mut a.damage, min_area);
                let (net_motion, confirmation, regions) = match &mut self.confirm {
                    Some(c) => {
                        let (labels, regions) = labelled_regions(&a.damage);
                        let (motion, confirmation) = c.step(index, &a, &regions, &labels)?;
                        (Some(motion), Some(confirmation), regions)
                    }
                    None => (Some(a.net_motion), None, regions(&a.damage)),
                };
                let region_assess = a.assessable.as_ref().map(|area| {
                    let (labels, found) = labelled_regions(&a.damage);
                    area_border(&labels, found.len(), area)
                        .into_iter()
                        .map(|(edge, assessed)| RegionAssess { edge, assessed })
                        .collect()
                });
                if let (Some(cov), Some(area), Some(m)) =
                    (&mut self.coverage, &a.assessable, &net_motion)
                {
                    cov.push(index, m, area);
                }
                FrameResult {
                    index,
                    skipped: false,
                    k: Some(a.k),
                    update: a.update,
                    motion: a.counts.single_difference,
                    indicators: Some(self.indicators.push(&a.counts, pixels)),
                    counts: Some(a.counts),
                    regions,
                    damage: Some(a.damage),
                    assessable: a.assessable,
                    region_assess,
                    foreground: a.foreground,
                    stages: a.stages,
                    net_motion,
                    mesh_pitch: a.mesh_pitch,
                    confirmation,
                }
            }
        })
    }
}

impl Confirm {
    /// A skipped frame: the oracle's motion to it still counts towards the next accepted one.
    fn skip(&mut self, index: u64) {
        if let Some(oracle) = &mut self.oracle {
            let m = oracle(index);
            self.pending = [self.pending[0] + m.dx, self.pending[1] + m.dy];
        }
    }

    /// Confirms this frame's regions on the engine's evidence E_k, carried with the measured
    /// motion; with an oracle, on E_k carried with the oracle's motion instead, by the CPU
    /// mirror of `shaders/evidence.wgsl` (gated by the assessable area, where it is on).
    fn step(
        &mut self,
        index: u64,
        a: &Accepted,
        regions: &[Region],
        labels: &[u32],
    ) -> Result<(NetMotion, Confirmation)> {
        let (measured, engine, damage) = (a.net_motion, a.evidence.as_ref(), &a.damage);
        // The thesis's model is up once FG^T is in use in some plane.
        let settled = !a.counts.dropped.iter().all(|&d| d);
        // The assessable area gates this frame's judgement (where that stage runs).
        self.tracker.set_assessable(a.assessable.clone());
        let gate = a.assessable.as_ref();
        let Some(oracle) = &mut self.oracle else {
            let evidence = engine.ok_or_else(|| {
                Error::Gpu(format!(
                    "frame {index}: the engine returned no evidence map with confirmation on"
                ))
            })?;
            let confirmation = self
                .tracker
                .step(index, measured, settled, evidence, regions, labels);
            return Ok((measured, confirmation));
        };
        let mut motion = oracle(index);
        motion.dx += self.pending[0];
        motion.dy += self.pending[1];
        self.pending = [0, 0];
        let previous = match self.evidence.take() {
            Some(e) => e,
            None => {
                motion.lost = true;
                Plane::new(damage.width, damage.height)
            }
        };
        let params =
            crate::cpu::evidence::EvidenceParams::new(self.window, damage.width, damage.height);
        let evidence = crate::cpu::evidence::evidence(&params, damage, gate, &motion, &previous);
        let confirmation = self
            .tracker
            .step(index, motion, settled, &evidence, regions, labels);
        self.evidence = Some(evidence);
        Ok((motion, confirmation))
    }
}
