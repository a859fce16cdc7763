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
/// Largest step between frame numbers taken as a sequence's numbering (an export of every
/// other, or every tenth, frame); a larger first gap is a hole.
const MAX_NUMBER_STEP: u64 = 10;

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

/// A file name split around its last run of digits: `frame_00012.png` is
/// (`frame_`, 12, 5 digits, `.png`).
#[derive(Debug, PartialEq)]
struct Numbered<'a> {
    prefix: &'a str,
    number: u128,
    digits: usize,
    suffix: &'a str,
}

/// Splits `name` around the last run of digits before its extension; `None` without digits.
fn split_number(name: &str) -> Option<Numbered<'_>> {
    let stem_len = name.rfind('.').unwrap_or(name.len());
    let stem = &name[..stem_len];
    let end = stem.rfind(|c: char| c.is_ascii_digit())? + 1;
    let start = stem[..end]
        .rfind(|c: char| !c.is_ascii_digit())
        .map_or(0, |i| i + 1);
    let number = stem[start..end].parse().ok()?;
    Some(Numbered {
        prefix: &name[..start],
        number,
        digits: end - start,
        suffix: &name[end..],
    })
}

/// Keeps a folder's numbered sequence: when more than half of the images share one naming
/// pattern (`frame_%05d.png`, the same text around the number), the files that do not match
/// it are ignored (a stray `zzz_extra.png` or `cover.png` is not a frame), and a number
/// missing from the run, or given twice, is an error naming it. The run's step is its first
/// two numbers' difference (up to [`MAX_NUMBER_STEP`]: frames exported every other one are
/// numbered 0, 2, 4, …), returned with the files. Without such a majority (no numbers, or
/// several patterns side by side) every image is kept in natural order, step 1.
fn numbered_run(dir: &Path, files: Vec<PathBuf>) -> Result<(Vec<PathBuf>, u64), VideoError> {
    let names: Vec<String> = files
        .iter()
        .map(|p| {
            p.file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    let split: Vec<Option<Numbered<'_>>> = names.iter().map(|n| split_number(n)).collect();
    let same = |a: &Numbered<'_>, b: &Numbered<'_>| a.prefix == b.prefix && a.suffix == b.suffix;
    let count = |k: &Numbered<'_>| split.iter().flatten().filter(|s| same(s, k)).count();
    let Some((best, members)) = split
        .iter()
        .flatten()
        .map(|k| (k, count(k)))
        .max_by_key(|&(_, c)| c)
    else {
        return Ok((files, 1));
    };
    if members < 2 || 2 * members <= files.len() {
        return Ok((files, 1));
    }
    let mut run: Vec<(&Numbered<'_>, &PathBuf)> = split
        .iter()
        .zip(&files)
        .filter_map(|(s, f)| s.as_ref().filter(|s| same(s, best)).map(|s| (s, f)))
        .collect();
    run.sort_by_key(|(s, _)| s.number);
    let step = match run.as_slice() {
        [a, b, ..] if (2..=u128::from(MAX_NUMBER_STEP)).contains(&(b.0.number - a.0.number)) => {
            b.0.number - a.0.number
        }
        _ => 1,
    };
    for (i, pair) in run.windows(2).enumerate() {
        check_step(dir, pair[0].0, pair[1].0, i + 1, step)?;
    }
    let files = run.into_iter().map(|(_, f)| f.clone()).collect();
    Ok((files, step as u64))
}

/// The file name `n` would have next to `like`.
fn numbered_name(like: &Numbered<'_>, n: u128) -> String {
    format!("{}{n:0w$}{}", like.prefix, like.suffix, w = like.digits)
}

/// Checks that `b` follows `a` directly in a run numbered every `step`; `index` is `b`'s
/// place in the video.
fn check_step(
    dir: &Path,
    a: &Numbered<'_>,
    b: &Numbered<'_>,
    index: usize,
    step: u128,
) -> Result<(), VideoError> {
    let error = |message: String| VideoError::Sequence {
        path: dir.to_path_buf(),
        message,
    };
    if a.number == b.number {
        return Err(error(format!(
            "{} and {} are both number {}",
            numbered_name(a, a.number),
            numbered_name(b, b.number),
            a.number
        )));
    }
    let missing = a.number.saturating_add(step);
    if b.number != missing && step > 1 {
        return Err(error(format!(
            "{} does not follow {}: the sequence is numbered every {step} (its first two numbers), so frame {index} should be {}",
            numbered_name(b, b.number),
            numbered_name(a, a.number),
            numbered_name(a, missing)
        )));
    }
    if b.number != missing {
        let also = if b.number - a.number > 2 {
            format!(" (numbers {missing} to {} are all missing)", b.number - 1)
        } else {
            String::new()
        };
        return Err(error(format!(
            "{} is missing: frame {index} of the sequence, between {} and {}{also}",
            numbered_name(a, missing),
            numbered_name(a, a.number),
            numbered_name(b, b.number)
        )));
    }
    Ok(())
}

/// The numbers of the files in a printf pattern's folder that its name matches (any number
/// of digits), or `None` where the pattern or the folder cannot be read that way.
fn pattern_numbers(pattern: &Path) -> Option<Vec<u64>> {
    let name = pattern.file_name()?.to_string_lossy().into_owned();
    let i = name.rfind('%')?;
    let rest = &name[i + 1..];
    let d = rest.find('d')?;
    let (prefix, suffix) = (&name[..i], &rest[d + 1..]);
    let dir = match pattern.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let entries = std::fs::read_dir(dir).ok()?;
    Some(
        entries
            .flatten()
            .filter_map(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                let digits = n.strip_prefix(prefix)?.strip_suffix(suffix)?;
                let ok = !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit());
                ok.then(|| digits.parse::<u64>().ok()).flatten()
            })
            .collect(),
    )
}

/// After a pattern's run from `start` at `step` stopped at the missing number `next`, checks
/// that the folder has no number the run passed over (off its step) and none after it (a
/// hole): either would be dropped silently.
fn check_pattern_run(
    pattern: &Path,
    pat: &str,
    (start, step): (u64, u64),
    next: u64,
) -> Result<(), VideoError> {
    let Some(numbers) = pattern_numbers(pattern) else {
        return Ok(());
    };
    let error = |message: String| VideoError::Sequence {
        path: pattern.to_path_buf(),
        message,
    };
    // File names only: the error's path is the pattern, which names the folder.
    let name = |n: u64| {
        expand_pattern(pat, n)
            .and_then(|p| Some(Path::new(&p).file_name()?.to_string_lossy().into_owned()))
            .unwrap_or_else(|| n.to_string())
    };
    let off_step = numbers
        .iter()
        .copied()
        .filter(|&n| n > start && n < next && (n - start) % step != 0)
        .min();
    if let Some(n) = off_step {
        let before = start + (n - start) / step * step;
        return Err(error(format!(
            "{} does not follow {}: the sequence is numbered every {step} (its first two numbers), so frame {} should be {}",
            name(n),
            name(before),
            (before - start) / step + 1,
            name(before + step)
        )));
    }
    if expand_pattern(pat, next).is_none_or(|p| Path::new(&p).is_file()) {
        return Ok(()); // the run stopped at its length limit, not at a hole
    }
    match numbers.into_iter().filter(|&n| n > next).min() {
        Some(n) => Err(error(format!(
            "{} is missing, but the sequence goes on (number {n} exists): \
             the frames after the hole would be dropped",
            name(next)
        ))),
        None => Ok(()),
    }
}

impl ImageSequence {
    /// The image files a folder, a printf pattern or a single image file stands for, in frame
    /// order (what [`ImageSequence::open`] reads), without reading any of them.
    pub fn frame_files(path: &Path) -> Result<Vec<PathBuf>, VideoError> {
        Ok(Self::frame_files_stepped(path)?.0)
    }

    /// The frame files and the step of their numbering (1 unless numbered every k).
    fn frame_files_stepped(path: &Path) -> Result<(Vec<PathBuf>, u64), VideoError> {
        if path.is_dir() {
            Self::list_folder(path)
        } else if !path.exists() && crate::sniff::is_pattern(path) {
            Self::list_pattern(path)
        } else {
            Ok((vec![path.to_path_buf()], 1))
        }
    }

    /// Opens a folder, a printf pattern, or a single image file.
    pub fn open(path: impl AsRef<Path>, fps: Rational) -> Result<Self, VideoError> {
        let path = path.as_ref().to_path_buf();
        let (files, step) = Self::frame_files_stepped(&path)?;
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
            notes: if step > 1 {
                vec![format!(
                    "numbered every {step}: each image is read as the next frame, at {fps} fps"
                )]
            } else {
                Vec::new()
            },
            field_order: None,
        };
        Ok(Self {
            path,
            files,
            info,
            next: 0,
        })
    }

    fn list_folder(dir: &Path) -> Result<(Vec<PathBuf>, u64), VideoError> {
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
        numbered_run(dir, files)
    }

    /// A pattern's files from its first number (0 to 4) at the step its first two numbers
    /// set (up to [`MAX_NUMBER_STEP`]), and the step.
    fn list_pattern(pattern: &Path) -> Result<(Vec<PathBuf>, u64), VideoError> {
        let pat = pattern.to_string_lossy().into_owned();
        let exists = |n: u64| {
            expand_pattern(&pat, n)
                .map(|p| Path::new(&p).is_file())
                .unwrap_or(false)
        };
        let Some(start) = (0..PATTERN_START_TRIES).find(|&n| exists(n)) else {
            return Ok((Vec::new(), 1));
        };
        let step = (1..=MAX_NUMBER_STEP)
            .find(|&k| exists(start + k))
            .unwrap_or(1);
        let mut files = Vec::new();
        let mut n = start;
        while (n - start) / step < MAX_PATTERN_FRAMES {
            let Some(p) = expand_pattern(&pat, n) else {
                break;
            };
            let p = PathBuf::from(p);
            if !p.is_file() {
                break;
            }
            files.push(p);
            n += step;
        }
        check_pattern_run(pattern, &pat, (start, step), n)?;
        Ok((files, step))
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

    #[test]
    fn names_split_around_their_last_number() {
        let n = split_number("take2_frame_00012.png").unwrap();
        assert_eq!(
            (n.prefix, n.number, n.digits, n.suffix),
            ("take2_frame_", 12, 5, ".png")
        );
        assert_eq!(numbered_name(&n, 9), "take2_frame_00009.png");
        assert_eq!(split_number("zzz_extra.png"), None);
        let n = split_number("7.tif").unwrap();
        assert_eq!((n.prefix, n.number, n.suffix), ("", 7, ".tif"));
    }
}
