//! The take writer: what it writes reads back with the same hierarchy and keys, its
//! conventions match a hand computation, and assimp (when present) sees the same rotations as
//! monocap's own forward kinematics.

mod common;

use monocap_testkit::assimp;

use monocap_core::glam::{DQuat, DVec3};
use monocap_core::rotation::angle_between;
use monocap_core::{Channel, Joint, Motion, Pose, Skeleton};
use monocap_xfile::take::{mirror_point, mirror_rotation, rotation_from_key_values};
use monocap_xfile::{KeyKind, TakeOptions, XFile, write_take};

/// Quaternion agreement asked for by the round trip: the text holds shortest round-trip
/// decimals, so only the arithmetic of mirroring and conjugating separates the two.
const QUAT_TOLERANCE: f64 = 1e-6;
/// Agreement asked of assimp's reading: it prints six decimals and works in f32.
const ASSIMP_DEGREES: f64 = 0.5;

fn cmu(frames: usize) -> Option<Motion> {
    let dir = monocap_testkit::shared_data("bvh")?;
    Some(common::read_bvh(&dir.join("cmu_01_01.bvh"), frames))
}

fn same_rotation(a: DQuat, b: DQuat) -> bool {
    a.dot(b).abs() > 1.0 - QUAT_TOLERANCE
}

#[test]
fn hand_computed_conventions() {
    // One root with offset (1, 2, 3) and a child; the root turns +90° about z (x → y).
    let j = |name: &str, parent, offset| Joint {
        name: name.into(),
        parent,
        offset,
        channels: vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation],
        end_site: None,
    };
    let sk = Skeleton::new(vec![
        j("root", None, DVec3::new(1.0, 2.0, 3.0)),
        j("tip", Some(0), DVec3::new(0.0, 1.0, 0.0)),
    ])
    .unwrap();
    let mut pose = Pose::rest(2);
    pose.rotations[0] = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
    let motion = Motion {
        skeleton: sk,
        frame_time: 1.0 / 30.0,
        frames: vec![Pose::rest(2), pose],
    };
    let text = write_take(&motion, "hand", &TakeOptions::default()).unwrap();
    // Translation in the last row, z negated (left-handed).
    assert!(
        text.contains("1.0,0.0,0.0,0.0,0.0,1.0,0.0,0.0,0.0,0.0,1.0,0.0,1.0,2.0,-3.0,1.0;;"),
        "{text}"
    );
    // Rotation about z commutes with the z mirror, and the key is the conjugate:
    // w = cos 45°, z = −sin 45°. Key time 1 = frame 1 at 30 ticks per second.
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let line = text
        .lines()
        .map(str::trim)
        .find(|l| l.starts_with("1;4;"))
        .unwrap();
    let v: Vec<f64> = line
        .trim_end_matches(';')
        .split([';', ','])
        .map(|t| t.parse().unwrap())
        .collect();
    let want = [1.0, 4.0, h, 0.0, 0.0, -h];
    assert!(
        v.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-12),
        "{line}"
    );
    assert!(text.contains("AnimTicksPerSecond {\n 30;\n}"), "{text}");
    let x = XFile::parse(text.as_bytes(), "hand.x").unwrap();
    assert_eq!(x.ticks_per_second(), Some(30));
}

#[test]
fn take_reads_back_with_the_same_hierarchy_and_keys() {
    let Some(m) = cmu(40) else { return };
    let text = write_take(&m, "walk 1", &TakeOptions::default()).unwrap();
    let x = XFile::parse(text.as_bytes(), "take.x").unwrap();
    assert_eq!(x.ticks_per_second(), Some(120));
    let frames = x.frames();
    // The scene frame, the joints in skeleton order (depth first = parents first), the body.
    assert_eq!(frames.len(), m.skeleton.len() + 2);
    assert_eq!(frames[0].name, "walk_1_scene");
    assert_eq!(frames.last().unwrap().name, "monocap_body");
    for (i, joint) in m.skeleton.joints().iter().enumerate() {
        let f = &frames[i + 1];
        assert_eq!(f.name, joint.name);
        let parent = f.parent.map(|p| frames[p].name.clone());
        let want = joint
            .parent
            .map(|p| m.skeleton.joint(p).name.clone())
            .unwrap_or("walk_1_scene".into());
        assert_eq!(parent.as_deref(), Some(want.as_str()));
        assert!((f.local().w_axis.truncate() - mirror_point(joint.offset)).length() < 1e-12);
    }
    let sets = x.animation_sets().unwrap();
    assert_eq!(sets.len(), 1);
    assert_eq!(sets[0].name.as_deref(), Some("walk_1"));
    assert_eq!(sets[0].animations.len(), m.skeleton.len());
    for (j, anim) in sets[0].animations.iter().enumerate() {
        assert_eq!(
            anim.target.as_deref(),
            Some(m.skeleton.joint(j).name.as_str())
        );
        let rot = anim
            .keys
            .iter()
            .find(|k| k.kind == KeyKind::Rotation)
            .unwrap();
        assert_eq!(rot.keys.len(), m.frames.len());
        let mut prev: Option<&[f64]> = None;
        for (f, key) in rot.keys.iter().enumerate() {
            assert_eq!(key.time as usize, f);
            let q = mirror_rotation(rotation_from_key_values(&key.values).unwrap());
            assert!(
                same_rotation(q, m.frames[f].rotations[j]),
                "joint {j} frame {f}"
            );
            if let Some(p) = prev {
                let dot: f64 = p.iter().zip(&key.values).map(|(a, b)| a * b).sum();
                assert!(
                    dot >= 0.0,
                    "keys {} and {f} of joint {j} in opposite hemispheres",
                    f - 1
                );
            }
            prev = Some(&key.values);
        }
        let pos = anim
            .keys
            .iter()
            .find(|k| k.kind == KeyKind::Position)
            .unwrap();
        if j == 0 {
            assert_eq!(pos.keys.len(), m.frames.len());
            for (f, key) in pos.keys.iter().enumerate() {
                let p = mirror_point(DVec3::from_slice(&key.values));
                assert!((p - m.frames[f].translations[0]).length() < 1e-9);
            }
        } else {
            assert_eq!(pos.keys.len(), 1);
        }
    }
    // The body mesh: one octahedron (6 vertices, 8 faces) per bone of non-zero length,
    // skinned fully to the bone's upper joint.
    let meshes = x.meshes().unwrap();
    assert_eq!(meshes.len(), 1);
    let mesh = &meshes[0];
    assert_eq!(mesh.vertices.len() % 6, 0);
    assert_eq!(mesh.faces.len(), mesh.vertices.len() / 6 * 8);
    let skinned: usize = mesh.skin_weights.iter().map(|s| s.indices.len()).sum();
    assert_eq!(skinned, mesh.vertices.len());
    // And the whole tree round-trips.
    let again = XFile::parse(x.to_text().as_bytes(), "again.x").unwrap();
    assert_eq!(again.items, x.items);
}

#[test]
fn key_frame_lists_are_honoured_and_checked() {
    let Some(m) = cmu(30) else { return };
    let opts = TakeOptions {
        key_frames: Some(vec![0, 7, 29]),
        ..Default::default()
    };
    let x = XFile::parse(write_take(&m, "k", &opts).unwrap().as_bytes(), "k.x").unwrap();
    let sets = x.animation_sets().unwrap();
    let rot = sets[0].animations[3]
        .keys
        .iter()
        .find(|k| k.kind == KeyKind::Rotation)
        .unwrap();
    assert_eq!(
        rot.keys.iter().map(|k| k.time).collect::<Vec<_>>(),
        vec![0, 7, 29]
    );
    let bad = TakeOptions {
        key_frames: Some(vec![0, 30]),
        ..Default::default()
    };
    let e = write_take(&m, "k", &bad).unwrap_err().to_string();
    assert!(e.contains("key frame 30"), "{e}");
}

#[test]
fn assimp_sees_the_take_as_monocap_does() {
    let Some(m) = cmu(24) else { return };
    if !monocap_testkit::have_tool("assimp", "version") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("take.x");
    std::fs::write(
        &path,
        write_take(&m, "take", &TakeOptions::default()).unwrap(),
    )
    .unwrap();
    let info = assimp::info(&path);
    // assimp's nodes: the scene frame, one per joint, the body frame.
    assert_eq!(info.value("Nodes"), (m.skeleton.len() + 2).to_string());
    assert_eq!(info.value("Animations"), "1");
    assert_eq!(info.value("Meshes"), "1");
    let dump = assimp::dump(&path);
    assert_eq!(dump.animations.len(), 1);
    let anim = &dump.animations[0];
    // Duration in ticks: the last key is frame 23; 120 ticks per second.
    assert_eq!(anim.duration, 23.0);
    assert_eq!(anim.ticks_per_second, 120.0);
    // assimp's local rotations (right-handed after its MakeLeftHanded step, printed x y z w)
    // composed down the chain give each joint's world rotation; compare with monocap's FK.
    let mut worst: f64 = 0.0;
    for f in [0usize, 11, 23] {
        let fk = m.skeleton.world_transforms(&m.frames[f]);
        let mut world: Vec<DQuat> = Vec::new();
        for (j, joint) in m.skeleton.joints().iter().enumerate() {
            let ch = &dump.animations[0].channels[&joint.name];
            let (t, [x, y, z, w]) = ch.rotations[f];
            assert_eq!(t, f as f64);
            let local = DQuat::from_xyzw(x, y, z, w).normalize();
            let wq = match joint.parent {
                Some(p) => world[p] * local,
                None => local,
            };
            world.push(wq);
            let deg = angle_between(wq, fk[j].rotation).to_degrees();
            worst = worst.max(deg);
            assert!(
                deg < ASSIMP_DEGREES,
                "{} frame {f}: assimp differs by {deg}°",
                joint.name
            );
        }
        // The root's position track, back in right-handed space.
        let (_, p) = dump.animations[0].channels[&m.skeleton.joint(0).name].positions[f];
        assert!((DVec3::from_array(p) - fk[0].position).length() < 1e-3);
    }
    println!("assimp vs monocap FK: worst world-rotation difference {worst:.4}°");
}

#[test]
fn assimp_sees_outward_faces() {
    let Some(m) = cmu(2) else { return };
    if !monocap_testkit::have_tool("assimp", "version") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("take.x");
    std::fs::write(
        &path,
        write_take(&m, "take", &TakeOptions::default()).unwrap(),
    )
    .unwrap();
    let obj = tmp.path().join("take.obj");
    monocap_testkit::run(
        std::process::Command::new("assimp")
            .arg("export")
            .arg(&path)
            .arg(&obj),
    );
    // The signed volume of closed counter-clockwise-outward meshes is positive; each
    // octahedron of length L and half-width wL encloses 2(wL)²L/3.
    let text = std::fs::read_to_string(&obj).unwrap();
    let mut v: Vec<DVec3> = Vec::new();
    let mut volume = 0.0;
    for line in text.lines() {
        let p: Vec<&str> = line.split_whitespace().collect();
        match p.first() {
            Some(&"v") => v.push(DVec3::new(
                p[1].parse().unwrap(),
                p[2].parse().unwrap(),
                p[3].parse().unwrap(),
            )),
            Some(&"f") => {
                let i: Vec<usize> = p[1..]
                    .iter()
                    .map(|t| t.split('/').next().unwrap().parse::<usize>().unwrap() - 1)
                    .collect();
                volume += v[i[0]].dot(v[i[1]].cross(v[i[2]])) / 6.0;
            }
            _ => {}
        }
    }
    let rest = m.skeleton.world_positions(&Pose::rest(m.skeleton.len()));
    let w = monocap_xfile::take::DEFAULT_BONE_WIDTH;
    let mut expected = 0.0;
    for (i, j) in m.skeleton.joints().iter().enumerate() {
        let mut lengths = Vec::new();
        if let Some(p) = j.parent {
            lengths.push((rest[i] - rest[p]).length());
        }
        if let Some(e) = j.end_site {
            lengths.push(e.length());
        }
        for l in lengths.into_iter().filter(|l| *l > 1e-6) {
            expected += 2.0 * (w * l).powi(2) * l / 3.0;
        }
    }
    assert!(
        (volume - expected).abs() < 1e-3 * expected,
        "signed volume {volume}, expected {expected}"
    );
}

#[test]
fn each_joint_gets_its_own_key_list() {
    // .x gives every Animation its own AnimationKey: joint j is keyed at {0, 3 + j mod 5, 39},
    // the root's position at {0, 20, 39}; assimp reads each channel with its own times.
    let Some(m) = cmu(40) else { return };
    let n = m.skeleton.len();
    let lists: Vec<Vec<usize>> = (0..n).map(|j| vec![0, 3 + j % 5, 39]).collect();
    let opts = TakeOptions {
        joint_key_frames: Some(lists.clone()),
        position_key_frames: Some(vec![0, 20, 39]),
        ..Default::default()
    };
    let text = write_take(&m, "k", &opts).unwrap();
    let x = XFile::parse(text.as_bytes(), "k.x").unwrap();
    let sets = x.animation_sets().unwrap();
    assert_eq!(sets[0].animations.len(), n);
    let times = |a: &monocap_xfile::AnimationInfo, kind: KeyKind| {
        a.keys
            .iter()
            .find(|k| k.kind == kind)
            .unwrap()
            .keys
            .iter()
            .map(|k| k.time as usize)
            .collect::<Vec<_>>()
    };
    for (j, a) in sets[0].animations.iter().enumerate() {
        assert_eq!(times(a, KeyKind::Rotation), lists[j], "joint {j}");
        let pos = if j == 0 { vec![0, 20, 39] } else { vec![0] };
        assert_eq!(times(a, KeyKind::Position), pos, "joint {j}");
        // The keyed values are the motion's at those frames.
        let rot = a.keys.iter().find(|k| k.kind == KeyKind::Rotation).unwrap();
        for (k, &f) in rot.keys.iter().zip(&lists[j]) {
            let q = rotation_from_key_values(&k.values).unwrap();
            assert!(
                same_rotation(q, mirror_rotation(m.frames[f].rotations[j])),
                "joint {j} frame {f}"
            );
        }
    }
    // Bad lists are refused with the joint's name.
    let short = TakeOptions {
        joint_key_frames: Some(lists[..n - 1].to_vec()),
        ..Default::default()
    };
    let e = write_take(&m, "k", &short).unwrap_err().to_string();
    assert!(e.contains("joint key lists"), "{e}");
    let mut bad = lists.clone();
    bad[2] = vec![0, 40];
    let e = write_take(
        &m,
        "k",
        &TakeOptions {
            joint_key_frames: Some(bad),
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains(&m.skeleton.joint(2).name) && e.contains("key frame 40"),
        "{e}"
    );
    if !monocap_testkit::have_tool("assimp", "version") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("k.x");
    std::fs::write(&path, &text).unwrap();
    let dump = assimp::dump(&path);
    let anim = &dump.animations[0];
    assert_eq!(anim.duration, 39.0);
    for (j, joint) in m.skeleton.joints().iter().enumerate() {
        let ch = &anim.channels[&joint.name];
        let t: Vec<usize> = ch.rotations.iter().map(|(t, _)| *t as usize).collect();
        assert_eq!(t, lists[j], "assimp, joint {}", joint.name);
    }
}
