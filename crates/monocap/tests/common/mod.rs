//! Shared by the command-line tests: running the binary under a time limit, what it printed,
//! and a small render of the bundled walk.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Longest one run may take; past it the run is a hang (`synth --duration 1e9` was one).
pub const TIME_LIMIT: Duration = Duration::from_secs(300);

/// The binary under test; `MONOCAP_TEST_BIN` runs the tests against another build (to see them
/// fail on one without a fix).
pub fn bin() -> PathBuf {
    std::env::var_os("MONOCAP_TEST_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_monocap")))
}

/// Runs `monocap args`; a run still going after [`TIME_LIMIT`] is killed and fails the test.
pub fn monocap<S: AsRef<OsStr>>(args: &[S]) -> Output {
    let dir = tempfile::tempdir().unwrap();
    let (out, err) = (dir.path().join("out"), dir.path().join("err"));
    let mut child = Command::new(bin())
        .args(args)
        .stdout(Stdio::from(std::fs::File::create(&out).unwrap()))
        .stderr(Stdio::from(std::fs::File::create(&err).unwrap()))
        .spawn()
        .expect("run monocap");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > TIME_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            let shown: Vec<_> = args.iter().map(|a| a.as_ref().to_string_lossy()).collect();
            panic!("monocap {shown:?} still running after {TIME_LIMIT:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output {
        status,
        stdout: std::fs::read(&out).unwrap(),
        stderr: std::fs::read(&err).unwrap(),
    }
}

/// What a run printed, stdout then stderr.
pub fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Asserts exit code 2 (bad input) with every one of `needles` in the message; returns it.
#[track_caller]
pub fn refused(o: &Output, needles: &[&str]) -> String {
    let t = text(o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    for n in needles {
        assert!(t.contains(n), "missing {n:?} in:\n{t}");
    }
    t
}

/// The walk bundled for the demo (assets/sample_walk.bvh).
pub fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/sample_walk.bvh")
}

/// Renders `seconds` of the bundled walk from 0.2 s (Y4M only, `extra` options) into `dir`;
/// returns the video.
pub fn render(dir: &Path, seconds: f64, extra: &[&str]) -> PathBuf {
    let s = seconds.to_string();
    let clip = sample();
    let mut args = vec![
        "--quiet",
        "synth",
        clip.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--no-png",
        "--start",
        "0.2",
        "--duration",
        &s,
    ];
    args.extend_from_slice(extra);
    let o = monocap(&args);
    assert!(o.status.success(), "{}", text(&o));
    dir.join("video.y4m")
}
