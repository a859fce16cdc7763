//! The one error type of the BVH crate.

use std::path::PathBuf;

/// Everything that can go wrong reading or writing a BVH file.
#[derive(Debug, thiserror::Error)]
pub enum BvhError {
    /// The text is not a valid BVH file; `line` and `column` are 1-based, the column counts
    /// characters (a tab is one column).
    #[error("{source_name}:{line}:{column}: {message}")]
    Syntax {
        /// The file name given to [`crate::parse`].
        source_name: String,
        /// 1-based line of the problem.
        line: usize,
        /// 1-based column (in characters) of the problem.
        column: usize,
        /// What was wrong.
        message: String,
    },
    /// Reading, writing or renaming a file failed.
    #[error("{}: cannot {action}: {error}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// What was being done ("read", "write", "rename into place").
        action: &'static str,
        /// The operating system's error.
        #[source]
        error: std::io::Error,
    },
}

impl BvhError {
    /// The 1-based line of the problem, when it has a place in the text.
    pub fn line(&self) -> Option<usize> {
        match self {
            BvhError::Syntax { line, .. } => Some(*line),
            BvhError::Io { .. } => None,
        }
    }

    /// The 1-based column of the problem, when it has a place in the text.
    pub fn column(&self) -> Option<usize> {
        match self {
            BvhError::Syntax { column, .. } => Some(*column),
            BvhError::Io { .. } => None,
        }
    }

    /// The bare description of the problem, without file name or position.
    pub fn message(&self) -> String {
        match self {
            BvhError::Syntax { message, .. } => message.clone(),
            BvhError::Io { action, error, .. } => format!("cannot {action}: {error}"),
        }
    }
}

/// 1-based (line, column) of byte `offset` in `text`; the column counts characters.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.bytes().filter(|&b| b == b'\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}
