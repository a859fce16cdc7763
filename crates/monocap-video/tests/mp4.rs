//! MP4/MOV with H.264 (High profile, CABAC, B-frames) and HEVC through the built-in decoders,
//! compared frame by frame with ffmpeg's decode; committed fixtures cover machines without
//! ffmpeg (reference checksums and means extracted with ffmpeg when they were made).

mod common;

use common::*;
use monocap_video::{OpenOptions, VideoError, open, open_with};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Mean absolute difference allowed against ffmpeg for lossy codecs (levels per channel).
const LOSSY_TOLERANCE: f64 = 2.0;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

/// Runs ffmpeg to make a clip from its test source; `None` (skip) without ffmpeg/encoder.
fn make_clip(
    ff: &Path,
    dir: &Path,
    name: &str,
    args: &[&str],
    size: &str,
    frames: u32,
) -> Option<PathBuf> {
    let out = dir.join(name);
    let st = Command::new(ff)
        .args(["-v", "error", "-y", "-f", "lavfi", "-i"])
        .arg(format!("testsrc2=size={size}:rate=25"))
        .args(["-frames:v", &frames.to_string()])
        .args(args)
        .arg(&out)
        .status()
        .ok()?;
    if !st.success() {
        eprintln!("SKIP {name}: ffmpeg could not encode it (encoder missing?)");
        return None;
    }
    Some(out)
}

/// 10-bit HEVC: monocap rounds samples to 8 bits before converting, ffmpeg converts from
/// 10 bits through its generic scaler (interpolated chroma), which differs by ~2.6 levels on
/// the test pattern's sharp edges.
const TEN_BIT_TOLERANCE: f64 = 3.0;

/// Decodes `path` with monocap and with ffmpeg, checking count, order and pixels.
fn compare_with_ffmpeg(ff: &Path, path: &Path, expect_decoder: &str) {
    compare_with_ffmpeg_tol(ff, path, expect_decoder, None)
}

fn compare_with_ffmpeg_tol(ff: &Path, path: &Path, expect_decoder: &str, tol: Option<f64>) {
    // MJPEG (the built-in AVI decoder) is held to this too: its planes go through the same
    // chroma filter as the reference's (`ffmpeg_frames`).
    let tolerance = tol.unwrap_or(LOSSY_TOLERANCE);
    let mut src = open(path).unwrap();
    let info = src.info().clone();
    assert!(
        info.decoder.contains(expect_decoder),
        "{}: decoder {}",
        path.display(),
        info.decoder
    );
    let theirs = ffmpeg_frames(ff, path, info.width, info.height);
    assert_eq!(
        info.frame_count,
        Some(theirs.len() as u64),
        "frame count vs ffmpeg"
    );
    let mut n = 0;
    while let Some(f) = src.next_frame().unwrap() {
        let i = f.index as usize;
        assert_eq!(i, n, "display order");
        let d = mean_abs_diff(f.image.as_bytes(), &theirs[i]);
        let l = luma_mean_abs_diff(f.image.as_bytes(), &theirs[i]);
        assert!(
            l <= LOSSY_TOLERANCE,
            "{} frame {i}: luma diff to ffmpeg {l}",
            path.display()
        );
        assert!(
            d <= tolerance,
            "{} frame {i}: mean diff to ffmpeg {d}",
            path.display()
        );
        // Order really matches: the neighbouring ffmpeg frames are further away.
        if i + 1 < theirs.len() {
            let dn = mean_abs_diff(f.image.as_bytes(), &theirs[i + 1]);
            assert!(
                dn > d,
                "frame {i} is closer to ffmpeg's frame {} ({dn} vs {d})",
                i + 1
            );
        }
        n += 1;
    }
    assert_eq!(n, theirs.len());
}

#[test]
fn h264_high_profile_b_frames_match_ffmpeg() {
    let Some(ff) = ffmpeg_or_skip("H.264 vs ffmpeg") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let Some(p) = make_clip(
        &ff,
        dir.path(),
        "high.mp4",
        &["-c:v", "libx264", "-pix_fmt", "yuv420p"],
        "320x240",
        40,
    ) else {
        return;
    };
    let probe = Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-show_entries",
            "stream=profile,has_b_frames",
            "-of",
            "default=nw=1",
        ])
        .arg(&p)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&probe.stdout);
    assert!(
        text.contains("profile=High") && !text.contains("has_b_frames=0"),
        "{text}"
    );
    compare_with_ffmpeg(&ff, &p, "rusty_h264");
}

#[test]
fn h264_mov_faststart_and_fragmented_match_ffmpeg() {
    let Some(ff) = ffmpeg_or_skip("H.264 containers") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let x264 = ["-c:v", "libx264", "-pix_fmt", "yuv420p"];
    let variants: [(&str, &[&str]); 3] = [
        ("clip.mov", &[]),
        ("fast.mp4", &["-movflags", "+faststart"]),
        (
            "frag.mp4",
            &["-movflags", "frag_keyframe+empty_moov", "-g", "10"],
        ),
    ];
    for (name, extra) in variants {
        let args: Vec<&str> = x264.iter().chain(extra.iter()).copied().collect();
        let Some(p) = make_clip(&ff, dir.path(), name, &args, "176x144", 30) else {
            return;
        };
        compare_with_ffmpeg(&ff, &p, "rusty_h264");
    }
}

#[test]
fn hevc_matches_ffmpeg() {
    let Some(ff) = ffmpeg_or_skip("HEVC vs ffmpeg") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "-c:v",
        "libx265",
        "-x265-params",
        "log-level=error",
        "-pix_fmt",
        "yuv420p",
        "-tag:v",
        "hvc1",
    ];
    let Some(p) = make_clip(&ff, dir.path(), "hevc.mp4", &args, "320x240", 30) else {
        return;
    };
    compare_with_ffmpeg(&ff, &p, "rusty_h265");
}

#[test]
fn signalled_colour_matrix_and_range_match_ffmpeg() {
    let Some(ff) = ffmpeg_or_skip("colour tags") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let tag709 = [
        "-colorspace",
        "bt709",
        "-color_primaries",
        "bt709",
        "-color_trc",
        "bt709",
    ];
    let cases: [(&str, Vec<&str>, &str); 3] = [
        (
            "h709.mp4",
            [&["-c:v", "libx264", "-pix_fmt", "yuv420p"][..], &tag709].concat(),
            "rusty_h264",
        ),
        (
            "hfull.mp4",
            vec!["-c:v", "libx264", "-pix_fmt", "yuvj420p"],
            "rusty_h264",
        ),
        (
            "x709.mp4",
            [
                &[
                    "-c:v",
                    "libx265",
                    "-x265-params",
                    "log-level=error",
                    "-pix_fmt",
                    "yuv420p",
                    "-tag:v",
                    "hvc1",
                ][..],
                &tag709,
            ]
            .concat(),
            "rusty_h265",
        ),
    ];
    for (name, args, dec) in cases {
        let Some(p) = make_clip(&ff, dir.path(), name, &args, "160x96", 8) else {
            return;
        };
        let src = open(&p).unwrap();
        let codec = src.info().codec.clone();
        assert!(
            codec.contains("Bt709") || codec.contains("full range"),
            "{name}: {codec}"
        );
        drop(src);
        compare_with_ffmpeg(&ff, &p, dec);
    }
}

#[test]
fn hevc_main10_and_h264_high10_paths() {
    let Some(ff) = ffmpeg_or_skip("10-bit") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let x265 = [
        "-c:v",
        "libx265",
        "-x265-params",
        "log-level=error",
        "-pix_fmt",
        "yuv420p10le",
        "-tag:v",
        "hvc1",
    ];
    if let Some(p) = make_clip(&ff, dir.path(), "m10.mp4", &x265, "160x96", 8) {
        assert!(open(&p).unwrap().info().codec.contains("Main 10"));
        compare_with_ffmpeg_tol(&ff, &p, "rusty_h265", Some(TEN_BIT_TOLERANCE));
    }
    let x264 = ["-c:v", "libx264", "-pix_fmt", "yuv420p10le"];
    if let Some(p) = make_clip(&ff, dir.path(), "h10.mp4", &x264, "160x96", 8) {
        let no_ff = OpenOptions {
            ffmpeg: monocap_video::FfmpegLocation::Disabled,
            ..Default::default()
        };
        let e = open_with(&p, &no_ff).err().unwrap();
        assert!(
            e.to_string()
                .contains("found MP4 with H.264 High 10, which the built-in decoder does not read"),
            "{e}"
        );
        compare_with_ffmpeg(&ff, &p, "ffmpeg");
    }
}

#[test]
fn rotation_metadata_is_applied_like_ffmpeg() {
    let Some(ff) = ffmpeg_or_skip("rotation") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let args = ["-c:v", "libx264", "-pix_fmt", "yuv420p"];
    let Some(p) = make_clip(&ff, dir.path(), "rot.mp4", &args, "160x96", 10) else {
        return;
    };
    // Write a phone-style portrait display matrix (90 degrees clockwise) into the track header
    // by hand: a = 0, b = 1, c = -1, d = 0 in 16.16 (this ffmpeg may lack -display_rotation).
    let mut bytes = std::fs::read(&p).unwrap();
    let tkhd = bytes.windows(4).position(|w| w == b"tkhd").unwrap();
    assert_eq!(bytes[tkhd + 4], 0, "version 0 tkhd");
    let m = tkhd + 44;
    let matrix: [u32; 5] = [0, 0x0001_0000, 0, 0xFFFF_0000, 0];
    for (k, v) in matrix.iter().enumerate() {
        bytes[m + 4 * k..m + 4 * k + 4].copy_from_slice(&v.to_be_bytes());
    }
    std::fs::write(&p, &bytes).unwrap();
    let src = open(&p).unwrap();
    assert_eq!(src.info().rotation, 90);
    assert_eq!((src.info().width, src.info().height), (96, 160));
    drop(src);
    compare_with_ffmpeg(&ff, &p, "rusty_h264");
    // The ffmpeg route reports the rotated size too (ffmpeg rotates while decoding).
    let opts = OpenOptions {
        prefer_ffmpeg: true,
        ..Default::default()
    };
    let mut via = open_with(&p, &opts).unwrap();
    assert_eq!(
        (via.info().width, via.info().height, via.info().rotation),
        (96, 160, 90)
    );
    let theirs = ffmpeg_frames(&ff, &p, 96, 160);
    let first = via.next_frame().unwrap().unwrap();
    assert_eq!(first.image.as_bytes(), &theirs[0][..]);
}

#[test]
fn seek_in_b_frame_stream_matches_streaming() {
    let Some(ff) = ffmpeg_or_skip("MP4 seek") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let Some(p) = make_clip(
        &ff,
        dir.path(),
        "seek.mp4",
        &["-c:v", "libx264", "-g", "12", "-pix_fmt", "yuv420p"],
        "160x96",
        40,
    ) else {
        return;
    };
    let mut src = open(&p).unwrap();
    let mut all = Vec::new();
    while let Some(f) = src.next_frame().unwrap() {
        all.push(f.image);
    }
    for target in [25u64, 3, 12, 13, 39, 0] {
        src.seek(target).unwrap();
        let f = src.next_frame().unwrap().unwrap();
        assert_eq!(f.index, target);
        assert_eq!(f.image, all[target as usize], "seek to {target}");
    }
    src.seek(40).unwrap();
    assert!(src.next_frame().unwrap().is_none());
}

#[test]
fn seek_in_open_gop_hevc_matches_streaming() {
    let Some(ff) = ffmpeg_or_skip("HEVC seek") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    // x265 uses open GOPs (CRA pictures with leading RASL pictures) by default.
    let args = [
        "-c:v",
        "libx265",
        "-x265-params",
        "log-level=error:keyint=10:min-keyint=10",
        "-pix_fmt",
        "yuv420p",
        "-tag:v",
        "hvc1",
    ];
    let Some(p) = make_clip(&ff, dir.path(), "gop.mp4", &args, "160x96", 36) else {
        return;
    };
    let mut src = open(&p).unwrap();
    let mut all = Vec::new();
    while let Some(f) = src.next_frame().unwrap() {
        all.push(f.image);
    }
    assert_eq!(all.len(), 36);
    for target in [21u64, 9, 10, 11, 35, 0] {
        src.seek(target).unwrap();
        let f = src.next_frame().unwrap().unwrap();
        assert_eq!(f.index, target);
        assert_eq!(f.image, all[target as usize], "seek to {target}");
    }
}

/// Reference for a committed fixture: per frame, the 8x8 block means of ffmpeg's rgb24 decode
/// (extracted with ffmpeg when the fixture was made; see the file's header lines).
pub struct Blocks {
    w: u32,
    h: u32,
    b: u32,
    frames: Vec<Vec<f64>>,
}

pub fn load_blocks(name: &str) -> Blocks {
    let text = std::fs::read_to_string(fixture(name)).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let dims: Vec<u32> = lines
        .next()
        .unwrap()
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    let frames = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    Blocks {
        w: dims[0],
        h: dims[1],
        b: dims[2],
        frames,
    }
}

/// The same block means computed from one of our frames.
pub fn block_means(img: &monocap_core::RgbImage, b: u32) -> Vec<f64> {
    let mut v = Vec::new();
    for by in 0..img.height() / b {
        for bx in 0..img.width() / b {
            for c in 0..3 {
                let mut s = 0u64;
                for y in by * b..by * b + b {
                    for x in bx * b..bx * b + b {
                        s += u64::from(img.get(x, y).unwrap()[c]);
                    }
                }
                v.push(s as f64 / f64::from(b * b));
            }
        }
    }
    v
}

fn mean_abs(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f64>() / a.len() as f64
}

/// Decodes a committed fixture with no ffmpeg involved and checks count, order and pixels
/// against the stored ffmpeg reference; re-checks against live ffmpeg where present.
fn check_fixture(video: &str, blocks: &str, decoder: &str) {
    let p = fixture(video);
    let no_ff = OpenOptions {
        ffmpeg: monocap_video::FfmpegLocation::Disabled,
        ..Default::default()
    };
    let mut src = open_with(&p, &no_ff).unwrap();
    assert!(
        src.info().decoder.contains(decoder),
        "{}",
        src.info().decoder
    );
    let r = load_blocks(blocks);
    assert_eq!((src.info().width, src.info().height), (r.w, r.h));
    assert_eq!(src.info().frame_count, Some(r.frames.len() as u64));
    let mut i = 0;
    while let Some(f) = src.next_frame().unwrap() {
        assert_eq!(f.index, i as u64);
        let m = block_means(&f.image, r.b);
        let d = mean_abs(&m, &r.frames[i]);
        assert!(
            d <= LOSSY_TOLERANCE,
            "{video} frame {i}: block mean diff to ffmpeg {d}"
        );
        for j in [i.wrapping_sub(1), i + 1] {
            if let Some(other) = r.frames.get(j) {
                let dj = mean_abs(&m, other);
                assert!(
                    dj > d,
                    "{video} frame {i} looks like ffmpeg's frame {j} ({dj} <= {d})"
                );
            }
        }
        i += 1;
    }
    assert_eq!(i, r.frames.len());
    if let Some(ff) = ffmpeg_or_skip("fixture vs live ffmpeg") {
        compare_with_ffmpeg(&ff, &p, decoder);
    }
}

#[test]
fn fixture_h264_high_b_frames() {
    check_fixture(
        "h264_high_bframes.mp4",
        "h264_high_bframes.blocks",
        "rusty_h264",
    );
}

#[test]
fn fixture_hevc_main() {
    check_fixture("hevc_main.mp4", "hevc_main.blocks", "rusty_h265");
}

#[test]
fn fixture_mjpeg_avi_without_huffman_tables() {
    check_fixture("mjpeg_nodht.avi", "mjpeg_nodht.blocks", "built-in AVI");
}

#[test]
fn interlaced_h264_goes_to_ffmpeg_with_a_clear_message() {
    let p = fixture("h264_mbaff.mp4");
    let no_ff = OpenOptions {
        ffmpeg: monocap_video::FfmpegLocation::Disabled,
        ..Default::default()
    };
    let e = open_with(&p, &no_ff).err().unwrap();
    assert!(matches!(e, VideoError::NeedsFfmpeg { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(
        msg.contains(
            "found MP4 with interlaced (MBAFF) H.264, which the built-in decoder does not read"
        ),
        "{msg}"
    );
    assert!(msg.contains("installing ffmpeg"), "{msg}");
    let Some(ff) = ffmpeg_or_skip("MBAFF through ffmpeg") else {
        return;
    };
    let mut src = open(&p).unwrap();
    assert!(
        src.info().decoder.starts_with("ffmpeg"),
        "{}",
        src.info().decoder
    );
    // ffmpeg's frames as it delivers them (woven), each rebuilt from its first field: the
    // stream is top field first (ffprobe: tt), and so the note says.
    let notes = src.info().notes.join("; ");
    assert!(
        notes.contains("interlaced (top field first): each frame is rebuilt"),
        "{notes}"
    );
    let theirs = ffmpeg_frames(&ff, &p, 160, 96);
    let mut n = 0;
    while let Some(f) = src.next_frame().unwrap() {
        let mut woven =
            monocap_core::image::RgbImage::from_vec(160, 96, theirs[n].clone()).unwrap();
        assert_ne!(f.image.as_bytes(), woven.as_bytes(), "frame {n} read woven");
        monocap_video::field::keep_first_field(
            &mut woven,
            monocap_video::field::FieldOrder::TopFirst,
        );
        assert_eq!(f.image.as_bytes(), woven.as_bytes(), "frame {n}");
        n += 1;
    }
    assert_eq!(n, 6);
}

#[test]
fn absurd_mp4_dimensions_are_refused() {
    let mut bytes = std::fs::read(fixture("h264_high_bframes.mp4")).unwrap();
    // avc1 sample entry: 6 reserved + 2 data-ref + 16 predefined, then width and height (u16).
    let stsd = bytes.windows(4).position(|w| w == b"stsd").unwrap();
    let avc1 = stsd + bytes[stsd..].windows(4).position(|w| w == b"avc1").unwrap();
    let at = avc1 + 4 + 24;
    assert_eq!(
        u16::from_be_bytes([bytes[at], bytes[at + 1]]),
        160,
        "found the width field"
    );
    bytes[at..at + 4].copy_from_slice(&[0xFF, 0xFF, 0xFF, 0xFF]);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("huge.mp4");
    std::fs::write(&p, &bytes).unwrap();
    let e = open(&p).err().unwrap();
    assert!(
        matches!(
            e,
            VideoError::Dimensions {
                width: 65535,
                height: 65535,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .contains("frame size 65535x65535 is not usable"),
        "{e}"
    );
}

#[test]
fn mp4_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let no_ff = OpenOptions {
        ffmpeg: monocap_video::FfmpegLocation::Disabled,
        ..Default::default()
    };
    let good = std::fs::read(fixture("h264_high_bframes.mp4")).unwrap();

    // Truncated: the header claims more than there is.
    let p = dir.path().join("trunc.mp4");
    std::fs::write(&p, &good[..good.len() / 3]).unwrap();
    match open_with(&p, &no_ff) {
        Err(e) => assert!(matches!(e, VideoError::BadHeader { .. }), "{e:?}"),
        Ok(mut src) => {
            // moov survived (faststart): frames whose data is gone must error, not panic.
            let mut last = Ok(None);
            for _ in 0..1000 {
                last = src.next_frame();
                if !matches!(last, Ok(Some(_))) {
                    break;
                }
            }
            let e = last.unwrap_err();
            assert!(matches!(e, VideoError::CorruptFrame { .. }), "{e:?}");
        }
    }

    // Truncated with the index intact (faststart): earlier frames, then the index of the
    // first frame whose data is missing.
    let fast = std::fs::read(fixture("h264_faststart.mp4")).unwrap();
    let p = dir.path().join("fast_trunc.mp4");
    std::fs::write(&p, &fast[..fast.len() * 2 / 3]).unwrap();
    let mut src = open_with(&p, &no_ff).unwrap();
    let mut n = 0u64;
    let e = loop {
        match src.next_frame() {
            Ok(Some(f)) => {
                assert_eq!(f.index, n);
                n += 1;
            }
            Ok(None) => panic!("a truncated file ended cleanly after {n} frames"),
            Err(e) => break e,
        }
    };
    assert!(n > 0 && n < 24, "{n} frames before the cut");
    assert!(
        matches!(e, VideoError::CorruptFrame { index, .. } if index == n),
        "{e:?}"
    );
    assert!(e.to_string().contains("cannot read"), "{e}");

    // Audio only.
    let p = fixture("audio_only.mp4");
    let e = open_with(&p, &no_ff).err().unwrap();
    assert!(matches!(e, VideoError::NoVideoTrack { .. }), "{e:?}");
    assert!(
        e.to_string()
            .contains("no video track found (tracks found: audio"),
        "{e}"
    );

    // Just an ftyp box.
    let p = dir.path().join("ftyp.mp4");
    std::fs::write(&p, b"\0\0\0\x14ftypisom\0\0\x02\0isom").unwrap();
    let e = open_with(&p, &no_ff).err().unwrap();
    assert!(matches!(e, VideoError::BadHeader { .. }), "{e:?}");
    assert!(e.to_string().contains("MP4 structure"), "{e}");

    // Corrupt sample data mid-stream: earlier frames still come out, the bad index is named.
    let p = dir.path().join("corrupt.mp4");
    let mut bad = good.clone();
    let mdat = bad.windows(4).position(|w| w == b"mdat").unwrap();
    let start = mdat + 4 + (bad.len() - mdat) / 2;
    for b in &mut bad[start..start + 2000] {
        *b = 0xFF;
    }
    std::fs::write(&p, &bad).unwrap();
    let mut src = open_with(&p, &no_ff).unwrap();
    let mut ok = 0u64;
    let err = loop {
        match src.next_frame() {
            Ok(Some(f)) => {
                assert_eq!(f.index, ok);
                ok += 1;
            }
            Ok(None) => break None,
            Err(e) => break Some(e),
        }
    };
    // Either the decoder notices (CorruptFrame with an index) or it conceals the damage;
    // it must never panic or hang, and frames before the damage must have been delivered.
    assert!(ok > 0, "no frame before the damage");
    if let Some(e) = err {
        eprintln!("corrupt sample reported as: {e}");
        assert!(
            matches!(e, VideoError::CorruptFrame { index, .. } if index >= ok),
            "{e:?}"
        );
    } else {
        eprintln!("corrupt sample concealed by the decoder; {ok} frames delivered");
    }
}

/// The chroma siting an H.264 or HEVC stream signals (its VUI's `chroma_loc_info`) is the one
/// the built-in reader converts with, and the ffmpeg route reads the same: a stream that says
/// nothing is sited left, as both standards say.
#[test]
fn the_signalled_chroma_siting_is_read() {
    use monocap_video::yuv::Siting;
    let Some(ff) = ffmpeg_or_skip("chroma siting") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let x264 = ["-c:v", "libx264", "-pix_fmt", "yuv420p"];
    // x265 with B-frames writes several short-term reference sets, some predicted from the
    // one before: the walk to the VUI must get their lengths right.
    let x265 = [
        "-c:v",
        "libx265",
        "-x265-params",
        "log-level=error:bframes=4",
        "-tag:v",
        "hvc1",
    ];
    for (codec, flag, expected) in [
        (&x264[..], None, Siting::LEFT),
        (&x264, Some("left"), Siting::LEFT),
        (&x264, Some("center"), Siting::CENTRE),
        (&x264, Some("topleft"), Siting::TOP_LEFT),
        (&x264, Some("bottom"), Siting::from_h26x(5)),
        (&x265, None, Siting::LEFT),
        (&x265, Some("center"), Siting::CENTRE),
        (&x265, Some("topleft"), Siting::TOP_LEFT),
        (&x265, Some("top"), Siting::from_h26x(3)),
    ] {
        let mut args = codec.to_vec();
        args.extend(["-pix_fmt", "yuv420p"]);
        if let Some(f) = flag {
            args.extend(["-chroma_sample_location", f]);
        }
        let name = format!("siting_{}_{}.mp4", codec[1], flag.unwrap_or("unsaid"));
        let Some(p) = make_clip(&ff, dir.path(), &name, &args, "160x96", 10) else {
            return;
        };
        let monocap_video::mp4::Mp4Open::Reader(r) = monocap_video::Mp4Reader::open(&p).unwrap()
        else {
            panic!("{name}: not decoded here");
        };
        assert_eq!(r.chroma_siting(), expected, "{name}");
        drop(r);
        // Both routes convert alike, so they agree to the decoders' own differences.
        let decoder = if codec[1] == "libx265" {
            "rusty_h265"
        } else {
            "rusty_h264"
        };
        compare_with_ffmpeg(&ff, &p, decoder);
    }
}
