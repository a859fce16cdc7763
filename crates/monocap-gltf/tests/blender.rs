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
use monocap_core::rotation::{angle_between, slerp_short};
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
    compare_at(m, rows, &FRAMES, scale, (ROTATION_TOL_DEG, pos_tol), what)
}

/// [`compare`] at the given frames with the given (rotation °, position) tolerances.
fn compare_at(
    m: &Motion,
    rows: &[PoseRow],
    frames: &[usize],
    scale: f64,
    (rot_tol, pos_tol): (f64, f64),
    what: &str,
) -> (f64, f64) {
    let n = m.skeleton.len();
    assert_eq!(
        rows.len(),
        n * frames.len(),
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
            deg < rot_tol,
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
        frames.len()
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
        root_translation_frames: None,
        cubic: None,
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

/// 5 s of the CMU clip at 24 fps: long enough for real walking, short enough for one quick
/// Blender run over every frame.
const REDUCED_FRAMES: usize = 120;

/// Blender's world rotations and heads minus those of monocap's FK of `m`, per row:
/// (frame, bone, degrees, metres).
fn deviations(m: &Motion, rows: &[PoseRow], scale: f64) -> Vec<(usize, String, f64, f64)> {
    let a = DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2);
    rows.iter()
        .map(|r| {
            let j = m
                .skeleton
                .find(&r.bone)
                .expect("every Blender bone is a joint");
            let w = m.skeleton.world_transforms(&m.frames[r.frame])[j];
            let deg = angle_between(a * w.rotation * a.inverse(), r.rotation).to_degrees();
            let dist = (a * (w.position * scale) - r.head).length();
            (r.frame, r.bone.clone(), deg, dist)
        })
        .collect()
}

#[test]
fn blender_plays_reduced_linear_keys_at_every_frame() {
    // The split method's keys (slerp between samples, 0.5°) written as LINEAR samplers, the
    // root's translation keyed at the union of its rotation and translation keys: Blender's
    // pose at EVERY frame, keys or not, matches monocap's FK of the resampled keys. Blender
    // interpolates quaternion components linearly and normalises (nlerp), monocap slerps;
    // between keys a few frames apart the two differ by far less than the tolerance.
    if !monocap_testkit::have_tool("blender", "--version") {
        return;
    }
    let Some(m) = common::cmu_24fps(Some(REDUCED_FRAMES)) else {
        return;
    };
    let k = monocap_solve::reduce(&m, 0.5, monocap_solve::KeyMethod::Split);
    let mut lists: Vec<Vec<usize>> = k.joints.iter().map(|j| j.frames.clone()).collect();
    lists[0].extend(&k.root_frames);
    lists[0].sort_unstable();
    lists[0].dedup();
    let kept: usize = lists.iter().map(Vec::len).sum();
    // Slerp keys at 24 fps keep about half the frames: plenty of frames between keys.
    assert!(
        kept * 4 < 3 * m.frames.len() * lists.len(),
        "keys are sparse: {kept}"
    );
    // What monocap says the keys mean, with the root keyed at the union (slerp and lerp).
    let mut expected = k.to_motion();
    for (t, pose) in expected.frames.iter_mut().enumerate() {
        let l = &lists[0];
        let i = l.partition_point(|&f| f <= t).clamp(1, l.len() - 1);
        let (f0, f1) = (l[i - 1], l[i]);
        let u = ((t - f0) as f64 / (f1 - f0) as f64).min(1.0);
        let (a, b) = (&m.frames[f0], &m.frames[f1]);
        pose.translations[0] = a.translations[0].lerp(b.translations[0], u);
        pose.rotations[0] = slerp_short(a.rotations[0], b.rotations[0], u);
    }
    let dir = monocap_testkit::temp_dir();
    let file = dir.path().join("take.glb");
    let scale = monocap_testkit::CMU_METRES_PER_UNIT;
    let options = GlbOptions {
        scale,
        key_frames: Some(lists),
        root_translation_frames: None,
        cubic: None,
    };
    write_glb_to(&file, &m, "take", &options).unwrap();
    let all: Vec<usize> = (0..m.frames.len()).collect();
    let rows = blender::pose("glb", &file, &all, fps(&m));
    // nlerp against slerp over a chain of joints: 0.1° is ample.
    compare_at(
        &expected,
        &rows,
        &all,
        scale,
        (0.1, GLB_POSITION_TOL_M),
        "reduced LINEAR take.glb in Blender",
    );
}

#[test]
fn blender_ignores_cubic_tangents() {
    // CUBICSPLINE keys (monocap-solve's cubic reduction at 0.5°). Blender 3.4's importer keeps
    // only the key values and gives them automatic Bézier handles (io_scene_gltf2,
    // blender/imp/gltf2_blender_animation_node.py: "TODO manage tangent?"; glTF-Blender-IO
    // issue #419), so it does not play the spec's spline: at the keys it matches, between
    // them it strays far beyond the tolerance. This test records that (it fails once Blender
    // follows the tangents, and then the cubic file should be checked at every frame).
    if !monocap_testkit::have_tool("blender", "--version") {
        return;
    }
    let Some(m) = common::cmu_24fps(Some(REDUCED_FRAMES)) else {
        return;
    };
    let dir = monocap_testkit::temp_dir();
    let file = dir.path().join("take.glb");
    let scale = monocap_testkit::CMU_METRES_PER_UNIT;
    let options = GlbOptions {
        scale,
        key_frames: None,
        root_translation_frames: None,
        cubic: Some(common::cubic_keys(&m, 0.5)),
    };
    write_glb_to(&file, &m, "take", &options).unwrap();
    let all: Vec<usize> = (0..m.frames.len()).collect();
    let rows = blender::pose("glb", &file, &all, fps(&m));
    let dev = deviations(&m, &rows, scale);
    // Frame 0 and the last frame are keys of every joint: there Blender has the values.
    let last = m.frames.len() - 1;
    for (f, bone, deg, dist) in &dev {
        if *f == 0 || *f == last {
            assert!(*deg < ROTATION_TOL_DEG, "frame {f} {bone}: {deg}°");
            assert!(*dist < GLB_POSITION_TOL_M, "frame {f} {bone}: {dist} m");
        }
    }
    let worst = dev.iter().map(|d| d.2).fold(0.0, f64::max);
    let worst_m = dev.iter().map(|d| d.3).fold(0.0, f64::max);
    eprintln!(
        "cubic take.glb in Blender: worst world rotation {worst:.1}°, worst head {:.0} mm \
         over {} frames (Blender ignores the tangents)",
        worst_m * 1e3,
        m.frames.len()
    );
    assert!(
        worst > 2.0,
        "Blender now seems to follow the tangents: {worst}°"
    );
}
