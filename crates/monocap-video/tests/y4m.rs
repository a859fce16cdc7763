//! Y4M: hand-built files checked against the BT.601 formula, every colour space, writer round
//! trips compared with ffmpeg's decode, seeking, and bad input.

mod common;

use common::*;
use monocap_video::{
    Chroma, FrameSource, OpenOptions, Rational, VideoError, Y4mReader, Y4mWriter, open, open_with,
};
use std::path::Path;

/// Builds a Y4M file by hand: `frames` frames whose planes come from `plane_fn(frame, plane, i)`.
fn handmade(
    path: &Path,
    w: u32,
    h: u32,
    tag: &str,
    extra: &str,
    frames: u32,
    (cw, ch): (u32, u32),
) -> Vec<Vec<[u8; 3]>> {
    let mut bytes = format!("YUV4MPEG2 W{w} H{h} F25:1 Ip A1:1 C{tag}{extra}\n").into_bytes();
    let mut planes_all = Vec::new();
    for f in 0..frames {
        bytes.extend_from_slice(b"FRAME\n");
        let y: Vec<u8> = (0..w * h)
            .map(|i| (16 + (i * 3 + f * 11) % 220) as u8)
            .collect();
        let u: Vec<u8> = (0..cw * ch)
            .map(|i| (40 + (i * 5 + f) % 180) as u8)
            .collect();
        let v: Vec<u8> = (0..cw * ch)
            .map(|i| (200 - (i * 7 + f) % 170) as u8)
            .collect();
        bytes.extend_from_slice(&y);
        if tag != "mono" {
            bytes.extend_from_slice(&u);
            bytes.extend_from_slice(&v);
        }
        if tag == "444alpha" {
            bytes.extend(std::iter::repeat_n(255u8, (w * h) as usize));
        }
        planes_all.push((y, u, v));
    }
    std::fs::write(path, &bytes).unwrap();
    // Expected RGB: each pixel's chroma interpolated linearly between the samples where the
    // tag sites them (the yuv4mpeg definition): 420jpeg (and plain 420) midway between the two
    // pixels each sample covers, so 3/4 of the own sample and 1/4 of the next nearest;
    // 420mpeg2 on the left pixel across (midway down), 420paldv on the top-left one, 422 on
    // the left one: a pixel on a sample takes it, the pixel between two takes both halves.
    let (sx, sy) = (w.div_ceil(cw.max(1)), h.div_ceil(ch.max(1)));
    let (cosited_x, cosited_y) = match tag {
        "420mpeg2" | "422" => (true, false),
        "420paldv" => (true, true),
        _ => (false, false),
    };
    let taps = |p: u32, s: u32, n: u32, cosited: bool| -> [(u32, f64); 2] {
        if s == 1 {
            return [(p, 1.0), (p, 0.0)];
        }
        let j = (p / 2).min(n - 1);
        if cosited {
            return if p.is_multiple_of(2) {
                [(j, 1.0), (j, 0.0)]
            } else {
                [(j, 0.5), ((j + 1).min(n - 1), 0.5)]
            };
        }
        let other = if p.is_multiple_of(2) {
            j.saturating_sub(1)
        } else {
            (j + 1).min(n - 1)
        };
        [(j, 0.75), (other, 0.25)]
    };
    let interp = |c: &[u8], xx: u32, yy: u32| -> u8 {
        let mut acc = 0.0;
        for (j, wx) in taps(xx, sx, cw, cosited_x) {
            for (i, wy) in taps(yy, sy, ch, cosited_y) {
                acc += wx * wy * f64::from(c[(i * cw + j) as usize]);
            }
        }
        acc.round() as u8
    };
    planes_all
        .iter()
        .map(|(y, u, v)| {
            let mut px = Vec::new();
            for yy in 0..h {
                for xx in 0..w {
                    let yv = y[(yy * w + xx) as usize];
                    let full = extra.contains("FULL");
                    if tag == "mono" {
                        px.push(bt601(yv, 128, 128, full));
                    } else {
                        px.push(bt601(yv, interp(u, xx, yy), interp(v, xx, yy), full));
                    }
                }
            }
            px
        })
        .collect()
}

/// Largest per-channel difference allowed between the decoder and the float formula:
/// fixed-point conversion rounds differently by a level or two.
const FORMULA_TOLERANCE: u8 = 2;

#[test]
fn every_colour_space_matches_the_bt601_formula() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (16u32, 8u32);
    let cases: &[(&str, &str, (u32, u32))] = &[
        ("420jpeg", "", (8, 4)),
        ("420mpeg2", "", (8, 4)),
        ("420paldv", "", (8, 4)),
        ("420", "", (8, 4)),
        ("422", "", (8, 8)),
        ("444", "", (16, 8)),
        ("444alpha", "", (16, 8)),
        ("mono", "", (0, 0)),
        ("444", " XCOLORRANGE=FULL", (16, 8)),
        ("420jpeg", " XCOLORRANGE=FULL", (8, 4)),
    ];
    for (tag, extra, cdims) in cases {
        let path = dir.path().join(format!("c_{tag}{}.y4m", extra.len()));
        let expected = handmade(&path, w, h, tag, extra, 3, *cdims);
        let mut src = open(&path).unwrap();
        assert_eq!(src.info().frame_count, Some(3), "{tag}");
        assert_eq!(src.info().fps, Rational::new(25, 1));
        for (f, exp) in expected.iter().enumerate() {
            let frame = src.next_frame().unwrap().unwrap();
            assert_eq!(frame.index, f as u64);
            assert!((frame.time_s - f as f64 / 25.0).abs() < 1e-12);
            let got = frame.image.as_bytes();
            let mut worst = 0u8;
            for (i, e) in exp.iter().enumerate() {
                for c in 0..3 {
                    worst = worst.max(got[i * 3 + c].abs_diff(e[c]));
                }
            }
            assert!(
                worst <= FORMULA_TOLERANCE,
                "{tag}{extra} frame {f}: worst diff {worst}"
            );
            // The luma plane is handed over untouched.
            let luma = frame.luma.as_ref().unwrap();
            let y: Vec<u8> = (0..w * h)
                .map(|i| (16 + (i * 3 + f as u32 * 11) % 220) as u8)
                .collect();
            assert_eq!(luma.as_bytes(), &y[..], "{tag}");
        }
        assert!(src.next_frame().unwrap().is_none());
    }
}

#[test]
fn odd_sizes_are_read() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("odd.y4m");
    let expected = handmade(&path, 7, 5, "420jpeg", "", 2, (4, 3));
    let mut src = open(&path).unwrap();
    let frame = src.next_frame().unwrap().unwrap();
    assert_eq!((frame.image.width(), frame.image.height()), (7, 5));
    let got = frame.image.as_bytes();
    for (i, e) in expected[0].iter().enumerate() {
        for c in 0..3 {
            assert!(
                got[i * 3 + c].abs_diff(e[c]) <= FORMULA_TOLERANCE,
                "pixel {i}"
            );
        }
    }
}

#[test]
fn writer_round_trip_and_ffmpeg_agreement() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (64u32, 48u32);
    for chroma in [Chroma::C420, Chroma::C444, Chroma::C422] {
        let path = dir.path().join(format!("rt_{chroma:?}.y4m"));
        let mut wr =
            Y4mWriter::with_chroma(&path, w, h, Rational::new(30000, 1001), chroma).unwrap();
        let frames: Vec<_> = (0..6).map(|i| synthetic_frame(w, h, i)).collect();
        for f in &frames {
            wr.write_frame(f).unwrap();
        }
        assert!(!path.exists(), "file must not appear before finish");
        assert_eq!(wr.finish().unwrap(), 6);
        let mut src = open(&path).unwrap();
        assert_eq!(src.info().fps, Rational::new(30000, 1001));
        let mut ours = Vec::new();
        while let Some(f) = src.next_frame().unwrap() {
            ours.push(f.image.into_vec());
        }
        assert_eq!(ours.len(), 6);
        for (i, (o, f)) in ours.iter().zip(&frames).enumerate() {
            // Lossy only through chroma subsampling and 8-bit YUV rounding.
            let d = mean_abs_diff(o, f.as_bytes());
            let limit = if chroma == Chroma::C444 { 1.0 } else { 6.0 };
            assert!(
                d < limit,
                "{chroma:?} frame {i}: mean diff to the source {d}"
            );
        }
        if let Some(ff) = ffmpeg_or_skip("y4m writer vs ffmpeg") {
            let theirs = ffmpeg_frames(&ff, &path, w, h);
            assert_eq!(theirs.len(), ours.len(), "frame count vs ffmpeg");
            for (i, (o, t)) in ours.iter().zip(&theirs).enumerate() {
                let d = mean_abs_diff(o, t);
                assert!(d <= 2.0, "{chroma:?} frame {i}: mean diff to ffmpeg {d}");
            }
        }
    }
}

#[test]
fn seek_returns_the_same_frame_as_streaming() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("seek.y4m");
    let mut wr = Y4mWriter::new(&path, 32, 16, Rational::new(25, 1)).unwrap();
    for i in 0..10 {
        wr.write_frame(&synthetic_frame(32, 16, i)).unwrap();
    }
    wr.finish().unwrap();
    let mut src = Y4mReader::open(&path).unwrap();
    let mut all = Vec::new();
    while let Some(f) = src.next_frame().unwrap() {
        all.push(f.image);
    }
    src.seek(7).unwrap();
    let f = src.next_frame().unwrap().unwrap();
    assert_eq!(f.index, 7);
    assert_eq!(f.image, all[7]);
    src.seek(2).unwrap();
    assert_eq!(src.next_frame().unwrap().unwrap().image, all[2]);
    src.seek(10).unwrap();
    assert!(src.next_frame().unwrap().is_none());
    let e = src.seek(11).unwrap_err();
    assert!(
        matches!(
            e,
            VideoError::SeekOutOfRange {
                index: 11,
                count: 10,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn frames_decoded_into_given_back_images_are_the_same_frames() {
    // The decoder thread converts into images the consumer gave back (no allocation, no
    // band copy); the frames must not change, whatever was in the image before, and an image
    // of the wrong size is simply not used.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("recycle.y4m");
    // Odd and taller than a conversion band (32 rows), so the band path and the in-place one
    // differ in how they walk the picture.
    let (w, h) = (35, 67);
    let mut wr = Y4mWriter::new(&path, w, h, Rational::new(25, 1)).unwrap();
    for i in 0..10 {
        wr.write_frame(&synthetic_frame(w, h, i)).unwrap();
    }
    wr.finish().unwrap();
    let mut plain = Y4mReader::open(&path).unwrap();
    let mut all = Vec::new();
    while let Some(f) = plain.next_frame().unwrap() {
        all.push(f.image);
    }
    // Directly: a given-back image is filled in place.
    let mut src = Y4mReader::open(&path).unwrap();
    let mut old = monocap_core::RgbImage::new(w, h).unwrap();
    old.fill([1, 2, 3]);
    let ptr = old.as_bytes().as_ptr();
    let f = src.next_frame_reusing(Some(old)).unwrap().unwrap();
    assert_eq!(f.image, all[0]);
    assert_eq!(
        f.image.as_bytes().as_ptr(),
        ptr,
        "the given image was not reused"
    );
    let wrong = monocap_core::RgbImage::new(8, 8).unwrap();
    assert_eq!(
        src.next_frame_reusing(Some(wrong)).unwrap().unwrap().image,
        all[1]
    );
    // Through the decoder thread, every image handed back as soon as it is seen: later frames
    // arrive in images given back. A given-back image is never freed (it waits in the channel
    // or is reused), so an address seen again is a reuse, not freed memory handed out anew.
    let th = monocap_video::spawn_decoder(Box::new(Y4mReader::open(&path).unwrap()), 1);
    let back = th.recycler();
    let (mut n, mut reused) = (0, 0);
    let mut given: Vec<*const u8> = Vec::new();
    for f in th {
        let f = f.unwrap();
        assert_eq!(f.image, all[f.index as usize], "frame {}", f.index);
        n += 1;
        let p = f.image.as_bytes().as_ptr();
        if given.contains(&p) {
            reused += 1;
        }
        given.push(p);
        back.give(f.image);
    }
    assert_eq!(n, all.len());
    assert!(reused > 0, "no frame arrived in a given-back image");
}

#[test]
fn unfinished_writer_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("gone.y4m");
    {
        let mut wr = Y4mWriter::new(&path, 8, 8, Rational::new(25, 1)).unwrap();
        wr.write_frame(&synthetic_frame(8, 8, 0)).unwrap();
        assert!(dir.path().join("gone.y4m.partial").exists());
    }
    assert!(!path.exists());
    assert!(!dir.path().join("gone.y4m.partial").exists());
    let mut wr = Y4mWriter::new(&path, 8, 8, Rational::new(25, 1)).unwrap();
    let e = wr.write_frame(&synthetic_frame(9, 8, 0)).unwrap_err();
    assert!(e.to_string().contains("is 9x8, the file is 8x8"), "{e}");
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn truncated_file_delivers_earlier_frames_then_reports_the_index() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.y4m");
    let mut wr = Y4mWriter::new(&path, 16, 16, Rational::new(25, 1)).unwrap();
    for i in 0..5 {
        wr.write_frame(&synthetic_frame(16, 16, i)).unwrap();
    }
    wr.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let header = bytes.iter().position(|&b| b == b'\n').unwrap() + 1;
    let frame = 6 + 16 * 16 * 3 / 2;
    let cut = write(dir.path(), "cut.y4m", &bytes[..header + 3 * frame + 100]);
    let mut src = open(&cut).unwrap();
    for i in 0..3 {
        assert_eq!(src.next_frame().unwrap().unwrap().index, i);
    }
    let e = src.next_frame().unwrap_err();
    assert!(
        matches!(
            e,
            VideoError::TruncatedFrame {
                index: 3,
                got: 94,
                expected: 384,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .contains("frame 3 is incomplete (94 of 384 bytes)"),
        "{e}"
    );
    // Opening says so already (`inspect` without decoding prints it), and counts the frame.
    let src = open(&cut).unwrap();
    assert_eq!(src.info().frame_count, Some(4));
    assert!(
        src.info()
            .notes
            .iter()
            .any(|n| n.contains("frame 3 is incomplete (the file ends 94 of its 384 bytes in)")),
        "{:?}",
        src.info().notes
    );
    assert!(open(&path).unwrap().info().notes.is_empty());
}

#[test]
fn frame_headers_of_different_lengths_are_counted_and_seeked_exactly() {
    // Per-frame parameters make some FRAME lines longer: the count computed from the first
    // header's length had a frame that did not exist, and seeking landed mid-frame.
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (4u32, 2u32);
    let mut bytes = format!("YUV4MPEG2 W{w} H{h} F25:1 C444\n").into_bytes();
    for f in 0..6u8 {
        let head: &[u8] = if f % 2 == 1 {
            b"FRAME Ip XYSCSS=444\n"
        } else {
            b"FRAME\n"
        };
        bytes.extend_from_slice(head);
        bytes.extend(std::iter::repeat_n(16 + 30 * f, (w * h) as usize));
        bytes.extend(std::iter::repeat_n(128, 2 * (w * h) as usize));
    }
    let path = write(dir.path(), "v.y4m", &bytes);
    let mut src = open(&path).unwrap();
    assert_eq!(src.info().frame_count, Some(6));
    assert!(src.info().notes.is_empty(), "{:?}", src.info().notes);
    let level = |f: monocap_video::Frame| f.image.as_bytes()[0];
    let streamed: Vec<u8> = std::iter::from_fn(|| src.next_frame().unwrap())
        .map(level)
        .collect();
    assert_eq!(streamed.len(), 6);
    for i in [5u64, 0, 3, 4] {
        src.seek(i).unwrap();
        let f = src.next_frame().unwrap().unwrap();
        assert_eq!((f.index, level(f)), (i, streamed[i as usize]));
    }
    src.seek(6).unwrap();
    assert!(src.next_frame().unwrap().is_none());
}

#[test]
fn an_interlaced_frame_is_rebuilt_from_its_first_field() {
    // Woven fields of a moving marker: the first field has it at the left, the second at the
    // right. Read, every row shows the first field's picture.
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (8u32, 6u32);
    for (tag, first_row) in [("It", 0u32), ("Ib", 1)] {
        let mut bytes = format!("YUV4MPEG2 W{w} H{h} F25:1 {tag} C444\n").into_bytes();
        bytes.extend_from_slice(b"FRAME\n");
        for y in 0..h {
            let first = y % 2 == first_row;
            for x in 0..w {
                let bright = if first { x < 2 } else { x >= 6 };
                bytes.push(if bright { 235 } else { 16 });
            }
        }
        bytes.extend(std::iter::repeat_n(128, 2 * (w * h) as usize));
        let path = write(dir.path(), &format!("{tag}.y4m"), &bytes);
        let mut src = open(&path).unwrap();
        let notes = src.info().notes.join("; ");
        assert!(notes.contains("interlaced"), "{tag}: {notes}");
        let f = src.next_frame().unwrap().unwrap();
        let luma = f.luma.unwrap();
        for y in 0..h as usize {
            let row: Vec<u8> = (0..w as usize)
                .map(|x| f.image.as_bytes()[(y * w as usize + x) * 3])
                .collect();
            assert!(row[0] > 200 && row[1] > 200, "{tag} row {y}: {row:?}");
            assert!(row[6] < 40 && row[7] < 40, "{tag} row {y}: {row:?}");
            assert!(luma.as_bytes()[y * w as usize] > 200, "{tag} row {y}");
        }
    }
}

/// One woven 8x6 frame under Y4M tag `tag`: even rows bright at the left, odd rows at the right.
fn woven_y4m(dir: &Path, tag: &str) -> std::path::PathBuf {
    let (w, h) = (8u32, 6u32);
    let mut bytes = format!("YUV4MPEG2 W{w} H{h} F25:1 {tag} C444\n").into_bytes();
    for _ in 0..2 {
        bytes.extend_from_slice(b"FRAME\n");
        for y in 0..h {
            for x in 0..w {
                let bright = if y % 2 == 0 { x < 2 } else { x >= 6 };
                bytes.push(if bright { 235 } else { 16 });
            }
        }
        bytes.extend(std::iter::repeat_n(128, 2 * (w * h) as usize));
    }
    write(dir, &format!("{tag}.y4m"), &bytes)
}

/// Per row of a frame: bright at the left (the even field's picture), at the right (the odd
/// field's), or neither.
fn row_sides(f: &monocap_video::Frame) -> String {
    let (w, h) = (f.image.width() as usize, f.image.height() as usize);
    let px = |x: usize, y: usize| f.image.as_bytes()[(y * w + x) * 3];
    (0..h)
        .map(|y| match (px(0, y) > 200, px(7, y) > 200) {
            (true, false) => 'L',
            (false, true) => 'R',
            _ => '?',
        })
        .collect()
}

#[test]
fn interlacing_and_the_frame_rate_are_read_as_asked() {
    use monocap_video::field::{FieldMode, FieldOrder};
    let dir = tempfile::tempdir().unwrap();
    let interlaced = woven_y4m(dir.path(), "It");
    let flagged_progressive = woven_y4m(dir.path(), "Ip");
    let with = |fields: FieldMode, fps: Option<Rational>| OpenOptions {
        fields,
        fps,
        ..OpenOptions::default()
    };
    for (path, fields, rows, note) in [
        (
            &interlaced,
            FieldMode::Auto,
            "LLLLLL",
            "each frame is rebuilt",
        ),
        (
            &interlaced,
            FieldMode::Progressive,
            "LRLRLR",
            "flagged interlaced (top field first) but read as progressive, as asked",
        ),
        (&flagged_progressive, FieldMode::Auto, "LRLRLR", ""),
        (
            &flagged_progressive,
            FieldMode::First(FieldOrder::TopFirst),
            "LLLLLL",
            "as asked (the file is flagged progressive or not at all)",
        ),
        (
            &interlaced,
            FieldMode::First(FieldOrder::BottomFirst),
            "RRRRRR",
            "bottom field first): each frame is rebuilt",
        ),
    ] {
        let mut src = open_with(path, &with(fields, None)).unwrap();
        let notes = src.info().notes.join("; ");
        let f = src.next_frame().unwrap().unwrap();
        assert_eq!(row_sides(&f), rows, "{fields:?} on {}", path.display());
        assert!(notes.contains(note), "{fields:?}: {notes}");
        assert_eq!(note.is_empty(), notes.is_empty(), "{fields:?}: {notes}");
        // The luma plane is rebuilt with the picture.
        let luma = f.luma.unwrap();
        assert_eq!(
            luma.as_bytes()[8] > 200,
            rows.as_bytes()[1] == b'L',
            "{fields:?}"
        );
    }

    // Another frame rate: the times follow it, seeking too.
    let mut src = open_with(
        &flagged_progressive,
        &with(FieldMode::Auto, Some(Rational::new(50, 1))),
    )
    .unwrap();
    assert_eq!(src.info().fps, Rational::new(50, 1));
    assert!(
        src.info()
            .notes
            .join("; ")
            .contains("read at 50 fps, as asked (the file says 25 fps)"),
        "{:?}",
        src.info().notes
    );
    src.seek(1).unwrap();
    let f = src.next_frame().unwrap().unwrap();
    assert_eq!((f.index, f.time_s), (1, 0.02));
    // The file's own rate, asked for (in any terms), says nothing.
    for same in [Rational::new(25, 1), Rational::new(50, 2)] {
        let src = open_with(&flagged_progressive, &with(FieldMode::Auto, Some(same))).unwrap();
        assert!(src.info().notes.is_empty(), "{:?}", src.info().notes);
    }
    // A rate of nothing is refused, naming the file.
    let e = open_with(
        &flagged_progressive,
        &with(FieldMode::Auto, Some(Rational::new(0, 1))),
    )
    .err()
    .unwrap();
    let msg = e.to_string();
    assert!(
        msg.contains("Ip.y4m") && msg.contains("a frame rate of 0 fps"),
        "{msg}"
    );
}

#[test]
fn corrupt_frame_marker_mid_stream_reports_its_index() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.y4m");
    let mut wr = Y4mWriter::new(&path, 16, 16, Rational::new(25, 1)).unwrap();
    for i in 0..4 {
        wr.write_frame(&synthetic_frame(16, 16, i)).unwrap();
    }
    wr.finish().unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    let header = bytes.iter().position(|&b| b == b'\n').unwrap() + 1;
    let frame = 6 + 16 * 16 * 3 / 2;
    bytes[header + 2 * frame..header + 2 * frame + 5].copy_from_slice(b"XXXXX");
    let bad = write(dir.path(), "bad.y4m", &bytes);
    let mut src = open(&bad).unwrap();
    assert_eq!(src.next_frame().unwrap().unwrap().index, 0);
    assert_eq!(src.next_frame().unwrap().unwrap().index, 1);
    let e = src.next_frame().unwrap_err();
    assert!(
        matches!(e, VideoError::CorruptFrame { index: 2, .. }),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .contains("frame 2 is corrupt: expected a FRAME header"),
        "{e}"
    );
}

#[test]
fn bad_headers_give_exact_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let no_ffmpeg = OpenOptions {
        ffmpeg: monocap_video::FfmpegLocation::Disabled,
        ..Default::default()
    };

    let p = write(
        d,
        "huge.y4m",
        b"YUV4MPEG2 W100000 H100000 F25:1 C420jpeg\nFRAME\n",
    );
    let e = open(&p).err().unwrap();
    assert!(
        matches!(
            e,
            VideoError::Dimensions {
                width: 100_000,
                height: 100_000,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .contains("frame size 100000x100000 is not usable"),
        "{e}"
    );

    let p = write(d, "zero.y4m", b"YUV4MPEG2 W0 H10 F25:1\n");
    assert!(matches!(
        open(&p).err().unwrap(),
        VideoError::Dimensions { width: 0, .. }
    ));

    let p = write(d, "p10.y4m", b"YUV4MPEG2 W16 H16 F25:1 C420p10\nFRAME\n");
    let e = open(&p).err().unwrap();
    assert!(matches!(e, VideoError::Unsupported { .. }), "{e:?}");
    assert!(e.to_string().contains("Y4M colour space C420p10"), "{e}");

    let p = write(d, "now.y4m", b"YUV4MPEG2 H16 F25:1\n");
    let e = open(&p).err().unwrap();
    assert!(matches!(e, VideoError::BadHeader { .. }), "{e:?}");
    assert!(
        e.to_string().contains("missing W (width) or H (height)"),
        "{e}"
    );

    let p = write(d, "rate.y4m", b"YUV4MPEG2 W16 H16 F25:0\n");
    let e = open(&p).err().unwrap();
    assert!(
        e.to_string().contains("frame rate 25:0 is not usable"),
        "{e}"
    );

    let p = write(d, "nonl.y4m", b"YUV4MPEG2 W16 H16 F25:1");
    let e = open(&p).err().unwrap();
    assert!(matches!(e, VideoError::Truncated { .. }), "{e:?}");
    assert!(
        e.to_string().contains("Y4M stream header (no newline)"),
        "{e}"
    );

    let p = write(d, "empty.y4m", b"");
    let e = open(&p).err().unwrap();
    assert!(matches!(e, VideoError::Empty { .. }), "{e:?}");
    assert!(
        e.to_string().ends_with("the file is empty (0 bytes)"),
        "{e}"
    );

    // A header with no frames: zero frames, no error.
    let p = write(d, "noframes.y4m", b"YUV4MPEG2 W16 H16 F25:1\n");
    let mut src = open(&p).unwrap();
    assert!(src.next_frame().unwrap().is_none());

    // Text behind a video extension, with ffmpeg disabled and (if present) enabled.
    let p = write(d, "fake.mp4", b"hello, this is not a video at all\n");
    for opts in [no_ffmpeg.clone(), OpenOptions::default()] {
        let e = open_with(&p, &opts).err().unwrap();
        assert!(matches!(e, VideoError::UnknownFormat { .. }), "{e:?}");
        assert!(
            e.to_string()
                .contains("not a video or image file monocap recognises (first bytes: 68 65 6c 6c"),
            "{e}"
        );
    }
}
