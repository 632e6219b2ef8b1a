//! `nettear bench` and `cargo bench`: the full method's frame rate end to end and per stage,
//! GPU engine against the CPU reference, on synthetic clips held in memory or the frames of a
//! folder or video loaded into memory first (`--input`).
//!
//! Beside the engine alone: the detect job on the same frames ([`EndToEnd`], `--end-to-end`,
//! on with `--input`: no images and `damage,overlay`, decoding included with `--input`), and
//! several pipelines at once on one device ([`StreamsResult`], `--streams 1,2,4`: aggregate
//! and per-stream fps, device memory per stream).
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
use std::path::PathBuf;
use std::time::Instant;

use serde::Serialize;

use crate::config::Config;
use crate::contract::{Backend, Want};
use crate::cpu::CpuBackend;
use crate::detect::{detect, DetectOptions};
use crate::error::{Error, Result};
use crate::frame::RgbFrame;
use crate::gpu::{context, GpuBackend, GpuContext};
use crate::io::{Input, Save, Source};
use crate::select::{BackendChoice, Engines};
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
    /// Frames from this folder or video instead of the synthetic clip (`--input`): its
    /// first n·m + `frames` frames are loaded into memory first; `sizes` is then unused.
    pub input: Option<PathBuf>,
    /// Pipelines run at once on one device for the streams table (`--streams 1,2,4`);
    /// empty for none.
    pub streams: Vec<usize>,
    /// Also time the detect job on the same frames ([`EndToEnd`]).
    pub end_to_end: bool,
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
            input: None,
            streams: Vec::new(),
            end_to_end: false,
        }
    }
}

/// The detect job against the engine alone on the same frames, same run: the in-memory
/// pass (a fresh engine over every frame, as detect runs it) and `detect` with no images
/// and with `damage,overlay` (from the input, decoding included, with `--input`; from memory
/// otherwise); fps medians over the runs, setup not timed.
#[derive(Clone, Debug, Serialize)]
pub struct EndToEnd {
    pub backend: String,
    pub width: usize,
    pub height: usize,
    pub frames: usize,
    /// Where detect read the frames: the input, or memory.
    pub source: String,
    pub memory_fps: f64,
    pub detect_none_fps: f64,
    pub detect_images_fps: f64,
}

/// Several pipelines at once on one device, each over the same frames in its own thread.
#[derive(Clone, Debug, Serialize)]
pub struct StreamsResult {
    pub backend: String,
    pub width: usize,
    pub height: usize,
    pub streams: usize,
    pub frames_per_stream: usize,
    /// All streams' frames over the wall time, median over the runs.
    pub aggregate_fps: f64,
    /// Each stream's own rate, median over streams and runs.
    pub per_stream_fps: f64,
    /// Device memory of one stream's buffers (GPU only).
    pub device_bytes_per_stream: Option<u64>,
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
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub end_to_end: Vec<EndToEnd>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub streams: Vec<StreamsResult>,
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
    let (mut end_to_end, mut streams) = (Vec::new(), Vec::new());
    let sizes = match &opts.input {
        Some(_) => vec![(0, 0)], // the input's
        None => opts.sizes.clone(),
    };
    for (width, height) in sizes {
        let (warm, frames) = match &opts.input {
            Some(path) => {
                progress(&format!("loading {}", path.display()));
                load(path, warm_up, opts.frames.max(1))?
            }
            None => {
                if width == 0 || height == 0 {
                    return Err(Error::Input(format!(
                        "bench size {width}x{height} is empty"
                    )));
                }
                progress(&format!("generating {width}x{height} clip"));
                // Enough warm-up to fill the sample buffer (n·m frames) and to pass the hover.
                clip(width, height, warm_up, opts.frames.max(1))
            }
        };
        let (width, height) = (frames[0].width, frames[0].height);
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
            let all: Vec<RgbFrame> = warm.iter().chain(&frames).cloned().collect();
            if opts.end_to_end {
                progress(&format!("{backend} {width}x{height}: detect end to end"));
                end_to_end.push(time_end_to_end(opts, backend, &all)?);
            }
            for &n in &opts.streams {
                progress(&format!("{backend} {width}x{height}: {n} streams"));
                streams.push(time_streams(opts, backend, (&warm, &frames), n)?);
            }
        }
    }
    Ok(BenchReport {
        results,
        end_to_end,
        streams,
    })
}

/// The first `warm_up + frames` frames of a folder or video, in memory: the first
/// `warm_up` warm the engine up where there are more than that, the rest are timed.
fn load(
    path: &std::path::Path,
    warm_up: usize,
    frames: usize,
) -> Result<(Vec<RgbFrame>, Vec<RgbFrame>)> {
    let source = Source::open(&Input::Path(path.to_path_buf()))?.limit((warm_up + frames) as u64);
    let mut all = source
        .map(|f| f.map(|f| f.frame))
        .collect::<Result<Vec<_>>>()?;
    if all.is_empty() {
        return Err(Error::Input(format!("{} has no frames", path.display())));
    }
    let warm = if all.len() > warm_up { warm_up } else { 0 };
    let timed = all.split_off(warm);
    Ok((all, timed))
}

fn choice(backend: &str) -> Result<BackendChoice> {
    match backend {
        "gpu" => Ok(BackendChoice::Gpu),
        "cpu" => Ok(BackendChoice::Cpu),
        other => Err(Error::Input(format!(
            "unknown bench backend {other:?} (use gpu, cpu)"
        ))),
    }
}

/// One pass over `frames` on a fresh engine, [`DEPTH`] frames in flight: fps.
fn time_pass(backend: &mut dyn Backend, frames: &[RgbFrame]) -> Result<f64> {
    let t = Instant::now();
    stream(backend, DEPTH, frames)?;
    Ok(frames.len() as f64 / t.elapsed().as_secs_f64())
}

/// [`EndToEnd`] for one backend.
fn time_end_to_end(opts: &BenchOptions, backend: &str, frames: &[RgbFrame]) -> Result<EndToEnd> {
    let choice = choice(backend)?;
    let adapter = opts
        .adapter
        .as_deref()
        .filter(|_| choice == BackendChoice::Gpu);
    let engines = Engines::open(choice, adapter, &opts.config)?;
    let dir = std::env::temp_dir().join(format!("nettear-bench-{}", std::process::id()));
    let (mut memory, mut none, mut images) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..opts.runs.max(1) {
        let mut engine = engines.backend(&opts.config)?.backend;
        memory.push(time_pass(engine.as_mut(), frames)?);
        drop(engine);
        for (save, fps) in [(Save::NONE, &mut none), (Save::default(), &mut images)] {
            let source = match &opts.input {
                Some(path) => Source::open(&Input::Path(path.clone()))?.limit(frames.len() as u64),
                None => {
                    let owned = frames.to_vec();
                    Source::from_frames(owned.into_iter().map(Ok), None, "frames in memory")
                }
            };
            let run = DetectOptions {
                config: opts.config,
                save,
                backend: choice,
                adapter: adapter.map(str::to_string),
                ..DetectOptions::new(&dir)
            };
            fps.push(detect(source, &run, &mut |_| {})?.timing.fps);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(EndToEnd {
        backend: backend.into(),
        width: frames[0].width,
        height: frames[0].height,
        frames: frames.len(),
        source: opts
            .input
            .as_ref()
            .map_or_else(|| "memory".into(), |p| p.display().to_string()),
        memory_fps: median(&mut memory),
        detect_none_fps: median(&mut none),
        detect_images_fps: median(&mut images),
    })
}

/// One stream's engine on the shared device, warmed up on `warm`, with its device memory
/// (GPU; its buffers are made at the first frame).
fn stream_engine(
    engines: &Engines,
    choice: BackendChoice,
    config: &Config,
    warm: &[RgbFrame],
) -> Result<(Box<dyn Backend>, Option<u64>)> {
    match (choice, engines.gpu()) {
        (BackendChoice::Gpu, Some(ctx)) => {
            let mut engine = GpuBackend::new(&ctx.device, &ctx.queue, config, None)?;
            stream(&mut engine, DEPTH, warm)?;
            let bytes = engine.device_bytes();
            Ok((Box::new(engine), Some(bytes)))
        }
        _ => {
            let mut engine = CpuBackend::new(config);
            stream(&mut engine, DEPTH, warm)?;
            Ok((Box::new(engine), None))
        }
    }
}

/// [`StreamsResult`] for `n` pipelines at once, each on its own engine (all on one device),
/// `runs` times: each engine is warmed up on `warm`, untimed, then every stream times
/// `frames` from the same start.
fn time_streams(
    opts: &BenchOptions,
    backend: &str,
    (warm, frames): (&[RgbFrame], &[RgbFrame]),
    n: usize,
) -> Result<StreamsResult> {
    let choice = choice(backend)?;
    let adapter = opts
        .adapter
        .as_deref()
        .filter(|_| choice == BackendChoice::Gpu);
    let engines = Engines::open(choice, adapter, &opts.config)?;
    let (mut aggregate, mut each) = (Vec::new(), Vec::new());
    let mut device_bytes = None;
    for _ in 0..opts.runs.max(1) {
        let start = std::sync::Barrier::new(n.max(1));
        type Timed = Result<(Instant, Instant, Option<u64>)>;
        let timed: Vec<Timed> = std::thread::scope(|scope| {
            let threads: Vec<_> = (0..n.max(1))
                .map(|_| {
                    scope.spawn(|| -> Timed {
                        let made = stream_engine(&engines, choice, &opts.config, warm);
                        start.wait(); // every engine set up and warm before any clock starts
                        let (mut engine, bytes) = made?;
                        let t = Instant::now();
                        stream(engine.as_mut(), DEPTH, frames)?;
                        Ok((t, Instant::now(), bytes))
                    })
                })
                .collect();
            threads
                .into_iter()
                .map(|t| {
                    t.join()
                        .unwrap_or_else(|_| Err(Error::Gpu("a stream panicked".into())))
                })
                .collect()
        });
        let (mut first, mut last) = (None::<Instant>, None::<Instant>);
        for r in timed {
            let (t0, t1, bytes) = r?;
            each.push(frames.len() as f64 / (t1 - t0).as_secs_f64());
            first = Some(first.map_or(t0, |f| f.min(t0)));
            last = Some(last.map_or(t1, |l| l.max(t1)));
            device_bytes = device_bytes.or(bytes);
        }
        let wall = (last.expect("a stream") - first.expect("a stream")).as_secs_f64();
        aggregate.push((n.max(1) * frames.len()) as f64 / wall);
    }
    Ok(StreamsResult {
        backend: backend.into(),
        width: frames[0].width,
        height: frames[0].height,
        streams: n,
        frames_per_stream: frames.len(),
        aggregate_fps: median(&mut aggregate),
        per_stream_fps: median(&mut each),
        device_bytes_per_stream: device_bytes,
    })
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
        // Side by side: the engine alone and the detect job on the same frames.
        for e in &self.end_to_end {
            writeln!(
                f,
                "{} {}x{}, {} frames: in memory {:.2} fps | detect --save none {:.2} fps \
                 ({:.2}x) | detect --save damage,overlay {:.2} fps ({:.2}x); detect read {}",
                e.backend,
                e.width,
                e.height,
                e.frames,
                e.memory_fps,
                e.detect_none_fps,
                e.detect_none_fps / e.memory_fps,
                e.detect_images_fps,
                e.detect_images_fps / e.memory_fps,
                e.source
            )?;
        }
        for s in &self.streams {
            let one = self.streams.iter().find(|o| {
                (o.backend.as_str(), o.width, o.height, o.streams)
                    == (s.backend.as_str(), s.width, s.height, 1)
            });
            writeln!(
                f,
                "{} {}x{}, {} streams: {:.2} fps aggregate{}, {:.2} fps per stream{}",
                s.backend,
                s.width,
                s.height,
                s.streams,
                s.aggregate_fps,
                one.map(|o| format!(" ({:.2}x one stream)", s.aggregate_fps / o.aggregate_fps))
                    .unwrap_or_default(),
                s.per_stream_fps,
                s.device_bytes_per_stream
                    .map(|b| format!(
                        ", {:.1} MiB device memory per stream",
                        b as f64 / (1 << 20) as f64
                    ))
                    .unwrap_or_default()
            )?;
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

    #[test]
    fn input_frames_streams_and_the_detect_job_side_by_side() {
        let dir = std::env::temp_dir().join(format!("nettear-bench-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (warm, timed) = clip(64, 48, 0, 6);
        for (i, f) in warm.iter().chain(&timed).enumerate() {
            crate::io::output::write_rgb_png(&dir.join(format!("{i:03}.png")), f).unwrap();
        }
        let loaded = warm.len() + timed.len();
        let opts = BenchOptions {
            backends: vec!["cpu".into()],
            frames: 4,
            runs: 1,
            input: Some(dir.clone()),
            streams: vec![1, 2],
            end_to_end: true,
            ..Default::default()
        };
        let report = run(&opts, &mut |_| {}).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let r = &report.results[0];
        // At most n·m = 50 frames of warm-up and 4 timed are loaded; with no more than the
        // warm-up, all of them are timed.
        let used = loaded.min(54);
        let timed = if used > 50 { used - 50 } else { used };
        assert_eq!((r.width, r.height, r.frames), (64, 48, timed));
        let e = &report.end_to_end[0];
        assert_eq!(e.frames, used);
        assert!(e.memory_fps > 0.0 && e.detect_none_fps > 0.0 && e.detect_images_fps > 0.0);
        assert_eq!(e.source, dir.display().to_string());
        let counts: Vec<usize> = report.streams.iter().map(|s| s.streams).collect();
        assert_eq!(counts, [1, 2]);
        for s in &report.streams {
            assert!(s.aggregate_fps > 0.0 && s.per_stream_fps > 0.0, "{s:?}");
        }
        let text = report.to_string();
        assert!(
            text.contains("detect --save none") && text.contains("2 streams"),
            "{text}"
        );
    }
}
