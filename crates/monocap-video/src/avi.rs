//! AVI (RIFF) demuxing with built-in MJPEG and uncompressed RGB/BGR decoding, and a small AVI
//! writer (MJPEG or raw BGR24) for tests and renderer output.
//!
//! Frames are counted from the chunks themselves: every `movi` list is scanned (including the
//! `AVIX` extensions of OpenDML files over 1 GB), because the main header counts only the
//! first RIFF. Other codecs (DV, MPEG-4, ...) are handed to the ffmpeg route.

use crate::source::{Frame, FrameSource, Rational, VideoInfo};
use crate::y4m::partial_name;
use crate::{VideoError, mjpeg};
use monocap_core::RgbImage;
use monocap_core::image::MAX_DIMENSION;
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Largest header list read into memory; real `hdrl` lists are a few KB.
const MAX_HDRL: u32 = 1 << 20;
/// Largest single video chunk accepted: an uncompressed 16K x 16K BGRA frame.
const MAX_CHUNK: u64 = (MAX_DIMENSION as u64) * (MAX_DIMENSION as u64) * 4;
/// Upper bound on nested LIST depth inside `movi` (real files use one level of `rec `).
const MAX_LIST_DEPTH: usize = 4;

/// How the video stream is coded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AviCodec {
    /// Motion-JPEG.
    Mjpeg,
    /// Uncompressed BGR, 24 bits per pixel.
    Bgr24,
    /// Uncompressed BGRA, 32 bits per pixel (alpha ignored).
    Bgr32,
}

/// The result of opening an AVI: a built-in reader, or the codec that needs ffmpeg.
pub enum AviOpen {
    /// MJPEG or uncompressed RGB: decoded here.
    Reader(Box<AviReader>),
    /// Another codec; the string describes it for messages.
    NeedsFfmpeg(String),
}

/// One video chunk: where its payload is and how long it is.
#[derive(Debug, Clone, Copy)]
struct ChunkRef {
    offset: u64,
    size: u32,
}

/// Streams frames from an AVI with MJPEG or uncompressed video.
pub struct AviReader {
    path: PathBuf,
    file: BufReader<File>,
    info: VideoInfo,
    codec: AviCodec,
    bottom_up: bool,
    chunks: Vec<ChunkRef>,
    /// First chunk index that runs past the end of the file (a truncated download).
    truncated_at: Option<usize>,
    next: usize,
    last: Option<RgbImage>,
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

fn fourcc(b: &[u8], at: usize) -> Option<[u8; 4]> {
    b.get(at..at + 4)?.try_into().ok()
}

struct StreamHeader {
    handler: [u8; 4],
    scale: u32,
    rate: u32,
    width: i64,
    height: i64,
    bit_count: u16,
    compression: [u8; 4],
}

impl AviReader {
    /// Opens `path`, parses the headers and indexes the video chunks.
    pub fn open(path: impl AsRef<Path>) -> Result<AviOpen, VideoError> {
        let path = path.as_ref().to_path_buf();
        let f = File::open(&path).map_err(|e| VideoError::io(&path, "open", e))?;
        let file_len = f
            .metadata()
            .map_err(|e| VideoError::io(&path, "stat", e))?
            .len();
        if file_len == 0 {
            return Err(VideoError::Empty { path });
        }
        let mut file = BufReader::with_capacity(1 << 16, f);
        let trunc = |what: &str, offset: u64| VideoError::Truncated {
            path: path.clone(),
            what: what.into(),
            offset,
        };
        let mut head = [0u8; 12];
        file.read_exact(&mut head)
            .map_err(|_| trunc("RIFF header", file_len))?;
        if &head[0..4] != b"RIFF" || &head[8..12] != b"AVI " {
            return Err(VideoError::BadHeader {
                path,
                offset: 0,
                message: "not a RIFF AVI file".into(),
            });
        }
        let mut stream: Option<(usize, StreamHeader)> = None;
        let mut chunks = Vec::new();
        let mut truncated_at = None;
        // Walk the top-level RIFF chunks: 'AVI ' first, then any OpenDML 'AVIX'.
        let mut riff_start = 0u64;
        while riff_start + 12 <= file_len {
            file.seek(SeekFrom::Start(riff_start))
                .map_err(|e| VideoError::io(&path, "seek", e))?;
            let mut rh = [0u8; 12];
            if file.read_exact(&mut rh).is_err() || &rh[0..4] != b"RIFF" {
                break;
            }
            let riff_size = u64::from(u32::from_le_bytes([rh[4], rh[5], rh[6], rh[7]]));
            let riff_end = (riff_start + 8 + riff_size).min(file_len);
            let mut pos = riff_start + 12;
            while pos + 8 <= riff_end {
                file.seek(SeekFrom::Start(pos))
                    .map_err(|e| VideoError::io(&path, "seek", e))?;
                let mut ch = [0u8; 12];
                let n =
                    read_up_to(&mut file, &mut ch).map_err(|e| VideoError::io(&path, "read", e))?;
                if n < 8 {
                    break;
                }
                let id = &ch[0..4];
                let size = u32::from_le_bytes([ch[4], ch[5], ch[6], ch[7]]);
                if id == b"LIST" && n >= 12 && &ch[8..12] == b"hdrl" && stream.is_none() {
                    if size > MAX_HDRL {
                        return Err(VideoError::BadHeader {
                            path,
                            offset: pos + 4,
                            message: format!("header list of {size} bytes is implausible"),
                        });
                    }
                    if pos + 8 + u64::from(size) > file_len {
                        return Err(trunc("AVI header list (hdrl)", file_len));
                    }
                    let mut hdrl = vec![0u8; size as usize];
                    file.seek(SeekFrom::Start(pos + 8))
                        .map_err(|e| VideoError::io(&path, "seek", e))?;
                    file.read_exact(&mut hdrl)
                        .map_err(|_| trunc("AVI header list (hdrl)", file_len))?;
                    stream = Some(parse_hdrl(&path, &hdrl, pos + 8)?);
                } else if id == b"LIST" && n >= 12 && &ch[8..12] == b"movi" {
                    let Some((sidx, _)) = stream.as_ref() else {
                        return Err(VideoError::BadHeader {
                            path,
                            offset: pos,
                            message: "movi list before the stream headers".into(),
                        });
                    };
                    let end = (pos + 8 + u64::from(size)).min(riff_end);
                    let want = [b'0' + (*sidx / 10) as u8, b'0' + (*sidx % 10) as u8];
                    scan_movi(
                        &mut file,
                        &path,
                        pos + 12,
                        end,
                        want,
                        file_len,
                        &mut chunks,
                        &mut truncated_at,
                        0,
                    )?;
                }
                pos += 8 + u64::from(size) + u64::from(size & 1);
            }
            riff_start = riff_start + 8 + riff_size + (riff_size & 1);
        }
        let Some((_, sh)) = stream else {
            return Err(VideoError::NoVideoTrack {
                path,
                detail: "the AVI has no 'vids' stream header".into(),
            });
        };
        let comp = sh.compression;
        let comp_s = String::from_utf8_lossy(&comp).into_owned();
        let codec = match (&comp, sh.bit_count) {
            ([0, 0, 0, 0], 24) => AviCodec::Bgr24,
            ([0, 0, 0, 0], 32) => AviCodec::Bgr32,
            ([0, 0, 0, 0], bits) => {
                return Err(VideoError::Unsupported {
                    path,
                    what: format!(
                        "uncompressed AVI with {bits} bits per pixel (24 and 32 are read)"
                    ),
                });
            }
            _ if matches!(
                comp_s.to_ascii_lowercase().as_str(),
                "mjpg" | "avrn" | "ljpg" | "jpgl"
            ) =>
            {
                AviCodec::Mjpeg
            }
            _ => {
                return Ok(AviOpen::NeedsFfmpeg(format!(
                    "AVI with {} video ({comp_s})",
                    crate::sniff::fourcc_name(&comp_s)
                )));
            }
        };
        let _ = sh.handler;
        let width = sh.width;
        let height = sh.height.abs();
        if width <= 0
            || height == 0
            || width > i64::from(MAX_DIMENSION)
            || height > i64::from(MAX_DIMENSION)
        {
            return Err(VideoError::Dimensions {
                path,
                width: width.max(0) as u64,
                height: height as u64,
            });
        }
        let fps = Rational::new(sh.rate, sh.scale);
        let fps = if fps.is_valid() {
            fps.reduced()
        } else {
            Rational::new(25, 1)
        };
        let info = VideoInfo {
            width: width as u32,
            height: height as u32,
            fps,
            frame_count: Some(chunks.len() as u64),
            container: "AVI".into(),
            codec: match codec {
                AviCodec::Mjpeg => format!("MJPEG ({comp_s})"),
                AviCodec::Bgr24 => "uncompressed BGR24".into(),
                AviCodec::Bgr32 => "uncompressed BGRA32".into(),
            },
            decoder: match codec {
                AviCodec::Mjpeg => "built-in AVI + JPEG (image crate)".into(),
                _ => "built-in AVI".into(),
            },
            rotation: 0,
            notes: Vec::new(),
            field_order: None,
        };
        Ok(AviOpen::Reader(Box::new(AviReader {
            path,
            file,
            info,
            codec,
            bottom_up: sh.height > 0,
            chunks,
            truncated_at,
            next: 0,
            last: None,
        })))
    }

    fn decode_chunk(&mut self, index: usize) -> Result<RgbImage, VideoError> {
        let c = self.chunks[index];
        let corrupt = |message: String| VideoError::CorruptFrame {
            path: self.path.clone(),
            index: index as u64,
            message,
        };
        if self.truncated_at.is_some_and(|t| index >= t) {
            return Err(VideoError::TruncatedFrame {
                path: self.path.clone(),
                index: index as u64,
                got: 0,
                expected: u64::from(c.size),
            });
        }
        if c.size == 0 {
            // An empty chunk is a dropped frame: AVI players repeat the previous picture.
            return self
                .last
                .clone()
                .ok_or_else(|| corrupt("the first video chunk is empty".into()));
        }
        let mut data = vec![0u8; c.size as usize];
        self.file
            .seek(SeekFrom::Start(c.offset))
            .map_err(|e| VideoError::io(&self.path, format!("seek to frame {index}"), e))?;
        self.file
            .read_exact(&mut data)
            .map_err(|e| VideoError::io(&self.path, format!("read frame {index}"), e))?;
        let (w, h) = (self.info.width, self.info.height);
        match self.codec {
            AviCodec::Mjpeg => mjpeg::decode(&data, w, h).map_err(corrupt),
            AviCodec::Bgr24 | AviCodec::Bgr32 => {
                let bpp = if self.codec == AviCodec::Bgr24 { 3 } else { 4 };
                let stride = (w as usize * bpp).div_ceil(4) * 4;
                if data.len() < stride * h as usize {
                    return Err(corrupt(format!(
                        "chunk has {} bytes, a {w}x{h} frame needs {}",
                        data.len(),
                        stride * h as usize
                    )));
                }
                let mut img = RgbImage::new(w, h).map_err(|e| corrupt(e.to_string()))?;
                let out = img.as_bytes_mut();
                for y in 0..h as usize {
                    let src_row = if self.bottom_up {
                        h as usize - 1 - y
                    } else {
                        y
                    };
                    let src = &data[src_row * stride..src_row * stride + w as usize * bpp];
                    let dst = &mut out[y * w as usize * 3..(y + 1) * w as usize * 3];
                    for (d, s) in dst.chunks_exact_mut(3).zip(src.chunks_exact(bpp)) {
                        d[0] = s[2];
                        d[1] = s[1];
                        d[2] = s[0];
                    }
                }
                Ok(img)
            }
        }
    }
}

fn read_up_to(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match r.read(&mut buf[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(got)
}

/// Records the video chunks of one `movi` list (descending into `rec ` lists).
#[allow(clippy::too_many_arguments)]
fn scan_movi(
    file: &mut BufReader<File>,
    path: &Path,
    start: u64,
    end: u64,
    want: [u8; 2],
    file_len: u64,
    chunks: &mut Vec<ChunkRef>,
    truncated_at: &mut Option<usize>,
    depth: usize,
) -> Result<(), VideoError> {
    let mut pos = start;
    while pos + 8 <= end {
        file.seek(SeekFrom::Start(pos))
            .map_err(|e| VideoError::io(path, "seek", e))?;
        let mut ch = [0u8; 12];
        let n = read_up_to(file, &mut ch).map_err(|e| VideoError::io(path, "read", e))?;
        if n < 8 {
            break;
        }
        let size = u32::from_le_bytes([ch[4], ch[5], ch[6], ch[7]]);
        if &ch[0..4] == b"LIST" {
            if depth < MAX_LIST_DEPTH && n >= 12 {
                let list_end = (pos + 8 + u64::from(size)).min(end);
                scan_movi(
                    file,
                    path,
                    pos + 12,
                    list_end,
                    want,
                    file_len,
                    chunks,
                    truncated_at,
                    depth + 1,
                )?;
            }
        } else if ch[0..2] == want && (&ch[2..4] == b"dc" || &ch[2..4] == b"db") {
            if u64::from(size) > MAX_CHUNK {
                return Err(VideoError::CorruptFrame {
                    path: path.to_path_buf(),
                    index: chunks.len() as u64,
                    message: format!("video chunk at byte {pos} claims {size} bytes"),
                });
            }
            if pos + 8 + u64::from(size) > file_len && truncated_at.is_none() {
                *truncated_at = Some(chunks.len());
            }
            chunks.push(ChunkRef {
                offset: pos + 8,
                size,
            });
        }
        pos += 8 + u64::from(size) + u64::from(size & 1);
    }
    Ok(())
}

/// Finds the first video stream in `hdrl` (index among streams, and its headers).
fn parse_hdrl(path: &Path, hdrl: &[u8], base: u64) -> Result<(usize, StreamHeader), VideoError> {
    let bad = |off: usize, message: &str| VideoError::BadHeader {
        path: path.to_path_buf(),
        offset: base + off as u64,
        message: message.into(),
    };
    let mut pos = 4; // after 'hdrl'
    let mut stream_index = 0usize;
    while pos + 8 <= hdrl.len() {
        let id = fourcc(hdrl, pos).ok_or_else(|| bad(pos, "cut-off chunk"))?;
        let size = u32_at(hdrl, pos + 4).ok_or_else(|| bad(pos, "cut-off chunk"))? as usize;
        if &id == b"LIST" && fourcc(hdrl, pos + 8) == Some(*b"strl") {
            let strl = hdrl
                .get(pos + 12..(pos + 8 + size).min(hdrl.len()))
                .ok_or_else(|| bad(pos, "cut-off strl"))?;
            let strh_at = find_chunk(strl, b"strh");
            let strf_at = find_chunk(strl, b"strf");
            if let Some(h) = strh_at
                && fourcc(strl, h + 8) == Some(*b"vids")
            {
                let handler = fourcc(strl, h + 12).ok_or_else(|| bad(pos, "cut-off strh"))?;
                let scale = u32_at(strl, h + 8 + 20).ok_or_else(|| bad(pos, "cut-off strh"))?;
                let rate = u32_at(strl, h + 8 + 24).ok_or_else(|| bad(pos, "cut-off strh"))?;
                let f = strf_at.ok_or_else(|| bad(pos, "video stream without strf"))?;
                let b = f + 8;
                let width = u32_at(strl, b + 4).ok_or_else(|| bad(pos, "cut-off strf"))? as i32;
                let height = u32_at(strl, b + 8).ok_or_else(|| bad(pos, "cut-off strf"))? as i32;
                let bit_count = strl
                    .get(b + 14..b + 16)
                    .map(|x| u16::from_le_bytes([x[0], x[1]]))
                    .ok_or_else(|| bad(pos, "cut-off strf"))?;
                let compression = fourcc(strl, b + 16).ok_or_else(|| bad(pos, "cut-off strf"))?;
                if stream_index > 99 {
                    return Err(bad(pos, "more than 100 streams"));
                }
                return Ok((
                    stream_index,
                    StreamHeader {
                        handler,
                        scale,
                        rate,
                        width: i64::from(width),
                        height: i64::from(height),
                        bit_count,
                        compression,
                    },
                ));
            }
            stream_index += 1;
        }
        pos += 8 + size + (size & 1);
    }
    Err(VideoError::NoVideoTrack {
        path: path.to_path_buf(),
        detail: format!("{stream_index} AVI streams, none of them video"),
    })
}

fn find_chunk(list: &[u8], id: &[u8; 4]) -> Option<usize> {
    let mut pos = 0;
    while pos + 8 <= list.len() {
        let size = u32_at(list, pos + 4)? as usize;
        if &list[pos..pos + 4] == id {
            return Some(pos);
        }
        pos += 8 + size + (size & 1);
    }
    None
}

impl FrameSource for AviReader {
    fn info(&self) -> &VideoInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, VideoError> {
        if self.next >= self.chunks.len() {
            return Ok(None);
        }
        let index = self.next;
        let image = self.decode_chunk(index)?;
        self.next += 1;
        self.last = Some(image.clone());
        Ok(Some(Frame {
            index: index as u64,
            time_s: self.info.time_of(index as u64),
            image,
            luma: None,
        }))
    }

    fn seek(&mut self, index: u64) -> Result<(), VideoError> {
        let count = self.chunks.len() as u64;
        if index > count {
            return Err(VideoError::SeekOutOfRange {
                path: self.path.clone(),
                index,
                count,
            });
        }
        // Every MJPEG/raw frame stands alone; only an empty (repeat) chunk needs the last
        // real picture before it.
        self.last = None;
        let i = index as usize;
        if i < self.chunks.len()
            && self.chunks[i].size == 0
            && let Some(prev) = (0..i).rev().find(|&k| self.chunks[k].size > 0)
        {
            self.last = Some(self.decode_chunk(prev)?);
        }
        self.next = index as usize;
        Ok(())
    }
}

/// Writes an AVI with MJPEG or uncompressed BGR24 video, with an `idx1` index. The file appears
/// under its final name only when [`AviWriter::finish`] succeeds.
pub struct AviWriter {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<BufWriter<File>>,
    codec: AviCodec,
    width: u32,
    height: u32,
    index: Vec<(u32, u32)>,
    movi_pos: u64,
    pos: u64,
    max_chunk: u32,
}

/// JPEG quality used when [`AviWriter`] encodes frames itself.
const WRITER_JPEG_QUALITY: u8 = 90;

impl AviWriter {
    /// Starts an AVI of `codec` (MJPEG or BGR24) frames.
    pub fn new(
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
        fps: Rational,
        codec: AviCodec,
    ) -> Result<Self, VideoError> {
        let path = path.as_ref().to_path_buf();
        crate::writers::check_size(&path, width, height)?;
        if codec == AviCodec::Bgr32 || !fps.is_valid() {
            return Err(VideoError::Write {
                path,
                message: "AviWriter writes MJPEG or BGR24 at a positive frame rate".into(),
            });
        }
        let tmp = partial_name(&path);
        let file = File::create(&tmp).map_err(|e| VideoError::io(&tmp, "create", e))?;
        let mut w = Self {
            path,
            tmp,
            out: Some(BufWriter::with_capacity(1 << 20, file)),
            codec,
            width,
            height,
            index: Vec::new(),
            movi_pos: 0,
            pos: 0,
            max_chunk: 0,
        };
        let hdr = w.headers(fps, 0);
        w.put(&hdr)?;
        w.movi_pos = w.pos - 4; // the 'movi' fourcc
        Ok(w)
    }

    fn headers(&self, fps: Rational, frames: u32) -> Vec<u8> {
        let (wd, ht) = (self.width, self.height);
        let mut h = Vec::new();
        let le = |v: &mut Vec<u8>, x: u32| v.extend_from_slice(&x.to_le_bytes());
        h.extend_from_slice(b"RIFF");
        le(&mut h, 0); // patched in finish
        h.extend_from_slice(b"AVI LIST");
        le(&mut h, 4 + 64 + 124);
        h.extend_from_slice(b"hdrlavih");
        le(&mut h, 56);
        let us = (1_000_000u64 * u64::from(fps.den) / u64::from(fps.num.max(1))) as u32;
        for v in [
            us,
            0,
            0,
            0x10,
            frames,
            0,
            1,
            self.max_chunk,
            wd,
            ht,
            0,
            0,
            0,
            0,
        ] {
            le(&mut h, v);
        }
        h.extend_from_slice(b"LIST");
        le(&mut h, 4 + 64 + 48);
        h.extend_from_slice(b"strlstrh");
        le(&mut h, 56);
        h.extend_from_slice(b"vids");
        h.extend_from_slice(if self.codec == AviCodec::Mjpeg {
            b"MJPG"
        } else {
            &[0; 4]
        });
        for v in [
            0,
            0,
            0,
            fps.den,
            fps.num,
            0,
            frames,
            self.max_chunk,
            u32::MAX,
            0,
        ] {
            le(&mut h, v);
        }
        h.extend_from_slice(&0u16.to_le_bytes());
        h.extend_from_slice(&0u16.to_le_bytes());
        h.extend_from_slice(&(wd as u16).to_le_bytes());
        h.extend_from_slice(&(ht as u16).to_le_bytes());
        h.extend_from_slice(b"strf");
        le(&mut h, 40);
        le(&mut h, 40);
        le(&mut h, wd);
        le(&mut h, ht); // positive: bottom-up rows for BGR
        h.extend_from_slice(&1u16.to_le_bytes());
        h.extend_from_slice(&24u16.to_le_bytes());
        h.extend_from_slice(if self.codec == AviCodec::Mjpeg {
            b"MJPG"
        } else {
            &[0; 4]
        });
        le(&mut h, wd * ht * 3);
        for _ in 0..4 {
            le(&mut h, 0);
        }
        h.extend_from_slice(b"LIST");
        le(&mut h, 0); // patched
        h.extend_from_slice(b"movi");
        h
    }

    fn put(&mut self, b: &[u8]) -> Result<(), VideoError> {
        let Some(out) = self.out.as_mut() else {
            return Err(VideoError::Write {
                path: self.path.clone(),
                message: "writer already finished".into(),
            });
        };
        out.write_all(b)
            .map_err(|e| VideoError::io(&self.tmp, "write", e))?;
        self.pos += b.len() as u64;
        Ok(())
    }

    /// Appends one already-encoded chunk (a JPEG for MJPEG, bottom-up BGR rows for BGR24).
    pub fn write_chunk(&mut self, data: &[u8]) -> Result<(), VideoError> {
        let size = u32::try_from(data.len()).map_err(|_| VideoError::Write {
            path: self.path.clone(),
            message: "chunk over 4 GB".into(),
        })?;
        let offset = (self.pos - self.movi_pos) as u32;
        self.put(b"00dc")?;
        self.put(&size.to_le_bytes())?;
        self.put(data)?;
        if size & 1 == 1 {
            self.put(&[0])?;
        }
        self.index.push((offset, size));
        self.max_chunk = self.max_chunk.max(size);
        Ok(())
    }

    /// Encodes and appends one RGB frame.
    pub fn write_frame(&mut self, img: &RgbImage) -> Result<(), VideoError> {
        let index = self.index.len() as u64;
        crate::writers::check_frame(&self.path, index, img, self.width, self.height)?;
        let data = match self.codec {
            AviCodec::Mjpeg => {
                let mut buf = Vec::new();
                image::codecs::jpeg::JpegEncoder::new_with_quality(&mut buf, WRITER_JPEG_QUALITY)
                    .encode(
                        img.as_bytes(),
                        self.width,
                        self.height,
                        image::ExtendedColorType::Rgb8,
                    )
                    .map_err(|e| VideoError::Write {
                        path: self.path.clone(),
                        message: format!("JPEG encode: {e}"),
                    })?;
                buf
            }
            _ => {
                let (w, h) = (self.width as usize, self.height as usize);
                let stride = (w * 3).div_ceil(4) * 4;
                let mut buf = vec![0u8; stride * h];
                for y in 0..h {
                    let src = img.row((h - 1 - y) as u32);
                    for (d, s) in buf[y * stride..]
                        .chunks_exact_mut(3)
                        .zip(src.chunks_exact(3))
                    {
                        d[0] = s[2];
                        d[1] = s[1];
                        d[2] = s[0];
                    }
                }
                buf
            }
        };
        self.write_chunk(&data)
    }

    /// Writes the index, patches the sizes and renames the file; returns the frame count.
    pub fn finish(mut self, fps: Rational) -> Result<u64, VideoError> {
        let movi_size = (self.pos - self.movi_pos) as u32;
        let mut idx = Vec::with_capacity(8 + 16 * self.index.len());
        idx.extend_from_slice(b"idx1");
        idx.extend_from_slice(&((16 * self.index.len()) as u32).to_le_bytes());
        for &(off, size) in &self.index {
            idx.extend_from_slice(b"00dc");
            idx.extend_from_slice(&0x10u32.to_le_bytes());
            idx.extend_from_slice(&off.to_le_bytes());
            idx.extend_from_slice(&size.to_le_bytes());
        }
        self.put(&idx)?;
        let frames = self.index.len() as u32;
        let mut hdr = self.headers(fps, frames);
        let riff_size = (self.pos - 8) as u32;
        hdr[4..8].copy_from_slice(&riff_size.to_le_bytes());
        let n = hdr.len();
        hdr[n - 8..n - 4].copy_from_slice(&movi_size.to_le_bytes());
        let Some(out) = self.out.take() else {
            return Ok(u64::from(frames));
        };
        let mut file = out
            .into_inner()
            .map_err(|e| VideoError::io(&self.tmp, "flush", e.into_error()))?;
        file.seek(SeekFrom::Start(0))
            .and_then(|_| file.write_all(&hdr))
            .and_then(|_| file.sync_data())
            .map_err(|e| VideoError::io(&self.tmp, "patch header", e))?;
        std::fs::rename(&self.tmp, &self.path)
            .map_err(|e| VideoError::io(&self.path, "rename from .partial", e))?;
        Ok(u64::from(frames))
    }
}

impl Drop for AviWriter {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}
