//! Helpers shared by the integration tests: synthetic frames, an independent BT.601 reference,
//! ffmpeg's own decode for comparison.
#![allow(dead_code)]

use monocap_core::RgbImage;
use std::path::{Path, PathBuf};
use std::process::Command;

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

/// The ffmpeg on PATH, or `None` with a printed note (the caller then skips).
pub fn ffmpeg_or_skip(test: &str) -> Option<PathBuf> {
    match monocap_video::FfmpegLocation::Auto.find() {
        Some(p) => Some(p),
        None => {
            eprintln!("SKIP {test}: ffmpeg not on PATH (install ffmpeg to run this comparison)");
            None
        }
    }
}

/// Every frame ffmpeg decodes from `path` as rgb24.
pub fn ffmpeg_frames(ffmpeg: &Path, path: &Path, w: u32, h: u32) -> Vec<Vec<u8>> {
    let out = Command::new(ffmpeg)
        .args(["-v", "error", "-nostdin", "-i"])
        .arg(path)
        .args(["-map", "0:v:0", "-f", "rawvideo", "-pix_fmt", "rgb24", "-"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let n = (w * h * 3) as usize;
    assert_eq!(out.stdout.len() % n, 0);
    out.stdout.chunks(n).map(|c| c.to_vec()).collect()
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
