//! Checks every video writer makes, in one place.

use crate::VideoError;
use monocap_core::RgbImage;
use monocap_core::image::MAX_DIMENSION;
use std::path::Path;

/// Refuses a frame size that is zero or beyond the sane bound before a file is created.
pub(crate) fn check_size(path: &Path, width: u32, height: u32) -> Result<(), VideoError> {
    if width == 0 || height == 0 || width > MAX_DIMENSION || height > MAX_DIMENSION {
        return Err(VideoError::Dimensions {
            path: path.to_path_buf(),
            width: width.into(),
            height: height.into(),
        });
    }
    Ok(())
}

/// Refuses frame number `index` when its size is not the file's.
pub(crate) fn check_frame(
    path: &Path,
    index: u64,
    img: &RgbImage,
    width: u32,
    height: u32,
) -> Result<(), VideoError> {
    if img.width() != width || img.height() != height {
        return Err(VideoError::Write {
            path: path.to_path_buf(),
            message: format!(
                "frame {index} is {}x{}, the file is {width}x{height}",
                img.width(),
                img.height(),
            ),
        });
    }
    Ok(())
}
