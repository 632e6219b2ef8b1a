//! Frame sources: where the RGB frames of a run come from.
//!
//! [`Source`] yields numbered [`InputFrame`]s from
//! * a folder of images (png, jpg, jpeg, bmp, tif, tiff; any case), in natural order so that
//!   `frame2.png` comes before `frame10.png`; grey, grey+alpha, RGBA and 16-bit images are
//!   converted to 8-bit RGB (alpha is dropped); a single image file is a one-frame clip;
//! * a video file, decoded by an `ffmpeg` child process to raw `rgb24` on a pipe (its size comes
//!   from `ffprobe`);
//! * raw `rgb24` frames on stdin (`-`), whose size the caller gives (`--size WxH`);
//! * frames already in memory ([`Source::from_frames`], used by `nettear demo` and tests).
//!
//! Every failure names the frame index and where it came from (file name, video, stdin), so a
//! long run that stops says exactly where. A source stops after its first error.
//!
//! Sizes are checked before anything is allocated ([`check_size`]): `--size`, an image
//! header (a decompression bomb declares huge dimensions in a few bytes) and a video's
//! stream. A video whose decoding ends before the container's frame count or duration, or
//! on which ffmpeg reports damage, is an error naming the last frame decoded: ffmpeg itself
//! exits 0 on a truncated mp4, mkv or ts.

use std::cmp::Ordering;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStderr, Command, Stdio};
use std::thread::JoinHandle;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::frame::RgbFrame;

/// Extensions read as images, lower case.
pub const IMAGE_EXTENSIONS: [&str; 6] = ["png", "jpg", "jpeg", "bmp", "tif", "tiff"];

/// Largest frame side accepted, in pixels.
pub const MAX_SIDE: usize = 1 << 16;
/// Most pixels a frame may have: 8192x8192 (8K UHD is 7680x4320). The CPU reference keeps
/// about 80 bytes of state per pixel (the sample rings of five planes, backgrounds, masks),
/// so this is already about 5 GiB.
pub const MAX_PIXELS: usize = 1 << 26;

/// Checks a frame size against [`MAX_SIDE`] and [`MAX_PIXELS`] before anything is allocated.
pub fn check_size(width: usize, height: usize) -> Result<(), String> {
    if width == 0 || height == 0 {
        return Err(format!("a {width}x{height} frame has no pixels"));
    }
    if width > MAX_SIDE || height > MAX_SIDE {
        return Err(format!(
            "a {width}x{height} frame is too large: each side may have at most {MAX_SIDE} pixels"
        ));
    }
    if width * height > MAX_PIXELS {
        return Err(format!(
            "a {width}x{height} frame is too large: {} pixels, at most {MAX_PIXELS} (8192x8192) \
             are accepted",
            width * height
        ));
    }
    Ok(())
}

/// Where one input frame came from, as written beside its results: the image's file name,
/// or the video's timestamp in seconds from its start. Raw and in-memory frames have none.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum FrameSource {
    File(String),
    Seconds(f64),
    None,
}

impl FrameSource {
    /// As a CSV cell: the file name (quoted where CSV needs it), the seconds, or empty.
    pub fn csv_cell(&self) -> String {
        match self {
            FrameSource::File(name) if name.contains([',', '"', '\n', '\r']) => {
                format!("\"{}\"", name.replace('"', "\"\""))
            }
            FrameSource::File(name) => name.clone(),
            FrameSource::Seconds(t) => t.to_string(),
            FrameSource::None => String::new(),
        }
    }
}

/// What to read, as given on the command line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Input {
    /// A folder of images, one image file, or a video file.
    Path(PathBuf),
    /// Raw rgb24 frames of a known size on stdin.
    Stdin { width: usize, height: usize },
}

/// One frame as read, before any processing.
#[derive(Clone, Debug)]
pub struct InputFrame {
    /// Input frame index: 0, 1, 2, … in reading order.
    pub index: u64,
    /// Where the frame came from, for messages: the image file, or the stream.
    pub label: String,
    /// Where the frame came from, for the outputs.
    pub source: FrameSource,
    pub frame: RgbFrame,
}

/// A stream of frames; an [`Iterator`] over `Result<InputFrame>` that ends after an error.
/// It is `Send`, so that a job can read it on a thread of its own.
pub struct Source {
    kind: Kind,
    description: String,
    /// The file or folder read, if any.
    path: Option<PathBuf>,
    total: Option<u64>,
    next_index: u64,
    size: Option<(usize, usize)>,
    failed: bool,
    /// Frames to read at most ([`Source::limit`]).
    limit: Option<u64>,
}

type FrameIter = Box<dyn Iterator<Item = Result<RgbFrame>> + Send>;

enum Kind {
    Images(std::vec::IntoIter<PathBuf>),
    Video(Video),
    Raw(RawReader<Box<dyn Read + Send>>),
    Memory(FrameIter),
}

impl Source {
    /// Opens an input. A missing path, an empty folder or a video FFmpeg cannot read fails here,
    /// before anything is processed.
    pub fn open(input: &Input) -> Result<Source> {
        match input {
            Input::Stdin { width, height } => Ok(Self::from_raw(
                Box::new(std::io::stdin()),
                *width,
                *height,
                &format!("stdin (raw rgb24 {width}x{height})"),
            )),
            Input::Path(path) => {
                if !path.exists() {
                    return Err(Error::InputMissing {
                        path: path.display().to_string(),
                    });
                }
                if path.is_dir() {
                    let files = list_images(path)?;
                    let total = Some(files.len() as u64);
                    Ok(Self::new(
                        Kind::Images(files.into_iter()),
                        path.display().to_string(),
                        total,
                    )
                    .at(path))
                } else if is_image(path) {
                    Ok(Self::new(
                        Kind::Images(vec![path.clone()].into_iter()),
                        path.display().to_string(),
                        Some(1),
                    )
                    .at(path))
                } else {
                    let video = Video::open(path)?;
                    let total = video.total;
                    Ok(Self::new(Kind::Video(video), path.display().to_string(), total).at(path))
                }
            }
        }
    }

    /// Raw rgb24 frames of a known size from any reader (stdin, a pipe, a buffer).
    pub fn from_raw(
        reader: Box<dyn Read + Send>,
        width: usize,
        height: usize,
        description: &str,
    ) -> Self {
        Self::new(
            Kind::Raw(RawReader::new(reader, width, height)),
            description.to_string(),
            None,
        )
    }

    /// Frames already in memory or generated on the fly; `total` is for progress only.
    pub fn from_frames(
        frames: impl Iterator<Item = Result<RgbFrame>> + Send + 'static,
        total: Option<u64>,
        description: &str,
    ) -> Self {
        Self::new(
            Kind::Memory(Box::new(frames)),
            description.to_string(),
            total,
        )
    }

    fn new(kind: Kind, description: String, total: Option<u64>) -> Self {
        Self {
            kind,
            description,
            path: None,
            total,
            next_index: 0,
            size: None,
            failed: false,
            limit: None,
        }
    }

    /// Ends the source after its first `frames` frames (`nettear bench --input --frames N`).
    pub fn limit(mut self, frames: u64) -> Self {
        self.limit = Some(frames);
        self.total = Some(self.total.map_or(frames, |t| t.min(frames)));
        self
    }

    fn at(mut self, path: &Path) -> Self {
        self.path = Some(path.to_path_buf());
        self
    }

    /// The file or folder being read; `None` for stdin and frames in memory.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// What is being read, for summaries and messages.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// Number of frames, where known in advance (for progress bars).
    pub fn total(&self) -> Option<u64> {
        self.total
    }

    /// Reads the next frame with the label used in messages and its source; `None` at the
    /// end.
    fn read(&mut self) -> Option<(String, FrameSource, Result<RgbFrame>)> {
        let stream = |r| (self.description.clone(), FrameSource::None, r);
        match &mut self.kind {
            Kind::Images(files) => {
                let path = files.next()?;
                let label = path.display().to_string();
                let name = path.file_name().unwrap_or_default().to_string_lossy();
                Some((
                    label,
                    FrameSource::File(name.into_owned()),
                    read_image(&path),
                ))
            }
            Kind::Video(v) => {
                let at = v.seconds(self.next_index);
                let at = at.map_or(FrameSource::None, FrameSource::Seconds);
                v.next().map(|r| (self.description.clone(), at, r))
            }
            Kind::Raw(r) => r.next().map(stream),
            Kind::Memory(frames) => frames.next().map(stream),
        }
    }
}

impl Iterator for Source {
    type Item = Result<InputFrame>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed || self.limit.is_some_and(|n| self.next_index >= n) {
            return None;
        }
        let index = self.next_index;
        let (label, source, frame) = self.read()?;
        let fail = |message: String| Error::FrameInput {
            index,
            label: label.clone(),
            message,
        };
        let checked = frame
            .map_err(|e| match e {
                // Errors without a frame of their own get this frame's index and label.
                Error::FrameInput { .. } => e,
                Error::Input(message) => fail(message),
                other => fail(other.to_string()),
            })
            .and_then(|frame| {
                let got = (frame.width, frame.height);
                if got.0 == 0 || got.1 == 0 {
                    return Err(fail(format!("image has no pixels ({}x{})", got.0, got.1)));
                }
                let want = *self.size.get_or_insert(got);
                if got != want {
                    return Err(fail(format!(
                        "frame is {}x{} but the clip started at {}x{}; \
                         all frames of one run must have the same size",
                        got.0, got.1, want.0, want.1
                    )));
                }
                Ok(frame)
            });
        match checked {
            Ok(frame) => {
                self.next_index += 1;
                Some(Ok(InputFrame {
                    index,
                    label,
                    source,
                    frame,
                }))
            }
            Err(e) => {
                self.failed = true;
                Some(Err(e))
            }
        }
    }
}

/// Parses `WxH` (e.g. `640x360`); both sides must be at least 1 and the size within
/// [`check_size`]'s limits.
pub fn parse_size(text: &str) -> Result<(usize, usize), String> {
    let (w, h) = text
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected WIDTHxHEIGHT like 640x360, got {text:?}"))?;
    let side = |s: &str, what: &str| -> Result<usize, String> {
        match s.trim().parse::<usize>() {
            Ok(v) if v > 0 => Ok(v),
            _ => Err(format!(
                "{what} in {text:?} must be a whole number of at least 1"
            )),
        }
    };
    let (w, h) = (side(w, "width")?, side(h, "height")?);
    check_size(w, h)?;
    Ok((w, h))
}

fn is_image(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| IMAGE_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// The image files of a folder (not recursive, hidden files skipped), in natural order.
pub fn list_images(dir: &Path) -> Result<Vec<PathBuf>> {
    let context = || format!("cannot list folder {}", dir.display());
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| Error::io(context(), e))? {
        let path = entry.map_err(|e| Error::io(context(), e))?.path();
        let hidden = path
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.starts_with('.'));
        if !hidden && path.is_file() && is_image(&path) {
            files.push(path);
        }
    }
    if files.is_empty() {
        return Err(Error::EmptyFolder {
            path: dir.display().to_string(),
        });
    }
    files.sort_by(|a, b| {
        let name = |p: &PathBuf| {
            p.file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned()
        };
        natural_cmp(&name(a), &name(b))
    });
    Ok(files)
}

/// Natural order: runs of digits compare as numbers (`frame2` < `frame10`), text compares
/// case-insensitively; ties fall back to plain byte order so the order is total.
pub fn natural_cmp(a: &str, b: &str) -> Ordering {
    let (mut x, mut y) = (a.as_bytes(), b.as_bytes());
    loop {
        match (x.first(), y.first()) {
            (None, None) => return a.cmp(b),
            (None, Some(_)) => return Ordering::Less,
            (Some(_), None) => return Ordering::Greater,
            (Some(p), Some(q)) if p.is_ascii_digit() && q.is_ascii_digit() => {
                let (dx, rx) = split_digits(x);
                let (dy, ry) = split_digits(y);
                let (nx, ny) = (trim_zeros(dx), trim_zeros(dy));
                // Longer (zero-trimmed) numbers are larger; equal lengths compare digit-wise.
                let ord = nx.len().cmp(&ny.len()).then_with(|| nx.cmp(ny));
                if ord != Ordering::Equal {
                    return ord;
                }
                (x, y) = (rx, ry);
            }
            (Some(p), Some(q)) => {
                let ord = p.to_ascii_lowercase().cmp(&q.to_ascii_lowercase());
                if ord != Ordering::Equal {
                    return ord;
                }
                (x, y) = (&x[1..], &y[1..]);
            }
        }
    }
}

fn split_digits(s: &[u8]) -> (&[u8], &[u8]) {
    let n = s.iter().take_while(|c| c.is_ascii_digit()).count();
    s.split_at(n)
}

fn trim_zeros(s: &[u8]) -> &[u8] {
    let n = s.iter().take_while(|&&c| c == b'0').count();
    &s[n..]
}

/// Decodes one image file to 8-bit RGB (grey, alpha and 16-bit are converted; alpha dropped).
/// The size its header declares is checked ([`check_size`]) before the pixels are decoded.
pub fn read_image(path: &Path) -> Result<RgbFrame> {
    let len = std::fs::metadata(path)
        .map_err(|e| Error::Input(format!("cannot read the file: {e}")))?
        .len();
    if len == 0 {
        return Err(Error::Input("image file is empty (0 bytes)".into()));
    }
    let open = || {
        image::ImageReader::open(path)
            .and_then(|r| r.with_guessed_format())
            .map_err(|e| Error::Input(format!("cannot read image: {e}")))
    };
    // The header alone, without the decoder's own limits, so that the message below says
    // what is wrong.
    let mut header = open()?;
    header.no_limits();
    let decode_error = |e: image::ImageError| match e {
        image::ImageError::Limits(e) => Error::Input(format!(
            "image header: the image is too large to decode ({e})"
        )),
        e => Error::Input(format!("cannot decode image: {e}")),
    };
    let (w, h) = header.into_dimensions().map_err(decode_error)?;
    check_size(w as usize, h as usize).map_err(|e| Error::Input(format!("image header: {e}")))?;
    let mut reader = open()?;
    // The header's size is fine; these limits stop a decoder that would allocate more anyway.
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_SIDE as u32);
    limits.max_image_height = Some(MAX_SIDE as u32);
    limits.max_alloc = Some(8 * MAX_PIXELS as u64); // 16-bit RGBA
    reader.limits(limits);
    let image = reader.decode().map_err(decode_error)?;
    Ok(to_rgb_frame(image))
}

/// Converts any decoded image to an [`RgbFrame`].
pub fn to_rgb_frame(image: image::DynamicImage) -> RgbFrame {
    let rgb = image.into_rgb8();
    let (w, h) = (rgb.width() as usize, rgb.height() as usize);
    RgbFrame::new(w, h, rgb.into_raw())
}

/// Reads fixed-size rgb24 frames from a byte stream; a partial last frame is an error.
struct RawReader<R> {
    reader: R,
    width: usize,
    height: usize,
    /// Whole frames read so far.
    frames: u64,
    done: bool,
}

impl<R: Read> RawReader<R> {
    fn new(reader: R, width: usize, height: usize) -> Self {
        Self {
            reader,
            width,
            height,
            frames: 0,
            done: false,
        }
    }

    fn next(&mut self) -> Option<Result<RgbFrame>> {
        if self.done {
            return None;
        }
        if let Err(e) = check_size(self.width, self.height) {
            self.done = true;
            return Some(Err(Error::Input(e)));
        }
        let want = 3 * self.width * self.height;
        let mut data = vec![0u8; want];
        let mut got = 0;
        while got < want {
            match self.reader.read(&mut data[got..]) {
                Ok(0) => break,
                Ok(n) => got += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => {
                    self.done = true;
                    return Some(Err(Error::Input(format!("read failed: {e}"))));
                }
            }
        }
        if got == want {
            self.frames += 1;
            return Some(Ok(RgbFrame::new(self.width, self.height, data)));
        }
        self.done = true;
        (got > 0).then(|| {
            Err(Error::Input(format!(
                "stream ends inside the frame: got {got} of {want} bytes \
                 (a {}x{} rgb24 frame); is the size right?",
                self.width, self.height
            )))
        })
    }
}

/// A video decoded by an `ffmpeg` child process.
struct Video {
    child: Child,
    raw: RawReader<BufReader<std::process::ChildStdout>>,
    /// Collects ffmpeg's stderr so a full pipe never blocks it; read at the end.
    stderr: Option<JoinHandle<String>>,
    /// Frame rate (numerator, denominator), for timestamps.
    rate: Option<(u64, u64)>,
    /// The fewest frames a complete file decodes to, and what the container said.
    expected: Option<(u64, String)>,
    /// The frames the container declares, for progress.
    total: Option<u64>,
    ended: bool,
}

impl Video {
    fn open(path: &Path) -> Result<Self> {
        let p = probe(path)?;
        check_size(p.width, p.height)
            .map_err(|e| Error::Input(format!("{}: {e}", path.display())))?;
        let mut child = Command::new("ffmpeg")
            .args(["-v", "error", "-nostdin", "-noautorotate", "-i"])
            .arg(path)
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24", "-"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| spawn_error("ffmpeg", e))?;
        let stdout = child.stdout.take().expect("piped stdout");
        let stderr = child.stderr.take().map(collect);
        Ok(Self {
            child,
            raw: RawReader::new(BufReader::new(stdout), p.width, p.height),
            stderr,
            rate: p.rate,
            expected: p.expected,
            total: p.total,
            ended: false,
        })
    }

    /// Frame `index`'s time in seconds from the start (ffmpeg writes raw video at the
    /// stream's constant frame rate), to the microsecond.
    fn seconds(&self, index: u64) -> Option<f64> {
        let (num, den) = self.rate?;
        Some((index as f64 * den as f64 / num as f64 * 1e6).round() / 1e6)
    }

    fn next(&mut self) -> Option<Result<RgbFrame>> {
        if self.ended {
            return None;
        }
        match self.raw.next() {
            Some(Ok(frame)) => Some(Ok(frame)),
            Some(Err(e)) => {
                let _ = self.child.kill();
                Some(Err(e))
            }
            // End of the stream: fine only if ffmpeg says so and the file had no more frames.
            None => {
                self.ended = true;
                let status = self.child.wait();
                let log = self.stderr.take().and_then(|h| h.join().ok());
                let log = log.unwrap_or_default();
                match status {
                    Ok(s) if s.success() => self.check_complete(log.trim()).err().map(Err),
                    Ok(s) => Some(Err(Error::Input(format!(
                        "ffmpeg failed ({s}) before this frame: {}",
                        log.trim()
                    )))),
                    Err(e) => Some(Err(Error::Input(format!("waiting for ffmpeg: {e}")))),
                }
            }
        }
    }

    /// After ffmpeg exited 0: were all frames the container declares decoded, without
    /// errors? ffmpeg exits 0 on a truncated file, so its exit status is not enough.
    fn check_complete(&self, log: &str) -> Result<()> {
        let decoded = self.raw.frames;
        let short = self.expected.as_ref().filter(|(n, _)| decoded < *n);
        if short.is_none() && log.is_empty() {
            return Ok(());
        }
        let mut message = match decoded {
            0 => "the video is truncated or damaged: no frame could be decoded".to_string(),
            n => {
                let at = self
                    .seconds(n - 1)
                    .map(|t| format!(" at {t} s"))
                    .unwrap_or_default();
                format!(
                    "the video is truncated or damaged: the last frame decoded is {}{at}",
                    n - 1
                )
            }
        };
        if let Some((n, why)) = short {
            message += &format!(" ({decoded} decoded, but {why}: {n} or more were due)");
        }
        if !log.is_empty() {
            let first: Vec<&str> = log.lines().take(3).collect();
            message += &format!("; ffmpeg reports: {}", first.join(" | "));
        }
        Err(Error::Input(message))
    }
}

impl Drop for Video {
    fn drop(&mut self) {
        // A run that stops early must not leave ffmpeg running or a zombie behind.
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}

fn collect(mut stderr: ChildStderr) -> JoinHandle<String> {
    std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stderr.read_to_string(&mut s);
        s
    })
}

fn spawn_error(tool: &str, e: std::io::Error) -> Error {
    if e.kind() == std::io::ErrorKind::NotFound {
        Error::FfmpegMissing { tool: tool.into() }
    } else {
        Error::Input(format!("cannot start {tool}: {e}"))
    }
}

/// What `ffprobe` says about the first video stream.
struct Probe {
    width: usize,
    height: usize,
    rate: Option<(u64, u64)>,
    /// The fewest frames a complete file has: the stream's frame count, or the container's
    /// duration times the frame rate (less one, for rounding); with the reason.
    expected: Option<(u64, String)>,
    /// The stream's frame count, or duration times frame rate.
    total: Option<u64>,
}

fn probe(path: &Path) -> Result<Probe> {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=width,height,nb_frames,r_frame_rate:format=duration",
        ])
        .args(["-of", "json"])
        .arg(path)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| spawn_error("ffprobe", e))?;
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap_or_default();
    let stream = &json["streams"][0];
    let number = |v: &serde_json::Value| -> Option<u64> {
        v.as_u64().or_else(|| v.as_str()?.trim().parse().ok())
    };
    let rate = stream["r_frame_rate"].as_str().and_then(|r| {
        let (n, d) = r.split_once('/')?;
        let (n, d) = (n.trim().parse::<u64>().ok()?, d.trim().parse::<u64>().ok()?);
        (n > 0 && d > 0).then_some((n, d))
    });
    let duration = json["format"]["duration"]
        .as_str()
        .and_then(|d| d.trim().parse::<f64>().ok())
        .filter(|d| d.is_finite() && *d > 0.0);
    let declared = number(&stream["nb_frames"]).filter(|&n| n > 0);
    let from_duration = duration.zip(rate).map(|(d, (num, den))| {
        let fps = num as f64 / den as f64;
        ((d * fps).floor() as u64, d, fps)
    });
    let expected = match (declared, from_duration) {
        (Some(n), _) => Some((n, "the stream declares".to_string())),
        (None, Some((n, d, fps))) if n > 1 => {
            Some((n - 1, format!("the container says {d} s at {fps} frames/s")))
        }
        _ => None,
    };
    let total = declared.or(from_duration.map(|(n, _, _)| n));
    match (
        out.status.success(),
        number(&stream["width"]),
        number(&stream["height"]),
    ) {
        (true, Some(w), Some(h)) if w > 0 && h > 0 => Ok(Probe {
            width: w as usize,
            height: h as usize,
            rate,
            expected,
            total,
        }),
        _ => Err(Error::Input(format!(
            "{} is not an image folder, an image or a video FFmpeg can read: {}",
            path.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_order_compares_numbers_as_numbers() {
        let mut names = vec![
            "frame10.png",
            "frame2.png",
            "Frame1.png",
            "frame02.png",
            "frame1b.png",
            "a.png",
            "frame100.png",
        ];
        names.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(
            names,
            [
                "a.png",
                "Frame1.png",
                "frame1b.png",
                "frame02.png",
                "frame2.png",
                "frame10.png",
                "frame100.png"
            ]
        );
        assert_eq!(natural_cmp("x9", "x00010"), Ordering::Less);
        assert_eq!(natural_cmp("same", "same"), Ordering::Equal);
    }

    #[test]
    fn sizes_parse_and_reject_nonsense() {
        assert_eq!(parse_size("640x360"), Ok((640, 360)));
        assert_eq!(parse_size("64X48"), Ok((64, 48)));
        for bad in ["640", "0x10", "10x", "axb", "-1x5"] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn raw_stream_yields_frames_and_rejects_a_partial_one() {
        let bytes: Vec<u8> = (0..(2 * 12 + 5)).map(|i| i as u8).collect();
        let mut src = Source::from_raw(Box::new(std::io::Cursor::new(bytes)), 2, 2, "stdin");
        let f0 = src.next().unwrap().unwrap();
        assert_eq!((f0.index, f0.frame.data[11]), (0, 11));
        assert_eq!(src.next().unwrap().unwrap().frame.data[0], 12);
        let err = src.next().unwrap().unwrap_err().to_string();
        assert!(err.starts_with("frame 2 (stdin)"), "{err}");
        assert!(err.contains("got 5 of 12 bytes"), "{err}");
        assert!(src.next().is_none());
    }

    #[test]
    fn raw_stream_of_whole_frames_ends_cleanly() {
        let mut src = Source::from_raw(Box::new(std::io::Cursor::new(vec![7u8; 24])), 2, 2, "s");
        assert_eq!(src.by_ref().filter(|r| r.is_ok()).count(), 2);
        assert!(src.next().is_none());
    }

    #[test]
    fn any_pixel_format_becomes_rgb8() {
        use image::{DynamicImage, ImageBuffer, Luma, LumaA, Rgb, Rgba};
        let grey = DynamicImage::ImageLuma8(ImageBuffer::from_pixel(2, 1, Luma([9u8])));
        assert_eq!(to_rgb_frame(grey).data, [9; 6]);
        let grey_alpha =
            DynamicImage::ImageLumaA8(ImageBuffer::from_pixel(1, 1, LumaA([200u8, 0])));
        assert_eq!(to_rgb_frame(grey_alpha).data, [200; 3]);
        let rgba = DynamicImage::ImageRgba8(ImageBuffer::from_pixel(1, 2, Rgba([1u8, 2, 3, 4])));
        let f = to_rgb_frame(rgba);
        assert_eq!((f.width, f.height, f.data), (1, 2, vec![1, 2, 3, 1, 2, 3]));
        let deep =
            DynamicImage::ImageRgb16(ImageBuffer::from_pixel(1, 1, Rgb([65535u16, 0, 32896])));
        assert_eq!(to_rgb_frame(deep).data, [255, 0, 128]);
        let grey16 = DynamicImage::ImageLuma16(ImageBuffer::from_pixel(1, 1, Luma([257u16 * 40])));
        assert_eq!(to_rgb_frame(grey16).data, [40; 3]);
    }

    #[test]
    fn folder_reads_in_natural_order_and_checks_sizes() {
        let dir = std::env::temp_dir().join(format!("nettear-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let save = |name: &str, w: u32, v: u8| {
            image::GrayImage::from_pixel(w, 2, image::Luma([v]))
                .save(dir.join(name))
                .unwrap();
        };
        save("f10.PNG", 3, 10);
        save("f2.png", 3, 2);
        save("f11.png", 4, 11);
        std::fs::write(dir.join("notes.txt"), "not an image").unwrap();
        let mut src = Source::open(&Input::Path(dir.clone())).unwrap();
        assert_eq!(src.total(), Some(3));
        assert_eq!(src.next().unwrap().unwrap().frame.data[0], 2);
        assert_eq!(src.next().unwrap().unwrap().frame.data[0], 10);
        let err = src.next().unwrap().unwrap_err().to_string();
        assert!(
            err.contains("frame 2 (") && err.contains("f11.png"),
            "{err}"
        );
        assert!(err.contains("4x2 but the clip started at 3x2"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
