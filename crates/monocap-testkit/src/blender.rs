//! Blender in background mode: running a Python script, and `scripts/pose_dump.py`, which
//! imports a .glb or .bvh and prints every bone's world rotation (relative to rest) and head.

use monocap_core::glam::{DQuat, DVec3};
use std::ffi::OsStr;
use std::path::Path;
use std::process::Command;

/// Runs `blender -b --factory-startup --python SCRIPT -- ARGS…` (a Python error fails the
/// run) and returns its stdout; fails the test with Blender's output when it does not succeed.
/// The caller checks [`crate::have_tool`]`("blender", "--version")` first.
pub fn run_script<I, S>(script: &Path, args: I) -> String
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    let out = Command::new("blender")
        .args([
            "-b",
            "--factory-startup",
            "--python-exit-code",
            "1",
            "--python",
        ])
        .arg(script)
        .arg("--")
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("run blender: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    if stdout.contains("No module named 'numpy'") || stderr.contains("No module named 'numpy'") {
        panic!("Blender's glTF importer needs NumPy: install python3-numpy");
    }
    assert!(out.status.success(), "blender failed:\n{stdout}\n{stderr}");
    stdout.into_owned()
}

/// One row of pose_dump.py: a bone at a frame.
#[derive(Debug, Clone)]
pub struct PoseRow {
    /// 0-based take frame index.
    pub frame: usize,
    /// Bone name (the joint's name).
    pub bone: String,
    /// World rotation away from the bone's rest orientation, in Blender's Z-up axes.
    pub rotation: DQuat,
    /// The bone's head in world space (Blender's Z-up axes, the file's units).
    pub head: DVec3,
}

/// Imports `file` (`kind` "glb" or "bvh") into an empty Blender scene at `fps` and returns
/// every bone's pose at each of `frames` (see scripts/pose_dump.py for what is measured).
pub fn pose(kind: &str, file: &Path, frames: &[usize], fps: u32) -> Vec<PoseRow> {
    let frames: Vec<String> = frames.iter().map(|f| f.to_string()).collect();
    let stdout = run_script(
        &crate::script("pose_dump.py"),
        [
            OsStr::new(kind),
            file.as_os_str(),
            OsStr::new(&frames.join(",")),
            OsStr::new(&fps.to_string()),
        ],
    );
    let body = stdout
        .split_once("BEGIN\n")
        .and_then(|(_, rest)| rest.split_once("END"))
        .map(|(b, _)| b)
        .unwrap_or_else(|| panic!("no BEGIN/END block in Blender's output:\n{stdout}"));
    body.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 9, "{l}");
            let v = |i: usize| -> f64 { f[i].parse().unwrap_or_else(|_| panic!("{l}")) };
            PoseRow {
                frame: f[0].parse().unwrap_or_else(|_| panic!("{l}")),
                bone: f[1].to_string(),
                rotation: DQuat::from_xyzw(v(3), v(4), v(5), v(2)),
                head: DVec3::new(v(6), v(7), v(8)),
            }
        })
        .collect()
}
