//! What comes back from the device per frame: the counts always, the damage mask, the
//! evidence map E_k when confirmation is on, FG_k when asked, and with [`Want::stages`] the
//! whole mask arena and the filtered, background and smoothed planes, copied into one staging
//! buffer and mapped once.

use super::counts;
use super::resources::{Geometry, MaskArena, Resources};
use super::stages::evidence::unpack_plane;
use crate::contract::{StageImages, Want};
use crate::error::{Error, Result};
use crate::frame::{BitMask, Plane, PLANES};

const COUNT_BYTES: u64 = counts::WORDS as u64 * 4;

/// Bytes of the staging buffer: counts, the mask arena, three sets of five planes, then the
/// evidence map where confirmation computes one.
pub fn staging_bytes(geometry: &Geometry, arena: &MaskArena, evidence: bool) -> u64 {
    evidence_at(geometry, arena)
        + if evidence {
            geometry.plane_words() as u64 * 4
        } else {
            0
        }
}

/// Where the evidence map lands in the staging buffer.
fn evidence_at(geometry: &Geometry, arena: &MaskArena) -> u64 {
    COUNT_BYTES + arena.total_words as u64 * 4 + 3 * geometry.planes_bytes()
}

/// Records the copies of what `want` asks for; `cur` is the filtered buffer holding I_k (and
/// the evidence map holding E_k).
pub fn record(enc: &mut wgpu::CommandEncoder, res: &Resources, want: Want, cur: usize) {
    let arena_bytes = res.arena.total_words as u64 * 4;
    let planes_bytes = res.geometry.planes_bytes();
    enc.copy_buffer_to_buffer(&res.counts, 0, &res.staging, 0, COUNT_BYTES);
    if let Some(maps) = &res.evidence {
        let at = evidence_at(&res.geometry, &res.arena);
        let bytes = res.geometry.plane_words() as u64 * 4;
        enc.copy_buffer_to_buffer(&maps[cur], 0, &res.staging, at, bytes);
    }
    if want.stages {
        enc.copy_buffer_to_buffer(&res.masks, 0, &res.staging, COUNT_BYTES, arena_bytes);
        let planes_at = COUNT_BYTES + arena_bytes;
        for (i, b) in [&res.filtered[cur], &res.background, &res.smoothed]
            .iter()
            .enumerate()
        {
            enc.copy_buffer_to_buffer(
                b,
                0,
                &res.staging,
                planes_at + i as u64 * planes_bytes,
                planes_bytes,
            );
        }
    } else {
        // A mask lands at its arena offset, as with the whole arena.
        let mut copy = |word: u32| {
            let at = word as u64 * 4;
            enc.copy_buffer_to_buffer(
                &res.masks,
                at,
                &res.staging,
                COUNT_BYTES + at,
                res.geometry.mask_bytes(),
            );
        };
        copy(res.arena.damage);
        if res.assess_tiles.is_some() {
            copy(res.arena.assessable);
        }
        if want.foreground {
            copy(res.arena.fg);
        }
    }
}

/// The mapped staging buffer of a finished frame.
pub struct View<'a> {
    bytes: &'a [u8],
    res: &'a Resources,
}

impl View<'_> {
    pub fn counts(&self) -> &[u32] {
        bytemuck::cast_slice(&self.bytes[..COUNT_BYTES as usize])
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
        let start = evidence_at(geo, &self.res.arena) as usize;
        let words: &[u32] =
            bytemuck::cast_slice(&self.bytes[start..start + geo.plane_words() as usize * 4]);
        Some(unpack_plane(words, geo.width as usize, geo.height as usize))
    }

    /// Plane set `i`: 0 = I_k, 1 = B, 2 = B̃.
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
            filtered: self.planes(0),
            lspd: self.mask(at.lspd),
            single_difference: self.mask(at.sd),
            blocking: self.mask(at.blocking),
            background: self.planes(1),
            smoothed: self.planes(2),
            temporal: (0..PLANES as u32)
                .map(|c| self.mask(at.temporal + c * mask_words))
                .collect(),
            temporal_foreground: self.mask(at.fgt),
        }
    }
}

/// Maps the staging buffer once the submitted frame is done, checks for device errors
/// (`check`), and hands `read` the view.
pub fn read<T>(
    device: &wgpu::Device,
    res: &Resources,
    check: impl FnOnce() -> Result<()>,
    read: impl FnOnce(&View) -> T,
) -> Result<T> {
    let slice = res.staging.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| Error::Gpu(format!("waiting for the frame: {e}")))?;
    check()?;
    let mapped = slice
        .get_mapped_range()
        .map_err(|e| Error::Gpu(format!("reading results back: {e}")))?;
    let out = read(&View {
        bytes: &mapped,
        res,
    });
    drop(mapped);
    res.staging.unmap();
    Ok(out)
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
