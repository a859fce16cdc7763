//! MP4/MOV with H.264 or HEVC, pure Rust: `re_mp4` demuxes (plain, faststart, fragmented, .mov),
//! `rusty_h264-decoder` / `rusty_h265` decode. Frames come out in display order: each decoded
//! picture is keyed by its sample's rank in composition-time order and held in a small reorder
//! buffer until every earlier picture has gone out. Rotation metadata (the track matrix) is
//! applied. Interlaced (MBAFF) H.264 and other codecs go to the ffmpeg route.

use crate::VideoError;
use crate::quiet::catch_quietly;
use crate::source::{Frame, FrameSource, PlanarFrame, Rational, VideoInfo};
use crate::yuv::{Chroma, Matrix, Planes, Siting};
use monocap_core::image::MAX_DIMENSION;
use monocap_core::{Image, LumaImage, RgbImage};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// Largest single compressed sample accepted (a 16K intra frame fits easily).
const MAX_SAMPLE_BYTES: u64 = 256 << 20;
/// Most decoded pictures held while waiting for an earlier one; H.264 allows 16 reference
/// frames, so a larger backlog means the stream lost a picture and we should move on.
const MAX_REORDER: usize = 34;

/// How long rusty_alloc keeps a freed span resident before giving it back to the kernel, when
/// `fast-alloc` makes it the global allocator. Its default, 10 ms, is about one 1080p frame,
/// so every frame-sized buffer went back to the kernel and was faulted in again (~850 page
/// faults a frame, ~15 % of the decode's CPU time); a second keeps them across frames, and
/// memory freed for good still goes back soon after.
#[cfg(feature = "fast-alloc")]
const ALLOC_PURGE_DELAY_MS: i64 = 1000;

/// Sets [`ALLOC_PURGE_DELAY_MS`] once, unless the user chose a purge delay in the environment.
#[cfg(feature = "fast-alloc")]
fn tune_allocator() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let chosen = ["RUSTY_ALLOC_PURGE_DELAY", "MIMALLOC_PURGE_DELAY"]
            .iter()
            .any(|k| std::env::var_os(k).is_some());
        let names = rusty_alloc::options::OPTION_NAMES;
        if let (false, Some(i)) = (chosen, names.iter().position(|n| *n == "purge_delay")) {
            rusty_alloc::options::set(i, ALLOC_PURGE_DELAY_MS);
        }
    });
}

/// Which pure-Rust decoder a track needs.
enum Codec {
    H264 {
        nal_len: usize,
        params: Vec<Vec<u8>>,
        dec: Box<rusty_h264_decoder::Decoder>,
    },
    Hevc {
        nal_len: usize,
        params: Vec<Vec<u8>>,
        dec: Box<rusty_h265::Decoder>,
    },
}

/// The result of opening an MP4: a built-in reader, or what needs ffmpeg (and why).
pub enum Mp4Open {
    /// H.264 or HEVC decoded here.
    Reader(Box<Mp4Reader>),
    /// Another codec or an interlaced stream; the description names it.
    NeedsFfmpeg(String),
}

#[derive(Debug, Clone, Copy)]
struct SampleRef {
    offset: u64,
    size: u64,
    is_sync: bool,
}

/// A decoded picture waiting in the reorder buffer: tightly packed 8-bit 4:2:0 planes as the
/// decoder gave them (moved, not copied). Colour conversion waits until the picture is handed
/// out, so the buffer holds 1.5 bytes a pixel and a planes-only consumer never pays for RGB.
struct Picture {
    y: Vec<u8>,
    u: Vec<u8>,
    v: Vec<u8>,
    width: u32,
    height: u32,
}

impl Picture {
    /// The picture as borrowed planes with the stream's colour signalling.
    fn planes(&self, Signal(matrix, full_range, siting): Signal) -> Planes<'_> {
        let (cw, _) = Chroma::C420.plane_size(self.width, self.height);
        Planes {
            y: &self.y,
            y_stride: self.width as usize,
            u: &self.u,
            v: &self.v,
            c_stride: cw as usize,
            width: self.width,
            height: self.height,
            chroma: Chroma::C420,
            full_range,
            matrix,
            siting,
        }
    }
}

/// What a stream's VUI says of its samples: colour matrix, full range, chroma siting (BT.601
/// limited, sited left when it says nothing: the H.264 and HEVC defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Signal(Matrix, bool, Siting);

impl Default for Signal {
    fn default() -> Self {
        Signal(Matrix::Bt601, false, Siting::LEFT)
    }
}

/// Streams display-ordered frames from an MP4/MOV H.264 or HEVC track.
pub struct Mp4Reader {
    path: PathBuf,
    file: BufReader<File>,
    info: VideoInfo,
    codec: Codec,
    /// Samples in decode order.
    samples: Vec<SampleRef>,
    /// Display rank of each sample (decode index -> display index).
    rank: Vec<usize>,
    /// For each display index d, the smallest decode index among displays >= d.
    suffix_min_decode: Vec<usize>,
    next_decode: usize,
    next_display: usize,
    /// Display indices below this are decoded only as references and dropped.
    skip_below: usize,
    pending: BTreeMap<usize, Result<Picture, String>>,
    flushed: bool,
    buf: Vec<u8>,
    /// The current sample rewritten as Annex-B for the H.264 decoder, reused between samples.
    annexb: Vec<u8>,
    /// Colour matrix, full-range flag and chroma siting from the sequence parameter set's VUI.
    colour: Signal,
}

/// Removes emulation-prevention bytes (00 00 03 -> 00 00) from a NAL payload.
fn unescape(nal: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(nal.len());
    let mut zeros = 0;
    for &b in nal {
        if zeros >= 2 && b == 3 {
            zeros = 0;
            continue;
        }
        zeros = if b == 0 { zeros + 1 } else { 0 };
        out.push(b);
    }
    out
}

/// An Exp-Golomb bit reader over an RBSP, for the few SPS fields we need ourselves.
struct Bits<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Bits<'_> {
    fn bit(&mut self) -> Option<u32> {
        let byte = *self.data.get(self.pos / 8)?;
        let b = (byte >> (7 - self.pos % 8)) & 1;
        self.pos += 1;
        Some(u32::from(b))
    }
    fn bits(&mut self, n: u32) -> Option<u32> {
        let mut v = 0;
        for _ in 0..n {
            v = (v << 1) | self.bit()?;
        }
        Some(v)
    }
    fn ue(&mut self) -> Option<u32> {
        let mut zeros = 0;
        while self.bit()? == 0 {
            zeros += 1;
            if zeros > 31 {
                return None;
            }
        }
        Some(((1u64 << zeros) - 1 + u64::from(self.bits(zeros)?)) as u32)
    }
    fn se(&mut self) -> Option<i32> {
        let k = self.ue()?;
        Some(if k % 2 == 1 {
            k.div_ceil(2) as i32
        } else {
            -((k / 2) as i32)
        })
    }
}

/// Colour matrix, range and chroma siting signalled in an H.264 SPS's VUI (`sps` is the NAL
/// with its header byte); [`Signal::default`] for what is absent. rusty_h264's own SPS parser
/// stops before the VUI.
fn h264_colour(sps: &[u8]) -> Signal {
    let default = Signal::default();
    let Some(body) = sps.get(1..) else {
        return default;
    };
    let rbsp = unescape(body);
    let mut r = Bits {
        data: &rbsp,
        pos: 0,
    };
    let parse = |r: &mut Bits<'_>| -> Option<Signal> {
        let profile = r.bits(8)?;
        r.bits(16)?; // constraint flags, level
        r.ue()?;
        if matches!(
            profile,
            100 | 110 | 122 | 244 | 44 | 83 | 86 | 118 | 128 | 138 | 139 | 134 | 135
        ) {
            let chroma = r.ue()?;
            if chroma == 3 {
                r.bit()?;
            }
            r.ue()?;
            r.ue()?;
            r.bit()?;
            if r.bit()? == 1 {
                let lists = if chroma == 3 { 12 } else { 8 };
                for i in 0..lists {
                    if r.bit()? == 1 {
                        let size = if i < 6 { 16 } else { 64 };
                        let (mut last, mut next) = (8i32, 8i32);
                        for _ in 0..size {
                            if next != 0 {
                                next = (last + r.se()? + 256).rem_euclid(256);
                            }
                            if next != 0 {
                                last = next;
                            }
                        }
                    }
                }
            }
        }
        r.ue()?; // log2_max_frame_num_minus4
        match r.ue()? {
            0 => {
                r.ue()?;
            }
            1 => {
                r.bit()?;
                r.se()?;
                r.se()?;
                let n = r.ue()?;
                if n > 255 {
                    return None;
                }
                for _ in 0..n {
                    r.se()?;
                }
            }
            _ => {}
        }
        r.ue()?;
        r.bit()?;
        r.ue()?;
        r.ue()?;
        if r.bit()? == 0 {
            r.bit()?; // mb_adaptive_frame_field_flag
        }
        r.bit()?;
        if r.bit()? == 1 {
            for _ in 0..4 {
                r.ue()?;
            }
        }
        if r.bit()? == 0 {
            return Some(default);
        }
        if r.bit()? == 1 && r.bits(8)? == 255 {
            r.bits(32)?;
        }
        if r.bit()? == 1 {
            r.bit()?;
        }
        let (mut matrix, mut full) = (Matrix::Bt601, false);
        if r.bit()? == 1 {
            r.bits(3)?; // video_format
            full = r.bit()? == 1;
            if r.bit()? == 1 {
                r.bits(16)?; // primaries, transfer
                matrix = Matrix::from_code(r.bits(8)? as u8);
            }
        }
        // chroma_loc_info: the top field's siting (a progressive frame's).
        let siting = match r.bit() {
            Some(1) => r.ue().map_or(Siting::LEFT, Siting::from_h26x),
            _ => Siting::LEFT,
        };
        Some(Signal(matrix, full, siting))
    };
    parse(&mut r).unwrap_or(default)
}

/// Colour matrix, range and chroma siting from an HEVC SPS NAL (with its two header bytes):
/// the matrix and range via rusty_h265, the siting by [`hevc_chroma_siting`]; left where the
/// stream says nothing, as HEVC's default is.
fn hevc_colour(sps: &[u8]) -> Signal {
    let Some(body) = sps.get(2..) else {
        return Signal::default();
    };
    let rbsp = unescape(body);
    let siting = catch_quietly(|| hevc_chroma_siting(&rbsp))
        .ok()
        .flatten()
        .unwrap_or(Siting::LEFT);
    match catch_quietly(|| rusty_h265::ps::parse_sps(&rbsp)) {
        Ok(Ok(s)) => s.vui.map_or(Signal(Matrix::Bt601, false, siting), |v| {
            Signal(
                Matrix::from_code(v.matrix_coeffs),
                v.video_full_range_flag,
                siting,
            )
        }),
        _ => Signal::default(),
    }
}

/// The `chroma_sample_loc_type_top_field` of an HEVC SPS (its RBSP, after the two header
/// bytes), walked up to the VUI field by field (ITU-T H.265 §7.3.2.2, E.2.1): rusty_h265
/// parses the field but does not keep it. Its short-term reference picture sets, the one part
/// whose length depends on earlier sets, are read by rusty_h265's own parser. `None` when the
/// SPS ends before (a damaged one), `Some(LEFT)` when the VUI says nothing.
fn hevc_chroma_siting(rbsp: &[u8]) -> Option<Siting> {
    use rusty_h265::bits::BitReader;
    let mut reader = BitReader::new(rbsp);
    let r = &mut reader;
    r.read_bits(4).ok()?; // sps_video_parameter_set_id
    let sub_layers = r.read_bits(3).ok()? as usize; // sps_max_sub_layers_minus1
    if sub_layers > 6 {
        return None;
    }
    r.read_bits(1).ok()?;
    // profile_tier_level(1, sps_max_sub_layers_minus1): the general part, then the sub-layers'.
    r.skip_bits(96).ok()?;
    let mut present = Vec::with_capacity(sub_layers);
    for _ in 0..sub_layers {
        present.push((r.read_flag().ok()?, r.read_flag().ok()?));
    }
    if sub_layers > 0 {
        r.skip_bits(2 * (8 - sub_layers) as u32).ok()?;
    }
    for (profile, level) in present {
        r.skip_bits(if profile { 88 } else { 0 } + if level { 8 } else { 0 })
            .ok()?;
    }
    r.read_ue().ok()?; // sps_seq_parameter_set_id
    if r.read_ue().ok()? == 3 {
        r.read_bits(1).ok()?; // separate_colour_plane_flag
    }
    r.read_ue().ok()?;
    r.read_ue().ok()?;
    if r.read_flag().ok()? {
        for _ in 0..4 {
            r.read_ue().ok()?;
        }
    }
    r.read_ue().ok()?;
    r.read_ue().ok()?;
    let poc_lsb_bits = r.read_ue().ok()? + 4;
    if poc_lsb_bits > 16 {
        return None;
    }
    let first = if r.read_flag().ok()? { 0 } else { sub_layers };
    for _ in first..=sub_layers {
        for _ in 0..3 {
            r.read_ue().ok()?;
        }
    }
    for _ in 0..6 {
        r.read_ue().ok()?; // block sizes, transform hierarchy depths
    }
    if r.read_flag().ok()? && r.read_flag().ok()? {
        // scaling_list_data()
        for size in 0..4u32 {
            let step = if size == 3 { 3 } else { 1 };
            for _ in (0..6).step_by(step) {
                if !r.read_flag().ok()? {
                    r.read_ue().ok()?;
                } else {
                    let coefs = 64.min(1 << (4 + (size << 1)));
                    if size > 1 {
                        r.read_se().ok()?;
                    }
                    for _ in 0..coefs {
                        r.read_se().ok()?;
                    }
                }
            }
        }
    }
    r.read_bits(2).ok()?; // amp, sample_adaptive_offset
    if r.read_flag().ok()? {
        r.read_bits(8).ok()?; // pcm bit depths
        r.read_ue().ok()?;
        r.read_ue().ok()?;
        r.read_bits(1).ok()?;
    }
    let sets = r.read_ue().ok()? as usize;
    if sets > 64 {
        return None;
    }
    let mut rps = Vec::with_capacity(sets);
    for i in 0..sets {
        let set = rusty_h265::ps::parse_st_ref_pic_set(r, i, &rps, false).ok()?;
        rps.push(set);
    }
    if r.read_flag().ok()? {
        let n = r.read_ue().ok()?;
        if n > 32 {
            return None;
        }
        for _ in 0..n {
            r.skip_bits(poc_lsb_bits + 1).ok()?;
        }
    }
    r.read_bits(2).ok()?; // temporal_mvp, strong_intra_smoothing
    if !r.read_flag().ok()? {
        return Some(Siting::LEFT); // no VUI
    }
    if r.read_flag().ok()? && r.read_bits(8).ok()? == 255 {
        r.skip_bits(32).ok()?;
    }
    if r.read_flag().ok()? {
        r.read_bits(1).ok()?;
    }
    if r.read_flag().ok()? {
        r.read_bits(4).ok()?; // video_format, video_full_range_flag
        if r.read_flag().ok()? {
            r.skip_bits(24).ok()?;
        }
    }
    Some(if r.read_flag().ok()? {
        Siting::from_h26x(r.read_ue().ok()?)
    } else {
        Siting::LEFT
    })
}

/// Splits a length-prefixed MP4 sample into NAL units.
fn split_nals(data: &[u8], nal_len: usize) -> Result<Vec<&[u8]>, String> {
    let mut out = Vec::new();
    let mut pos = 0;
    while pos < data.len() {
        if pos + nal_len > data.len() {
            return Err(format!("NAL length field cut off at byte {pos}"));
        }
        let mut n = 0usize;
        for &b in &data[pos..pos + nal_len] {
            n = (n << 8) | usize::from(b);
        }
        pos += nal_len;
        if n > data.len() - pos {
            return Err(format!(
                "NAL of {n} bytes at byte {pos} runs past the sample end"
            ));
        }
        out.push(&data[pos..pos + n]);
        pos += n;
    }
    Ok(out)
}

/// Rotates an image clockwise by 0, 90, 180 or 270 degrees.
pub fn rotate<const C: usize>(img: Image<C>, degrees_cw: u32) -> Image<C> {
    if !matches!(degrees_cw, 90 | 180 | 270) {
        // Nothing to turn: hand the image back without touching a byte.
        return img;
    }
    let (w, h) = (img.width() as usize, img.height() as usize);
    let src = img.as_bytes();
    let (nw, nh) = if degrees_cw % 180 == 90 {
        (h, w)
    } else {
        (w, h)
    };
    let mut out = vec![0u8; src.len()];
    match degrees_cw {
        90 => {
            for y in 0..h {
                for x in 0..w {
                    let (nx, ny) = (h - 1 - y, x);
                    out[(ny * nw + nx) * C..][..C].copy_from_slice(&src[(y * w + x) * C..][..C]);
                }
            }
        }
        180 => {
            for y in 0..h {
                for x in 0..w {
                    let (nx, ny) = (w - 1 - x, h - 1 - y);
                    out[(ny * nw + nx) * C..][..C].copy_from_slice(&src[(y * w + x) * C..][..C]);
                }
            }
        }
        270 => {
            for y in 0..h {
                for x in 0..w {
                    let (nx, ny) = (y, w - 1 - x);
                    out[(ny * nw + nx) * C..][..C].copy_from_slice(&src[(y * w + x) * C..][..C]);
                }
            }
        }
        _ => return img,
    }
    Image::from_vec(nw as u32, nh as u32, out).unwrap_or(img)
}

/// Clockwise rotation in degrees from a track matrix (16.16 fixed point a, b).
fn matrix_rotation(a: i32, b: i32) -> u32 {
    if a == 0 && b == 0 {
        return 0;
    }
    let deg = f64::from(b).atan2(f64::from(a)).to_degrees();
    let q = ((deg / 90.0).round() as i64).rem_euclid(4);
    (q * 90) as u32
}

fn h264_profile(idc: u8) -> &'static str {
    match idc {
        66 => "Baseline",
        77 => "Main",
        88 => "Extended",
        100 => "High",
        110 => "High 10",
        122 => "High 4:2:2",
        244 => "High 4:4:4",
        _ => "unknown profile",
    }
}

impl Mp4Reader {
    /// Opens `path`, reads the movie header (sample tables only; media data stays on disk).
    pub fn open(path: impl AsRef<Path>) -> Result<Mp4Open, VideoError> {
        #[cfg(feature = "fast-alloc")]
        tune_allocator();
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
        let mut parsed = catch_quietly(|| re_mp4::Mp4::read(&mut file, file_len));
        if !matches!(parsed, Ok(Ok(_)))
            && let Some(header) = salvage_header(&mut file, file_len)
        {
            // A recording cut short (camera died) still has a usable index when `moov` came
            // first; sample offsets are absolute, so parsing ftyp+moov alone is enough.
            parsed = catch_quietly(|| re_mp4::Mp4::read_bytes(&header));
        }
        if !matches!(parsed, Ok(Ok(_)))
            && let Some((offset, message)) = box_problem(&mut file, file_len)
        {
            // The demuxer's own errors carry no place; a box whose size runs past its parent
            // or past the end of the file is the usual cause, and its place is known.
            return Err(VideoError::BadHeader {
                path,
                offset,
                message,
            });
        }
        let mp4 = match parsed {
            Ok(Ok(m)) => m,
            Ok(Err(e)) => {
                return Err(VideoError::BadHeader {
                    path,
                    offset: 0,
                    message: format!("MP4 structure: {e}"),
                });
            }
            Err(_) => {
                return Err(VideoError::BadHeader {
                    path,
                    offset: 0,
                    message: "MP4 structure: the demuxer failed on malformed boxes".into(),
                });
            }
        };
        let tracks = mp4.tracks();
        let Some(track) = tracks
            .values()
            .find(|t| t.kind == Some(re_mp4::TrackKind::Video))
        else {
            let kinds: Vec<String> = tracks
                .values()
                .map(|t| {
                    t.kind
                        .map_or("unknown".into(), |k| k.to_string().to_lowercase())
                })
                .collect();
            return Err(VideoError::NoVideoTrack {
                path,
                detail: if kinds.is_empty() {
                    "the MP4 has no tracks".into()
                } else {
                    format!("tracks found: {}", kinds.join(", "))
                },
            });
        };
        let trak = track.trak(&mp4);
        let rotation = matrix_rotation(trak.tkhd.matrix.a, trak.tkhd.matrix.b);
        let stsd = &trak.mdia.minf.stbl.stsd.contents;
        let container = if mp4.ftyp.major_brand.to_string().trim() == "qt" {
            "MOV".to_string()
        } else {
            "MP4".to_string()
        };
        let (codec, codec_name, w, h) = match stsd {
            re_mp4::StsdBoxContent::Avc1(avc) => {
                let c = &avc.avcc.contents;
                // High 10 / 4:2:2 / 4:4:4 carry more than 8-bit 4:2:0, which the built-in
                // decoder does not reconstruct.
                if matches!(c.avc_profile_indication, 110 | 122 | 244 | 44) {
                    return Ok(Mp4Open::NeedsFfmpeg(format!(
                        "{container} with H.264 {}, which the built-in decoder does not read",
                        h264_profile(c.avc_profile_indication)
                    )));
                }
                let mut params: Vec<Vec<u8>> = Vec::new();
                for sps in &c.sequence_parameter_sets {
                    if sps.bytes.len() > 1 {
                        match rusty_h264_decoder::Sps::parse(&unescape(&sps.bytes[1..])) {
                            Ok(s) if s.chroma_format_idc != 1 => {
                                return Ok(Mp4Open::NeedsFfmpeg(format!(
                                    "{container} with H.264 {} (chroma format {}), which the built-in decoder does not read",
                                    h264_profile(c.avc_profile_indication),
                                    s.chroma_format_idc
                                )));
                            }
                            Ok(_) => {}
                            Err(rusty_h264_decoder::DecodeError::Unsupported(what))
                                if what.contains("interlace") =>
                            {
                                return Ok(Mp4Open::NeedsFfmpeg(format!(
                                    "{container} with interlaced (MBAFF) H.264, which the built-in decoder does not read"
                                )));
                            }
                            Err(e) => {
                                return Err(VideoError::BadHeader {
                                    path,
                                    offset: 0,
                                    message: format!("H.264 sequence parameter set: {e}"),
                                });
                            }
                        }
                    }
                    params.push(sps.bytes.clone());
                }
                params.extend(c.picture_parameter_sets.iter().map(|p| p.bytes.clone()));
                (
                    Codec::H264 {
                        nal_len: usize::from(c.length_size_minus_one & 3) + 1,
                        params,
                        dec: Box::new(rusty_h264_decoder::Decoder::new()),
                    },
                    format!("H.264 {}", h264_profile(c.avc_profile_indication)),
                    u32::from(avc.width),
                    u32::from(avc.height),
                )
            }
            re_mp4::StsdBoxContent::Hvc1(hv) | re_mp4::StsdBoxContent::Hev1(hv) => {
                let c = &hv.hvcc.contents;
                if c.chroma_format_idc > 1 {
                    return Ok(Mp4Open::NeedsFfmpeg(format!(
                        "{container} with HEVC in chroma format {}",
                        c.chroma_format_idc
                    )));
                }
                let params = c
                    .arrays
                    .iter()
                    .flat_map(|a| a.nalus.iter().map(|n| n.data.clone()))
                    .collect();
                (
                    Codec::Hevc {
                        nal_len: usize::from(c.length_size_minus_one & 3) + 1,
                        params,
                        dec: Box::new(rusty_h265::Decoder::new()),
                    },
                    format!(
                        "HEVC {}{}",
                        match c.general_profile_idc {
                            1 => "Main",
                            2 => "Main 10",
                            3 => "Main Still Picture",
                            _ => "other profile",
                        },
                        if c.bit_depth_luma_minus8 > 0 {
                            format!(" {}-bit", 8 + c.bit_depth_luma_minus8)
                        } else {
                            String::new()
                        }
                    ),
                    u32::from(hv.width),
                    u32::from(hv.height),
                )
            }
            other => {
                let name = other
                    .codec_string()
                    .unwrap_or_else(|| "an unknown codec".to_string());
                return Ok(Mp4Open::NeedsFfmpeg(format!(
                    "{container} with {name} video"
                )));
            }
        };
        if w == 0 || h == 0 || w > MAX_DIMENSION || h > MAX_DIMENSION {
            return Err(VideoError::Dimensions {
                path,
                width: w.into(),
                height: h.into(),
            });
        }
        if track.samples.is_empty() {
            return Err(VideoError::NoVideoTrack {
                path,
                detail: "the video track has no samples".into(),
            });
        }
        let samples: Vec<SampleRef> = track
            .samples
            .iter()
            .map(|s| SampleRef {
                offset: s.offset,
                size: s.size,
                is_sync: s.is_sync,
            })
            .collect();
        // Display order = order of composition timestamps (ties keep decode order).
        let mut by_cts: Vec<usize> = (0..samples.len()).collect();
        by_cts.sort_by_key(|&i| (track.samples[i].composition_timestamp, i));
        let mut rank = vec![0usize; samples.len()];
        for (d, &i) in by_cts.iter().enumerate() {
            rank[i] = d;
        }
        let mut suffix_min_decode = vec![usize::MAX; samples.len() + 1];
        for d in (0..samples.len()).rev() {
            suffix_min_decode[d] = suffix_min_decode[d + 1].min(by_cts[d]);
        }
        // Frame rate from the most common sample duration.
        let mut counts: BTreeMap<u64, usize> = BTreeMap::new();
        for s in &track.samples {
            *counts.entry(s.duration).or_default() += 1;
        }
        let dur = counts
            .iter()
            .max_by_key(|(_, n)| **n)
            .map(|(d, _)| *d)
            .unwrap_or(0);
        let fps = match (u32::try_from(track.timescale), u32::try_from(dur)) {
            (Ok(ts), Ok(d)) if ts > 0 && d > 0 => Rational::new(ts, d).reduced(),
            _ => Rational::new(25, 1),
        };
        let colour = match &codec {
            Codec::H264 { params, .. } => params
                .iter()
                .find(|p| p.first().map(|b| b & 0x1F) == Some(7))
                .map_or(Signal::default(), |p| h264_colour(p)),
            Codec::Hevc { params, .. } => params
                .iter()
                .find(|p| p.first().map(|b| (b >> 1) & 0x3F) == Some(33))
                .map_or(Signal::default(), |p| hevc_colour(p)),
        };
        let codec_name = match colour {
            Signal(Matrix::Bt601, false, _) => codec_name,
            Signal(m, full, _) => format!(
                "{codec_name} ({m:?}{})",
                if full { ", full range" } else { "" }
            ),
        };
        let (dw, dh) = if rotation % 180 == 90 { (h, w) } else { (w, h) };
        let decoder = match &codec {
            Codec::H264 { .. } => "built-in (re_mp4 + rusty_h264-decoder)",
            Codec::Hevc { .. } => "built-in (re_mp4 + rusty_h265)",
        };
        let info = VideoInfo {
            width: dw,
            height: dh,
            fps,
            frame_count: Some(samples.len() as u64),
            container,
            codec: codec_name,
            decoder: decoder.into(),
            rotation,
            notes: Vec::new(),
            field_order: None,
        };
        let mut r = Mp4Reader {
            path,
            file,
            info,
            codec,
            samples,
            rank,
            suffix_min_decode,
            next_decode: 0,
            next_display: 0,
            skip_below: 0,
            pending: BTreeMap::new(),
            flushed: false,
            buf: Vec::new(),
            annexb: Vec::new(),
            colour,
        };
        r.reset_decoder()?;
        Ok(Mp4Open::Reader(Box::new(r)))
    }

    /// A fresh decoder primed with the parameter sets from the sample description.
    fn reset_decoder(&mut self) -> Result<(), VideoError> {
        let bad = |e: String| VideoError::BadHeader {
            path: self.path.clone(),
            offset: 0,
            message: format!("decoder configuration: {e}"),
        };
        match &mut self.codec {
            Codec::H264 { params, dec, .. } => {
                **dec = rusty_h264_decoder::Decoder::new();
                let mut annexb = Vec::new();
                for p in params.iter() {
                    annexb.extend_from_slice(&[0, 0, 0, 1]);
                    annexb.extend_from_slice(p);
                }
                let res = catch_quietly(|| dec.decode(&annexb));
                match res {
                    Ok(Ok(_)) => {}
                    Ok(Err(e)) => return Err(bad(e.to_string())),
                    Err(_) => return Err(bad("the decoder failed on the parameter sets".into())),
                }
            }
            Codec::Hevc { params, dec, .. } => {
                **dec = rusty_h265::Decoder::new();
                for p in params.iter() {
                    let res = catch_quietly(|| dec.push_nal(p, None));
                    match res {
                        Ok(Ok(())) => {}
                        Ok(Err(e)) => return Err(bad(format!("{e:?}"))),
                        Err(_) => {
                            return Err(bad("the decoder failed on the parameter sets".into()));
                        }
                    }
                }
            }
        }
        self.pending.clear();
        self.flushed = false;
        Ok(())
    }

    /// Reads sample `i` into `self.buf`.
    fn read_sample(&mut self, i: usize) -> Result<(), String> {
        let s = self.samples[i];
        if s.size > MAX_SAMPLE_BYTES {
            return Err(format!("sample of {} bytes is implausible", s.size));
        }
        self.buf.resize(s.size as usize, 0);
        self.file
            .seek(SeekFrom::Start(s.offset))
            .and_then(|_| self.file.read_exact(&mut self.buf))
            .map_err(|e| format!("cannot read {} bytes at byte {}: {e}", s.size, s.offset))
    }

    /// Decodes the next sample in decode order, adding what comes out to the reorder buffer.
    fn decode_next(&mut self) {
        let i = self.next_decode;
        self.next_decode += 1;
        let d = self.rank[i];
        if let Err(e) = self.read_sample(i) {
            self.pending.entry(d).or_insert(Err(e));
            return;
        }
        let buf = std::mem::take(&mut self.buf);
        let mut annexb = std::mem::take(&mut self.annexb);
        match &mut self.codec {
            Codec::H264 { nal_len, dec, .. } => {
                let result = split_nals(&buf, *nal_len).and_then(|nals| {
                    annexb.clear();
                    for n in nals {
                        annexb.extend_from_slice(&[0, 0, 0, 1]);
                        annexb.extend_from_slice(n);
                    }
                    match catch_quietly(|| dec.decode(&annexb)) {
                        Ok(Ok(Some(f))) => Ok(Some(Picture {
                            width: f.width as u32,
                            height: f.height as u32,
                            y: f.y,
                            u: f.u,
                            v: f.v,
                        })),
                        Ok(Ok(None)) => Ok(None),
                        Ok(Err(e)) => Err(format!("H.264 decoder: {e}")),
                        Err(_) => Err("H.264 decoder failed on this sample".into()),
                    }
                });
                match result {
                    Ok(Some(p)) => {
                        if d >= self.skip_below {
                            self.pending.entry(d).or_insert(Ok(p));
                        }
                    }
                    Ok(None) => {}
                    Err(e) => {
                        if d >= self.skip_below {
                            self.pending.entry(d).or_insert(Err(e));
                        }
                    }
                }
            }
            Codec::Hevc { nal_len, dec, .. } => {
                let mut err = None;
                match split_nals(&buf, *nal_len) {
                    Ok(nals) => {
                        let mut pts = Some(d as i64);
                        for n in nals {
                            match catch_quietly(|| dec.push_nal(n, pts.take())) {
                                Ok(Ok(())) => {}
                                Ok(Err(e)) => {
                                    err.get_or_insert(format!("HEVC decoder: {e:?}"));
                                }
                                Err(_) => {
                                    err.get_or_insert("HEVC decoder failed on this sample".into());
                                }
                            }
                        }
                    }
                    Err(e) => err = Some(e),
                }
                if let Some(e) = err
                    && d >= self.skip_below
                {
                    self.pending.entry(d).or_insert(Err(e));
                }
                self.drain_hevc();
            }
        }
        self.buf = buf;
        self.annexb = annexb;
    }

    /// Moves every picture the HEVC decoder has output into the reorder buffer.
    fn drain_hevc(&mut self) {
        let Codec::Hevc { dec, .. } = &mut self.codec else {
            return;
        };
        while let Ok(f) = dec.next_frame() {
            let Some(d) = f.pts.and_then(|p| usize::try_from(p).ok()) else {
                continue;
            };
            if d < self.skip_below {
                continue;
            }
            self.pending.entry(d).or_insert(hevc_picture(&f));
        }
    }
}

/// Largest `moov` box read into memory by the salvage path.
const MAX_MOOV_BYTES: u64 = 256 << 20;

/// The complete `ftyp` and `moov` boxes of a file whose later boxes run past its end.
fn salvage_header(file: &mut BufReader<File>, file_len: u64) -> Option<Vec<u8>> {
    let mut pos = 0u64;
    let mut out = Vec::new();
    let mut have_moov = false;
    for _ in 0..1024 {
        if pos + 8 > file_len {
            break;
        }
        file.seek(SeekFrom::Start(pos)).ok()?;
        let mut h = [0u8; 16];
        file.read_exact(&mut h[..8]).ok()?;
        let mut size = u64::from(u32::from_be_bytes([h[0], h[1], h[2], h[3]]));
        if size == 1 {
            file.read_exact(&mut h[8..16]).ok()?;
            size = u64::from_be_bytes(h[8..16].try_into().ok()?);
        } else if size == 0 {
            size = file_len - pos;
        }
        if size < 8 {
            return None;
        }
        let kind = &h[4..8];
        if kind == b"ftyp" || kind == b"moov" {
            if pos + size > file_len || size > MAX_MOOV_BYTES {
                return None;
            }
            let mut b = vec![0u8; size as usize];
            file.seek(SeekFrom::Start(pos)).ok()?;
            file.read_exact(&mut b).ok()?;
            out.extend_from_slice(&b);
            have_moov |= kind == b"moov";
        }
        pos = pos.checked_add(size)?;
    }
    have_moov.then_some(out)
}

/// Boxes whose payload is a sequence of boxes, walked by [`box_problem`].
const CONTAINER_BOXES: [&[u8; 4]; 10] = [
    b"moov", b"trak", b"mdia", b"minf", b"stbl", b"edts", b"dinf", b"mvex", b"moof", b"traf",
];
/// Boxes [`box_problem`] reads at most, so a file of tiny boxes cannot make it slow.
const MAX_WALKED_BOXES: usize = 100_000;
/// Container nesting [`box_problem`] follows at most (real files nest 6 deep).
const MAX_BOX_DEPTH: usize = 16;

/// A box type for a message: its four letters, or hex when they are not printable.
fn box_name(kind: &[u8]) -> String {
    if kind.iter().all(|b| b.is_ascii_graphic() || *b == b' ') {
        format!("'{}'", String::from_utf8_lossy(kind))
    } else {
        format!(
            "0x{}",
            kind.iter().map(|b| format!("{b:02x}")).collect::<String>()
        )
    }
}

/// One box header: (size in bytes, header length, type); `None` if it cannot be read.
fn read_box_header(file: &mut BufReader<File>, pos: u64, end: u64) -> Option<(u64, u64, [u8; 4])> {
    file.seek(SeekFrom::Start(pos)).ok()?;
    let mut h = [0u8; 16];
    file.read_exact(&mut h[..8]).ok()?;
    let kind = [h[4], h[5], h[6], h[7]];
    match u32::from_be_bytes([h[0], h[1], h[2], h[3]]) {
        0 => Some((end - pos, 8, kind)),
        1 if end - pos >= 16 => {
            file.read_exact(&mut h[8..16]).ok()?;
            Some((u64::from_be_bytes(h[8..16].try_into().ok()?), 16, kind))
        }
        1 => Some((u64::MAX, 16, kind)),
        n => Some((u64::from(n), 8, kind)),
    }
}

/// The first box whose size does not fit (past the end of the file, past its parent, or
/// smaller than its header): its byte offset and what is wrong, for a located message.
fn box_problem(file: &mut BufReader<File>, file_len: u64) -> Option<(u64, String)> {
    let mut budget = MAX_WALKED_BOXES;
    walk_boxes(file, file_len, (0, file_len), None, 0, &mut budget)
}

/// [`box_problem`] over the boxes in `span`; `parent` is the enclosing box's name and offset.
fn walk_boxes(
    file: &mut BufReader<File>,
    file_len: u64,
    (mut pos, end): (u64, u64),
    parent: Option<(&str, u64)>,
    depth: usize,
    budget: &mut usize,
) -> Option<(u64, String)> {
    let inside = parent.map_or(String::new(), |(n, at)| format!(" of {n} (at byte {at})"));
    while pos < end && *budget > 0 {
        *budget -= 1;
        if end - pos < 8 {
            return Some((
                pos,
                format!(
                    "{} bytes are left{inside}, too few for a box header",
                    end - pos
                ),
            ));
        }
        let (size, header, kind) = read_box_header(file, pos, end)?;
        let name = box_name(&kind);
        let left = end - pos;
        if header == 16 && left < 16 {
            // Size field 1: a 64-bit size follows, and it is cut off (read_box_header's
            // u64::MAX stands for it; "claims 18446744073709551615 bytes" said nothing).
            let room = if parent.is_none() {
                format!("the file has {left} bytes from here")
            } else {
                format!("only {left} bytes are left{inside}")
            };
            return Some((
                pos,
                format!(
                    "box {name} has a 64-bit size (its size field is 1), but {room}, too few for its 16-byte header"
                ),
            ));
        }
        if size < header {
            return Some((
                pos,
                format!("box {name} claims {size} bytes, less than its own {header}-byte header"),
            ));
        }
        if size > left {
            let why = if parent.is_none() {
                format!(
                    "the file is truncated (or the size corrupt): box {name} claims {size} bytes, \
                     the file has {left} from here ({file_len} in all)"
                )
            } else {
                format!("box {name} claims {size} bytes, more than the {left} left{inside}")
            };
            return Some((pos, why));
        }
        if depth < MAX_BOX_DEPTH && CONTAINER_BOXES.iter().any(|c| **c == kind) {
            let span = (pos + header, pos + size);
            let found = walk_boxes(file, file_len, span, Some((&name, pos)), depth + 1, budget);
            if found.is_some() {
                return found;
            }
        }
        pos += size;
    }
    None
}

/// Crops and narrows an HEVC picture to packed 8-bit 4:2:0 planes.
fn hevc_picture(f: &rusty_h265::Frame) -> Result<Picture, String> {
    let p = &f.picture;
    if p.chroma_format_idc != 1 {
        return Err(format!(
            "HEVC chroma format {} is not 4:2:0",
            p.chroma_format_idc
        ));
    }
    let shift = u32::from(p.bit_depth_luma.saturating_sub(8));
    let (cx, cy, cw, ch) = p.crop;
    let put = |plane: &rusty_h265::Plane, x0: usize, y0: usize, w: usize, h: usize| {
        let mut out = Vec::with_capacity(w * h);
        for y in y0..y0 + h {
            let start = y * plane.stride + x0;
            let Some(row) = plane.data.get(start..start + w) else {
                return Err("HEVC plane smaller than its crop window".to_string());
            };
            if shift == 0 {
                out.extend(row.iter().map(|&v| v as u8));
            } else {
                let round = 1u16 << (shift - 1);
                out.extend(
                    row.iter()
                        .map(|&v| (v.saturating_add(round) >> shift).min(255) as u8),
                );
            }
        }
        Ok(out)
    };
    let (ccw, cch) = (cw.div_ceil(2), ch.div_ceil(2));
    Ok(Picture {
        y: put(&p.planes[0], cx, cy, cw, ch)?,
        u: put(&p.planes[1], cx / 2, cy / 2, ccw, cch)?,
        v: put(&p.planes[2], cx / 2, cy / 2, ccw, cch)?,
        width: cw as u32,
        height: ch as u32,
    })
}

/// Checks that a picture rotated by `rot` is the `w` x `h` the track declares.
fn check_size(pic: &Picture, w: u32, h: u32, rot: u32) -> Result<(), String> {
    let (pw, ph) = if rot % 180 == 90 {
        (pic.height, pic.width)
    } else {
        (pic.width, pic.height)
    };
    if (pw, ph) != (w, h) {
        return Err(format!(
            "decoded picture is {pw}x{ph}, the track says {w}x{h}"
        ));
    }
    Ok(())
}

/// An owned plane as a one-channel image, rotated as the track says.
fn plane_image(data: Vec<u8>, w: u32, h: u32, rot: u32) -> Result<LumaImage, String> {
    let img = LumaImage::from_vec(w, h, data).map_err(|e| format!("plane: {e}"))?;
    Ok(rotate(img, rot))
}

impl Mp4Reader {
    /// Where the stream's chroma samples sit, as its VUI says (left when it says nothing),
    /// before any display rotation.
    pub fn chroma_siting(&self) -> Siting {
        self.colour.2
    }

    /// The next picture in display order with its index, still as planes.
    fn next_picture(&mut self) -> Result<Option<(u64, Picture)>, VideoError> {
        let n = self.samples.len();
        loop {
            if self.next_display >= n {
                return Ok(None);
            }
            if let Some(p) = self.pending.remove(&self.next_display) {
                let index = self.next_display as u64;
                self.next_display += 1;
                let (w, h, rot) = (self.info.width, self.info.height, self.info.rotation);
                return match p.and_then(|pic| check_size(&pic, w, h, rot).map(|()| pic)) {
                    Ok(pic) => Ok(Some((index, pic))),
                    Err(message) => Err(self.corrupt(index, message)),
                };
            }
            let stuck = self.pending.len() > MAX_REORDER;
            if self.next_decode < n && !stuck {
                self.decode_next();
                continue;
            }
            if let Codec::Hevc { dec, .. } = &mut self.codec
                && !self.flushed
                && !stuck
            {
                dec.flush();
                self.flushed = true;
                self.drain_hevc();
                continue;
            }
            // Everything is fed and this picture never came out: report it and move on.
            let index = self.next_display as u64;
            self.next_display += 1;
            return Err(self.corrupt(
                index,
                "the decoder produced no picture for this frame".into(),
            ));
        }
    }

    fn corrupt(&self, index: u64, message: String) -> VideoError {
        VideoError::CorruptFrame {
            path: self.path.clone(),
            index,
            message,
        }
    }

    /// The next frame in display order as the decoder's own 4:2:0 planes, without the RGB
    /// conversion [`FrameSource::next_frame`] does (which is a sizeable share of the time at
    /// 1080p). Rotation metadata is applied to each plane. It shares the position with
    /// `next_frame` and `seek`, so the two may be mixed.
    pub fn next_planes(&mut self) -> Result<Option<PlanarFrame>, VideoError> {
        let Some((index, pic)) = self.next_picture()? else {
            return Ok(None);
        };
        let rot = self.info.rotation;
        let (cw, ch) = Chroma::C420.plane_size(pic.width, pic.height);
        let Signal(matrix, full_range, siting) = self.colour;
        let planes = (|| {
            Ok::<_, String>(PlanarFrame {
                index,
                time_s: self.info.time_of(index),
                y: plane_image(pic.y, pic.width, pic.height, rot)?,
                u: plane_image(pic.u, cw, ch, rot)?,
                v: plane_image(pic.v, cw, ch, rot)?,
                matrix,
                full_range,
                siting: siting.turned(rot, (pic.width, pic.height)),
            })
        })();
        planes.map(Some).map_err(|m| self.corrupt(index, m))
    }
}

impl FrameSource for Mp4Reader {
    fn info(&self) -> &VideoInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<Frame>, VideoError> {
        self.next_frame_reusing(None)
    }

    fn next_frame_reusing(&mut self, reuse: Option<RgbImage>) -> Result<Option<Frame>, VideoError> {
        let Some((index, pic)) = self.next_picture()? else {
            return Ok(None);
        };
        let rot = self.info.rotation;
        // A rotated picture is converted before it is turned, so the reused image's shape
        // would not fit it.
        let reuse = reuse.filter(|_| rot == 0);
        let image = pic
            .planes(self.colour)
            .to_rgb_reusing(reuse)
            .map(|img| rotate(img, rot))
            .map_err(|m| self.corrupt(index, m))?;
        // The luma plane moves into the frame as it is: no copy.
        let luma =
            plane_image(pic.y, pic.width, pic.height, rot).map_err(|m| self.corrupt(index, m))?;
        Ok(Some(Frame {
            index,
            time_s: self.info.time_of(index),
            image,
            luma: Some(luma),
        }))
    }

    fn seek(&mut self, index: u64) -> Result<(), VideoError> {
        let n = self.samples.len();
        if index > n as u64 {
            return Err(VideoError::SeekOutOfRange {
                path: self.path.clone(),
                index,
                count: n as u64,
            });
        }
        let d = index as usize;
        self.next_display = d;
        self.skip_below = d;
        if d == n {
            self.pending.clear();
            self.next_decode = n;
            return Ok(());
        }
        // Start at the last sync sample before every sample that is shown from `d` on.
        let need = self.suffix_min_decode[d];
        let start = (0..=need.min(n - 1))
            .rev()
            .find(|&i| self.samples[i].is_sync)
            .unwrap_or(0);
        self.reset_decoder()?;
        self.next_decode = start;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use monocap_core::RgbImage;

    #[test]
    fn matrix_angles() {
        assert_eq!(matrix_rotation(0x10000, 0), 0);
        assert_eq!(matrix_rotation(0, 0x10000), 90);
        assert_eq!(matrix_rotation(-0x10000, 0), 180);
        assert_eq!(matrix_rotation(0, -0x10000), 270);
    }

    #[test]
    fn rotation_moves_pixels_clockwise() {
        // 2x1 image [A B] rotated 90 cw is 1x2 with A on top.
        let img = LumaImage::from_vec(2, 1, vec![1, 2]).unwrap();
        let r = rotate(img.clone(), 90);
        assert_eq!((r.width(), r.height(), r.as_bytes()), (1, 2, &[1u8, 2][..]));
        let r = rotate(img.clone(), 270);
        assert_eq!(r.as_bytes(), &[2, 1]);
        let r = rotate(img, 180);
        assert_eq!(r.as_bytes(), &[2, 1]);
    }

    /// Mean absolute difference allowed between our RGB and ffmpeg's stored 8x8 block means
    /// (the same tolerance the integration tests hold the built-in decoders to).
    const BLOCK_TOLERANCE: f64 = 2.0;

    fn fixture(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures")
            .join(name)
    }

    fn reader(path: &Path) -> Mp4Reader {
        match Mp4Reader::open(path).unwrap() {
            Mp4Open::Reader(r) => *r,
            Mp4Open::NeedsFfmpeg(why) => panic!("{why}"),
        }
    }

    /// ffmpeg's decode of a fixture as 8x8 block means per frame (see tests/fixtures/README.md).
    fn blocks(name: &str) -> Vec<Vec<f64>> {
        let text = std::fs::read_to_string(fixture(name)).unwrap();
        text.lines()
            .filter(|l| !l.starts_with('#'))
            .skip(1)
            .filter(|l| !l.trim().is_empty())
            .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
            .collect()
    }

    fn block_diff(img: &RgbImage, theirs: &[f64]) -> f64 {
        let (bw, bh) = (img.width() / 8, img.height() / 8);
        let mut d = 0.0;
        for by in 0..bh {
            for bx in 0..bw {
                for c in 0..3usize {
                    let mut s = 0u32;
                    for y in by * 8..by * 8 + 8 {
                        for x in bx * 8..bx * 8 + 8 {
                            s += u32::from(img.get(x, y).unwrap()[c]);
                        }
                    }
                    let k = (by * bw + bx) as usize * 3 + c;
                    d += (f64::from(s) / 64.0 - theirs[k]).abs();
                }
            }
        }
        d / f64::from(bw * bh * 3)
    }

    /// `next_planes` gives the decoder's planes in display order: converted, they are exactly
    /// `next_frame`'s RGB (and Y is its luma), they match ffmpeg's decode, and the two calls
    /// share one position. Rotation metadata turns every plane; HEVC takes the same path.
    #[test]
    fn planes_only_output_matches_rgb_frames_and_ffmpeg() {
        let dir = tempfile::tempdir().unwrap();
        // The H.264 fixture again with a 90-degree display matrix in its track header.
        let mut bytes = std::fs::read(fixture("h264_high_bframes.mp4")).unwrap();
        let tkhd = bytes.windows(4).position(|w| w == b"tkhd").unwrap();
        let m = tkhd + 44;
        for (k, v) in [0u32, 0x0001_0000, 0, 0xFFFF_0000, 0].iter().enumerate() {
            bytes[m + 4 * k..m + 4 * k + 4].copy_from_slice(&v.to_be_bytes());
        }
        let rotated = dir.path().join("rotated.mp4");
        std::fs::write(&rotated, &bytes).unwrap();
        for (path, reference, rot) in [
            (
                fixture("h264_high_bframes.mp4"),
                "h264_high_bframes.blocks",
                0,
            ),
            (fixture("hevc_main.mp4"), "hevc_main.blocks", 0),
            (rotated, "h264_high_bframes.blocks", 90),
        ] {
            let theirs = blocks(reference);
            let mut mixed = reader(&path);
            let mut rgb = reader(&path);
            assert_eq!(mixed.info().rotation, rot);
            let mut n = 0;
            while let Some(f) = rgb.next_frame().unwrap() {
                let what = format!("{} frame {}", path.display(), f.index);
                if f.index % 3 == 1 {
                    // Every third frame through next_frame on the mixed reader too.
                    let g = mixed.next_frame().unwrap().unwrap();
                    assert_eq!((g.index, g.image.as_bytes()), (f.index, f.image.as_bytes()));
                } else {
                    let p = mixed.next_planes().unwrap().unwrap();
                    assert_eq!((p.index, p.time_s), (f.index, f.time_s), "{what}");
                    assert_eq!(
                        p.y.as_bytes(),
                        f.luma.as_ref().unwrap().as_bytes(),
                        "{what}"
                    );
                    let (w, h) = (p.y.width(), p.y.height());
                    assert_eq!((p.u.width(), p.u.height()), (w.div_ceil(2), h.div_ceil(2)));
                    let from_planes = p.planes().to_rgb().unwrap();
                    assert_eq!(from_planes.as_bytes(), f.image.as_bytes(), "{what}");
                }
                if rot == 0 {
                    let d = block_diff(&f.image, &theirs[f.index as usize]);
                    assert!(d <= BLOCK_TOLERANCE, "{what}: {d} from ffmpeg");
                }
                n += 1;
            }
            assert_eq!(n, theirs.len());
            assert!(mixed.next_planes().unwrap().is_none());
        }
    }

    /// A damaged or cut-off HEVC SPS gives no siting (the reader then assumes left), and
    /// never a panic.
    #[test]
    fn a_damaged_hevc_sps_gives_no_siting() {
        for bytes in [
            &[][..],
            &[0x01],
            &[0xFF; 64],
            &[0x00; 64],
            &[0x01, 0x01, 0x60, 0x00],
        ] {
            assert_eq!(hevc_chroma_siting(bytes), None, "{bytes:?}");
        }
        let mut seed = 1u32;
        for n in 0..200 {
            let junk: Vec<u8> = (0..n % 90)
                .map(|_| {
                    seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                    (seed >> 16) as u8
                })
                .collect();
            assert!(
                catch_quietly(|| hevc_chroma_siting(&junk)).is_ok(),
                "{junk:?}"
            );
        }
    }

    #[test]
    fn unescape_and_split() {
        assert_eq!(unescape(&[0, 0, 3, 1, 0, 0, 3]), vec![0, 0, 1, 0, 0]);
        let s = [0, 0, 0, 2, 9, 9, 0, 0, 0, 1, 7];
        assert_eq!(split_nals(&s, 4).unwrap(), vec![&[9u8, 9][..], &[7][..]]);
        assert!(split_nals(&[0, 0, 0, 9, 1], 4).is_err());
    }
}
