//! How well the take's rest pose and the character's bind pose agree, bone by bone, after
//! the mirror, the facing turn and the mapping: the figures that say whether the built-in
//! map's pairs are the right bones and whether world-delta retargeting has a sound start.

mod common;

use monocap_core::Pose;
use monocap_core::glam::{DMat4, DVec3};
use monocap_xfile::take::mirror_point;
use monocap_xfile::{FrameInfo, JointMap, XFile};

#[test]
fn bcn_bind_pose_matches_the_cmu_rest_pose() {
    let (Some(x), Some(b)) = (
        monocap_testkit::shared_data("x"),
        monocap_testkit::shared_data("bvh"),
    ) else {
        return;
    };
    let m = common::read_bvh(&b.join("cmu_01_01.bvh"), 1);
    let ch = XFile::read(x.join("BCN_Epileptic.X")).unwrap();
    let map = JointMap::builtin_for(&m, &ch).unwrap();
    let frames = ch.frames();
    let locals: Vec<DMat4> = frames.iter().map(FrameInfo::local).collect();
    let mut world: Vec<DMat4> = Vec::new();
    for (i, f) in frames.iter().enumerate() {
        world.push(f.parent.map(|p| world[p] * locals[i]).unwrap_or(locals[i]));
    }
    let pos = |name: &str| {
        world[frames.iter().position(|f| f.name == name).unwrap()]
            .w_axis
            .truncate()
    };
    let rest = m.skeleton.world_positions(&Pose::rest(m.skeleton.len()));
    let tpos = |name: &str| mirror_point(rest[m.skeleton.find(name).unwrap()]);
    // Bones = pairs of mapped joints that are parent and child in the map's sense.
    let bones = [
        ("LeftUpLeg", "LeftLeg"),
        ("LeftLeg", "LeftFoot"),
        ("RightUpLeg", "RightLeg"),
        ("RightLeg", "RightFoot"),
        ("LeftArm", "LeftForeArm"),
        ("LeftForeArm", "LeftHand"),
        ("RightArm", "RightForeArm"),
        ("RightForeArm", "RightHand"),
        ("Hips", "Head"),
        ("LeftUpLeg", "RightUpLeg"),
        ("LeftArm", "RightArm"),
    ];
    let up = DVec3::Y;
    let mut between = std::collections::HashMap::new();
    for (a, b) in bones {
        let c = (pos(&map.joints[b]) - pos(&map.joints[a])).normalize();
        let t = (tpos(b) - tpos(a)).normalize();
        between.insert((a, b), c.angle_between(t).to_degrees());
        println!(
            "{a:>12}→{b:<12} character {:>6.1}° from up, take {:>6.1}° from up; between them {:>6.1}°",
            c.angle_between(up).to_degrees(),
            t.angle_between(up).to_degrees(),
            c.angle_between(t).to_degrees()
        );
    }
    // Both stand up y and face the same way once mirrored (hip and shoulder lines agree, and
    // no turn is needed here), so the mapped bones are the right ones ...
    assert!(between[&("Hips", "Head")] < 5.0);
    assert!(between[&("LeftUpLeg", "RightUpLeg")] < 5.0);
    assert!(between[&("LeftArm", "RightArm")] < 5.0);
    for leg in [("LeftUpLeg", "LeftLeg"), ("RightLeg", "RightFoot")] {
        assert!(between[&leg] < 30.0, "{leg:?}");
    }
    // ... but BCN is bound with hanging arms and CMU rests in a T-pose: the reason for
    // ApplyOptions::align_rest_directions.
    for arm in [("LeftArm", "LeftForeArm"), ("RightForeArm", "RightHand")] {
        assert!(between[&arm] > 60.0, "{arm:?}");
    }
}
