//! Mutated and truncated copies of every built-in format: opening and decoding them must end
//! in frames or typed errors, never a panic or a hang.

mod common;

use common::*;
use monocap_video::{
    AviCodec, AviWriter, FfmpegLocation, OpenOptions, Rational, Y4mWriter, open_with,
};
use std::path::{Path, PathBuf};

/// Mutated variants per file: enough to hit headers, indexes and payloads, fast in debug.
const VARIANTS: u64 = 96;
/// Frames decoded per variant at most (a mutated count must not make the test long).
const MAX_FRAMES: usize = 64;

struct XorShift(u64);
impl XorShift {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn exercise(original: &[u8], dir: &Path, name: &str, seed: u64) {
    let opts = OpenOptions {
        ffmpeg: FfmpegLocation::Disabled,
        ..Default::default()
    };
    let mut rng = XorShift(seed);
    for v in 0..VARIANTS {
        let mut bytes = original.to_vec();
        match v % 3 {
            0 => {
                // Truncate anywhere.
                let cut = (rng.next() as usize) % bytes.len();
                bytes.truncate(cut);
            }
            1 => {
                // Flip a few bytes, biased to the first 4 KB where headers live.
                for _ in 0..4 {
                    let span = if rng.next().is_multiple_of(2) {
                        bytes.len().min(4096)
                    } else {
                        bytes.len()
                    };
                    let i = (rng.next() as usize) % span;
                    bytes[i] ^= (rng.next() % 255 + 1) as u8;
                }
            }
            _ => {
                // Overwrite a run with 0xFF (sizes and lengths become huge).
                let i = (rng.next() as usize) % bytes.len();
                let n = 1 + (rng.next() as usize) % 16;
                for b in bytes.iter_mut().skip(i).take(n) {
                    *b = 0xFF;
                }
            }
        }
        let p = dir.join(format!("{v}_{name}"));
        std::fs::write(&p, &bytes).unwrap();
        if let Ok(mut src) = open_with(&p, &opts) {
            for _ in 0..MAX_FRAMES {
                match src.next_frame() {
                    Ok(Some(f)) => {
                        assert_eq!(f.image.width(), src.info().width, "{name} variant {v}");
                        assert_eq!(f.image.height(), src.info().height, "{name} variant {v}");
                    }
                    Ok(None) => break,
                    Err(_) => {}
                }
            }
            let _ = src.seek(3);
            let _ = src.next_frame();
        }
    }
}

#[test]
fn mutated_files_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    for name in [
        "h264_high_bframes.mp4",
        "h264_faststart.mp4",
        "hevc_main.mp4",
        "mjpeg_nodht.avi",
    ] {
        let bytes = std::fs::read(fixture(name)).unwrap();
        exercise(
            &bytes,
            dir.path(),
            name,
            0x9E37_79B9_7F4A_7C15 ^ bytes.len() as u64,
        );
    }
    // Y4M and raw AVI made here.
    let y4m = dir.path().join("src.y4m");
    let mut w = Y4mWriter::new(&y4m, 24, 16, Rational::new(25, 1)).unwrap();
    for i in 0..8 {
        w.write_frame(&synthetic_frame(24, 16, i)).unwrap();
    }
    w.finish().unwrap();
    exercise(&std::fs::read(&y4m).unwrap(), dir.path(), "y.y4m", 12345);
    let avi = dir.path().join("src.avi");
    let mut w = AviWriter::new(&avi, 24, 16, Rational::new(25, 1), AviCodec::Bgr24).unwrap();
    for i in 0..8 {
        w.write_frame(&synthetic_frame(24, 16, i)).unwrap();
    }
    w.finish(Rational::new(25, 1)).unwrap();
    exercise(&std::fs::read(&avi).unwrap(), dir.path(), "r.avi", 777);
}
