//! Content sniffing: what a file is, judged from its first bytes (extensions lie).

use crate::error::hex_prefix;
use crate::{OpenOptions, VideoError};
use std::io::Read;
use std::path::Path;

/// Bytes read from the start of a file to recognise it.
const SNIFF_LEN: usize = 512;

/// What [`detect`] found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Detected {
    /// YUV4MPEG2.
    Y4m,
    /// RIFF AVI; the string is the video codec FourCC when the header could be read.
    Avi(String),
    /// ISO base media (MP4, MOV, M4V, 3GP).
    Mp4,
    /// Matroska or WebM.
    Matroska,
    /// MPEG transport stream (AVCHD .mts/.m2ts included).
    MpegTs,
    /// MPEG program stream (VOB, .mpg).
    MpegPs,
    /// Raw DV (DIF) stream.
    Dv,
    /// Flash video.
    Flv,
    /// A single still image of the named format.
    Image(String),
    /// A folder of images.
    ImageFolder,
    /// A printf-style pattern naming numbered images.
    ImagePattern,
    /// Something ffprobe recognised (its format name).
    Other(String),
}

impl Detected {
    /// Images (a folder, a numbered pattern or one still), which carry no frame rate.
    pub fn is_image_sequence(&self) -> bool {
        matches!(
            self,
            Detected::ImageFolder | Detected::ImagePattern | Detected::Image(_)
        )
    }

    /// Human-readable name for messages ("AVI with DV video (dvsd)").
    pub fn description(&self) -> String {
        match self {
            Detected::Y4m => "Y4M".into(),
            Detected::Avi(c) if c.is_empty() => "AVI".into(),
            Detected::Avi(c) => format!("AVI with {} video ({c})", crate::sniff::fourcc_name(c)),
            Detected::Mp4 => "MP4/MOV".into(),
            Detected::Matroska => "Matroska/WebM".into(),
            Detected::MpegTs => "MPEG transport stream".into(),
            Detected::MpegPs => "MPEG program stream".into(),
            Detected::Dv => "raw DV stream".into(),
            Detected::Flv => "Flash video (FLV)".into(),
            Detected::Image(k) => format!("{k} image"),
            Detected::ImageFolder => "image folder".into(),
            Detected::ImagePattern => "numbered image sequence".into(),
            Detected::Other(f) => format!("{f} (as named by ffprobe)"),
        }
    }
}

/// A readable name for common AVI video FourCCs.
pub fn fourcc_name(fourcc: &str) -> &'static str {
    match fourcc.to_ascii_lowercase().as_str() {
        "mjpg" | "avrn" | "ljpg" | "jpgl" => "MJPEG",
        "dvsd" | "dv25" | "dvhd" | "dvsl" | "dv50" | "cdvc" | "cdvh" => "DV",
        "" | "raw " | "dib " | "rgb " => "uncompressed RGB",
        "h264" | "x264" | "avc1" => "H.264",
        "xvid" | "divx" | "dx50" | "fmp4" | "mp4v" => "MPEG-4 Part 2",
        "hfyu" => "HuffYUV",
        "ffv1" => "FFV1",
        _ => "other",
    }
}

/// Image formats recognised by their signature.
pub(crate) fn image_kind(head: &[u8]) -> Option<&'static str> {
    if head.starts_with(b"\x89PNG\r\n\x1a\n") {
        Some("PNG")
    } else if head.starts_with(&[0xFF, 0xD8, 0xFF]) {
        Some("JPEG")
    } else if head.starts_with(b"BM") && head.len() >= 14 {
        Some("BMP")
    } else if head.starts_with(b"II*\0") || head.starts_with(b"MM\0*") {
        Some("TIFF")
    } else {
        None
    }
}

/// True when `path` looks like a printf pattern (`%d`, `%05d`).
pub(crate) fn is_pattern(path: &Path) -> bool {
    let s = path.to_string_lossy();
    let Some(i) = s.rfind('%') else { return false };
    let rest = &s[i + 1..];
    let digits = rest.chars().take_while(|c| c.is_ascii_digit()).count();
    rest[digits..].starts_with('d')
}

/// Recognises `path` from its content.
pub fn detect(path: &Path, opts: &OpenOptions) -> Result<Detected, VideoError> {
    if path.is_dir() {
        return Ok(Detected::ImageFolder);
    }
    if !path.exists() && is_pattern(path) {
        return Ok(Detected::ImagePattern);
    }
    let mut file = std::fs::File::open(path).map_err(|e| VideoError::io(path, "open", e))?;
    let mut head = Vec::with_capacity(SNIFF_LEN);
    file.by_ref()
        .take(SNIFF_LEN as u64)
        .read_to_end(&mut head)
        .map_err(|e| VideoError::io(path, "read", e))?;
    if head.is_empty() {
        return Err(VideoError::Empty {
            path: path.to_path_buf(),
        });
    }
    if head.starts_with(crate::y4m::Y4M_MAGIC) {
        return Ok(Detected::Y4m);
    }
    if head.len() >= 12 && &head[0..4] == b"RIFF" && &head[8..12] == b"AVI " {
        return Ok(Detected::Avi(avi_fourcc(&head).unwrap_or_default()));
    }
    if head.len() >= 8
        && matches!(
            &head[4..8],
            b"ftyp" | b"moov" | b"mdat" | b"free" | b"wide" | b"skip" | b"pnot"
        )
    {
        return Ok(Detected::Mp4);
    }
    if head.starts_with(&[0x1A, 0x45, 0xDF, 0xA3]) {
        return Ok(Detected::Matroska);
    }
    if head.starts_with(b"FLV") {
        return Ok(Detected::Flv);
    }
    if head.starts_with(&[0, 0, 1, 0xBA]) {
        return Ok(Detected::MpegPs);
    }
    // Transport streams: sync byte every 188 bytes (or 192 with the M2TS timestamp prefix).
    if head.len() >= 377 && head[0] == 0x47 && head[188] == 0x47 {
        return Ok(Detected::MpegTs);
    }
    if head.len() >= 389 && head[4] == 0x47 && head[196] == 0x47 {
        return Ok(Detected::MpegTs);
    }
    // DIF header block: section type 0 with the 0x1f 0x07 signature of DV.
    if head.len() >= 3 && head[0] == 0x1F && head[1] == 0x07 && head[2] == 0x00 {
        return Ok(Detected::Dv);
    }
    if let Some(kind) = image_kind(&head) {
        return Ok(Detected::Image(kind.into()));
    }
    if let Some(ffmpeg) = opts.ffmpeg.find()
        && let Some(name) = crate::ffmpeg::probe_format_name(path, &ffmpeg)
    {
        return Ok(Detected::Other(name));
    }
    Err(VideoError::UnknownFormat {
        path: path.to_path_buf(),
        magic: hex_prefix(&head),
    })
}

/// Finds the first video stream's handler/compression FourCC in the AVI header bytes at hand.
fn avi_fourcc(head: &[u8]) -> Option<String> {
    // strh: "strh", size, fccType ("vids"), fccHandler.
    let mut from = 0;
    let strh = loop {
        let pos = from + head.get(from..)?.windows(4).position(|w| w == b"strh")?;
        if head.get(pos + 8..pos + 12)? == b"vids" {
            break pos;
        }
        from = pos + 4;
    };
    let handler = head.get(strh + 12..strh + 16)?;
    // The strf BITMAPINFOHEADER's biCompression is more reliable than strh's handler.
    if let Some(rel) = head[strh..].windows(4).position(|w| w == b"strf")
        && let Some(comp) = head.get(strh + rel + 8 + 16..strh + rel + 8 + 20)
    {
        if comp == [0, 0, 0, 0] {
            return Some("raw ".into());
        }
        return Some(String::from_utf8_lossy(comp).into_owned());
    }
    Some(String::from_utf8_lossy(handler).into_owned())
}
