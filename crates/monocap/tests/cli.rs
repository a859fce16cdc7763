//! The command line as a user meets it: the README's first command, the take folder, and a
//! clear error with the right exit code for every mistake worth expecting.

mod common;

use common::{monocap, render, sample, text};
use std::path::Path;

/// A JSON file of a take (report.json, manifest.json), parsed.
fn json_file(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn demo_prints_the_accuracy_table() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("demo");
    let o = monocap(&["demo", "--out", out.to_str().unwrap(), "--duration", "2"]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    for needle in [
        "tracking RMSE (px)",
        "identity errors",
        "render (video.y4m",
        "take (",
    ] {
        assert!(t.contains(needle), "missing {needle:?} in:\n{t}");
    }
    // The 3-D measures of #5, scored from gt_joints.csv: loose enough for a 2 s take (51.6 mm,
    // median 1.7°), tight enough that a broken solver fails: the same render captured with
    // every limb's sign forced toward the camera scores 181 mm, forced away 214 mm.
    let value = |label: &str| -> f64 {
        let line = t.lines().find(|l| l.contains(label));
        let line = line.unwrap_or_else(|| panic!("missing {label:?} in:\n{t}"));
        line.split_whitespace().last().unwrap().parse().unwrap()
    };
    let mpjpe = value("MPJPE, root-aligned (mm)");
    let median = value("3-D direction error median (deg)");
    assert!(mpjpe > 0.0 && mpjpe < 80.0, "MPJPE {mpjpe} mm");
    assert!(median < 4.0, "direction median {median}°");
    assert!(value("3-D direction error p90 (deg)") >= median);
    assert!(out.join("take/tracks.csv").is_file());
    assert!(out.join("render/gt_tracks.csv").is_file());
}

#[test]
fn synth_writes_frames_and_ground_truth() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let o = monocap(&[
        "synth",
        sample().to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--duration",
        "0.5",
        "--markers",
        "upper7",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let frames = std::fs::read_dir(out.join("frames")).unwrap().count();
    assert_eq!(frames, 38, "1 s init + 0.5 s at 25 fps");
    let gt = std::fs::read_to_string(out.join("gt_tracks.csv")).unwrap();
    assert_eq!(gt.lines().next(), Some("frame,time_s,marker,x,y,visible"));
    assert_eq!(gt.lines().count(), 1 + 38 * 7);
    let angles = std::fs::read_to_string(out.join("gt_angles.csv")).unwrap();
    assert_eq!(
        angles.lines().next(),
        Some("frame,limb,parent,child,in_plane_deg,depth_deg")
    );
    assert!(out.join("video.y4m").is_file() && out.join("scene.json").is_file());
    // An existing render is not overwritten without --force.
    let again = monocap(&[
        "synth",
        sample().to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(again.status.code(), Some(2));
    assert!(text(&again).contains("--force"), "{}", text(&again));
}

#[test]
fn capture_writes_a_take_and_refuses_to_overwrite_it() {
    let tmp = tempfile::tempdir().unwrap();
    let r = tmp.path().join("r");
    render(&r, 1.5, &[]);
    let video = r.join("video.y4m");
    let before = std::fs::read(&video).unwrap();
    let take = tmp.path().join("take");
    let o = monocap(&[
        "capture",
        video.to_str().unwrap(),
        "--out",
        take.to_str().unwrap(),
    ]);
    assert!(matches!(o.status.code(), Some(0) | Some(3)), "{}", text(&o));
    for f in ["tracks.csv", "report.json", "manifest.json", "preview.png"] {
        assert!(take.join(f).is_file(), "{f} missing: {}", text(&o));
    }
    let leftovers: Vec<_> = std::fs::read_dir(&take)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".partial"))
        .collect();
    assert!(leftovers.is_empty(), "partial files left: {leftovers:?}");
    let report = json_file(&take.join("report.json"));
    assert_eq!(report["frames"], 63);
    assert_eq!(report["markers"].as_array().unwrap().len(), 12);
    // The rendered spheres' sizes follow their depth: the solve read them.
    let cue = &report["stages"]["solve"]["size_cue"];
    assert_eq!(cue["outcome"], "used", "{cue}");
    assert!(cue["test_ratio"].as_f64().unwrap() < 0.8, "{cue}");
    // ... unless told not to, which the manifest records.
    let o = monocap(&[
        "capture",
        video.to_str().unwrap(),
        "--out",
        take.to_str().unwrap(),
        "--force",
        "--no-size-cue",
        "--no-second-look",
    ]);
    assert!(matches!(o.status.code(), Some(0) | Some(3)), "{}", text(&o));
    let json = |f: &str| json_file(&take.join(f));
    assert_eq!(
        json("report.json")["stages"]["solve"]["size_cue"]["outcome"],
        "off"
    );
    assert_eq!(
        json("manifest.json")["parameters"]["size_cue"],
        false,
        "{}",
        json("manifest.json")
    );
    assert_eq!(json("manifest.json")["parameters"]["second_look"], false);
    assert_eq!(
        std::fs::read(&video).unwrap(),
        before,
        "the input video was modified"
    );

    let again = monocap(&[
        "capture",
        video.to_str().unwrap(),
        "--out",
        take.to_str().unwrap(),
    ]);
    assert_eq!(again.status.code(), Some(2));
    assert!(
        text(&again).contains("already holds a take"),
        "{}",
        text(&again)
    );

    // JSON log lines for scripts.
    let o = monocap(&[
        "capture",
        video.to_str().unwrap(),
        "--out",
        take.to_str().unwrap(),
        "--force",
        "--log-format",
        "json",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    let events: Vec<serde_json::Value> = err
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();
    assert!(
        events
            .iter()
            .any(|e| e["event"] == "begin" && e["stage"] == "track"),
        "{err}"
    );
    assert!(
        events
            .iter()
            .any(|e| e["event"] == "done" && e["frames"] == 63),
        "{err}"
    );
    // The solve is a stage of its own, in frames, after the tracking.
    let at = |event: &str, stage: &str| {
        events
            .iter()
            .position(|e| e["event"] == event && e["stage"] == stage)
    };
    let (track_end, solve_begin, solve_end) =
        (at("end", "track"), at("begin", "solve"), at("end", "solve"));
    assert!(
        track_end < solve_begin && solve_begin < solve_end && track_end.is_some(),
        "{err}"
    );
    assert_eq!(events[solve_begin.unwrap()]["total"], 63, "{err}");
    assert_eq!(events[solve_end.unwrap()]["done"], 63, "{err}");
    let keys = |take: &Path| json_file(&take.join("report.json"))["stages"]["keys"].clone();
    let glb = |take: &Path| std::fs::read(take.join("take.glb")).unwrap();
    let has = |bytes: &[u8], s: &str| bytes.windows(s.len()).any(|w| w == s.as_bytes());
    // take.glb is LINEAR by default (what every importer plays exactly) ...
    assert_eq!(keys(&take)["method"], "split");
    assert!(!has(&glb(&take), "CUBICSPLINE"));
    // ... and CUBICSPLINE, with fewer keys, when asked.
    let cubic = tmp.path().join("cubic");
    let o = monocap(&[
        "capture",
        video.to_str().unwrap(),
        "--out",
        cubic.to_str().unwrap(),
        "--glb-keys",
        "cubic",
    ]);
    assert!(matches!(o.status.code(), Some(0) | Some(3)), "{}", text(&o));
    assert_eq!(keys(&cubic)["method"], "cubic");
    assert_eq!(keys(&cubic)["x"]["method"], "split", "take.x stays linear");
    assert!(has(&glb(&cubic), "CUBICSPLINE"));
    let kept = |v: serde_json::Value| v["kept_fraction"].as_f64().unwrap();
    assert!(kept(keys(&cubic)) < kept(keys(&take)));
    // The linear take reports what the cubic keys would keep: the same keys as written.
    assert_eq!(kept(keys(&take)["cubic"].clone()), kept(keys(&cubic)));
    assert!(
        keys(&cubic).get("cubic").is_none(),
        "no alternative when written"
    );
}

#[test]
fn a_video_without_markers_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let video = tmp.path().join("black.y4m");
    let (w, h) = (64usize, 48usize);
    let mut bytes = b"YUV4MPEG2 W64 H48 F25:1 Ip A1:1 C444\n".to_vec();
    for _ in 0..3 {
        bytes.extend_from_slice(b"FRAME\n");
        bytes.extend(std::iter::repeat_n(16u8, w * h));
        bytes.extend(std::iter::repeat_n(128u8, 2 * w * h));
    }
    std::fs::write(&video, bytes).unwrap();
    let take = tmp.path().join("take");
    let o = monocap(&[
        "capture",
        video.to_str().unwrap(),
        "--out",
        take.to_str().unwrap(),
    ]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("shows 0 blob(s)"), "{t}");
    assert!(
        t.contains("brightest pixel rgb(0,0,0)") && t.contains("are the markers lit"),
        "{t}"
    );
    assert!(take.join("init_annotated.png").is_file());
}

#[test]
fn an_init_pose_not_held_is_reported_with_the_blobs_found() {
    let tmp = tempfile::tempdir().unwrap();
    let r = tmp.path().join("r");
    render(&r, 1.5, &[]);
    let take = tmp.path().join("take");
    // 1.8 s into the render (0.3 s after the blend) the actor is walking, not in the T-pose.
    let o = monocap(&[
        "capture",
        r.join("video.y4m").to_str().unwrap(),
        "--out",
        take.to_str().unwrap(),
        "--start",
        "1.8",
    ]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    // Either the blobs do not fit the T-pose or some are merged/hidden: both list what was found.
    assert!(
        t.contains("init-pose labelling failed") && t.contains("blob(s)") && t.contains(" at ("),
        "{t}"
    );
    assert!(take.join("init_annotated.png").is_file());
}

#[test]
fn bad_windows_and_marker_sets_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let r = tmp.path().join("r");
    render(&r, 0.5, &[]);
    let video = r.join("video.y4m");
    let v = video.to_str().unwrap();
    let take = tmp.path().join("t");
    let t = take.to_str().unwrap();

    let o = monocap(&["capture", v, "--out", t, "--start", "9"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("--start 9 s is beyond the end") && text(&o).contains("1.52 s long"),
        "{}",
        text(&o)
    );
    let o = monocap(&["capture", v, "--out", t, "--start", "1", "--end", "0.5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("holds no frames"), "{}", text(&o));
    let o = monocap(&["capture", v, "--out", t, "--end", "-1"]);
    assert_eq!(o.status.code(), Some(2));

    let o = monocap(&["capture", v, "--out", t, "--markers", "full13"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("built-in sets are full12, upper7"),
        "{}",
        text(&o)
    );

    let cyc = tmp.path().join("cycle.toml");
    std::fs::write(
        &cyc,
        "[[markers]]\nname = \"a\"\n[[markers]]\nname = \"b\"\n[[markers]]\nname = \"c\"\n\
         [[limbs]]\nparent = \"a\"\nchild = \"b\"\n[[limbs]]\nparent = \"b\"\nchild = \"c\"\n\
         [[limbs]]\nparent = \"c\"\nchild = \"a\"\n",
    )
    .unwrap();
    let o = monocap(&["capture", v, "--out", t, "--markers", cyc.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("cycle.toml") && text(&o).contains("the limbs form a cycle"),
        "{}",
        text(&o)
    );

    // A marker on a joint the skeleton does not have.
    let unknown = tmp.path().join("unknown.toml");
    std::fs::write(
        &unknown,
        "[[markers]]\nname = \"l_hand\"\njoint = \"LeftPaw\"\n[[markers]]\nname = \"l_elbow\"\njoint = \"LeftElbow\"\n\
         [[limbs]]\nparent = \"l_elbow\"\nchild = \"l_hand\"\n",
    )
    .unwrap();
    let o = monocap(&[
        "synth",
        sample().to_str().unwrap(),
        "--out",
        tmp.path().join("u").to_str().unwrap(),
        "--markers",
        unknown.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("unknown joint \"LeftPaw\""),
        "{}",
        text(&o)
    );
}

#[test]
fn track_lists_where_it_needs_help() {
    let tmp = tempfile::tempdir().unwrap();
    let r = tmp.path().join("r");
    // l_hand is forced out of the picture for 15 frames, then comes back.
    render(&r, 2.0, &["--dropout", "l_hand:40-54"]);
    let take = tmp.path().join("t");
    let o = monocap(&[
        "track",
        r.join("video.y4m").to_str().unwrap(),
        "--out",
        take.to_str().unwrap(),
    ]);
    let t = text(&o);
    // A re-acquisition is a place to look at, not a correction: exit 0.
    assert_eq!(o.status.code(), Some(0), "{t}");
    assert!(t.contains("where the tracker needs help"), "{t}");
    let report = json_file(&take.join("report.json"));
    let help = report["corrections_needed"].as_array().unwrap();
    let back = help
        .iter()
        .find(|h| h["marker"] == "l_hand" && h["kind"] == "reacquired")
        .unwrap_or_else(|| panic!("no l_hand re-acquisition in {help:?}"));
    let f = back["frame"].as_u64().unwrap();
    assert!((55..=58).contains(&f), "re-acquired at frame {f}");
    // Tracking only: no solve, no exports.
    assert!(take.join("tracks.csv").is_file() && !take.join("take.bvh").exists());
}

#[test]
fn a_signs_file_flips_a_limb_and_the_take_keeps_it() {
    let tmp = tempfile::tempdir().unwrap();
    let r = tmp.path().join("r");
    render(&r, 1.5, &[]);
    let video = r.join("video.y4m");
    let take = tmp.path().join("take");
    let capture = |extra: &[&str]| {
        let mut args = vec![
            "capture",
            video.to_str().unwrap(),
            "--out",
            take.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        monocap(&args)
    };
    let o = capture(&[]);
    assert!(matches!(o.status.code(), Some(0) | Some(3)), "{}", text(&o));
    // The right forearm's depth angle per frame, from angles.csv.
    let forearm = |take: &Path| -> Vec<f64> {
        std::fs::read_to_string(take.join("angles.csv"))
            .unwrap()
            .lines()
            .filter(|l| l.contains(",r_elbow,r_hand,"))
            .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
            .collect()
    };
    let before = forearm(&take);
    // Frames 30-40 turned to whichever way the solve did not choose at frame 35.
    let way = if before[35] > 0.0 { "away" } else { "toward" };
    let fixes = tmp.path().join("fix.csv");
    let file = format!("limb,first_frame,last_frame,sign\nr_elbow-r_hand,30,40,{way}\n");
    std::fs::write(&fixes, &file).unwrap();
    // A re-run with sign fixes needs no --force.
    let o = capture(&["--signs", fixes.to_str().unwrap()]);
    assert!(matches!(o.status.code(), Some(0) | Some(3)), "{}", text(&o));
    let after = forearm(&take);
    assert!(
        before[35].signum() != after[35].signum(),
        "frame 35: {} → {}",
        before[35],
        after[35]
    );
    // The joint refinement couples the whole take, but a frame far from the fix barely moves.
    assert!(
        (before[5] - after[5]).abs() < 0.5,
        "frame 5: {} → {}",
        before[5],
        after[5]
    );
    assert_eq!(
        std::fs::read_to_string(take.join("signs.csv")).unwrap(),
        file
    );
    let report = json_file(&take.join("report.json"));
    assert_eq!(report["stages"]["solve"]["sign_fixes"], 1, "{report}");
    assert_eq!(
        json_file(&take.join("manifest.json"))["parameters"]["signs"],
        fixes.to_str().unwrap()
    );
    // --force alone keeps the take's signs.csv in force, and the manifest says so.
    let o = capture(&["--force"]);
    assert!(matches!(o.status.code(), Some(0) | Some(3)), "{}", text(&o));
    assert_eq!(forearm(&take)[35], after[35]);
    assert_eq!(
        json_file(&take.join("manifest.json"))["parameters"]["signs"],
        take.join("signs.csv").to_str().unwrap()
    );
    // Bad files are refused with the place before anything in the take is rewritten.
    let tracks = std::fs::read(take.join("tracks.csv")).unwrap();
    let report = std::fs::read(take.join("report.json")).unwrap();
    for (bad, needle) in [
        ("r_elbow-r_hand,30,40,up\n", ":1: sign \"up\""),
        (
            "# fine\nr_elbow+r_hand,30,40,away\n",
            ":2: no limb \"r_elbow+r_hand\"",
        ),
        (
            "r_elbow-r_hand,30,4000,away\n",
            "past the take's last frame 62",
        ),
        ("l_hand-r_hand,30,40,away\n", "no limb \"l_hand-r_hand\""),
        (
            "r_hand-r_elbow,30,40,away\n",
            "its limbs: l_shoulder-l_elbow",
        ),
    ] {
        let path = tmp.path().join("bad.csv");
        std::fs::write(&path, bad).unwrap();
        let o = capture(&["--signs", path.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", text(&o));
        assert!(
            text(&o).contains(path.to_str().unwrap()) && text(&o).contains(needle),
            "{bad}: {}",
            text(&o)
        );
        assert_eq!(
            std::fs::read_to_string(take.join("signs.csv")).unwrap(),
            file
        );
        assert_eq!(forearm(&take)[35], after[35]);
        assert!(
            std::fs::read(take.join("tracks.csv")).unwrap() == tracks,
            "{bad}"
        );
        assert!(
            std::fs::read(take.join("report.json")).unwrap() == report,
            "{bad}"
        );
    }
}

#[test]
fn a_video_is_read_at_the_frame_rate_asked() {
    // A slow-motion clip stored at its playback rate: the motion's times follow --fps.
    let tmp = tempfile::tempdir().unwrap();
    let video = render(&tmp.path().join("r"), 1.0, &[]);
    let o = monocap(&["inspect", video.to_str().unwrap(), "--fps", "50"]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(0), "{t}");
    assert!(
        t.contains("read at 50 fps, as asked (the file says 25 fps)"),
        "{t}"
    );
    let take = tmp.path().join("take");
    let o = monocap(&[
        "--quiet",
        "capture",
        video.to_str().unwrap(),
        "--out",
        take.to_str().unwrap(),
        "--fps",
        "50",
    ]);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", text(&o));
    let manifest = json_file(&take.join("manifest.json"));
    assert_eq!(manifest["parameters"]["fps"], 50.0, "{manifest}");
    assert_eq!(manifest["parameters"]["fps_given"], "50/1", "{manifest}");
    let joints = std::fs::read_to_string(take.join("joints.csv")).unwrap();
    let time_of = |frame: &str| -> f64 {
        joints
            .lines()
            .find(|l| l.split(',').next() == Some(frame))
            .and_then(|l| l.split(',').nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap()
    };
    assert!((time_of("10") - 0.2).abs() < 1e-9, "{}", time_of("10"));
    let bvh = std::fs::read_to_string(take.join("take.bvh")).unwrap();
    assert!(
        bvh.contains("Frame Time: 0.02"),
        "take.bvh is not at 50 fps"
    );
}

/// Weaves a 50 fps Y4M (4:4:4, bare `FRAME` lines, as `synth` writes) into 25 fps interlaced
/// frames: frame k's even rows from frame 2k (the first field), its odd rows from 2k + 1.
/// `tag` is the interlace tag written: `t` (what the weave is) or `p` (mislabelled).
fn weave(y4m: &[u8], tag: char) -> Vec<u8> {
    let nl = y4m.iter().position(|&b| b == b'\n').unwrap();
    let header = std::str::from_utf8(&y4m[..nl]).unwrap();
    let num = |c: char| -> usize {
        header
            .split(' ')
            .find_map(|t| t.strip_prefix(c)?.parse().ok())
            .unwrap()
    };
    let (w, h) = (num('W'), num('H'));
    let fields: Vec<String> = header
        .split(' ')
        .map(|t| match t.chars().next() {
            Some('F') => "F25:1".to_string(),
            Some('I') => format!("I{tag}"),
            _ => t.to_string(),
        })
        .collect();
    let mut out = format!("{}\n", fields.join(" ")).into_bytes();
    let frame = 6 + 3 * w * h;
    let frames: Vec<&[u8]> = y4m[nl + 1..].chunks(frame).map(|f| &f[6..]).collect();
    for pair in frames.chunks_exact(2) {
        out.extend_from_slice(b"FRAME\n");
        for row in 0..3 * h {
            let from = pair[row % h % 2];
            out.extend_from_slice(&from[row * w..(row + 1) * w]);
        }
    }
    out
}

/// Captures `video` into `take` (with `extra` arguments) and scores its tracks against the
/// truth's 50 fps frames `from`, `from + 2`, … (the instants of one field); also returns the
/// video notes.
fn field_rmse(
    video: &Path,
    take: &Path,
    truth_csv: &Path,
    from: usize,
    extra: &[&str],
) -> (f64, String) {
    let mut args = vec![
        "--quiet",
        "capture",
        video.to_str().unwrap(),
        "--out",
        take.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = monocap(&args);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", text(&o));
    let tracks = monocap_track::io::read_tracks_csv(&take.join("tracks.csv")).unwrap();
    let truth = monocap_pipeline::evaluate::read_truth_tracks(truth_csv, &tracks.markers).unwrap();
    let field: Vec<_> = truth.into_iter().skip(from).step_by(2).collect();
    let score = monocap_pipeline::evaluate::score_tracks(&tracks, &field);
    assert!(score.compared > 500, "{}: {score:?}", video.display());
    let report = json_file(&take.join("report.json"));
    (
        score.rmse_px,
        report["stages"]["video"]["notes"].to_string(),
    )
}

#[test]
fn an_interlaced_video_is_tracked_at_its_first_fields_instants() {
    let tmp = tempfile::tempdir().unwrap();
    let r = tmp.path().join("r");
    let video = render(
        &r,
        1.6,
        &["--fps", "50", "--width", "360", "--image-height", "288"],
    );
    let truth = r.join("gt_tracks.csv");
    let bytes = std::fs::read(&video).unwrap();
    let mut rmse = Vec::new();
    for tag in ['t', 'p'] {
        let woven = tmp.path().join(format!("woven_{tag}.y4m"));
        std::fs::write(&woven, weave(&bytes, tag)).unwrap();
        // The first field's instants: the 50 fps truth's even frames.
        let (e, notes) = field_rmse(
            &woven,
            &tmp.path().join(format!("take_{tag}")),
            &truth,
            0,
            &[],
        );
        rmse.push(e);
        assert_eq!(
            notes.contains("interlaced (top field first)"),
            tag == 't',
            "{notes}"
        );
    }
    // Rebuilt from the first field, as close as a progressive render tracks; read woven (the
    // same frames labelled progressive), the combed blobs are several times further off.
    eprintln!("tracking RMSE px, rebuilt from the first field / read woven: {rmse:?}");
    assert!(rmse[0] < 0.5, "{rmse:?}");
    assert!(rmse[1] > 2.0 * rmse[0], "{rmse:?}");

    // The flags overruled: the mislabelled weave read from its top field tracks as the
    // rebuilt one does, and the flagged one read whole is as combed as the mislabelled one.
    let (top, notes) = field_rmse(
        &tmp.path().join("woven_p.y4m"),
        &tmp.path().join("take_p_top"),
        &truth,
        0,
        &["--fields", "top"],
    );
    assert!(notes.contains("as asked"), "{notes}");
    assert!((top - rmse[0]).abs() < 0.05, "{top} against {rmse:?}");
    let take = tmp.path().join("take_t_whole");
    let (whole, notes) = field_rmse(
        &tmp.path().join("woven_t.y4m"),
        &take,
        &truth,
        0,
        &["--fields", "progressive"],
    );
    assert!(
        notes.contains("but read as progressive, as asked"),
        "{notes}"
    );
    assert!((whole - rmse[1]).abs() < 0.05, "{whole} against {rmse:?}");
    let manifest = json_file(&take.join("manifest.json"));
    assert_eq!(
        manifest["parameters"]["fields"], "progressive",
        "{manifest}"
    );

    // Through ffmpeg (lossless FFV1 in Matroska, which only ffmpeg reads here), the stream's
    // field order decides the same way: labelled top first, the frames are the even instants;
    // labelled bottom first, the odd ones. (ffmpeg delivered them woven before.)
    if !monocap_testkit::have_tool("ffmpeg", "-version") {
        return;
    }
    let woven = tmp.path().join("woven_t.y4m");
    for (order, from, described) in [
        ("tt", 0, "top field first"),
        ("bb", 1, "bottom field first"),
    ] {
        let mkv = tmp.path().join(format!("woven_{order}.mkv"));
        monocap_testkit::run(
            std::process::Command::new("ffmpeg")
                .args(["-loglevel", "error", "-y", "-i"])
                .arg(&woven)
                .args(["-c:v", "ffv1", "-field_order", order])
                .arg(&mkv),
        );
        let (e, notes) = field_rmse(
            &mkv,
            &tmp.path().join(format!("take_{order}")),
            &truth,
            from,
            &[],
        );
        eprintln!("through ffmpeg, labelled {order}: {e:.3} px against its first field's instants");
        assert!(
            notes.contains(&format!("interlaced ({described}): each frame is rebuilt")),
            "{notes}"
        );
        assert!(e < 0.5, "{order}: {e}");
    }
}
