//! A take folder stays whole: no run overwrites its own input, replaces something that is not
//! a regular file, leaves a take that looks complete after failing, keeps a corrections file
//! that does not fit the take, or re-uses tracks of another video.

mod common;

use common::{monocap, refused, text};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn p(s: &str) -> &Path {
    Path::new(s)
}

/// Renders 1.5 s of the bundled walk at 320x240 (Y4M only) into `dir`; returns the video.
fn render(dir: &Path, extra: &[&str]) -> PathBuf {
    let mut args = vec!["--width", "320", "--image-height", "240"];
    args.extend_from_slice(extra);
    common::render(dir, 1.5, &args)
}

/// A temporary folder holding a render (`r/video.y4m`) and its capture (`take`).
fn captured() -> (tempfile::TempDir, PathBuf, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let video = render(&tmp.path().join("r"), &[]);
    let take = tmp.path().join("take");
    capture(&video, &take, &[]);
    (tmp, video, take)
}

/// Captures `video` into `take` with `extra` options, expecting a take (exit 0 or 3).
fn capture(video: &Path, take: &Path, extra: &[&str]) -> Output {
    let mut args = vec![p("--quiet"), p("capture"), video, p("--out"), take];
    args.extend(extra.iter().map(|s| p(s)));
    let o = monocap(&args);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", text(&o));
    o
}

/// Every file of a folder with its bytes, sorted by name.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            // Only regular files are read: a FIFO would block.
            let regular = e.file_type().is_ok_and(|t| t.is_file());
            let bytes = if regular {
                std::fs::read(e.path()).unwrap()
            } else {
                Vec::new()
            };
            (name, bytes)
        })
        .collect();
    v.sort();
    v
}

fn names(snap: &[(String, Vec<u8>)]) -> Vec<&str> {
    snap.iter().map(|(n, _)| n.as_str()).collect()
}

fn mkfifo(path: &Path) -> bool {
    Command::new("mkfifo")
        .arg(path)
        .status()
        .is_ok_and(|s| s.success())
}

#[test]
fn apply_refuses_an_out_that_is_its_own_take() {
    let (tmp, _, take) = captured();
    // take.x is a character the take applies onto (its frames are the take's joints).
    let character = tmp.path().join("char.x");
    std::fs::copy(take.join("take.x"), &character).unwrap();
    let bvh = take.join("take.bvh");
    let before = std::fs::read(&bvh).unwrap();
    let apply = |take_arg: &Path, out: &Path| {
        monocap(&[
            p("apply"),
            take_arg,
            p("--character"),
            &character,
            p("--out"),
            out,
            p("--force"),
            p("--name"),
            p("other"),
        ])
    };
    // The take folder's take.bvh, and a BVH file given as the take.
    refused(&apply(&take, &bvh), &["is the take's BVH file itself"]);
    refused(&apply(&bvh, &bvh), &["is the take's BVH file itself"]);
    // The same file under another name: a hard link, a symlink.
    let hard = tmp.path().join("hard.bvh");
    std::fs::hard_link(&bvh, &hard).unwrap();
    refused(
        &apply(&bvh, &hard),
        &["hard.bvh is the take's BVH file itself"],
    );
    #[cfg(unix)]
    {
        let soft = tmp.path().join("soft.bvh");
        std::os::unix::fs::symlink(&bvh, &soft).unwrap();
        refused(&apply(&soft, &bvh), &["is the take's BVH file itself"]);
    }
    assert_eq!(
        std::fs::read(&bvh).unwrap(),
        before,
        "take.bvh was rewritten"
    );
    // The character's own check still holds, and a real output works.
    refused(&apply(&take, &character), &["is the character file itself"]);
    let out = tmp.path().join("out.x");
    let o = apply(&take, &out);
    assert!(o.status.success(), "{}", text(&o));
    // A name that is not a .x identifier is written as one, and the summary names that.
    let o = monocap(&[
        p("apply"),
        &take,
        p("--character"),
        &character,
        p("--out"),
        &out,
        p("--force"),
        p("--name"),
        p("walk \"fast\" 2"),
    ]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("as animation set walk__fast__2 (from "), "{t}");
    let x = std::fs::read_to_string(&out).unwrap();
    assert!(
        x.contains("AnimationSet walk__fast__2 {"),
        "{}",
        &x[..x.len().min(400)]
    );
}

#[test]
fn apply_refuses_to_replace_a_fifo_or_a_folder() {
    let (tmp, _, take) = captured();
    let apply = |out: &Path| {
        monocap(&[
            p("apply"),
            &take,
            p("--character"),
            &take.join("take.x"),
            p("--out"),
            out,
            p("--force"),
            p("--name"),
            p("other"),
        ])
    };
    let dir = tmp.path().join("folder.x");
    std::fs::create_dir(&dir).unwrap();
    refused(&apply(&dir), &["folder.x is not a regular file"]);
    assert!(dir.is_dir());
    let fifo = tmp.path().join("fifo.x");
    if mkfifo(&fifo) {
        refused(
            &apply(&fifo),
            &["fifo.x is not a regular file (it is a FIFO)"],
        );
        use std::os::unix::fs::FileTypeExt;
        assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    }
}

#[test]
fn capture_refuses_to_overwrite_its_own_input_or_a_non_regular_file() {
    let (tmp, video, take) = captured();
    // The video itself in the take folder, under a name the take writes.
    let inside = take.join("take.x");
    std::fs::copy(&video, &inside).unwrap();
    let o = monocap(&[p("capture"), &inside, p("--out"), &take, p("--force")]);
    refused(&o, &["is the take's take.x, which this run writes"]);
    assert_eq!(
        std::fs::read(&inside).unwrap(),
        std::fs::read(&video).unwrap()
    );
    // The character as the take's character.x.
    let character = take.join("character.x");
    std::fs::copy(&inside, &character).unwrap();
    let o = monocap(&[
        p("capture"),
        &video,
        p("--out"),
        &take,
        p("--force"),
        p("--character"),
        &character,
    ]);
    refused(&o, &["the character", "is the take's character.x"]);
    // A take file's name held by a folder or a FIFO is refused before anything is written.
    let other = tmp.path().join("other");
    std::fs::create_dir_all(other.join("joints.csv")).unwrap();
    let o = monocap(&[p("capture"), &video, p("--out"), &other]);
    refused(
        &o,
        &["joints.csv is not a regular file (it is a directory)"],
    );
    assert!(other.join("joints.csv").is_dir());
    let fifo = tmp.path().join("fifo");
    std::fs::create_dir(&fifo).unwrap();
    if mkfifo(&fifo.join("take.glb")) {
        let o = monocap(&[p("capture"), &video, p("--out"), &fifo]);
        refused(&o, &["take.glb is not a regular file (it is a FIFO)"]);
        assert_eq!(names(&snapshot(&fifo)), ["take.glb"]);
    }
}

#[test]
fn a_failed_capture_leaves_no_take_and_no_mix() {
    let tmp = tempfile::tempdir().unwrap();
    let video = render(&tmp.path().join("r"), &[]);
    // A character that is missing or not a .x file stops the run before tracking, into a new
    // folder: nothing is left, and the next run needs no --force.
    let garbage = tmp.path().join("garbage.x");
    std::fs::write(&garbage, "not a directx file\n").unwrap();
    let fresh = tmp.path().join("fresh");
    for ch in [tmp.path().join("missing.x"), garbage] {
        let o = monocap(&[
            p("capture"),
            &video,
            p("--out"),
            &fresh,
            p("--character"),
            &ch,
        ]);
        refused(&o, &[ch.file_name().unwrap().to_str().unwrap()]);
        assert!(
            !fresh.exists(),
            "a failed run left {:?}",
            names(&snapshot(&fresh))
        );
    }
    capture(&video, &fresh, &[]);
    // A marker set the skeleton cannot use (no l_hand) fails on the init frame, and a failed
    // --force run into an existing take leaves it exactly as it was.
    let set = tmp.path().join("wrist.toml");
    // full12 with the left hand renamed.
    let full12 = monocap_core::MarkerSet::full12();
    let name = |m: usize| full12.markers[m].name.replace("l_hand", "l_wrist");
    let markers: String = (0..full12.markers.len())
        .map(|m| format!("[[markers]]\nname = \"{}\"\n", name(m)))
        .collect();
    let limbs: String = full12
        .limbs
        .iter()
        .map(|l| {
            let (a, b) = (name(l.parent), name(l.child));
            format!("[[limbs]]\nparent = \"{a}\"\nchild = \"{b}\"\n")
        })
        .collect();
    std::fs::write(&set, format!("name = \"mine\"\n{markers}{limbs}")).unwrap();
    let before = snapshot(&fresh);
    let with_set = |cmd: &[&str]| {
        let cmd: Vec<&Path> = cmd.iter().map(|c| p(c)).collect();
        let args = [
            &video,
            p("--out"),
            &fresh,
            p("--force"),
            p("--markers"),
            &set,
        ];
        monocap(&[&cmd[..], &args[..]].concat())
    };
    let o = with_set(&["capture"]);
    let t = refused(&o, &["needs a marker called \"l_hand\"", "before tracking"]);
    assert!(!t.contains("captured"), "{t}");
    let after = snapshot(&fresh);
    assert!(
        after == before,
        "the failed run changed the take: {:?}",
        names(&after)
    );
    // Tracking alone needs no skeleton; a track-only run replaces the whole take, so no
    // take.bvh of the earlier capture is left beside its new tracks.
    let o = with_set(&["--quiet", "track"]);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", text(&o));
    let after = snapshot(&fresh);
    assert_eq!(
        names(&after),
        ["manifest.json", "preview.png", "report.json", "tracks.csv"],
        "{}",
        text(&o)
    );
}

#[test]
fn corrections_are_checked_before_the_take_keeps_them() {
    let (tmp, video, take) = captured();
    let before = snapshot(&take);
    let write = |name: &str, text: &[u8]| {
        let f = tmp.path().join(name);
        std::fs::write(&f, text).unwrap();
        f
    };
    let run = |file: &Path| {
        monocap(&[
            p("capture"),
            &video,
            p("--out"),
            &take,
            p("--corrections"),
            file,
        ])
    };
    // Each bad file is refused with its name and line, and the take is left as it was.
    let cases: [(&str, &[u8], &str); 9] = [
        (
            "unk.csv",
            b"marker,frame,x,y\nnosuch,35,83,57\n",
            ":2: unknown marker \"nosuch\"",
        ),
        (
            "oob.csv",
            b"r_hand,999,83,57\n",
            ":1: frame 999 reaches past the take's last frame 62",
        ),
        (
            "max.csv",
            b"# far\nr_hand,18446744073709551615,83,57\n",
            ":2: frame 18446744073709551615 reaches past",
        ),
        (
            "huge.csv",
            b"r_hand,35,1e308,57\n",
            ":1: x 1e308 is outside the 320x240 image",
        ),
        (
            "neg.csv",
            b"r_hand,35,83,-5\n",
            ":1: y -5 is outside the 320x240 image",
        ),
        (
            "inf.csv",
            b"r_hand,35,inf,57\n",
            ":1: x \"inf\" is not a finite number",
        ),
        (
            "dup.csv",
            b"r_hand,35,83,57\nl_hand,35,90,57\nr_hand,35,84,57\n",
            ":3: a second correction for r_hand in frame 35 (the first is on line 1)",
        ),
        (
            "utf8.csv",
            b"r_hand,35,83,57\nl_h\xe4nd,3,1,2\n",
            ":2: not UTF-8 text",
        ),
        (
            "cols.csv",
            b"\xef\xbb\xbfr_hand,35,83\r\n",
            ":1: expected marker,frame,x,y",
        ),
    ];
    for (name, body, message) in cases {
        let f = write(name, body);
        refused(&run(&f), &[&format!("{}{message}", f.display())]);
        let after = snapshot(&take);
        assert!(
            after == before,
            "{name} changed the take: {:?}",
            names(&after)
        );
    }
    // A later run without --corrections is not blamed for a file it was never given.
    let o = capture(&video, &take, &["--force"]);
    assert!(!text(&o).contains("nosuch"), "{}", text(&o));
    // A byte-order mark and CRLF line ends are fine; the take keeps the file.
    let good = write(
        "good.csv",
        b"\xef\xbb\xbfmarker,frame,x,y\r\nr_hand,35,83,57\r\n",
    );
    capture(&video, &take, &["--corrections", good.to_str().unwrap()]);
    assert!(take.join("corrections.csv").is_file());
    // The take's own copy is checked the same way, and named with its line.
    std::fs::write(
        take.join("corrections.csv"),
        "r_hand,35,83,57\nr_hand,70,1,1\n",
    )
    .unwrap();
    let o = monocap(&[p("capture"), &video, p("--out"), &take, p("--force")]);
    let kept = take.join("corrections.csv");
    refused(
        &o,
        &[&format!("{}:2: frame 70 reaches past", kept.display())],
    );
}

#[test]
fn corrections_for_another_video_track_it_from_frame_zero() {
    let tmp = tempfile::tempdir().unwrap();
    let a = render(&tmp.path().join("a"), &[]);
    // The same size in bytes: only the pixels' noise differs.
    let b = render(&tmp.path().join("b"), &["--noise", "4", "--seed", "7"]);
    assert_eq!(
        std::fs::metadata(&a).unwrap().len(),
        std::fs::metadata(&b).unwrap().len()
    );
    let take = tmp.path().join("take");
    capture(&a, &take, &[]);
    let corr = tmp.path().join("c.csv");
    std::fs::write(&corr, "r_hand,40,100,120\n").unwrap();
    let mut args = vec![p("capture"), b.as_path(), p("--out"), &take];
    args.extend([p("--corrections"), &corr]);
    let o = monocap(&args);
    let t = text(&o);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{t}");
    assert!(t.contains("tracking from frame 0"), "{t}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(take.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["tracked_from_frame"], 0, "{t}");
    // Exactly what a capture of video b with that correction gives.
    let fresh = tmp.path().join("fresh");
    capture(&b, &fresh, &["--corrections", corr.to_str().unwrap()]);
    let same = std::fs::read(take.join("tracks.csv")).unwrap()
        == std::fs::read(fresh.join("tracks.csv")).unwrap();
    assert!(same, "the re-run's tracks are not video b's");
    // Re-run on the same video: now only from the correction on.
    let o = monocap(&args);
    assert!(!text(&o).contains("tracking from frame 0"), "{}", text(&o));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(take.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["tracked_from_frame"], 40);

    // --force with video a over this take of video b: its kept corrections.csv is b's, and was
    // applied to a. Refused now, the take untouched.
    let before = snapshot(&take);
    let o = monocap(&[p("capture"), a.as_path(), p("--out"), &take, p("--force")]);
    refused(
        &o,
        &[
            "the take was captured from",
            "its corrections.csv belong to that take",
            "move it out",
        ],
    );
    assert_eq!(snapshot(&take), before);
    // The same when the kept file would not even fit video a (a frame past its end): whose
    // file it is comes first, not its line judged against the wrong video.
    let kept = take.join("corrections.csv");
    let own = std::fs::read(&kept).unwrap();
    std::fs::write(&kept, "r_hand,40,100,120\nr_hand,9999,1,1\n").unwrap();
    let unfit = snapshot(&take);
    let o = monocap(&[p("capture"), a.as_path(), p("--out"), &take, p("--force")]);
    refused(
        &o,
        &[
            "the take was captured from",
            "its corrections.csv belong to that take",
        ],
    );
    assert!(!text(&o).contains("9999"), "{}", text(&o));
    assert_eq!(snapshot(&take), unfit);
    std::fs::write(&kept, own).unwrap();
    assert_eq!(snapshot(&take), before);

    // `monocap track --corrections` on this full take removed its exports (the commit drops
    // what a run did not write). Refused without --force; with it, the take is tracks only.
    let track = |extra: &[&str]| {
        let mut args = vec![
            p("track"),
            b.as_path(),
            p("--out"),
            &take,
            p("--corrections"),
            &corr,
        ];
        args.extend(extra.iter().map(|s| p(s)));
        monocap(&args)
    };
    refused(
        &track(&[]),
        &["holds a full take", "monocap capture", "--force"],
    );
    assert_eq!(snapshot(&take), before);
    let o = track(&["--force"]);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", text(&o));
    assert!(!take.join("take.bvh").exists() && take.join("tracks.csv").exists());
}

/// The JSON events among `o`'s stderr lines.
fn events(o: &Output) -> Vec<serde_json::Value> {
    String::from_utf8_lossy(&o.stderr)
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

#[test]
fn a_take_folder_that_cannot_be_made_is_an_io_error_and_json_logs_get_errors_as_events() {
    let tmp = tempfile::tempdir().unwrap();
    let video = render(&tmp.path().join("r"), &[]);
    // sysfs refuses a new folder at its top, even to root (file permissions would not).
    let out = p("/sys/monocap-test-take");
    let o = monocap(&[p("--quiet"), p("track"), &video, p("--out"), out]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(74), "{t}");
    assert!(
        t.contains("/sys/monocap-test-take") && t.contains("cannot create the take folder"),
        "{t}"
    );
    // With --log-format json the error is an event like the progress, not a line of text.
    for cmd in ["track", "capture"] {
        let o = monocap(&[
            p(cmd),
            &video,
            p("--out"),
            out,
            p("--log-format"),
            p("json"),
        ]);
        let ev = events(&o);
        let err = ev.iter().find(|e| e["event"] == "error");
        assert!(
            err.is_some_and(|e| e["code"] == 74
                && e["message"]
                    .as_str()
                    .is_some_and(|m| m.contains("/sys/monocap-test-take"))),
            "{cmd}: {}",
            text(&o)
        );
        assert!(!text(&o).contains("monocap: error:"), "{}", text(&o));
    }
    // Bad input too, with its own code.
    let missing = tmp.path().join("missing.y4m");
    let take = tmp.path().join("take");
    let o = monocap(&[
        p("capture"),
        &missing,
        p("--out"),
        &take,
        p("--log-format"),
        p("json"),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        events(&o).iter().any(|e| e["event"] == "error"
            && e["code"] == 2
            && e["message"]
                .as_str()
                .is_some_and(|m| m.contains("missing.y4m"))),
        "{}",
        text(&o)
    );
}

/// Starts `monocap --quiet capture VIDEO --out TAKE extra…` without waiting for it.
fn spawn_capture(video: &Path, take: &Path, extra: &[&str]) -> std::process::Child {
    Command::new(common::bin())
        .args([p("--quiet"), p("capture"), video, p("--out"), take])
        .args(extra)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run monocap")
}

/// Waits (at most 20 s) until `path` exists.
fn wait_for(path: &Path) -> bool {
    let start = std::time::Instant::now();
    while !path.exists() {
        if start.elapsed() > std::time::Duration::from_secs(20) {
            return false;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    true
}

/// Sends SIGINT (what Ctrl-C sends) to `child` and returns its exit code and stderr.
fn interrupt(child: std::process::Child) -> (Option<i32>, String) {
    let pid = child.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-INT", &pid])
            .status()
            .unwrap()
            .success()
    );
    let o = child.wait_with_output().unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn a_run_into_a_take_being_written_is_refused_and_ctrl_c_leaves_the_take_as_it_was() {
    let (tmp, video, take) = captured();
    let before = snapshot(&take);
    // A run reading a FIFO waits for its first bytes with the take locked and staged, as a
    // long capture is mid-way.
    let fifo = tmp.path().join("live.y4m");
    if !mkfifo(&fifo) {
        eprintln!("skipped: no mkfifo here");
        return;
    }
    let child = spawn_capture(&fifo, &take, &["--force"]);
    assert!(
        wait_for(&take.join(".monocap-staging")),
        "the run did not start"
    );
    // Another run into the same folder is refused before it touches anything.
    let o = monocap(&[
        p("--quiet"),
        p("track"),
        &video,
        p("--out"),
        &take,
        p("--force"),
    ]);
    refused(
        &o,
        &["another monocap run is writing this take", ".monocap-lock"],
    );
    // Ctrl-C: exit 130, the take exactly as before (no staging folder, no lock file).
    let (code, err) = interrupt(child);
    assert_eq!(code, Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    assert_eq!(snapshot(&take), before);
    // A take folder the interrupted run created is removed.
    let fresh = tmp.path().join("fresh");
    let child = spawn_capture(&fifo, &fresh, &[]);
    assert!(
        wait_for(&fresh.join(".monocap-staging")),
        "the run did not start"
    );
    let (code, err) = interrupt(child);
    assert_eq!(code, Some(130), "{err}");
    assert!(!fresh.exists(), "{:?}", snapshot(&fresh));
    // And the interrupted take captures as usual afterwards.
    capture(&video, &take, &["--force"]);
}

#[test]
fn a_re_rendered_image_sequence_is_noticed_as_another_video() {
    // The manifest kept the folder's or the pattern's own size and time, which do not change
    // when a frame is rewritten: a correction re-run re-used tracks of the old frames.
    let tmp = tempfile::tempdir().unwrap();
    let r = tmp.path().join("r");
    let o = monocap(&[
        p("--quiet"),
        p("synth"),
        &common::sample(),
        p("--out"),
        &r,
        p("--start"),
        p("0.2"),
        p("--duration"),
        p("1.5"),
        p("--width"),
        p("320"),
        p("--image-height"),
        p("240"),
        p("--no-y4m"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let corr = tmp.path().join("c.csv");
    std::fs::write(&corr, "r_hand,40,100,120\n").unwrap();
    for (name, video) in [
        ("pattern", r.join("frames/frame_%05d.png")),
        ("folder", r.join("frames")),
    ] {
        let take = tmp.path().join(name);
        capture(&video, &take, &[]);
        let rerun = || {
            let o = monocap(&[
                p("capture"),
                &video,
                p("--out"),
                &take,
                p("--corrections"),
                &corr,
            ]);
            assert!(matches!(o.status.code(), Some(0 | 3)), "{}", text(&o));
            text(&o)
        };
        // The same frames: tracked again from the correction on.
        assert!(!rerun().contains("tracking from frame 0"), "{name}");
        // One frame rewritten in place (another frame's picture): from frame 0.
        let frame = r.join("frames/frame_00050.png");
        let original = std::fs::read(&frame).unwrap();
        std::thread::sleep(std::time::Duration::from_millis(20));
        std::fs::write(
            &frame,
            std::fs::read(r.join("frames/frame_00010.png")).unwrap(),
        )
        .unwrap();
        let t = rerun();
        assert!(t.contains("tracking from frame 0"), "{name}: {t}");
        std::fs::write(&frame, original).unwrap();
    }
}
