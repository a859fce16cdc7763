//! `monocap inspect`: what a video is and which decoder will read it, optionally decoding every
//! frame (flat memory) to check the whole file.

use crate::source::{DecodeSummary, Rational, decode_all};
use crate::{OpenOptions, VideoError, open_with};
use std::path::{Path, PathBuf};

/// What [`inspect`] found out about a file.
#[derive(Debug, Clone, PartialEq)]
pub struct InspectReport {
    /// The file.
    pub path: PathBuf,
    /// Container name.
    pub container: String,
    /// Codec / pixel format.
    pub codec: String,
    /// Frame width as delivered.
    pub width: u32,
    /// Frame height as delivered.
    pub height: u32,
    /// Frame rate.
    pub fps: Rational,
    /// Frame count when known without decoding (or counted by decoding).
    pub frame_count: Option<u64>,
    /// Duration in seconds when the frame count is known.
    pub duration_s: Option<f64>,
    /// Decoder that delivers the frames.
    pub decoder: String,
    /// Rotation applied (clockwise degrees).
    pub rotation: u32,
    /// Result of decoding every frame, when asked for.
    pub decoded: Option<DecodeSummary>,
    /// What the reader noticed without decoding ([`crate::VideoInfo::notes`]).
    pub notes: Vec<String>,
}

impl std::fmt::Display for InspectReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "file:        {}", self.path.display())?;
        writeln!(f, "container:   {}", self.container)?;
        writeln!(f, "codec:       {}", self.codec)?;
        writeln!(f, "size:        {}x{}", self.width, self.height)?;
        if self.rotation != 0 {
            writeln!(
                f,
                "rotation:    {} degrees clockwise (applied)",
                self.rotation
            )?;
        }
        writeln!(f, "fps:         {}", self.fps)?;
        match self.frame_count {
            Some(n) => writeln!(f, "frames:      {n}")?,
            None => writeln!(f, "frames:      unknown until decoded")?,
        }
        match self.duration_s {
            Some(d) => writeln!(f, "duration:    {d:.3} s")?,
            None => writeln!(f, "duration:    unknown")?,
        }
        for n in &self.notes {
            writeln!(f, "note:        {n}")?;
        }
        write!(f, "decoder:     {}", self.decoder)?;
        if let Some(d) = &self.decoded {
            write!(
                f,
                "\ndecoded:     {} frames, mean level {:.2}",
                d.frames, d.mean_level
            )?;
        }
        Ok(())
    }
}

/// Describes `path` without decoding it.
pub fn inspect(path: impl AsRef<Path>) -> Result<InspectReport, VideoError> {
    inspect_with(path, &OpenOptions::default(), false)
}

/// Describes `path`; with `decode_everything`, decodes every frame (keeping none) and reports
/// the true frame count.
pub fn inspect_with(
    path: impl AsRef<Path>,
    opts: &OpenOptions,
    decode_everything: bool,
) -> Result<InspectReport, VideoError> {
    let path = path.as_ref();
    let mut src = open_with(path, opts)?;
    let info = src.info().clone();
    let decoded = if decode_everything {
        Some(decode_all(src.as_mut(), |_| {})?)
    } else {
        None
    };
    let frame_count = decoded.as_ref().map(|d| d.frames).or(info.frame_count);
    let duration_s = frame_count.and_then(|n| {
        let fps = info.fps.as_f64();
        (fps > 0.0).then(|| n as f64 / fps)
    });
    Ok(InspectReport {
        path: path.to_path_buf(),
        container: info.container,
        codec: info.codec,
        width: info.width,
        height: info.height,
        fps: info.fps,
        frame_count,
        duration_s,
        decoder: info.decoder,
        rotation: info.rotation,
        decoded,
        notes: info.notes,
    })
}
