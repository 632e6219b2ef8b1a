//! The detect job as a pipeline of threads (issue 11): its outputs equal a one-frame-at-a-
//! time run written by hand through the library, in input order, on both engines; several
//! inputs into one subfolder each, sharing one device; `--realtime` drops and latency;
//! memory that does not grow with the clip. Clips are small (96x64, 64x48) and short.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use nettear::io::{Input, OutputDir, Save, Source};
use nettear::pipeline::Pipeline;
use nettear::select::{make_backend, BackendChoice};
use nettear::synth::{SynthClip, SynthParams};
use nettear::Config;

mod common;
use common::cli::{frame, json, lines, nettear, stderr};

fn tmp(name: &str) -> PathBuf {
    common::cli::tmp("jobs", name)
}

fn assert_ok(o: &Output) {
    assert!(o.status.success(), "nettear failed: {}", stderr(o));
}

/// A synthetic clip with duplicates (skipped frames), update and non-update frames, fish and
/// tears, as PNG files in `dir/frames`.
fn clip_folder(dir: &Path, frames: usize, seed: u64) -> PathBuf {
    let folder = dir.join("frames");
    std::fs::create_dir_all(&folder).unwrap();
    let clip = SynthClip::new(SynthParams {
        frames,
        width: 96,
        height: 64,
        seed,
        dup_rate: 0.25,
        hover: true,
        ..SynthParams::default()
    });
    for i in 0..clip.len() {
        let (f, _) = clip.frame(i);
        image::RgbImage::from_raw(f.width as u32, f.height as u32, f.data.clone())
            .unwrap()
            .save(folder.join(format!("{i:04}.png")))
            .unwrap();
    }
    folder
}

/// What the job wrote before it was a pipeline: every frame processed, then written, one at
/// a time on this thread, through the same library calls.
fn sequential(input: &Path, out: &Path, config: &Config, save: Save, backend: BackendChoice) {
    let mut pipeline = Pipeline::new(make_backend(backend, None, config).unwrap(), config);
    let mut dir = OutputDir::create_columns(
        out,
        save,
        config.confirm.enabled,
        config.pitch.enabled,
        config.assess.enabled,
    )
    .unwrap();
    for input in Source::open(&Input::Path(input.to_path_buf())).unwrap() {
        let input = input.unwrap();
        let r = pipeline.process(&input.frame, save.want()).unwrap();
        dir.write_frame(&input.frame, &r, &input.source).unwrap();
    }
    if config.confirm.enabled {
        dir.write_sites(pipeline.sites()).unwrap();
    }
    if let Some(cov) = pipeline.coverage() {
        dir.write_coverage(&cov.map(pipeline.sites())).unwrap();
    }
}

/// Every file under `dir` but the summaries (their timings differ), by relative path.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut found = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap().flatten() {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else if path.file_name().unwrap() != "summary.json" {
                let rel = path.strip_prefix(dir).unwrap().display().to_string();
                found.insert(rel, std::fs::read(&path).unwrap());
            }
        }
    }
    found
}

fn assert_same_files(a: &Path, b: &Path) {
    let (fa, fb) = (files(a), files(b));
    assert_eq!(
        fa.keys().collect::<Vec<_>>(),
        fb.keys().collect::<Vec<_>>(),
        "{} and {} hold different files",
        a.display(),
        b.display()
    );
    for (name, bytes) in &fa {
        assert!(bytes == &fb[name], "{name} differs");
    }
}

/// Regions lines numbered 0, 1, 2, … and the CSV rows in the same order.
fn assert_in_order(out: &Path, frames: usize) {
    let regions = lines(&out.join("regions.jsonl"));
    assert_eq!(regions.len(), frames);
    for (i, line) in regions.iter().enumerate() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_eq!(v["frame"], i as u64, "{line}");
    }
    let csv = lines(&out.join("indicators.csv"));
    for (i, row) in csv[1..].iter().enumerate() {
        assert_eq!(row.split(',').next(), Some(i.to_string().as_str()), "{row}");
    }
}

fn have_gpu() -> bool {
    common::gpu().is_some()
}

/// The pipelined job writes exactly what the one-frame-at-a-time run writes, in input
/// order: default config and the adaptive preset, duplicates and update frames included,
/// every image kind, on the CPU reference and the GPU engine.
#[test]
fn outputs_equal_the_sequential_run_in_input_order() {
    let root = tmp("equal");
    let frames = clip_folder(&root, 16, 3);
    let save: Save = "damage,overlay,fg,confirmed,assessable".parse().unwrap();
    let mut engines = vec![BackendChoice::Cpu];
    if have_gpu() {
        engines.push(BackendChoice::Gpu);
    }
    for preset in ["default", "adaptive"] {
        let config = match preset {
            "default" => Config::default(),
            name => Config::preset(name).unwrap(),
        };
        for &backend in &engines {
            let name = format!("{preset}-{backend:?}");
            let (piped, seq) = (root.join(&name), root.join(format!("{name}-seq")));
            let mut args = vec![
                "detect",
                frames.to_str().unwrap(),
                "-o",
                piped.to_str().unwrap(),
                "--save",
                "damage,overlay,fg,confirmed,assessable",
                "--backend",
                if backend == BackendChoice::Gpu {
                    "gpu"
                } else {
                    "cpu"
                },
            ];
            if preset != "default" {
                args.extend(["--preset", preset]);
            }
            assert_ok(&nettear(&args));
            sequential(&frames, &seq, &config, save, backend);
            assert_in_order(&piped, 16);
            let s = json(&piped.join("summary.json"));
            assert_eq!(s["finished"], true, "{s}");
            assert!(
                s["skipped"].as_u64().unwrap() > 0,
                "the clip has duplicates: {s}"
            );
            assert_same_files(&piped, &seq);
        }
    }
}

/// Feeds `n` raw frames of 64x48 to a run's stdin as fast as the pipe takes them.
fn run_stdin(args: &[&str], n: usize) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_nettear"))
        .args(args)
        .args(["--size", "64x48", "--backend", "cpu"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut input = child.stdin.take().unwrap();
    let frames: Vec<Vec<u8>> = (0..8).map(|i| frame(i, 64, 48)).collect();
    let feed = std::thread::spawn(move || {
        for i in 0..n {
            if input.write_all(&frames[i % frames.len()]).is_err() {
                break;
            }
        }
    });
    let o = child.wait_with_output().unwrap();
    feed.join().unwrap();
    o
}

/// `--realtime` on a source faster than the engine: frames are dropped, each recorded in
/// order among the processed ones, counted in summary.json, and every processed frame has
/// its latency; no more than 3 frames are held. Without it, nothing is dropped.
#[test]
fn realtime_drops_frames_it_cannot_keep_up_with_and_records_them() {
    let root = tmp("realtime");
    let n = 400;
    let out = root.join("rt");
    let o = run_stdin(
        &[
            "detect",
            "-",
            "-o",
            out.to_str().unwrap(),
            "--realtime",
            "--save",
            "damage,overlay,stages",
        ],
        n,
    );
    assert_ok(&o);
    let s = json(&out.join("summary.json"));
    let dropped = s["dropped"].as_u64().unwrap();
    let read = s["frames_read"].as_u64().unwrap();
    assert!(dropped > 0, "a pipe is faster than the stages images: {s}");
    assert_eq!(read + dropped, n as u64, "{s}");
    let regions = lines(&out.join("regions.jsonl"));
    assert_eq!(regions.len(), n, "one line per input frame");
    let mut processed = Vec::new();
    for (i, line) in regions.iter().enumerate() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_eq!(v["frame"], i as u64, "{line}");
        if v["dropped"] == true {
            assert!(!out.join("damage").join(format!("{i:06}.png")).exists());
        } else {
            processed.push(i);
        }
    }
    assert_eq!(processed.len() as u64, read);
    assert_eq!(
        *processed.last().unwrap(),
        n - 1,
        "the last frame is never dropped"
    );
    let csv = lines(&out.join("indicators.csv"));
    assert!(csv[0].ends_with(",latency_ms"), "{}", csv[0]);
    assert_eq!(csv.len() - 1, processed.len());
    for (row, &i) in csv[1..].iter().zip(&processed) {
        assert_eq!(row.split(',').next().unwrap(), i.to_string());
        let ms: f64 = row.rsplit(',').next().unwrap().parse().unwrap();
        assert!(ms >= 0.0, "{row}");
    }
    let latency = &s["latency"];
    assert!(latency["max_in_flight"].as_u64().unwrap() <= 3, "{s}");
    assert!(latency["max_ms"].as_f64().unwrap() >= latency["mean_ms"].as_f64().unwrap());

    // The same stream without --realtime: every frame, no latency column.
    let out = root.join("all");
    assert_ok(&run_stdin(
        &["detect", "-", "-o", out.to_str().unwrap(), "--save", "none"],
        n,
    ));
    let s = json(&out.join("summary.json"));
    assert_eq!(s["frames_read"], n as u64);
    assert!(s.get("dropped").is_none(), "{s}");
    assert!(!lines(&out.join("indicators.csv"))[0].contains("latency"));
}

/// Peak memory does not grow with the clip: 10x the frames of a stdin stream, within a few
/// MiB of the short run's peak (back-pressure holds the reader; nothing is kept per frame).
#[test]
fn memory_stays_bounded_on_a_long_stream() {
    let root = tmp("memory");
    let mut peaks = Vec::new();
    for n in [300, 3000] {
        let out = root.join(format!("n{n}"));
        let o = run_stdin(
            &[
                "detect",
                "-",
                "-o",
                out.to_str().unwrap(),
                "--save",
                "damage",
            ],
            n,
        );
        assert_ok(&o);
        let s = json(&out.join("summary.json"));
        assert_eq!(s["frames_read"], n as u64);
        match s["timing"]["peak_rss_mib"].as_f64() {
            Some(mib) => peaks.push(mib),
            None => {
                eprintln!("SKIPPED: no peak RSS on this OS");
                return;
            }
        }
    }
    assert!(
        peaks[1] <= peaks[0] + 8.0,
        "peak RSS {:.1} MiB after 300 frames, {:.1} MiB after 3000",
        peaks[0],
        peaks[1]
    );
}

/// Several inputs: one subfolder each (names made unique), each the same as a run on that
/// input alone, a failing input recorded with its name while the others finish, and a
/// top-level summary. On the GPU, the pipelines share one device.
#[test]
fn several_inputs_run_side_by_side_into_one_folder_each() {
    let root = tmp("many");
    let a = clip_folder(&root.join("a"), 8, 1);
    let b = clip_folder(&root.join("b"), 8, 2);
    let bad = root.join("bad");
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::copy(a.join("0000.png"), bad.join("0000.png")).unwrap();
    std::fs::write(bad.join("0001.png"), b"not a png").unwrap();
    let backends: &[&str] = if have_gpu() {
        &["cpu", "gpu"]
    } else {
        &["cpu"]
    };
    for &backend in backends {
        let out = root.join(format!("out-{backend}"));
        let o = nettear(&[
            "detect",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            bad.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--backend",
            backend,
            "--streams",
            "2",
        ]);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains("1 of 3 inputs failed") && err.contains("bad"),
            "{err}"
        );
        let s = json(&out.join("summary.json"));
        let inputs = s["inputs"].as_array().unwrap();
        let names: Vec<&str> = inputs.iter().map(|i| i["name"].as_str().unwrap()).collect();
        assert_eq!(names, ["frames", "frames-2", "bad"], "{s}");
        assert_eq!(s["finished"], false);
        assert_eq!(inputs[2]["finished"], false);
        assert!(
            inputs[2]["error"].as_str().unwrap().contains("0001.png"),
            "{s}"
        );
        for (i, input) in [&a, &b].into_iter().enumerate() {
            assert_eq!(inputs[i]["finished"], true, "{s}");
            assert_eq!(inputs[i]["frames_read"], 8);
            let alone = root.join(format!("alone-{backend}-{i}"));
            assert_ok(&nettear(&[
                "detect",
                input.to_str().unwrap(),
                "-o",
                alone.to_str().unwrap(),
                "--backend",
                "cpu",
            ]));
            // GPU = CPU bit for bit, so two GPU pipelines on one device must match the CPU.
            assert_same_files(&out.join(names[i]), &alone);
        }
        let bad_out = json(&out.join("bad").join("summary.json"));
        assert_eq!(bad_out["frames_read"], 1, "{bad_out}");
    }
}
