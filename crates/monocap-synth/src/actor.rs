//! The actor as the renderer poses it: the skeleton scaled to metres, the init T-pose facing the
//! camera, and the timeline (T-pose, blend, then the real motion) that gives a pose per frame.

use monocap_core::glam::{DQuat, DVec3};
use monocap_core::{MarkerSet, Motion, Pose, Skeleton, rotation::slerp_short};

/// Where a marker name says its limb points in the T-pose (image-facing, actor's own sides).
fn tpose_direction(parent_marker: &str, child_marker: &str) -> Option<DVec3> {
    let side = |n: &str| {
        if n.starts_with("l_") {
            Some(1.0)
        } else if n.starts_with("r_") {
            Some(-1.0)
        } else {
            None
        }
    };
    let role = |n: &str| n.split_once('_').map(|x| x.1).unwrap_or(n).to_string();
    let (p, c) = (role(parent_marker), role(child_marker));
    let s = side(child_marker)?;
    match (p.as_str(), c.as_str()) {
        // Actor faces +z with its left on +x (the BVH rest convention of the CMU rigs).
        ("shoulder", "elbow") | ("elbow", "hand") => Some(DVec3::new(s, 0.0, 0.0)),
        ("hip", "knee") | ("knee", "foot") => Some(DVec3::new(0.0, -1.0, 0.0)),
        _ => None,
    }
}

/// The T-pose local rotations: rest pose with the torso upright (shoulders over the hips), the
/// arms straight out sideways and the legs straight down, facing +z; built from the bone lengths
/// alone.
pub fn tpose(skeleton: &Skeleton, markers: &MarkerSet, sites: &[Vec<usize>]) -> Pose {
    let mut pose = Pose::rest(skeleton.len());
    stand_upright(skeleton, markers, sites, &mut pose);
    // Limbs in parents-first order of their parent site joint, so a shoulder is set before its elbow.
    let mut limbs: Vec<(usize, usize, DVec3)> = markers
        .limbs
        .iter()
        .filter_map(|l| {
            let (ps, cs) = (&sites[l.parent], &sites[l.child]);
            if ps.len() != 1 || cs.len() != 1 {
                return None;
            }
            let d = tpose_direction(
                &markers.markers[l.parent].name,
                &markers.markers[l.child].name,
            )?;
            Some((ps[0], cs[0], d))
        })
        .collect();
    limbs.sort_by_key(|l| l.0);
    for (joint, descendant, dir) in limbs {
        let world = skeleton.world_transforms(&pose);
        let current = world[descendant].position - world[joint].position;
        if current.length() < 1e-9 {
            continue;
        }
        let parent_rot = skeleton
            .joint(joint)
            .parent
            .map(|p| world[p].rotation)
            .unwrap_or(DQuat::IDENTITY);
        let arc = DQuat::from_rotation_arc(current.normalize(), dir);
        let new_world = arc * world[joint].rotation;
        pose.rotations[joint] = (parent_rot.conjugate() * new_world).normalize();
    }
    pose
}

/// Turns the spine so the shoulders' midpoint stands straight over the hips' (no lean toward or
/// away from the camera), as an actor told to stand in a T-pose does. A rig's rest pose need not:
/// the CMU rigs rest with the shoulder joints 6–9 cm behind the hip joints (their ASF bone
/// directions, not a posture), and an init pose that leans where no image can show it would
/// put that lean into every solved frame. No-op for a set without shoulder and hip markers.
fn stand_upright(skeleton: &Skeleton, markers: &MarkerSet, sites: &[Vec<usize>], pose: &mut Pose) {
    let joints_of = |names: &[&str]| -> Vec<usize> {
        names
            .iter()
            .filter_map(|n| markers.find(n))
            .flat_map(|m| sites[m].iter().copied())
            .collect()
    };
    let shoulders = joints_of(&["l_shoulder", "r_shoulder"]);
    let hips = joints_of(&["l_hip", "r_hip", "hip"]);
    let (Some(&shoulder), false) = (shoulders.first(), hips.is_empty()) else {
        return;
    };
    let ancestors = |j: usize| {
        std::iter::successors(Some(j), |&k| skeleton.joint(k).parent).collect::<Vec<_>>()
    };
    let hip_chains: Vec<Vec<usize>> = hips.iter().map(|&h| ancestors(h)).collect();
    // The pivot is the lowest spine joint: the highest ancestor of a shoulder that no hip hangs
    // from, so turning it moves the whole upper body and nothing below the waist.
    let Some(pivot) = ancestors(shoulder)
        .into_iter()
        .take_while(|j| !hip_chains.iter().any(|c| c.contains(j)))
        .last()
    else {
        return;
    };
    // It must carry both shoulders and be neither of them: arms hung straight off the root have
    // no spine joint to turn.
    if shoulders
        .iter()
        .any(|&s| s == pivot || !ancestors(s).contains(&pivot))
    {
        return;
    }
    let world = skeleton.world_transforms(pose);
    let mid = |js: &[usize]| js.iter().map(|&j| world[j].position).sum::<DVec3>() / js.len() as f64;
    let v = mid(&shoulders) - world[pivot].position;
    let target_z = mid(&hips).z - world[pivot].position.z;
    let r = v.y.hypot(v.z);
    if r < 1e-9 {
        return;
    }
    // A turn by θ about +x moves the angle from +y toward +z by θ; the torso points up, so the
    // branch of asin near zero is the one.
    let theta = (target_z / r).clamp(-1.0, 1.0).asin() - v.z.atan2(v.y);
    let parent_rot = skeleton
        .joint(pivot)
        .parent
        .map(|p| world[p].rotation)
        .unwrap_or(DQuat::IDENTITY);
    let new_world = DQuat::from_rotation_x(theta) * world[pivot].rotation;
    pose.rotations[pivot] = (parent_rot.conjugate() * new_world).normalize();
}

/// Height of a pose in the skeleton's units: top to bottom over joints and end sites.
pub fn pose_height(skeleton: &Skeleton, pose: &Pose) -> f64 {
    let (lo, hi) = vertical_extent(skeleton, pose);
    hi - lo
}

/// Lowest and highest y over joints and end sites.
pub fn vertical_extent(skeleton: &Skeleton, pose: &Pose) -> (f64, f64) {
    let world = skeleton.world_transforms(pose);
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let ends = skeleton.end_site_positions(&world);
    for p in world
        .iter()
        .map(|w| w.position)
        .chain(ends.into_iter().map(|e| e.1))
    {
        lo = lo.min(p.y);
        hi = hi.max(p.y);
    }
    (lo, hi)
}

/// The horizontal facing direction of a pose: where the root's +z points, flattened.
pub fn facing(pose: &Pose) -> DVec3 {
    let f = pose.rotations[0] * DVec3::Z;
    let flat = DVec3::new(f.x, 0.0, f.z);
    if flat.length() < 1e-9 {
        DVec3::Z
    } else {
        flat.normalize()
    }
}

/// Rotation about +y that turns +z into `dir` (a horizontal unit vector).
pub fn yaw_to(dir: DVec3) -> DQuat {
    DQuat::from_rotation_y(dir.x.atan2(dir.z))
}

/// Smooth 0→1 ramp with zero slope at both ends, so the blend starts and ends without a jerk.
fn smoothstep(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Everything needed to give the pose of any output frame.
#[derive(Clone, Debug)]
pub struct Timeline {
    /// The motion in metres.
    pub motion: Motion,
    /// The T-pose, already turned and placed where the actor stands at the window's start.
    pub tpose: Pose,
    /// Seconds of T-pose at the start.
    pub init_s: f64,
    /// Seconds of blending from the T-pose into the motion.
    pub blend_s: f64,
    /// Motion time (s) shown at the end of the init phase.
    pub start_s: f64,
    /// Playback speed of the motion (1 = real time).
    pub time_scale: f64,
}

impl Timeline {
    /// The pose at output time `t` seconds (t = frame / fps).
    pub fn pose_at(&self, t: f64) -> Pose {
        if t <= self.init_s {
            return self.tpose.clone();
        }
        let motion_t = self.start_s + (t - self.init_s) * self.time_scale;
        let pose = self.motion.sample(motion_t);
        let w = smoothstep((t - self.init_s) / self.blend_s.max(1e-9));
        if w >= 1.0 {
            return pose;
        }
        Pose {
            translations: self
                .tpose
                .translations
                .iter()
                .zip(&pose.translations)
                .map(|(a, b)| a.lerp(*b, w))
                .collect(),
            rotations: self
                .tpose
                .rotations
                .iter()
                .zip(&pose.rotations)
                .map(|(a, b)| slerp_short(*a, *b, w))
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use monocap_core::{Channel, Joint};

    /// A test joint with three rotation channels.
    fn j(name: &str, parent: Option<usize>, offset: [f64; 3]) -> Joint {
        Joint {
            name: name.into(),
            parent,
            offset: DVec3::from_array(offset),
            channels: vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation],
            end_site: None,
        }
    }

    /// A tiny rig whose arm rests pointing down and whose leg rests splayed.
    fn rig() -> (Skeleton, MarkerSet, Vec<Vec<usize>>) {
        let skel = Skeleton::new(vec![
            j("root", None, [0.0, 0.0, 0.0]),
            j("sh", Some(0), [0.2, 0.5, 0.0]),
            j("el", Some(1), [0.0, -0.3, 0.0]),
            j("wr", Some(2), [0.0, -0.25, 0.1]),
            j("hip", Some(0), [0.1, 0.0, 0.0]),
            j("kn", Some(4), [0.1, -0.4, 0.05]),
        ])
        .unwrap();
        let set = MarkerSet::from_toml_str(
            r#"
[[markers]]
name = "l_shoulder"
joint = "sh"
[[markers]]
name = "l_elbow"
joint = "el"
[[markers]]
name = "l_hand"
joint = "wr"
[[markers]]
name = "l_hip"
joint = "hip"
[[markers]]
name = "l_knee"
joint = "kn"
[[limbs]]
parent = "l_shoulder"
child = "l_elbow"
[[limbs]]
parent = "l_elbow"
child = "l_hand"
[[limbs]]
parent = "l_hip"
child = "l_knee"
"#,
            "rig",
        )
        .unwrap();
        let sites = set.resolve(&skel, None).unwrap();
        (skel, set, sites)
    }

    #[test]
    fn tpose_straightens_arms_sideways_and_legs_down() {
        let (skel, set, sites) = rig();
        let pose = tpose(&skel, &set, &sites);
        let w = skel.world_positions(&pose);
        let upper = (w[2] - w[1]).normalize();
        let lower = (w[3] - w[2]).normalize();
        let thigh = (w[5] - w[4]).normalize();
        assert!((upper - DVec3::X).length() < 1e-9, "{upper}");
        assert!((lower - DVec3::X).length() < 1e-9, "{lower}");
        assert!((thigh + DVec3::Y).length() < 1e-9, "{thigh}");
        // Bone lengths are untouched.
        assert!(((w[3] - w[2]).length() - DVec3::new(0.0, -0.25, 0.1).length()).abs() < 1e-12);
    }

    #[test]
    fn tpose_stands_the_shoulders_over_the_hips() {
        // A rest pose leaning back: the shoulders 12 cm behind a spine joint, the hips 3 cm in
        // front of the root (the CMU rigs rest like this, 6–9 cm apart).
        let skel = Skeleton::new(vec![
            j("root", None, [0.0, 0.0, 0.0]),
            j("spine", Some(0), [0.0, 0.1, 0.0]),
            j("lsh", Some(1), [0.2, 0.4, -0.12]),
            j("rsh", Some(1), [-0.2, 0.4, -0.12]),
            j("lhip", Some(0), [0.1, -0.05, 0.03]),
            j("rhip", Some(0), [-0.1, -0.05, 0.03]),
        ])
        .unwrap();
        let set = MarkerSet::from_toml_str(
            r#"
[[markers]]
name = "l_shoulder"
joint = "lsh"
[[markers]]
name = "r_shoulder"
joint = "rsh"
[[markers]]
name = "l_hip"
joint = "lhip"
[[markers]]
name = "r_hip"
joint = "rhip"
[[limbs]]
parent = "l_shoulder"
child = "r_shoulder"
[[limbs]]
parent = "l_hip"
child = "r_hip"
[[limbs]]
parent = "l_hip"
child = "l_shoulder"
"#,
            "torso",
        )
        .unwrap();
        let sites = set.resolve(&skel, None).unwrap();
        let rest = skel.world_positions(&Pose::rest(skel.len()));
        let w = skel.world_positions(&tpose(&skel, &set, &sites));
        let shoulders = 0.5 * (w[2] + w[3]);
        let hips = 0.5 * (w[4] + w[5]);
        assert!(
            (shoulders.z - hips.z).abs() < 1e-9,
            "{shoulders} over {hips}"
        );
        assert!(shoulders.y > hips.y + 0.4, "still upright: {shoulders}");
        // Only the spine turned: the hips stay, and the shoulder line keeps its width.
        assert!((w[4] - rest[4]).length() < 1e-12 && (w[5] - rest[5]).length() < 1e-12);
        assert!(((w[2] - w[3]).length() - 0.4).abs() < 1e-12);
    }

    #[test]
    fn facing_and_yaw() {
        let mut p = Pose::rest(1);
        p.rotations[0] = DQuat::from_rotation_y(0.7);
        let f = facing(&p);
        assert!((yaw_to(f) * DVec3::Z - f).length() < 1e-12);
        assert!((f.x.atan2(f.z) - 0.7).abs() < 1e-12);
    }
}
