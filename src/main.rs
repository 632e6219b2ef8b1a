//! `nettear`, the command line: parses arguments, builds the config and calls the library
//! ([`nettear::detect`], [`nettear::synth`], [`nettear::eval`]). No method logic lives here.
//!
//! Errors print `error: …` and exit with 1; usage errors exit with 2 (clap's default); a run
//! stopped by SIGINT or SIGTERM exits with 130 or 143.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use nettear::detect::{demo, detect, DemoOptions, DetectOptions, Progress};
use nettear::io::input::parse_size;
use nettear::io::{Input, Save, Source};
use nettear::select::BackendChoice;
use nettear::Config;

#[derive(Parser)]
#[command(
    name = "nettear",
    version,
    about = "Finds tears in fish-farm net pens in ROV video"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Detects net damage in a video, an image folder or raw rgb24 frames on stdin (`-`).
    Detect {
        /// Image folder (natural order), image, video file (via ffmpeg), or `-` for stdin;
        /// several: one subfolder of OUT each (named after the input), run side by side.
        #[arg(required = true, num_args = 1..)]
        input: Vec<PathBuf>,
        /// Output folder: regions.jsonl, indicators.csv, summary.json and images.
        #[arg(short, long)]
        out: PathBuf,
        /// Start from a named preset: thesis (METHOD.md exactly) or adaptive (the stages
        /// beyond the thesis and the confirmation); the defaults otherwise.
        #[arg(long, value_name = "NAME")]
        preset: Option<String>,
        /// TOML config file (see `nettear params`); missing keys take the defaults (or the
        /// preset's).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Override one parameter, e.g. `--set damage.radius=10` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Images to save per frame: any of damage, fg, overlay, stages, confirmed, assessable, or none.
        #[arg(long, default_value = "damage,overlay", value_name = "LIST")]
        save: Save,
        /// Engine: auto (GPU if usable, else CPU), gpu or cpu.
        #[arg(long, default_value = "auto", value_name = "auto|gpu|cpu")]
        backend: BackendChoice,
        /// GPU adapter to use (part of its name).
        #[arg(long, value_name = "NAME")]
        adapter: Option<String>,
        /// Frame size of raw rgb24 input on stdin, e.g. 640x360.
        #[arg(long, value_name = "WxH", value_parser = parse_size)]
        size: Option<(usize, usize)>,
        /// For pipes and live sources: always process the newest frame and drop the ones
        /// that cannot be kept up with (recorded in regions.jsonl and summary.json).
        #[arg(long)]
        realtime: bool,
        /// With several inputs: pipelines run at once on one device.
        #[arg(long, default_value_t = 2, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
        streams: u64,
    },
    /// Prints every parameter with its default as a commented TOML config file.
    Params {
        /// Print a preset's values instead: thesis or adaptive.
        #[arg(long, value_name = "NAME")]
        preset: Option<String>,
    },
    /// Lists the GPU adapters wgpu can see (names for `--adapter`).
    Adapters,
    /// Writes a synthetic clip with ground truth into OUT.
    Synth {
        out: PathBuf,
        /// Named scene to start from (the flags below change it): default, hover-pan,
        /// smooth-fish, textured-fish, fish-against, fish-across, fish-with, fish-over-tear,
        /// fast-pan, flicker, tears-pass, many-fish, dense-pan, approach, recede, attached,
        /// attached-intact, net-edge, defocus, oblique, rolling.
        #[arg(long, default_value = "default", value_name = "NAME")]
        scene: String,
        /// Number of frames (at least 1).
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
        frames: Option<u64>,
        /// Frame size, e.g. 640x360.
        #[arg(long, value_name = "WxH", value_parser = parse_size)]
        size: Option<(usize, usize)>,
        /// Random seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Number of tears in the net.
        #[arg(long)]
        tears: Option<usize>,
        /// No fish swimming past.
        #[arg(long)]
        no_fish: bool,
        /// Probability that a frame is a duplicate of the one before.
        #[arg(long, value_name = "P")]
        dup_rate: Option<f64>,
        /// Net style: dense (default) or sparse (lets the background model come up).
        #[arg(long, value_name = "dense|sparse")]
        net: Option<String>,
        /// Start with the camera hovering almost still before it pans.
        #[arg(long)]
        hover: bool,
        /// Real-texture mode: pan over this image of a real net instead of a rendered one.
        #[arg(long, value_name = "PATH")]
        texture: Option<PathBuf>,
    },
    /// Generates a synthetic clip in memory, detects on it into OUT and scores the result.
    Demo {
        /// Output folder.
        #[arg(short, long, default_value = "nettear-demo")]
        out: PathBuf,
        /// Engine: auto, gpu or cpu.
        #[arg(long, default_value = "auto", value_name = "auto|gpu|cpu")]
        backend: BackendChoice,
        /// GPU adapter to use (part of its name).
        #[arg(long, value_name = "NAME")]
        adapter: Option<String>,
    },
    /// Scores predicted damage masks against ground truth masks.
    Eval {
        /// Folder of ground-truth masks.
        #[arg(long)]
        gt: PathBuf,
        /// Folder of predicted damage masks (a detect run's OUT/damage).
        #[arg(long)]
        pred: PathBuf,
        /// Leave out the first N frames (background warm-up).
        #[arg(long, default_value_t = 0)]
        skip: usize,
        /// A detect run's sites.json: also score sites (then --pred is its OUT/confirmed).
        #[arg(long, value_name = "SITES_JSON")]
        sites: Option<PathBuf>,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Measures frames per second end to end and per stage on synthetic clips in memory.
    Bench {
        /// Engines to measure, comma separated: gpu, cpu.
        #[arg(long, default_value = "gpu,cpu", value_name = "LIST")]
        backend: String,
        /// Frame sizes, comma separated.
        #[arg(
            long,
            default_value = "640x360,1280x720,1920x1080",
            value_name = "WxH,..."
        )]
        size: String,
        /// Frames per timed run.
        #[arg(long, default_value_t = 30)]
        frames: usize,
        /// Timed runs per engine and size (median, min and max are reported).
        #[arg(long, default_value_t = 3)]
        runs: usize,
        /// GPU adapter to use (part of its name).
        #[arg(long, value_name = "NAME")]
        adapter: Option<String>,
        /// Start from a named preset (thesis or adaptive; see `detect`).
        #[arg(long, value_name = "NAME")]
        preset: Option<String>,
        /// TOML config file; the method's defaults otherwise.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Override one parameter (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Print the results as one JSON document on stdout.
        #[arg(long)]
        json: bool,
        /// Frames from this image folder or video instead of the synthetic clip (the first
        /// 50 + --frames, loaded into memory first; --size is then unused).
        #[arg(long, value_name = "DIR|VIDEO")]
        input: Option<PathBuf>,
        /// Also run N pipelines at once on one device, for each N listed (e.g. 1,2,4):
        /// aggregate and per-stream fps.
        #[arg(long, value_name = "LIST")]
        streams: Option<String>,
        /// Also time the detect job on the same frames (--save none and damage,overlay)
        /// beside the engine alone; on by default with --input.
        #[arg(long)]
        end_to_end: bool,
    },
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            let code = e
                .downcast_ref::<nettear::Error>()
                .map_or(1, |e| e.exit_code());
            ExitCode::from(code)
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Detect {
            input,
            out,
            preset,
            config,
            sets,
            save,
            backend,
            adapter,
            size,
            realtime,
            streams,
        } => {
            let config = load_config(preset.as_deref(), config.as_deref(), &sets)?;
            let stdin = input.iter().filter(|i| i.as_os_str() == "-").count();
            if stdin > 1 {
                bail!("stdin (-) can be read only once");
            }
            let inputs = input
                .into_iter()
                .map(|input| match (input.as_os_str() == "-", size) {
                    (true, Some((width, height))) => Ok(Input::Stdin { width, height }),
                    (true, None) => {
                        bail!("reading raw rgb24 frames from stdin (-) needs --size WxH")
                    }
                    (false, Some(_)) if stdin == 0 => {
                        bail!("--size is only for raw rgb24 frames on stdin (-)")
                    }
                    (false, _) => Ok(Input::Path(input)),
                })
                .collect::<Result<Vec<_>>>()?;
            let opts = DetectOptions {
                out,
                config,
                save,
                backend,
                adapter,
                realtime,
            };
            if inputs.len() > 1 {
                return detect_many_cli(&inputs, &opts, streams as usize);
            }
            let source = Source::open(&inputs[0])?;
            let mut bar = Bar::default();
            let summary = detect(source, &opts, &mut |p| bar.update(p));
            bar.finish();
            let s = summary?;
            println!(
                "{} frames ({} skipped{}), {} with damage, {:.1} frames/s on {}; results in {}",
                s.frames_read,
                s.skipped,
                s.dropped
                    .map(|d| format!(", {d} dropped"))
                    .unwrap_or_default(),
                s.frames_with_damage,
                s.timing.fps,
                s.backend.backend,
                opts.out.display()
            );
        }
        Command::Params { preset } => match preset {
            Some(name) => {
                let config = Config::preset(&name)?;
                let about = nettear::config::PRESETS
                    .iter()
                    .find(|(n, _)| *n == name)
                    .map_or("", |(_, about)| about);
                print!("# Preset {name}: {about}.\n{}", config.documented_toml());
            }
            None => print!("{}", Config::default().documented_toml()),
        },
        Command::Adapters => {
            let found = nettear::gpu::context::adapters();
            if found.is_empty() {
                println!(
                    "no GPU adapter (for a software one: apt-get install mesa-vulkan-drivers)"
                );
            }
            for info in found {
                println!("{}", nettear::gpu::context::describe(&info));
            }
        }
        Command::Synth {
            out,
            scene,
            frames,
            size,
            seed,
            tears,
            no_fish,
            dup_rate,
            net,
            hover,
            texture,
        } => {
            let mut p = nettear::synth::scene(&scene)?;
            if let Some(net) = net {
                p.net = match net.to_lowercase().as_str() {
                    "dense" => nettear::synth::NetStyle::Dense,
                    "sparse" => nettear::synth::NetStyle::Sparse,
                    other => anyhow::bail!("unknown --net {other:?}; choose dense or sparse"),
                };
            }
            p.hover |= hover;
            p.frames = frames.map_or(p.frames, |n| n as usize);
            (p.width, p.height) = size.unwrap_or((p.width, p.height));
            p.seed = seed.unwrap_or(p.seed);
            p.tears = tears.unwrap_or(p.tears);
            p.fish &= !no_fish;
            p.dup_rate = dup_rate.unwrap_or(p.dup_rate);
            p.texture = texture.or(p.texture);
            nettear::synth::write_clip(&p, &out)?;
            println!(
                "wrote {} frames of {}x{} with ground truth to {}",
                p.frames,
                p.width,
                p.height,
                out.display()
            );
        }
        Command::Demo {
            out,
            backend,
            adapter,
        } => {
            let opts = DemoOptions {
                backend,
                adapter,
                ..DemoOptions::new(&out)
            };
            let mut bar = Bar::default();
            let report = demo(&opts, &mut |p| bar.update(p));
            bar.finish();
            let r = report?;
            let s = &r.summary;
            println!(
                "demo: {} synthetic frames, {} with damage, {:.1} frames/s on {}",
                s.frames_read, s.frames_with_damage, s.timing.fps, s.backend.backend
            );
            println!("overlays:     {}", out.join("overlay").display());
            println!("damage masks: {}", out.join("damage").display());
            println!("ground truth: {}", r.gt.display());
            println!("regions:      {}", out.join("regions.jsonl").display());
            println!("eval (first {} frames left out):\n{}", opts.skip, r.eval);
            if let Some((pixels, sites)) = &r.confirmed {
                println!("confirmed:    {}", out.join("confirmed").display());
                println!("sites:        {}", out.join("sites.json").display());
                println!("confirmed damage, same frames:\n{pixels}");
                println!("site score:\n{sites}");
            }
        }
        Command::Eval {
            gt,
            pred,
            skip,
            sites,
            json,
        } => {
            let report = nettear::eval::evaluate_dirs(&gt, &pred, skip)?;
            let sites = match sites {
                Some(path) => Some(nettear::eval::evaluate_sites(&gt, &pred, &path)?),
                None => None,
            };
            match (json, sites) {
                (true, None) => println!("{}", serde_json::to_string_pretty(&report)?),
                (true, Some(s)) => println!(
                    "{}",
                    serde_json::to_string_pretty(
                        &serde_json::json!({"pixels": report, "sites": s})
                    )?
                ),
                (false, s) => {
                    println!("{report}");
                    if let Some(s) = s {
                        println!("{s}");
                    }
                }
            }
        }
        Command::Bench {
            backend,
            size,
            frames,
            runs,
            adapter,
            preset,
            config,
            sets,
            json,
            input,
            streams,
            end_to_end,
        } => {
            let streams = match streams {
                Some(list) => list
                    .split(',')
                    .map(|n| match n.trim().parse::<usize>() {
                        Ok(n) if n > 0 => Ok(n),
                        _ => bail!("--streams {list:?}: expected counts of at least 1, e.g. 1,2,4"),
                    })
                    .collect::<Result<Vec<_>>>()?,
                None => Vec::new(),
            };
            let end_to_end = end_to_end || input.is_some();
            let opts = nettear::bench::BenchOptions {
                backends: backend
                    .split(',')
                    .map(|b| b.trim().to_lowercase())
                    .collect(),
                sizes: nettear::bench::parse_sizes(&size)?,
                frames,
                runs,
                adapter,
                config: load_config(preset.as_deref(), config.as_deref(), &sets)?,
                input,
                streams,
                end_to_end,
            };
            let report = nettear::bench::run(&opts, &mut |what| eprintln!("bench: {what}"))?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{report}");
            }
        }
    }
    Ok(())
}

/// `detect a b c -o OUT`: one subfolder per input, a line per input, the first error.
fn detect_many_cli(inputs: &[Input], opts: &DetectOptions, streams: usize) -> Result<()> {
    let names = nettear::detect::input_names(inputs);
    let notice = |i: usize, p: Progress<'_>| {
        if let Progress::Started {
            backend, fallback, ..
        } = p
        {
            if let Some(why) = fallback {
                eprintln!("{}: notice: running on the CPU reference: {why}", names[i]);
            } else if let Some(adapter) = &backend.adapter {
                eprintln!("{}: GPU adapter: {adapter}", names[i]);
            }
        }
    };
    let many = nettear::detect::detect_many(inputs, opts, streams, &notice)?;
    for run in &many.runs {
        match &run.result {
            Ok(s) => println!(
                "{}: {} frames ({} skipped), {} with damage, {:.1} frames/s; results in {}",
                run.input,
                s.frames_read,
                s.skipped,
                s.frames_with_damage,
                s.timing.fps,
                opts.out.join(&run.name).display()
            ),
            Err(e) => println!("{}: failed: {e}", run.input),
        }
    }
    println!(
        "{} inputs, {} at a time: {:.1} frames/s together; summary in {}",
        many.runs.len(),
        many.streams,
        many.fps,
        opts.out.join("summary.json").display()
    );
    match many.error() {
        Some(e) => Err(e.into()),
        None => Ok(()),
    }
}

/// The default config or a preset, a file over it, then `--set` overrides; validated.
fn load_config(preset: Option<&str>, file: Option<&Path>, sets: &[String]) -> Result<Config> {
    let base = match preset {
        Some(name) => Config::preset(name)?,
        None => Config::default(),
    };
    let base = match file {
        Some(path) => base.with_file(path)?,
        None => base,
    };
    Ok(base.with_overrides(sets)?)
}

/// A progress bar with frames/s on stderr, only when stderr is a terminal.
#[derive(Default)]
struct Bar {
    bar: Option<ProgressBar>,
}

impl Bar {
    fn update(&mut self, p: Progress<'_>) {
        match p {
            Progress::Started {
                backend,
                fallback,
                total,
            } => {
                if let Some(why) = fallback {
                    eprintln!("notice: running on the CPU reference: {why}");
                }
                if let Some(adapter) = &backend.adapter {
                    eprintln!("GPU adapter: {adapter}");
                }
                if !std::io::stderr().is_terminal() {
                    return;
                }
                let (bar, template) = match total {
                    Some(n) => (
                        ProgressBar::new(n),
                        "{bar:40} {pos}/{len} frames, {per_sec} {msg}",
                    ),
                    None => (
                        ProgressBar::new_spinner(),
                        "{spinner} {pos} frames, {per_sec} {msg}",
                    ),
                };
                bar.set_style(ProgressStyle::with_template(template).expect("valid template"));
                self.bar = Some(bar);
            }
            Progress::Frame(r) => {
                if let Some(bar) = &self.bar {
                    bar.inc(1);
                    if !r.regions.is_empty() {
                        bar.set_message(format!("damage in frame {}", r.index));
                    }
                }
            }
        }
    }

    fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}
