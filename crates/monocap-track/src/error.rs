//! The one error type of the tracking crate.

use std::path::PathBuf;

/// Everything that can go wrong while detecting, labelling, tracking or reading/writing tracks.
#[derive(Debug, thiserror::Error)]
pub enum TrackError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// A line of a text file (tracks.csv, corrections) that cannot be parsed.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file (or a name for in-memory text).
        path: String,
        /// 1-based line number.
        line: usize,
        /// What was wrong.
        message: String,
    },
    /// The init frame could not be labelled; the message lists what was found and where.
    #[error("init-pose labelling failed: {message}")]
    Label {
        /// What was expected, what was found and where.
        message: String,
    },
    /// A value that does not fit the calibration (unknown marker, frame size mismatch, ...).
    #[error("{0}")]
    Invalid(String),
    /// A PNG could not be encoded or written.
    #[error("{path}: image encoding failed: {message}")]
    Image {
        /// The file.
        path: PathBuf,
        /// The encoder's message.
        message: String,
    },
    /// An error from the core crate (image sizes, marker sets).
    #[error(transparent)]
    Core(#[from] monocap_core::CoreError),
}
