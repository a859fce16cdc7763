//! Image sequences: a folder of PNG/JPEG/BMP/TIFF files (sorted with numbers compared as
//! numbers), a printf pattern like `frame_%05d.png`, or one still image as a one-frame video.

use crate::VideoError;
use crate::source::{Frame, FrameSource, Rational, VideoInfo};
use monocap_core::RgbImage;
use monocap_core::image::MAX_DIMENSION;
use std::path::{Path, PathBuf};

/// Frame rate given to sequences when the caller names none (PAL, the thesis camera's rate).
pub const DEFAULT_FPS: Rational = Rational::new(25, 1);
/// Extensions taken from a folder (case-insensitive); other files are ignored.
const EXTENSIONS: &[&str] = &["png", "jpg", "jpeg", "bmp", "tif", "tiff"];
/// Pattern start numbers tried, as ffmpeg does (0..=4), before giving up.
const PATTERN_START_TRIES: u64 = 5;
/// Upper bound on frames enumerated from a pattern, so a runaway scan cannot hang.
const MAX_PATTERN_FRAMES: u64 = 10_000_000;

/// Streams frames from numbered or sorted image files.
pub struct ImageSequence {
    path: PathBuf,
    files: Vec<PathBuf>,
    info: VideoInfo,
    next: usize,
}

/// Splits a name into text and number runs, so "f2" sorts before "f10".
fn natural_key(s: &str) -> Vec<(String, u128)> {
    let mut key = Vec::new();
    let mut text = String::new();
    let mut chars = s.chars().peekable();
    while let Some(&c) = chars.peek() {
        if c.is_ascii_digit() {
            let mut n: u128 = 0;
            while let Some(&d) = chars.peek() {
                let Some(v) = d.to_digit(10) else { break };
                n = n.saturating_mul(10).saturating_add(u128::from(v));
                chars.next();
            }
            key.push((std::mem::take(&mut text), n));
        } else {
            text.push(c);
            chars.next();
        }
    }
    key.push((text, 0));
    key
}

/// Expands a printf pattern (`%d` or `%0Nd`) for `n`.
fn expand_pattern(pattern: &str, n: u64) -> Option<String> {
    let i = pattern.rfind('%')?;
    let rest = &pattern[i + 1..];
    let digits = rest.chars().take_while(|c| c.is_ascii_digit()).count();
    if !rest[digits..].starts_with('d') {
        return None;
    }
    let width: usize = if digits == 0 {
        0
    } else {
        rest[..digits].parse().ok()?
    };
    Some(format!(
        "{}{:0width$}{}",
        &pattern[..i],
        n,
        &rest[digits + 1..],
        width = width
    ))
}

impl ImageSequence {
    /// Opens a folder, a printf pattern, or a single image file.
    pub fn open(path: impl AsRef<Path>, fps: Rational) -> Result<Self, VideoError> {
        let path = path.as_ref().to_path_buf();
        let files = if path.is_dir() {
            Self::list_folder(&path)?
        } else if !path.exists() && crate::sniff::is_pattern(&path) {
            Self::list_pattern(&path)?
        } else {
            vec![path.clone()]
        };
        let Some(first) = files.first() else {
            return Err(VideoError::NoImages {
                detail: if path.is_dir() {
                    "the folder has no .png/.jpg/.jpeg/.bmp/.tif/.tiff files".into()
                } else {
                    format!("no file matches the pattern for numbers 0..{PATTERN_START_TRIES}")
                },
                path: path.clone(),
            });
        };
        let (width, height) =
            image::image_dimensions(first).map_err(|e| VideoError::BadHeader {
                path: first.clone(),
                offset: 0,
                message: format!("cannot read image header: {e}"),
            })?;
        if width == 0 || height == 0 || width > MAX_DIMENSION || height > MAX_DIMENSION {
            return Err(VideoError::Dimensions {
                path: first.clone(),
                width: width.into(),
                height: height.into(),
            });
        }
        let kind = first
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_uppercase())
            .unwrap_or_else(|| "image".into());
        let info = VideoInfo {
            width,
            height,
            fps,
            frame_count: Some(files.len() as u64),
            container: if files.len() == 1 && !path.is_dir() {
                "still image".into()
            } else {
                "image sequence".into()
            },
            codec: kind,
            decoder: "built-in (image crate)".into(),
            rotation: 0,
        };
        Ok(Self {
            path,
            files,
            info,
            next: 0,
        })
    }

    fn list_folder(dir: &Path) -> Result<Vec<PathBuf>, VideoError> {
        let entries = std::fs::read_dir(dir).map_err(|e| VideoError::io(dir, "list folder", e))?;
        let mut files = Vec::new();
        for entry in entries {
            let entry = entry.map_err(|e| VideoError::io(dir, "list folder", e))?;
            let p = entry.path();
            let ok = p
                .extension()
                .map(|e| EXTENSIONS.contains(&e.to_string_lossy().to_ascii_lowercase().as_str()))
                .unwrap_or(false);
            if ok && p.is_file() {
                files.push(p);
            }
        }
        files.sort_by_cached_key(|p| {
            natural_key(&p.file_name().unwrap_or_default().to_string_lossy())
        });
        Ok(files)
    }

    fn list_pattern(pattern: &Path) -> Result<Vec<PathBuf>, VideoError> {
        let pat = pattern.to_string_lossy().into_owned();
        let start = (0..PATTERN_START_TRIES).find(|&n| {
            expand_pattern(&pat, n)
                .map(|p| Path::new(&p).is_file())
                .unwrap_or(false)
        });
        let mut files = Vec::new();
        if let Some(start) = start {
            let mut n = start;
            while n - start < MAX_PATTERN_FRAMES {
                let Some(p) = expand_pattern(&pat, n) else {
                    break;
                };
                let p = PathBuf::from(p);
                if !p.is_file() {
                    break;
                }
                files.push(p);
                n += 1;
            }
        }
        Ok(files)
    }

    /// The files in frame order.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }
}

/// Decodes one image file to RGB8. JPEGs go through the MJPEG decoder, so their chroma is
/// upsampled as ffmpeg does it (a still decoder's smooth filter differs by 5-7 levels).
pub(crate) fn load_rgb(path: &Path, index: u64) -> Result<RgbImage, VideoError> {
    let corrupt = |message: String| VideoError::CorruptFrame {
        path: path.to_path_buf(),
        index,
        message,
    };
    let is_jpeg = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("jpg") || e.eq_ignore_ascii_case("jpeg"));
    if is_jpeg {
        let data = std::fs::read(path).map_err(|e| corrupt(e.to_string()))?;
        return crate::mjpeg::decode_jpeg(&data).map_err(corrupt);
    }
    let img = image::open(path).map_err(|e| corrupt(e.to_string()))?;
    let rgb = img.to_rgb8();
    let (w, h) = rgb.dimensions();
    RgbImage::from_vec(w, h, rgb.into_raw()).map_err(|e| corrupt(e.to_string()))
}

impl FrameSource for ImageSequence {
    fn info(&self) -> &VideoInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, VideoError> {
        let Some(file) = self.files.get(self.next) else {
            return Ok(None);
        };
        let index = self.next as u64;
        let image = load_rgb(file, index)?;
        if image.width() != self.info.width || image.height() != self.info.height {
            return Err(VideoError::CorruptFrame {
                path: file.clone(),
                index,
                message: format!(
                    "image is {}x{}, the sequence started at {}x{}",
                    image.width(),
                    image.height(),
                    self.info.width,
                    self.info.height
                ),
            });
        }
        self.next += 1;
        Ok(Some(Frame {
            index,
            time_s: self.info.time_of(index),
            image,
            luma: None,
        }))
    }

    fn seek(&mut self, index: u64) -> Result<(), VideoError> {
        if index > self.files.len() as u64 {
            return Err(VideoError::SeekOutOfRange {
                path: self.path.clone(),
                index,
                count: self.files.len() as u64,
            });
        }
        self.next = index as usize;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pattern_expansion_and_natural_order() {
        assert_eq!(
            expand_pattern("a/f_%05d.png", 42).as_deref(),
            Some("a/f_00042.png")
        );
        assert_eq!(expand_pattern("f%d.png", 7).as_deref(), Some("f7.png"));
        assert_eq!(expand_pattern("f.png", 7), None);
        let mut v = vec!["f10.png", "f2.png", "f1.png"];
        v.sort_by_key(|s| natural_key(s));
        assert_eq!(v, ["f1.png", "f2.png", "f10.png"]);
    }
}
