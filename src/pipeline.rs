//! The per-frame contract shared by both engines (METHOD.md, "Stages, per accepted frame k").
//!
//! A [`Backend`] (the CPU reference in [`crate::cpu`] or the GPU engine in [`crate::gpu`]) runs
//! steps 1–8 and 11 on one input frame and hands back integer [`Counts`], the damage mask and
//! whatever else was asked for. [`Pipeline`] adds what is shared and engine-independent:
//! input numbering, frame-size checks, damage regions (step 9) and the indicators' running
//! means (step 10). This is the only module that knows both engines.

use serde::Serialize;

use crate::config::Config;
use crate::error::{Error, Result};
use crate::frame::{BitMask, Plane, RgbFrame, PLANES};
use crate::indicators::{IndicatorState, Indicators};
use crate::regions::{regions, Region};

/// What the caller wants back beyond counts, the damage mask and its regions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Want {
    /// FG_k.
    pub foreground: bool,
    /// Every intermediate stage image ([`StageImages`]).
    pub stages: bool,
}

/// Set-pixel counts of one accepted frame: everything the indicators need.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Counts {
    pub lspd: u64,
    pub single_difference: u64,
    pub foreground: u64,
    pub damage: u64,
    /// Per plane, pixels with B_c = 0 after this frame's update.
    pub background_zero: [u64; PLANES],
    /// Per plane, set pixels of T_c.
    pub temporal: [u64; PLANES],
    /// Per plane, whether overshoot exclusion dropped T_c.
    pub dropped: [bool; PLANES],
    /// FG^T_k.
    pub temporal_foreground: u64,
}

/// Displacement of the net from accepted frame k−1 to k: a net point at (x, y) in k−1 is at
/// (x + dx, y + dy) in k. confidence in permille (0..=1000); lost = confidence below the
/// configured minimum (or no previous frame, or motion off).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct NetMotion {
    pub dx: i32,
    pub dy: i32,
    pub confidence: u16,
    pub lost: bool,
}

impl NetMotion {
    /// No motion known: the first frame, motion off, or nothing to correlate.
    pub const LOST: NetMotion = NetMotion {
        dx: 0,
        dy: 0,
        confidence: 0,
        lost: true,
    };
}

/// Intermediate images of one accepted frame, on request ([`Want::stages`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StageImages {
    /// I_k: the five filtered planes (step 2).
    pub filtered: Vec<Plane>,
    /// LSPD_k (step 3).
    pub lspd: BitMask,
    /// SD_k (step 4).
    pub single_difference: BitMask,
    /// F_k, the blocking filter (step 6).
    pub blocking: BitMask,
    /// B_c after this frame's update, per plane.
    pub background: Vec<Plane>,
    /// B̃_c, the smoothed background, per plane.
    pub smoothed: Vec<Plane>,
    /// T_c per plane, before overshoot exclusion.
    pub temporal: Vec<BitMask>,
    /// FG^T_k.
    pub temporal_foreground: BitMask,
}

/// An accepted frame as a backend returns it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Accepted {
    /// k: the index among accepted frames.
    pub k: u64,
    /// Whether this frame updated the background (k mod m = 0).
    pub update: bool,
    pub counts: Counts,
    /// The net's motion since the previous accepted frame.
    pub net_motion: NetMotion,
    pub damage: BitMask,
    pub foreground: Option<BitMask>,
    pub stages: Option<StageImages>,
}

/// What a backend returns for one input frame.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BackendFrame {
    /// A duplicate (step 11): no state changed. `motion` = set pixels of SD against the last
    /// accepted frame.
    Skipped {
        motion: u64,
    },
    Accepted(Box<Accepted>),
}

/// Who computed a result, for summaries and benchmarks.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct BackendInfo {
    /// `"cpu"` or `"gpu"`.
    pub backend: String,
    /// The GPU adapter's name and driver, if any.
    pub adapter: Option<String>,
}

/// An engine that runs the method's per-frame stages with state kept between frames.
pub trait Backend {
    fn info(&self) -> BackendInfo;
    /// Processes the next input frame (already checked for size by [`Pipeline`]).
    fn process(&mut self, frame: &RgbFrame, want: Want) -> Result<BackendFrame>;
}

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

/// Which engine a run asks for (`--backend auto|gpu|cpu`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BackendChoice {
    /// The GPU engine where one can be used, else the CPU reference.
    #[default]
    Auto,
    Gpu,
    Cpu,
}

impl std::str::FromStr for BackendChoice {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "auto" => Ok(Self::Auto),
            "gpu" => Ok(Self::Gpu),
            "cpu" => Ok(Self::Cpu),
            _ => Err(format!("unknown backend {s:?}; choose auto, gpu or cpu")),
        }
    }
}

/// The engine [`choose_backend`] picked and, when `Auto` fell back to the CPU, why.
pub struct Chosen {
    pub backend: Box<dyn Backend>,
    pub fallback: Option<String>,
}

/// Builds the engine for a run. `adapter` picks a GPU adapter by name (part of it) and is an
/// error with the CPU backend. `Auto` takes the best GPU adapter (hardware first, a software
/// one such as lavapipe too), or the one named, and otherwise the CPU reference: no adapter
/// or a failure to set the engine up, which [`Chosen::fallback`] reports.
pub fn choose_backend(
    choice: BackendChoice,
    adapter: Option<&str>,
    config: &Config,
) -> Result<Chosen> {
    config.validate()?;
    let cpu = |fallback| Chosen {
        backend: Box::new(crate::cpu::CpuBackend::new(config)),
        fallback,
    };
    match choice {
        BackendChoice::Cpu => match adapter {
            Some(name) => Err(Error::Gpu(format!(
                "--adapter {name:?} selects a GPU adapter; it has no meaning with --backend cpu"
            ))),
            None => Ok(cpu(None)),
        },
        BackendChoice::Gpu => Ok(Chosen {
            backend: gpu_backend(adapter, config)?,
            fallback: None,
        }),
        BackendChoice::Auto => match gpu_backend(adapter, config) {
            Ok(backend) => Ok(Chosen {
                backend,
                fallback: None,
            }),
            Err(Error::Gpu(why)) => Ok(cpu(Some(why))),
            Err(e) => Ok(cpu(Some(e.to_string()))),
        },
    }
}

/// [`choose_backend`] without the fallback reason.
pub fn make_backend(
    choice: BackendChoice,
    adapter: Option<&str>,
    config: &Config,
) -> Result<Box<dyn Backend>> {
    choose_backend(choice, adapter, config).map(|c| c.backend)
}

/// Opens the GPU engine on the named or best adapter.
fn gpu_backend(adapter: Option<&str>, config: &Config) -> Result<Box<dyn Backend>> {
    let ctx = crate::gpu::GpuContext::new(adapter)?;
    let name = crate::gpu::context::describe(&ctx.info);
    let engine = crate::gpu::GpuBackend::new(&ctx.device, &ctx.queue, config, Some(name))?;
    Ok(Box::new(engine))
}
