//! The frame-source interface every input implements: frames in display order, streaming, with
//! random access for the editor.

use crate::VideoError;
use crate::yuv::{Chroma, Matrix, Planes, Siting};
use monocap_core::{LumaImage, RgbImage};

/// A frame rate or time base as an exact fraction (25/1, 30000/1001), so frame times never drift.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Rational {
    /// Numerator.
    pub num: u32,
    /// Denominator (never 0 in a valid value).
    pub den: u32,
}

impl Rational {
    /// `num/den`.
    pub const fn new(num: u32, den: u32) -> Self {
        Self { num, den }
    }

    /// The value as a float; 0 when the denominator is 0.
    pub fn as_f64(self) -> f64 {
        if self.den == 0 {
            0.0
        } else {
            f64::from(self.num) / f64::from(self.den)
        }
    }

    /// True when both parts are positive.
    pub fn is_valid(self) -> bool {
        self.num > 0 && self.den > 0
    }

    /// The fraction in lowest terms.
    pub fn reduced(self) -> Self {
        let g = gcd(u64::from(self.num), u64::from(self.den)).max(1) as u32;
        Self::new(self.num / g, self.den / g)
    }
}

impl std::str::FromStr for Rational {
    type Err = String;

    /// `25`, `29.97` (read exactly, as 2997/100) or `30000/1001`; positive.
    fn from_str(s: &str) -> Result<Self, String> {
        let t = s.trim();
        let bad = || format!("`{s}` is not a frame rate (e.g. 25, 29.97 or 30000/1001)");
        let r = if let Some((n, d)) = t.split_once('/') {
            Rational::new(
                n.trim().parse().map_err(|_| bad())?,
                d.trim().parse().map_err(|_| bad())?,
            )
        } else {
            let (int, frac) = t.split_once('.').unwrap_or((t, ""));
            if frac.len() > 6 || !frac.bytes().all(|b| b.is_ascii_digit()) {
                return Err(bad());
            }
            let den = 10u64.pow(frac.len() as u32);
            let whole: u64 = if int.is_empty() && !frac.is_empty() {
                0
            } else {
                int.parse().map_err(|_| bad())?
            };
            let part: u64 = if frac.is_empty() {
                0
            } else {
                frac.parse().map_err(|_| bad())?
            };
            let num = whole
                .checked_mul(den)
                .and_then(|v| v.checked_add(part))
                .ok_or_else(bad)?;
            let g = gcd(num, den).max(1);
            Rational::new(
                u32::try_from(num / g).map_err(|_| bad())?,
                u32::try_from(den / g).map_err(|_| bad())?,
            )
        };
        if !r.is_valid() {
            return Err(format!("`{s}`: a frame rate must be above 0"));
        }
        Ok(r)
    }
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 { a } else { gcd(b, a % b) }
}

impl std::fmt::Display for Rational {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.den == 1 {
            write!(f, "{}", self.num)
        } else {
            write!(f, "{}/{} (~{:.3})", self.num, self.den, self.as_f64())
        }
    }
}

/// What a source knows about its video before decoding it.
#[derive(Debug, Clone, PartialEq)]
pub struct VideoInfo {
    /// Width of delivered frames in pixels (after rotation metadata is applied).
    pub width: u32,
    /// Height of delivered frames in pixels (after rotation metadata is applied).
    pub height: u32,
    /// Frame rate; time of frame `i` is `i / fps`.
    pub fps: Rational,
    /// Number of frames when the container says or the index counts it.
    pub frame_count: Option<u64>,
    /// Container name ("Y4M", "AVI", "MP4", "image sequence", ...).
    pub container: String,
    /// Codec or pixel format ("yuv420p", "MJPEG", "H.264 High", ...).
    pub codec: String,
    /// Which decoder delivers the frames ("built-in Y4M", "ffmpeg 6.1", ...).
    pub decoder: String,
    /// Clockwise rotation in degrees that was applied to the decoded pictures (0, 90, 180, 270).
    pub rotation: u32,
    /// What a person should know about the stream, found without decoding it all: an
    /// incomplete last frame, interlacing. `inspect` prints them; a capture reports them.
    pub notes: Vec<String>,
    /// The field order the file declares, `None` for progressive or unflagged. A reader
    /// delivers frames as stored; [`crate::open_with`] rebuilds them from this field (or as
    /// [`crate::OpenOptions::fields`] says instead).
    pub field_order: Option<crate::field::FieldOrder>,
}

impl VideoInfo {
    /// Duration in seconds when the frame count is known.
    pub fn duration_s(&self) -> Option<f64> {
        let fps = self.fps.as_f64();
        match self.frame_count {
            Some(n) if fps > 0.0 => Some(n as f64 / fps),
            _ => None,
        }
    }

    /// Time of frame `index` in seconds (`index / fps`, the house rule).
    pub fn time_of(&self, index: u64) -> f64 {
        let fps = self.fps.as_f64();
        if fps > 0.0 { index as f64 / fps } else { 0.0 }
    }
}

/// One decoded picture in display order.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Display-order index, starting at 0.
    pub index: u64,
    /// `index / fps` in seconds.
    pub time_s: f64,
    /// The picture as interleaved RGB8, top row first.
    pub image: RgbImage,
    /// The decoder's own luma plane where the source is YUV (saves a colour conversion for
    /// brightness-only work); `None` for RGB sources.
    pub luma: Option<LumaImage>,
}

impl Frame {
    /// The luma plane: the source's own when it has one, else computed from RGB (Rec. 601).
    pub fn luma(&self) -> LumaImage {
        match &self.luma {
            Some(l) => l.clone(),
            None => self.image.to_luma(),
        }
    }
}

/// One decoded picture as the decoder's own 8-bit 4:2:0 planes, for consumers that need no
/// RGB ([`crate::Mp4Reader::next_planes`]); `planes().to_rgb()` gives the frame's RGB image.
#[derive(Debug, Clone)]
pub struct PlanarFrame {
    /// Display-order index, starting at 0.
    pub index: u64,
    /// `index / fps` in seconds.
    pub time_s: f64,
    /// Luma (Y), full size.
    pub y: LumaImage,
    /// Cb, half width and half height (rounded up).
    pub u: LumaImage,
    /// Cr, the size of `u`.
    pub v: LumaImage,
    /// Colour matrix the stream signals.
    pub matrix: Matrix,
    /// True for full-range levels, false for limited (16..235) video levels.
    pub full_range: bool,
    /// Where the chroma samples sit (the stream's siting, turned with the planes).
    pub siting: Siting,
}

impl PlanarFrame {
    /// The planes borrowed for conversion ([`Planes::to_rgb`]) or inspection.
    pub fn planes(&self) -> Planes<'_> {
        Planes {
            y: self.y.as_bytes(),
            y_stride: self.y.width() as usize,
            u: self.u.as_bytes(),
            v: self.v.as_bytes(),
            c_stride: self.u.width() as usize,
            width: self.y.width(),
            height: self.y.height(),
            chroma: Chroma::C420,
            full_range: self.full_range,
            matrix: self.matrix,
            siting: self.siting,
        }
    }
}

/// A video input: yields frames in display order, one at a time, without reading ahead unboundedly.
pub trait FrameSource: Send {
    /// What is known about the video.
    fn info(&self) -> &VideoInfo;

    /// The next frame, `Ok(None)` at the end. After an error the source may be unusable.
    fn next_frame(&mut self) -> Result<Option<Frame>, VideoError>;

    /// [`FrameSource::next_frame`], converted into `reuse` where the source can: an image the
    /// consumer has finished with, of any size (a source that cannot use it drops it).
    fn next_frame_reusing(&mut self, reuse: Option<RgbImage>) -> Result<Option<Frame>, VideoError> {
        drop(reuse);
        self.next_frame()
    }

    /// Positions the source so the next call to [`FrameSource::next_frame`] returns frame `index`.
    fn seek(&mut self, index: u64) -> Result<(), VideoError>;
}

/// Summary of decoding a whole video: what a memory or integrity check needs.
#[derive(Debug, Clone, PartialEq)]
pub struct DecodeSummary {
    /// Frames delivered.
    pub frames: u64,
    /// Mean of all RGB bytes of all frames (a cheap content fingerprint).
    pub mean_level: f64,
}

/// Decodes every frame of `source`, keeping none of them (memory stays flat), and reports
/// how many there were; `on_frame` sees each frame before it is dropped.
pub fn decode_all(
    source: &mut dyn FrameSource,
    mut on_frame: impl FnMut(&Frame),
) -> Result<DecodeSummary, VideoError> {
    let mut frames = 0u64;
    let mut sum = 0f64;
    let mut count = 0f64;
    while let Some(frame) = source.next_frame()? {
        on_frame(&frame);
        let bytes = frame.image.as_bytes();
        // Sampling every 61st byte keeps the fingerprint cheap next to decoding.
        let s: u64 = bytes.iter().step_by(61).map(|&b| u64::from(b)).sum();
        sum += s as f64;
        count += bytes.len().div_ceil(61) as f64;
        frames += 1;
    }
    Ok(DecodeSummary {
        frames,
        mean_level: if count > 0.0 { sum / count } else { 0.0 },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rational_and_times() {
        let r = Rational::new(60000, 2002);
        assert_eq!(r.reduced(), Rational::new(30000, 1001));
        assert_eq!(Rational::new(50, 2).reduced().to_string(), "25");
        assert_eq!(
            Rational::new(30000, 1001).to_string(),
            "30000/1001 (~29.970)"
        );
        assert!(!Rational::new(25, 0).is_valid());
        for (text, rate) in [
            ("25", Rational::new(25, 1)),
            ("29.97", Rational::new(2997, 100)),
            (" 30000/1001 ", Rational::new(30000, 1001)),
            ("59.940", Rational::new(2997, 50)),
            (".5", Rational::new(1, 2)),
        ] {
            assert_eq!(text.parse::<Rational>(), Ok(rate), "{text:?}");
        }
        for bad in ["0", "0/1", "25/0", "-25", "abc", "1e3", "2.5.1", ""] {
            let e = bad.parse::<Rational>().unwrap_err();
            assert!(e.contains(bad.trim()), "{bad:?}: {e}");
        }
        let info = VideoInfo {
            width: 2,
            height: 2,
            fps: Rational::new(30000, 1001),
            frame_count: Some(300),
            container: String::new(),
            codec: String::new(),
            decoder: String::new(),
            rotation: 0,
            notes: Vec::new(),
            field_order: None,
        };
        // time_s = index / fps exactly, no accumulated drift.
        assert!((info.time_of(30000) - 1001.0).abs() < 1e-9);
        assert!((info.duration_s().unwrap() - 10.01).abs() < 1e-12);
    }

    #[test]
    fn luma_accessor_prefers_the_source_plane() {
        let image = RgbImage::from_vec(1, 1, vec![255, 0, 0]).unwrap();
        let own = LumaImage::from_vec(1, 1, vec![81]).unwrap();
        let f = Frame {
            index: 0,
            time_s: 0.0,
            image: image.clone(),
            luma: Some(own),
        };
        assert_eq!(f.luma().as_bytes(), &[81]);
        let f = Frame {
            index: 0,
            time_s: 0.0,
            image,
            luma: None,
        };
        // Rec. 601 weights: 77/256 of red.
        assert_eq!(f.luma().as_bytes(), &[77]);
    }
}
