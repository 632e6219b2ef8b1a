//! The detect job: frames in, results out. Used by `nettear detect`, `nettear demo` and tests.
//!
//! [`detect`] builds the engine ([`Engines`]), runs every frame of a [`Source`] through the
//! [`Pipeline`], writes each frame's results in input order ([`OutputDir`]) and reports
//! progress. It is a pipeline of threads joined by bounded channels, so that decoding,
//! the engine and writing overlap and memory stays bounded (back-pressure on the reader):
//! the source is read on a thread of its own (`read_ahead`, one frame ahead); the calling
//! thread keeps up to [`Pipeline::depth`] frames (3) on the engine with
//! [`Pipeline::submit`] / [`Pipeline::next_result`], so that the upload of the next frame
//! and the readback of the last overlap the device's work (a result is taken when the engine
//! is full or no input is ready), and computes regions and confirmation; the writer thread
//! encodes the images (PNG) and appends the logs ([`WRITE_QUEUE`] results queued), in input
//! order, with `write_frame`'s all-or-nothing guarantee per frame. The outputs are the same
//! bit for bit as one frame at a time (`tests/jobs.rs`). If the input fails midway (an
//! unreadable file, a truncated stream), the frames before it keep their files,
//! `summary.json` records the error, and the error is returned. [`detect_many`] runs several
//! inputs as independent pipelines on one GPU device and queue, one thread each, into one
//! subfolder of OUT per input. [`demo`] does the same on a synthetic clip generated in memory
//! and scores it.
//!
//! With [`DetectOptions::realtime`] (`--realtime`, for pipes and live sources), the reader
//! never waits for the engine: it keeps only the newest frame read, and a frame replaced
//! before the engine took it is dropped; [`REALTIME_DEPTH`] frames go on the engine, so
//! that at most 3 are held at once. A dropped frame is recorded as
//! `{"frame":N,"dropped":true}` in `regions.jsonl` and counted in `summary.json`
//! (`dropped`); `indicators.csv` gains
//! `latency_ms` (arrival to result) and `summary.json` its mean and maximum and the most
//! frames held at once. A writer that falls behind fills its queue and then holds the
//! engine, which drops frames at the reader in turn. Without it nothing is dropped.
//!
//! Before anything in OUT is touched, [`detect`] refuses an input that overlaps OUT (the
//! cleanup of an earlier run would delete it) and another run writing OUT (the lock). While
//! it runs, SIGINT and SIGTERM stop it between frames: the frames on the engine are finished
//! and written, a frame still being read is dropped whole (frames are read on a thread of
//! their own, so a read waiting for input does not hold the run); `summary.json` records the frames
//! done with `"error": "interrupted"` and [`Error::Interrupted`] is returned (exit 130 / 143).
//! A second signal ends the process at once, which leaves the files as SIGKILL does. With
//! `--backend auto`, a first frame that the GPU engine refuses (too large for its buffer
//! limits) runs on the CPU reference instead, with the reason as the fallback notice.

use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{channel, sync_channel, Receiver, RecvTimeoutError, SyncSender};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::config::Config;
use crate::contract::BackendInfo;
use crate::coverage::CoverageSummary;
use crate::error::{Error, Result};
use crate::eval::{evaluate_dirs, evaluate_sites, EvalReport, SiteReport};
use crate::io::output::{remove_frame_pngs, write_mask_png, write_summary, Columns, OutputLock};
use crate::io::{Input, InputFrame, OutputDir, Save, Source};
use crate::pipeline::{FrameResult, Pipeline};
use crate::select::{BackendChoice, Engines};
use crate::sites::Site;
use crate::synth::{SynthClip, SynthParams};

/// Results queued for the writer thread: enough to ride out a slow PNG, few enough that
/// memory stays bounded (each holds its input frame for the overlay).
pub const WRITE_QUEUE: usize = 4;

/// Everything a detect run needs besides its frames.
#[derive(Clone, Debug, PartialEq)]
pub struct DetectOptions {
    /// The output folder OUT.
    pub out: PathBuf,
    pub config: Config,
    pub save: Save,
    pub backend: BackendChoice,
    /// GPU adapter name (substring), for `Gpu`/`Auto`.
    pub adapter: Option<String>,
    /// Keep up with a live source: process the newest frame, drop what cannot be kept up
    /// with (module docs).
    pub realtime: bool,
}

impl DetectOptions {
    /// METHOD.md defaults, `damage,overlay` images, automatic backend, nothing dropped.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            out: out.into(),
            config: Config::default(),
            save: Save::default(),
            backend: BackendChoice::Auto,
            adapter: None,
            realtime: false,
        }
    }
}

/// What [`detect`] tells its caller while it runs.
#[derive(Clone, Copy, Debug)]
pub enum Progress<'a> {
    /// The engine is settled: sent once the first frame has been processed, so that
    /// `fallback` also covers a first frame the GPU refused; `total` is the number of frames,
    /// if known; `fallback` says why `Auto` runs on the CPU.
    Started {
        backend: &'a BackendInfo,
        fallback: Option<&'a str>,
        total: Option<u64>,
    },
    /// One input frame is done and its files are written.
    Frame(&'a FrameResult),
}

/// Wall-clock times of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Timing {
    /// Setting up the engine (GPU device and shaders), before the first frame.
    pub setup_seconds: f64,
    /// Processing every frame, reading and writing included.
    pub seconds: f64,
    /// Input frames per second (dropped ones included).
    pub fps: f64,
    /// The process's peak resident memory so far (MiB; Linux `VmHWM`), shared by every
    /// input of a multi-input run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_rss_mib: Option<f64>,
}

/// `--realtime`: how far behind the source the results came.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Latency {
    /// From a frame's arrival (read from its source) to its result, over processed frames.
    pub mean_ms: f64,
    pub max_ms: f64,
    /// The most frames held at once: taken by the engine and not yet resulted, plus the one
    /// waiting as the newest.
    pub max_in_flight: u64,
}

/// The outcome of a run, as written to `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// What was read (folder, video, stdin, synthetic clip).
    pub input: String,
    /// Frame size, once the first frame is read.
    pub width: Option<usize>,
    pub height: Option<usize>,
    /// Input frames processed (accepted + skipped), in order from the first; with
    /// `--realtime`, dropped frames are not among them.
    pub frames_read: u64,
    /// Duplicates skipped (METHOD.md step 11).
    pub skipped: u64,
    pub accepted: u64,
    /// Accepted frames with at least one damage region.
    pub frames_with_damage: u64,
    /// Damage regions over all frames.
    pub regions: u64,
    /// `--realtime`: input frames dropped to keep up.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dropped: Option<u64>,
    /// `--realtime`: latency from arrival to result.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub latency: Option<Latency>,
    /// Confirmed sites (`sites.json`), with `confirm.enabled`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sites: Option<u64>,
    /// The pass's coverage of the net (`coverage.png`), with `assess.enabled`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coverage: Option<CoverageSummary>,
    pub config: Config,
    pub backend: BackendInfo,
    /// Why `--backend auto` runs on the CPU, when it does.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fallback: Option<String>,
    /// The process id in a stale lock file of OUT (a run that was killed) that this run took
    /// over.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stale_lock: Option<String>,
    pub save: Save,
    pub timing: Timing,
    /// False while running, or when the run stopped on an error: only a `true` here means
    /// every input frame has its results.
    pub finished: bool,
    /// Why the run stopped early: the error, or `"interrupted"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The signal that interrupted the run (`"SIGINT"`, `"SIGTERM"`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub signal: Option<String>,
}

/// What the writer thread counts: the frames whose files are written.
#[derive(Debug, Default)]
struct Tally {
    size: Option<(usize, usize)>,
    frames_read: u64,
    skipped: u64,
    accepted: u64,
    frames_with_damage: u64,
    regions: u64,
    dropped: u64,
    /// How often each smoothed mesh pitch (1/16 px) was seen over the accepted frames: the
    /// coverage's openings are counted at their median (bounded by the distinct values, not
    /// the clip's length).
    pitches: BTreeMap<u32, u64>,
    latency_sum_ms: f64,
    latency_max_ms: f64,
}

impl Tally {
    fn count(&mut self, r: &FrameResult, width: usize, height: usize) {
        self.size = Some((width, height));
        self.frames_read += 1;
        if r.skipped {
            self.skipped += 1;
        } else {
            self.accepted += 1;
        }
        if !r.regions.is_empty() {
            self.frames_with_damage += 1;
        }
        self.regions += r.regions.len() as u64;
        if let Some(m) = r.mesh_pitch.filter(|m| m.pitch16 > 0) {
            *self.pitches.entry(m.pitch16).or_default() += 1;
        }
    }

    /// The median of the pitches seen, px; `None` without any.
    fn median_pitch(&self) -> Option<f64> {
        let n: u64 = self.pitches.values().sum();
        let mut below = 0;
        for (&p16, &count) in &self.pitches {
            below += count;
            if below > n / 2 {
                return Some(p16 as f64 / 16.0);
            }
        }
        None
    }

    /// Copies the counts into `summary`.
    fn fill(&self, summary: &mut Summary) {
        if let Some((w, h)) = self.size {
            (summary.width, summary.height) = (Some(w), Some(h));
        }
        summary.frames_read = self.frames_read;
        summary.skipped = self.skipped;
        summary.accepted = self.accepted;
        summary.frames_with_damage = self.frames_with_damage;
        summary.regions = self.regions;
        if let Some(d) = &mut summary.dropped {
            *d = self.dropped;
        }
        if let Some(l) = &mut summary.latency {
            l.mean_ms = self.latency_sum_ms / self.frames_read.max(1) as f64;
            l.max_ms = self.latency_max_ms;
        }
    }
}

/// Runs the method over `source`, writing results into `opts.out`. The engine, the config,
/// the overlap of input and OUT and OUT's lock are checked before OUT is touched. See the
/// module docs for what happens on an error or a signal.
pub fn detect(
    source: Source,
    opts: &DetectOptions,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<Summary> {
    if let Some(input) = source.path() {
        check_no_overlap(input, &opts.out)?;
    }
    let setup = Instant::now();
    let engines = Engines::open(opts.backend, opts.adapter.as_deref(), &opts.config)?;
    let signals = Signals::install()?;
    run(source, opts, &engines, setup, &signals, progress)
}

/// One run of [`detect`] on engines made once for every input.
fn run(
    source: Source,
    opts: &DetectOptions,
    engines: &Engines,
    setup: Instant,
    signals: &Signals,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<Summary> {
    let chosen = engines.backend(&opts.config)?;
    let setup_seconds = setup.elapsed().as_secs_f64();
    let started = Instant::now();
    let mut pipeline = Pipeline::new(chosen.backend, &opts.config);
    let confirm = opts.config.confirm.enabled;
    let assess = opts.config.assess.enabled;
    let columns = Columns {
        confirm,
        pitch: opts.config.pitch.enabled,
        assess,
        latency: opts.realtime,
    };
    let out = OutputDir::create_for(&opts.out, opts.save, columns)?;
    let summary = Summary {
        input: source.description().to_string(),
        width: None,
        height: None,
        frames_read: 0,
        skipped: 0,
        accepted: 0,
        frames_with_damage: 0,
        regions: 0,
        dropped: opts.realtime.then_some(0),
        latency: opts.realtime.then(Latency::default),
        sites: confirm.then_some(0),
        coverage: None,
        config: opts.config,
        backend: pipeline.info(),
        fallback: chosen.fallback,
        stale_lock: out.lock().stale.clone(),
        save: opts.save,
        timing: Timing::default(),
        finished: false,
        error: None,
        signal: None,
    };
    out.write_summary(&summary)?;
    let total = source.total();
    let mut failure = None;
    let mut frames = Frames::start(source, opts.realtime);
    if opts.realtime {
        pipeline.set_depth(REALTIME_DEPTH);
    }
    let depth = pipeline.depth();
    let mut job = Job {
        opts,
        pipeline,
        summary,
        writer: Writer::start(out),
        in_flight: VecDeque::new(),
        renumber: Renumber::default(),
        next_input: 0,
        started: false,
        total,
    };
    // Set when the writer or the engine has stopped: nothing more can be finished.
    let mut stuck = false;
    loop {
        job.writer.report(progress);
        // A result is due when the engine is full, or no input is ready to keep it busy.
        let due = !job.in_flight.is_empty() && (job.in_flight.len() >= depth || !frames.ready());
        let step = if due {
            job.finish_one(&frames, progress)
        } else {
            match frames.next(signals) {
                Next::Frame(a) if signals.caught().is_none() => job.start(a, &frames, progress),
                // A frame read as the signal came is dropped whole.
                Next::Frame(_) | Next::End => break,
                Next::Failed(e) => {
                    failure = Some(e);
                    break;
                }
            }
        };
        match step {
            Ok(true) => {}
            Ok(false) => {
                stuck = true; // the writer stopped: its error comes with its end
                break;
            }
            Err(e) => {
                failure = Some(e);
                stuck = true;
                break;
            }
        }
        if signals.caught().is_some() {
            break;
        }
    }
    // The frames still on the engine are finished and written, also after a signal or a
    // frame that could not be read.
    while !stuck && !job.in_flight.is_empty() {
        match job.finish_one(&frames, progress) {
            Ok(true) => {}
            Ok(false) => stuck = true,
            Err(e) => {
                failure.get_or_insert(e);
                stuck = true;
            }
        }
    }
    let Job {
        pipeline,
        mut summary,
        writer,
        renumber,
        ..
    } = job;
    frames.close();
    let (out, tally, written) = writer.finish(progress);
    if failure.is_none() {
        failure = written.err();
    }
    tally.fill(&mut summary);
    // A signal wins over the error it caused (a reader whose ffmpeg got the same SIGINT).
    if let Some(signal) = signals.caught() {
        failure = Some(Error::Interrupted { signal });
        summary.signal = Some(signal_name(signal).to_string());
    }
    if failure.is_none() && summary.frames_read == 0 {
        failure = Some(Error::Input(format!("{} has no frames", summary.input)));
    }
    let seconds = started.elapsed().as_secs_f64();
    let inputs = summary.frames_read + summary.dropped.unwrap_or(0);
    summary.timing = Timing {
        setup_seconds,
        seconds,
        fps: if seconds > 0.0 {
            inputs as f64 / seconds
        } else {
            0.0
        },
        peak_rss_mib: peak_rss_mib(),
    };
    summary.finished = failure.is_none();
    summary.error = failure.as_ref().map(|e| e.to_string());
    let mut written = Ok(());
    if let (true, Some(out)) = (confirm, &out) {
        let sites = renumber.sites(pipeline.sites());
        summary.sites = Some(sites.len() as u64);
        written = out.write_sites(&sites);
    }
    if let (Some(cov), Some(out)) = (pipeline.coverage(), &out) {
        // Openings at the pass's median mesh pitch (none without `pitch.enabled`).
        summary.coverage = Some(cov.summary(tally.median_pitch()));
        written = written.and(out.write_coverage(&cov.map(pipeline.sites())));
    }
    let written = written.and(write_summary(&opts.out, &summary));
    drop(out); // OUT's lock goes last
    match failure {
        Some(e) => Err(e),
        None => written.map(|_| summary),
    }
}

/// One input of [`detect_many`] and how its run ended.
#[derive(Debug)]
pub struct InputRun {
    /// The input as given.
    pub input: String,
    /// Its subfolder of OUT.
    pub name: String,
    pub result: Result<Summary>,
}

/// The outcome of [`detect_many`], as `OUT/summary.json` lists it.
#[derive(Debug)]
pub struct ManySummary {
    pub runs: Vec<InputRun>,
    /// Pipelines run at once.
    pub streams: usize,
    pub seconds: f64,
    /// The inputs' frames (dropped ones included) per second of the whole run.
    pub fps: f64,
}

impl ManySummary {
    /// The run's error: the signal that stopped it, or the inputs that failed.
    pub fn error(&self) -> Option<Error> {
        let failed: Vec<&InputRun> = self.runs.iter().filter(|r| r.result.is_err()).collect();
        if let Some(signal) = failed.iter().find_map(|r| match &r.result {
            Err(Error::Interrupted { signal }) => Some(*signal),
            _ => None,
        }) {
            return Some(Error::Interrupted { signal });
        }
        let first = failed.first()?;
        let why = first.result.as_ref().err().map(|e| e.to_string());
        Some(Error::Input(format!(
            "{} of {} inputs failed; the first, {}: {}",
            failed.len(),
            self.runs.len(),
            first.input,
            why.unwrap_or_default()
        )))
    }

    fn to_json(&self) -> serde_json::Value {
        let runs: Vec<_> = self
            .runs
            .iter()
            .map(|r| {
                let (frames, fps, dropped, finished) = match &r.result {
                    Ok(s) => (s.frames_read, s.timing.fps, s.dropped, true),
                    Err(_) => (0, 0.0, None, false),
                };
                let mut v = serde_json::json!({
                    "input": r.input,
                    "name": r.name,
                    "finished": finished,
                    "frames_read": frames,
                    "fps": fps,
                });
                if let Some(d) = dropped {
                    v["dropped"] = d.into();
                }
                if let Err(e) = &r.result {
                    v["error"] = e.to_string().into();
                }
                v
            })
            .collect();
        serde_json::json!({
            "inputs": runs,
            "streams": self.streams,
            "seconds": self.seconds,
            "fps": self.fps,
            "peak_rss_mib": peak_rss_mib(),
            "finished": self.runs.iter().all(|r| r.result.is_ok()),
        })
    }
}

/// One subfolder name per input, unique: a video's or image's file stem, a folder's name,
/// `stdin`; a name met again gets `-2`, `-3`, ….
pub fn input_names(inputs: &[Input]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for input in inputs {
        let base = match input {
            Input::Stdin { .. } => "stdin".to_string(),
            Input::Path(p) => {
                let stem = if p.is_dir() {
                    resolve(p).file_name().map(|n| n.to_os_string())
                } else {
                    p.file_stem().map(|n| n.to_os_string())
                };
                stem.map(|n| n.to_string_lossy().into_owned())
                    .filter(|n| !n.is_empty() && n != "." && n != "..")
                    .unwrap_or_else(|| "input".into())
            }
        };
        let taken = |n: &str| names.iter().any(|m| m == n) || n == "summary.json";
        let mut name = base.clone();
        let mut i = 2;
        while taken(&name) {
            name = format!("{base}-{i}");
            i += 1;
        }
        names.push(name);
    }
    names
}

/// Runs [`detect`] on each input into `OUT/<name>/` ([`input_names`]), as independent
/// pipelines on one GPU device and queue, `streams` at a time (one thread each), and
/// writes `OUT/summary.json` listing every input. An input that fails (it cannot be opened,
/// a frame is unreadable) is recorded there with its error, and the others go on; a signal
/// stops every run between frames. `progress` hears each input's progress by its position.
pub fn detect_many(
    inputs: &[Input],
    opts: &DetectOptions,
    streams: usize,
    progress: &(dyn Fn(usize, Progress<'_>) + Sync),
) -> Result<ManySummary> {
    let names = input_names(inputs);
    for input in inputs {
        if let Input::Path(path) = input {
            if !path.exists() {
                return Err(Error::InputMissing {
                    path: path.display().to_string(),
                });
            }
            check_no_overlap(path, &opts.out)?;
        }
    }
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| Error::io(format!("cannot create folder {}", opts.out.display()), e))?;
    let lock = OutputLock::acquire(&opts.out)?;
    let setup = Instant::now();
    let engines = Engines::open(opts.backend, opts.adapter.as_deref(), &opts.config)?;
    let signals = Signals::install()?;
    let started = Instant::now();
    let next = AtomicUsize::new(0);
    let streams = streams.clamp(1, inputs.len().max(1));
    let results: Mutex<Vec<Option<Result<Summary>>>> =
        Mutex::new((0..inputs.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..streams {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(input) = inputs.get(i) else { break };
                let result = if signals.caught().is_some() {
                    Err(Error::Interrupted {
                        signal: signals.caught().unwrap_or(0),
                    })
                } else {
                    let sub = DetectOptions {
                        out: opts.out.join(&names[i]),
                        ..opts.clone()
                    };
                    Source::open(input).and_then(|source| {
                        run(source, &sub, &engines, setup, &signals, &mut |p| {
                            progress(i, p)
                        })
                    })
                };
                let result = result.map_err(|e| name_input(e, input));
                results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(result);
            });
        }
    });
    let seconds = started.elapsed().as_secs_f64();
    let results = results.into_inner().unwrap_or_else(|e| e.into_inner());
    let runs: Vec<InputRun> = inputs
        .iter()
        .zip(names)
        .zip(results)
        .map(|((input, name), result)| InputRun {
            input: describe_input(input),
            name,
            result: result.unwrap_or_else(|| Err(Error::Input("not run".into()))),
        })
        .collect();
    let frames: u64 = runs
        .iter()
        .filter_map(|r| r.result.as_ref().ok())
        .map(|s| s.frames_read + s.dropped.unwrap_or(0))
        .sum();
    let many = ManySummary {
        runs,
        streams,
        seconds,
        fps: frames as f64 / seconds.max(1e-9),
    };
    write_summary(&opts.out, &many.to_json())?;
    drop(lock);
    Ok(many)
}

fn describe_input(input: &Input) -> String {
    match input {
        Input::Path(p) => p.display().to_string(),
        Input::Stdin { .. } => "-".into(),
    }
}

/// An error of one input of several, saying which (signals stay as they are).
fn name_input(e: Error, input: &Input) -> Error {
    let name = describe_input(input);
    match e {
        Error::Interrupted { .. } => e,
        e if e.to_string().contains(&name) => e,
        e => Error::Input(format!("{name}: {e}")),
    }
}

/// The peak resident memory of this process (MiB), where the OS says (Linux).
fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// Frames on the engine with `--realtime`: with the newest frame waiting behind them, at
/// most 3 frames are held.
pub const REALTIME_DEPTH: usize = 2;

/// A run's state between the reader and the writer: the pipeline and the frames on it.
struct Job<'a> {
    opts: &'a DetectOptions,
    pipeline: Pipeline,
    summary: Summary,
    writer: Writer,
    /// The frames on the engine, oldest first, with what their results are written with.
    in_flight: VecDeque<Arrived>,
    renumber: Renumber,
    /// The input index expected next: a frame after a gap was preceded by dropped ones.
    next_input: u64,
    /// The first frame is done ([`Progress::Started`] sent).
    started: bool,
    total: Option<u64>,
}

impl Job<'_> {
    /// Puts one frame on the engine. The first goes alone, so that a GPU refusing its size
    /// hands over to the CPU reference. `Ok(false)`: the writer has stopped.
    fn start(
        &mut self,
        mut arrived: Arrived,
        frames: &Frames,
        progress: &mut dyn FnMut(Progress<'_>),
    ) -> Result<bool> {
        // The frames between the last one taken and this one were replaced unprocessed; they
        // are recorded just before it, behind the frames still on the engine.
        arrived.dropped = self.next_input..arrived.input.index;
        self.next_input = arrived.input.index + 1;
        let input = &arrived.input;
        let want = self.opts.save.want();
        if self.started {
            self.pipeline
                .submit(&input.frame, want)
                .map_err(|e| frame_error(e, input))?;
            self.in_flight.push_back(arrived);
            return Ok(true);
        }
        let config = &self.opts.config;
        check_disc_fits(input, config)?;
        let mut r = self.pipeline.process(&input.frame, want);
        let refused = match (&r, self.opts.backend) {
            (Err(Error::Gpu(why)), BackendChoice::Auto) => Some(why.clone()),
            _ => None,
        };
        if let Some(why) = refused {
            // The GPU refuses this frame size (its buffer limits); the CPU takes it.
            let cpu = Engines::open(BackendChoice::Cpu, None, config)?;
            let depth = self.pipeline.depth();
            self.pipeline = Pipeline::new(cpu.backend(config)?.backend, config);
            self.pipeline.set_depth(depth);
            self.summary.fallback = Some(why);
            self.summary.backend = self.pipeline.info();
            write_summary(&self.opts.out, &self.summary)?;
            r = self.pipeline.process(&input.frame, want);
        }
        let r = r.map_err(|e| frame_error(e, input))?;
        self.started = true;
        progress(Progress::Started {
            backend: &self.summary.backend,
            fallback: self.summary.fallback.as_deref(),
            total: self.total,
        });
        Ok(self.emit(r, arrived, frames))
    }

    /// Takes the oldest frame's result off the engine and queues it for writing.
    fn finish_one(
        &mut self,
        frames: &Frames,
        progress: &mut dyn FnMut(Progress<'_>),
    ) -> Result<bool> {
        let arrived = self.in_flight.pop_front().expect("a frame in flight");
        let r = match self.pipeline.next_result() {
            Some(r) => r.map_err(|e| frame_error(e, &arrived.input))?,
            None => return Err(frame_error(Error::NothingInFlight, &arrived.input)),
        };
        self.writer.report(progress);
        Ok(self.emit(r, arrived, frames))
    }

    /// Numbers a result by its input frame, notes its latency and hands it to the writer;
    /// `false` when the writer has stopped.
    fn emit(&mut self, mut r: FrameResult, arrived: Arrived, frames: &Frames) -> bool {
        if self.writer.drop_frames(arrived.dropped.clone()).is_err() {
            return false;
        }
        self.renumber.note(r.index, arrived.input.index);
        r.index = arrived.input.index;
        let latency_ms = self
            .opts
            .realtime
            .then(|| arrived.at.elapsed().as_secs_f64() * 1e3);
        if let Some(l) = &mut self.summary.latency {
            // This frame, those still on the engine, and the newest one waiting.
            let held = 1 + self.in_flight.len() + frames.waiting() as usize;
            l.max_in_flight = l.max_in_flight.max(held as u64);
        }
        self.writer.write(arrived.input, r, latency_ms).is_ok()
    }
}

/// An engine failure (e.g. a lost GPU) still says which frame it hit.
fn frame_error(e: Error, input: &InputFrame) -> Error {
    match e {
        Error::FrameSize { .. } | Error::EmptyFrame { .. } => e,
        other => Error::FrameInput {
            index: input.index,
            label: input.label.clone(),
            message: other.to_string(),
        },
    }
}

/// The pipeline numbers the frames it is given; with frames dropped, the input's numbers
/// run ahead. Kept as the points where the difference changes (one per gap).
#[derive(Default)]
struct Renumber {
    /// (pipeline index, input index) at each gap, ascending.
    gaps: Vec<(u64, u64)>,
}

impl Renumber {
    fn note(&mut self, pipeline: u64, input: u64) {
        if self.input(pipeline) != input {
            self.gaps.push((pipeline, input));
        }
    }

    fn input(&self, pipeline: u64) -> u64 {
        match self.gaps.partition_point(|&(p, _)| p <= pipeline) {
            0 => pipeline,
            i => {
                let (p, input) = self.gaps[i - 1];
                input + (pipeline - p)
            }
        }
    }

    /// The sites with their frames as input indices.
    fn sites(&self, sites: &[Site]) -> Vec<Site> {
        sites
            .iter()
            .map(|s| {
                let mut s = s.clone();
                for frame in [
                    &mut s.first_frame,
                    &mut s.last_frame,
                    &mut s.confirmed_frame,
                    &mut s.best_frame,
                ] {
                    *frame = self.input(*frame);
                }
                s
            })
            .collect()
    }
}

/// A frame as it arrived from the reader.
struct Arrived {
    input: InputFrame,
    /// When the reader had it.
    at: Instant,
    /// The input frames dropped since the one taken before it (`--realtime`).
    dropped: std::ops::Range<u64>,
}

enum Next {
    Frame(Arrived),
    End,
    Failed(Error),
}

/// The reader's side: one frame ahead through a channel (back-pressure), or with
/// `--realtime` the newest frame only.
enum Frames {
    Ahead {
        frames: Receiver<(Result<InputFrame>, Instant)>,
        reader: Option<JoinHandle<()>>,
        /// A frame taken off the channel by [`Frames::ready`].
        stash: Option<(Result<InputFrame>, Instant)>,
    },
    Newest(Arc<Newest>),
}

/// The newest frame read and not yet taken (`--realtime`).
#[derive(Default)]
struct Newest {
    slot: Mutex<Slot>,
    ready: Condvar,
}

#[derive(Default)]
struct Slot {
    frame: Option<(Result<InputFrame>, Instant)>,
    /// The source has ended (or its reader stopped).
    done: bool,
    /// The run has stopped taking frames: the reader stops too.
    closed: bool,
}

/// Marks the source done when the reader thread ends, also by a panic.
struct Done(Arc<Newest>);

impl Drop for Done {
    fn drop(&mut self) {
        let mut slot = self.0.slot.lock().unwrap_or_else(|e| e.into_inner());
        slot.done = true;
        self.0.ready.notify_all();
    }
}

impl Frames {
    fn start(source: Source, realtime: bool) -> Self {
        if !realtime {
            let (frames, reader) = read_ahead(source);
            return Frames::Ahead {
                frames,
                reader: Some(reader),
                stash: None,
            };
        }
        let newest = Arc::new(Newest::default());
        let done = Done(newest.clone());
        std::thread::spawn(move || {
            for item in source {
                let at = Instant::now();
                let mut slot = done.0.slot.lock().unwrap_or_else(|e| e.into_inner());
                if slot.closed {
                    break;
                }
                // A frame still waiting here is replaced: dropped.
                slot.frame = Some((item, at));
                done.0.ready.notify_all();
            }
        });
        Frames::Newest(newest)
    }

    /// The next frame; waits in steps, so that a signal is seen while a read waits.
    fn next(&mut self, signals: &Signals) -> Next {
        let wait = Duration::from_millis(50);
        let arrived = |(item, at): (Result<InputFrame>, Instant)| match item {
            Ok(input) => Next::Frame(Arrived {
                input,
                at,
                dropped: 0..0,
            }),
            Err(e) => Next::Failed(e),
        };
        match self {
            Frames::Ahead {
                frames,
                reader,
                stash,
            } => loop {
                if let Some(item) = stash.take() {
                    return arrived(item);
                }
                match frames.recv_timeout(wait) {
                    Ok(item) => return arrived(item),
                    Err(RecvTimeoutError::Timeout) if signals.caught().is_none() => {}
                    Err(RecvTimeoutError::Timeout) => return Next::End, // a read waiting is dropped
                    Err(RecvTimeoutError::Disconnected) => {
                        return match reader.take().map(JoinHandle::join) {
                            Some(Err(_)) => Next::Failed(Error::Input(
                                "the input reader stopped unexpectedly".into(),
                            )),
                            _ => Next::End,
                        };
                    }
                }
            },
            Frames::Newest(newest) => {
                let mut slot = newest.slot.lock().unwrap_or_else(|e| e.into_inner());
                loop {
                    if let Some(item) = slot.frame.take() {
                        return arrived(item);
                    }
                    if slot.done || signals.caught().is_some() {
                        return Next::End;
                    }
                    slot = newest
                        .ready
                        .wait_timeout(slot, wait)
                        .unwrap_or_else(|e| e.into_inner())
                        .0;
                }
            }
        }
    }

    /// Whether a frame can be taken without waiting for the source.
    fn ready(&mut self) -> bool {
        match self {
            Frames::Ahead { frames, stash, .. } => {
                if stash.is_none() {
                    *stash = frames.try_recv().ok();
                }
                stash.is_some()
            }
            Frames::Newest(_) => self.waiting(),
        }
    }

    /// Whether a frame read since the last one taken is waiting (`--realtime`).
    fn waiting(&self) -> bool {
        match self {
            Frames::Ahead { .. } => false,
            Frames::Newest(newest) => {
                let slot = newest.slot.lock().unwrap_or_else(|e| e.into_inner());
                slot.frame.is_some()
            }
        }
    }

    /// Stops the reader (at its next frame; one blocked in a read ends with the process).
    fn close(self) {
        if let Frames::Newest(newest) = self {
            let mut slot = newest.slot.lock().unwrap_or_else(|e| e.into_inner());
            slot.closed = true;
            slot.frame = None;
        }
    }
}

/// Reads `source` on a thread of its own, one frame ahead: decoding overlaps processing, and
/// a signal is seen while a read waits (stdin with nothing coming). The thread ends when the
/// source does or the receiver is dropped; one blocked in a read ends with the process.
fn read_ahead(source: Source) -> (Receiver<(Result<InputFrame>, Instant)>, JoinHandle<()>) {
    let (send, receive) = sync_channel(1);
    let reader = std::thread::spawn(move || {
        for item in source {
            if send.send((item, Instant::now())).is_err() {
                break;
            }
        }
    });
    (receive, reader)
}

/// What the writer thread is given, in input order.
enum Write {
    Frame {
        input: InputFrame,
        result: Box<FrameResult>,
        latency_ms: Option<f64>,
    },
    Dropped(u64),
}

/// The writer thread: owns OUT's files while the run goes on, writes frames in the order
/// given, and hands each result back once its files are written (for [`Progress::Frame`]).
/// It stops at its first error; [`Writer::finish`] returns it.
struct Writer {
    send: Option<SyncSender<Write>>,
    written: Receiver<FrameResult>,
    thread: JoinHandle<(OutputDir, Tally, Result<()>)>,
}

impl Writer {
    fn start(mut out: OutputDir) -> Self {
        let (send, receive) = sync_channel::<Write>(WRITE_QUEUE);
        let (done, written) = channel();
        let thread = std::thread::spawn(move || {
            let mut tally = Tally::default();
            for item in receive {
                let step = match item {
                    Write::Frame {
                        input,
                        result,
                        latency_ms,
                    } => out
                        .write_frame_timed(&input.frame, &result, &input.source, latency_ms)
                        .map(|()| {
                            tally.count(&result, input.frame.width, input.frame.height);
                            if let Some(ms) = latency_ms {
                                tally.latency_sum_ms += ms;
                                tally.latency_max_ms = tally.latency_max_ms.max(ms);
                            }
                            let _ = done.send(*result);
                        }),
                    Write::Dropped(index) => out.write_dropped(index).map(|()| tally.dropped += 1),
                };
                if let Err(e) = step {
                    return (out, tally, Err(e));
                }
            }
            (out, tally, Ok(()))
        });
        Self {
            send: Some(send),
            written,
            thread,
        }
    }

    /// Queues one frame's results; an error means the writer has stopped.
    fn write(
        &self,
        input: InputFrame,
        result: FrameResult,
        latency_ms: Option<f64>,
    ) -> Result<(), ()> {
        let item = Write::Frame {
            input,
            result: Box::new(result),
            latency_ms,
        };
        self.send.as_ref().expect("open").send(item).map_err(|_| ())
    }

    /// Records the input frames in `range` as dropped.
    fn drop_frames(&self, range: std::ops::Range<u64>) -> Result<(), ()> {
        for index in range {
            let send = self.send.as_ref().expect("open");
            send.send(Write::Dropped(index)).map_err(|_| ())?;
        }
        Ok(())
    }

    /// Reports the frames written so far.
    fn report(&self, progress: &mut dyn FnMut(Progress<'_>)) {
        for r in self.written.try_iter() {
            progress(Progress::Frame(&r));
        }
    }

    /// Lets the writer finish what it was given, reporting each frame, and returns OUT
    /// (its lock still held), what it counted and its error.
    fn finish(
        mut self,
        progress: &mut dyn FnMut(Progress<'_>),
    ) -> (Option<OutputDir>, Tally, Result<()>) {
        self.send = None;
        for r in self.written.iter() {
            progress(Progress::Frame(&r));
        }
        match self.thread.join() {
            Ok((out, tally, result)) => (Some(out), tally, result),
            Err(_) => (
                None,
                Tally::default(),
                Err(Error::Output(
                    "the writer thread stopped unexpectedly".into(),
                )),
            ),
        }
    }
}

/// Refuses an input that is OUT, lies inside OUT or holds OUT: a run removes earlier results
/// from OUT, and must never remove or overwrite its own input.
fn check_no_overlap(input: &Path, out: &Path) -> Result<()> {
    let (i, o) = (resolve(input), resolve(out));
    if i.starts_with(&o) || (input.is_dir() && o.starts_with(&i)) {
        return Err(Error::Output(format!(
            "the input {} and the output folder {} overlap; a run clears earlier results \
             from its output folder, so write to a folder outside the input",
            input.display(),
            out.display()
        )));
    }
    Ok(())
}

/// `path` made absolute with links resolved, also where its last parts do not exist yet.
fn resolve(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut existing = absolute.as_path();
    let mut rest = Vec::new();
    loop {
        if let Ok(real) = existing.canonicalize() {
            return rest.iter().rev().fold(real, |p, part| p.join(part));
        }
        match (existing.parent(), existing.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                existing = parent;
            }
            _ => return absolute,
        }
    }
}

/// Damage is background that holds the disc of radius R (METHOD.md step 8); a frame
/// narrower than the disc cannot hold it anywhere, and the opening would leave the whole
/// frame as damage, so such frames are refused.
fn check_disc_fits(input: &InputFrame, config: &Config) -> Result<()> {
    let disc = 2 * config.damage.fixed_radius() as usize + 1;
    // "auto" fits R to the frame; its fallback is fixed.
    let field = match config.damage.radius {
        crate::config::Radius::Fixed(_) => "damage.radius",
        crate::config::Radius::Auto => "damage.radius_fallback",
    };
    let (w, h) = (input.frame.width, input.frame.height);
    if w < disc || h < disc {
        return Err(Error::FrameInput {
            index: input.index,
            label: input.label.clone(),
            message: format!(
                "the frame is {w}x{h}, smaller than the damage disc ({disc} px across for \
                 {field} = {}); use larger frames or a smaller {field}",
                config.damage.fixed_radius()
            ),
        });
    }
    Ok(())
}

/// SIGINT and SIGTERM handlers for the length of a run: the first signal is recorded and
/// the run stops between frames; a second one exits at once (128 + signal).
struct Signals {
    caught: Arc<AtomicUsize>,
    ids: Vec<signal_hook::SigId>,
}

impl Signals {
    fn install() -> Result<Self> {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let caught = Arc::new(AtomicUsize::new(0));
        let armed = Arc::new(AtomicBool::new(false));
        let mut ids = Vec::new();
        let fail = |e| Error::io("cannot install the SIGINT/SIGTERM handlers", e);
        for signal in [SIGINT, SIGTERM] {
            // The shutdown goes first, so that it only fires on a signal after the first.
            ids.push(
                signal_hook::flag::register_conditional_shutdown(
                    signal,
                    128 + signal,
                    armed.clone(),
                )
                .map_err(fail)?,
            );
            ids.push(signal_hook::flag::register(signal, armed.clone()).map_err(fail)?);
            ids.push(
                signal_hook::flag::register_usize(signal, caught.clone(), signal as usize)
                    .map_err(fail)?,
            );
        }
        Ok(Self { caught, ids })
    }

    /// The signal caught, if any.
    fn caught(&self) -> Option<i32> {
        match self.caught.load(Ordering::SeqCst) {
            0 => None,
            s => Some(s as i32),
        }
    }
}

impl Drop for Signals {
    fn drop(&mut self) {
        for id in self.ids.drain(..) {
            signal_hook::low_level::unregister(id);
        }
    }
}

fn signal_name(signal: i32) -> &'static str {
    signal_hook::low_level::signal_name(signal).unwrap_or("signal")
}

/// Options of [`demo`]; [`DemoOptions::new`] is what `nettear demo` runs.
#[derive(Clone, Debug)]
pub struct DemoOptions {
    /// Output folder; the ground truth goes into `dir/gt`.
    pub dir: PathBuf,
    /// The clip to generate.
    pub synth: SynthParams,
    /// Frames left out of the score (background warm-up).
    pub skip: usize,
    pub backend: BackendChoice,
    pub adapter: Option<String>,
}

impl DemoOptions {
    /// 120 frames of 640x360 with the synthetic defaults. The first 20 frames are not scored:
    /// with METHOD.md's defaults the background is undefined (all 0) until the third update
    /// at k = 10, so early frames say nothing about the method.
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self {
            dir: dir.into(),
            // The scene in which every stage works as the thesis intends: a sparse net and a
            // hovering start, so the TMCSU background comes up.
            synth: SynthParams {
                frames: 120,
                width: 640,
                height: 360,
                net: crate::synth::NetStyle::Sparse,
                hover: true,
                ..SynthParams::default()
            },
            skip: 20,
            backend: BackendChoice::Auto,
            adapter: None,
        }
    }
}

/// The result of [`demo`].
#[derive(Debug)]
pub struct DemoReport {
    pub summary: Summary,
    pub eval: EvalReport,
    /// `dir/confirmed` against the ground truth, and the sites (with `confirm.enabled`).
    pub confirmed: Option<(EvalReport, SiteReport)>,
    /// Where the ground truth went (`dir/gt`).
    pub gt: PathBuf,
}

/// Generates a synthetic clip in memory, runs detect on it into `opts.dir` (ground truth into
/// `dir/gt/NNNNNN.png`, as `nettear synth` writes it) and scores `dir/damage` against it.
pub fn demo(opts: &DemoOptions, progress: &mut dyn FnMut(Progress<'_>)) -> Result<DemoReport> {
    let p = &opts.synth;
    p.validate()?;
    let gt = opts.dir.join("gt");
    std::fs::create_dir_all(&gt)
        .map_err(|e| Error::io(format!("cannot create folder {}", gt.display()), e))?;
    remove_frame_pngs(&gt)?;
    let description = format!(
        "synthetic clip ({} frames, {}x{})",
        p.frames, p.width, p.height
    );
    let gt_dir = gt.clone();
    let clip = SynthClip::new(p.clone());
    let total = clip.len() as u64;
    let frames = (0..clip.len()).map(move |i| {
        let (frame, truth) = clip.frame(i);
        write_mask_png(&gt_dir.join(format!("{i:06}.png")), &truth)?;
        Ok(frame)
    });
    let source = Source::from_frames(frames, Some(total), &description);
    let detect_opts = DetectOptions {
        backend: opts.backend,
        adapter: opts.adapter.clone(),
        save: Save {
            confirmed: true,
            ..Save::default()
        },
        ..DetectOptions::new(&opts.dir)
    };
    let summary = detect(source, &detect_opts, progress)?;
    let eval = evaluate_dirs(&gt, &opts.dir.join("damage"), opts.skip)?;
    let confirmed = if detect_opts.config.confirm.enabled {
        let dir = opts.dir.join("confirmed");
        Some((
            evaluate_dirs(&gt, &dir, opts.skip)?,
            evaluate_sites(&gt, &dir, &opts.dir.join("sites.json"))?,
        ))
    } else {
        None
    };
    Ok(DemoReport {
        summary,
        eval,
        confirmed,
        gt,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renumbering_maps_pipeline_frames_back_to_input_frames() {
        let mut r = Renumber::default();
        for (pipeline, input) in [(0, 0), (1, 1), (2, 5), (3, 6), (4, 9)] {
            r.note(pipeline, input);
        }
        assert_eq!(r.gaps.len(), 2, "one entry per gap");
        let mapped: Vec<u64> = (0..6).map(|p| r.input(p)).collect();
        assert_eq!(mapped, [0, 1, 5, 6, 9, 10]);
        assert_eq!(Renumber::default().input(7), 7);
    }

    #[test]
    fn input_names_are_unique_folder_names() {
        let inputs = [
            Input::Path("x/a.mp4".into()),
            Input::Path("y/a.mkv".into()),
            Input::Path("z/a.mp4".into()),
            Input::Path("summary.json.mp4".into()),
            Input::Stdin {
                width: 8,
                height: 8,
            },
        ];
        assert_eq!(
            input_names(&inputs),
            ["a", "a-2", "a-3", "summary.json-2", "stdin"]
        );
    }

    #[test]
    fn the_median_pitch_counts_every_frame() {
        let mut t = Tally::default();
        for (p16, n) in [(160, 3), (320, 1), (480, 1)] {
            t.pitches.insert(p16, n);
        }
        assert_eq!(t.median_pitch(), Some(10.0));
        t.pitches.insert(640, 2);
        assert_eq!(t.median_pitch(), Some(20.0), "[10 10 10 20 30 40 40][3]");
        assert_eq!(Tally::default().median_pitch(), None);
    }

    #[test]
    fn overlap_sees_through_dots_links_and_folders_yet_to_be_made() {
        let root = std::env::temp_dir().join(format!("nettear-overlap-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let (frames, sibling) = (root.join("frames"), root.join("frames2"));
        std::fs::create_dir_all(&frames).unwrap();
        std::fs::create_dir_all(&sibling).unwrap();
        let refused = |input: &Path, out: &Path| check_no_overlap(input, out).is_err();
        assert!(refused(&frames, &frames));
        assert!(
            refused(&frames, &frames.join("new/out")),
            "OUT inside the input"
        );
        assert!(refused(&frames.join("new"), &frames), "input inside OUT");
        assert!(refused(&frames, &sibling.join("../frames/x")), "through ..");
        assert!(
            !refused(&frames, &sibling),
            "a common name prefix is no overlap"
        );
        assert!(!refused(&frames, &root.join("out")));
        #[cfg(unix)]
        {
            let link = root.join("link");
            std::os::unix::fs::symlink(&frames, &link).unwrap();
            assert!(refused(&frames, &link.join("out")), "through a link");
        }
        std::fs::remove_dir_all(&root).unwrap();
    }
}
