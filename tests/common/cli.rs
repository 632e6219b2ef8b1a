//! Shared by the tests of the `nettear` binary (`tests/cli.rs`, `tests/bad_input.rs`,
//! `tests/input_fuzz.rs`): scratch folders, running the binary, small net-like frames.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// A fresh, empty folder `suite/name` under Cargo's scratch space for integration tests.
pub fn tmp(suite: &str, name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(suite)
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the binary with no standard input and waits for it.
pub fn nettear(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nettear"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("run nettear")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Frame `i`: a net-like grid that shifts each frame on the left, flat bright water on the
/// right (a hole in the net), so frames are never duplicates and damage can be found.
pub fn frame(i: usize, w: usize, h: usize) -> Vec<u8> {
    let mut data = Vec::with_capacity(3 * w * h);
    for y in 0..h {
        for x in 0..w {
            let thread = (x + i).is_multiple_of(5) || (y + 2 * i).is_multiple_of(5);
            let px = if x >= w / 2 {
                [230, 120, 90]
            } else if thread {
                [20, 25, 20]
            } else {
                [90, 140, 120]
            };
            data.extend_from_slice(&px);
        }
    }
    data
}

/// The lines of a file the run must have written.
pub fn lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .map(str::to_string)
        .collect()
}

pub fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap();
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}: {text}", path.display()))
}

/// Whether ffmpeg and ffprobe are installed; in CI they must be, elsewhere a SKIP is printed.
pub fn have_ffmpeg() -> bool {
    let ok = Command::new("ffmpeg").arg("-version").output().is_ok()
        && Command::new("ffprobe").arg("-version").output().is_ok();
    if !ok {
        assert_ne!(
            std::env::var("CI").as_deref(),
            Ok("true"),
            "ffmpeg/ffprobe must be installed in CI"
        );
        eprintln!("SKIPPED: ffmpeg/ffprobe not installed (apt-get install ffmpeg)");
    }
    ok
}

/// The CRC-32 of PNG chunks (ISO 3309), for hand-made PNG headers.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}
