//! YUV4MPEG2 (Y4M): raw planar frames behind a one-line text header. Reader and writer.
//!
//! 4:2:0 in every chroma siting (`420jpeg`, `420mpeg2`, `420paldv`, plain `420`), 4:2:2, 4:4:4,
//! `444alpha` (alpha ignored) and mono are read; limited-range BT.601 unless the header carries
//! `XCOLORRANGE=FULL`. Chroma is interpolated where the tag sites it ([`crate::yuv::Siting`]):
//! `420jpeg` and plain `420` midway between the pixels each sample covers, `420mpeg2` on the
//! left pixel of each pair (midway down), `420paldv` on the top-left one (its Cb and Cr sit on
//! alternate rows; read as both on the top one), `422` co-sited across, as the format's
//! definition says (ffmpeg writes every yuv422p as `C422`). The writer downsamples 4:2:2 to
//! match.
//! Interlaced streams (`It`, `Ib`) are delivered as stored, their field order reported in
//! [`VideoInfo::field_order`]; [`crate::open_with`] rebuilds each frame from its first field
//! ([`crate::adjust`]). Opening finds where every frame starts (from the file's length when
//! every frame header is the bare `FRAME`, else by walking the headers), so the frame count
//! and seeking are exact whatever the headers hold, and an incomplete last frame is noted
//! ([`VideoInfo::notes`]) before any decoding.

use crate::VideoError;
use crate::field::FieldOrder;
use crate::source::{Frame, FrameSource, Rational, VideoInfo};
use crate::yuv::{Chroma, Matrix, Planes, Siting, rgb_to_planes};
use monocap_core::image::MAX_DIMENSION;
use monocap_core::{LumaImage, RgbImage};
use std::fs::File;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// The signature every Y4M file starts with.
pub const Y4M_MAGIC: &[u8] = b"YUV4MPEG2";
/// Longest stream header accepted; real headers are under 100 bytes, so more means garbage.
const MAX_HEADER_LEN: u64 = 4096;
/// Longest per-frame header accepted ("FRAME" plus optional parameters).
const MAX_FRAME_HEADER_LEN: u64 = 1024;
/// Read buffer size: large enough that the frame header and the start of the data come in one read.
const READ_BUFFER: usize = 1 << 16;
/// Frame rates accepted, in frames per second. Cameras, screen recorders and high-speed
/// cameras all lie in 1..=1000; a header outside it is corrupt (`F4294967295:1`) or so slow
/// (`F1:1000000`, a frame every 11 days) that every time in a take would be meaningless.
pub const FPS_RANGE: std::ops::RangeInclusive<f64> = 1.0..=1000.0;

/// A parsed Y4M stream header.
#[derive(Debug, Clone, PartialEq)]
pub struct Y4mHeader {
    /// Picture width.
    pub width: u32,
    /// Picture height.
    pub height: u32,
    /// Frame rate.
    pub fps: Rational,
    /// Subsampling.
    pub chroma: Chroma,
    /// The `C` tag as written (`420jpeg` when absent).
    pub colorspace: String,
    /// Whether an alpha plane follows the chroma planes (`444alpha`).
    pub alpha: bool,
    /// Where the tag sites the chroma samples.
    pub siting: Siting,
    /// `XCOLORRANGE=FULL` was present.
    pub full_range: bool,
    /// `It` / `Ib`: woven from two fields, this one taken first (`None`: progressive,
    /// unknown, or mixed).
    pub field_order: Option<FieldOrder>,
    /// `Im`: each frame says in its own header whether it is interlaced (read as progressive).
    pub mixed_interlace: bool,
    /// Length of the header line including its newline.
    pub len: u64,
}

impl Y4mHeader {
    /// Bytes of the luma plane, which comes first in every frame.
    pub fn luma_bytes(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// Bytes of picture data per frame (without the `FRAME` line).
    pub fn frame_bytes(&self) -> u64 {
        let base = self.chroma.frame_bytes(self.width, self.height);
        if self.alpha {
            base + u64::from(self.width) * u64::from(self.height)
        } else {
            base
        }
    }
}

fn bad(path: &Path, offset: u64, message: impl Into<String>) -> VideoError {
    VideoError::BadHeader {
        path: path.to_path_buf(),
        offset,
        message: message.into(),
    }
}

/// Parses the header line (without its newline).
pub fn parse_header(path: &Path, line: &[u8]) -> Result<Y4mHeader, VideoError> {
    if !line.starts_with(Y4M_MAGIC) {
        return Err(bad(path, 0, "does not start with YUV4MPEG2"));
    }
    let text = std::str::from_utf8(line).map_err(|e| bad(path, 0, format!("not text: {e}")))?;
    let mut width = None;
    let mut height = None;
    let mut fps = Rational::new(25, 1);
    let mut colorspace = "420jpeg".to_string();
    let mut full_range = false;
    let (mut field_order, mut mixed_interlace) = (None, false);
    let mut offset = Y4M_MAGIC.len() as u64;
    for tok in text[Y4M_MAGIC.len()..].split(' ') {
        let off = offset;
        offset += tok.len() as u64 + 1;
        if tok.is_empty() {
            continue;
        }
        let (tag, val) = tok.split_at(1);
        let num = |v: &str| -> Result<u64, VideoError> {
            v.parse::<u64>()
                .map_err(|_| bad(path, off, format!("tag {tag}: `{v}` is not a number")))
        };
        match tag {
            "W" => width = Some(num(val)?),
            "H" => height = Some(num(val)?),
            "F" => {
                let (n, d) = val
                    .split_once(':')
                    .ok_or_else(|| bad(path, off, format!("frame rate `{val}` is not N:D")))?;
                let (n, d) = (num(n)?, num(d)?);
                fps = frame_rate(path, off, n, d)?;
            }
            "C" => colorspace = val.to_string(),
            "X" => {
                if let Some(r) = val.strip_prefix("COLORRANGE=") {
                    full_range = r.eq_ignore_ascii_case("FULL");
                }
            }
            "I" => {
                field_order = match val {
                    "t" => Some(FieldOrder::TopFirst),
                    "b" => Some(FieldOrder::BottomFirst),
                    _ => None,
                };
                mixed_interlace = val == "m";
            }
            // Pixel aspect and unknown tags do not change how pixels are read.
            _ => {}
        }
    }
    let (Some(w), Some(h)) = (width, height) else {
        return Err(bad(path, 0, "missing W (width) or H (height)"));
    };
    if w == 0 || h == 0 || w > u64::from(MAX_DIMENSION) || h > u64::from(MAX_DIMENSION) {
        return Err(VideoError::Dimensions {
            path: path.to_path_buf(),
            width: w,
            height: h,
        });
    }
    let (chroma, alpha, siting) = match colorspace.as_str() {
        "420jpeg" | "420" => (Chroma::C420, false, Siting::CENTRE),
        "420mpeg2" => (Chroma::C420, false, Siting::LEFT),
        "420paldv" => (Chroma::C420, false, Siting::TOP_LEFT),
        "422" => (Chroma::C422, false, Siting::LEFT),
        "444" => (Chroma::C444, false, Siting::CENTRE),
        "444alpha" => (Chroma::C444, true, Siting::CENTRE),
        "mono" => (Chroma::Mono, false, Siting::CENTRE),
        other => {
            return Err(VideoError::Unsupported {
                path: path.to_path_buf(),
                what: format!(
                    "Y4M colour space C{other} (8-bit 420*/422/444/444alpha/mono are supported)"
                ),
            });
        }
    };
    Ok(Y4mHeader {
        width: w as u32,
        height: h as u32,
        fps,
        chroma,
        colorspace,
        alpha,
        siting,
        full_range,
        field_order,
        mixed_interlace,
        len: line.len() as u64 + 1,
    })
}

/// Checks a header's `F` tag `n:d` against [`FPS_RANGE`].
fn frame_rate(path: &Path, off: u64, n: u64, d: u64) -> Result<Rational, VideoError> {
    let usable = n > 0 && d > 0 && n <= u64::from(u32::MAX) && d <= u64::from(u32::MAX);
    let fps = n as f64 / d as f64;
    if !usable || !FPS_RANGE.contains(&fps) {
        return Err(bad(
            path,
            off,
            format!(
                "frame rate {n}:{d} is not usable (must be {} to {} frames per second)",
                FPS_RANGE.start(),
                FPS_RANGE.end()
            ),
        ));
    }
    Ok(Rational::new(n as u32, d as u32))
}

/// Reads one `\n`-terminated line of at most `max` bytes; `None` at a clean end of file.
fn read_line(r: &mut impl BufRead, max: u64, buf: &mut Vec<u8>) -> std::io::Result<Option<bool>> {
    buf.clear();
    let n = r.by_ref().take(max).read_until(b'\n', buf)?;
    if n == 0 {
        return Ok(None);
    }
    let complete = buf.last() == Some(&b'\n');
    if complete {
        buf.pop();
    }
    Ok(Some(complete))
}

/// Where each frame's `FRAME` line starts, and notes on how the file ends short of a clean end
/// (an incomplete last frame, a damaged frame header). The usual file (every frame header the
/// bare `FRAME\n`, as ffmpeg writes it) is recognised from its length and two headers, with
/// no walk. Otherwise the headers are walked, since per-frame parameters make their lengths
/// differ: one small read per frame, which is quick from the page cache or an SSD but a seek
/// per frame on a spinning disk, so it is kept for the files that need it.
fn index_frames(
    path: &Path,
    header: &Y4mHeader,
    file_len: u64,
) -> Result<(Vec<u64>, Vec<String>), VideoError> {
    let mut file = File::open(path).map_err(|e| VideoError::io(path, "open", e))?;
    let picture = header.frame_bytes();
    let mut head = vec![0u8; MAX_FRAME_HEADER_LEN as usize];
    let body = file_len.saturating_sub(header.len);
    let stride = b"FRAME\n".len() as u64 + picture;
    if body > 0 && body.is_multiple_of(stride) {
        let n = body / stride;
        let is_bare = |file: &mut File, head: &mut [u8], pos: u64| -> std::io::Result<bool> {
            file.seek(SeekFrom::Start(pos))?;
            file.read_exact(&mut head[..6])?;
            Ok(&head[..6] == b"FRAME\n")
        };
        let last = header.len + (n - 1) * stride;
        let linear = is_bare(&mut file, &mut head, header.len)
            .and_then(|first| Ok(first && is_bare(&mut file, &mut head, last)?))
            .map_err(|e| VideoError::io(path, "read frame headers", e))?;
        if linear {
            return Ok((
                (0..n).map(|i| header.len + i * stride).collect(),
                Vec::new(),
            ));
        }
    }
    let (mut offsets, mut notes) = (Vec::new(), Vec::new());
    let mut pos = header.len;
    while pos < file_len {
        let index = offsets.len();
        // The frame is counted even when broken, so a reader reaches it and names the problem.
        offsets.push(pos);
        file.seek(SeekFrom::Start(pos))
            .map_err(|e| VideoError::io(path, format!("seek to frame {index}"), e))?;
        let want = (file_len - pos).min(MAX_FRAME_HEADER_LEN) as usize;
        file.read_exact(&mut head[..want])
            .map_err(|e| VideoError::io(path, format!("read frame {index}"), e))?;
        let Some(nl) = head[..want].iter().position(|&b| b == b'\n') else {
            notes.push(format!(
                "frame {index} (byte {pos}) has no complete FRAME header: the frames before it are read, and reading stops with an error there"
            ));
            return Ok((offsets, notes));
        };
        if !head[..want].starts_with(b"FRAME") {
            notes.push(format!(
                "frame {index} (byte {pos}) does not start with FRAME: the frames before it are read, and reading stops with an error there"
            ));
            return Ok((offsets, notes));
        }
        pos += nl as u64 + 1 + picture;
    }
    if pos > file_len {
        let got = picture - (pos - file_len);
        notes.push(format!(
            "frame {} is incomplete (the file ends {got} of its {picture} bytes in): the frames before it are read, and reading stops with an error there; re-export the video, or end the window before it (--end)",
            offsets.len() - 1
        ));
    }
    Ok((offsets, notes))
}

/// Streams frames from a Y4M file.
pub struct Y4mReader {
    path: PathBuf,
    reader: BufReader<File>,
    header: Y4mHeader,
    info: VideoInfo,
    next_index: u64,
    /// Where each frame's `FRAME` line starts (the last may be incomplete), for seeking.
    offsets: Vec<u64>,
    file_len: u64,
    /// The frame's luma plane as read: moved into the frame it belongs to, so it is never
    /// copied (a fresh buffer per frame, read into without being zeroed first).
    luma: Vec<u8>,
    /// The rest of the frame's picture data (chroma, alpha).
    buf: Vec<u8>,
    line: Vec<u8>,
}

impl Y4mReader {
    /// Opens `path` and parses its header.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, VideoError> {
        let path = path.as_ref().to_path_buf();
        let file = File::open(&path).map_err(|e| VideoError::io(&path, "open", e))?;
        let file_len = file
            .metadata()
            .map_err(|e| VideoError::io(&path, "stat", e))?
            .len();
        if file_len == 0 {
            return Err(VideoError::Empty { path });
        }
        let mut reader = BufReader::with_capacity(READ_BUFFER, file);
        let mut line = Vec::new();
        match read_line(&mut reader, MAX_HEADER_LEN, &mut line)
            .map_err(|e| VideoError::io(&path, "read header", e))?
        {
            Some(true) => {}
            _ => {
                return Err(VideoError::Truncated {
                    path,
                    what: "Y4M stream header (no newline)".into(),
                    offset: line.len() as u64,
                });
            }
        }
        let header = parse_header(&path, &line)?;
        let (offsets, mut notes) = index_frames(&path, &header, file_len)?;
        if header.mixed_interlace {
            notes.push(
                "mixed interlacing (Im): frames are read as progressive; a moving marker in an interlaced frame looks combed"
                    .into(),
            );
        }
        let info = VideoInfo {
            width: header.width,
            height: header.height,
            fps: header.fps,
            // An incomplete last frame is counted, so a reader asked for every frame reaches
            // it and reports it (`TruncatedFrame`) instead of stopping silently before it.
            frame_count: Some(offsets.len() as u64),
            container: "Y4M".into(),
            codec: format!(
                "raw YUV C{}{}",
                header.colorspace,
                if header.full_range { " full range" } else { "" }
            ),
            decoder: "built-in Y4M".into(),
            rotation: 0,
            notes,
            field_order: header.field_order,
        };
        let frame_len = header.frame_bytes() as usize;
        let luma_len = header.luma_bytes();
        Ok(Self {
            path,
            reader,
            header,
            info,
            next_index: 0,
            offsets,
            file_len,
            luma: Vec::new(),
            buf: vec![0; frame_len.saturating_sub(luma_len)],
            line,
        })
    }

    /// The parsed stream header.
    pub fn header(&self) -> &Y4mHeader {
        &self.header
    }

    /// Reads the next frame's raw planes into the internal buffer; false at the end.
    fn read_raw(&mut self) -> Result<bool, VideoError> {
        let index = self.next_index;
        let path = &self.path;
        match read_line(&mut self.reader, MAX_FRAME_HEADER_LEN, &mut self.line)
            .map_err(|e| VideoError::io(path, format!("read frame {index}"), e))?
        {
            None => return Ok(false),
            Some(false) => {
                return Err(VideoError::TruncatedFrame {
                    path: path.clone(),
                    index,
                    got: 0,
                    expected: self.header.frame_bytes(),
                });
            }
            Some(true) => {}
        }
        if !self.line.starts_with(b"FRAME") {
            return Err(VideoError::CorruptFrame {
                path: path.clone(),
                index,
                message: format!(
                    "expected a FRAME header, found `{}`",
                    String::from_utf8_lossy(&self.line[..self.line.len().min(16)])
                ),
            });
        }
        let luma_len = self.header.luma_bytes();
        let expected = self.header.frame_bytes();
        let truncated = |got: usize| VideoError::TruncatedFrame {
            path: path.clone(),
            index,
            got: got as u64,
            expected,
        };
        self.luma = Vec::with_capacity(luma_len);
        (&mut self.reader)
            .take(luma_len as u64)
            .read_to_end(&mut self.luma)
            .map_err(|e| VideoError::io(path, format!("read frame {index}"), e))?;
        if self.luma.len() < luma_len {
            return Err(truncated(self.luma.len()));
        }
        let mut got = 0usize;
        while got < self.buf.len() {
            match self.reader.read(&mut self.buf[got..]) {
                Ok(0) => return Err(truncated(luma_len + got)),
                Ok(n) => got += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(VideoError::io(path, format!("read frame {index}"), e)),
            }
        }
        Ok(true)
    }

    fn planes(&self) -> Planes<'_> {
        Planes::packed_after_luma(
            &self.luma,
            &self.buf,
            (self.header.width, self.header.height),
            self.header.chroma,
            self.header.full_range,
            Matrix::Bt601,
        )
        .sited(self.header.siting)
    }
}

impl FrameSource for Y4mReader {
    fn info(&self) -> &VideoInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, VideoError> {
        self.next_frame_reusing(None)
    }

    fn next_frame_reusing(&mut self, reuse: Option<RgbImage>) -> Result<Option<Frame>, VideoError> {
        if !self.read_raw()? {
            return Ok(None);
        }
        let index = self.next_index;
        let planes = self.planes();
        let corrupt = |message: String| VideoError::CorruptFrame {
            path: self.path.clone(),
            index,
            message,
        };
        let image = planes.to_rgb_reusing(reuse).map_err(corrupt)?;
        let (w, h) = (self.header.width, self.header.height);
        let luma = LumaImage::from_vec(w, h, std::mem::take(&mut self.luma))
            .map_err(|e| corrupt(e.to_string()))?;
        self.next_index += 1;
        Ok(Some(Frame {
            index,
            time_s: self.info.time_of(index),
            image,
            luma: Some(luma),
        }))
    }

    fn seek(&mut self, index: u64) -> Result<(), VideoError> {
        let count = self.offsets.len() as u64;
        if index > count {
            return Err(VideoError::SeekOutOfRange {
                path: self.path.clone(),
                index,
                count,
            });
        }
        // Index `count` is the end: the next read finds no frame.
        let pos = self
            .offsets
            .get(index as usize)
            .copied()
            .unwrap_or(self.file_len);
        self.reader
            .seek(SeekFrom::Start(pos))
            .map_err(|e| VideoError::io(&self.path, format!("seek to frame {index}"), e))?;
        self.next_index = index;
        Ok(())
    }
}

/// Writes Y4M files (for tests and the renderer). The file appears under its final name only
/// when [`Y4mWriter::finish`] succeeds; until then it is `<name>.partial`.
pub struct Y4mWriter {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<std::io::BufWriter<File>>,
    width: u32,
    height: u32,
    chroma: Chroma,
    frames: u64,
}

/// Temporary name used while a file is being written.
pub(crate) fn partial_name(path: &Path) -> PathBuf {
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".partial");
    path.with_file_name(name)
}

impl Y4mWriter {
    /// A 4:2:0 (`C420jpeg`) writer of `width` x `height` frames at `fps`.
    pub fn new(
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
        fps: Rational,
    ) -> Result<Self, VideoError> {
        Self::with_chroma(path, width, height, fps, Chroma::C420)
    }

    /// A writer with the given subsampling (4:2:0, 4:2:2, 4:4:4 or mono).
    pub fn with_chroma(
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
        fps: Rational,
        chroma: Chroma,
    ) -> Result<Self, VideoError> {
        let path = path.as_ref().to_path_buf();
        crate::writers::check_size(&path, width, height)?;
        if !fps.is_valid() {
            return Err(VideoError::Write {
                path,
                message: format!("frame rate {}/{} is not usable", fps.num, fps.den),
            });
        }
        let tmp = partial_name(&path);
        let file = File::create(&tmp).map_err(|e| VideoError::io(&tmp, "create", e))?;
        let mut out = std::io::BufWriter::with_capacity(1 << 20, file);
        let c = match chroma {
            Chroma::C420 => "420jpeg XYSCSS=420JPEG",
            Chroma::C422 => "422 XYSCSS=422",
            Chroma::C444 => "444 XYSCSS=444",
            Chroma::Mono => "mono XYSCSS=MONO",
        };
        writeln!(
            out,
            "YUV4MPEG2 W{width} H{height} F{}:{} Ip A1:1 C{c} XCOLORRANGE=LIMITED",
            fps.num, fps.den
        )
        .map_err(|e| VideoError::io(&tmp, "write header", e))?;
        Ok(Self {
            path,
            tmp,
            out: Some(out),
            width,
            height,
            chroma,
            frames: 0,
        })
    }

    /// Appends one frame (converted to limited-range BT.601).
    pub fn write_frame(&mut self, img: &RgbImage) -> Result<(), VideoError> {
        crate::writers::check_frame(&self.path, self.frames, img, self.width, self.height)?;
        let planes = rgb_to_planes(img, self.chroma).map_err(|message| VideoError::Write {
            path: self.path.clone(),
            message,
        })?;
        self.write_planes(&planes)
    }

    /// Appends one frame given as packed planes (Y, U, V) in this writer's subsampling.
    pub fn write_planes(&mut self, planes: &[u8]) -> Result<(), VideoError> {
        let expected = self.chroma.frame_bytes(self.width, self.height);
        if planes.len() as u64 != expected {
            return Err(VideoError::Write {
                path: self.path.clone(),
                message: format!("planes are {} bytes, a frame is {expected}", planes.len()),
            });
        }
        let Some(out) = self.out.as_mut() else {
            return Err(VideoError::Write {
                path: self.path.clone(),
                message: "writer already finished".into(),
            });
        };
        let frame = self.frames;
        out.write_all(b"FRAME\n")
            .and_then(|_| out.write_all(planes))
            .map_err(|e| VideoError::io(&self.tmp, format!("write frame {frame}"), e))?;
        self.frames += 1;
        Ok(())
    }

    /// Flushes and renames the file to its final name; returns the number of frames written.
    pub fn finish(mut self) -> Result<u64, VideoError> {
        if let Some(out) = self.out.take() {
            let file = out
                .into_inner()
                .map_err(|e| VideoError::io(&self.tmp, "flush", e.into_error()))?;
            file.sync_data()
                .map_err(|e| VideoError::io(&self.tmp, "sync", e))?;
        }
        std::fs::rename(&self.tmp, &self.path)
            .map_err(|e| VideoError::io(&self.path, "rename from .partial", e))?;
        Ok(self.frames)
    }
}

impl Drop for Y4mWriter {
    fn drop(&mut self) {
        // An unfinished writer removes its partial file so nothing half-written is left behind.
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}
