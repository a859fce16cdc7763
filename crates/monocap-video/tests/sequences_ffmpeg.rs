//! Image sequences (folder, printf pattern, single still; PNG/JPEG/BMP/TIFF), the ffmpeg route
//! (MP4 H.264, MJPEG AVI, DV AVI written with FfmpegWriter, read back through ffmpeg), the
//! message when ffmpeg is absent, inspect, and the decoder thread.

mod common;

use common::*;
use monocap_video::{
    FfmpegFormat, FfmpegLocation, FfmpegWriter, OpenOptions, Rational, VideoError, Y4mWriter,
    decode_all, inspect, inspect_with, open, open_with, spawn_decoder,
};
use std::path::Path;

fn save(img: &monocap_core::RgbImage, path: &Path) {
    let buf =
        image::RgbImage::from_raw(img.width(), img.height(), img.as_bytes().to_vec()).unwrap();
    buf.save(path).unwrap();
}

#[test]
fn png_folder_in_natural_order_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let frames: Vec<_> = (0..12).map(|i| synthetic_frame(40, 30, i)).collect();
    for (i, f) in frames.iter().enumerate() {
        save(f, &dir.path().join(format!("shot{i}.png")));
    }
    std::fs::write(dir.path().join("notes.txt"), "ignored").unwrap();
    let mut src = open(dir.path()).unwrap();
    assert_eq!(src.info().frame_count, Some(12));
    assert_eq!(src.info().container, "image sequence");
    for (i, f) in frames.iter().enumerate() {
        let got = src.next_frame().unwrap().unwrap();
        assert_eq!(got.index, i as u64);
        assert_eq!(&got.image, f, "frame {i} (shot10 must come after shot9)");
    }
    assert!(src.next_frame().unwrap().is_none());
    src.seek(4).unwrap();
    assert_eq!(src.next_frame().unwrap().unwrap().image, frames[4]);
}

#[test]
fn printf_pattern_bmp_tiff_and_jpeg() {
    let dir = tempfile::tempdir().unwrap();
    let frames: Vec<_> = (0..5).map(|i| synthetic_frame(24, 16, i)).collect();
    for ext in ["bmp", "tiff", "png"] {
        for (i, f) in frames.iter().enumerate() {
            save(f, &dir.path().join(format!("f_{:05}.{ext}", i + 1)));
        }
        let pattern = dir.path().join(format!("f_%05d.{ext}"));
        let mut src = open(&pattern).unwrap();
        assert_eq!(src.info().frame_count, Some(5), "{ext}");
        for f in &frames {
            assert_eq!(
                &src.next_frame().unwrap().unwrap().image,
                f,
                "{ext} is lossless"
            );
        }
    }
    // JPEG is lossy: close to its source, and to ffmpeg's decode of the file where present.
    let jp = dir.path().join("one.jpg");
    save(&frames[2], &jp);
    let mut src = open(&jp).unwrap();
    assert_eq!(src.info().container, "still image");
    let got = src.next_frame().unwrap().unwrap();
    assert!(mean_abs_diff(got.image.as_bytes(), frames[2].as_bytes()) < 8.0);
    if let Some(ff) = ffmpeg_or_skip("JPEG still vs ffmpeg") {
        let theirs = ffmpeg_frames(&ff, &jp, 24, 16);
        let d = mean_abs_diff(got.image.as_bytes(), &theirs[0]);
        assert!(d <= JPEG_TOLERANCE, "JPEG still vs ffmpeg: {d}");
    }
    assert!(src.next_frame().unwrap().is_none());
}

/// Mean absolute difference to ffmpeg's decode allowed for JPEG files (levels per channel):
/// ffmpeg's planes through monocap's chroma filter, as the reader's (`ffmpeg_frames`); another
/// still decoder's filter gives 5-7 on the test pattern at 4:2:0.
const JPEG_TOLERANCE: f64 = 2.0;

#[test]
fn jpeg_sequence_from_ffmpeg_matches_ffmpeg() {
    let Some(ff) = ffmpeg_or_skip("JPEG sequence vs ffmpeg") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (96u32, 64u32);
    let pattern = dir.path().join("shot_%03d.jpg");
    for (start, pix_fmt) in [(1, "yuvj420p"), (5, "yuvj422p")] {
        let st = std::process::Command::new(&ff)
            .args(["-v", "error", "-y", "-f", "lavfi", "-i"])
            .arg(format!("testsrc2=size={w}x{h}:rate=25"))
            .args(["-frames:v", "4", "-c:v", "mjpeg", "-q:v", "3"])
            .args(["-pix_fmt", pix_fmt])
            .args(["-start_number", &start.to_string()])
            .arg(&pattern)
            .status()
            .unwrap();
        assert!(st.success());
    }
    // File by file: ffmpeg hands a sequence over in its first file's subsampling.
    let theirs: Vec<Vec<u8>> = (1..=8)
        .flat_map(|i| ffmpeg_frames(&ff, &dir.path().join(format!("shot_{i:03}.jpg")), w, h))
        .collect();
    assert_eq!(theirs.len(), 8);
    let mut src = open(&pattern).unwrap();
    assert_eq!(src.info().frame_count, Some(8));
    for (i, t) in theirs.iter().enumerate() {
        let f = src.next_frame().unwrap().unwrap();
        let d = mean_abs_diff(f.image.as_bytes(), t);
        assert!(d <= JPEG_TOLERANCE, "frame {i}: mean diff to ffmpeg {d}");
    }
}

#[test]
fn sequence_errors() {
    let dir = tempfile::tempdir().unwrap();
    let e = open(dir.path().join("none_%04d.png")).err().unwrap();
    assert!(matches!(e, VideoError::NoImages { .. }), "{e:?}");
    assert!(
        e.to_string()
            .contains("no image files found (no file matches the pattern"),
        "{e}"
    );
    let e = open(dir.path()).err().unwrap();
    assert!(e.to_string().contains("the folder has no .png/.jpg"), "{e}");
    save(&synthetic_frame(20, 10, 0), &dir.path().join("a1.png"));
    save(&synthetic_frame(21, 10, 0), &dir.path().join("a2.png"));
    std::fs::write(dir.path().join("a3.png"), b"\x89PNG\r\n\x1a\n garbage").unwrap();
    let mut src = open(dir.path()).unwrap();
    src.next_frame().unwrap().unwrap();
    let e = src.next_frame().unwrap_err();
    assert!(
        matches!(e, VideoError::CorruptFrame { index: 1, .. }),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .contains("image is 21x10, the sequence started at 20x10"),
        "{e}"
    );
    let e = src.next_frame().unwrap_err();
    assert!(
        matches!(e, VideoError::CorruptFrame { index: 1, .. }),
        "{e:?}"
    );
    src.seek(2).unwrap();
    let e = src.next_frame().unwrap_err();
    assert!(
        matches!(e, VideoError::CorruptFrame { index: 2, .. }),
        "{e:?}"
    );
}

fn write_ffmpeg(
    path: &Path,
    w: u32,
    h: u32,
    n: u32,
    fmt: FfmpegFormat,
) -> Vec<monocap_core::RgbImage> {
    let frames: Vec<_> = (0..n).map(|i| synthetic_frame(w, h, i)).collect();
    let mut wr = FfmpegWriter::new(path, w, h, Rational::new(25, 1), fmt).unwrap();
    for f in &frames {
        wr.write_frame(f).unwrap();
    }
    assert_eq!(wr.finish().unwrap(), u64::from(n));
    frames
}

#[test]
fn ffmpeg_route_reads_mp4_mjpeg_and_dv() {
    let Some(ff) = ffmpeg_or_skip("ffmpeg route") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("h264.mp4", 64, 48, FfmpegFormat::H264Mp4 { crf: 18 }),
        ("mjpeg.avi", 64, 48, FfmpegFormat::MjpegAvi { quality: 2 }),
        ("dv.avi", 720, 576, FfmpegFormat::DvAvi),
    ];
    for (name, w, h, fmt) in cases {
        let path = dir.path().join(name);
        let src_frames = write_ffmpeg(&path, w, h, 10, fmt);
        let opts = OpenOptions {
            prefer_ffmpeg: true,
            ..Default::default()
        };
        let mut src = open_with(&path, &opts).unwrap();
        assert_eq!((src.info().width, src.info().height), (w, h), "{name}");
        assert_eq!(src.info().fps, Rational::new(25, 1), "{name}");
        let theirs = ffmpeg_frames(&ff, &path, w, h);
        let mut n = 0;
        while let Some(f) = src.next_frame().unwrap() {
            let i = f.index as usize;
            assert_eq!(f.image.as_bytes(), &theirs[i][..], "{name} frame {i}");
            // And the content really is the frame that was written at that index.
            let d = mean_abs_diff(f.image.as_bytes(), src_frames[i].as_bytes());
            assert!(d < 12.0, "{name} frame {i} differs from its source by {d}");
            n += 1;
        }
        assert_eq!(n, 10, "{name}");
        for target in [6u64, 2, 9, 3, 5, 0] {
            src.seek(target).unwrap();
            let f = src.next_frame().unwrap().unwrap();
            assert_eq!(
                (f.index, f.image.as_bytes()),
                (target, &theirs[target as usize][..]),
                "{name} seek to {target}"
            );
        }
        src.seek(10).unwrap();
        assert!(
            src.next_frame().unwrap().is_none(),
            "{name}: seek to the end"
        );
    }
}

#[test]
fn without_ffmpeg_the_error_names_the_format() {
    let dir = tempfile::tempdir().unwrap();
    let no_ffmpeg = OpenOptions {
        ffmpeg: FfmpegLocation::Disabled,
        ..Default::default()
    };
    // A minimal AVI header claiming DV video: the error must name it without ffmpeg.
    let avi = minimal_avi(b"dvsd", 720, 576);
    let p = dir.path().join("camcorder.avi");
    std::fs::write(&p, &avi).unwrap();
    let e = open_with(&p, &no_ffmpeg).err().unwrap();
    assert!(matches!(e, VideoError::NeedsFfmpeg { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(msg.contains("found AVI with DV video (dvsd)"), "{msg}");
    assert!(
        msg.contains("installing ffmpeg (e.g. `apt-get install ffmpeg`) enables it"),
        "{msg}"
    );

    let p = dir.path().join("clip.mkv");
    std::fs::write(&p, [0x1A, 0x45, 0xDF, 0xA3, 0x9f, 0x42, 0x86, 0x81]).unwrap();
    let e = open_with(&p, &no_ffmpeg).err().unwrap();
    assert!(e.to_string().contains("found Matroska/WebM"), "{e}");
}

#[test]
fn ffmpeg_errors_are_surfaced() {
    let Some(_ff) = ffmpeg_or_skip("ffmpeg errors") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("h.mp4");
    write_ffmpeg(&path, 64, 48, 10, FfmpegFormat::H264Mp4 { crf: 23 });
    let bytes = std::fs::read(&path).unwrap();
    // Keep the container signature, lose most of the file: ffprobe / ffmpeg must fail loudly.
    let cut = dir.path().join("cut.mp4");
    std::fs::write(&cut, &bytes[..bytes.len().min(40)]).unwrap();
    let opts = OpenOptions {
        prefer_ffmpeg: true,
        ..Default::default()
    };
    let e = open_with(&cut, &opts).err().unwrap();
    assert!(
        matches!(
            e,
            VideoError::Ffmpeg { .. } | VideoError::NoVideoTrack { .. }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("cut.mp4"), "{e}");
    // DV refuses sizes PAL DV cannot hold, before ffmpeg runs.
    let e = FfmpegWriter::new(
        dir.path().join("x.avi"),
        640,
        480,
        Rational::new(25, 1),
        FfmpegFormat::DvAvi,
    )
    .err()
    .unwrap();
    assert!(
        e.to_string()
            .contains("PAL DV is 720x576 at 25 fps; got 640x480"),
        "{e}"
    );
}

#[test]
fn inspect_and_decode_all() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("i.y4m");
    let mut wr = Y4mWriter::new(&path, 32, 24, Rational::new(50, 2)).unwrap();
    for i in 0..50 {
        wr.write_frame(&synthetic_frame(32, 24, i)).unwrap();
    }
    wr.finish().unwrap();
    let r = inspect(&path).unwrap();
    assert_eq!((r.width, r.height, r.frame_count), (32, 24, Some(50)));
    assert_eq!(r.duration_s, Some(2.0));
    let text = r.to_string();
    assert!(text.contains("container:   Y4M"), "{text}");
    assert!(text.contains("size:        32x24"), "{text}");
    assert!(text.contains("duration:    2.000 s"), "{text}");
    assert!(text.contains("decoder:     built-in Y4M"), "{text}");
    let r = inspect_with(&path, &OpenOptions::default(), true).unwrap();
    assert_eq!(r.decoded.as_ref().unwrap().frames, 50);
    assert!(r.to_string().contains("decoded:     50 frames"));
    let mut src = open(&path).unwrap();
    let mut seen = Vec::new();
    let s = decode_all(src.as_mut(), |f| seen.push(f.index)).unwrap();
    assert_eq!(s.frames, 50);
    assert_eq!(seen, (0..50).collect::<Vec<_>>());
}

#[test]
fn decoder_thread_keeps_order_and_reports_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("q.y4m");
    let mut wr = Y4mWriter::new(&path, 16, 16, Rational::new(25, 1)).unwrap();
    for i in 0..30 {
        wr.write_frame(&synthetic_frame(16, 16, i)).unwrap();
    }
    wr.finish().unwrap();
    let mut direct = open(&path).unwrap();
    let th = spawn_decoder(open(&path).unwrap(), 4);
    assert_eq!(th.info().frame_count, Some(30));
    let mut n = 0;
    for f in th {
        let f = f.unwrap();
        let d = direct.next_frame().unwrap().unwrap();
        assert_eq!((f.index, &f.image), (d.index, &d.image));
        n += 1;
    }
    assert_eq!(n, 30);
    // Truncated: 10 good frames then the error, through the thread.
    let bytes = std::fs::read(&path).unwrap();
    let header = bytes.iter().position(|&b| b == b'\n').unwrap() + 1;
    let cut = dir.path().join("cut.y4m");
    std::fs::write(&cut, &bytes[..header + 10 * (6 + 384) + 50]).unwrap();
    let mut th = spawn_decoder(open(&cut).unwrap(), 2);
    for i in 0..10 {
        assert_eq!(th.next_frame().unwrap().unwrap().index, i);
    }
    let e = th.next_frame().unwrap_err();
    assert!(
        matches!(e, VideoError::TruncatedFrame { index: 10, .. }),
        "{e:?}"
    );
    assert!(th.next_frame().unwrap().is_none());
    // Dropping a thread mid-stream must not hang.
    let mut th = spawn_decoder(open(&path).unwrap(), 1);
    th.next_frame().unwrap();
    drop(th);
}

#[test]
fn matroska_through_ffmpeg_knows_its_frame_count() {
    let Some(ff) = ffmpeg_or_skip("mkv") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("clip.mkv");
    let st = std::process::Command::new(&ff)
        .args([
            "-v",
            "error",
            "-y",
            "-f",
            "lavfi",
            "-i",
            "testsrc2=size=64x48:rate=25",
        ])
        .args(["-frames:v", "17", "-c:v", "ffv1"])
        .arg(&p)
        .status()
        .unwrap();
    assert!(st.success());
    let mut src = open(&p).unwrap();
    assert!(
        src.info().decoder.starts_with("ffmpeg"),
        "{}",
        src.info().decoder
    );
    assert_eq!(src.info().frame_count, Some(17));
    let theirs = ffmpeg_frames(&ff, &p, 64, 48);
    let mut n = 0;
    while let Some(f) = src.next_frame().unwrap() {
        assert_eq!(f.image.as_bytes(), &theirs[n][..], "lossless FFV1: exact");
        n += 1;
    }
    assert_eq!(n, 17);
}
