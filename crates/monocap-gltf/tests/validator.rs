//! The Khronos glTF validator (npm package gltf-validator, run by monocap-testkit)
//! reports no errors and no warnings on files written from a real CMU clip and from a small
//! hand-made motion. Skipped with a note when node or the package is absent
//! (CI installs it: `npm install -g gltf-validator`).

mod common;

use monocap_gltf::{GlbOptions, write_glb_to};
use monocap_testkit::gltf_validator::validate;

/// Asserts a clean report (no errors, no warnings) of a skinned file with one animation.
fn assert_clean(report: &serde_json::Value, what: &str) {
    monocap_testkit::gltf_validator::assert_clean(report, what);
    assert_eq!(report["info"]["animationCount"], 1);
    assert_eq!(report["info"]["hasSkins"], true);
}

#[test]
fn validator_accepts_a_real_cmu_clip() {
    let Some(m) = common::cmu_window() else {
        return;
    };
    let dir = monocap_testkit::temp_dir();
    let file = dir.path().join("cmu_01_01.glb");
    let options = GlbOptions {
        scale: monocap_testkit::CMU_METRES_PER_UNIT,
        key_frames: None,
        root_translation_frames: None,
        cubic: None,
    };
    write_glb_to(&file, &m, "cmu_01_01", &options).unwrap();
    if let Some(report) = validate(&file) {
        assert_clean(&report, "cmu_01_01 window");
    }
}

#[test]
fn validator_accepts_a_hand_made_motion_with_key_lists() {
    let m = common::hand_made();
    let dir = monocap_testkit::temp_dir();
    let last = m.frames.len() - 1;
    for (name, keys) in [
        ("every_frame.glb", None),
        (
            "reduced.glb",
            Some(vec![
                vec![0, 4, last],
                (0..=last).collect(),
                vec![0],
                vec![0, 1, 9],
            ]),
        ),
    ] {
        let file = dir.path().join(name);
        let options = GlbOptions {
            scale: 1.0,
            key_frames: keys,
            root_translation_frames: None,
            cubic: None,
        };
        write_glb_to(&file, &m, "hand", &options).unwrap();
        let Some(report) = validate(&file) else {
            return;
        };
        assert_clean(&report, name);
    }
}

#[test]
fn validator_catches_a_broken_file() {
    // The check must be able to fail: a file whose rotation keys are not unit quaternions
    // (scaled after writing) must be reported. The first rotation output accessor is patched
    // in the BIN chunk.
    let m = common::hand_made();
    let mut bytes = monocap_gltf::write_glb(&m, "hand", &GlbOptions::default()).unwrap();
    let g = gltf::Gltf::from_slice(&bytes).unwrap();
    let anim = g.document.animations().next().unwrap();
    let sampler = anim.samplers().next().unwrap();
    let view = sampler.output().view().unwrap();
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let bin_start = 20 + json_len + 8;
    let at = bin_start + view.offset() + sampler.output().offset();
    for k in 0..4 {
        let i = at + 4 * k;
        let v = f32::from_le_bytes(bytes[i..i + 4].try_into().unwrap()) * 2.0;
        bytes[i..i + 4].copy_from_slice(&v.to_le_bytes());
    }
    let dir = monocap_testkit::temp_dir();
    let file = dir.path().join("broken.glb");
    std::fs::write(&file, &bytes).unwrap();
    let Some(report) = validate(&file) else {
        return;
    };
    let text = report["issues"]["messages"].to_string();
    assert!(
        report["issues"]["numErrors"].as_u64().unwrap_or(0) > 0,
        "validator missed a non-unit quaternion: {text}"
    );
    assert!(
        text.contains("ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION"),
        "{text}"
    );
}

#[test]
fn validator_accepts_edge_cases() {
    // A single frame (one key per sampler) and a skeleton that is a lone root joint (no bone:
    // the writer draws a small marker so the mesh is never empty).
    let mut one_frame = common::hand_made();
    one_frame.frames.truncate(1);
    let lone = monocap_core::Motion {
        skeleton: monocap_core::Skeleton::new(vec![monocap_core::Joint {
            name: "root".into(),
            parent: None,
            offset: monocap_core::glam::DVec3::new(0.0, 1.0, 0.0),
            channels: vec![monocap_core::Channel::Yrotation],
            end_site: None,
        }])
        .unwrap(),
        frame_time: 0.04,
        frames: (0..3)
            .map(|f| {
                let mut p = monocap_core::Pose::rest(1);
                p.rotations[0] = monocap_core::glam::DQuat::from_rotation_y(f as f64);
                p
            })
            .collect(),
    };
    let dir = monocap_testkit::temp_dir();
    for (name, m) in [("one_frame.glb", one_frame), ("lone_joint.glb", lone)] {
        let file = dir.path().join(name);
        write_glb_to(&file, &m, "edge", &GlbOptions::default()).unwrap();
        let Some(report) = validate(&file) else {
            return;
        };
        assert_clean(&report, name);
    }
}
