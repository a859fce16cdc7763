//! Helpers shared by the integration tests: test motions and the tool probes.
#![allow(dead_code)]

use monocap_core::glam::{DQuat, DVec3};
use monocap_core::{Channel, Joint, Motion, Pose, Skeleton};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Metres per unit of the CMU BVH conversion: the CMU ASF files measure lengths in
/// inches / 0.45, and the cgspeed BVH files keep that unit (hips ≈ 17.9 units ≈ 1.0 m high).
pub const CMU_METRES_PER_UNIT: f64 = 0.0254 / 0.45;
/// Frames of the CMU clip the tests use: half a second at 120 fps keeps every importer run
/// short while still covering real, changing motion.
pub const CMU_WINDOW: usize = 60;

/// The shared real-data BVH folder, or `None` (with a printed note) when it is absent.
pub fn bvh_dir() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/bvh");
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!("note: {} is absent; skipping this test", dir.display());
        None
    }
}

/// A short window of the real CMU clip 01_01 (31 joints, 120 fps), read with monocap's reader.
pub fn cmu_window() -> Option<Motion> {
    let dir = bvh_dir()?;
    let mut m = monocap_bvh::read(&dir.join("cmu_01_01.bvh")).unwrap_or_else(|e| panic!("{e}"));
    // Start a little into the take so the first frame is not the calibration T-pose.
    let start = 100.min(m.frames.len().saturating_sub(CMU_WINDOW));
    m.frames = m.frames[start..start + CMU_WINDOW].to_vec();
    Some(m)
}

/// A small hand-made motion in metres: hips (position channels) → spine → head, and
/// hips → leg with an end site; joint `spine` also has position channels. Rotations are given
/// with alternating quaternion signs on purpose, so the writer's hemisphere fix is exercised.
pub fn hand_made() -> Motion {
    let rot = vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation];
    let mut pos_rot = vec![Channel::Xposition, Channel::Yposition, Channel::Zposition];
    pos_rot.extend(&rot);
    let j =
        |name: &str, parent, offset: [f64; 3], channels: &Vec<Channel>, end: Option<[f64; 3]>| {
            Joint {
                name: name.into(),
                parent,
                offset: DVec3::from_array(offset),
                channels: channels.clone(),
                end_site: end.map(DVec3::from_array),
            }
        };
    let skeleton = Skeleton::new(vec![
        j("hips", None, [0.0, 0.9, 0.0], &pos_rot, None),
        j("spine", Some(0), [0.0, 0.25, 0.02], &pos_rot, None),
        j(
            "head",
            Some(1),
            [0.0, 0.35, 0.0],
            &rot,
            Some([0.0, 0.2, 0.0]),
        ),
        j(
            "leg",
            Some(0),
            [0.1, -0.05, 0.0],
            &rot,
            Some([0.0, -0.8, 0.0]),
        ),
    ])
    .unwrap();
    let frames = (0..25)
        .map(|f| {
            let t = f as f64 / 24.0;
            let sign = if f % 2 == 0 { 1.0 } else { -1.0 };
            let mut p = Pose::rest(4);
            p.translations[0] = DVec3::new(0.3 * t, 0.05 * (6.0 * t).sin(), -0.5 * t);
            p.translations[1] = DVec3::new(0.0, 0.01 * t, 0.0);
            p.rotations[0] = DQuat::from_rotation_y(1.5 * t) * sign;
            p.rotations[1] =
                DQuat::from_euler(monocap_core::glam::EulerRot::ZXY, 0.4 * t, -0.3 * t, 0.2) * sign;
            p.rotations[2] = DQuat::from_rotation_x(0.8 * (4.0 * t).sin());
            // Over 200° about z in all: consecutive keys are close, but the sign flips.
            p.rotations[3] = DQuat::from_rotation_z(3.5 * t) * -sign;
            p
        })
        .collect();
    Motion {
        skeleton,
        frame_time: 1.0 / 24.0,
        frames,
    }
}

/// True when `program --version` (or `version`) runs; prints a note otherwise.
pub fn have_tool(program: &str, version_arg: &str) -> bool {
    let ok = Command::new(program)
        .arg(version_arg)
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        eprintln!("note: {program} is not installed; skipping this test");
    }
    ok
}

/// World transforms in metres for a motion in skeleton units.
pub fn fk_metres(m: &Motion, frame: usize, scale: f64) -> Vec<(DVec3, DQuat)> {
    m.skeleton
        .world_transforms(&m.frames[frame])
        .iter()
        .map(|w| (w.position * scale, w.rotation))
        .collect()
}

/// A fresh temporary folder for a test's files.
pub fn temp_dir() -> tempfile::TempDir {
    tempfile::tempdir().unwrap_or_else(|e| panic!("temporary folder: {e}"))
}

/// Runs a command and returns stdout, failing the test with stderr when it does not succeed.
pub fn run(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("run {cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed ({}):\n{}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Path helper for messages.
pub fn show(p: &Path) -> String {
    p.display().to_string()
}
