//! The crate's error type: every failure a user can hit, with a message they can act on.

use crate::config::ConfigError;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(
        "frame {index} is {got_w}x{got_h} but the clip started at {want_w}x{want_h}; \
         all frames of one run must have the same size"
    )]
    FrameSize {
        index: u64,
        want_w: usize,
        want_h: usize,
        got_w: usize,
        got_h: usize,
    },
    #[error("frame {index} is empty (0x0 pixels)")]
    EmptyFrame { index: u64 },
    #[error("GPU: {0}")]
    Gpu(String),
    #[error("input: {0}")]
    Input(String),
    #[error("input {path} does not exist")]
    InputMissing { path: String },
    #[error("no images (png, jpg, jpeg, bmp, tif, tiff) in folder {path}")]
    EmptyFolder { path: String },
    /// A problem with one input frame; `label` says where it came from (file, stream).
    #[error("frame {index} ({label}): {message}")]
    FrameInput {
        index: u64,
        label: String,
        message: String,
    },
    #[error(
        "{tool} not found: reading video needs FFmpeg; install it with \
         `apt-get install ffmpeg` (Debian/Ubuntu) or see https://ffmpeg.org/download.html"
    )]
    FfmpegMissing { tool: String },
    #[error("output: {0}")]
    Output(String),
    #[error("{context}: {source}")]
    Io {
        context: String,
        source: std::io::Error,
    },
}

impl Error {
    /// Wraps an I/O error with what was being done.
    pub fn io(context: impl Into<String>, source: std::io::Error) -> Self {
        Error::Io {
            context: context.into(),
            source,
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
