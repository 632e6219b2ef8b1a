//! Nothing lost, nothing misreported (issue 12): what the `nettear` binary does with a
//! truncated video, two runs into one folder, SIGINT and SIGTERM, a full disk, absurd sizes,
//! non-mask images given to `eval`, an input inside the output folder, a frame the GPU
//! refuses, and which file or time each output line came from. Frames are small and few.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::cli::{crc32, frame, have_ffmpeg, json, nettear, stderr};

const W: usize = 64;
const H: usize = 48;

fn tmp(name: &str) -> PathBuf {
    common::cli::tmp("bad_input", name)
}

fn spawn(args: &[&str], stdin: Stdio) -> Child {
    Command::new(env!("CARGO_BIN_EXE_nettear"))
        .args(args)
        .stdin(stdin)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run nettear")
}

fn assert_error(o: &Output, code: i32, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "{err}");
    assert!(err.contains("error: "), "{err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}: {err}");
    }
}

fn frame_folder(root: &Path, n: usize, w: usize, h: usize) -> PathBuf {
    let dir = root.join("frames");
    std::fs::create_dir_all(&dir).unwrap();
    for i in 0..n {
        image::RgbImage::from_raw(w as u32, h as u32, frame(i, w, h))
            .unwrap()
            .save(dir.join(format!("img_{i}.png")))
            .unwrap();
    }
    dir
}

fn lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .map(str::to_string)
        .collect()
}

/// OUT holds whole results for exactly the frames in regions.jsonl, numbered 0..n, each
/// accepted one with its damage and overlay images, and nothing else; returns n.
fn assert_consistent(out: &Path) -> usize {
    let regions = lines(&out.join("regions.jsonl"));
    let csv = lines(&out.join("indicators.csv"));
    assert_eq!(csv.len(), regions.len() + 1, "one csv row per jsonl line");
    let mut accepted = 0;
    for (i, line) in regions.iter().enumerate() {
        let v: serde_json::Value =
            serde_json::from_str(line).unwrap_or_else(|e| panic!("line {i}: {e}: {line}"));
        assert_eq!(v["frame"], i as u64);
        if v["skipped"] == false {
            accepted += 1;
            for dir in ["damage", "overlay"] {
                let png = out.join(dir).join(format!("{i:06}.png"));
                image::open(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
            }
        }
    }
    for dir in ["damage", "overlay"] {
        let pngs = std::fs::read_dir(out.join(dir))
            .map(|d| d.count())
            .unwrap_or(0);
        assert_eq!(pngs, accepted, "{dir}: only images of frames with a line");
    }
    for dir in [out.to_path_buf(), out.join("damage"), out.join("overlay")] {
        for e in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            assert!(!name.ends_with(".tmp"), "temporary file left: {name}");
        }
    }
    assert!(
        !out.join(".nettear.lock").exists(),
        "the lock is removed at the end"
    );
    regions.len()
}

/// Encodes `n` frames at 10 frames/s into `path` with extra ffmpeg output options.
fn encode(path: &Path, n: usize, options: &[&str]) {
    let mut enc = Command::new("ffmpeg")
        .args(["-v", "error", "-f", "rawvideo", "-pix_fmt", "rgb24"])
        .args(["-s", &format!("{W}x{H}"), "-r", "10", "-i", "-"])
        .args(options)
        .arg("-y")
        .arg(path)
        .stdin(Stdio::piped())
        .spawn()
        .unwrap();
    let raw: Vec<u8> = (0..n).flat_map(|i| frame(i, W, H)).collect();
    enc.stdin.take().unwrap().write_all(&raw).unwrap();
    assert!(
        enc.wait().unwrap().success(),
        "ffmpeg encode {}",
        path.display()
    );
}

/// Item 1: a video cut in half (mp4 with its index first, mkv) fails naming the last good
/// frame, keeps the frames before it, and a whole video's lines carry their timestamps.
#[test]
fn truncated_videos_fail_naming_the_last_good_frame() {
    if !have_ffmpeg() {
        return;
    }
    let root = tmp("truncated");
    for (name, options) in [
        (
            "faststart.mp4",
            &["-c:v", "mpeg4", "-q:v", "2", "-movflags", "+faststart"][..],
        ),
        ("lossless.mkv", &["-c:v", "ffv1"][..]),
    ] {
        let whole = root.join(name);
        encode(&whole, 40, options);
        let out = root.join(format!("out-{name}"));
        let run = |input: &Path| {
            nettear(&[
                "detect",
                input.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--backend",
                "cpu",
            ])
        };
        let bytes = std::fs::read(&whole).unwrap();
        let half = root.join(format!("half-{name}"));
        std::fs::write(&half, &bytes[..bytes.len() / 2]).unwrap();
        let o = run(&half);
        assert_error(&o, 1, &["truncated or damaged", "last frame decoded"]);
        let kept = assert_consistent(&out);
        assert!(kept > 0 && kept < 40, "{name}: {kept} frames kept");
        let last = format!("the last frame decoded is {} at", kept - 1);
        assert!(stderr(&o).contains(&last), "{name}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("frame {kept} (")),
            "{}",
            stderr(&o)
        );
        let s = json(&out.join("summary.json"));
        assert_eq!(s["finished"], false, "{name}");
        assert_eq!(s["frames_read"], kept as u64, "{name}");
        assert!(s["error"].as_str().unwrap().contains("truncated"), "{s}");

        let o = run(&whole);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert_eq!(assert_consistent(&out), 40, "{name}");
        let third: serde_json::Value =
            serde_json::from_str(&lines(&out.join("regions.jsonl"))[3]).unwrap();
        assert_eq!(third["source"], 0.3, "{name}: frame 3 is at 0.3 s");
    }
}

/// Item 2: a second run into a folder in use is refused naming the folder and the process;
/// the first run's results are untouched; a lock file left by a killed run is taken over.
#[test]
fn a_second_run_into_the_same_folder_is_refused() {
    let root = tmp("concurrent");
    let out = root.join("out");
    let out_s = out.to_str().unwrap();
    let args = ["detect", "-", "-o", out_s, "--backend", "cpu", "--size"];
    let mut first = spawn(&[&args[..], &["64x48"]].concat(), Stdio::piped());
    let mut input = first.stdin.take().unwrap();
    input.write_all(&frame(0, W, H)).unwrap();
    input.flush().unwrap();
    wait_for_lines(&out.join("regions.jsonl"), 1, &mut first);

    let frames = frame_folder(&root, 2, W, H);
    let second = nettear(&["detect", frames.to_str().unwrap(), "-o", out_s]);
    assert_error(
        &second,
        1,
        &[out_s, &format!("process {}", first.id()), "in use"],
    );
    input.write_all(&frame(1, W, H)).unwrap();
    drop(input);
    let o = first.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        assert_consistent(&out),
        2,
        "the first run's results are whole"
    );

    // A lock file nobody holds any more (its run was killed) does not stop a run.
    let dead = Command::new("true").spawn().unwrap();
    let pid = dead.id();
    dead.wait_with_output().unwrap();
    std::fs::write(out.join(".nettear.lock"), format!("{pid}\n")).unwrap();
    let o = nettear(&["detect", frames.to_str().unwrap(), "-o", out_s]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(assert_consistent(&out), 2);
    assert_eq!(
        json(&out.join("summary.json"))["stale_lock"],
        pid.to_string()
    );
}

/// Waits until `path` has `n` lines (the run is under way); fails if the run ends first.
fn wait_for_lines(path: &Path, n: usize, child: &mut Child) {
    let start = Instant::now();
    while lines(path).len() < n {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("run ended early ({status}) before {n} lines");
        }
        assert!(start.elapsed() < Duration::from_secs(120), "no progress");
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Item 3: SIGINT and SIGTERM mid-run: exit 130 / 143, whole results for the frames done,
/// and a summary that says how many and that the run was interrupted; also while the run
/// waits for input.
#[test]
fn sigint_and_sigterm_stop_between_frames() {
    let root = tmp("signals");
    let frames = frame_folder(&root, 300, 160, 120);
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let out = root.join(format!("out-{signal}"));
        let args = [
            "detect",
            frames.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
        ];
        let mut child = spawn(&args, Stdio::null());
        wait_for_lines(&out.join("regions.jsonl"), 3, &mut child);
        let kill = Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
        let o = child.wait_with_output().unwrap();
        assert_error(&o, code, &["interrupted"]);
        let done = assert_consistent(&out);
        assert!((3..300).contains(&done), "SIG{signal}: {done} frames");
        let s = json(&out.join("summary.json"));
        assert_eq!(s["frames_read"], done as u64, "SIG{signal}: {s}");
        assert_eq!(s["error"], "interrupted");
        assert_eq!(s["signal"], format!("SIG{signal}"));
        assert_eq!(s["finished"], false);
    }

    // A run waiting for input that does not come (stdin left open) stops on the signal too.
    let out = root.join("out-waiting");
    let args = [
        "detect",
        "-",
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
    ];
    let mut child = spawn(&[&args[..], &["--size", "64x48"]].concat(), Stdio::piped());
    let mut input = child.stdin.take().unwrap();
    input.write_all(&frame(0, W, H)).unwrap();
    input.write_all(&frame(1, W, H)[..100]).unwrap();
    input.flush().unwrap();
    wait_for_lines(&out.join("regions.jsonl"), 1, &mut child);
    Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("a run waiting on stdin ignored SIGTERM");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let o = child.wait_with_output().unwrap();
    drop(input);
    assert_error(&o, 143, &["interrupted"]);
    assert_eq!(assert_consistent(&out), 1, "the half-read frame is dropped");
    assert_eq!(json(&out.join("summary.json"))["frames_read"], 1);
}

/// Item 4: a full disk (a 1 MiB tmpfs; needs root, as CI has): every frame lands whole or
/// not at all, no temporary file is left, and summary.json says why the run stopped.
#[test]
fn a_full_disk_leaves_whole_frames_and_says_why() {
    let root = tmp("full-disk");
    let mount = root.join("small-disk");
    std::fs::create_dir_all(&mount).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=1m", "tmpfs"])
        .arg(&mount)
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        eprintln!("SKIPPED: cannot mount a small tmpfs (needs root); the injected-error unit test in io::output covers this");
        return;
    }
    /// Unmounts when the test ends, also when it fails.
    struct Unmount<'a>(&'a Path);
    impl Drop for Unmount<'_> {
        fn drop(&mut self) {
            let _ = Command::new("umount").arg(self.0).status();
        }
    }
    let _unmount = Unmount(&mount);
    let frames = frame_folder(&root, 40, 160, 120);
    let out = mount.join("out");
    let o = nettear(&[
        "detect",
        frames.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
        "--save",
        "damage,overlay,fg,stages",
    ]);
    let done = assert_consistent(&out);
    let s = json(&out.join("summary.json"));
    assert_error(&o, 1, &["cannot write", "No space left"]);
    assert!(done < 40, "the disk filled up ({done} frames)");
    assert_eq!(s["finished"], false);
    assert_eq!(s["frames_read"], done as u64);
    assert!(
        s["error"].as_str().unwrap().contains("No space left"),
        "{s}"
    );
}

/// A PNG whose header declares `w`x`h` pixels, with a few bytes of image data.
fn png_header(w: u32, h: u32) -> Vec<u8> {
    let mut ihdr = w.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]); // 8-bit RGB
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    for (kind, data) in [
        (b"IHDR", &ihdr[..]),
        (b"IDAT", &[0x78, 0x9c, 0x03, 0x00][..]),
        (b"IEND", &[][..]),
    ] {
        png.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let chunk = [&kind[..], data].concat();
        png.extend_from_slice(&chunk);
        png.extend_from_slice(&crc32(&chunk).to_be_bytes());
    }
    png
}

/// Item 5: absurd sizes are refused with a message before anything is allocated: on
/// `--size` and in an image header (a decompression bomb).
#[test]
fn absurd_sizes_are_refused_before_allocating() {
    let root = tmp("sizes");
    let out = root.join("out");
    let o = nettear(&[
        "detect",
        "-",
        "-o",
        out.to_str().unwrap(),
        "--size",
        "100000x100000",
    ]);
    assert_error(&o, 2, &["100000x100000", "too large"]);
    let o = nettear(&["synth", out.to_str().unwrap(), "--size", "60000x60000"]);
    assert_error(&o, 2, &["too large"]);

    let bomb = root.join("bomb");
    std::fs::create_dir_all(&bomb).unwrap();
    std::fs::write(bomb.join("huge.png"), png_header(100_000, 100_000)).unwrap();
    let o = nettear(&[
        "detect",
        bomb.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert_error(
        &o,
        1,
        &["frame 0 (", "huge.png", "image header", "too large"],
    );
}

/// Item 6: `eval` refuses overlays (RGB) given as predictions, naming the folder.
#[test]
fn eval_refuses_overlays_as_masks() {
    let root = tmp("eval");
    let frames = frame_folder(&root, 2, W, H);
    let out = root.join("out");
    let o = nettear(&[
        "detect",
        frames.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (damage, overlay) = (out.join("damage"), out.join("overlay"));
    let eval = |gt: &Path, pred: &Path| {
        nettear(&[
            "eval",
            "--gt",
            gt.to_str().unwrap(),
            "--pred",
            pred.to_str().unwrap(),
        ])
    };
    assert!(eval(&damage, &damage).status.success());
    let o = eval(&damage, &overlay);
    assert_error(
        &o,
        1,
        &["prediction folder", overlay.to_str().unwrap(), "masks"],
    );
    let o = eval(&overlay, &damage);
    assert_error(&o, 1, &["ground-truth folder", overlay.to_str().unwrap()]);
}

/// Item 7: an input inside the output folder (or the reverse) is refused before anything
/// is removed.
#[test]
fn overlapping_input_and_output_are_refused() {
    let root = tmp("nested");
    let frames = frame_folder(&root, 2, W, H);
    let out = root.join("out");
    let o = nettear(&[
        "detect",
        frames.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let damage = out.join("damage");
    std::fs::copy(frames.join("img_0.png"), out.join("img_0.png")).unwrap();
    for (input, output) in [
        (damage.clone(), out.clone()),
        (out.clone(), out.clone()),
        (frames.clone(), frames.join("results")),
        (frames.join("img_0.png"), frames.clone()),
    ] {
        let o = nettear(&[
            "detect",
            input.to_str().unwrap(),
            "-o",
            output.to_str().unwrap(),
            "--backend",
            "cpu",
        ]);
        assert_error(&o, 1, &["overlap", input.to_str().unwrap()]);
    }
    assert!(damage.join("000000.png").exists(), "nothing was removed");
    assert!(!frames.join("results").exists(), "nothing was created");
    assert_eq!(std::fs::read_dir(&frames).unwrap().count(), 2);
}

/// Item 8: with `--backend auto`, a frame the GPU refuses (its buffers over the adapter's
/// storage binding limit) runs on the CPU reference, with a notice.
#[test]
fn auto_falls_back_to_the_cpu_when_the_gpu_refuses_the_frame_size() {
    let Some(ctx) = common::gpu() else { return };
    // One plane's sample ring holds buffer_size samples of w/4 · h words: with 64 samples a
    // 2048x1032 frame needs 129 MiB in one binding, over lavapipe's 128 MiB.
    let (w, h, samples) = (2048usize, 1032usize, 64u64);
    let ring = samples * (w as u64 / 4) * h as u64 * 4;
    let limits = ctx.device.limits();
    if ring
        <= limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size)
    {
        eprintln!("SKIPPED: this adapter holds a {w}x{h} frame's ring in one binding");
        return;
    }
    let root = tmp("fallback");
    let dir = root.join("frames");
    std::fs::create_dir_all(&dir).unwrap();
    image::RgbImage::from_raw(w as u32, h as u32, frame(0, w, h))
        .unwrap()
        .save(dir.join("big.png"))
        .unwrap();
    let out = root.join("out");
    let o = nettear(&[
        "detect",
        dir.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "auto",
        "--set",
        "tmcsu.buffer_size=64",
        "--save",
        "none",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("notice: running on the CPU reference")
            && stderr(&o).contains("max_storage_buffer_binding_size"),
        "{}",
        stderr(&o)
    );
    let s = json(&out.join("summary.json"));
    assert_eq!(s["backend"]["backend"], "cpu", "{s}");
    assert!(s["fallback"]
        .as_str()
        .unwrap()
        .contains(&format!("{w}x{h}")));
    let o = nettear(&[
        "detect",
        dir.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "gpu",
        "--set",
        "tmcsu.buffer_size=64",
        "--save",
        "none",
    ]);
    assert_error(&o, 1, &["max_storage_buffer_binding_size"]);
}

/// Item 9: each output line names its source file (the sort position alone does not say
/// which file it was).
#[test]
fn output_lines_name_their_source_file() {
    let root = tmp("source");
    let frames = frame_folder(&root, 11, W, H);
    let out = root.join("out");
    let o = nettear(&[
        "detect",
        frames.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
        "--save",
        "none",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let regions = lines(&out.join("regions.jsonl"));
    let csv = lines(&out.join("indicators.csv"));
    assert!(csv[0].starts_with("frame,source,"), "{}", csv[0]);
    // Natural order: img_2 before img_10.
    for (i, (line, row)) in regions.iter().zip(&csv[1..]).enumerate() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_eq!(v["source"], format!("img_{i}.png"));
        assert!(row.starts_with(&format!("{i},img_{i}.png,")), "{row}");
    }
}

/// Item 10: the smaller ones: no repeated OS error text, no doubled prefixes, `--set =`,
/// `synth --frames 0`, and frames smaller than the damage disc.
#[test]
fn small_mistakes_get_clear_messages() {
    let root = tmp("small");
    let frames = frame_folder(&root, 1, W, H);
    let f = frames.to_str().unwrap();
    let file = root.join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let o = nettear(&[
        "detect",
        f,
        "-o",
        file.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert_error(&o, 1, &["a-file"]);
    assert_eq!(stderr(&o).matches("os error").count(), 1, "{}", stderr(&o));

    let o = nettear(&["detect", f, "-o", "x", "--set", "="]);
    assert_error(&o, 1, &["expected KEY=VALUE"]);
    assert!(!stderr(&o).contains(" = :"), "{}", stderr(&o));

    let o = nettear(&[
        "synth",
        root.join("clip").to_str().unwrap(),
        "--frames",
        "0",
    ]);
    assert_error(&o, 2, &["--frames"]);
    assert!(!root.join("clip").exists());

    let tiny = root.join("tiny");
    std::fs::create_dir_all(&tiny).unwrap();
    image::RgbImage::from_raw(20, 20, frame(0, 20, 20))
        .unwrap()
        .save(tiny.join("t.png"))
        .unwrap();
    let o = nettear(&[
        "detect",
        tiny.to_str().unwrap(),
        "-o",
        root.join("out").to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert_error(
        &o,
        1,
        &[
            "frame 0 (",
            "t.png",
            "20x20",
            "smaller than the damage disc",
            "29 px",
        ],
    );

    // eval: a size mismatch names the file once, without stacked prefixes.
    let (a, b) = (root.join("gt"), root.join("pred"));
    for (dir, side) in [(&a, 8u32), (&b, 9)] {
        std::fs::create_dir_all(dir).unwrap();
        image::GrayImage::new(side, side)
            .save(dir.join("000000.png"))
            .unwrap();
    }
    let o = nettear(&[
        "eval",
        "--gt",
        a.to_str().unwrap(),
        "--pred",
        b.to_str().unwrap(),
    ]);
    assert_error(&o, 1, &["000000.png", "8x8", "9x9"]);
    assert!(!stderr(&o).contains("input:"), "{}", stderr(&o));
}
