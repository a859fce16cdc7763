//! Helpers shared by the integration tests: synthetic frames, an independent BT.601 reference,
//! ffmpeg's own decode for comparison.
#![allow(dead_code)]

use monocap_core::RgbImage;
use monocap_video::{FfmpegReader, FrameSource};
use std::path::{Path, PathBuf};

/// A frame with smooth gradients and a moving block, so order and content errors show.
pub fn synthetic_frame(w: u32, h: u32, index: u32) -> RgbImage {
    let mut img = RgbImage::new(w, h).unwrap();
    for y in 0..h {
        for x in 0..w {
            let r = (x * 255 / w.max(1)) as u8;
            let g = (y * 255 / h.max(1)) as u8;
            let b = ((x + y + index * 7) % 256) as u8;
            img.put(x, y, [r, g, b]);
        }
    }
    // A bright block whose position encodes the frame index.
    let bx = (index * 4) % w.saturating_sub(8).max(1);
    for y in 2..(2 + 8).min(h) {
        for x in bx..(bx + 8).min(w) {
            img.put(x, y, [250, 250, 40]);
        }
    }
    img
}

/// The ffmpeg on PATH, or `None` with a printed note (the caller then skips); under
/// MONOCAP_REQUIRE_TOOLS=1 a missing ffmpeg fails the test instead (see monocap-testkit).
pub fn ffmpeg_or_skip(test: &str) -> Option<PathBuf> {
    let found = monocap_video::FfmpegLocation::Auto.find();
    if found.is_none() {
        monocap_testkit::missing(
            &format!("the tool `ffmpeg` (needed by {test})"),
            "install it with `apt-get install ffmpeg`",
        );
    }
    found
}

/// Every frame ffmpeg decodes from `path`, as RGB8 `w` x `h`: through [`FfmpegReader`], which
/// has ffmpeg decode to the stream's own planar YUV (or RGB) and turns the planes into RGB with
/// monocap's colour conversion, as every reader does. ffmpeg's own rgb24 output replicates
/// subsampled chroma, which monocap no longer does (`yuv::Planes::upsample`); the conversion
/// itself is checked against the standard's formula ([`bt601`]).
pub fn ffmpeg_frames(ffmpeg: &Path, path: &Path, w: u32, h: u32) -> Vec<Vec<u8>> {
    let mut r = FfmpegReader::open(path, ffmpeg, "reference").unwrap();
    let mut v = Vec::new();
    while let Some(f) = r.next_frame().unwrap() {
        assert_eq!((f.image.width(), f.image.height()), (w, h), "ffmpeg's size");
        v.push(f.image.as_bytes().to_vec());
    }
    v
}

/// Mean absolute difference per channel value.
pub fn mean_abs_diff(a: &[u8], b: &[u8]) -> f64 {
    assert_eq!(a.len(), b.len());
    let s: u64 = a
        .iter()
        .zip(b)
        .map(|(&x, &y)| u64::from(x.abs_diff(y)))
        .sum();
    s as f64 / a.len() as f64
}

/// BT.601 YCbCr -> RGB written out from the standard's formula (not the crate's code).
pub fn bt601(y: u8, u: u8, v: u8, full: bool) -> [u8; 3] {
    let (y, u, v) = (f64::from(y), f64::from(u) - 128.0, f64::from(v) - 128.0);
    let (ys, cs) = if full {
        (1.0, 1.0)
    } else {
        (255.0 / 219.0, 255.0 / 224.0)
    };
    let yy = if full { y } else { y - 16.0 };
    let (u, v) = (u * cs, v * cs);
    let r = ys * yy + 1.402 * v;
    let g = ys * yy - 0.344_136 * u - 0.714_136 * v;
    let b = ys * yy + 1.772 * u;
    let c = |x: f64| x.round().clamp(0.0, 255.0) as u8;
    [c(r), c(g), c(b)]
}

/// A RIFF chunk.
pub fn chunk(id: &[u8; 4], data: &[u8]) -> Vec<u8> {
    let mut v = id.to_vec();
    v.extend_from_slice(&(data.len() as u32).to_le_bytes());
    v.extend_from_slice(data);
    if data.len() % 2 == 1 {
        v.push(0);
    }
    v
}

/// An AVI with one video stream of codec `fcc` and an empty movi list, built by hand.
pub fn minimal_avi(fcc: &[u8; 4], w: u32, h: u32) -> Vec<u8> {
    let mut strh = b"vids".to_vec();
    strh.extend_from_slice(fcc);
    strh.extend(std::iter::repeat_n(0u8, 12));
    strh.extend_from_slice(&1u32.to_le_bytes()); // scale
    strh.extend_from_slice(&25u32.to_le_bytes()); // rate
    strh.extend(std::iter::repeat_n(0u8, 24));
    let mut bih = vec![0u8; 40];
    bih[0..4].copy_from_slice(&40u32.to_le_bytes());
    bih[4..8].copy_from_slice(&w.to_le_bytes());
    bih[8..12].copy_from_slice(&h.to_le_bytes());
    bih[14..16].copy_from_slice(&24u16.to_le_bytes());
    bih[16..20].copy_from_slice(fcc);
    let mut strl = b"strl".to_vec();
    strl.extend(chunk(b"strh", &strh));
    strl.extend(chunk(b"strf", &bih));
    let mut hdrl = b"hdrl".to_vec();
    hdrl.extend(chunk(b"avih", &[0u8; 56]));
    hdrl.extend(chunk(b"LIST", &strl));
    let mut riff = b"AVI ".to_vec();
    riff.extend(chunk(b"LIST", &hdrl));
    riff.extend(chunk(b"LIST", b"movi"));
    chunk(b"RIFF", &riff)
}

/// Mean absolute difference of the Rec. 601 luma recomputed from two RGB buffers: a chroma
/// upsampling filter (one still-image decoder's, another's) cancels out of luma, so this
/// isolates everything else a decoder could get wrong.
pub fn luma_mean_abs_diff(a: &[u8], b: &[u8]) -> f64 {
    assert_eq!(a.len(), b.len());
    let y = |p: &[u8]| 0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2]);
    let s: f64 = a
        .chunks_exact(3)
        .zip(b.chunks_exact(3))
        .map(|(p, q)| (y(p) - y(q)).abs())
        .sum();
    s / (a.len() / 3) as f64
}
