//! End-to-end tests of the `nettear` binary: every input kind, the files a run writes, and
//! what a user sees when the input or the config is wrong. Frames are small (64x48) and few so
//! the CPU backend keeps these quick.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use nettear::Config;

mod common;
use common::cli::{frame, have_ffmpeg, json, lines, nettear, stderr};

const W: usize = 64;
const H: usize = 48;

fn tmp(name: &str) -> PathBuf {
    common::cli::tmp("cli", name)
}

fn nettear_stdin(args: &[&str], input: &[u8]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_nettear"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run nettear");
    child.stdin.take().unwrap().write_all(input).unwrap();
    child.wait_with_output().unwrap()
}

fn assert_ok(o: &Output) {
    assert!(o.status.success(), "nettear failed: {}", stderr(o));
}

/// Fails with exit code 1 and an `error:` line containing every needle.
fn assert_error(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("error: "), "{err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}: {err}");
    }
}

fn save_png(path: &Path, data: &[u8], w: usize, h: usize) {
    image::RgbImage::from_raw(w as u32, h as u32, data.to_vec())
        .unwrap()
        .save(path)
        .unwrap();
}

/// `n` frames as `frame_<i>.png` (not zero-padded, so only natural order reads them right).
fn frame_folder(name: &str, n: usize) -> PathBuf {
    let dir = tmp(name).join("frames");
    std::fs::create_dir_all(&dir).unwrap();
    for i in 0..n {
        save_png(&dir.join(format!("frame_{i}.png")), &frame(i, W, H), W, H);
    }
    dir
}

/// The lines of a log without the `source` field (file name, timestamp or none), which
/// differs between input kinds while everything else must agree.
fn without_source(path: &Path) -> Vec<String> {
    lines(path)
        .into_iter()
        .map(
            |line| match serde_json::from_str::<serde_json::Value>(&line) {
                Ok(serde_json::Value::Object(mut v)) => {
                    assert!(v.remove("source").is_some(), "{line}");
                    serde_json::Value::Object(v).to_string()
                }
                _ => {
                    let mut cells: Vec<&str> = line.split(',').collect();
                    assert!(cells.len() > 1 && !cells[0].is_empty(), "{line}");
                    cells.remove(1);
                    cells.join(",")
                }
            },
        )
        .collect()
}

/// Checks that OUT holds complete results for exactly `frames` input frames.
fn assert_complete(out: &Path, frames: usize) {
    let regions = lines(&out.join("regions.jsonl"));
    assert_eq!(regions.len(), frames);
    for (i, line) in regions.iter().enumerate() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_eq!(v["frame"], i as u64);
        if v["skipped"] == false {
            for dir in ["damage", "overlay"] {
                let png = out.join(dir).join(format!("{i:06}.png"));
                let img = image::open(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
                assert_eq!((img.width(), img.height()), (W as u32, H as u32));
            }
        }
    }
    assert_eq!(lines(&out.join("indicators.csv")).len(), frames + 1);
    let leftovers: Vec<_> = std::fs::read_dir(out)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn folder_run_writes_every_output() {
    let frames = frame_folder("folder", 4);
    let out = frames.parent().unwrap().join("out");
    let o = nettear(&[
        "detect",
        frames.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
        "--save",
        "damage,fg,overlay,stages",
    ]);
    assert_ok(&o);
    assert_complete(&out, 4);
    let s = json(&out.join("summary.json"));
    assert_eq!(s["frames_read"], 4);
    assert_eq!(s["finished"], true);
    assert_eq!(s["backend"]["backend"], "cpu");
    assert!(s.get("error").is_none());
    assert_eq!(
        s["accepted"].as_u64().unwrap() + s["skipped"].as_u64().unwrap(),
        4
    );
    assert!(s["timing"]["fps"].as_f64().unwrap() > 0.0);
    let used: Config = serde_json::from_value(s["config"].clone()).unwrap();
    assert_eq!(used, Config::default(), "summary holds the config used");
    let fg = image::open(out.join("fg/000000.png")).unwrap().into_luma8();
    assert!(fg.pixels().all(|p| p.0[0] == 0 || p.0[0] == 255));
    // Header and rows agree, and the first frame is accepted.
    let csv = lines(&out.join("indicators.csv"));
    let columns = csv[0].split(',').count();
    assert!(csv.iter().all(|l| l.split(',').count() == columns));
    assert!(csv[1].starts_with("0,frame_0.png,0,0,"), "{}", csv[1]);
}

#[test]
fn overlay_changes_pixels_only_in_damage_and_its_marks() {
    let frames = frame_folder("overlay", 2);
    let out = frames.parent().unwrap().join("out");
    // The thesis's overlay (confirmation draws its own, tested in io::overlay).
    assert_ok(&nettear(&[
        "detect",
        frames.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
        "--set",
        "confirm.enabled=false",
    ]));
    let input = image::open(frames.join("frame_0.png")).unwrap().into_rgb8();
    let damage = image::open(out.join("damage/000000.png"))
        .unwrap()
        .into_luma8();
    let overlay = image::open(out.join("overlay/000000.png"))
        .unwrap()
        .into_rgb8();
    let first: serde_json::Value =
        serde_json::from_str(&lines(&out.join("regions.jsonl"))[0]).unwrap();
    let crosses: Vec<(i64, i64)> = first["regions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let c = &r["centroid"];
            let x = c[0].as_f64().unwrap().round() as i64;
            let y = c[1].as_f64().unwrap().round() as i64;
            (x, y)
        })
        .collect();
    let on_cross = |x: i64, y: i64| {
        crosses
            .iter()
            .any(|&(cx, cy)| (x == cx && (y - cy).abs() <= 3) || (y == cy && (x - cx).abs() <= 3))
    };
    let mut tinted = 0;
    for (x, y, p) in overlay.enumerate_pixels() {
        let src = input.get_pixel(x, y);
        if damage.get_pixel(x, y).0[0] == 255 {
            tinted += 1;
            assert_ne!(p, src, "damage pixel ({x},{y}) not marked");
        } else if !on_cross(x as i64, y as i64) {
            assert_eq!(p, src, "pixel ({x},{y}) outside damage changed");
        }
    }
    let regions = first["regions"].as_array().unwrap();
    assert_eq!(tinted > 0, !regions.is_empty());
}

#[test]
fn pixel_formats_are_converted() {
    let dir = tmp("formats").join("frames");
    std::fs::create_dir_all(&dir).unwrap();
    let grey =
        image::GrayImage::from_fn(W as u32, H as u32, |x, y| image::Luma([(x * 3 + y) as u8]));
    grey.save(dir.join("a1.png")).unwrap();
    let rgba = image::RgbaImage::from_fn(W as u32, H as u32, |x, _| {
        image::Rgba([x as u8 * 4, 9, 200, 7])
    });
    rgba.save(dir.join("a2.png")).unwrap();
    let deep = image::ImageBuffer::<image::Rgb<u16>, _>::from_fn(W as u32, H as u32, |x, y| {
        image::Rgb([x as u16 * 1000, y as u16 * 1300, 65535])
    });
    deep.save(dir.join("a3.png")).unwrap();
    let grey_alpha =
        image::GrayAlphaImage::from_fn(W as u32, H as u32, |_, y| image::LumaA([y as u8 * 5, 255]));
    grey_alpha.save(dir.join("a4.png")).unwrap();
    let out = dir.parent().unwrap().join("out");
    let o = nettear(&[
        "detect",
        dir.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert_ok(&o);
    assert_eq!(lines(&out.join("regions.jsonl")).len(), 4);
}

#[test]
fn stdin_raw_frames_match_the_folder_and_a_partial_frame_fails() {
    let frames = frame_folder("stdin", 3);
    let root = frames.parent().unwrap();
    let (by_folder, by_stdin) = (root.join("folder"), root.join("stdin"));
    let run = |input: &str, out: &Path, bytes: &[u8]| {
        let mut args = vec![
            "detect",
            input,
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
        ];
        if input == "-" {
            args.extend(["--size", "64x48"]);
        }
        nettear_stdin(&args, bytes)
    };
    assert_ok(&run(frames.to_str().unwrap(), &by_folder, &[]));
    let mut raw: Vec<u8> = (0..3).flat_map(|i| frame(i, W, H)).collect();
    assert_ok(&run("-", &by_stdin, &raw));
    for f in ["regions.jsonl", "indicators.csv"] {
        assert_eq!(
            without_source(&by_folder.join(f)),
            without_source(&by_stdin.join(f)),
            "{f}"
        );
    }

    // Half a fourth frame: the three whole ones are kept, the error names frame 3.
    raw.extend_from_slice(&frame(3, W, H)[..100]);
    let partial = root.join("partial");
    let o = run("-", &partial, &raw);
    assert_error(&o, &["frame 3 (stdin", "got 100 of 9216 bytes"]);
    assert_complete(&partial, 3);
    let s = json(&partial.join("summary.json"));
    assert!(s["error"].as_str().unwrap().contains("frame 3"));
    assert_eq!(s["finished"], false);

    // No --size, or --size on a path: usage mistakes the CLI explains.
    let o = nettear(&["detect", "-", "-o", partial.to_str().unwrap()]);
    assert_error(&o, &["needs --size"]);
    let o = run("-", &root.join("nothing"), &[]);
    assert_error(&o, &["has no frames"]);
    let o = nettear(&[
        "detect",
        frames.to_str().unwrap(),
        "-o",
        "x",
        "--size",
        "4x4",
    ]);
    assert_error(&o, &["--size is only for raw"]);
}

#[test]
fn unreadable_image_midway_keeps_earlier_frames() {
    let frames = frame_folder("unreadable", 5);
    std::fs::write(frames.join("frame_2.png"), b"this is not a png").unwrap();
    let out = frames.parent().unwrap().join("out");
    let o = nettear(&[
        "detect",
        frames.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert_error(&o, &["frame 2 (", "frame_2.png", "cannot decode image"]);
    assert_complete(&out, 2);
    let s = json(&out.join("summary.json"));
    assert_eq!(s["frames_read"], 2);
    assert_eq!(s["finished"], false);
    assert!(s["error"].as_str().unwrap().contains("frame_2.png"), "{s}");
}

#[test]
fn frames_that_change_size_are_named() {
    let frames = frame_folder("resize", 2);
    save_png(&frames.join("frame_2.png"), &frame(2, 32, 24), 32, 24);
    let out = frames.parent().unwrap().join("out");
    let o = nettear(&[
        "detect",
        frames.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert_error(
        &o,
        &[
            "frame 2 (",
            "frame_2.png",
            "32x24 but the clip started at 64x48",
        ],
    );
    assert_complete(&out, 2);
}

#[test]
fn bad_inputs_say_what_is_wrong() {
    let root = tmp("bad");
    let out = root.join("out");
    let out = out.to_str().unwrap();

    let missing = root.join("no-such-folder");
    let o = nettear(&["detect", missing.to_str().unwrap(), "-o", out]);
    assert_error(&o, &["no-such-folder", "does not exist"]);
    assert!(
        !root.join("out").exists(),
        "nothing is written for an input that cannot open"
    );

    let empty = root.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    std::fs::write(empty.join("readme.txt"), "no images here").unwrap();
    let o = nettear(&["detect", empty.to_str().unwrap(), "-o", out]);
    assert_error(&o, &["no images", "empty"]);

    let zero = root.join("zero");
    std::fs::create_dir_all(&zero).unwrap();
    std::fs::write(zero.join("000000.png"), b"").unwrap();
    let o = nettear(&[
        "detect",
        zero.to_str().unwrap(),
        "-o",
        out,
        "--backend",
        "cpu",
    ]);
    assert_error(&o, &["frame 0 (", "000000.png", "empty (0 bytes)"]);

    let o = nettear(&["detect", "-", "-o", out, "--size", "64x0"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "usage errors exit with 2: {}",
        stderr(&o)
    );
    let o = nettear(&["detect", zero.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "missing -o is a usage error");
}

#[test]
fn invalid_config_names_the_field() {
    let frames = frame_folder("config", 1);
    let out = frames.parent().unwrap().join("out");
    let (f, o) = (frames.to_str().unwrap(), out.to_str().unwrap());
    let r = nettear(&["detect", f, "-o", o, "--set", "tmcsu.sampling=0"]);
    assert_error(&r, &["tmcsu.sampling"]);
    assert!(!out.exists(), "a bad config writes nothing");
    let r = nettear(&["detect", f, "-o", o, "--set", "damage.radios=3"]);
    assert_error(&r, &["damage.radios", "unknown key"]);
    let file = frames.parent().unwrap().join("bad.toml");
    std::fs::write(&file, "[damage]\nradius = 500\n").unwrap();
    let r = nettear(&["detect", f, "-o", o, "--config", file.to_str().unwrap()]);
    assert_error(&r, &["damage.radius"]);
}

#[test]
fn params_of_a_preset_parse_back_as_that_preset() {
    for name in ["thesis", "adaptive"] {
        let o = nettear(&["params", "--preset", name]);
        assert_ok(&o);
        let text = String::from_utf8(o.stdout).unwrap();
        assert!(text.starts_with(&format!("# Preset {name}: ")), "{text}");
        assert_eq!(
            Config::from_toml_str(&text, "params").unwrap(),
            Config::preset(name).unwrap()
        );
    }
    assert_error(
        &nettear(&["params", "--preset", "nope"]),
        &["--preset = nope"],
    );
}

#[test]
fn params_parse_back_as_the_default_config() {
    let o = nettear(&["params"]);
    assert_ok(&o);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.lines().any(|l| l.starts_with('#')), "documented");
    assert_eq!(
        Config::from_toml_str(&text, "params").unwrap(),
        Config::default()
    );
}

#[test]
fn rerun_replaces_the_previous_results() {
    let frames = frame_folder("rerun", 3);
    let out = frames.parent().unwrap().join("out");
    let args = |f: &Path| {
        vec![
            "detect".to_string(),
            f.display().to_string(),
            "-o".into(),
            out.display().to_string(),
            "--backend".into(),
            "cpu".into(),
        ]
    };
    let run = |f: &Path| {
        let a = args(f);
        nettear(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    assert_ok(&run(&frames));
    std::fs::write(out.join("damage").join("notes.txt"), "mine").unwrap();
    std::fs::remove_file(frames.join("frame_2.png")).unwrap();
    assert_ok(&run(&frames));
    assert_complete(&out, 2);
    assert!(
        !out.join("damage/000002.png").exists(),
        "stale frame removed"
    );
    assert!(
        out.join("damage/notes.txt").exists(),
        "other files are left alone"
    );
}

#[test]
fn video_decodes_like_the_same_frames_as_images() {
    if !have_ffmpeg() {
        return;
    }
    let frames = frame_folder("video", 4);
    let root = frames.parent().unwrap();
    let video = root.join("clip.mkv");
    // Lossless FFV1, so the decoded frames equal the images bit for bit.
    let mut enc = Command::new("ffmpeg")
        .args([
            "-v", "error", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", "64x48", "-r", "10",
        ])
        .args(["-i", "-", "-c:v", "ffv1", "-y"])
        .arg(&video)
        .stdin(Stdio::piped())
        .spawn()
        .unwrap();
    let raw: Vec<u8> = (0..4).flat_map(|i| frame(i, W, H)).collect();
    enc.stdin.take().unwrap().write_all(&raw).unwrap();
    assert!(enc.wait().unwrap().success(), "ffmpeg encode");

    let (by_video, by_folder) = (root.join("by-video"), root.join("by-folder"));
    for (input, out) in [(&video, &by_video), (&frames, &by_folder)] {
        let o = nettear(&[
            "detect",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
        ]);
        assert_ok(&o);
    }
    assert_complete(&by_video, 4);
    for f in ["regions.jsonl", "indicators.csv"] {
        assert_eq!(
            without_source(&by_folder.join(f)),
            without_source(&by_video.join(f)),
            "{f}"
        );
    }

    let broken = root.join("broken.mp4");
    std::fs::write(&broken, b"not a video at all").unwrap();
    let o = nettear(&[
        "detect",
        broken.to_str().unwrap(),
        "-o",
        by_video.to_str().unwrap(),
    ]);
    assert_error(&o, &["broken.mp4", "FFmpeg can read"]);
}

#[test]
fn synth_then_detect_then_eval() {
    let root = tmp("synth");
    let (clip, out) = (root.join("clip"), root.join("out"));
    let o = nettear(&[
        "synth",
        clip.to_str().unwrap(),
        "--frames",
        "8",
        "--size",
        "64x48",
        "--seed",
        "3",
        "--tears",
        "1",
        "--no-fish",
        "--dup-rate",
        "0",
    ]);
    assert_ok(&o);
    for dir in ["frames", "gt"] {
        assert_eq!(
            std::fs::read_dir(clip.join(dir)).unwrap().count(),
            8,
            "{dir}"
        );
    }
    let frames = clip.join("frames");
    let o = nettear(&[
        "detect",
        frames.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert_ok(&o);
    assert_complete(&out, 8);
    let (gt, pred) = (clip.join("gt"), out.join("damage"));
    let eval = |extra: &[&str]| {
        let mut args = vec![
            "eval",
            "--gt",
            gt.to_str().unwrap(),
            "--pred",
            pred.to_str().unwrap(),
        ];
        args.extend(extra);
        nettear(&args)
    };
    let o = eval(&["--skip", "2", "--json"]);
    assert_ok(&o);
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(report.is_object(), "{report}");
    let o = eval(&[]);
    assert_ok(&o);
    assert!(!o.stdout.is_empty());
    assert_error(
        &nettear(&["eval", "--gt", "/no/such/gt", "--pred", "/no/such/pred"]),
        &["/no/such/gt"],
    );
}

#[test]
fn demo_runs_in_memory_and_scores_its_ground_truth() {
    use nettear::detect::{demo, DemoOptions};
    use nettear::select::BackendChoice;
    let dir = tmp("demo");
    let mut opts = DemoOptions::new(&dir);
    (opts.synth.frames, opts.synth.width, opts.synth.height) = (16, 96, 64);
    (opts.skip, opts.backend) = (4, BackendChoice::Cpu);
    let mut seen = 0;
    let r = demo(&opts, &mut |p| {
        seen += matches!(p, nettear::detect::Progress::Frame(_)) as u64
    })
    .unwrap();
    assert_eq!((r.summary.frames_read, seen), (16, 16));
    assert_eq!(std::fs::read_dir(&r.gt).unwrap().count(), 16);
    assert_eq!(lines(&dir.join("regions.jsonl")).len(), 16);
    assert!(dir.join("overlay/000000.png").exists());
    assert!(!r.eval.to_string().is_empty());
}

#[test]
fn backends_agree_and_auto_says_what_it_chose() {
    let frames = frame_folder("backends", 3);
    let root = frames.parent().unwrap();
    let run = |backend: &str, out: &Path| {
        let f = frames.to_str().unwrap();
        nettear(&[
            "detect",
            f,
            "-o",
            out.to_str().unwrap(),
            "--backend",
            backend,
        ])
    };
    let (cpu, auto, gpu) = (root.join("cpu"), root.join("auto"), root.join("gpu"));
    assert_ok(&run("cpu", &cpu));
    let o = run("auto", &auto);
    assert_ok(&o);
    let s = json(&auto.join("summary.json"));
    if common::gpu().is_some() {
        // auto takes any adapter, a software one (lavapipe) included.
        assert_eq!(s["backend"]["backend"], "gpu", "{s}");
    }
    if let Some(why) = s.get("fallback") {
        assert_eq!(s["backend"]["backend"], "cpu");
        let notice = format!(
            "notice: running on the CPU reference: {}",
            why.as_str().unwrap()
        );
        assert!(stderr(&o).contains(&notice), "{}", stderr(&o));
    }
    for f in ["regions.jsonl", "indicators.csv"] {
        assert_eq!(lines(&cpu.join(f)), lines(&auto.join(f)), "auto: {f}");
    }
    if common::gpu().is_some() {
        assert_ok(&run("gpu", &gpu));
        let s = json(&gpu.join("summary.json"));
        assert_eq!(s["backend"]["backend"], "gpu");
        assert!(s["backend"]["adapter"].is_string());
        for f in ["regions.jsonl", "indicators.csv"] {
            assert_eq!(lines(&cpu.join(f)), lines(&gpu.join(f)), "gpu: {f}");
        }
    }
    let f = frames.to_str().unwrap();
    let o = nettear(&[
        "detect",
        f,
        "-o",
        "x",
        "--backend",
        "cpu",
        "--adapter",
        "any",
    ]);
    assert_error(&o, &["no meaning with --backend cpu"]);
}

#[test]
fn confirmation_adds_its_outputs_and_switches_off_whole() {
    let frames = frame_folder("confirm", 3);
    let run = |name: &str, extra: &[&str]| {
        let out = frames.parent().unwrap().join(name);
        let mut args = vec![
            "detect",
            frames.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
            "--save",
            "damage,overlay,confirmed",
        ];
        args.extend_from_slice(extra);
        assert_ok(&nettear(&args));
        out
    };
    let on = run("on", &[]);
    let off = run("off", &["--set", "confirm.enabled=false"]);
    let header = |out: &std::path::Path| lines(&out.join("indicators.csv"))[0].clone();
    assert!(header(&on).ends_with(",confirmed"), "{}", header(&on));
    assert!(!header(&off).contains("confirmed"));
    assert!(on.join("sites.json").is_file() && !off.join("sites.json").exists());
    let sites: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(on.join("sites.json")).unwrap()).unwrap();
    assert!(sites["sites"].is_array());
    assert_eq!(on.join("confirmed").read_dir().unwrap().count(), 3);
    assert!(!off.join("confirmed").exists());
    for (a, b) in lines(&on.join("regions.jsonl"))
        .iter()
        .zip(lines(&off.join("regions.jsonl")))
    {
        let (a, b): (serde_json::Value, serde_json::Value) = (
            serde_json::from_str(a).unwrap(),
            serde_json::from_str(&b).unwrap(),
        );
        for (ra, rb) in a["regions"]
            .as_array()
            .unwrap()
            .iter()
            .zip(b["regions"].as_array().unwrap())
        {
            assert!(ra["confirmed"].is_boolean() && ra.get("site").is_some());
            assert!(rb.get("confirmed").is_none() && rb.get("site").is_none());
            assert_eq!(ra["bbox"], rb["bbox"]);
        }
    }
    // The thesis's damage masks do not change.
    for f in ["000000.png", "000001.png", "000002.png"] {
        let read = |o: &std::path::Path| std::fs::read(o.join("damage").join(f)).unwrap();
        assert_eq!(read(&on), read(&off));
    }
}

#[test]
fn the_assessable_area_adds_its_outputs_and_switches_off_whole() {
    let frames = frame_folder("assess", 3);
    let run = |name: &str, extra: &[&str]| {
        let out = frames.parent().unwrap().join(name);
        let mut args = vec![
            "detect",
            frames.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
            "--save",
            "damage,overlay,assessable",
        ];
        args.extend_from_slice(extra);
        assert_ok(&nettear(&args));
        out
    };
    let on = run("on", &["--set", "assess.enabled=true"]);
    let alone = run(
        "alone",
        &[
            "--set",
            "assess.enabled=true",
            "--set",
            "confirm.enabled=false",
        ],
    );
    let off = run("off", &[]);
    let header = |out: &std::path::Path| lines(&out.join("indicators.csv"))[0].clone();
    assert!(
        header(&on).ends_with(",confirmed,assessable"),
        "{}",
        header(&on)
    );
    assert!(header(&alone).ends_with(",assessable"));
    assert!(!header(&off).contains("assessable"));
    for out in [&on, &alone] {
        assert_eq!(out.join("assessable").read_dir().unwrap().count(), 3);
        assert!(out.join("coverage.png").is_file());
        let s = json(&out.join("summary.json"));
        let cov = &s["coverage"];
        assert!(
            cov["assessed_px"].is_u64() && cov["segments"].is_array(),
            "{s}"
        );
        assert_eq!(s["save"]["assessable"], true);
        for line in lines(&out.join("regions.jsonl")) {
            let v: serde_json::Value = serde_json::from_str(&line).unwrap();
            for r in v["regions"].as_array().unwrap() {
                assert!(r["edge"].is_boolean() && r["assessed"].is_boolean(), "{r}");
            }
        }
    }
    assert!(!off.join("assessable").exists() && !off.join("coverage.png").exists());
    let s = json(&off.join("summary.json"));
    // Asked for, but nothing to save with the stage off.
    assert!(s.get("coverage").is_none() && s["save"]["assessable"] == true);
    for line in lines(&off.join("regions.jsonl")) {
        assert!(!line.contains("\"edge\"") && !line.contains("\"assessed\""));
    }
    // The thesis's damage masks do not change.
    for f in ["000000.png", "000001.png", "000002.png"] {
        let read = |o: &std::path::Path| std::fs::read(o.join("damage").join(f)).unwrap();
        assert_eq!(read(&on), read(&off));
    }
}

/// The coverage counts mesh openings at the pass's median measured pitch, and none without
/// a pitch (`pitch.enabled` off).
#[test]
fn coverage_counts_openings_at_the_measured_pitch() {
    let root = tmp("openings");
    let clip = root.join("clip");
    assert_ok(&nettear(&[
        "synth",
        clip.to_str().unwrap(),
        "--frames",
        "8",
        "--size",
        "320x180",
        "--seed",
        "2",
        "--dup-rate",
        "0",
    ]));
    let run = |name: &str, pitch: &str| {
        let out = root.join(name);
        assert_ok(&nettear(&[
            "detect",
            clip.join("frames").to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
            "--save",
            "none",
            "--set",
            "assess.enabled=true",
            "--set",
            &format!("pitch.enabled={pitch}"),
        ]));
        json(&out.join("summary.json"))["coverage"].clone()
    };
    assert!(run("no-pitch", "false")["assessed_openings"].is_null());
    let cov = run("pitch", "true");
    let (px, openings) = (
        cov["assessed_px"].as_f64().unwrap(),
        cov["assessed_openings"].as_f64().unwrap(),
    );
    // The pitch the openings were counted at is the generator's, within 10 %.
    let meta = json(&clip.join("meta.json"));
    let truth = meta["mesh_pitch_px"][0].as_f64().unwrap();
    let pitch = (px / openings).sqrt();
    assert!(
        (pitch - truth).abs() <= 0.1 * truth,
        "{px} px in {openings} openings: pitch {pitch}, the generator's {truth}"
    );
}

/// `damage.radius = "auto"` end to end: `indicators.csv` has R and whether it came from the
/// pitch; on a net R is 707 permille of the smoothed pitch, on frames without a net (flat
/// water) the fallback with `radius_auto` 0. The net is 320×192: at 160×96 this approach
/// shows 2–5 meshes, too few for a confident pitch on every frame.
#[test]
fn auto_radius_columns_follow_the_pitch_or_say_they_fell_back() {
    let root = tmp("auto-radius");
    let clip = root.join("clip");
    assert_ok(&nettear(&[
        "synth",
        clip.to_str().unwrap(),
        "--frames",
        "6",
        "--size",
        "320x192",
        "--seed",
        "3",
        "--dup-rate",
        "0",
        "--scene",
        "approach",
    ]));
    let water = root.join("water-frames");
    std::fs::create_dir_all(&water).unwrap();
    for i in 0..4 {
        let data: Vec<u8> = (0..W * H)
            .flat_map(|p| [30, (60 + p % W + 5 * i) as u8, 90])
            .collect();
        save_png(&water.join(format!("{i:03}.png")), &data, W, H);
    }
    let sets = [
        "pitch.enabled=true",
        "damage.radius=auto",
        "damage.radius_fallback=7",
        "frame_error.duplicate_motion_percent=0",
    ];
    let run = |frames: &Path, name: &str| {
        let out = root.join(name);
        let mut args = vec![
            "detect",
            frames.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
            "--save",
            "none",
        ];
        for s in &sets {
            args.extend(["--set", s]);
        }
        assert_ok(&nettear(&args));
        let rows = lines(&out.join("indicators.csv"));
        let header: Vec<String> = rows[0].split(',').map(str::to_string).collect();
        let col = |name: &str| {
            header
                .iter()
                .position(|h| h == name)
                .unwrap_or_else(|| panic!("no {name}"))
        };
        let (pitch, radius, auto) = (col("pitch_px"), col("radius"), col("radius_auto"));
        rows[1..]
            .iter()
            .map(|r| {
                let c: Vec<&str> = r.split(',').collect();
                (
                    c[pitch].parse::<f64>().ok(),
                    c[radius].parse::<u32>().unwrap(),
                    c[auto] == "1",
                )
            })
            .collect::<Vec<_>>()
    };
    let net = run(&clip.join("frames"), "net");
    assert_eq!(net.len(), 6);
    for &(pitch, radius, auto) in &net {
        let pitch = pitch.expect("a pitch on the net");
        assert!(auto, "{net:?}");
        assert_eq!(
            radius,
            ((pitch * 16.0) as u32 * 707 + 8000) / 16000,
            "{net:?}"
        );
    }
    let water = run(&water, "water");
    assert_eq!(water.len(), 4);
    assert!(
        water.iter().all(|&(_, r, auto)| r == 7 && !auto),
        "{water:?}"
    );
}
