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
    /// A one-frame-at-a-time call (`process`) while submitted frames await their results.
    #[error(
        "{in_flight} submitted frame(s) have not been received yet; take their results \
         (next_result / receive) before processing a frame on its own"
    )]
    InFlight { in_flight: usize },
    /// `receive` / `next_result` with no frame submitted.
    #[error("no frame in flight: submit a frame before asking for its result")]
    NothingInFlight,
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
    /// A problem with the masks `eval` compares; the message names the file or folder.
    #[error("eval: {0}")]
    Eval(String),
    /// The OS error is part of the message, not a separate `source`, so that printing the
    /// error chain does not repeat it.
    #[error("{context}: {error}")]
    Io {
        context: String,
        error: std::io::Error,
    },
    /// Another run holds the output folder.
    #[error("output folder {dir} is in use by another nettear run (process {pid}, lock file {lock}); wait for it to finish or choose another folder")]
    Locked {
        dir: String,
        pid: String,
        lock: String,
    },
    /// The run stopped on SIGINT or SIGTERM; the frames before it are complete.
    #[error("interrupted")]
    Interrupted { signal: i32 },
}

impl Error {
    /// Wraps an I/O error with what was being done.
    pub fn io(context: impl Into<String>, error: std::io::Error) -> Self {
        Error::Io {
            context: context.into(),
            error,
        }
    }

    /// The process exit status for this error: 128 + the signal for an interrupted run (130
    /// for SIGINT, 143 for SIGTERM), else 1.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Interrupted { signal } => (128 + signal) as u8,
            _ => 1,
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
