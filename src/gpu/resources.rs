//! Frame-sized device buffers and their sizes, allocated at the first frame.
//!
//! u8 planes go four pixels to a word, masks 32 pixels to a word (`shaders/common.wgsl`):
//! the RGB frame (rows padded to whole plane words); two sets of five filtered planes in one
//! buffer (I_k and I_{k−1}: which half holds I_k is frame state on the device,
//! `counts::STATE_CUR`, flipped on accepted frames); B and B̃ (five planes each); one ring buffer of n
//! samples per plane; a mask arena (SD, LSPD, sharp masks, F_k, T_c, FG, FG^T, damage,
//! temporaries); the morphology passes' distance planes; the two evidence maps E_k and
//! E_(k−1) when confirmation is on (one u8 plane each, in one buffer, halves as the filtered
//! planes'); the assessable stage's tiles when it is on; the counts; the indirect arguments.
//! The staging buffers readback maps belong to the engine (one per frame in flight).

use super::shader::uniform;
use super::{counts, plan, stages};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::frame::{RgbFrame, PLANES};

uniform! {
    /// The frame's size and row strides: the WGSL `Geometry` of `shaders/common.wgsl`, the
    /// first member of every frame-sized stage's `Params`.
    #[derive(Default, PartialEq, Eq)]
    pub struct Geometry {
        pub width: u32,
        pub height: u32,
        /// Words per row of a u8 plane: ⌈W/4⌉.
        pub plane_row_words: u32,
        /// Words per row of a binary mask: ⌈W/32⌉.
        pub mask_row_words: u32,
    }
}

impl Geometry {
    pub fn new(width: usize, height: usize) -> Self {
        let (width, height) = (width as u32, height as u32);
        Self {
            width,
            height,
            plane_row_words: width.div_ceil(4),
            mask_row_words: width.div_ceil(32),
        }
    }

    pub fn pixels(&self) -> u64 {
        self.width as u64 * self.height as u64
    }

    /// Words of one u8 plane.
    pub fn plane_words(&self) -> u32 {
        self.plane_row_words * self.height
    }

    /// Words of one binary mask.
    pub fn mask_words(&self) -> u32 {
        self.mask_row_words * self.height
    }

    /// Bytes of the five planes of a frame.
    pub fn planes_bytes(&self) -> u64 {
        PLANES as u64 * self.plane_words() as u64 * 4
    }

    /// Bytes of one mask.
    pub fn mask_bytes(&self) -> u64 {
        self.mask_words() as u64 * 4
    }

    /// Bytes of one u8 plane's pixels, unpadded: a unit of the passes' traffic figures.
    pub fn plane_traffic(&self) -> u64 {
        self.pixels()
    }

    /// Bytes of one mask's pixels (8 to a byte), unpadded: the other unit.
    pub fn mask_traffic(&self) -> u64 {
        self.pixels().div_ceil(8)
    }
}

/// Masks in the arena, in words from its start.
#[derive(Clone, Copy, Debug)]
pub struct MaskArena {
    pub sd: u32,
    pub lspd: u32,
    /// Five sharpness masks, one per plane.
    pub sharp: u32,
    pub blocking: u32,
    /// Five T_c, one per plane.
    pub temporal: u32,
    pub fg: u32,
    pub fgt: u32,
    pub damage: u32,
    pub tmp_a: u32,
    pub tmp_b: u32,
    pub tmp_m: u32,
    pub tmp_sd: u32,
    pub tmp_lspd: u32,
    /// SD'_k, single differencing in net coordinates (`single_difference.follow_net`).
    pub net_difference: u32,
    /// The V plane's S ≤ −t, then S ≥ t: the mesh pitch's thread mask (`pitch.thread_sign`).
    pub threads: u32,
    pub total_words: u32,
}

impl MaskArena {
    pub fn new(mask_words: u32) -> Self {
        let mut next = 0;
        let mut take = |masks: u32| {
            let at = next;
            next += masks * mask_words;
            at
        };
        let mut arena = MaskArena {
            sd: take(1),
            lspd: take(1),
            sharp: take(PLANES as u32),
            blocking: take(1),
            temporal: take(PLANES as u32),
            fg: take(1),
            fgt: take(1),
            damage: take(1),
            tmp_a: take(1),
            tmp_b: take(1),
            tmp_m: take(1),
            tmp_sd: take(1),
            tmp_lspd: take(1),
            net_difference: take(1),
            threads: take(2),
            total_words: 0,
        };
        arena.total_words = next;
        arena
    }
}

/// Planes whose sample rings share one buffer, so that one dispatch updates them all.
pub struct RingGroup {
    pub first_plane: u32,
    pub planes: u32,
    pub buffer: wgpu::Buffer,
}

/// The shared frame-sized buffers.
pub struct Resources {
    pub geometry: Geometry,
    pub arena: MaskArena,
    pub rgb: wgpu::Buffer,
    /// Two sets of five planes: I_k in half `counts::STATE_CUR`, I_{k−1} in the other.
    pub filtered: wgpu::Buffer,
    pub background: wgpu::Buffer,
    pub smoothed: wgpu::Buffer,
    pub rings: Vec<RingGroup>,
    pub masks: wgpu::Buffer,
    pub dist: wgpu::Buffer,
    pub dist_words: u32,
    /// The two evidence maps, halves as `filtered`'s (`confirm.enabled` only).
    pub evidence: Option<wgpu::Buffer>,
    /// The assessable stage's tiles (`assess.enabled` only).
    pub assess_tiles: Option<wgpu::Buffer>,
    /// The appearance check's tile sums (appearance on).
    pub appearance_tiles: Option<wgpu::Buffer>,
    /// The mesh pitch's copies of LSPD_k (`pitch.enabled` only; `shaders/pitch_masks.wgsl`):
    /// here rather than in its stage because the net motion's pool pass writes them too.
    pub pitch_masks: Option<wgpu::Buffer>,
    /// The mesh pitch's scores (`pitch.enabled` only): its correlation counts, then its
    /// history ring; here because the net motion's `refine_pick` runs its pick.
    pub pitch_scores: Option<wgpu::Buffer>,
    pub counts: wgpu::Buffer,
    pub args: wgpu::Buffer,
    /// Bytes of device memory held by these buffers.
    pub device_bytes: u64,
}

/// Workgroups of `per` invocations covering `n` (at least one).
pub fn groups(n: u32, per: u32) -> u32 {
    n.div_ceil(per).max(1)
}

impl Resources {
    /// Allocates every buffer for `width`×`height` frames, or says which one this adapter's
    /// limits cannot hold.
    pub fn allocate(
        device: &wgpu::Device,
        config: &Config,
        width: usize,
        height: usize,
    ) -> Result<Self> {
        let geometry = Geometry::new(width, height);
        let (w, h) = (geometry.width, geometry.height);
        let arena = MaskArena::new(geometry.mask_words());
        let planes_bytes = geometry.planes_bytes();
        let ring_bytes = config.tmcsu.buffer_size as u64 * geometry.plane_words() as u64 * 4;
        let limits = device.limits();
        let allowed = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        for (what, bytes) in [
            ("the two sets of five filtered planes", 2 * planes_bytes),
            ("one plane's sample ring buffer", ring_bytes),
            ("the mask arena", arena.total_words as u64 * 4),
        ] {
            if bytes > allowed {
                return Err(Error::Gpu(format!(
                    "a {width}x{height} frame needs {} MiB for {what}, but this adapter allows \
                     {} MiB per storage buffer (max_storage_buffer_binding_size); use smaller \
                     frames, a smaller tmcsu.buffer_size or --backend cpu",
                    bytes >> 20,
                    allowed >> 20
                )));
            }
        }
        let max_groups = limits.max_compute_workgroups_per_dimension;
        // Workgroups of 8 rows, the most along y; along x, 8 plane words (the evidence pass's
        // 16-word workgroups fewer).
        if groups(h, 8) > max_groups || groups(geometry.plane_row_words, 8) > max_groups {
            return Err(Error::Gpu(format!(
                "a {width}x{height} frame needs more workgroups than this adapter allows \
                 (max_compute_workgroups_per_dimension = {max_groups})"
            )));
        }
        let mut device_bytes = 0u64;
        let mut storage = |label: &str, bytes: u64, extra: wgpu::BufferUsages| {
            device_bytes += bytes;
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes.max(4),
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST
                    | extra,
                mapped_at_creation: false,
            })
        };
        let none = wgpu::BufferUsages::empty();
        // Rows padded to whole plane words (see shaders/colour.wgsl).
        let rgb = storage("rgb", 12 * geometry.plane_words() as u64, none);
        let filtered = storage("filtered planes", 2 * planes_bytes, none);
        let background = storage("background", planes_bytes, none);
        let smoothed = storage("smoothed background", planes_bytes, none);
        // As many planes' rings to a buffer as one binding holds, so that one dispatch
        // updates them all (all five up to 1920×1080 at n = 10 under lavapipe's 128 MiB).
        let per_group = (allowed / ring_bytes.max(1)).clamp(1, PLANES as u64) as u32;
        let rings = (0..PLANES as u32)
            .step_by(per_group as usize)
            .map(|first_plane| {
                let planes = per_group.min(PLANES as u32 - first_plane);
                RingGroup {
                    first_plane,
                    planes,
                    buffer: storage("sample rings", planes as u64 * ring_bytes, none),
                }
            })
            .collect();
        let masks = storage("mask arena", arena.total_words as u64 * 4, none);
        let dist_words = stages::morphology::distance_words(config, w, h);
        let dist = storage("distance planes", dist_words as u64 * 4, none);
        let evidence = config.confirm.enabled.then(|| {
            let bytes = geometry.plane_words() as u64 * 4;
            storage("evidence maps", 2 * bytes, none)
        });
        let assess_tiles = config.assess.enabled.then(|| {
            let words = stages::assessable::tile_words(width, height);
            storage("assessable tiles", words as u64 * 4, none)
        });
        let appearance_tiles = config.appearance.enabled.then(|| {
            let words = stages::appearance::tile_words(w as usize, h as usize);
            storage("appearance tiles", words * 4, none)
        });
        // wgpu zero-fills it: the rows' padding words stay 0, as the correlation reads them.
        let pitch_masks = config.pitch.enabled.then(|| {
            let words = stages::mesh_pitch::masks_words(&geometry, config.pitch.threads());
            storage("mesh pitch masks", words as u64 * 4, none)
        });
        // Zero-filled too: the correlation adds into it, the pick clears it after reading.
        let pitch_scores = config.pitch.enabled.then(|| {
            let words = stages::mesh_pitch::score_words(config, &geometry);
            storage("mesh pitch scores", words as u64 * 4, none)
        });
        let count_bytes = counts::WORDS as u64 * 4;
        let counts = storage("counts", count_bytes, none);
        let args = storage(
            "indirect args",
            (plan::MAX_INDIRECT * 12) as u64,
            wgpu::BufferUsages::INDIRECT,
        );
        Ok(Self {
            geometry,
            arena,
            rgb,
            filtered,
            background,
            smoothed,
            rings,
            masks,
            dist,
            dist_words,
            evidence,
            assess_tiles,
            appearance_tiles,
            pitch_masks,
            pitch_scores,
            counts,
            args,
            device_bytes,
        })
    }
}

impl Resources {
    /// Uploads an RGB frame, rows padded to whole plane words.
    pub fn upload_rgb(&self, queue: &wgpu::Queue, frame: &RgbFrame) {
        let row = 3 * frame.width;
        let padded = 12 * self.geometry.plane_row_words as usize;
        if row == padded {
            queue.write_buffer(&self.rgb, 0, &frame.data);
        } else {
            let mut rgb = vec![0u8; padded * frame.height];
            for (dst, src) in rgb
                .chunks_exact_mut(padded)
                .zip(frame.data.chunks_exact(row))
            {
                dst[..row].copy_from_slice(src);
            }
            queue.write_buffer(&self.rgb, 0, &rgb);
        }
    }
}
