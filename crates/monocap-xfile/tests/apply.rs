//! Applying a CMU take onto the real characters: everything the character had survives
//! untouched, one AnimationSet is added, the take's rest pose lands on the bind pose, and each
//! mapped bone turns by the same angle as the take's joint.

mod common;

use monocap_testkit::assimp;

use monocap_core::glam::{DMat4, DQuat, DVec3};
use monocap_core::rotation::angle_between;
use monocap_core::{Motion, Pose};
use monocap_xfile::take::rotation_from_key_values;
use monocap_xfile::take::{mirror_point, mirror_rotation};
use monocap_xfile::{
    AnimationSetInfo, ApplyOptions, FrameInfo, Item, JointMap, KeyKind, XFile, apply, apply_with,
};

/// Agreement between the character's bone rotation and the take's: the characters' bind
/// matrices are orthonormal only to their six decimals (~1e-6 rad ≈ 6e-5°), which the
/// rotation extracted from them carries.
const ANGLE_TOLERANCE_DEG: f64 = 1e-3;
/// The characters' matrices hold six decimals, so they are orthonormal only to about 1e-6;
/// keys (scale, rotation, translation) cannot carry that residue, so the rest pose matches
/// the bind matrices to this much.
const BIND_TOLERANCE: f64 = 1e-5;
/// Agreement asked of assimp's reading (it works in f32 and prints six decimals).
const ASSIMP_DEGREES: f64 = 0.5;
/// Positional agreement with assimp, as a fraction of the character's largest bone offset.
const ASSIMP_POSITION: f64 = 1e-3;

fn inputs(frames: usize) -> Option<(std::path::PathBuf, Motion)> {
    let x = monocap_testkit::shared_data("x")?;
    let bvh = monocap_testkit::shared_data("bvh")?;
    Some((x, common::read_bvh(&bvh.join("cmu_01_01.bvh"), frames)))
}

/// The character's world matrices at key `k` of `set` (frames not animated keep their bind
/// transform), computed from the keys as read back.
fn world_at(frames: &[FrameInfo], set: &AnimationSetInfo, k: usize) -> Vec<DMat4> {
    let mut locals: Vec<DMat4> = frames.iter().map(FrameInfo::local).collect();
    for a in &set.animations {
        let f = frames
            .iter()
            .position(|f| Some(f.name.as_str()) == a.target.as_deref())
            .unwrap();
        let (mut s, mut r, mut t) = locals[f].to_scale_rotation_translation();
        for block in &a.keys {
            let key = &block.keys[k.min(block.keys.len() - 1)];
            match block.kind {
                KeyKind::Rotation => r = rotation_from_key_values(&key.values).unwrap(),
                KeyKind::Position => t = DVec3::from_slice(&key.values),
                KeyKind::Scale => s = DVec3::from_slice(&key.values),
                KeyKind::Matrix => panic!("apply writes no matrix keys"),
            }
        }
        locals[f] = DMat4::from_scale_rotation_translation(s, r, t);
    }
    let mut world: Vec<DMat4> = Vec::new();
    for (i, f) in frames.iter().enumerate() {
        let w = match f.parent {
            Some(p) => world[p] * locals[i],
            None => locals[i],
        };
        world.push(w);
    }
    world
}

fn rotation(m: DMat4) -> DQuat {
    m.to_scale_rotation_translation().1
}

/// Checks everything the original had is still there, unchanged and in order, and returns
/// the one new AnimationSet read back from the written text.
fn check_preserved(original: &XFile, applied: &XFile, take: &str) -> AnimationSetInfo {
    assert_eq!(applied.items.len(), original.items.len() + 1);
    assert_eq!(&applied.items[..original.items.len()], &original.items[..]);
    let Item::Object(new) = applied.items.last().unwrap() else {
        panic!("new item is not an object")
    };
    assert_eq!(new.template, "AnimationSet");
    assert_eq!(new.name.as_deref(), Some(take));
    // Through text and back: meshes (with their skin weights), frames and the old sets are
    // the same subtrees as in the original.
    let back = XFile::parse(applied.to_text().as_bytes(), "applied.x").unwrap();
    let subtrees = |x: &XFile, t: &str| {
        x.all_objects()
            .into_iter()
            .filter(|o| o.template == t)
            .cloned()
            .collect::<Vec<_>>()
    };
    for t in ["Mesh", "SkinWeights", "Material", "Frame"] {
        assert_eq!(subtrees(&back, t), subtrees(original, t), "{t}");
    }
    let old_sets = subtrees(original, "AnimationSet");
    let new_sets = subtrees(&back, "AnimationSet");
    assert_eq!(&new_sets[..old_sets.len()], &old_sets[..]);
    assert_eq!(back.meshes().unwrap(), original.meshes().unwrap());
    back.animation_sets().unwrap().pop().unwrap()
}

#[test]
fn cmu_walk_onto_bcn_epileptic() {
    let Some((dir, mut m)) = inputs(30) else {
        return;
    };
    let character = XFile::read(dir.join("BCN_Epileptic.X")).unwrap();
    let map = JointMap::builtin_for(&m, &character).expect("a built-in map fits CMU onto BCN");
    assert_eq!(map.name, "cmu-bcn");
    // Frame 0 is the take's rest pose, so it must land exactly on the bind pose.
    m.frames.insert(0, Pose::rest(m.skeleton.len()));
    m.frames[0].translations[0] = m.frames[1].translations[0];
    let applied = apply(&character, &m, &map, "walk").unwrap();
    let set = check_preserved(&character, &applied, "walk");
    assert_eq!(set.animations.len(), map.joints.len());
    assert_eq!(map.joints.len(), 23);
    let frames = character.frames();
    let bind: Vec<DMat4> = world_at(
        &frames,
        &AnimationSetInfo {
            name: None,
            animations: vec![],
        },
        0,
    );
    // Key times: 4800 ticks per second (the file's), 120 fps → 40 ticks per frame.
    let rot = set.animations[0]
        .keys
        .iter()
        .find(|k| k.kind == KeyKind::Rotation)
        .unwrap();
    assert_eq!(rot.keys.len(), m.frames.len());
    assert_eq!(rot.keys[1].time, 40);
    let at_rest = world_at(&frames, &set, 0);
    for (a, b) in at_rest.iter().zip(&bind) {
        assert!(
            a.abs_diff_eq(*b, BIND_TOLERANCE),
            "rest pose is not the bind pose: {a} vs {b}"
        );
    }
    let rest = m.skeleton.world_transforms(&m.frames[0]);
    for k in [5usize, 17, 30] {
        let w = world_at(&frames, &set, k);
        let fk = m.skeleton.world_transforms(&m.frames[k]);
        for (take_joint, frame) in &map.joints {
            let j = m.skeleton.find(take_joint).unwrap();
            let f = frames.iter().position(|fr| &fr.name == frame).unwrap();
            let char_turn = angle_between(rotation(w[f]), rotation(bind[f])).to_degrees();
            let take_turn = angle_between(fk[j].rotation, rest[j].rotation).to_degrees();
            assert!(
                (char_turn - take_turn).abs() < ANGLE_TOLERANCE_DEG,
                "{take_joint}→{frame} at key {k}: character turns {char_turn}°, take {take_turn}°"
            );
        }
    }
}

const WUSON_MAP: &str = r#"
name = "cmu onto wuson"
[joints]
Hips = "Root"
LeftUpLeg = "HindLeg_L_01"
LeftLeg = "HindLeg_L_02"
LeftFoot = "HindLeg_L_03"
RightUpLeg = "HindLeg_R_01"
RightLeg = "HindLeg_R_02"
RightFoot = "HindLeg_R_03"
Spine = "Spine_Front02"
Neck = "Neck"
LeftArm = "ForeLeg_L_01"
LeftForeArm = "ForeLeg_L_02"
LeftHand = "ForeLeg_L_03"
RightArm = "ForeLeg_R_01"
RightForeArm = "ForeLeg_R_02"
"#;

#[test]
fn cmu_walk_onto_testwuson_through_a_user_map() {
    let Some((dir, m)) = inputs(20) else { return };
    let character = XFile::read(dir.join("Testwuson.X")).unwrap();
    assert!(JointMap::builtin_for(&m, &character).is_none());
    let map = JointMap::from_toml_str(WUSON_MAP, "wuson.toml").unwrap();
    assert_eq!(map.name, "cmu onto wuson");
    let applied = apply(&character, &m, &map, "cmu walk").unwrap();
    let set = check_preserved(&character, &applied, "cmu_walk");
    assert_eq!(set.animations.len(), 14);
    let sets = applied.animation_sets().unwrap();
    let names: Vec<_> = sets.iter().map(|s| s.name.clone().unwrap()).collect();
    assert_eq!(names, ["Wuson_Run", "Wuson_Walk", "Wuson_Bind", "cmu_walk"]);
    // A key list from key reduction: times are the frames' ticks (4800 / 120 = 40 per frame).
    let options = ApplyOptions {
        key_frames: Some(vec![0, 5, 19]),
        ..Default::default()
    };
    let keyed = apply_with(&character, &m, &map, "keyed", &options).unwrap();
    let set = keyed.animation_sets().unwrap().pop().unwrap();
    let rot = set.animations[0]
        .keys
        .iter()
        .find(|k| k.kind == KeyKind::Rotation)
        .unwrap();
    assert_eq!(
        rot.keys.iter().map(|k| k.time).collect::<Vec<_>>(),
        [0, 200, 760]
    );
    // Writing goes to a new file; the character file is not touched.
    let before = std::fs::read(dir.join("Testwuson.X")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    applied.write(tmp.path().join("wuson_walk.x")).unwrap();
    assert_eq!(std::fs::read(dir.join("Testwuson.X")).unwrap(), before);
}

#[test]
fn bad_maps_are_reported() {
    let Some((dir, m)) = inputs(2) else { return };
    let character = XFile::read(dir.join("Testwuson.X")).unwrap();
    let map = JointMap::from_toml_str("[joints]\nHips = \"NoSuchFrame\"\n", "bad.toml").unwrap();
    let e = apply(&character, &m, &map, "t")
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("NoSuchFrame") && e.contains("Hips"), "{e}");
    let map = JointMap::from_toml_str("[joints]\nNoSuchJoint = \"Root\"\n", "bad.toml").unwrap();
    let e = apply(&character, &m, &map, "t")
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("NoSuchJoint"), "{e}");
    let e = JointMap::from_toml_str("[joint]\nHips = \"Root\"\n", "typo.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("typo.toml"), "{e}");
    // By name alone only CMU's Neck finds a frame (Wuson's Neck).
    let by_name = apply(&character, &m, &JointMap::by_name(), "t").unwrap();
    let sets = by_name.animation_sets().unwrap();
    let last = sets.last().unwrap();
    assert_eq!(last.animations.len(), 1);
    assert_eq!(last.animations[0].target.as_deref(), Some("Neck"));
    let bcn = XFile::read(dir.join("BCN_Epileptic.X")).unwrap();
    // On BCN only CMU's Head is named like a frame (the head mesh's frame).
    let by_name = apply(&bcn, &m, &JointMap::by_name(), "t").unwrap();
    let last = by_name.animation_sets().unwrap().pop().unwrap();
    assert_eq!(last.animations.len(), 1);
    assert_eq!(last.animations[0].target.as_deref(), Some("Head"));
    let mut lone = m.clone();
    lone.skeleton = monocap_core::Skeleton::new(vec![monocap_core::Joint {
        name: "Nothing_Like_A_Frame".into(),
        ..m.skeleton.joint(0).clone()
    }])
    .unwrap();
    for p in &mut lone.frames {
        p.rotations.truncate(1);
        p.translations.truncate(1);
    }
    match apply(&bcn, &lone, &JointMap::by_name(), "t") {
        Ok(_) => panic!("the joint matches no frame"),
        Err(e) => assert!(e.to_string().contains("no take joint matches"), "{e}"),
    }
    let map = JointMap::from_toml_str(WUSON_MAP, "wuson.toml").unwrap();
    let e = apply(&character, &m, &map, "Wuson_Run")
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("already has an AnimationSet named Wuson_Run"),
        "{e}"
    );
}

#[test]
fn assimp_loads_the_applied_characters_with_the_originals_meshes_and_bones() {
    let Some((dir, m)) = inputs(24) else { return };
    if !monocap_testkit::have_tool("assimp", "version") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    for (file, map) in [
        ("BCN_Epileptic.X", None),
        (
            "Testwuson.X",
            Some(JointMap::from_toml_str(WUSON_MAP, "wuson.toml").unwrap()),
        ),
    ] {
        let character = XFile::read(dir.join(file)).unwrap();
        let map = map.unwrap_or_else(|| JointMap::builtin_for(&m, &character).unwrap());
        let applied = apply(&character, &m, &map, "take").unwrap();
        let out = tmp.path().join(format!("applied_{file}"));
        applied.write(&out).unwrap();
        let a = assimp::info(&dir.join(file));
        let b = assimp::info(&out);
        for key in ["Nodes", "Meshes", "Bones", "Vertices", "Faces"] {
            assert_eq!(a.value(key), b.value(key), "{file} {key}");
        }
        let before: usize = a.value("Animations").parse().unwrap();
        assert_eq!(b.value("Animations"), (before + 1).to_string(), "{file}");
        let dump = assimp::dump(&out);
        let last = dump.animations.last().unwrap();
        assert_eq!(last.name, "take");
        // 24 frames at 120 fps in 4800 ticks per second: the last key is at 23 × 40 ticks.
        assert_eq!(
            (last.duration, last.ticks_per_second),
            (920.0, 4800.0),
            "{file}"
        );
        // assimp's world transforms of the driven frames (right-handed, from its own reading
        // of the matrices and keys) against ours (left-handed, mirrored back).
        let frames = character.frames();
        let set = applied.animation_sets().unwrap().pop().unwrap();
        let anim = dump.animations.len() - 1;
        let size = frames
            .iter()
            .map(|f| f.local().w_axis.truncate().length())
            .fold(0.0, f64::max);
        let (mut worst_deg, mut worst_pos): (f64, f64) = (0.0, 0.0);
        for k in [0usize, 9, 23] {
            let ours = world_at(&frames, &set, k);
            let theirs = dump.world_at(anim, k);
            for frame in map.joints.values() {
                let f = frames.iter().position(|fr| &fr.name == frame).unwrap();
                let a = theirs[dump.node(frame)];
                let deg =
                    angle_between(rotation(a), mirror_rotation(rotation(ours[f]))).to_degrees();
                let pos = (a.w_axis.truncate() - mirror_point(ours[f].w_axis.truncate())).length();
                worst_deg = worst_deg.max(deg);
                worst_pos = worst_pos.max(pos / size);
                assert!(deg < ASSIMP_DEGREES, "{file} {frame} key {k}: {deg}°");
                assert!(
                    pos < ASSIMP_POSITION * size,
                    "{file} {frame} key {k}: {pos}"
                );
            }
        }
        println!(
            "{file}: assimp vs monocap world transforms: worst {worst_deg:.4}°, {worst_pos:.2e} of the largest offset"
        );
    }
}

#[test]
fn aligned_rest_directions_make_each_bone_point_like_the_actors() {
    let Some((dir, m)) = inputs(40) else { return };
    let character = XFile::read(dir.join("BCN_Epileptic.X")).unwrap();
    let map = JointMap::builtin_for(&m, &character).unwrap();
    let options = ApplyOptions {
        align_rest_directions: true,
        ..Default::default()
    };
    let applied = apply_with(&character, &m, &map, "walk", &options).unwrap();
    let set = check_preserved(&character, &applied, "walk");
    let frames = character.frames();
    let frame = |take_joint: &str| {
        frames
            .iter()
            .position(|f| f.name == map.joints[take_joint])
            .unwrap()
    };
    // Bones whose upper joint's first mapped child in the take is the lower joint. The angle
    // from the vertical is unchanged by the mirror and by the turn about the vertical, so it
    // must agree between the character and the take at every frame.
    let bones = [
        ("LeftUpLeg", "LeftLeg"),
        ("LeftLeg", "LeftFoot"),
        ("RightLeg", "RightFoot"),
        ("LeftArm", "LeftForeArm"),
        ("LeftForeArm", "LeftHand"),
        ("RightArm", "RightForeArm"),
        ("RightForeArm", "RightHand"),
    ];
    let mut worst: f64 = 0.0;
    for k in [0usize, 13, 39] {
        let w = world_at(&frames, &set, k);
        let fk = m.skeleton.world_positions(&m.frames[k]);
        for (a, b) in bones {
            let c = w[frame(b)].w_axis.truncate() - w[frame(a)].w_axis.truncate();
            let t = mirror_point(fk[m.skeleton.find(b).unwrap()] - fk[m.skeleton.find(a).unwrap()]);
            let (ca, ta) = (
                c.angle_between(DVec3::Y).to_degrees(),
                t.angle_between(DVec3::Y).to_degrees(),
            );
            worst = worst.max((ca - ta).abs());
            assert!(
                (ca - ta).abs() < ANGLE_TOLERANCE_DEG,
                "{a}→{b} key {k}: character {ca}° from up, take {ta}°"
            );
        }
    }
    println!("aligned: worst bone angle-from-vertical difference {worst:.2e}°");
    // Without alignment the arms keep BCN's hanging bind pose as their start, 80° and more
    // away from the actor's.
    let plain = apply(&character, &m, &map, "walk").unwrap();
    let set = check_preserved(&character, &plain, "walk");
    let w = world_at(&frames, &set, 0);
    let fk = m.skeleton.world_positions(&m.frames[0]);
    let c = w[frame("LeftForeArm")].w_axis.truncate() - w[frame("LeftArm")].w_axis.truncate();
    let t = mirror_point(
        fk[m.skeleton.find("LeftForeArm").unwrap()] - fk[m.skeleton.find("LeftArm").unwrap()],
    );
    let gap = (c.angle_between(DVec3::Y) - t.angle_between(DVec3::Y))
        .to_degrees()
        .abs();
    println!("bind-pose mode: left upper arm {gap:.1}° from the actor's at frame 0");
    assert!(gap > 20.0, "{gap}");
}

#[test]
fn the_max_friendly_cmu_rig_has_its_own_built_in_map() {
    let (Some(x), Some(b)) = (
        monocap_testkit::shared_data("x"),
        monocap_testkit::shared_data("bvh"),
    ) else {
        return;
    };
    let m = common::read_bvh(&b.join("cmu_131_01.bvh"), 10);
    let character = XFile::read(x.join("BCN_Epileptic.X")).unwrap();
    let map = JointMap::builtin_for(&m, &character).unwrap();
    assert_eq!(map.name, "cmu-max-bcn");
    let applied = apply(&character, &m, &map, "hop").unwrap();
    let set = check_preserved(&character, &applied, "hop");
    assert_eq!(set.animations.len(), map.joints.len());
    // Neither built-in map fits a character without BCN's frames.
    let wuson = XFile::read(x.join("Testwuson.X")).unwrap();
    assert!(JointMap::builtin_for(&m, &wuson).is_none());
    assert!(JointMap::builtin_named("cmu-bcn").is_some());
    assert_eq!(JointMap::default_for(&m, &character).name, "cmu-max-bcn");
    assert_eq!(JointMap::default_for(&m, &wuson), JointMap::by_name());
}
