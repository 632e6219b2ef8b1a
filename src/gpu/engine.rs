//! The GPU engine: every METHOD.md stage as a compute pass, all model state on the device.
//!
//! Per frame only the RGB frame goes up (one `write_buffer`), one command buffer records
//! every pass, and only the counts, the damage mask and what the caller asked for come back.
//! The duplicate-frame decision (step 11) is made on the device: `frame_error` writes the
//! indirect dispatch sizes of every later pass (zero for a skipped frame), so no state
//! changes on a skipped frame and no CPU round trip sits between stages.
//!
//! Device buffers (u8 planes four pixels to a word, masks 32 pixels to a word):
//! the RGB frame (rows padded to whole plane words); two sets of five filtered planes (I_k and I_{k−1},
//! swapped on accepted frames); B and B̃ (five planes each); one ring buffer of n samples per
//! plane; a mask arena (SD, LSPD, sharp masks, F_k, T_c, FG, FG^T, damage, temporaries); the
//! morphology passes' distance planes (4 bits a pixel for radii up to 14, else 8); the
//! counts; the indirect arguments.

use std::sync::{Arc, Mutex};

use wgpu::util::DeviceExt;

use super::stages::{self, Stage};
use crate::config::Config;
use crate::cpu::net_motion;
use crate::error::{Error, Result};
use crate::frame::{BitMask, Plane, RgbFrame, PLANES};
use crate::pipeline::{
    Accepted, Backend, BackendFrame, BackendInfo, Counts, NetMotion, StageImages, Want,
};

// Slots of the counts buffer (shaders/common.wgsl mirrors these).
const COUNT_SD: usize = 0;
const COUNT_LSPD: usize = 1;
const COUNT_FG: usize = 2;
const COUNT_DAMAGE: usize = 3;
const COUNT_FGT: usize = 4;
const COUNT_ACCEPT: usize = 5;
const COUNT_TEMPORAL: usize = 8;
const COUNT_DROPPED: usize = 13;
const COUNT_MOTION_DX: usize = 18;
const COUNT_MOTION_DY: usize = 19;
const COUNT_MOTION_CONFIDENCE: usize = 20;
const COUNT_BZERO: usize = 24;
const COUNT_WORDS: usize = 32;
/// The per-frame part of the counts, cleared before each frame (B's zero counts persist).
const COUNT_CLEARED_BYTES: u64 = (COUNT_BZERO * 4) as u64;
const NO_COUNT: u32 = u32::MAX;
/// Rows per gauss invocation (the shader's `ROWS`): longer slides re-read fewer halo rows.
const GAUSS_ROWS: u32 = 8;
/// Most indirect passes one frame records (frame_error's table size).
const MAX_INDIRECT: usize = 64;
/// Rows per morphology column invocation on a GPU: a whole column per invocation leaves a
/// large GPU with only ⌈W/8⌉ invocations per pass (160 at 1280×720), each hiding none of its
/// memory latency; 64-row chunks give it H/64 times as many for a 2(r + 1)-row halo. A CPU
/// adapter (lavapipe) already has enough invocations for its cores and sweeps whole columns.
const COLUMN_CHUNK_ROWS: u32 = 64;
/// Mask words (of 32 pixels) per morphology row invocation on a GPU, likewise: a row pass
/// otherwise has only H invocations, each walking the whole row; the halo is r pixels.
const ROW_CHUNK_WORDS: u32 = 4;

/// Masks in the arena, in words from its start.
#[derive(Clone, Copy, Debug)]
struct MaskOffsets {
    sd: u32,
    lspd: u32,
    sharp: u32,
    blocking: u32,
    temporal: u32,
    fg: u32,
    fgt: u32,
    damage: u32,
    tmp_a: u32,
    tmp_b: u32,
    tmp_m: u32,
    tmp_sd: u32,
    tmp_lspd: u32,
    total: u32,
}

impl MaskOffsets {
    fn new(mask_words: u32) -> Self {
        let mut next = 0;
        let mut take = |n: u32| {
            let at = next;
            next += n * mask_words;
            at
        };
        let mut o = MaskOffsets {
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
            total: 0,
        };
        o.total = next;
        o
    }
}

/// Dilations one morphology dispatch can run side by side (z-jobs; `Params.jobs` in
/// shaders/morphology.wgsl).
const MORPH_JOBS: usize = 3;

/// One dilation by a disc: the OR of up to three input masks (complemented for erosion)
/// into `out` (optionally complemented, its set pixels added to counts slot `count`).
#[derive(Clone, Copy, Debug)]
struct Dilation {
    inputs: [u32; 3],
    n_in: u32,
    invert_in: bool,
    r: u32,
    out: u32,
    invert_out: bool,
    count: u32,
}

impl Dilation {
    fn new(inputs: &[u32], invert_in: bool, r: u32, out: u32, invert_out: bool) -> Self {
        let mut ins = [inputs[0]; 3];
        ins[..inputs.len()].copy_from_slice(inputs);
        Self {
            inputs: ins,
            n_in: inputs.len() as u32,
            invert_in,
            r,
            out,
            invert_out,
            count: NO_COUNT,
        }
    }

    /// Bits per pixel of its distance plane: distances are capped at r + 1, so 4 bits hold
    /// them up to r = 14 (the default radii) and 8 bits up to `MAX_RADIUS`.
    fn dist_bits(r: u32) -> u32 {
        if r < 15 {
            4
        } else {
            8
        }
    }

    /// Words of its distance plane: rows of ⌈W/8⌉ column groups, one word each at 4 bits.
    fn dist_words(r: u32, width: u32, height: u32) -> u32 {
        width.div_ceil(8) * Self::dist_bits(r) / 4 * height
    }
}

/// One recorded dispatch: a pipeline, its bind group and its size in workgroups.
struct Pass {
    /// The stage it belongs to, for per-stage timing.
    label: &'static str,
    pipeline: wgpu::ComputePipeline,
    bind: wgpu::BindGroup,
    groups: [u32; 3],
    /// Bytes the shader reads plus writes, from its access pattern (for `nettear bench`).
    bytes: u64,
}

/// How the smoothing passes split a plane: strips of 32 columns, chunks of at most
/// [`MedianGeometry::max_chunk_rows`] rows, one invocation each.
struct MedianGeometry {
    strips: u32,
    chunk_rows: u32,
    lanes: u32,
}

impl MedianGeometry {
    /// Each chunk re-reads the 2r rows above it, so chunks are tall, but short enough that
    /// the fine pass stays within llvmpipe's loop budget (`median_loop_iterations`) and
    /// numbers its rows in a u8.
    fn max_chunk_rows(window: u32) -> u32 {
        if window < 128 {
            192
        } else {
            64
        }
    }

    fn new(width: u32, height: u32, window: u32) -> Self {
        let chunks = height.div_ceil(Self::max_chunk_rows(window)).max(1);
        // Evened out: 360 rows are two chunks of 180.
        let chunk_rows = height.div_ceil(chunks).max(1);
        let strips = width.div_ceil(32);
        Self {
            strips,
            chunk_rows,
            lanes: strips * height.div_ceil(chunk_rows),
        }
    }
}

/// The most loop iterations one invocation of the fine smoothing pass can run, for a window
/// and chunk height: every loop, including each loop's final, exiting pass. llvmpipe (and so
/// lavapipe) silently ends every loop of a shader once 65535 iterations in all have run
/// (`LP_MAX_TGSI_LOOP_ITERATIONS`), so this must stay below that. The worst case has all 16
/// coarse bins spanning the whole chunk.
#[cfg(test)]
fn median_loop_iterations(window: u32, chunk_rows: u32) -> u32 {
    let r2 = window - 1;
    // Windows over 32 add a loop over the rest of the mid run, 32 pixels a pass.
    let blocks = window.saturating_sub(32).div_ceil(32);
    let per_row = 1 + blocks + 1;
    let sweep = (r2 + 1) + (chunk_rows + 1) + (r2 + chunk_rows) * per_row;
    (chunk_rows + 1) + 17 + 16 * sweep
}

/// Per-frame statistics of the recorded passes, for benchmarks.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameStats {
    /// Dispatches that ran (skipped frames run only the first three).
    pub dispatches: u32,
    /// Bytes read plus written by the shaders that ran.
    pub bytes: u64,
    /// Per stage, GPU milliseconds from timestamp queries (empty unless profiling).
    pub stage_ms: Vec<(&'static str, f64)>,
}

/// Timestamp queries: a query set for two timestamps per stage group and its readback.
struct Profiler {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f64,
}

const MAX_GROUPS: u32 = 32;

/// All compiled stages.
struct Stages {
    gauss: Stage,
    pixel_masks: Stage,
    frame_error: Stage,
    lspd: Stage,
    morphology: Stage,
    tmcsu_update: Stage,
    median_smooth: Stage,
    foreground: Stage,
    net_motion: Stage,
}

/// Frame-sized device resources and the passes recorded over them.
struct Resources {
    width: usize,
    height: usize,
    s4: u32,
    s32: u32,
    plane_words: u32,
    masks_at: MaskOffsets,
    rgb: wgpu::Buffer,
    filtered: [wgpu::Buffer; 2],
    background: wgpu::Buffer,
    smoothed: wgpu::Buffer,
    masks: wgpu::Buffer,
    counts: wgpu::Buffer,
    args: wgpu::Buffer,
    staging: wgpu::Buffer,
    /// Without and with the subtraction.
    pixel_masks_params: [wgpu::Buffer; 2],
    frame_error_params: wgpu::Buffer,
    tmcsu_params: Vec<wgpu::Buffer>,
    device_bytes: u64,
    /// Per parity of the filtered buffers (index = which one holds I_k).
    gauss: [Pass; 2],
    /// [without, with the subtraction][parity].
    pixel_masks: [[Pass; 2]; 2],
    frame_error: Pass,
    lspd: Pass,
    blocking: Vec<Pass>,
    /// One pass per group of planes whose rings share a buffer.
    tmcsu_update: [Vec<Pass>; 2],
    /// The coarse pass, then the fine pass.
    median_smooth: [Pass; 2],
    /// Update frames only: the subtraction after the smoothing.
    subtract_ddt: [Pass; 2],
    foreground: Pass,
    damage: Vec<Pass>,
    net_motion: Option<NetMotionPasses>,
}

/// The net motion's buffers and its three passes (pool, coarse, refine), when on.
struct NetMotionPasses {
    params: wgpu::Buffer,
    /// Per-frame counts of the coarse shifts (cleared before each frame), then the prior.
    scores: wgpu::Buffer,
    score_bytes: u64,
    passes: [Pass; 3],
}

/// Rows of the pooled masks per invocation of the coarse motion pass.
const MOTION_BAND_ROWS: u32 = 32;

/// The GPU engine, bit-exact with [`crate::cpu::CpuBackend`].
pub struct GpuBackend {
    device: wgpu::Device,
    queue: wgpu::Queue,
    adapter: Option<String>,
    config: Config,
    stages: Stages,
    res: Option<Resources>,
    /// Uncaptured device errors (validation, out of memory), reported on the next frame.
    errors: Arc<Mutex<Vec<String>>>,
    lost: Arc<Mutex<Option<String>>>,
    /// k of the next accepted frame.
    k: u64,
    /// Which filtered buffer receives the next frame's I_k.
    cur: usize,
    /// Samples pushed into the ring buffers so far.
    pushes: u64,
    profiler: Option<Profiler>,
    /// Rows per morphology column invocation and mask words per row invocation, when set
    /// (else by the adapter's type).
    sweep_chunks: Option<(u32, u32)>,
    /// Whether the device is a CPU adapter (lavapipe).
    cpu_adapter: bool,
    stats: FrameStats,
}

fn words(bytes: &[u32]) -> &[u8] {
    bytemuck::cast_slice(bytes)
}

fn groups(n: u32, per: u32) -> u32 {
    n.div_ceil(per).max(1)
}

/// DDT thresholds as the shaders' `array<vec4<u32>, 5>`.
fn thresholds(t: &crate::config::PlaneThresholds) -> Vec<u32> {
    t.as_array()
        .iter()
        .flat_map(|d| [d.lower, d.upper, 0, 0])
        .collect()
}

impl GpuBackend {
    /// Compiles every stage on `device`. `adapter` names it in summaries.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        config: &Config,
        adapter: Option<String>,
    ) -> Result<Self> {
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            sink.lock().expect("error sink").push(e.to_string());
        }));
        let lost = Arc::new(Mutex::new(None));
        let lost_sink = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            *lost_sink.lock().expect("lost sink") = Some(format!("{reason:?}: {message}"));
        });
        let build = |def| Stage::build(device, def).map_err(Error::Gpu);
        let stages = Stages {
            gauss: Stage::build_with(
                device,
                stages::GAUSS,
                wgpu::PipelineCompilationOptions {
                    constants: &[("ROWS", GAUSS_ROWS as f64)],
                    ..Default::default()
                },
            )
            .map_err(Error::Gpu)?,
            pixel_masks: build(stages::PIXEL_MASKS)?,
            frame_error: build(stages::FRAME_ERROR)?,
            lspd: build(stages::LSPD)?,
            morphology: build(stages::MORPHOLOGY)?,
            tmcsu_update: build(stages::TMCSU_UPDATE)?,
            // The window is a pipeline constant, and the shader's one workgroup word is only a
            // hint that needs no zeroing (and so no barrier; see the shader).
            median_smooth: Stage::build_with(
                device,
                stages::MEDIAN_SMOOTH,
                wgpu::PipelineCompilationOptions {
                    constants: &[("WINDOW", config.tmcsu.smoothing_window as f64)],
                    zero_initialize_workgroup_memory: false,
                },
            )
            .map_err(Error::Gpu)?,
            foreground: build(stages::FOREGROUND)?,
            net_motion: build(stages::NET_MOTION)?,
        };
        Ok(Self {
            device: device.clone(),
            queue: queue.clone(),
            adapter,
            config: *config,
            stages,
            res: None,
            errors,
            lost,
            k: 0,
            cur: 0,
            pushes: 0,
            profiler: None,
            sweep_chunks: None,
            cpu_adapter: device.adapter_info().device_type == wgpu::DeviceType::Cpu,
            stats: FrameStats::default(),
        })
    }

    /// Times every stage with timestamp queries from now on, where the adapter offers them
    /// (`TIMESTAMP_QUERY`). Returns whether profiling is on.
    pub fn set_profiling(&mut self, on: bool) -> bool {
        let offered = self
            .device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY);
        self.profiler = (on && offered).then(|| {
            let bytes = 2 * MAX_GROUPS as u64 * 8;
            let buffer = |label, usage| {
                self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size: bytes,
                    usage,
                    mapped_at_creation: false,
                })
            };
            Profiler {
                queries: self.device.create_query_set(&wgpu::QuerySetDescriptor {
                    label: Some("stage timestamps"),
                    ty: wgpu::QueryType::Timestamp,
                    count: 2 * MAX_GROUPS,
                }),
                resolve: buffer(
                    "timestamp resolve",
                    wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                ),
                readback: buffer(
                    "timestamp readback",
                    wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                ),
                period_ns: self.queue.get_timestamp_period() as f64,
            }
        });
        self.profiler.is_some()
    }

    /// Splits the morphology sweeps into chunks, one invocation each: columns into `rows`
    /// rows, rows into `words` mask words (32 pixels each), instead of the adapter's default
    /// ([`COLUMN_CHUNK_ROWS`] and [`ROW_CHUNK_WORDS`] on GPUs, whole columns and rows on CPU
    /// adapters). Takes effect from the first frame; the output does not depend on it.
    pub fn set_sweep_chunks(&mut self, rows: u32, words: u32) {
        self.sweep_chunks = Some((rows.max(1), words.max(1)));
    }

    /// Statistics of the last processed frame.
    pub fn last_stats(&self) -> &FrameStats {
        &self.stats
    }

    /// Bytes of device memory held by the frame-sized buffers (0 before the first frame).
    pub fn device_bytes(&self) -> u64 {
        self.res.as_ref().map_or(0, |r| r.device_bytes)
    }

    fn check_errors(&self) -> Result<()> {
        if let Some(reason) = self.lost.lock().expect("lost sink").clone() {
            return Err(Error::Gpu(format!("device lost ({reason})")));
        }
        let mut errors = self.errors.lock().expect("error sink");
        if !errors.is_empty() {
            let all = errors.drain(..).collect::<Vec<_>>().join("; ");
            return Err(Error::Gpu(all));
        }
        Ok(())
    }

    fn allocate(&self, width: usize, height: usize) -> Result<Resources> {
        let d = &self.device;
        let cfg = &self.config;
        let (w, h) = (width as u32, height as u32);
        let s4 = w.div_ceil(4);
        let s32 = w.div_ceil(32);
        let plane_words = s4 * h;
        let mask_words = s32 * h;
        let at = MaskOffsets::new(mask_words);
        let planes_bytes = PLANES as u64 * plane_words as u64 * 4;
        let ring_bytes = cfg.tmcsu.buffer_size as u64 * plane_words as u64 * 4;
        let limits = d.limits();
        let allowed = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        for (what, bytes) in [
            ("the five planes of a frame", planes_bytes),
            ("one plane's sample ring buffer", ring_bytes),
            ("the mask arena", at.total as u64 * 4),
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
        if groups(h, 8) > max_groups || groups(s4, 8) > max_groups {
            return Err(Error::Gpu(format!(
                "a {width}x{height} frame needs more workgroups than this adapter allows \
                 (max_compute_workgroups_per_dimension = {max_groups})"
            )));
        }
        let mut device_bytes = 0u64;
        let mut storage = |label: &str, bytes: u64, extra: wgpu::BufferUsages| {
            device_bytes += bytes;
            d.create_buffer(&wgpu::BufferDescriptor {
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
        let rgb = storage("rgb", 12 * s4 as u64 * h as u64, none);
        let filtered = [
            storage("filtered planes 0", planes_bytes, none),
            storage("filtered planes 1", planes_bytes, none),
        ];
        let background = storage("background", planes_bytes, none);
        let smoothed = storage("smoothed background", planes_bytes, none);
        // As many planes' rings to a buffer as one binding holds, so that one dispatch
        // updates them all (all five up to 1920×1080 at n = 10 under lavapipe's 128 MiB).
        let per_group = (allowed / ring_bytes.max(1)).clamp(1, PLANES as u64) as usize;
        let ring_groups: Vec<(usize, usize)> = (0..PLANES)
            .step_by(per_group)
            .map(|first| (first, per_group.min(PLANES - first)))
            .collect();
        let rings: Vec<wgpu::Buffer> = ring_groups
            .iter()
            .map(|&(_, planes)| storage("sample rings", planes as u64 * ring_bytes, none))
            .collect();
        let masks = storage("mask arena", at.total as u64 * 4, none);
        // Distance planes: enough for the morphology pass that needs the most (the blocking
        // filter's inner closings run together, one plane each).
        let tm = &cfg.tmcsu;
        let plane = |r| Dilation::dist_words(r, w, h);
        let inner_words = [tm.close_previous_fg, tm.close_sd, tm.close_lspd]
            .iter()
            .filter(|&&r| r > 0)
            .map(|&r| plane(r))
            .sum();
        let dist_words = [
            inner_words,
            plane(tm.close_blocking),
            plane(cfg.damage.radius),
        ]
        .into_iter()
        .max()
        .unwrap_or(0);
        let dist = storage("distance planes", dist_words as u64 * 4, none);
        let counts = storage("counts", (COUNT_WORDS * 4) as u64, none);
        let args = storage(
            "indirect args",
            (MAX_INDIRECT * 12) as u64,
            wgpu::BufferUsages::INDIRECT,
        );
        let staging_bytes = (COUNT_WORDS * 4) as u64 + at.total as u64 * 4 + 3 * planes_bytes;
        let staging = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("staging"),
            size: staging_bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });

        let geo = [w, h, s4, s32];
        let uniform = |label: &str, data: &[u32]| {
            d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: words(data),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            })
        };
        let st = &self.stages;
        // Compulsory traffic of each pass: every buffer region it reads or writes, once.
        let (n, m) = ((w * h) as u64, ((w * h) as u64).div_ceil(8));
        let ring_n = cfg.tmcsu.buffer_size as u64;
        let footprint = |stage: &str, entry: &str| match (stage, entry) {
            ("gauss", _) => 3 * n + 5 * n,
            // I_k, I_{k−1} in; SD and five sharp masks out (see `early_subtraction`).
            ("pixel_masks", "main") => 10 * n + 6 * m,
            // I_k, B̃ in; five T_c out.
            ("pixel_masks", _) => 10 * n + 5 * m,
            ("frame_error", _) => 0,
            ("lspd", _) => 5 * m + m,
            // column_distance and row_cover: per dilation, where they are built.
            ("morphology", _) => 2 * m,
            // Per plane: image, blocking, old B in; sample out; the other samples in; B out.
            ("tmcsu_update", _) => n + m + n + n + (ring_n - 1) * n + n,
            // B in, coarse bins out; B in, coarse bins in (twice), medians out.
            ("median_smooth", "coarse") => 5 * n + 5 * n,
            ("median_smooth", _) => 5 * n + 10 * n + 5 * n,
            ("foreground", _) => 7 * m + 2 * m,
            _ => 0,
        };
        let pass = |label,
                    stage: &Stage,
                    entry: &str,
                    params: &wgpu::Buffer,
                    bufs: &[&wgpu::Buffer],
                    g: [u32; 3]| Pass {
            label,
            pipeline: stage.pipeline(entry).clone(),
            bind: stage.bind(d, &[&[params], bufs].concat()),
            groups: g,
            bytes: footprint(stage.def.name, entry),
        };
        let plane_groups = |z| [groups(s4, 8), groups(h, 8), z];
        let mask_groups = |z| [groups(s32, 8), groups(h, 8), z];

        let g = &cfg.gauss;
        let p = uniform(
            "gauss params",
            &[&geo[..], &[g.corner, g.edge, g.centre, 0]].concat(),
        );
        let gauss = [0, 1].map(|c| {
            pass(
                "gauss",
                &st.gauss,
                "main",
                &p,
                &[&rgb, &filtered[c]],
                [groups(s4, 8), groups(h.div_ceil(GAUSS_ROWS), 8), 1],
            )
        });

        let t = &cfg.tmcsu;
        // Without (0) and with (1) the subtraction.
        let pixel_masks_params = [0, 1].map(|subtract| {
            uniform(
                "pixel_masks params",
                &[
                    &geo[..],
                    &[0, subtract, mask_words, at.sd, at.sharp, at.temporal, 0, 0],
                    &[g.corner, g.edge, g.centre, 0],
                    &thresholds(&cfg.single_difference.thresholds),
                    &thresholds(&cfg.lspd.thresholds),
                    &thresholds(&t.thresholds),
                ]
                .concat(),
            )
        });
        // Done inside `main`, the subtraction adds only B̃ in and five T_c out.
        let early_subtraction = 5 * n + 5 * m;
        let pixel_masks = [0, 1].map(|subtract| {
            [0, 1].map(|c| Pass {
                bytes: footprint("pixel_masks", "main") + subtract as u64 * early_subtraction,
                ..pass(
                    "pixel_masks",
                    &st.pixel_masks,
                    "main",
                    &pixel_masks_params[subtract],
                    &[&filtered[c], &filtered[1 - c], &smoothed, &masks, &counts],
                    mask_groups(1),
                )
            })
        });
        let subtract_ddt = [0, 1].map(|c| {
            pass(
                "subtract_ddt",
                &st.pixel_masks,
                "subtract_ddt",
                &pixel_masks_params[0],
                &[&filtered[c], &filtered[1 - c], &smoothed, &masks, &counts],
                mask_groups(PLANES as u32),
            )
        });

        let frame_error_params = uniform("frame_error params", &vec![0u32; 8 + 4 * MAX_INDIRECT]);
        let frame_error = pass(
            "frame_error",
            &st.frame_error,
            "main",
            &frame_error_params,
            &[&counts, &args],
            [1, 1, 1],
        );

        let p = uniform(
            "lspd params",
            &[
                &geo[..],
                &[cfg.lspd.median_size, at.sharp, at.lspd, mask_words],
            ]
            .concat(),
        );
        let lspd = pass(
            "lspd",
            &st.lspd,
            "median_or",
            &p,
            &[&masks, &counts],
            mask_groups(1),
        );

        // Disc morphology: dilations are a column pass and a row pass, up to MORPH_JOBS
        // independent ones as z-jobs of the same two dispatches, each with its own distance
        // plane. Per job the column pass reads its inputs once and writes, reads and rewrites
        // its distance plane (4 or 8 bits a pixel); the row pass reads the plane twice and
        // writes, reads and rewrites its output.
        let s8 = w.div_ceil(8);
        // Sweep chunks: rows per column invocation, words per row invocation (see
        // `set_sweep_chunks`).
        let (chunk_rows, chunk_words) = self.sweep_chunks.unwrap_or(if self.cpu_adapter {
            (h, s32)
        } else {
            (COLUMN_CHUNK_ROWS, ROW_CHUNK_WORDS)
        });
        let (chunk_rows, chunk_words) = (chunk_rows.clamp(1, h), chunk_words.clamp(1, s32));
        let (chunks, row_chunks) = (h.div_ceil(chunk_rows), s32.div_ceil(chunk_words));
        let morph_params = |label: &str, jobs: &[[u32; 16]], tables: &[Vec<u32>]| {
            let mut job_words = vec![0u32; 16 * MORPH_JOBS];
            let mut table_words = vec![0u32; 128 * MORPH_JOBS];
            for (j, job) in jobs.iter().enumerate() {
                job_words[16 * j..16 * (j + 1)].copy_from_slice(job);
            }
            for (j, table) in tables.iter().enumerate() {
                table_words[128 * j..128 * j + table.len()].copy_from_slice(table);
            }
            uniform(
                label,
                &[
                    &[w, h, s8, s32, chunk_rows, chunk_words, 0, 0][..],
                    &job_words,
                    &table_words,
                ]
                .concat(),
            )
        };
        let dilations = |label: &'static str, column: &str, jobs: &[Dilation]| {
            assert!(
                (1..=MORPH_JOBS).contains(&jobs.len()),
                "{} jobs",
                jobs.len()
            );
            let mut words = Vec::new();
            let mut tables = Vec::new();
            let (mut next, mut col_bytes, mut row_bytes) = (0, 0, 0);
            for j in jobs {
                let dbits = Dilation::dist_bits(j.r);
                words.push([
                    j.r,
                    j.r + 1,
                    dbits,
                    s8 * dbits / 4,
                    next,
                    j.n_in,
                    j.invert_in as u32,
                    j.inputs[0],
                    j.inputs[1],
                    j.inputs[2],
                    j.out,
                    j.invert_out as u32,
                    j.count,
                    0,
                    0,
                    0,
                ]);
                tables.push(crate::cpu::morphology::disc_half_widths(j.r));
                next += Dilation::dist_words(j.r, w, h);
                let plane = n * dbits as u64 / 8;
                col_bytes += j.n_in as u64 * m + 3 * plane;
                row_bytes += 2 * plane + 3 * m;
            }
            assert!(next <= dist_words, "distance planes");
            let p = morph_params(label, &words, &tables);
            let z = jobs.len() as u32;
            let bufs = [&masks, &dist, &counts];
            vec![
                Pass {
                    bytes: col_bytes,
                    ..pass(
                        label,
                        &st.morphology,
                        column,
                        &p,
                        &bufs,
                        [groups(s8, 64), chunks, z],
                    )
                },
                Pass {
                    bytes: row_bytes,
                    ..pass(
                        label,
                        &st.morphology,
                        "row_cover",
                        &p,
                        &bufs,
                        [groups(h, 64), row_chunks, z],
                    )
                },
            ]
        };
        // close(X) = NOT dil(NOT dil(X)) per job (inputs, r, out), `out` holding the
        // intermediate dilation.
        let closing = |label, jobs: &[(&[u32], u32, u32)]| {
            let dil: Vec<Dilation> = jobs
                .iter()
                .map(|&(ins, r, out)| Dilation::new(ins, false, r, out, false))
                .collect();
            let ero: Vec<Dilation> = jobs
                .iter()
                .map(|&(_, r, out)| Dilation::new(&[out], true, r, out, true))
                .collect();
            let mut v = dilations(label, "column_distance", &dil);
            v.extend(dilations(label, "column_distance", &ero));
            v
        };
        // The inner closings (close₀ is the identity) run as jobs of the same four
        // dispatches, then the union's closing.
        let sources = [
            (at.fgt, t.close_previous_fg, at.tmp_m),
            (at.sd, t.close_sd, at.tmp_sd),
            (at.lspd, t.close_lspd, at.tmp_lspd),
        ];
        let inner: Vec<(&[u32], u32, u32)> = sources
            .iter()
            .filter(|s| s.1 > 0)
            .map(|(input, r, tmp)| (std::slice::from_ref(input), *r, *tmp))
            .collect();
        let union: Vec<u32> = sources
            .iter()
            .map(|&(input, r, tmp)| if r == 0 { input } else { tmp })
            .collect();
        let mut blocking = Vec::new();
        if !inner.is_empty() {
            blocking.extend(closing("blocking filter", &inner));
        }
        blocking.extend(closing(
            "blocking filter",
            &[(&union, t.close_blocking, at.blocking)],
        ));

        let tmcsu_params: Vec<wgpu::Buffer> = ring_groups
            .iter()
            .map(|&(first, _)| {
                uniform(
                    "tmcsu_update params",
                    &[
                        &geo[..],
                        &[
                            first as u32,
                            0,
                            0,
                            t.preservation,
                            at.blocking,
                            t.buffer_size,
                            0,
                            0,
                        ],
                    ]
                    .concat(),
                )
            })
            .collect();
        let tmcsu_update = [0, 1].map(|f| {
            ring_groups
                .iter()
                .enumerate()
                .map(|(i, &(_, planes))| Pass {
                    bytes: planes as u64 * footprint("tmcsu_update", "main"),
                    ..pass(
                        "tmcsu_update",
                        &st.tmcsu_update,
                        "main",
                        &tmcsu_params[i],
                        &[&filtered[f], &masks, &rings[i], &background, &counts],
                        plane_groups(planes as u32),
                    )
                })
                .collect::<Vec<_>>()
        });

        // Each invocation smooths a strip of 32 columns over a chunk of rows (see the shader).
        let ms = MedianGeometry::new(w, h, t.smoothing_window);
        let p = uniform(
            "median_smooth params",
            &[&geo[..], &[ms.strips, ms.chunk_rows, ms.lanes, 0]].concat(),
        );
        let median_smooth = ["coarse", "fine"].map(|entry| {
            pass(
                "median_smooth",
                &st.median_smooth,
                entry,
                &p,
                &[&background, &smoothed],
                [groups(ms.lanes, 16), 1, PLANES as u32],
            )
        });

        let p = uniform(
            "foreground params",
            &[
                &geo[..],
                &[
                    w * h,
                    t.overshoot_limit_percent,
                    mask_words,
                    at.lspd,
                    at.sd,
                    at.temporal,
                    at.fg,
                    at.fgt,
                ],
            ]
            .concat(),
        );
        let foreground = pass(
            "foreground",
            &st.foreground,
            "main",
            &p,
            &[&masks, &counts],
            mask_groups(1),
        );

        // damage = NOT open(close(median(FG))). The 3×3 median (the default) is computed on the
        // fly by the closing's first column pass; size 1 is the identity; larger windows keep
        // a median pass of their own (their loops would not fit the column pass's budget).
        let dm = &cfg.damage;
        let col = "column_distance";
        let mut damage = Vec::new();
        let (first_in, first_col) = match dm.median_size {
            1 => (at.fg, col),
            3 => (at.fg, "column_distance_median"),
            size => {
                // The shader's Job fields in0 (7), out_offset (10) and median_size (13).
                let mut job = [0u32; 16];
                (job[7], job[10], job[13]) = (at.fg, at.tmp_m, size);
                let p = morph_params("damage median params", &[job], &[]);
                damage.push(pass(
                    "damage",
                    &st.morphology,
                    "median",
                    &p,
                    &[&masks, &dist, &counts],
                    mask_groups(1),
                ));
                (at.tmp_m, col)
            }
        };
        let r = dm.radius;
        let (t_a, t_b) = (at.tmp_a, at.tmp_b);
        let opened = Dilation {
            count: COUNT_DAMAGE as u32,
            ..Dilation::new(&[t_a], false, r, at.damage, true)
        };
        for (column, job) in [
            (first_col, Dilation::new(&[first_in], false, r, t_a, false)),
            (col, Dilation::new(&[t_a], true, r, t_b, true)),
            (col, Dilation::new(&[t_b], true, r, t_a, true)),
            (col, opened),
        ] {
            damage.extend(dilations("damage", column, &[job]));
        }

        let net_motion = cfg.motion.enabled.then(|| {
            let mp = net_motion::MotionParams::new(&cfg.motion, width, height);
            let (pw, ph) = (
                w.div_ceil(net_motion::CELL as u32),
                h.div_ceil(net_motion::CELL as u32),
            );
            let ps32 = pw.div_ceil(32);
            let n = (2 * mp.rc + 1) as u32;
            let history = storage(
                "motion history",
                (2 * mask_words + 2 * ps32 * ph) as u64 * 4,
                none,
            );
            let score_bytes = 12 * (n * n) as u64;
            let scores = storage("motion scores", score_bytes + 8, none);
            let params = uniform(
                "net_motion params",
                &[
                    w,
                    h,
                    s32,
                    at.lspd,
                    pw,
                    ph,
                    ps32,
                    mp.rc as u32,
                    mp.pool_min,
                    mp.tie_permille,
                    mp.min_pixels,
                    cfg.motion.min_confidence,
                    0,
                    0,
                    MOTION_BAND_ROWS,
                    0,
                ],
            );
            let bufs = [&masks, &history, &scores, &counts];
            let lanes = n.div_ceil(16) * n * ph.div_ceil(MOTION_BAND_ROWS);
            let pooled = (ps32 * ph) as u64 * 4;
            // Compulsory traffic: LSPD_k in and its copy and pooled mask out; both pooled
            // masks in; the central quarter of both LSPD masks in.
            let motion_pass = |entry, groups, bytes| Pass {
                bytes,
                ..pass("net_motion", &st.net_motion, entry, &params, &bufs, groups)
            };
            let passes = [
                motion_pass("pool", [groups(ps32, 8), groups(ph, 8), 1], 2 * m + pooled),
                motion_pass("coarse", [groups(lanes, 64), 1, 1], 2 * pooled),
                motion_pass("refine", [1, 1, 1], m / 2),
            ];
            NetMotionPasses {
                params,
                scores,
                score_bytes,
                passes,
            }
        });

        Ok(Resources {
            width,
            height,
            s4,
            s32,
            plane_words,
            masks_at: at,
            rgb,
            filtered,
            background,
            smoothed,
            masks,
            counts,
            args,
            staging,
            pixel_masks_params,
            frame_error_params,
            tmcsu_params,
            device_bytes,
            gauss,
            pixel_masks,
            frame_error,
            lspd,
            blocking,
            tmcsu_update,
            median_smooth,
            subtract_ddt,
            foreground,
            damage,
            net_motion,
        })
    }
}

/// The planes of a packed plane buffer's bytes.
fn unpack_planes(bytes: &[u8], width: usize, height: usize, s4: u32) -> Vec<Plane> {
    let row_bytes = s4 as usize * 4;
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

impl Backend for GpuBackend {
    fn info(&self) -> BackendInfo {
        BackendInfo {
            backend: "gpu".into(),
            adapter: self.adapter.clone(),
        }
    }

    fn process(&mut self, frame: &RgbFrame, want: Want) -> Result<BackendFrame> {
        if self.res.is_none() {
            self.res = Some(self.allocate(frame.width, frame.height)?);
        }
        let res = self.res.as_ref().expect("allocated");
        let cfg = &self.config;
        let t = &cfg.tmcsu;
        let cur = self.cur;
        let has_previous = self.k > 0;
        let update = self.k.is_multiple_of(t.sampling as u64);

        // Uploads: the frame (rows padded to whole plane words), then the few per-frame
        // parameters.
        let row = 3 * frame.width;
        let padded = 12 * res.s4 as usize;
        if row == padded {
            self.queue.write_buffer(&res.rgb, 0, &frame.data);
        } else {
            let mut rgb = vec![0u8; padded * frame.height];
            for (dst, src) in rgb
                .chunks_exact_mut(padded)
                .zip(frame.data.chunks_exact(row))
            {
                dst[..row].copy_from_slice(src);
            }
            self.queue.write_buffer(&res.rgb, 0, &rgb);
        }
        // The subtraction joins pixel_masks unless this frame updates the background first.
        let subtract_early = !update;
        self.queue.write_buffer(
            &res.pixel_masks_params[subtract_early as usize],
            16,
            words(&[has_previous as u32]),
        );
        if update {
            let n = t.buffer_size as u64;
            let slot = (self.pushes % n) as u32;
            let len = (self.pushes + 1).min(n) as u32;
            for p in &res.tmcsu_params {
                self.queue.write_buffer(p, 20, words(&[slot, len]));
            }
        }
        let mut indirect: Vec<&Pass> = vec![&res.lspd];
        if let Some(nm) = &res.net_motion {
            self.queue
                .write_buffer(&nm.params, 48, words(&[cur as u32, has_previous as u32]));
            indirect.extend(&nm.passes);
        }
        if update || want.stages {
            indirect.extend(&res.blocking);
        }
        if update {
            indirect.extend(&res.tmcsu_update[cur]);
            indirect.extend(&res.median_smooth);
            indirect.push(&res.subtract_ddt[cur]);
        }
        indirect.push(&res.foreground);
        indirect.extend(&res.damage);
        let mut fe = vec![
            (frame.width * frame.height) as u32,
            cfg.frame_error.duplicate_motion_percent,
            has_previous as u32,
            update as u32,
            indirect.len() as u32,
            0,
            0,
            0,
        ];
        for p in &indirect {
            fe.extend([p.groups[0], p.groups[1], p.groups[2], 0]);
        }
        self.queue
            .write_buffer(&res.frame_error_params, 0, words(&fe));

        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.clear_buffer(&res.counts, 0, Some(COUNT_CLEARED_BYTES));
        if let Some(nm) = &res.net_motion {
            enc.clear_buffer(&nm.scores, 0, Some(nm.score_bytes));
        }
        let head = [
            &res.gauss[cur],
            &res.pixel_masks[subtract_early as usize][cur],
            &res.frame_error,
        ];
        // (pass, indirect slot); one compute pass per stage when profiling, else one in all.
        let all: Vec<(&Pass, Option<u64>)> = head
            .iter()
            .map(|p| (*p, None))
            .chain(
                indirect
                    .iter()
                    .enumerate()
                    .map(|(i, p)| (*p, Some(i as u64 * 12))),
            )
            .collect();
        let mut runs: Vec<&[(&Pass, Option<u64>)]> = Vec::new();
        match &self.profiler {
            Some(_) => {
                let mut rest = &all[..];
                while let Some(first) = rest.first() {
                    let len = rest
                        .iter()
                        .take_while(|(p, _)| p.label == first.0.label)
                        .count();
                    runs.push(&rest[..len]);
                    rest = &rest[len..];
                }
            }
            None => runs.push(&all[..]),
        }
        for (g, run) in runs.iter().enumerate() {
            let timestamp_writes =
                self.profiler
                    .as_ref()
                    .map(|p| wgpu::ComputePassTimestampWrites {
                        query_set: &p.queries,
                        beginning_of_pass_write_index: Some(2 * g as u32),
                        end_of_pass_write_index: Some(2 * g as u32 + 1),
                    });
            let mut cpass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(run[0].0.label),
                timestamp_writes,
            });
            for (p, slot) in run.iter() {
                cpass.set_pipeline(&p.pipeline);
                cpass.set_bind_group(0, &p.bind, &[]);
                match slot {
                    None => cpass.dispatch_workgroups(p.groups[0], p.groups[1], p.groups[2]),
                    Some(at) => cpass.dispatch_workgroups_indirect(&res.args, *at),
                }
            }
        }
        if let Some(p) = &self.profiler {
            let n = 2 * runs.len() as u32;
            enc.resolve_query_set(&p.queries, 0..n, &p.resolve, 0);
            enc.copy_buffer_to_buffer(&p.resolve, 0, &p.readback, 0, n as u64 * 8);
        }
        // Read back only what was asked for: counts, damage, FG; everything for stages.
        let count_bytes = (COUNT_WORDS * 4) as u64;
        let mask_bytes = (res.s32 * res.height as u32 * 4) as u64;
        let at = res.masks_at;
        let planes_bytes = PLANES as u64 * res.plane_words as u64 * 4;
        let arena_bytes = at.total as u64 * 4;
        enc.copy_buffer_to_buffer(&res.counts, 0, &res.staging, 0, count_bytes);
        if want.stages {
            enc.copy_buffer_to_buffer(&res.masks, 0, &res.staging, count_bytes, arena_bytes);
            let planes_at = count_bytes + arena_bytes;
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
            let mut copy = |word: u32| {
                let off = word as u64 * 4;
                enc.copy_buffer_to_buffer(
                    &res.masks,
                    off,
                    &res.staging,
                    count_bytes + off,
                    mask_bytes,
                );
            };
            copy(at.damage);
            if want.foreground {
                copy(at.fg);
            }
        }
        self.queue.submit([enc.finish()]);
        let slice = res.staging.slice(..);
        slice.map_async(wgpu::MapMode::Read, |_| {});
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(format!("waiting for the frame: {e}")))?;
        self.check_errors()?;
        let view = slice
            .get_mapped_range()
            .map_err(|e| Error::Gpu(format!("reading results back: {e}")))?;
        let counts: Vec<u32> = bytemuck::cast_slice(&view[..count_bytes as usize]).to_vec();
        let mask_at = |word: u32| {
            let start = (count_bytes + word as u64 * 4) as usize;
            let data: &[u32] = bytemuck::cast_slice(&view[start..start + mask_bytes as usize]);
            BitMask::from_words(res.width, res.height, data.to_vec())
        };
        let accepted = counts[COUNT_ACCEPT] == 1;
        let result = if !accepted {
            BackendFrame::Skipped {
                motion: counts[COUNT_SD] as u64,
            }
        } else {
            let stages = want.stages.then(|| {
                let planes_at = (count_bytes + arena_bytes) as usize;
                let plane_set = |i: usize| {
                    let s = planes_at + i * planes_bytes as usize;
                    unpack_planes(
                        &view[s..s + planes_bytes as usize],
                        res.width,
                        res.height,
                        res.s4,
                    )
                };
                StageImages {
                    filtered: plane_set(0),
                    lspd: mask_at(at.lspd),
                    single_difference: mask_at(at.sd),
                    blocking: mask_at(at.blocking),
                    background: plane_set(1),
                    smoothed: plane_set(2),
                    temporal: (0..PLANES as u32)
                        .map(|c| mask_at(at.temporal + c * res.s32 * res.height as u32))
                        .collect(),
                    temporal_foreground: mask_at(at.fgt),
                }
            });
            BackendFrame::Accepted(Box::new(Accepted {
                k: self.k,
                update,
                counts: Counts {
                    lspd: counts[COUNT_LSPD] as u64,
                    single_difference: counts[COUNT_SD] as u64,
                    foreground: counts[COUNT_FG] as u64,
                    damage: counts[COUNT_DAMAGE] as u64,
                    background_zero: std::array::from_fn(|c| counts[COUNT_BZERO + c] as u64),
                    temporal: std::array::from_fn(|c| counts[COUNT_TEMPORAL + c] as u64),
                    dropped: std::array::from_fn(|c| counts[COUNT_DROPPED + c] == 1),
                    temporal_foreground: counts[COUNT_FGT] as u64,
                },
                net_motion: if res.net_motion.is_some() {
                    let confidence = counts[COUNT_MOTION_CONFIDENCE];
                    NetMotion {
                        dx: counts[COUNT_MOTION_DX] as i32,
                        dy: counts[COUNT_MOTION_DY] as i32,
                        confidence: (confidence & 0xffff) as u16,
                        lost: confidence >> 16 == 1,
                    }
                } else {
                    NetMotion::LOST
                },
                damage: mask_at(at.damage),
                foreground: want.foreground.then(|| mask_at(at.fg)),
                stages,
            }))
        };
        drop(view);
        res.staging.unmap();
        let ran = if accepted { all.len() } else { head.len() };
        self.stats = FrameStats {
            dispatches: ran as u32,
            bytes: all[..ran].iter().map(|(p, _)| p.bytes).sum(),
            stage_ms: Vec::new(),
        };
        if let Some(p) = &self.profiler {
            let slice = p.readback.slice(..runs.len() as u64 * 16);
            slice.map_async(wgpu::MapMode::Read, |_| {});
            self.device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| Error::Gpu(format!("reading timestamps: {e}")))?;
            let view = slice
                .get_mapped_range()
                .map_err(|e| Error::Gpu(format!("reading timestamps: {e}")))?;
            let ticks: &[u64] = bytemuck::cast_slice(&view);
            for (g, run) in runs.iter().enumerate() {
                let ms = ticks[2 * g + 1].saturating_sub(ticks[2 * g]) as f64 * p.period_ns / 1e6;
                self.stats.stage_ms.push((run[0].0.label, ms));
            }
            drop(view);
            p.readback.unmap();
        }
        if accepted {
            self.k += 1;
            self.cur = 1 - cur;
            if update {
                self.pushes += 1;
            }
        }
        Ok(result)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every window fits llvmpipe's loop budget at the chunk heights used, for every frame
    /// height.
    #[test]
    fn median_smoothing_fits_the_llvmpipe_loop_budget() {
        for window in (1..=crate::config::MAX_SMOOTHING_WINDOW).step_by(2) {
            let most = MedianGeometry::max_chunk_rows(window);
            assert!(most <= 256, "rows are numbered in a u8");
            for h in [1, 2, 63, 64, 65, 127, 128, 129, 360, 720, 2160] {
                assert!(MedianGeometry::new(64, h, window).chunk_rows <= most);
            }
            let n = median_loop_iterations(window, most);
            assert!(n < 60_000, "window {window}: {n} loop iterations");
        }
    }
}
