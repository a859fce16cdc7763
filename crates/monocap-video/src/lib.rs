//! monocap's video input: one [`FrameSource`] interface for every way monocap reads video, and
//! writers for tests and the renderer.
//!
//! [`open`] looks at a file's content (never its extension) and picks a reader:
//!
//! | input | reader |
//! | --- | --- |
//! | Y4M (4:2:0 any siting, 4:2:2, 4:4:4, mono) | built in ([`Y4mReader`]) |
//! | PNG/JPEG/BMP/TIFF: a folder, a printf pattern (`frame_%05d.png`) or one still | built in ([`ImageSequence`]) |
//! | AVI with MJPEG (Huffman tables inserted when missing) or uncompressed BGR | built in ([`AviReader`]) |
//! | MP4/MOV with H.264 (8-bit 4:2:0, incl. High/CABAC/B-frames) or HEVC Main/Main 10 | built in ([`Mp4Reader`]: re_mp4 + rusty_h264-decoder / rusty_h265) |
//! | anything else (DV, interlaced H.264, VP9, AV1, MKV, MPEG-TS, ...) | an `ffmpeg` child process ([`FfmpegReader`]) when ffmpeg is on PATH, else [`VideoError::NeedsFfmpeg`] naming the format |
//!
//! Frames come in display order as RGB8 with the source's luma plane where it has one;
//! [`spawn_decoder`] runs any source on its own thread behind a bounded queue.
//!
//! ```no_run
//! let mut src = monocap_video::open("clip.y4m")?;
//! println!("{}x{} at {} fps", src.info().width, src.info().height, src.info().fps);
//! while let Some(frame) = src.next_frame()? {
//!     let _rgb = &frame.image;
//! }
//! # Ok::<(), monocap_video::VideoError>(())
//! ```

pub mod adjust;
pub mod avi;
pub mod error;
pub mod ffmpeg;
pub mod field;
pub mod imageseq;
pub mod inspect;
pub mod mjpeg;
pub mod mp4;
mod quiet;
pub mod sniff;
pub mod source;
pub mod threaded;
mod writers;
pub mod y4m;
pub mod yuv;

pub use avi::{AviCodec, AviReader, AviWriter};
pub use error::VideoError;
pub use ffmpeg::{FfmpegFormat, FfmpegLocation, FfmpegReader, FfmpegWriter};
pub use imageseq::ImageSequence;
pub use inspect::{InspectReport, inspect, inspect_with};
pub use mp4::Mp4Reader;
pub use sniff::{Detected, detect};
pub use source::{DecodeSummary, Frame, FrameSource, Rational, VideoInfo, decode_all};
pub use threaded::{DecoderThread, Recycler, spawn_decoder};
pub use y4m::{Y4mReader, Y4mWriter};
pub use yuv::Chroma;

use std::path::Path;

/// Choices that change how [`open_with`] reads a file.
#[derive(Debug, Clone)]
pub struct OpenOptions {
    /// Where to look for ffmpeg (or [`FfmpegLocation::Disabled`] to never use it).
    pub ffmpeg: FfmpegLocation,
    /// The frame rate to read at: an image sequence's, which has none of its own (else
    /// [`imageseq::DEFAULT_FPS`]), or instead of a video's own (a slow-motion clip stored at
    /// playback rate, a wrong header).
    pub fps: Option<Rational>,
    /// Decode through ffmpeg even when a built-in decoder could read the file.
    pub prefer_ffmpeg: bool,
    /// Whether interlaced pictures are rebuilt from their first field.
    pub fields: field::FieldMode,
}

impl Default for OpenOptions {
    fn default() -> Self {
        Self {
            ffmpeg: FfmpegLocation::Auto,
            fps: None,
            prefer_ffmpeg: false,
            fields: field::FieldMode::Auto,
        }
    }
}

/// Opens any supported video (or image sequence) with the default options.
pub fn open(path: impl AsRef<Path>) -> Result<Box<dyn FrameSource>, VideoError> {
    open_with(path, &OpenOptions::default())
}

/// Opens any supported video, choosing the reader from the file's content, and reads it as
/// `opts` says (frame rate, interlacing: [`adjust::Adjusted`]).
pub fn open_with(
    path: impl AsRef<Path>,
    opts: &OpenOptions,
) -> Result<Box<dyn FrameSource>, VideoError> {
    let path = path.as_ref();
    if let Some(fps) = opts.fps
        && !(fps.is_valid() && fps.as_f64() <= MAX_FPS)
    {
        return Err(VideoError::Unsupported {
            path: path.to_path_buf(),
            what: format!("a frame rate of {fps} fps (expected above 0 and at most {MAX_FPS})"),
        });
    }
    let detected = detect(path, opts)?;
    let sequence = detected.is_image_sequence();
    let reader = open_reader(path, opts, detected)?;
    Ok(Box::new(adjust::Adjusted::new(reader, opts, sequence)))
}

/// Highest frame rate a video may be read at: high-speed cameras film at a few thousand.
pub const MAX_FPS: f64 = 10_000.0;

/// The reader for what `detect` found, delivering frames as stored.
fn open_reader(
    path: &Path,
    opts: &OpenOptions,
    detected: Detected,
) -> Result<Box<dyn FrameSource>, VideoError> {
    match detected {
        Detected::Y4m if !opts.prefer_ffmpeg => Ok(Box::new(Y4mReader::open(path)?)),
        d if d.is_image_sequence() => Ok(Box::new(ImageSequence::open(
            path,
            opts.fps.unwrap_or(imageseq::DEFAULT_FPS),
        )?)),
        Detected::Avi(_) if !opts.prefer_ffmpeg => match avi::AviReader::open(path)? {
            avi::AviOpen::Reader(r) => Ok(r),
            avi::AviOpen::NeedsFfmpeg(description) => via_ffmpeg(path, opts, description),
        },
        Detected::Mp4 if !opts.prefer_ffmpeg => match mp4::Mp4Reader::open(path)? {
            mp4::Mp4Open::Reader(r) => Ok(r),
            mp4::Mp4Open::NeedsFfmpeg(description) => via_ffmpeg(path, opts, description),
        },
        other => via_ffmpeg(path, opts, other.description()),
    }
}

/// Opens `path` through ffmpeg, or says that ffmpeg is needed for `description`.
fn via_ffmpeg(
    path: &Path,
    opts: &OpenOptions,
    description: String,
) -> Result<Box<dyn FrameSource>, VideoError> {
    let Some(ffmpeg) = opts.ffmpeg.find() else {
        return Err(VideoError::NeedsFfmpeg {
            path: path.to_path_buf(),
            format: description,
        });
    };
    Ok(Box::new(FfmpegReader::open(path, &ffmpeg, &description)?))
}
