//! Blender (3.4, the distribution's package) imports take.glb and take.bvh written by monocap;
//! every joint's world rotation and world position at several frames of a real CMU clip must
//! match monocap's own forward kinematics within 0.5° (and 1 mm for glTF's metres).
//!
//! What is compared (monocap-testkit's scripts/pose_dump.py computes it inside Blender): for each bone,
//! `pose world × rest world⁻¹`, which cancels the constant rest correction Blender gives bones
//! so they point at a child, leaving the joint's world rotation away from its rest orientation;
//! monocap's rest orientation is the identity, so that is exactly monocap's world rotation. Both
//! importers convert glTF's/BVH's +Y up to Blender's +Z up (BVH with the importer's default
//! axis_forward = -Z, axis_up = Y), i.e. a +90° rotation A about x: Blender's rotation must be
//! A·R·A⁻¹ and its joint heads A·p. One Blender run per format checks every joint at every
//! listed frame. Skipped with a note when Blender is absent.

mod common;

use monocap_core::Motion;
use monocap_core::glam::DQuat;
use monocap_core::rotation::angle_between;
use monocap_gltf::{GlbOptions, write_glb_to};
use monocap_testkit::blender::{self, PoseRow};

/// The tolerance for world rotations read back from Blender.
const ROTATION_TOL_DEG: f64 = 0.5;
/// glTF positions (metres): Blender works in f32 and the script prints 7 decimals.
const GLB_POSITION_TOL_M: f64 = 1e-3;
/// BVH positions (CMU units ≈ 5.6 cm): the same 1 mm, in those units.
const BVH_POSITION_TOL_UNITS: f64 = 1e-3 / monocap_testkit::CMU_METRES_PER_UNIT;
/// Frames of the CMU window checked: the ends and two in between.
const FRAMES: [usize; 4] = [0, 17, 31, 59];

/// Compares Blender's rows with monocap's FK (positions times `scale`); returns the worst
/// rotation (degrees) and position differences.
fn compare(m: &Motion, rows: &[PoseRow], scale: f64, pos_tol: f64, what: &str) -> (f64, f64) {
    let n = m.skeleton.len();
    assert_eq!(
        rows.len(),
        n * FRAMES.len(),
        "{what}: one row per bone and frame"
    );
    // glTF/BVH +Y up → Blender +Z up.
    let a = DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2);
    let (mut worst_deg, mut worst_pos) = (0.0f64, 0.0f64);
    // The largest rotation checked: the comparison only means something if poses are not all
    // near the identity.
    let mut largest_deg = 0.0f64;
    for r in rows {
        let j = m
            .skeleton
            .find(&r.bone)
            .unwrap_or_else(|| panic!("{what}: Blender bone {} is no joint", r.bone));
        let w = m.skeleton.world_transforms(&m.frames[r.frame])[j];
        let expected = a * w.rotation * a.inverse();
        let deg = angle_between(expected, r.rotation).to_degrees();
        largest_deg = largest_deg.max(angle_between(expected, DQuat::IDENTITY).to_degrees());
        let dist = (a * (w.position * scale) - r.head).length();
        worst_deg = worst_deg.max(deg);
        worst_pos = worst_pos.max(dist);
        assert!(
            deg < ROTATION_TOL_DEG,
            "{what}: frame {} {}: rotation off by {deg}°",
            r.frame,
            r.bone
        );
        assert!(
            dist < pos_tol,
            "{what}: frame {} {}: head off by {dist}",
            r.frame,
            r.bone
        );
    }
    eprintln!(
        "{what}: {} bones × {} frames; worst rotation {worst_deg:.2e}°, worst position \
         {worst_pos:.2e}; largest world rotation checked {largest_deg:.1}°",
        n,
        FRAMES.len()
    );
    assert!(largest_deg > 30.0, "{what}: the clip hardly moves");
    (worst_deg, worst_pos)
}

fn fps(m: &Motion) -> u32 {
    let fps = m.fps().round();
    assert!((m.fps() - fps).abs() < 1e-3, "an integer frame rate");
    fps as u32
}

#[test]
fn blender_imports_our_glb_with_monocaps_world_rotations() {
    if !monocap_testkit::have_tool("blender", "--version") {
        return;
    }
    let Some(m) = common::cmu_window() else {
        return;
    };
    let dir = monocap_testkit::temp_dir();
    let file = dir.path().join("take.glb");
    let scale = monocap_testkit::CMU_METRES_PER_UNIT;
    let options = GlbOptions {
        scale,
        key_frames: None,
    };
    write_glb_to(&file, &m, "take", &options).unwrap();
    let rows = blender::pose("glb", &file, &FRAMES, fps(&m));
    compare(&m, &rows, scale, GLB_POSITION_TOL_M, "take.glb in Blender");
}

#[test]
fn blender_imports_our_bvh_with_monocaps_world_rotations() {
    if !monocap_testkit::have_tool("blender", "--version") {
        return;
    }
    let Some(m) = common::cmu_window() else {
        return;
    };
    let dir = monocap_testkit::temp_dir();
    let file = dir.path().join("take.bvh");
    monocap_bvh::write_to(&file, &m).unwrap();
    let rows = blender::pose("bvh", &file, &FRAMES, fps(&m));
    compare(
        &m,
        &rows,
        1.0,
        BVH_POSITION_TOL_UNITS,
        "take.bvh in Blender",
    );
}
