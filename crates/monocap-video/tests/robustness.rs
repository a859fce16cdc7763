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

/// A 24x16 Y4M of `frames` frames in `dir`, and the bytes of one frame with its header.
fn small_y4m(dir: &Path, frames: u32) -> (PathBuf, usize) {
    let path = dir.join("full.y4m");
    let mut w = Y4mWriter::new(&path, 24, 16, Rational::new(25, 1)).unwrap();
    for i in 0..frames {
        w.write_frame(&synthetic_frame(24, 16, i)).unwrap();
    }
    w.finish().unwrap();
    (path, 6 + 24 * 16 * 3 / 2)
}

#[test]
fn truncated_y4m_counts_its_incomplete_frame_so_readers_reach_the_error() {
    let dir = tempfile::tempdir().unwrap();
    let (full, frame) = small_y4m(dir.path(), 5);
    let bytes = std::fs::read(&full).unwrap();
    let header = bytes.iter().position(|&b| b == b'\n').unwrap() + 1;
    let cut = dir.path().join("cut.y4m");
    std::fs::write(&cut, &bytes[..header + 3 * frame + frame / 2]).unwrap();
    let src = monocap_video::open(&cut).unwrap();
    // Counting only whole frames made a reader that stops at the count (as capture does)
    // finish "cleanly" before the broken frame.
    assert_eq!(src.info().frame_count, Some(4));
    let n = src.info().frame_count.unwrap() as usize;
    let results: Vec<_> = monocap_video::spawn_decoder(src, 2).take(n).collect();
    assert_eq!(results.len(), 4);
    assert!(results[..3].iter().all(Result::is_ok));
    let e = results[3].as_ref().unwrap_err();
    assert!(
        matches!(
            e,
            monocap_video::VideoError::TruncatedFrame { index: 3, .. }
        ),
        "{e:?}"
    );
    let text = e.to_string();
    assert!(
        text.contains("cut.y4m") && text.contains("frame 3 is incomplete"),
        "{text}"
    );
    // A whole file still counts exactly its frames.
    assert_eq!(
        monocap_video::open(&full).unwrap().info().frame_count,
        Some(5)
    );
}

#[test]
fn y4m_frame_rates_outside_1_to_1000_fps_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for rate in ["F4294967295:1", "F1:1000000", "F1001:1", "F1:2"] {
        let p = dir.path().join("rate.y4m");
        std::fs::write(&p, format!("YUV4MPEG2 W16 H16 {rate} C420jpeg\n")).unwrap();
        let e = monocap_video::open(&p).err().unwrap();
        assert!(
            matches!(e, monocap_video::VideoError::BadHeader { offset: 18, .. }),
            "{rate}: {e:?}"
        );
        let text = e.to_string();
        assert!(
            text.contains("rate.y4m")
                && text.contains(&format!("frame rate {} is not usable", &rate[1..]))
                && text.contains("1 to 1000 frames per second"),
            "{rate}: {text}"
        );
    }
    for (rate, fps) in [("F1:1", 1.0), ("F1000:1", 1000.0), ("F30000:1001", 29.97)] {
        let p = dir.path().join("ok.y4m");
        std::fs::write(&p, format!("YUV4MPEG2 W16 H16 {rate} C420jpeg\n")).unwrap();
        let got = monocap_video::open(&p).unwrap().info().fps.as_f64();
        assert!((got - fps).abs() < 0.01, "{rate}: {got}");
    }
}

/// The top-level boxes of an MP4: (offset, size, type).
fn top_boxes(bytes: &[u8]) -> Vec<(usize, usize, [u8; 4])> {
    let mut out = Vec::new();
    let mut pos = 0;
    while pos + 8 <= bytes.len() {
        let size = u32::from_be_bytes(bytes[pos..pos + 4].try_into().unwrap()) as usize;
        out.push((pos, size, bytes[pos + 4..pos + 8].try_into().unwrap()));
        pos += size.max(8);
    }
    out
}

#[test]
fn mp4_structure_errors_name_the_box_its_offset_and_the_sizes() {
    let dir = tempfile::tempdir().unwrap();
    let opts = OpenOptions {
        ffmpeg: FfmpegLocation::Disabled,
        ..Default::default()
    };
    let good = std::fs::read(fixture("h264_high_bframes.mp4")).unwrap();
    let boxes = top_boxes(&good);
    let &(mdat_at, mdat_size, _) = boxes.iter().find(|b| &b.2 == b"mdat").unwrap();
    let bad_header = |bytes: &[u8], name: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        match open_with(&p, &opts).err().unwrap() {
            monocap_video::VideoError::BadHeader {
                offset, message, ..
            } => (offset, message),
            e => panic!("{name}: {e:?}"),
        }
    };

    // Cut inside mdat (the index comes after it): the file is truncated, at mdat's box.
    let cut = mdat_at + mdat_size / 2;
    let (offset, message) = bad_header(&good[..cut], "trunc.mp4");
    assert_eq!(offset, mdat_at as u64, "{message}");
    assert_eq!(
        message,
        format!(
            "the file is truncated (or the size corrupt): box 'mdat' claims {mdat_size} bytes, \
             the file has {} from here ({cut} in all)",
            cut - mdat_at
        )
    );

    // A box inside moov claiming more than moov holds: named with its parent.
    let &(moov_at, moov_size, _) = boxes.iter().find(|b| &b.2 == b"moov").unwrap();
    let mut nested = good.clone();
    let child = moov_at + 8;
    let child_size = u32::from_be_bytes(nested[child..child + 4].try_into().unwrap());
    let claimed = child_size + moov_size as u32;
    nested[child..child + 4].copy_from_slice(&claimed.to_be_bytes());
    let (offset, message) = bad_header(&nested, "nested.mp4");
    assert_eq!(offset, child as u64, "{message}");
    assert!(
        message.contains(&format!("claims {claimed} bytes, more than the"))
            && message.contains(&format!("left of 'moov' (at byte {moov_at})")),
        "{message}"
    );

    // A size smaller than the box header.
    let mut tiny = good.clone();
    tiny[mdat_at..mdat_at + 4].copy_from_slice(&3u32.to_be_bytes());
    let (offset, message) = bad_header(&tiny, "tiny.mp4");
    assert_eq!(offset, mdat_at as u64, "{message}");
    assert!(
        message.contains("claims 3 bytes, less than its own 8-byte header"),
        "{message}"
    );

    // Size 1 (a 64-bit size follows) with the file ending before the 64-bit size.
    let mut large = good[..mdat_at + 12].to_vec();
    large[mdat_at..mdat_at + 4].copy_from_slice(&1u32.to_be_bytes());
    let (offset, message) = bad_header(&large, "large.mp4");
    assert_eq!(offset, mdat_at as u64, "{message}");
    assert_eq!(
        message,
        "box 'mdat' has a 64-bit size (its size field is 1), but the file has 12 bytes from \
         here, too few for its 16-byte header"
    );
}

/// Saves a 4x4 PNG whose colour encodes `i`.
fn png(path: &Path, i: u8) {
    image::RgbImage::from_pixel(4, 4, image::Rgb([i, 255 - i, 7]))
        .save(path)
        .unwrap();
}

#[test]
fn image_folder_with_a_missing_number_is_refused_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    for i in (0..12u8).filter(|&i| i != 9) {
        png(&dir.path().join(format!("frame_{i:05}.png")), i);
    }
    let e = monocap_video::open(dir.path()).err().unwrap();
    assert!(
        matches!(e, monocap_video::VideoError::Sequence { .. }),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        format!(
            "{}: image sequence: frame_00009.png is missing: frame 9 of the sequence, between \
             frame_00008.png and frame_00010.png",
            dir.path().display()
        )
    );
    // The pattern route stopped at the hole silently; now it names it too.
    let pattern = dir.path().join("frame_%05d.png");
    let e = monocap_video::open(&pattern).err().unwrap();
    let text = e.to_string();
    assert!(
        text.contains("frame_00009.png is missing, but the sequence goes on (number 10 exists)"),
        "{text}"
    );
    // Several numbers gone at once are counted.
    std::fs::remove_file(dir.path().join("frame_00010.png")).unwrap();
    std::fs::remove_file(dir.path().join("frame_00011.png")).unwrap();
    png(&dir.path().join("frame_00013.png"), 13);
    let text = monocap_video::open(dir.path()).err().unwrap().to_string();
    assert!(text.contains("(numbers 9 to 12 are all missing)"), "{text}");
}

#[test]
fn a_sequence_numbered_every_other_frame_is_read_whole() {
    // An export of every second frame (0, 2, 4, …) was refused as missing frame 1.
    let dir = tempfile::tempdir().unwrap();
    for i in (0..10u8).map(|i| 2 * i) {
        png(&dir.path().join(format!("frame_{i:05}.png")), i);
    }
    for path in [dir.path().to_path_buf(), dir.path().join("frame_%05d.png")] {
        let mut src = monocap_video::open(&path).unwrap();
        assert_eq!(src.info().frame_count, Some(10), "{}", path.display());
        let notes = src.info().notes.join("; ");
        assert!(notes.contains("numbered every 2"), "{notes}");
        let mut n = 0;
        while src.next_frame().unwrap().is_some() {
            n += 1;
        }
        assert_eq!(n, 10);
    }
    // A number off the step is a hole, named as one, by a folder and by a pattern (which
    // passed over it silently).
    png(&dir.path().join("frame_00005.png"), 5);
    for path in [dir.path().to_path_buf(), dir.path().join("frame_%05d.png")] {
        let text = monocap_video::open(&path).err().unwrap().to_string();
        assert!(
            text.contains("frame_00005.png does not follow frame_00004.png")
                && text.contains("numbered every 2")
                && text.contains("so frame 3 should be"),
            "{text}"
        );
    }
    // The pattern stops at the first number missing at its step, and names the hole.
    std::fs::remove_file(dir.path().join("frame_00005.png")).unwrap();
    std::fs::remove_file(dir.path().join("frame_00008.png")).unwrap();
    let text = monocap_video::open(dir.path().join("frame_%05d.png"))
        .err()
        .unwrap()
        .to_string();
    assert!(
        text.contains("frame_00008.png is missing, but the sequence goes on (number 10 exists)"),
        "{text}"
    );
}

#[test]
fn an_image_sequence_is_read_at_the_rate_asked() {
    let dir = tempfile::tempdir().unwrap();
    for i in 0..4u8 {
        png(&dir.path().join(format!("frame_{i:05}.png")), i);
    }
    // Images carry no rate: the default, said so.
    let src = monocap_video::open(dir.path()).unwrap();
    assert_eq!(src.info().fps, monocap_video::Rational::new(25, 1));
    let notes = src.info().notes.join("; ");
    assert!(
        notes.contains("images carry no frame rate: read at 25 fps (--fps sets it)"),
        "{notes}"
    );
    let opts = monocap_video::OpenOptions {
        fps: Some(monocap_video::Rational::new(60000, 1001)),
        ..Default::default()
    };
    let mut src = monocap_video::open_with(dir.path(), &opts).unwrap();
    assert_eq!(src.info().fps, monocap_video::Rational::new(60000, 1001));
    assert!(src.info().notes.is_empty(), "{:?}", src.info().notes);
    src.seek(3).unwrap();
    let f = src.next_frame().unwrap().unwrap();
    assert!(
        (f.time_s - 3.0 * 1001.0 / 60000.0).abs() < 1e-12,
        "{}",
        f.time_s
    );
}

#[test]
fn image_folder_ignores_files_outside_its_naming_pattern() {
    let dir = tempfile::tempdir().unwrap();
    for i in 0..6u8 {
        png(&dir.path().join(format!("frame_{i:05}.png")), i);
    }
    // A stray image sorted after the frames used to become frame 6.
    png(&dir.path().join("zzz_extra.png"), 99);
    png(&dir.path().join("cover.png"), 98);
    std::fs::write(dir.path().join("notes.txt"), "not an image").unwrap();
    let mut src = monocap_video::open(dir.path()).unwrap();
    assert_eq!(src.info().frame_count, Some(6));
    for i in 0..6u8 {
        let f = src.next_frame().unwrap().unwrap();
        assert_eq!(f.image.as_bytes()[..3], [i, 255 - i, 7], "frame {i}");
    }
    assert!(src.next_frame().unwrap().is_none());
    // Without one pattern holding most files, every image is kept in natural order.
    let mixed = tempfile::tempdir().unwrap();
    for (i, name) in ["a.png", "b.png", "c1.png"].iter().enumerate() {
        png(&mixed.path().join(name), i as u8);
    }
    assert_eq!(
        monocap_video::open(mixed.path())
            .unwrap()
            .info()
            .frame_count,
        Some(3)
    );
}
