//! The one error type of this crate: every message names the file and, where it helps, the byte
//! offset or frame index, so a user can tell what was wrong without a debugger.

use std::path::PathBuf;

/// Everything that can go wrong while opening, reading or writing video.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    /// The operating system refused a read, write, open or rename.
    #[error("{path}: {op}: {source}")]
    Io {
        /// The file involved.
        path: PathBuf,
        /// What was being done ("open", "read frame 12", ...).
        op: String,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },

    /// The file has no bytes at all.
    #[error("{path}: the file is empty (0 bytes)")]
    Empty {
        /// The file involved.
        path: PathBuf,
    },

    /// The content matches no container or image format monocap knows.
    #[error("{path}: not a video or image file monocap recognises (first bytes: {magic})")]
    UnknownFormat {
        /// The file involved.
        path: PathBuf,
        /// The first bytes in hex, to help identify the file.
        magic: String,
    },

    /// A folder or pattern named no image files.
    #[error("{path}: no image files found ({detail})")]
    NoImages {
        /// The folder or pattern.
        path: PathBuf,
        /// What was looked for.
        detail: String,
    },

    /// A numbered image sequence has a hole or two files for one number.
    #[error("{path}: image sequence: {message}")]
    Sequence {
        /// The folder or pattern.
        path: PathBuf,
        /// Which number is missing or doubled, and where.
        message: String,
    },

    /// The format was recognised but only the ffmpeg route decodes it, and ffmpeg is absent.
    #[error(
        "{path}: found {format}, which monocap decodes through ffmpeg, but no ffmpeg executable \
         was found on PATH; installing ffmpeg (e.g. `apt-get install ffmpeg`) enables it"
    )]
    NeedsFfmpeg {
        /// The file involved.
        path: PathBuf,
        /// The container/codec that was found, e.g. "DV video in AVI".
        format: String,
    },

    /// A header or index ends before its declared size.
    #[error("{path}: truncated: {what} ends at byte {offset}")]
    Truncated {
        /// The file involved.
        path: PathBuf,
        /// What was cut short.
        what: String,
        /// Byte offset where the data ran out.
        offset: u64,
    },

    /// A header is malformed.
    #[error("{path}: bad header at byte {offset}: {message}")]
    BadHeader {
        /// The file involved.
        path: PathBuf,
        /// Byte offset of the offending field.
        offset: u64,
        /// What was wrong.
        message: String,
    },

    /// A header claims a frame size that is zero or beyond `monocap_core::image::MAX_DIMENSION`.
    #[error(
        "{path}: frame size {width}x{height} is not usable (each side must be 1..={max})",
        max = monocap_core::image::MAX_DIMENSION
    )]
    Dimensions {
        /// The file involved.
        path: PathBuf,
        /// Claimed width.
        width: u64,
        /// Claimed height.
        height: u64,
    },

    /// The container is known but this pixel format / codec variant is not decoded.
    #[error("{path}: unsupported: {what}")]
    Unsupported {
        /// The file involved.
        path: PathBuf,
        /// What is not supported.
        what: String,
    },

    /// The file holds no video stream (e.g. an audio-only MP4).
    #[error("{path}: no video track found ({detail})")]
    NoVideoTrack {
        /// The file involved.
        path: PathBuf,
        /// What was found instead.
        detail: String,
    },

    /// One frame could not be decoded; frames before it were delivered.
    #[error("{path}: frame {index} is corrupt: {message}")]
    CorruptFrame {
        /// The file involved.
        path: PathBuf,
        /// Index (display order) of the bad frame.
        index: u64,
        /// What the decoder said.
        message: String,
    },

    /// The stream ended in the middle of a frame.
    #[error("{path}: truncated: frame {index} is incomplete ({got} of {expected} bytes)")]
    TruncatedFrame {
        /// The file involved.
        path: PathBuf,
        /// Index of the incomplete frame.
        index: u64,
        /// Bytes present.
        got: u64,
        /// Bytes a full frame needs.
        expected: u64,
    },

    /// The ffmpeg child process failed; its stderr is quoted.
    #[error("{path}: ffmpeg failed ({status}): {stderr}")]
    Ffmpeg {
        /// The file involved.
        path: PathBuf,
        /// Exit status or what went wrong with the process.
        status: String,
        /// The tail of ffmpeg's stderr.
        stderr: String,
    },

    /// A seek asked for a frame beyond the end.
    #[error("{path}: cannot seek to frame {index}: the video has {count} frames")]
    SeekOutOfRange {
        /// The file involved.
        path: PathBuf,
        /// The requested index.
        index: u64,
        /// Frames in the video.
        count: u64,
    },

    /// A writer was given something it cannot write.
    #[error("{path}: cannot write: {message}")]
    Write {
        /// The file involved.
        path: PathBuf,
        /// What was wrong.
        message: String,
    },

    /// The decoding thread stopped unexpectedly.
    #[error("decoder thread stopped: {0}")]
    Thread(String),
}

impl VideoError {
    /// Builds an [`VideoError::Io`] for `path`.
    pub(crate) fn io(
        path: &std::path::Path,
        op: impl Into<String>,
        source: std::io::Error,
    ) -> Self {
        VideoError::Io {
            path: path.to_path_buf(),
            op: op.into(),
            source,
        }
    }
}

/// Hex of the first bytes of a file, for [`VideoError::UnknownFormat`].
pub(crate) fn hex_prefix(bytes: &[u8]) -> String {
    let n = bytes.len().min(16);
    if n == 0 {
        return "none".into();
    }
    bytes[..n]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect::<Vec<_>>()
        .join(" ")
}
