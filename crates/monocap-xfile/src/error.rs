//! The crate's one error type.

use std::fmt;

/// Where in a file something was found: a line for text, a byte offset for binary data.
#[derive(Clone, Copy, Debug, Default)]
pub enum Location {
    /// Not known (objects built in memory).
    #[default]
    Unknown,
    /// 1-based line of a text file (of the decompressed text for `tzip`).
    Line(u32),
    /// Byte offset in a binary file (of the decompressed stream for `bzip`).
    Offset(u64),
}

/// Locations say where content came from, not what it is: two trees with the same content are
/// equal wherever they were read from, so every location compares equal.
impl PartialEq for Location {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Unknown => write!(f, "(no position)"),
            Location::Line(l) => write!(f, "line {l}"),
            Location::Offset(o) => write!(f, "byte {o}"),
        }
    }
}

/// Everything that can go wrong reading, writing or applying .x files.
#[derive(Debug, thiserror::Error)]
pub enum XError {
    /// The file is not well-formed or its content contradicts itself.
    #[error("{file}: {at}: {message}")]
    Parse {
        /// File name (or a label for in-memory data).
        file: String,
        /// Where the problem is.
        at: Location,
        /// What is wrong.
        message: String,
    },
    /// Reading or writing the file failed.
    #[error("{file}: {source}")]
    Io {
        /// The path.
        file: String,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A joint map (TOML) could not be read.
    #[error("joint map {source_name}: {message}")]
    Map {
        /// Where the map came from.
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// A motion cannot be applied to a character (no joints match, unknown frame, ...).
    #[error("apply: {0}")]
    Apply(String),
}

impl XError {
    /// Shorthand for a parse error.
    pub(crate) fn parse(file: &str, at: Location, message: impl Into<String>) -> XError {
        XError::Parse {
            file: file.to_string(),
            at,
            message: message.into(),
        }
    }
}
