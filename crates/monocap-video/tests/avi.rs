//! AVI: uncompressed BGR (exact), MJPEG with and without Huffman tables, OpenDML extension
//! chunks, dropped frames, and bad input; compared with ffmpeg's decode where it is present.

mod common;

use common::*;
use monocap_video::mjpeg::{decode_jpeg, strip_huffman_tables};
use monocap_video::{AviCodec, AviWriter, FfmpegFormat, FfmpegWriter, Rational, VideoError, open};
use std::path::Path;

const FPS: Rational = Rational::new(25, 1);

/// Mean absolute difference to ffmpeg's decode allowed for MJPEG (levels per channel, RGB8).
/// The reference's planes go through the same chroma filter (`ffmpeg_frames`), so what is left
/// is IDCT and conversion rounding; another still decoder's chroma filter gives 5-7.
const MJPEG_TOLERANCE: f64 = 2.0;

fn jpeg(img: &monocap_core::RgbImage) -> Vec<u8> {
    let mut buf = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut buf, 85)
        .encode(
            img.as_bytes(),
            img.width(),
            img.height(),
            image::ExtendedColorType::Rgb8,
        )
        .unwrap();
    buf
}

fn read_all(path: &Path) -> Vec<monocap_core::RgbImage> {
    let mut src = open(path).unwrap();
    let mut v = Vec::new();
    while let Some(f) = src.next_frame().unwrap() {
        assert_eq!(f.index, v.len() as u64);
        v.push(f.image);
    }
    v
}

#[test]
fn uncompressed_bgr_is_exact_and_matches_ffmpeg() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (33u32, 20u32); // odd width: rows are padded to 4 bytes
    let path = dir.path().join("raw.avi");
    let frames: Vec<_> = (0..8).map(|i| synthetic_frame(w, h, i)).collect();
    let mut wr = AviWriter::new(&path, w, h, FPS, AviCodec::Bgr24).unwrap();
    for f in &frames {
        wr.write_frame(f).unwrap();
    }
    assert_eq!(wr.finish(FPS).unwrap(), 8);
    let src = open(&path).unwrap();
    assert_eq!(src.info().container, "AVI");
    assert_eq!(src.info().frame_count, Some(8));
    assert_eq!(src.info().codec, "uncompressed BGR24");
    drop(src);
    let ours = read_all(&path);
    assert_eq!(ours, frames);
    if let Some(ff) = ffmpeg_or_skip("raw AVI vs ffmpeg") {
        let theirs = ffmpeg_frames(&ff, &path, w, h);
        assert_eq!(theirs.len(), 8);
        for (o, t) in ours.iter().zip(&theirs) {
            assert_eq!(o.as_bytes(), &t[..], "lossless: exact");
        }
    }
}

#[test]
fn mjpeg_without_huffman_tables_decodes_like_the_original() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (48u32, 32u32);
    let path = dir.path().join("nodht.avi");
    let frames: Vec<_> = (0..6).map(|i| synthetic_frame(w, h, i)).collect();
    let mut wr = AviWriter::new(&path, w, h, FPS, AviCodec::Mjpeg).unwrap();
    let mut originals = Vec::new();
    for f in &frames {
        let j = jpeg(f);
        let stripped = strip_huffman_tables(&j).unwrap();
        assert!(stripped.len() < j.len() - 400, "DHT really removed");
        assert!(
            image::load_from_memory(&stripped).is_err(),
            "a still decoder refuses it"
        );
        wr.write_chunk(&stripped).unwrap();
        originals.push(decode_jpeg(&j).unwrap().into_vec());
    }
    wr.finish(FPS).unwrap();
    let ours = read_all(&path);
    assert_eq!(ours.len(), 6);
    for (i, (o, r)) in ours.iter().zip(&originals).enumerate() {
        assert_eq!(
            o.as_bytes(),
            &r[..],
            "frame {i}: standard tables reinserted exactly"
        );
    }
    if let Some(ff) = ffmpeg_or_skip("DHT-less MJPEG vs ffmpeg") {
        let theirs = ffmpeg_frames(&ff, &path, w, h);
        assert_eq!(theirs.len(), 6);
        for (i, (o, t)) in ours.iter().zip(&theirs).enumerate() {
            let d = mean_abs_diff(o.as_bytes(), t);
            assert!(d <= MJPEG_TOLERANCE, "frame {i}: mean diff to ffmpeg {d}");
        }
    }
}

#[test]
fn ffmpeg_written_mjpeg_matches_ffmpeg_decode() {
    let Some(ff) = ffmpeg_or_skip("ffmpeg MJPEG AVI") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (96u32, 64u32);
    let path = dir.path().join("ff.avi");
    let frames: Vec<_> = (0..12).map(|i| synthetic_frame(w, h, i)).collect();
    let mut wr =
        FfmpegWriter::new(&path, w, h, FPS, FfmpegFormat::MjpegAvi { quality: 3 }).unwrap();
    for f in &frames {
        wr.write_frame(f).unwrap();
    }
    wr.finish().unwrap();
    let src = open(&path).unwrap();
    assert!(
        src.info().decoder.starts_with("built-in AVI"),
        "{}",
        src.info().decoder
    );
    drop(src);
    let ours = read_all(&path);
    let theirs = ffmpeg_frames(&ff, &path, w, h);
    assert_eq!(ours.len(), 12);
    assert_eq!(theirs.len(), 12);
    for (i, (o, t)) in ours.iter().zip(&theirs).enumerate() {
        let d = mean_abs_diff(o.as_bytes(), t);
        assert!(d <= MJPEG_TOLERANCE, "frame {i}: mean diff to ffmpeg {d}");
        // Order: frame i is closest to source frame i.
        let best = (0..12)
            .min_by(|&a, &b| {
                let da = mean_abs_diff(o.as_bytes(), frames[a].as_bytes());
                let db = mean_abs_diff(o.as_bytes(), frames[b].as_bytes());
                da.total_cmp(&db)
            })
            .unwrap();
        assert_eq!(best, i);
    }
}

/// Appends an OpenDML `RIFF AVIX` with a movi list of more raw frames.
fn append_avix(path: &Path, frames: &[monocap_core::RgbImage]) {
    let mut movi = b"movi".to_vec();
    for f in frames {
        let (w, h) = (f.width() as usize, f.height() as usize);
        let stride = (w * 3).div_ceil(4) * 4;
        let mut buf = vec![0u8; stride * h];
        for y in 0..h {
            for x in 0..w {
                let p = f.get(x as u32, (h - 1 - y) as u32).unwrap();
                buf[y * stride + x * 3..y * stride + x * 3 + 3]
                    .copy_from_slice(&[p[2], p[1], p[0]]);
            }
        }
        movi.extend(chunk(b"00db", &buf));
    }
    let mut avix = b"AVIX".to_vec();
    avix.extend(chunk(b"LIST", &movi));
    let mut bytes = std::fs::read(path).unwrap();
    bytes.extend(chunk(b"RIFF", &avix));
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn opendml_extension_frames_are_counted_from_the_chunks() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (16u32, 8u32);
    let path = dir.path().join("odml.avi");
    let frames: Vec<_> = (0..7).map(|i| synthetic_frame(w, h, i)).collect();
    let mut wr = AviWriter::new(&path, w, h, FPS, AviCodec::Bgr24).unwrap();
    for f in &frames[..3] {
        wr.write_frame(f).unwrap();
    }
    wr.finish(FPS).unwrap(); // header says 3 frames
    append_avix(&path, &frames[3..]);
    let mut src = open(&path).unwrap();
    assert_eq!(
        src.info().frame_count,
        Some(7),
        "counted from chunks, not the header"
    );
    let mut got = Vec::new();
    while let Some(f) = src.next_frame().unwrap() {
        got.push(f.image);
    }
    assert_eq!(got, frames);
    src.seek(5).unwrap();
    assert_eq!(src.next_frame().unwrap().unwrap().image, frames[5]);
}

#[test]
fn empty_chunk_repeats_the_previous_frame() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("drop.avi");
    let a = synthetic_frame(16, 8, 0);
    let b = synthetic_frame(16, 8, 5);
    let mut wr = AviWriter::new(&path, 16, 8, FPS, AviCodec::Mjpeg).unwrap();
    wr.write_chunk(&jpeg(&a)).unwrap();
    wr.write_chunk(&[]).unwrap();
    wr.write_chunk(&jpeg(&b)).unwrap();
    wr.finish(FPS).unwrap();
    let got = read_all(&path);
    assert_eq!(got.len(), 3);
    assert_eq!(got[0], got[1]);
    assert_ne!(got[1], got[2]);
    let mut src = open(&path).unwrap();
    src.seek(1).unwrap();
    assert_eq!(src.next_frame().unwrap().unwrap().image, got[0]);
}

#[test]
fn corrupt_and_truncated_frames_report_their_index() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.avi");
    let mut wr = AviWriter::new(&path, 32, 16, FPS, AviCodec::Mjpeg).unwrap();
    for i in 0..5 {
        let mut j = jpeg(&synthetic_frame(32, 16, i));
        if i == 2 {
            let n = j.len();
            j[2..n].fill(0x00); // SOI kept, everything after destroyed
        }
        wr.write_chunk(&j).unwrap();
    }
    wr.finish(FPS).unwrap();
    let mut src = open(&path).unwrap();
    assert_eq!(src.next_frame().unwrap().unwrap().index, 0);
    assert_eq!(src.next_frame().unwrap().unwrap().index, 1);
    let e = src.next_frame().unwrap_err();
    assert!(
        matches!(e, VideoError::CorruptFrame { index: 2, .. }),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .contains("frame 2 is corrupt: expected a JPEG marker at byte 2"),
        "{e}"
    );

    // Truncated inside frame 3 of a raw AVI.
    let path = dir.path().join("t.avi");
    let mut wr = AviWriter::new(&path, 16, 8, FPS, AviCodec::Bgr24).unwrap();
    for i in 0..5 {
        wr.write_frame(&synthetic_frame(16, 8, i)).unwrap();
    }
    wr.finish(FPS).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let frame = 8 + 16 * 8 * 3;
    let cut = dir.path().join("cut.avi");
    std::fs::write(&cut, &bytes[..224 + 3 * frame + 40]).unwrap();
    let mut src = open(&cut).unwrap();
    assert_eq!(src.info().frame_count, Some(4));
    for i in 0..3 {
        assert_eq!(src.next_frame().unwrap().unwrap().index, i);
    }
    let e = src.next_frame().unwrap_err();
    assert!(
        matches!(e, VideoError::TruncatedFrame { index: 3, .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("frame 3 is incomplete"), "{e}");
}

#[test]
fn bad_avi_headers() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let p = d.join("huge.avi");
    std::fs::write(&p, minimal_avi(b"MJPG", 100_000, 70_000)).unwrap();
    let e = open(&p).err().unwrap();
    assert!(
        matches!(
            e,
            VideoError::Dimensions {
                width: 100_000,
                height: 70_000,
                ..
            }
        ),
        "{e:?}"
    );

    let mut bytes = minimal_avi(&[0; 4], 16, 16);
    // biBitCount 16: uncompressed but not a layout we read.
    let pos = bytes.windows(4).position(|w| w == b"strf").unwrap() + 8 + 14;
    bytes[pos..pos + 2].copy_from_slice(&16u16.to_le_bytes());
    let p = d.join("rgb16.avi");
    std::fs::write(&p, &bytes).unwrap();
    let e = open(&p).err().unwrap();
    assert!(matches!(e, VideoError::Unsupported { .. }), "{e:?}");
    assert!(
        e.to_string()
            .contains("uncompressed AVI with 16 bits per pixel"),
        "{e}"
    );

    let mut bytes = minimal_avi(b"MJPG", 16, 16);
    let pos = bytes.windows(4).position(|w| w == b"vids").unwrap();
    bytes[pos..pos + 4].copy_from_slice(b"auds");
    let p = d.join("audio.avi");
    std::fs::write(&p, &bytes).unwrap();
    let e = open(&p).err().unwrap();
    assert!(matches!(e, VideoError::NoVideoTrack { .. }), "{e:?}");
    assert!(
        e.to_string().contains("1 AVI streams, none of them video"),
        "{e}"
    );

    let full = minimal_avi(b"MJPG", 16, 16);
    let p = d.join("short.avi");
    std::fs::write(&p, &full[..60]).unwrap();
    let e = open(&p).err().unwrap();
    assert!(matches!(e, VideoError::Truncated { .. }), "{e:?}");
    assert!(e.to_string().contains("AVI header list (hdrl)"), "{e}");
}

#[test]
fn interleaved_audio_chunks_are_skipped() {
    let Some(ff) = ffmpeg_or_skip("AVI with audio") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("av.avi");
    let st = std::process::Command::new(&ff)
        .args([
            "-v",
            "error",
            "-y",
            "-f",
            "lavfi",
            "-i",
            "testsrc2=size=96x64:rate=25",
        ])
        .args(["-f", "lavfi", "-i", "sine=frequency=440:sample_rate=48000"])
        .args(["-frames:v", "15", "-t", "0.6", "-c:v", "mjpeg", "-q:v", "3"])
        .args(["-c:a", "pcm_s16le", "-map", "0:v", "-map", "1:a"])
        .arg(&p)
        .status()
        .unwrap();
    assert!(st.success());
    let ours = read_all(&p);
    let theirs = ffmpeg_frames(&ff, &p, 96, 64);
    assert_eq!(ours.len(), theirs.len());
    assert_eq!(ours.len(), 15);
    for (i, (o, t)) in ours.iter().zip(&theirs).enumerate() {
        let l = luma_mean_abs_diff(o.as_bytes(), t);
        let d = mean_abs_diff(o.as_bytes(), t);
        // testsrc2's sharp colour edges at 4:2:0 are where a smooth chroma filter would show.
        assert!(l <= MJPEG_TOLERANCE, "frame {i}: luma diff {l}");
        assert!(d <= MJPEG_TOLERANCE, "frame {i}: rgb diff {d}");
    }
}

/// Writes testsrc2 frames as JPEG files with ffmpeg's MJPEG encoder at `pix_fmt`.
fn ffmpeg_jpegs(ff: &Path, dir: &Path, size: &str, pix_fmt: &str, n: u32) -> Vec<Vec<u8>> {
    let st = std::process::Command::new(ff)
        .args(["-v", "error", "-y", "-f", "lavfi", "-i"])
        .arg(format!("testsrc2=size={size}:rate=25"))
        .args(["-frames:v", &n.to_string(), "-c:v", "mjpeg", "-q:v", "3"])
        .args(["-pix_fmt", pix_fmt])
        .arg(dir.join(format!("{pix_fmt}_%03d.jpg")))
        .status()
        .unwrap();
    assert!(st.success());
    (1..=n)
        .map(|i| std::fs::read(dir.join(format!("{pix_fmt}_{i:03}.jpg"))).unwrap())
        .collect()
}

#[test]
fn mjpeg_422_and_444_match_ffmpeg() {
    let Some(ff) = ffmpeg_or_skip("MJPEG 4:2:2/4:4:4 vs ffmpeg") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    // Not whole MCUs (ffmpeg's encoder rounds odd sizes down to even at these formats).
    let (w, h) = (98u32, 62u32);
    // ffmpeg writes 4:2:2 as luma 2x2 / chroma 1x2 sampling factors: the ratio must count.
    for pix_fmt in ["yuvj422p", "yuvj444p"] {
        let frames = ffmpeg_jpegs(&ff, dir.path(), &format!("{w}x{h}"), pix_fmt, 4);
        let path = dir.path().join(format!("{pix_fmt}.avi"));
        let mut wr = AviWriter::new(&path, w, h, FPS, AviCodec::Mjpeg).unwrap();
        for f in &frames {
            wr.write_chunk(f).unwrap();
        }
        wr.finish(FPS).unwrap();
        let ours = read_all(&path);
        let theirs = ffmpeg_frames(&ff, &path, w, h);
        assert_eq!((ours.len(), theirs.len()), (4, 4), "{pix_fmt}");
        for (i, (o, t)) in ours.iter().zip(&theirs).enumerate() {
            let d = mean_abs_diff(o.as_bytes(), t);
            assert!(d <= MJPEG_TOLERANCE, "{pix_fmt} frame {i}: rgb diff {d}");
        }
    }
}

#[test]
fn truncated_mjpeg_frame_keeps_the_rows_that_arrived() {
    let Some(ff) = ffmpeg_or_skip("truncated MJPEG vs ffmpeg") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (160u32, 128u32);
    let mut frames = ffmpeg_jpegs(&ff, dir.path(), "160x128", "yuvj420p", 3);
    // Frame 1 loses the last 40 % of its bytes (scan data and EOI), as a dropped USB packet.
    let keep = frames[1].len() * 6 / 10;
    frames[1].truncate(keep);
    let path = dir.path().join("cut.avi");
    let mut wr = AviWriter::new(&path, w, h, FPS, AviCodec::Mjpeg).unwrap();
    for f in &frames {
        wr.write_chunk(f).unwrap();
    }
    wr.finish(FPS).unwrap();
    let ours = read_all(&path);
    let theirs = ffmpeg_frames(&ff, &path, w, h);
    assert_eq!((ours.len(), theirs.len()), (3, 3));
    // The rows that arrived agree with ffmpeg. Below the cut the two differ by design:
    // ffmpeg goes on decoding zero bits, monocap leaves zero samples (green).
    let row = (w * 3) as usize;
    let (o, t) = (ours[1].as_bytes(), &theirs[1]);
    let row_diffs: Vec<f64> = (0..h as usize)
        .map(|y| mean_abs_diff(&o[y * row..][..row], &t[y * row..][..row]))
        .collect();
    let agreeing = row_diffs
        .iter()
        .take_while(|&&d| d <= MJPEG_TOLERANCE)
        .count();
    assert!(
        agreeing >= h as usize / 4,
        "only {agreeing} leading rows agree with ffmpeg: {row_diffs:?}"
    );
    for i in [0, 2] {
        let d = mean_abs_diff(ours[i].as_bytes(), &theirs[i]);
        assert!(d <= MJPEG_TOLERANCE, "whole frame {i}: {d}");
    }
}
