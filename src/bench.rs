//! `nettear bench` and `cargo bench`: the full method's frame rate end to end and per stage,
//! GPU engine against the CPU reference, on synthetic clips held in memory.
//!
//! Generation is not timed; frame upload and the damage-mask download are (they are part of
//! real use). The scene is the demo's (sparse net, hovering start), so every stage works. After
//! a warm-up that passes the hover and fills the sample buffer (n·m frames), each run processes
//! the timed frames, streamed with up to [`DEPTH`] frames in flight ([`Backend::submit`] /
//! [`Backend::receive`], as [`crate::pipeline::Pipeline`] keeps them by default); fps is reported as
//! the median, min and max over runs. A separate profiled pass gives per-stage times (GPU
//! timestamp queries; wall clock per stage on the CPU), dispatches per frame and the bytes
//! the shaders read and write, averaged over whole m-frame update cycles.

use std::fmt;
use std::time::Instant;

use serde::Serialize;

use crate::config::Config;
use crate::contract::{Backend, Want};
use crate::cpu::CpuBackend;
use crate::error::{Error, Result};
use crate::frame::RgbFrame;
use crate::gpu::{context, GpuBackend, GpuContext};
use crate::synth::{NetStyle, SynthClip, SynthParams};

/// Frames in flight while timing: the pipeline's default.
pub const DEPTH: usize = crate::pipeline::DEFAULT_DEPTH;

/// What to measure.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// `"gpu"` and/or `"cpu"`.
    pub backends: Vec<String>,
    pub sizes: Vec<(usize, usize)>,
    /// Frames per run.
    pub frames: usize,
    /// Timed runs per backend and size.
    pub runs: usize,
    /// GPU adapter name filter.
    pub adapter: Option<String>,
    pub config: Config,
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self {
            backends: vec!["gpu".into(), "cpu".into()],
            sizes: vec![(640, 360), (1280, 720), (1920, 1080)],
            frames: 30,
            runs: 3,
            adapter: None,
            config: Config::default(),
        }
    }
}

/// One stage's time per frame.
#[derive(Clone, Debug, Serialize)]
pub struct StageTime {
    pub name: String,
    pub ms: f64,
}

/// One backend at one size.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    pub backend: String,
    pub adapter: Option<String>,
    pub width: usize,
    pub height: usize,
    pub frames: usize,
    /// Frames in flight while timing.
    pub depth: usize,
    pub fps_median: f64,
    pub fps_min: f64,
    pub fps_max: f64,
    pub ms_per_frame_median: f64,
    /// Device memory held by the GPU pipeline's buffers (GPU only).
    pub device_bytes: Option<u64>,
    /// Dispatches per frame over whole update cycles (GPU only).
    pub dispatches_per_frame: Option<f64>,
    /// Bytes read plus written by the shaders per pixel per frame (GPU only).
    pub bytes_per_pixel_per_frame: Option<f64>,
    pub stages: Vec<StageTime>,
}

impl BenchResult {
    /// A result from the fps of each run; the GPU-only fields are left empty.
    fn from_runs(
        backend: &str,
        adapter: Option<String>,
        (width, height): (usize, usize),
        (frames, depth): (usize, usize),
        fps: &mut [f64],
        stages: Vec<StageTime>,
    ) -> Self {
        let fps_median = median(fps);
        Self {
            backend: backend.into(),
            adapter,
            width,
            height,
            frames,
            depth,
            fps_median,
            fps_min: fps[0],
            fps_max: fps[fps.len() - 1],
            ms_per_frame_median: 1e3 / fps_median,
            device_bytes: None,
            dispatches_per_frame: None,
            bytes_per_pixel_per_frame: None,
            stages,
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    pub results: Vec<BenchResult>,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Adds a stage's time to a running per-stage table, keeping first-seen order.
fn add_stage(table: &mut Vec<StageTime>, name: &str, ms: f64) {
    match table.iter_mut().find(|s| s.name == name) {
        Some(s) => s.ms += ms,
        None => table.push(StageTime {
            name: name.into(),
            ms,
        }),
    }
}

/// The clip of one size (not timed): the demo's scene (sparse net, hovering start), in which
/// every stage works, the TMCSU background included. The first `warm_up` frames (the hover
/// and the start of the pan) warm the model up; the `frames` after them are timed.
fn clip(
    width: usize,
    height: usize,
    warm_up: usize,
    frames: usize,
) -> (Vec<RgbFrame>, Vec<RgbFrame>) {
    let params = |frames| SynthParams {
        frames,
        width,
        height,
        seed: 1,
        dup_rate: 0.0,
        net: NetStyle::Sparse,
        hover: true,
        ..Default::default()
    };
    // Never time the hover: its near-still frames would be skipped and flatter the rate.
    let warm_up = warm_up.max(SynthClip::new(params(1)).settle_frames());
    let clip = SynthClip::new(params(warm_up + frames));
    let mut all: Vec<RgbFrame> = clip.iter().map(|(f, _)| f).collect();
    let timed = all.split_off(warm_up);
    (all, timed)
}

/// Times `runs` passes over `frames` after the warm-up frames, `depth` frames in flight;
/// returns fps per run.
fn time_runs(
    backend: &mut dyn Backend,
    depth: usize,
    warm: &[RgbFrame],
    frames: &[RgbFrame],
    runs: usize,
) -> Result<Vec<f64>> {
    stream(backend, depth, warm)?;
    let mut fps = Vec::new();
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        stream(backend, depth, frames)?;
        fps.push(frames.len() as f64 / t.elapsed().as_secs_f64());
    }
    Ok(fps)
}

/// Runs `frames` through `backend` with up to `depth` in flight, every result received.
fn stream(backend: &mut dyn Backend, depth: usize, frames: &[RgbFrame]) -> Result<()> {
    for f in frames {
        if backend.in_flight() >= depth.max(1) {
            backend.receive()?;
        }
        backend.submit(f, Want::default())?;
    }
    while backend.in_flight() > 0 {
        backend.receive()?;
    }
    Ok(())
}

/// Frames of the profiled pass: whole update cycles, at least one.
fn cycle_frames(frames: &[RgbFrame], m: usize) -> &[RgbFrame] {
    let n = (frames.len() / m * m).max(m.min(frames.len()));
    &frames[..n]
}

/// Runs the benchmark; `progress` hears what is being measured.
pub fn run(opts: &BenchOptions, progress: &mut dyn FnMut(&str)) -> Result<BenchReport> {
    opts.config.validate()?;
    let m = opts.config.tmcsu.sampling as usize;
    let warm_up = m * opts.config.tmcsu.buffer_size as usize;
    let gpu = if opts.backends.iter().any(|b| b == "gpu") {
        Some(GpuContext::new(opts.adapter.as_deref())?)
    } else {
        None
    };
    let mut results = Vec::new();
    for &(width, height) in &opts.sizes {
        if width == 0 || height == 0 {
            return Err(Error::Input(format!(
                "bench size {width}x{height} is empty"
            )));
        }
        progress(&format!("generating {width}x{height} clip"));
        // Enough warm-up to fill the sample buffer (n·m frames) and to pass the hover.
        let (warm, frames) = clip(width, height, warm_up, opts.frames.max(1));
        let pixels = (width * height) as f64;
        for backend in &opts.backends {
            progress(&format!("{backend} {width}x{height}"));
            let mut stages = Vec::new();
            let profiled = cycle_frames(&frames, m);
            let n = profiled.len() as f64;
            let result = match backend.as_str() {
                "gpu" => {
                    let ctx = gpu.as_ref().expect("opened above");
                    let adapter = Some(context::describe(&ctx.info));
                    let mut engine =
                        GpuBackend::new(&ctx.device, &ctx.queue, &opts.config, adapter.clone())?;
                    let mut fps = time_runs(&mut engine, DEPTH, &warm, &frames, opts.runs)?;
                    // Profiled one frame at a time (the engine waits for each).
                    let timed = engine.set_profiling(true);
                    let (mut dispatches, mut bytes) = (0u64, 0u64);
                    for f in profiled {
                        engine.process(f, Want::default())?;
                        let s = engine.last_stats();
                        dispatches += s.dispatches as u64;
                        bytes += s.bytes;
                        for (name, ms) in &s.stage_ms {
                            add_stage(&mut stages, name, ms / n);
                        }
                    }
                    if !timed {
                        progress("adapter offers no timestamp queries: no per-stage GPU times");
                    }
                    BenchResult {
                        device_bytes: Some(engine.device_bytes()),
                        dispatches_per_frame: Some(dispatches as f64 / n),
                        bytes_per_pixel_per_frame: Some(bytes as f64 / n / pixels),
                        ..BenchResult::from_runs(
                            "gpu",
                            adapter,
                            (width, height),
                            (frames.len(), DEPTH),
                            &mut fps,
                            stages,
                        )
                    }
                }
                "cpu" => {
                    let mut engine = CpuBackend::new(&opts.config);
                    let mut fps = time_runs(&mut engine, DEPTH, &warm, &frames, opts.runs)?;
                    engine.set_profiling(true);
                    for f in profiled {
                        engine.process(f, Want::default())?;
                        for (name, ms) in engine.stage_ms() {
                            add_stage(&mut stages, name, ms / n);
                        }
                    }
                    BenchResult::from_runs(
                        "cpu",
                        None,
                        (width, height),
                        (frames.len(), DEPTH),
                        &mut fps,
                        stages,
                    )
                }
                other => {
                    return Err(Error::Input(format!(
                        "unknown bench backend {other:?} (use gpu, cpu)"
                    )))
                }
            };
            results.push(result);
        }
    }
    Ok(BenchReport { results })
}

impl fmt::Display for BenchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for r in &self.results {
            writeln!(
                f,
                "{} {}x{}{}: {:.2} fps median (min {:.2}, max {:.2}), {:.1} ms/frame, {} in flight",
                r.backend,
                r.width,
                r.height,
                r.adapter
                    .as_deref()
                    .map(|a| format!(" on {a}"))
                    .unwrap_or_default(),
                r.fps_median,
                r.fps_min,
                r.fps_max,
                r.ms_per_frame_median,
                r.depth
            )?;
            if let (Some(b), Some(d), Some(t)) = (
                r.device_bytes,
                r.dispatches_per_frame,
                r.bytes_per_pixel_per_frame,
            ) {
                writeln!(
                    f,
                    "  device memory {:.1} MiB, {d:.1} dispatches/frame, {t:.1} bytes/pixel/frame",
                    b as f64 / (1 << 20) as f64
                )?;
            }
            let total: f64 = r.stages.iter().map(|s| s.ms).sum();
            for s in &r.stages {
                writeln!(
                    f,
                    "  {:<18} {:>9.2} ms  {:>5.1} %",
                    s.name,
                    s.ms,
                    100.0 * s.ms / total.max(1e-9)
                )?;
            }
            if !r.stages.is_empty() {
                writeln!(f, "  {:<18} {:>9.2} ms (profiled pass)", "sum", total)?;
            }
        }
        // The GPU engine against the CPU reference, size by size, from this same run.
        for g in self.results.iter().filter(|r| r.backend == "gpu") {
            if let Some(c) = self
                .results
                .iter()
                .find(|c| c.backend == "cpu" && (c.width, c.height) == (g.width, g.height))
            {
                writeln!(
                    f,
                    "gpu/cpu at {}x{}: {:.2}x",
                    g.width,
                    g.height,
                    g.fps_median / c.fps_median
                )?;
            }
        }
        Ok(())
    }
}

/// Parses `640x360,1280x720`.
pub fn parse_sizes(text: &str) -> Result<Vec<(usize, usize)>> {
    text.split(',')
        .map(|s| {
            let (w, h) = s
                .trim()
                .split_once(['x', 'X'])
                .ok_or_else(|| Error::Input(format!("size {s:?} is not WxH")))?;
            let parse = |v: &str| {
                v.parse::<usize>()
                    .map_err(|_| Error::Input(format!("size {s:?} is not WxH")))
            };
            Ok((parse(w)?, parse(h)?))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_reject() {
        assert_eq!(
            parse_sizes("640x360, 8X2").unwrap(),
            vec![(640, 360), (8, 2)]
        );
        assert!(parse_sizes("640").is_err());
        assert!(parse_sizes("ax3").is_err());
    }

    #[test]
    fn cpu_bench_reports_every_stage_and_sane_rates() {
        let opts = BenchOptions {
            backends: vec!["cpu".into()],
            sizes: vec![(64, 48)],
            frames: 10,
            runs: 2,
            ..Default::default()
        };
        let report = run(&opts, &mut |_| {}).unwrap();
        let r = &report.results[0];
        assert_eq!((r.width, r.height, r.frames), (64, 48, 10));
        assert!(r.fps_min <= r.fps_median && r.fps_median <= r.fps_max && r.fps_min > 0.0);
        let names: Vec<&str> = r.stages.iter().map(|s| s.name.as_str()).collect();
        for stage in [
            "colour",
            "gauss",
            "lspd",
            "tmcsu_update",
            "median_smooth",
            "damage",
        ] {
            assert!(names.contains(&stage), "{stage} in {names:?}");
        }
        let json = serde_json::to_value(&report).unwrap();
        assert!(json["results"][0]["fps_median"].as_f64().unwrap() > 0.0);
    }
}
