//! The written .glb read back with the `gltf` crate (an independent loader) and checked against
//! the spec's rules and against monocap's own forward kinematics: node and channel counts, key
//! times, unit and hemisphere-consistent quaternions, IBM × bind-pose world = identity, the
//! mesh's bounds and skin binding, and the animated pose equal to monocap's FK at every key.

mod common;

use gltf::animation::util::ReadOutputs;
use gltf::animation::{Interpolation, Property};
use monocap_core::Motion;
use monocap_core::glam::{DMat4, DQuat, DVec3, Mat4};
use monocap_core::rotation::angle_between;
use monocap_gltf::{GlbOptions, GltfError, write_glb};

/// f32 storage: a unit quaternion's length is off by ~1e-7; 1e-5 leaves room and still catches
/// any unnormalised value.
const UNIT_TOL: f32 = 1e-5;
/// IBM × world must be the identity to within f32 rounding of metre-sized values.
const IDENTITY_TOL: f32 = 1e-5;
/// Angle (degrees) between a stored key and monocap's rotation: f32 rounding is ~1e-5°.
const KEY_ANGLE_TOL_DEG: f64 = 1e-3;
/// Position (metres) between the file's FK and monocap's: f32 rounding over a 2 m skeleton.
const FK_POS_TOL_M: f64 = 1e-5;

struct Loaded {
    doc: gltf::Document,
    blob: Vec<u8>,
}

fn load(bytes: &[u8]) -> Loaded {
    let g = gltf::Gltf::from_slice(bytes).unwrap_or_else(|e| panic!("gltf crate: {e}"));
    let blob = g.blob.clone().expect("the GLB has a BIN chunk");
    Loaded {
        doc: g.document,
        blob,
    }
}

/// Per animated node: (times, rotations or None, translations or None).
struct Track {
    times: Vec<f32>,
    rotations: Option<Vec<[f32; 4]>>,
    translations: Option<Vec<[f32; 3]>>,
}

fn tracks(l: &Loaded, nodes: usize) -> Vec<Track> {
    let mut out: Vec<Track> = (0..nodes)
        .map(|_| Track {
            times: Vec::new(),
            rotations: None,
            translations: None,
        })
        .collect();
    let anims: Vec<_> = l.doc.animations().collect();
    assert_eq!(anims.len(), 1, "one animation");
    for ch in anims[0].channels() {
        assert_eq!(ch.sampler().interpolation(), Interpolation::Linear);
        let node = ch.target().node().index();
        let r = ch.reader(|_| Some(&l.blob[..]));
        let times: Vec<f32> = r.read_inputs().expect("inputs").collect();
        // min/max are required on sampler inputs and must match the data.
        let input = ch.sampler().input();
        let min = input.min().expect("input min")[0].as_f64().unwrap() as f32;
        let max = input.max().expect("input max")[0].as_f64().unwrap() as f32;
        assert_eq!(min, times[0]);
        assert_eq!(max, *times.last().unwrap());
        let t = &mut out[node];
        if !t.times.is_empty() {
            assert_eq!(
                t.times, times,
                "node {node}: channels share their key times"
            );
        }
        t.times = times;
        match r.read_outputs().expect("outputs") {
            ReadOutputs::Rotations(q) => {
                assert_eq!(ch.target().property(), Property::Rotation);
                t.rotations = Some(q.into_f32().collect());
            }
            ReadOutputs::Translations(p) => t.translations = Some(p.collect()),
            _ => panic!("only rotation and translation channels are written"),
        }
    }
    out
}

fn quat(xyzw: [f32; 4]) -> DQuat {
    DQuat::from_xyzw(
        xyzw[0] as f64,
        xyzw[1] as f64,
        xyzw[2] as f64,
        xyzw[3] as f64,
    )
}

/// The full check of one written motion; `keys` are the frames each joint was keyed at.
fn check(m: &Motion, scale: f64, bytes: &[u8], keys: &[Vec<usize>]) {
    let n = m.skeleton.len();
    let joints = m.skeleton.joints();

    // GLB container: the header length is the file length, chunks are 4-byte aligned.
    assert_eq!(&bytes[0..4], b"glTF");
    assert_eq!(u32::from_le_bytes(bytes[4..8].try_into().unwrap()), 2);
    assert_eq!(
        u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize,
        bytes.len()
    );
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    assert_eq!(json_len % 4, 0);
    assert_eq!(&bytes[16..20], b"JSON");
    let json = &bytes[20..20 + json_len];
    let text = std::str::from_utf8(json).unwrap();
    let value: serde_json::Value = serde_json::from_str(text.trim_end_matches(' ')).unwrap();
    assert_eq!(value["asset"]["version"], "2.0");
    let bin_at = 20 + json_len;
    assert_eq!(&bytes[bin_at + 4..bin_at + 8], b"BIN\0");

    let l = load(bytes);
    // One node per joint plus the skinned mesh's node; joint nodes come first, in order.
    let nodes: Vec<_> = l.doc.nodes().collect();
    assert_eq!(nodes.len(), n + 1);
    for (i, j) in joints.iter().enumerate() {
        assert_eq!(nodes[i].name(), Some(j.name.as_str()));
        let (t, r, s) = nodes[i].transform().decomposed();
        assert!((DVec3::from_array(t.map(f64::from)) - j.offset * scale).length() < 1e-6);
        assert_eq!(r, [0.0, 0.0, 0.0, 1.0], "rest rotation is the identity");
        assert_eq!(s, [1.0, 1.0, 1.0]);
        let children: Vec<usize> = nodes[i].children().map(|c| c.index()).collect();
        let expected: Vec<usize> = m.skeleton.children(i).collect();
        assert_eq!(children, expected, "{}: children", j.name);
    }
    let scene = l.doc.default_scene().expect("default scene");
    let roots: Vec<usize> = scene.nodes().map(|n| n.index()).collect();
    assert_eq!(roots, vec![0, n]);

    // Skin: joints in skeleton order, IBM × bind-pose world matrix = identity. The world
    // matrices are composed here from the file's own node TRS, not from monocap's FK.
    let skins: Vec<_> = l.doc.skins().collect();
    assert_eq!(skins.len(), 1);
    let skin = &skins[0];
    let skin_joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
    assert_eq!(skin_joints, (0..n).collect::<Vec<_>>());
    let ibms: Vec<[[f32; 4]; 4]> = skin
        .reader(|_| Some(&l.blob[..]))
        .read_inverse_bind_matrices()
        .expect("IBMs")
        .collect();
    assert_eq!(ibms.len(), n);
    let mut world: Vec<Mat4> = Vec::with_capacity(n);
    for (i, j) in joints.iter().enumerate() {
        let local = Mat4::from_cols_array_2d(&nodes[i].transform().matrix());
        let w = match j.parent {
            None => local,
            Some(p) => world[p] * local,
        };
        world.push(w);
    }
    for (i, ibm) in ibms.iter().enumerate() {
        assert_eq!(
            [ibm[0][3], ibm[1][3], ibm[2][3], ibm[3][3]],
            [0.0, 0.0, 0.0, 1.0],
            "IBM 4th row"
        );
        let product = Mat4::from_cols_array_2d(ibm) * world[i];
        assert!(
            product.abs_diff_eq(Mat4::IDENTITY, IDENTITY_TOL),
            "joint {i}: IBM × world = {product:?}"
        );
    }

    // Mesh: skinned, POSITION bounds match the data, every vertex bound to one joint.
    let mesh_node = &nodes[n];
    assert_eq!(mesh_node.skin().map(|s| s.index()), Some(0));
    let mesh = mesh_node.mesh().expect("mesh");
    for prim in mesh.primitives() {
        let r = prim.reader(|_| Some(&l.blob[..]));
        let pos: Vec<[f32; 3]> = r.read_positions().expect("positions").collect();
        assert!(!pos.is_empty());
        let bb = prim.bounding_box();
        for k in 0..3 {
            let lo = pos.iter().map(|p| p[k]).fold(f32::INFINITY, f32::min);
            let hi = pos.iter().map(|p| p[k]).fold(f32::NEG_INFINITY, f32::max);
            assert_eq!(
                (bb.min[k], bb.max[k]),
                (lo, hi),
                "POSITION min/max axis {k}"
            );
        }
        let js: Vec<[u16; 4]> = r.read_joints(0).expect("JOINTS_0").into_u16().collect();
        let ws: Vec<[f32; 4]> = r.read_weights(0).expect("WEIGHTS_0").into_f32().collect();
        assert_eq!(js.len(), pos.len());
        for (j, w) in js.iter().zip(&ws) {
            assert!((j[0] as usize) < n);
            assert_eq!(*w, [1.0, 0.0, 0.0, 0.0]);
        }
        let idx: Vec<u32> = r.read_indices().expect("indices").into_u32().collect();
        assert_eq!(idx.len() % 3, 0);
        assert!(idx.iter().all(|&i| (i as usize) < pos.len()));
    }

    // Animation: one rotation channel per joint, translation for the root and every joint with
    // position channels.
    let translated = joints
        .iter()
        .filter(|j| j.parent.is_none() || j.has_position())
        .count();
    let anim = l.doc.animations().next().unwrap();
    assert_eq!(anim.channels().count(), n + translated);
    let tr = tracks(&l, n + 1);
    for (j, joint) in joints.iter().enumerate() {
        let t = &tr[j];
        let expect_times: Vec<f32> = keys[j]
            .iter()
            .map(|&k| (k as f64 * m.frame_time) as f32)
            .collect();
        assert_eq!(t.times, expect_times, "{}: key times", joint.name);
        assert_eq!(t.times[0], 0.0, "times start at 0");
        assert!(
            t.times.windows(2).all(|w| w[1] > w[0]),
            "{}: times strictly increasing",
            joint.name
        );
        let rots = t.rotations.as_ref().expect("rotation channel");
        for (i, q) in rots.iter().enumerate() {
            let len = q.iter().map(|v| v * v).sum::<f32>().sqrt();
            assert!((len - 1.0).abs() < UNIT_TOL, "{}: |q| = {len}", joint.name);
            if i > 0 {
                let d: f32 = (0..4).map(|c| q[c] * rots[i - 1][c]).sum();
                assert!(
                    d >= 0.0,
                    "{}: keys {} and {i} in opposite hemispheres",
                    joint.name,
                    i - 1
                );
            }
            // x,y,z,w order: the stored key is monocap's rotation (up to sign).
            let ours = m.frames[keys[j][i]].rotations[j];
            let deg = angle_between(quat(*q), ours).to_degrees();
            assert!(deg < KEY_ANGLE_TOL_DEG, "{} key {i}: {deg}°", joint.name);
        }
        assert_eq!(
            t.translations.is_some(),
            joint.parent.is_none() || joint.has_position()
        );
    }

    // The file's pose at every frame that all joints key, composed from the file alone, equals
    // monocap's FK (scaled to metres).
    let common_frames: Vec<usize> = keys[0]
        .iter()
        .copied()
        .filter(|f| keys.iter().all(|k| k.contains(f)))
        .collect();
    assert!(!common_frames.is_empty());
    for &f in &common_frames {
        let ours = common::fk_metres(m, f, scale);
        let mut w: Vec<DMat4> = Vec::with_capacity(n);
        for (j, joint) in joints.iter().enumerate() {
            let i = keys[j].iter().position(|&k| k == f).unwrap();
            let t = &tr[j];
            let q = quat(t.rotations.as_ref().unwrap()[i]);
            let p = match &t.translations {
                Some(p) => DVec3::from_array(p[i].map(f64::from)),
                None => joint.offset * scale,
            };
            let local = DMat4::from_rotation_translation(q, p);
            w.push(match joint.parent {
                None => local,
                Some(par) => w[par] * local,
            });
            let (_, rot, pos) = w[j].to_scale_rotation_translation();
            assert!(
                (pos - ours[j].0).length() < FK_POS_TOL_M,
                "frame {f} {}: file {pos:?}, monocap {:?}",
                joint.name,
                ours[j].0
            );
            assert!(angle_between(rot, ours[j].1).to_degrees() < KEY_ANGLE_TOL_DEG);
        }
    }
}

#[test]
fn hand_made_motion_round_trips_through_the_gltf_crate() {
    let m = common::hand_made();
    let bytes = write_glb(&m, "hand", &GlbOptions::default()).unwrap();
    let keys = vec![(0..m.frames.len()).collect::<Vec<_>>(); m.skeleton.len()];
    check(&m, 1.0, &bytes, &keys);
    // The input alternates quaternion signs; the file must not (checked in `check`), and the
    // leg's 200° swing must still be there: its last key is far from its first.
    let l = load(&bytes);
    let tr = tracks(&l, m.skeleton.len() + 1);
    let leg = tr[3].rotations.as_ref().unwrap();
    let swing = angle_between(quat(leg[0]), quat(*leg.last().unwrap())).to_degrees();
    assert!(swing > 150.0, "leg swing {swing}°");
}

#[test]
fn real_cmu_clip_round_trips_through_the_gltf_crate() {
    let Some(m) = common::cmu_window() else {
        return;
    };
    let bytes = write_glb(
        &m,
        "cmu_01_01",
        &GlbOptions {
            scale: monocap_testkit::CMU_METRES_PER_UNIT,
            key_frames: None,
            root_translation_frames: None,
            cubic: None,
        },
    )
    .unwrap();
    let keys = vec![(0..m.frames.len()).collect::<Vec<_>>(); m.skeleton.len()];
    check(&m, monocap_testkit::CMU_METRES_PER_UNIT, &bytes, &keys);
    eprintln!(
        "cmu_01_01 window: {} joints, {} frames, {} bytes",
        m.skeleton.len(),
        m.frames.len(),
        bytes.len()
    );
}

#[test]
fn key_frame_lists_are_honoured() {
    let m = common::hand_made();
    let n = m.skeleton.len();
    let last = m.frames.len() - 1;
    let keys = vec![
        vec![0, 3, 7, last],
        (0..=last).collect(),
        vec![0, last],
        vec![0, 1, 2, 12, last],
    ];
    let bytes = write_glb(
        &m,
        "reduced",
        &GlbOptions {
            scale: 2.0,
            key_frames: Some(keys.clone()),
            root_translation_frames: None,
            cubic: None,
        },
    )
    .unwrap();
    check(&m, 2.0, &bytes, &keys);
    // Joints with the same list share one time accessor: 4 distinct lists here.
    let l = load(&bytes);
    let anim = l.doc.animations().next().unwrap();
    let mut inputs: Vec<usize> = anim.samplers().map(|s| s.input().index()).collect();
    inputs.sort();
    inputs.dedup();
    assert_eq!(inputs.len(), 4);
    assert_eq!(n, 4);
}

#[test]
fn the_root_translation_can_have_its_own_keys() {
    let m = common::hand_made();
    let n = m.skeleton.len();
    let last = m.frames.len() - 1;
    let rot_keys = vec![vec![0, 6, last]; n];
    let trans_keys = vec![0, 2, 4, 9, last];
    let bytes = write_glb(
        &m,
        "apart",
        &GlbOptions {
            key_frames: Some(rot_keys),
            root_translation_frames: Some(trans_keys.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    let l = load(&bytes);
    let anim = l.doc.animations().next().unwrap();
    let fps = 1.0 / m.frame_time;
    let mut seen = 0;
    for ch in anim.channels() {
        if ch.target().node().index() != 0 {
            continue;
        }
        let r = ch.reader(|_| Some(&l.blob[..]));
        let frames: Vec<usize> = r
            .read_inputs()
            .unwrap()
            .map(|t| (f64::from(t) * fps).round() as usize)
            .collect();
        match ch.target().property() {
            Property::Rotation => assert_eq!(frames, vec![0, 6, last]),
            Property::Translation => {
                assert_eq!(frames, trans_keys);
                let Some(ReadOutputs::Translations(p)) = r.read_outputs() else {
                    panic!("translations");
                };
                let p: Vec<[f32; 3]> = p.collect();
                let j = &m.skeleton.joints()[0];
                let want = j.offset + m.frames[9].translations[0];
                assert!((f64::from(p[3][0]) - want.x).abs() < 1e-5);
            }
            _ => panic!("only rotation and translation"),
        }
        seen += 1;
    }
    assert_eq!(seen, 2, "the root has a rotation and a translation channel");
    let bad = GlbOptions {
        root_translation_frames: Some(vec![0, 3]),
        ..Default::default()
    };
    assert!(
        write_glb(&m, "x", &bad)
            .unwrap_err()
            .to_string()
            .contains("root_translation_frames needs key_frames")
    );
}

#[test]
fn bad_inputs_are_refused_with_a_reason() {
    let m = common::hand_made();
    let n = m.skeleton.len();
    let with_keys = |k: Vec<Vec<usize>>| GlbOptions {
        scale: 1.0,
        key_frames: Some(k),
        root_translation_frames: None,
        cubic: None,
    };
    let msg = |r: Result<Vec<u8>, GltfError>| r.unwrap_err().to_string();
    assert_eq!(
        msg(write_glb(&m, "x", &with_keys(vec![vec![0]; n - 1]))),
        "cannot write glTF: bad options: 3 key frame lists for 4 joints"
    );
    let mut k = vec![vec![0, 5]; n];
    k[2] = vec![1, 5];
    assert_eq!(
        msg(write_glb(&m, "x", &with_keys(k))),
        "cannot write glTF: bad options: key frames of joint \"head\" must start at frame 0"
    );
    let mut k = vec![vec![0, 5]; n];
    k[1] = vec![0, 5, 5];
    assert!(msg(write_glb(&m, "x", &with_keys(k))).contains("not strictly increasing (5 then 5)"));
    let mut k = vec![vec![0, 5]; n];
    k[3] = vec![0, 25];
    assert!(msg(write_glb(&m, "x", &with_keys(k))).contains("past the last frame (24)"));
    let scale0 = GlbOptions {
        scale: 0.0,
        key_frames: None,
        root_translation_frames: None,
        cubic: None,
    };
    assert!(msg(write_glb(&m, "x", &scale0)).contains("scale 0 is not a positive number"));

    let mut empty = m.clone();
    empty.frames.clear();
    assert_eq!(
        msg(write_glb(&empty, "x", &GlbOptions::default())),
        "cannot write glTF: the motion has no frames"
    );
    let mut nan = m.clone();
    nan.frames[3].rotations[1] = DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 1.0);
    assert!(msg(write_glb(&nan, "x", &GlbOptions::default())).contains("frame 3, joint \"spine\""));
}

#[test]
fn write_glb_to_replaces_the_file_whole() {
    let m = common::hand_made();
    let dir = monocap_testkit::temp_dir();
    let path = dir.path().join("take.glb");
    std::fs::write(&path, b"old").unwrap();
    monocap_gltf::write_glb_to(&path, &m, "take", &GlbOptions::default()).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(
        bytes,
        write_glb(&m, "take", &GlbOptions::default()).unwrap()
    );
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(
            mode, 0o644,
            "an ordinary file, not the temporary file's 0600"
        );
    }
    // No temporary file is left beside it.
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(names.len(), 1);
    let err = monocap_gltf::write_glb_to(
        &dir.path().join("missing/take.glb"),
        &m,
        "take",
        &GlbOptions::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("missing/take.glb: cannot write"));
}
