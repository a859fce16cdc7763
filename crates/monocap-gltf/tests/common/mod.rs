//! Helpers shared by this crate's integration tests: test motions (tools and shared data come
//! from monocap-testkit).
#![allow(dead_code)]

use monocap_core::glam::{DQuat, DVec3};
use monocap_core::{Channel, Joint, Motion, Pose, Skeleton};

/// Frames of the CMU clip the tests use: half a second at 120 fps keeps every importer run
/// short while still covering real, changing motion.
pub const CMU_WINDOW: usize = 60;

/// A short window of the real CMU clip 01_01 (31 joints, 120 fps), read with monocap's reader.
pub fn cmu_window() -> Option<Motion> {
    let dir = monocap_testkit::shared_data("bvh")?;
    let mut m = monocap_bvh::read(&dir.join("cmu_01_01.bvh")).unwrap_or_else(|e| panic!("{e}"));
    // Start a little into the take so the first frame is not the calibration T-pose.
    let start = 100.min(m.frames.len().saturating_sub(CMU_WINDOW));
    m.frames = m.frames[start..start + CMU_WINDOW].to_vec();
    Some(m)
}

/// CMU clip 01_01 at 24 fps (every fifth frame of 120 fps, from frame 100 on like
/// [`cmu_window`], past the calibration T-pose), `frames` of it or all: a low frame rate, so
/// reduced keys are several frames apart and interpolation carries the motion.
pub fn cmu_24fps(frames: Option<usize>) -> Option<Motion> {
    let dir = monocap_testkit::shared_data("bvh")?;
    let mut m = monocap_bvh::read(&dir.join("cmu_01_01.bvh")).unwrap_or_else(|e| panic!("{e}"));
    m.frames = m.frames.iter().skip(100).step_by(5).cloned().collect();
    m.frames.truncate(frames.unwrap_or(usize::MAX));
    m.frame_time *= 5.0;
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

/// World transforms in metres for a motion in skeleton units.
pub fn fk_metres(m: &Motion, frame: usize, scale: f64) -> Vec<(DVec3, DQuat)> {
    m.skeleton
        .world_transforms(&m.frames[frame])
        .iter()
        .map(|w| (w.position * scale, w.rotation))
        .collect()
}

/// Cubic key frames of `m` (monocap-solve's reduction at `tol_deg`) as the writer's curves.
pub fn cubic_keys(m: &Motion, tol_deg: f64) -> monocap_gltf::CubicAnimation {
    let k = monocap_solve::reduce(m, tol_deg, monocap_solve::KeyMethod::Cubic);
    monocap_gltf::CubicAnimation {
        rotations: k
            .joints
            .iter()
            .map(|j| monocap_gltf::CubicCurve {
                frames: j.frames.clone(),
                values: j.rotations.iter().map(|q| q.to_array()).collect(),
                in_tangents: j.tangents.iter().map(|t| t[0].to_array()).collect(),
                out_tangents: j.tangents.iter().map(|t| t[1].to_array()).collect(),
            })
            .collect(),
        root_translation: monocap_gltf::CubicCurve {
            frames: k.root_frames.clone(),
            values: k.root_translations.iter().map(|v| v.to_array()).collect(),
            in_tangents: k.root_tangents.iter().map(|t| t[0].to_array()).collect(),
            out_tangents: k.root_tangents.iter().map(|t| t[1].to_array()).collect(),
        },
    }
}
