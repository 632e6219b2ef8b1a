//! The per-frame contract both engines implement (METHOD.md, "Stages, per accepted frame k").
//!
//! A [`Backend`] runs steps 1–8 and 11 on one input frame and hands back integer [`Counts`],
//! the damage mask and whatever else [`Want`] asked for. It sits below both engines
//! ([`crate::cpu`], [`crate::gpu`]) and above nothing but the frame types, so neither engine
//! depends on the other or on what runs them ([`crate::pipeline`]).

use serde::Serialize;

use crate::error::Result;
use crate::frame::{BitMask, Plane, RgbFrame, PLANES};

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
    /// This frame's update sampled without the blocking filter (`background.motion_aware`).
    pub background_unblocked: bool,
    /// Per plane, whether this frame's update reset B_c (`background.reset_after`).
    pub background_reset: [bool; PLANES],
    /// R, the damage disc's radius on this frame (`damage.radius`, or from the mesh pitch).
    pub radius: u64,
    /// R came from the mesh pitch (`damage.radius = "auto"` with a confident pitch); false:
    /// the fixed radius or the fallback.
    pub radius_auto: bool,
}

/// Displacement of the net from accepted frame k−1 to k: a net point at (x, y) in k−1 is at
/// (x + dx, y + dy) in k. confidence in permille (0..=1000); lost = confidence below the
/// configured minimum (or no previous frame, or motion off).
///
/// (dx, dy) is the displacement at the centre c of the central window
/// (`cpu::net_motion::similarity_centre`); with `motion.similarity` the net's roll and zoom
/// make it d(p) = (dx, dy) + M·(p − c) elsewhere, M = [[scale, −rotation], [rotation, scale]]
/// in 1/65536 per frame (0 when not measured, lost, or within the integer shifts' jitter).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct NetMotion {
    pub dx: i32,
    pub dy: i32,
    pub confidence: u16,
    pub lost: bool,
    /// Scale change per frame (zoom), 1/65536.
    pub scale: i32,
    /// Rotation per frame (roll, radians), 1/65536; positive turns +x towards +y.
    pub rotation: i32,
}

impl NetMotion {
    /// No motion known: the first frame, motion off, or nothing to correlate.
    pub const LOST: NetMotion = NetMotion {
        dx: 0,
        dy: 0,
        confidence: 0,
        lost: true,
        scale: 0,
        rotation: 0,
    };
}

/// The period of the net pattern (beyond the thesis; `cpu::mesh_pitch`): smoothed over the
/// last frames, and this frame's own measurement. Pitches in 1/16 px (0 = none measured),
/// confidences in permille.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct MeshPitch {
    pub pitch16: u32,
    pub confidence: u16,
    pub frame_pitch16: u32,
    pub frame_confidence: u16,
}

impl MeshPitch {
    /// The smoothed pitch in pixels, if one was measured.
    pub fn pitch_px(&self) -> Option<f64> {
        (self.pitch16 > 0).then(|| self.pitch16 as f64 / 16.0)
    }

    /// This frame's own pitch in pixels, if it has one.
    pub fn frame_pitch_px(&self) -> Option<f64> {
        (self.frame_pitch16 > 0).then(|| self.frame_pitch16 as f64 / 16.0)
    }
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
    /// The mesh pitch; `Some` when `pitch.enabled` is on.
    pub mesh_pitch: Option<MeshPitch>,
    pub damage: BitMask,
    /// E_k, the damage evidence carried with the net motion (`shaders/evidence.wgsl`);
    /// `Some` when `confirm.enabled` is on.
    pub evidence: Option<Plane>,
    /// The assessable area (`shaders/assessable.wgsl`); `Some` when `assess.enabled` is on.
    pub assessable: Option<BitMask>,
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
///
/// Frames go in with [`Backend::submit`] and their results come out of [`Backend::receive`]
/// in submission order, so several frames can be in flight at once (on the GPU engine the
/// upload of frame k+1 and the readback of frame k−1 overlap the work of frame k). How many
/// to keep in flight is the caller's choice ([`crate::pipeline::Pipeline`] bounds it).
pub trait Backend {
    fn info(&self) -> BackendInfo;
    /// Starts the next input frame (already checked for size by [`Pipeline`]). An error here
    /// names the frame and leaves the frames submitted before it to [`Backend::receive`].
    ///
    /// [`Pipeline`]: crate::pipeline::Pipeline
    fn submit(&mut self, frame: &RgbFrame, want: Want) -> Result<()>;
    /// The result of the oldest submitted frame not yet received, waiting for it if needed.
    /// Calling it with nothing in flight is an error.
    fn receive(&mut self) -> Result<BackendFrame>;
    /// Frames submitted and not yet received.
    fn in_flight(&self) -> usize;
    /// Processes the next input frame, one at a time: [`Backend::submit`] then
    /// [`Backend::receive`] (with nothing else in flight).
    fn process(&mut self, frame: &RgbFrame, want: Want) -> Result<BackendFrame> {
        if self.in_flight() > 0 {
            return Err(crate::error::Error::InFlight {
                in_flight: self.in_flight(),
            });
        }
        self.submit(frame, want)?;
        self.receive()
    }
}
