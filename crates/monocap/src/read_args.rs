//! How a command reads its video: frame rate, interlacing, decoder. Shared by `capture`,
//! `track` and `inspect`, so the same file is read the same way by all three.

use clap::{Args, ValueEnum};
use monocap_video::field::{FieldMode, FieldOrder};
use monocap_video::{OpenOptions, Rational};

/// How interlaced pictures are read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FieldsArg {
    /// As the file's flags say: a frame flagged interlaced is rebuilt from its first field.
    Auto,
    /// Every frame whole, whatever the flags (a progressive camera's file flagged interlaced).
    Progressive,
    /// Every frame rebuilt from its top (even-row) field, taken first.
    Top,
    /// Every frame rebuilt from its bottom (odd-row) field, taken first (PAL DV).
    Bottom,
}

/// Options for reading the video.
#[derive(Args, Debug, Clone)]
pub struct ReadArgs {
    /// Frames per second to read the video at (25, 29.97, 30000/1001): an image sequence's,
    /// which has none of its own (default 25), or instead of the file's own, e.g. a slow-motion
    /// clip stored at its playback rate.
    #[arg(long, value_name = "FPS", value_parser = parse_fps)]
    pub fps: Option<Rational>,
    /// How to read interlaced pictures: `auto` follows the file's flags; `progressive` reads
    /// every frame whole; `top` or `bottom` rebuilds every frame from that field (taken first).
    #[arg(long, value_enum, default_value_t = FieldsArg::Auto)]
    pub fields: FieldsArg,
    /// Decode through ffmpeg even where a built-in decoder exists.
    #[arg(long)]
    pub ffmpeg: bool,
}

impl ReadArgs {
    /// The video crate's options for these arguments.
    pub fn options(&self) -> OpenOptions {
        OpenOptions {
            fps: self.fps,
            prefer_ffmpeg: self.ffmpeg,
            fields: match self.fields {
                FieldsArg::Auto => FieldMode::Auto,
                FieldsArg::Progressive => FieldMode::Progressive,
                FieldsArg::Top => FieldMode::First(FieldOrder::TopFirst),
                FieldsArg::Bottom => FieldMode::First(FieldOrder::BottomFirst),
            },
            ..OpenOptions::default()
        }
    }
}

/// Clap value parser for `--fps`: a positive rate no higher than the video crate reads.
fn parse_fps(s: &str) -> Result<Rational, String> {
    let r: Rational = s.parse()?;
    if r.as_f64() > monocap_video::MAX_FPS {
        return Err(format!(
            "`{s}` is above {} frames per second",
            monocap_video::MAX_FPS
        ));
    }
    Ok(r)
}
