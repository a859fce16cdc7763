//! assimp (package assimp-utils) loads take.glb and take.bvh written by monocap with the
//! expected node count, animation count, channel count and duration, as monocap-testkit's
//! assimp view reads them (`assimp info` for the counts, `assimp dump` for node names and the
//! animation's duration). Skipped with a note when assimp is absent.
//!
//! The BVH half lives here because monocap-bvh's own tests do not run assimp.

mod common;

use monocap_core::Motion;
use monocap_gltf::{GlbOptions, write_glb_to};
use monocap_testkit::assimp::{AssimpView, view as assimp_view};

/// Relative tolerance on the duration: assimp's dump prints 7 significant digits, glTF key
/// times are f32 and BVH frame times are written with a few decimals.
const DURATION_REL_TOL: f64 = 1e-5;

fn assert_duration(v: &AssimpView, m: &Motion, what: &str) {
    let expected = m.duration();
    let rel = (v.duration_s() - expected).abs() / expected;
    assert!(
        rel < DURATION_REL_TOL,
        "{what}: assimp duration {} s, expected {expected} s",
        v.duration_s()
    );
}

fn check_glb(m: &Motion, scale: f64, what: &str) {
    let dir = monocap_testkit::temp_dir();
    let file = dir.path().join("take.glb");
    let options = GlbOptions {
        scale,
        key_frames: None,
        root_translation_frames: None,
        cubic: None,
    };
    write_glb_to(&file, m, "take", &options).unwrap();
    let v = assimp_view(&file);
    eprintln!("{what} (glb), assimp info:\n{}", v.info.text);
    let n = m.skeleton.len();
    // Joints + the skinned mesh's node + the "ROOT" node assimp adds above a scene with
    // two root nodes.
    assert_eq!(v.nodes, n + 2, "{what}: nodes");
    assert_eq!(v.node_names.len(), n + 2);
    assert_eq!(v.node_names[0], "ROOT");
    for j in m.skeleton.joints() {
        assert!(v.node_names.contains(&j.name), "{what}: no node {}", j.name);
    }
    assert_eq!(v.meshes, 1);
    assert_eq!(v.animations, 1);
    // assimp merges a node's rotation and translation channels into one node channel.
    assert_eq!(v.channels, n, "{what}: channels");
    // Bones are joints that some vertex is bound to: at least one, never more than joints.
    assert!(v.bones >= 1 && v.bones <= n, "{what}: bones {}", v.bones);
    assert_duration(&v, m, what);
}

#[test]
fn assimp_loads_our_glb_of_a_real_clip() {
    if !monocap_testkit::have_tool("assimp", "version") {
        return;
    }
    let Some(m) = common::cmu_window() else {
        return;
    };
    check_glb(&m, monocap_testkit::CMU_METRES_PER_UNIT, "cmu_01_01 window");
}

#[test]
fn assimp_loads_our_glb_of_a_hand_made_motion() {
    if !monocap_testkit::have_tool("assimp", "version") {
        return;
    }
    check_glb(&common::hand_made(), 1.0, "hand-made");
}

#[test]
fn assimp_loads_our_bvh_of_a_real_clip() {
    if !monocap_testkit::have_tool("assimp", "version") {
        return;
    }
    let Some(m) = common::cmu_window() else {
        return;
    };
    let dir = monocap_testkit::temp_dir();
    let file = dir.path().join("take.bvh");
    monocap_bvh::write_to(&file, &m).unwrap();
    let v = assimp_view(&file);
    eprintln!("cmu_01_01 window (bvh), assimp info:\n{}", v.info.text);
    let n = m.skeleton.len();
    let ends = m
        .skeleton
        .joints()
        .iter()
        .filter(|j| j.end_site.is_some())
        .count();
    // assimp's BVH loader makes a node per joint and per End Site ("EndSite_<joint>").
    assert_eq!(v.nodes, n + ends, "nodes");
    for j in m.skeleton.joints() {
        assert!(v.node_names.contains(&j.name), "no node {}", j.name);
        if j.end_site.is_some() {
            assert!(v.node_names.contains(&format!("EndSite_{}", j.name)));
        }
    }
    assert_eq!(v.animations, 1);
    assert_eq!(v.channels, n, "channels");
    // The BVH is re-read by monocap too, so the duration compares against what was written.
    let back = monocap_bvh::read(&file).unwrap();
    assert_eq!(back.frames.len(), m.frames.len());
    assert_duration(&v, &back, "cmu_01_01 window (bvh)");
}
