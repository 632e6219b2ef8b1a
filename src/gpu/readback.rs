//! What comes back from the device per frame: the counts always, the damage mask, the
//! evidence map E_k when confirmation is on, the assessable tiles when that stage is on (one
//! word per 16×16 tile; the host expands them into the mask, [`assessable::expand`]), FG_k
//! when asked, and with [`Want::stages`] the
//! whole mask arena and the filtered, background and smoothed planes, copied into one staging
//! buffer of the frame's own and mapped once, asynchronously ([`Readback`]), so that frames
//! in flight each have theirs.
//!
//! Which half of the filtered planes and of the evidence maps holds the frame's is frame
//! state on the device, unknown when the copies are recorded: both halves are copied and the
//! view takes half k mod 2 (the state flips on every accepted frame from 0 at k = 0).

use std::sync::{Arc, Mutex};

use super::counts;
use super::resources::{Geometry, MaskArena, Resources};
use super::stages::assessable;
use super::stages::evidence::unpack_plane;
use crate::contract::{StageImages, Want};
use crate::error::{Error, Result};
use crate::frame::{BitMask, Plane, PLANES};

const COUNT_BYTES: u64 = counts::WORDS as u64 * 4;

/// Bytes of a staging buffer: counts, the mask arena, both filtered halves, B and B̃, both
/// evidence maps where confirmation computes them, then the assessable tiles where that
/// stage runs.
pub fn staging_bytes(geometry: &Geometry, arena: &MaskArena, evidence: bool, assess: bool) -> u64 {
    assessable_at(geometry, arena, evidence)
        + if assess {
            assessable_bytes(geometry)
        } else {
            0
        }
}

/// Where the evidence maps land in the staging buffer.
fn evidence_at(geometry: &Geometry, arena: &MaskArena) -> u64 {
    COUNT_BYTES + arena.total_words as u64 * 4 + 4 * geometry.planes_bytes()
}

/// Where the assessable tiles land in the staging buffer.
fn assessable_at(geometry: &Geometry, arena: &MaskArena, evidence: bool) -> u64 {
    evidence_at(geometry, arena)
        + if evidence {
            2 * geometry.plane_words() as u64 * 4
        } else {
            0
        }
}

/// Bytes of the assessable tiles (the last third of the stage's tile buffer).
fn assessable_bytes(geometry: &Geometry) -> u64 {
    let (w, h) = (geometry.width as usize, geometry.height as usize);
    (assessable::tile_words(w, h) - assessable::assessable_at(w, h)) as u64 * 4
}

/// A staging buffer for one frame in flight.
pub fn staging(device: &wgpu::Device, res: &Resources) -> wgpu::Buffer {
    let (evidence, assess) = (res.evidence.is_some(), res.assess_tiles.is_some());
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("staging"),
        size: staging_bytes(&res.geometry, &res.arena, evidence, assess),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// Records the copies of what `want` asks for into `staging`.
pub fn record(enc: &mut wgpu::CommandEncoder, res: &Resources, staging: &wgpu::Buffer, want: Want) {
    let arena_bytes = res.arena.total_words as u64 * 4;
    let planes_bytes = res.geometry.planes_bytes();
    enc.copy_buffer_to_buffer(&res.counts, 0, staging, 0, COUNT_BYTES);
    if let Some(maps) = &res.evidence {
        let at = evidence_at(&res.geometry, &res.arena);
        let bytes = 2 * res.geometry.plane_words() as u64 * 4;
        enc.copy_buffer_to_buffer(maps, 0, staging, at, bytes);
    }
    if let Some(tiles) = &res.assess_tiles {
        let geo = &res.geometry;
        let from = assessable::assessable_at(geo.width as usize, geo.height as usize) as u64 * 4;
        let at = assessable_at(geo, &res.arena, res.evidence.is_some());
        enc.copy_buffer_to_buffer(tiles, from, staging, at, assessable_bytes(geo));
    }
    if want.stages {
        enc.copy_buffer_to_buffer(&res.masks, 0, staging, COUNT_BYTES, arena_bytes);
        let planes_at = COUNT_BYTES + arena_bytes;
        enc.copy_buffer_to_buffer(&res.filtered, 0, staging, planes_at, 2 * planes_bytes);
        for (i, b) in [&res.background, &res.smoothed].iter().enumerate() {
            let at = planes_at + (2 + i as u64) * planes_bytes;
            enc.copy_buffer_to_buffer(b, 0, staging, at, planes_bytes);
        }
    } else {
        // A mask lands at its arena offset, as with the whole arena.
        let mut copy = |word: u32| {
            let at = word as u64 * 4;
            enc.copy_buffer_to_buffer(
                &res.masks,
                at,
                staging,
                COUNT_BYTES + at,
                res.geometry.mask_bytes(),
            );
        };
        copy(res.arena.damage);
        if want.foreground {
            copy(res.arena.fg);
        }
    }
}

/// The mapped staging buffer of a finished frame.
pub struct View<'a> {
    bytes: &'a [u8],
    res: &'a Resources,
    /// The half holding this frame's I_k and E_k.
    cur: usize,
}

impl View<'_> {
    pub fn counts(&self) -> &[u32] {
        bytemuck::cast_slice(&self.bytes[..COUNT_BYTES as usize])
    }

    /// Takes the halves of accepted frame `k`.
    pub fn set_k(&mut self, k: u64) {
        self.cur = (k % 2) as usize;
    }

    /// The mask at arena word `word`.
    pub fn mask(&self, word: u32) -> BitMask {
        let geo = &self.res.geometry;
        let start = (COUNT_BYTES + word as u64 * 4) as usize;
        let data: &[u32] =
            bytemuck::cast_slice(&self.bytes[start..start + geo.mask_bytes() as usize]);
        BitMask::from_words(geo.width as usize, geo.height as usize, data.to_vec())
    }

    /// E_k, when confirmation is on.
    pub fn evidence(&self) -> Option<Plane> {
        self.res.evidence.as_ref()?;
        let geo = &self.res.geometry;
        let map_bytes = geo.plane_words() as usize * 4;
        let start = evidence_at(geo, &self.res.arena) as usize + self.cur * map_bytes;
        let words: &[u32] = bytemuck::cast_slice(&self.bytes[start..start + map_bytes]);
        Some(unpack_plane(words, geo.width as usize, geo.height as usize))
    }

    /// The assessable area, when that stage runs: its tiles expanded.
    pub fn assessable(&self) -> Option<BitMask> {
        self.res.assess_tiles.as_ref()?;
        let geo = &self.res.geometry;
        let start = assessable_at(geo, &self.res.arena, self.res.evidence.is_some()) as usize;
        let bytes = &self.bytes[start..start + assessable_bytes(geo) as usize];
        let tiles: &[u32] = bytemuck::cast_slice(bytes);
        Some(assessable::expand(
            tiles,
            geo.width as usize,
            geo.height as usize,
        ))
    }

    /// Plane set `i`: 0 and 1 = the filtered halves, 2 = B, 3 = B̃.
    fn planes(&self, i: usize) -> Vec<Plane> {
        let geo = &self.res.geometry;
        let planes_bytes = geo.planes_bytes() as usize;
        let start =
            (COUNT_BYTES + self.res.arena.total_words as u64 * 4) as usize + i * planes_bytes;
        unpack_planes(&self.bytes[start..start + planes_bytes], geo)
    }

    /// Every stage image (the frame was read back with [`Want::stages`]).
    pub fn stage_images(&self) -> StageImages {
        let at = &self.res.arena;
        let mask_words = self.res.geometry.mask_words();
        StageImages {
            filtered: self.planes(self.cur),
            lspd: self.mask(at.lspd),
            single_difference: self.mask(at.sd),
            blocking: self.mask(at.blocking),
            background: self.planes(2),
            smoothed: self.planes(3),
            temporal: (0..PLANES as u32)
                .map(|c| self.mask(at.temporal + c * mask_words))
                .collect(),
            temporal_foreground: self.mask(at.fgt),
        }
    }
}

/// A frame's staging buffer on its way back: mapping requested right after the submit, so
/// it completes while later frames are recorded.
pub struct Readback {
    pub staging: wgpu::Buffer,
    submission: wgpu::SubmissionIndex,
    mapped: Arc<Mutex<Option<std::result::Result<(), wgpu::BufferAsyncError>>>>,
}

impl Readback {
    /// Requests the mapping of `staging`, whose copies went in with `submission`.
    pub fn start(staging: wgpu::Buffer, submission: wgpu::SubmissionIndex) -> Self {
        let mapped = Arc::new(Mutex::new(None));
        let sink = mapped.clone();
        staging.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            *sink.lock().expect("map sink") = Some(r);
        });
        Self {
            staging,
            submission,
            mapped,
        }
    }

    /// Waits for the frame, checks for device errors (`check`), hands `read` the view and
    /// gives the staging buffer back, unmapped.
    pub fn finish<T>(
        self,
        device: &wgpu::Device,
        res: &Resources,
        check: impl FnOnce() -> Result<()>,
        read: impl FnOnce(&mut View) -> T,
    ) -> Result<(T, wgpu::Buffer)> {
        if self.mapped.lock().expect("map sink").is_none() {
            device
                .poll(wgpu::PollType::Wait {
                    submission_index: Some(self.submission.clone()),
                    timeout: None,
                })
                .map_err(|e| Error::Gpu(format!("waiting for the frame: {e}")))?;
        }
        check()?;
        let mapped = self.mapped.lock().expect("map sink").take();
        match mapped {
            Some(Ok(())) => {}
            Some(Err(e)) => return Err(Error::Gpu(format!("reading results back: {e}"))),
            None => {
                return Err(Error::Gpu(
                    "reading results back: the frame finished but its results were not mapped"
                        .into(),
                ))
            }
        }
        let slice = self.staging.slice(..);
        let view = slice
            .get_mapped_range()
            .map_err(|e| Error::Gpu(format!("reading results back: {e}")))?;
        let out = read(&mut View {
            bytes: &view,
            res,
            cur: 0,
        });
        drop(view);
        self.staging.unmap();
        Ok((out, self.staging))
    }
}

/// The planes of a packed plane buffer's bytes.
fn unpack_planes(bytes: &[u8], geo: &Geometry) -> Vec<Plane> {
    let (width, height) = (geo.width as usize, geo.height as usize);
    let row_bytes = geo.plane_row_words as usize * 4;
    (0..PLANES)
        .map(|c| {
            let base = c * row_bytes * height;
            let mut data = Vec::with_capacity(width * height);
            for y in 0..height {
                let row = base + y * row_bytes;
                data.extend_from_slice(&bytes[row..row + width]);
            }
            Plane::from_vec(width, height, data)
        })
        .collect()
}
