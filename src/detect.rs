//! The detect job: frames in, results out. Used by `nettear detect`, `nettear demo` and tests.
//!
//! [`detect`] builds the engine ([`make_backend`]), runs every frame of a [`Source`] through the
//! [`Pipeline`], writes each frame's results as soon as it is done ([`OutputDir`]) and reports
//! progress. If the input fails midway (an unreadable file, a truncated stream), the frames
//! before it keep their files, `summary.json` records the error, and the error is returned.
//! [`demo`] does the same on a synthetic clip generated in memory and scores it.

use std::path::PathBuf;
use std::time::Instant;

use serde::Serialize;

use crate::config::Config;
use crate::contract::BackendInfo;
use crate::error::{Error, Result};
use crate::eval::{evaluate_dirs, EvalReport};
use crate::io::output::{remove_frame_pngs, write_mask_png};
use crate::io::{OutputDir, Save, Source};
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
    /// The engine is ready; `total` is the number of frames, if known; `fallback` says why
    /// `Auto` runs on the CPU.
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
    pub config: Config,
    pub backend: BackendInfo,
    /// Why `--backend auto` runs on the CPU, when it does.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fallback: Option<String>,
    pub save: Save,
    pub timing: Timing,
    /// False while running, or when the run stopped on an error.
    pub finished: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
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
    }
}

/// Runs the method over `source`, writing results into `opts.out`. The engine and the config
/// are checked before OUT is touched. See the module docs for what happens on an error.
pub fn detect(
    source: Source,
    opts: &DetectOptions,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<Summary> {
    let setup = Instant::now();
    let chosen = choose_backend(opts.backend, opts.adapter.as_deref(), &opts.config)?;
    let setup_seconds = setup.elapsed().as_secs_f64();
    let started = Instant::now();
    let mut pipeline = Pipeline::new(chosen.backend, &opts.config);
    let info = pipeline.info();
    let mut out = OutputDir::create(&opts.out, opts.save)?;
    let mut summary = Summary {
        input: source.description().to_string(),
        width: None,
        height: None,
        frames_read: 0,
        skipped: 0,
        accepted: 0,
        frames_with_damage: 0,
        regions: 0,
        config: opts.config,
        backend: info.clone(),
        fallback: chosen.fallback,
        save: opts.save,
        timing: Timing::default(),
        finished: false,
        error: None,
    };
    out.write_summary(&summary)?;
    progress(Progress::Started {
        backend: &info,
        fallback: summary.fallback.as_deref(),
        total: source.total(),
    });
    let want = opts.save.want();
    let mut failure = None;
    for item in source {
        let step = item.and_then(|input| {
            let r = pipeline.process(&input.frame, want).map_err(|e| match e {
                Error::FrameSize { .. } | Error::EmptyFrame { .. } => e,
                // An engine failure (e.g. a lost GPU) still says which frame it hit.
                other => Error::FrameInput {
                    index: input.index,
                    label: input.label.clone(),
                    message: other.to_string(),
                },
            })?;
            out.write_frame(&input.frame, &r)?;
            summary.count(&r, input.frame.width, input.frame.height);
            progress(Progress::Frame(&r));
            Ok(())
        });
        if let Err(e) = step {
            failure = Some(e);
            break;
        }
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
    let written = out.write_summary(&summary);
    match failure {
        Some(e) => Err(e),
        None => written.map(|_| summary),
    }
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
        ..DetectOptions::new(&opts.dir)
    };
    let summary = detect(source, &detect_opts, progress)?;
    let eval = evaluate_dirs(&gt, &opts.dir.join("damage"), opts.skip)?;
    Ok(DemoReport { summary, eval, gt })
}
