//! Bad input the reviewers found accepted, hanging or blamed on nothing: each must end at once
//! with exit code 2 and a message naming the file (and place) or the flag.

mod common;

use common::sample;
use std::path::{Path, PathBuf};

/// Exit code and stdout + stderr of `monocap args`.
fn monocap(args: &[&str]) -> (i32, String) {
    let o = common::monocap(args);
    (o.status.code().unwrap_or(-1), common::text(&o))
}

/// Runs `args`, which must fail as bad input with a message holding every one of `needles`.
#[track_caller]
fn refused(args: &[&str], needles: &[&str]) {
    common::refused(&common::monocap(args), needles);
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Renders 0.2 s of the bundled walk at 320x240 (Y4M only) into `dir`; returns the video.
fn render(dir: &Path) -> PathBuf {
    common::render(dir, 0.2, &["--width", "320", "--image-height", "240"])
}

/// Synth arguments for a tiny render of the bundled walk into `out`, plus `extra`.
fn synth_args<'a>(clip: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "synth",
        s(clip),
        "--out",
        s(out),
        "--no-png",
        "--width",
        "64",
        "--image-height",
        "48",
    ];
    args.extend_from_slice(extra);
    args
}

#[test]
fn a_truncated_y4m_is_refused_by_capture_track_and_inspect() {
    let tmp = tempfile::tempdir().unwrap();
    let video = render(&tmp.path().join("r"));
    let bytes = std::fs::read(&video).unwrap();
    let header = bytes.iter().position(|&b| b == b'\n').unwrap() + 1;
    let frame = 6 + 320 * 240 * 3; // synth writes 4:4:4
    let whole = (bytes.len() - header) / frame;
    assert!(whole >= 30, "{whole} frames rendered");
    // Half of frame 20 is missing: capture and track said "captured 20 frames", rc 0.
    let cut = tmp.path().join("cut.y4m");
    std::fs::write(&cut, &bytes[..header + 20 * frame + frame / 2]).unwrap();
    let needles = ["cut.y4m", "frame 20 is incomplete"];
    let take = tmp.path().join("take");
    refused(
        &["--quiet", "capture", s(&cut), "--out", s(&take)],
        &needles,
    );
    let tracked = tmp.path().join("tracked");
    refused(
        &["--quiet", "track", s(&cut), "--out", s(&tracked)],
        &needles,
    );
    refused(&["--quiet", "inspect", "--decode-all", s(&cut)], &needles);
    // Plain inspect, which decodes nothing, says so too.
    let (code, text) = monocap(&["inspect", s(&cut)]);
    assert_eq!(code, 0, "{text}");
    assert!(
        text.contains("note:") && text.contains("frame 20 is incomplete"),
        "{text}"
    );
    // The whole file still captures.
    let (code, text) = monocap(&["--quiet", "track", s(&video), "--out", s(&take)]);
    assert_eq!(code, 0, "{text}");
}

#[test]
fn durations_past_the_motion_are_refused_at_once() {
    let tmp = tempfile::tempdir().unwrap();
    let clip = sample();
    let out = tmp.path().join("r");
    // 1e9 s hung (the auto-fit visited every frame); 100 s rendered the last pose for 96 s.
    for (d, shown) in [("1e9", "1000000000"), ("100", "100")] {
        refused(
            &synth_args(&clip, &out, &["--duration", d]),
            &[
                &format!("--duration {shown}:"),
                "sample_walk.bvh has only 4.18 s of motion after its start at 0.00 s",
                "give --duration 4.18 or less",
            ],
        );
    }
    refused(
        &synth_args(&clip, &out, &["--start", "1", "--duration", "3.5"]),
        &["has only 3.18 s of motion after its start at 1.00 s"],
    );
    // Up to the end is fine.
    let (code, text) = monocap(&synth_args(
        &clip,
        &out,
        &["--start", "3", "--duration", "1.18"],
    ));
    assert_eq!(code, 0, "{text}");
    // demo: past the bundled clip, zero and NaN (exit 70 "internal", no flag named before).
    let demo = tmp.path().join("demo");
    refused(
        &["demo", "--out", s(&demo), "--duration", "1e9"],
        &["--duration 1000000000", "3.98 s of motion"],
    );
    refused(
        &["demo", "--out", s(&demo), "--duration", "0"],
        &["--duration", "0 must be greater than 0"],
    );
    refused(
        &["demo", "--out", s(&demo), "--duration", "NaN"],
        &["--duration", "not a finite number"],
    );
}

#[test]
fn non_finite_and_absurd_numbers_are_refused_naming_the_flag() {
    let tmp = tempfile::tempdir().unwrap();
    let clip = sample();
    let out = tmp.path().join("r");
    for (flag, value, why) in [
        ("--yaw", "NaN", "`NaN` is not a finite number"),
        ("--yaw", "1e308", "`1e308` is outside -360..=360"),
        ("--elevation", "1e308", "`1e308` is outside -89..=89"),
        ("--elevation", "90", "`90` is outside -89..=89"),
        ("--start", "NaN", "`NaN` is not a finite number"),
        ("--start", "inf", "`inf` is not a finite number"),
        ("--fps", "0.5", "`0.5` is outside 1..=1000"),
        ("--height", "NaN", "`NaN` is not a finite number"),
        ("--noise", "-inf", "`-inf` is not a finite number"),
        ("--blur", "0", "0 is not in 1..=64"),
    ] {
        let arg = format!("{flag}={value}");
        refused(
            &synth_args(&clip, &out, &["--duration", "0.2", &arg]),
            &[flag, why],
        );
    }
    // "scene setting resolution: 0x576 is outside 16..=8192" named no flag.
    refused(
        &["synth", s(&clip), "--out", s(&out), "--width", "0"],
        &["'--width <WIDTH>'", "0 is not in 16..=8192"],
    );
    refused(
        &synth_args(
            &clip,
            &out,
            &["--duration", "0.2", "--distractor", "NaN,NaN,NaN"],
        ),
        &["--distractor \"NaN,NaN,NaN\"", "not a finite number"],
    );
    // Range errors found by the renderer name the flag, not "scene setting".
    refused(
        &synth_args(&clip, &out, &["--duration", "0.2", "--start", "9"]),
        &["--start: 9.000 s is outside the motion"],
    );
    refused(
        &synth_args(&clip, &out, &["--duration", "0.2", "--height", "9"]),
        &["--height: 9 m is outside [0.2, 5)"],
    );
}

#[test]
fn capture_and_track_refuse_non_finite_numbers_naming_the_flag() {
    // `capture --key-tolerance NaN` ran and recorded `null` in manifest.json.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("take");
    let video = tmp.path().join("absent.y4m");
    for (cmd, flag, value, why) in [
        (
            "capture",
            "--key-tolerance",
            "NaN",
            "`NaN` is not a finite number",
        ),
        (
            "capture",
            "--key-tolerance",
            "-1",
            "`-1` is outside 0..=180",
        ),
        ("capture", "--height", "inf", "`inf` is not a finite number"),
        ("capture", "--start", "NaN", "`NaN` is not a finite number"),
        ("track", "--end", "-inf", "`-inf` is not a finite number"),
        ("capture", "--fps", "0", "`0`: a frame rate must be above 0"),
        (
            "track",
            "--fps",
            "NaN",
            "`NaN` is not a frame rate (e.g. 25, 29.97 or 30000/1001)",
        ),
        ("capture", "--fps", "1e9", "`1e9` is not a frame rate"),
        (
            "capture",
            "--fps",
            "100000",
            "`100000` is above 10000 frames per second",
        ),
        ("inspect", "--fields", "both", "invalid value 'both'"),
    ] {
        let arg = format!("{flag}={value}");
        if cmd == "inspect" {
            refused(&[cmd, s(&video), &arg], &[flag, why]);
        } else {
            refused(&[cmd, s(&video), "--out", s(&out), &arg], &[flag, why]);
        }
    }
}

#[test]
fn synth_never_renders_over_its_own_input() {
    // `synth DIR/scene.json --out DIR --force` replaced the BVH it was reading.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("r");
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("scene.json");
    std::fs::copy(sample(), &input).unwrap();
    let before = std::fs::read(&input).unwrap();
    refused(
        &synth_args(&input, &dir, &["--duration", "0.2", "--force"]),
        &["scene.json is an input of this render", "--out"],
    );
    assert_eq!(std::fs::read(&input).unwrap(), before, "the input changed");
    // Kept beside the render under another name, it is only read.
    let other = dir.join("motion.bvh");
    std::fs::rename(&input, &other).unwrap();
    let (code, text) = monocap(&synth_args(&other, &dir, &["--duration", "0.2", "--force"]));
    assert_eq!(code, 0, "{text}");
    assert_eq!(std::fs::read(&other).unwrap(), before, "the input changed");
}

#[test]
fn motion_errors_name_the_bvh_file() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let zero = tmp.path().join("zero.bvh");
    std::fs::write(
        &zero,
        "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n \
         End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 0\nFrame Time: 0.04\n",
    )
    .unwrap();
    refused(
        &synth_args(&zero, &out, &[]),
        &[&format!("{}: the motion has no frames", zero.display())],
    );
    let root_only = tmp.path().join("rootonly.bvh");
    std::fs::write(
        &root_only,
        "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n \
         End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.04\n0 0 0\n0 0 0\n",
    )
    .unwrap();
    refused(
        &synth_args(&root_only, &out, &[]),
        &[&format!(
            "{}: marker set full12: cannot place the markers",
            root_only.display()
        )],
    );
    // Values too large to use stop in the reader, at their line.
    let text = std::fs::read_to_string(sample()).unwrap();
    let motion = text.find("Frame Time").unwrap();
    let first_frame = motion + text[motion..].find('\n').unwrap() + 1;
    let huge = tmp.path().join("huge.bvh");
    std::fs::write(
        &huge,
        format!("{}1e308 {}", &text[..first_frame], &text[first_frame..]),
    )
    .unwrap();
    let line = text[..first_frame].lines().count() + 1;
    refused(
        &synth_args(&huge, &out, &[]),
        &[&format!(
            "huge.bvh:{line}:1: frame 0 value 1: value '1e308' is too large"
        )],
    );
}

#[test]
fn marker_names_that_break_csv_and_non_utf8_marker_files_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let video = render(&tmp.path().join("r"));
    let mut set = String::from("name = \"mine\"\n");
    for (i, m) in ["l_hand,x", "r_hand"].iter().enumerate() {
        set.push_str(&format!("[[markers]]\nname = \"{m}\"\njoint = \"J{i}\"\n"));
    }
    let comma = tmp.path().join("comma.toml");
    std::fs::write(&comma, &set).unwrap();
    let take = tmp.path().join("take");
    let track_with = |set: &Path, needles: &[&str]| {
        let args = ["--quiet", "track", s(&video), "--out", s(&take)];
        refused(&[&args[..], &["--markers", s(set)]].concat(), needles);
    };
    track_with(
        &comma,
        &[
            &format!("marker set {}: marker #1", comma.display()),
            "\"l_hand,x\" contains ','",
        ],
    );
    let mut bytes = b"[[markers]]\nname = \"a".to_vec();
    bytes.extend_from_slice(b"\xff\"\n");
    let bad = tmp.path().join("latin1.toml");
    std::fs::write(&bad, &bytes).unwrap();
    track_with(
        &bad,
        &[&format!(
            "{}: the file is not UTF-8 text (invalid byte at offset 21)",
            bad.display()
        )],
    );
}

#[test]
fn a_hole_in_an_image_sequence_is_named() {
    let tmp = tempfile::tempdir().unwrap();
    let clip = sample();
    let out = tmp.path().join("r");
    let mut args = synth_args(&clip, &out, &["--duration", "0.2", "--no-y4m"]);
    args.retain(|a| *a != "--no-png");
    let (code, text) = monocap(&args);
    assert_eq!(code, 0, "{text}");
    let seq = out.join("frames");
    std::fs::remove_file(seq.join("frame_00003.png")).unwrap();
    refused(
        &["--quiet", "inspect", s(&seq)],
        &[
            s(&seq),
            "frame_00003.png is missing: frame 3 of the sequence",
        ],
    );
    let pattern = seq.join("frame_%05d.png");
    refused(
        &["--quiet", "inspect", s(&pattern)],
        &["frame_00003.png is missing, but the sequence goes on (number 4 exists)"],
    );
}
