//! The one error type of the core crate.

/// Errors from building core values out of data that came from outside.
#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    /// An image size that is zero or beyond the sane bound.
    #[error("image size {width}x{height} is outside 1..={max} pixels per side", max = crate::image::MAX_DIMENSION)]
    ImageDimensions { width: u32, height: u32 },
    /// Pixel data whose length does not match the stated size.
    #[error("image {width}x{height}x{channels}: expected {expected} bytes, got {actual}")]
    ImageSize {
        width: u32,
        height: u32,
        channels: usize,
        expected: usize,
        actual: usize,
    },
    /// A skeleton that is not a tree of uniquely named joints.
    #[error("skeleton: {0}")]
    Skeleton(String),
    /// A marker set that cannot be used (unknown marker, cycle, unknown joint, bad TOML).
    #[error("marker set {source_name}: {message}")]
    MarkerSet {
        source_name: String,
        message: String,
    },
}
