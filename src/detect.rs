//! The detect job: frames in, results out. Used by `nettear detect`, `nettear demo` and tests.
//!
//! [`detect`] builds the engine ([`make_backend`]), runs every frame of a [`Source`] through the
//! [`Pipeline`], writes each frame's results as soon as it is done ([`OutputDir`]) and reports
//! progress. If the input fails midway (an unreadable file, a truncated stream), the frames
//! before it keep their files, `summary.json` records the error, and the error is returned.
//! [`demo`] does the same on a synthetic clip generated in memory and scores it.
//!
//! Before anything in OUT is touched, [`detect`] refuses an input that overlaps OUT (the
//! cleanup of an earlier run would delete it) and another run writing OUT (the lock). While
//! it runs, SIGINT and SIGTERM stop it between frames: the frame in progress is finished and
//! written, or dropped whole if it was still being read (frames are read on a thread of their
//! own, so a read waiting for input does not hold the run); `summary.json` records the frames
//! done with `"error": "interrupted"` and [`Error::Interrupted`] is returned (exit 130 / 143).
//! A second signal ends the process at once, which leaves the files as SIGKILL does. With
//! `--backend auto`, a first frame that the GPU engine refuses (too large for its buffer
//! limits) runs on the CPU reference instead, with the reason as the fallback notice.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::config::Config;
use crate::contract::BackendInfo;
use crate::coverage::CoverageSummary;
use crate::error::{Error, Result};
use crate::eval::{evaluate_dirs, evaluate_sites, EvalReport, SiteReport};
use crate::io::output::{remove_frame_pngs, write_mask_png};
use crate::io::{InputFrame, OutputDir, Save, Source};
use crate::pipeline::{FrameResult, Pipeline};
use crate::select::{choose_backend, BackendChoice};
use crate::synth::{SynthClip, SynthParams};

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
}

impl DetectOptions {
    /// METHOD.md defaults, `damage,overlay` images, automatic backend.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            out: out.into(),
            config: Config::default(),
            save: Save::default(),
            backend: BackendChoice::Auto,
            adapter: None,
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
    /// Input frames per second.
    pub fps: f64,
}

/// The outcome of a run, as written to `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// What was read (folder, video, stdin, synthetic clip).
    pub input: String,
    /// Frame size, once the first frame is read.
    pub width: Option<usize>,
    pub height: Option<usize>,
    /// Input frames processed (accepted + skipped).
    pub frames_read: u64,
    /// Duplicates skipped (METHOD.md step 11).
    pub skipped: u64,
    pub accepted: u64,
    /// Accepted frames with at least one damage region.
    pub frames_with_damage: u64,
    /// Damage regions over all frames.
    pub regions: u64,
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
    /// The smoothed mesh pitches of the accepted frames that had one (1/16 px): the
    /// coverage's openings are counted at their median.
    #[serde(skip)]
    pitches: Vec<u32>,
}

impl Summary {
    fn count(&mut self, r: &FrameResult, width: usize, height: usize) {
        self.width = Some(width);
        self.height = Some(height);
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
            self.pitches.push(m.pitch16);
        }
    }

    /// The median of the pitches seen, px; `None` without any.
    fn median_pitch(&self) -> Option<f64> {
        let mut p = self.pitches.clone();
        p.sort_unstable();
        p.get(p.len() / 2).map(|&p16| p16 as f64 / 16.0)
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
    let chosen = choose_backend(opts.backend, opts.adapter.as_deref(), &opts.config)?;
    let setup_seconds = setup.elapsed().as_secs_f64();
    let signals = Signals::install()?;
    let started = Instant::now();
    let mut pipeline = Pipeline::new(chosen.backend, &opts.config);
    let confirm = opts.config.confirm.enabled;
    let assess = opts.config.assess.enabled;
    let mut out = OutputDir::create_columns(
        &opts.out,
        opts.save,
        confirm,
        opts.config.pitch.enabled,
        assess,
    )?;
    let mut summary = Summary {
        input: source.description().to_string(),
        width: None,
        height: None,
        frames_read: 0,
        skipped: 0,
        accepted: 0,
        frames_with_damage: 0,
        regions: 0,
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
        pitches: Vec::new(),
    };
    out.write_summary(&summary)?;
    let total = source.total();
    let want = opts.save.want();
    let mut failure = None;
    let (frames, reader) = read_ahead(source);
    loop {
        let item = match frames.recv_timeout(Duration::from_millis(50)) {
            Ok(item) => item,
            Err(RecvTimeoutError::Timeout) if signals.caught().is_none() => continue,
            Err(RecvTimeoutError::Timeout) => break, // a read still waiting is dropped
            Err(RecvTimeoutError::Disconnected) => {
                if reader.join().is_err() {
                    failure = Some(Error::Input("the input reader stopped unexpectedly".into()));
                }
                break;
            }
        };
        if signals.caught().is_some() {
            break; // the frame just read is dropped whole
        }
        let step = item.and_then(|input| {
            if input.index == 0 {
                check_disc_fits(&input, &opts.config)?;
            }
            let mut r = pipeline.process(&input.frame, want);
            let refused = match (&r, opts.backend) {
                (Err(Error::Gpu(why)), BackendChoice::Auto) if input.index == 0 => {
                    Some(why.clone())
                }
                _ => None,
            };
            if let Some(why) = refused {
                // The GPU refuses this frame size (its buffer limits); the CPU takes it.
                pipeline = Pipeline::new(
                    choose_backend(BackendChoice::Cpu, None, &opts.config)?.backend,
                    &opts.config,
                );
                summary.fallback = Some(why);
                summary.backend = pipeline.info();
                out.write_summary(&summary)?;
                r = pipeline.process(&input.frame, want);
            }
            let r = r.map_err(|e| match e {
                Error::FrameSize { .. } | Error::EmptyFrame { .. } => e,
                // An engine failure (e.g. a lost GPU) still says which frame it hit.
                other => Error::FrameInput {
                    index: input.index,
                    label: input.label.clone(),
                    message: other.to_string(),
                },
            })?;
            if input.index == 0 {
                progress(Progress::Started {
                    backend: &summary.backend,
                    fallback: summary.fallback.as_deref(),
                    total,
                });
            }
            out.write_frame(&input.frame, &r, &input.source)?;
            summary.count(&r, input.frame.width, input.frame.height);
            progress(Progress::Frame(&r));
            Ok(())
        });
        if let Err(e) = step {
            failure = Some(e);
            break;
        }
        if signals.caught().is_some() {
            break;
        }
    }
    // A signal wins over the error it caused (a reader whose ffmpeg got the same SIGINT).
    if let Some(signal) = signals.caught() {
        failure = Some(Error::Interrupted { signal });
        summary.signal = Some(signal_name(signal).to_string());
    }
    if failure.is_none() && summary.frames_read == 0 {
        failure = Some(Error::Input(format!("{} has no frames", summary.input)));
    }
    let seconds = started.elapsed().as_secs_f64();
    summary.timing = Timing {
        setup_seconds,
        seconds,
        fps: if seconds > 0.0 {
            summary.frames_read as f64 / seconds
        } else {
            0.0
        },
    };
    summary.finished = failure.is_none();
    summary.error = failure.as_ref().map(|e| e.to_string());
    let mut written = Ok(());
    if confirm {
        summary.sites = Some(pipeline.sites().len() as u64);
        written = out.write_sites(pipeline.sites());
    }
    if let Some(cov) = pipeline.coverage() {
        // Openings at the pass's median mesh pitch (none without `pitch.enabled`).
        summary.coverage = Some(cov.summary(summary.median_pitch()));
        written = written.and(out.write_coverage(&cov.map(pipeline.sites())));
    }
    let written = written.and(out.write_summary(&summary));
    match failure {
        Some(e) => Err(e),
        None => written.map(|_| summary),
    }
}

/// Reads `source` on a thread of its own, one frame ahead: decoding overlaps processing, and
/// a signal is seen while a read waits (stdin with nothing coming). The thread ends when the
/// source does or the receiver is dropped; one blocked in a read ends with the process.
fn read_ahead(source: Source) -> (Receiver<Result<InputFrame>>, JoinHandle<()>) {
    let (send, receive) = sync_channel(1);
    let reader = std::thread::spawn(move || {
        for item in source {
            if send.send(item).is_err() {
                break;
            }
        }
    });
    (receive, reader)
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
