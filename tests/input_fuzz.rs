//! Property tests of the input layer (issue 12): random and damaged bytes as PNG and JPEG
//! files, image headers declaring random sizes, raw stdin streams of random sizes and
//! lengths, and videos cut at random points. The source never panics, and every error
//! names the frame (and the file) it hit.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

use nettear::io::input::{MAX_PIXELS, MAX_SIDE};
use nettear::io::{Input, Source};
use proptest::prelude::*;

mod common;
use common::cli::crc32;

/// A fresh folder per case.
fn scratch() -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("input_fuzz")
        .join(N.fetch_add(1, Ordering::Relaxed).to_string());
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A small valid image in `format`, to damage.
fn valid(format: image::ImageFormat) -> Vec<u8> {
    let img = image::RgbImage::from_fn(16, 12, |x, y| image::Rgb([x as u8 * 9, y as u8 * 13, 77]));
    let mut bytes = std::io::Cursor::new(Vec::new());
    img.write_to(&mut bytes, format).unwrap();
    bytes.into_inner()
}

/// Reads every frame of a one-file folder; checks that an error names frame 0 and the file.
fn read_one(name: &str, bytes: &[u8]) -> Result<(), String> {
    let dir = scratch();
    std::fs::write(dir.join(name), bytes).unwrap();
    let mut src = Source::open(&Input::Path(dir.clone())).map_err(|e| e.to_string())?;
    let result = match src.next() {
        Some(Ok(f)) => {
            assert!(f.frame.width > 0 && f.frame.height > 0);
            assert_eq!(f.frame.data.len(), 3 * f.frame.width * f.frame.height);
            Ok(())
        }
        Some(Err(e)) => {
            let e = e.to_string();
            assert!(e.starts_with("frame 0 ("), "{e}");
            assert!(e.contains(name), "{e}");
            Err(e)
        }
        None => panic!("a one-image folder yields one item"),
    };
    assert!(src.next().is_none());
    let _ = std::fs::remove_dir_all(&dir);
    result
}

/// A PNG declaring `w`x`h` 8-bit RGB pixels, with `tail` as its image data.
fn png_declaring(w: u32, h: u32, tail: &[u8]) -> Vec<u8> {
    let mut ihdr = w.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    for (kind, data) in [(b"IHDR", &ihdr[..]), (b"IDAT", tail), (b"IEND", &[][..])] {
        png.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let chunk = [&kind[..], data].concat();
        png.extend_from_slice(&chunk);
        png.extend_from_slice(&crc32(&chunk).to_be_bytes());
    }
    png
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn random_bytes_as_images_fail_naming_the_file(
        bytes in proptest::collection::vec(any::<u8>(), 1..600),
        ext in prop_oneof![Just("png"), Just("jpg"), Just("bmp"), Just("tif")],
    ) {
        let _ = read_one(&format!("random.{ext}"), &bytes);
    }

    #[test]
    fn damaged_images_fail_naming_the_file(
        png in any::<bool>(),
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..8),
        cut in any::<prop::sample::Index>(),
    ) {
        let (format, name) = if png {
            (image::ImageFormat::Png, "damaged.png")
        } else {
            (image::ImageFormat::Jpeg, "damaged.jpg")
        };
        let mut bytes = valid(format);
        for (at, v) in &edits {
            let i = at.index(bytes.len());
            bytes[i] = *v;
        }
        bytes.truncate(1 + cut.index(bytes.len()));
        let _ = read_one(name, &bytes);
    }

    #[test]
    fn declared_sizes_are_checked_before_decoding(
        w in 1u32..=u32::MAX >> 1,
        h in 1u32..=u32::MAX >> 1,
        tail in proptest::collection::vec(any::<u8>(), 0..64),
    ) {
        let r = read_one("declared.png", &png_declaring(w, h, &tail));
        let (w, h) = (w as usize, h as usize);
        if w > MAX_SIDE || h > MAX_SIDE || w * h > MAX_PIXELS {
            let e = r.unwrap_err();
            prop_assert!(e.contains("too large"), "{}", e);
        }
    }

    #[test]
    fn raw_streams_yield_whole_frames_then_name_the_partial_one(
        w in 1usize..16,
        h in 1usize..16,
        len in 0usize..3000,
    ) {
        let frame = 3 * w * h;
        let bytes: Vec<u8> = (0..len).map(|i| i as u8).collect();
        let src = Source::from_raw(Box::new(std::io::Cursor::new(bytes)), w, h, "stdin");
        let items: Vec<_> = src.collect();
        let whole = len / frame;
        prop_assert_eq!(items.len(), whole + usize::from(len % frame > 0));
        for (i, item) in items.iter().enumerate() {
            match item {
                Ok(f) => {
                    prop_assert!(i < whole);
                    prop_assert_eq!(f.index, i as u64);
                    prop_assert_eq!(f.frame.data[0], (i * frame) as u8);
                }
                Err(e) => {
                    let e = e.to_string();
                    prop_assert_eq!(i, whole);
                    prop_assert!(e.starts_with(&format!("frame {whole} (stdin)")), "{}", e);
                }
            }
        }
    }
}

/// A video file and its bytes.
type Video = (PathBuf, Vec<u8>);

/// Whole videos (mp4 with its index first, mkv), encoded once; `None` without ffmpeg.
fn videos() -> Option<&'static [Video]> {
    static VIDEOS: OnceLock<Option<Vec<Video>>> = OnceLock::new();
    VIDEOS
        .get_or_init(|| {
            if Command::new("ffmpeg").arg("-version").output().is_err() {
                assert_ne!(
                    std::env::var("CI").as_deref(),
                    Ok("true"),
                    "CI needs ffmpeg"
                );
                eprintln!("SKIPPED: ffmpeg not installed");
                return None;
            }
            let dir = scratch();
            let encode = |name: &str, options: &[&str]| {
                let path = dir.join(name);
                let mut enc = Command::new("ffmpeg")
                    .args(["-v", "error", "-f", "rawvideo", "-pix_fmt", "rgb24"])
                    .args(["-s", "32x24", "-r", "10", "-i", "-"])
                    .args(options)
                    .arg("-y")
                    .arg(&path)
                    .stdin(Stdio::piped())
                    .spawn()
                    .unwrap();
                let raw: Vec<u8> = (0..20 * 32 * 24 * 3).map(|i| (i % 251) as u8).collect();
                enc.stdin.take().unwrap().write_all(&raw).unwrap();
                assert!(enc.wait().unwrap().success());
                let bytes = std::fs::read(&path).unwrap();
                (path, bytes)
            };
            Some(vec![
                encode("clip.mp4", &["-c:v", "mpeg4", "-movflags", "+faststart"]),
                encode("clip.mkv", &["-c:v", "ffv1"]),
            ])
        })
        .as_deref()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10))]

    #[test]
    fn videos_cut_anywhere_fail_naming_the_frame(
        which in 0usize..2,
        cut in 0.02f64..0.98,
    ) {
        let Some(videos) = videos() else { return Ok(()) };
        let (whole, bytes) = &videos[which];
        let dir = scratch();
        let name = whole.file_name().unwrap().to_string_lossy().replace("clip", "cut");
        let path = dir.join(&name);
        std::fs::write(&path, &bytes[..(bytes.len() as f64 * cut) as usize]).unwrap();
        match Source::open(&Input::Path(path.clone())) {
            Err(e) => prop_assert!(e.to_string().contains(&name), "{}", e),
            Ok(src) => {
                let items: Vec<_> = src.collect();
                // A cut inside the last frame's data may still decode it (concealed), so
                // all 20 frames can come before the error.
                let good = items.iter().take_while(|r| r.is_ok()).count();
                prop_assert!(good <= 20);
                prop_assert_eq!(items.len(), good + 1, "ends with one error");
                let e = items[good].as_ref().unwrap_err().to_string();
                prop_assert!(e.starts_with(&format!("frame {good} (")), "{}", e);
                prop_assert!(e.contains(&name), "{}", e);
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
