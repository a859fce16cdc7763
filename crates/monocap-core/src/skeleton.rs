//! Joints, their hierarchy and channels, and forward kinematics.

use crate::error::CoreError;
use crate::rotation::{Axis, EulerOrder};
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// One animated degree of freedom of a joint, as BVH names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Channel {
    /// Translation along x.
    Xposition,
    /// Translation along y.
    Yposition,
    /// Translation along z.
    Zposition,
    /// Rotation about x, degrees in files.
    Xrotation,
    /// Rotation about y.
    Yrotation,
    /// Rotation about z.
    Zrotation,
}

impl Channel {
    /// Parses a BVH channel name exactly as written (`Xposition`, `Zrotation`, …).
    pub fn parse(name: &str) -> Option<Channel> {
        Some(match name {
            "Xposition" => Channel::Xposition,
            "Yposition" => Channel::Yposition,
            "Zposition" => Channel::Zposition,
            "Xrotation" => Channel::Xrotation,
            "Yrotation" => Channel::Yrotation,
            "Zrotation" => Channel::Zrotation,
            _ => return None,
        })
    }

    /// The BVH spelling.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Xposition => "Xposition",
            Channel::Yposition => "Yposition",
            Channel::Zposition => "Zposition",
            Channel::Xrotation => "Xrotation",
            Channel::Yrotation => "Yrotation",
            Channel::Zrotation => "Zrotation",
        }
    }

    /// The axis this channel moves along or about.
    pub fn axis(self) -> Axis {
        match self {
            Channel::Xposition | Channel::Xrotation => Axis::X,
            Channel::Yposition | Channel::Yrotation => Axis::Y,
            Channel::Zposition | Channel::Zrotation => Axis::Z,
        }
    }

    /// True for the three rotation channels.
    pub fn is_rotation(self) -> bool {
        matches!(
            self,
            Channel::Xrotation | Channel::Yrotation | Channel::Zrotation
        )
    }
}

/// A joint: a named frame with a fixed offset from its parent and a list of animated channels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    /// Unique name within the skeleton.
    pub name: String,
    /// Index of the parent joint; `None` only for the root (index 0).
    pub parent: Option<usize>,
    /// Translation from the parent's origin in the parent's frame, in the skeleton's units.
    pub offset: DVec3,
    /// Animated channels in file order.
    pub channels: Vec<Channel>,
    /// Offset of the BVH `End Site` below this joint, if it has one.
    pub end_site: Option<DVec3>,
}

impl Joint {
    /// The Euler order of this joint's rotation channels; axes it lacks are appended in x, y, z
    /// order (their angle is always zero, so the choice only matters for writing).
    pub fn rotation_order(&self) -> EulerOrder {
        let mut axes: Vec<Axis> = self
            .channels
            .iter()
            .filter(|c| c.is_rotation())
            .map(|c| c.axis())
            .collect();
        for a in [Axis::X, Axis::Y, Axis::Z] {
            if !axes.contains(&a) {
                axes.push(a);
            }
        }
        EulerOrder::from_axes([axes[0], axes[1], axes[2]]).unwrap_or(EulerOrder::Zxy)
    }

    /// True when the joint has any position channel.
    pub fn has_position(&self) -> bool {
        self.channels.iter().any(|c| !c.is_rotation())
    }
}

/// A tree of joints stored parents-first (every joint's parent has a smaller index).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Skeleton {
    joints: Vec<Joint>,
}

/// A joint's placement in the world: where its origin is and how its frame is turned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldTransform {
    /// Origin in world coordinates.
    pub position: DVec3,
    /// Orientation of the joint's frame in the world.
    pub rotation: DQuat,
}

impl Skeleton {
    /// Checks the tree (one root at index 0, parents first, channels not repeated, unique names).
    pub fn new(joints: Vec<Joint>) -> Result<Self, CoreError> {
        if joints.is_empty() {
            return Err(CoreError::Skeleton("no joints".into()));
        }
        let mut names = std::collections::HashSet::new();
        for (i, j) in joints.iter().enumerate() {
            if !names.insert(j.name.as_str()) {
                return Err(CoreError::Skeleton(format!(
                    "joint name {:?} is used twice",
                    j.name
                )));
            }
            match (i, j.parent) {
                (0, None) => {}
                (0, Some(_)) => {
                    return Err(CoreError::Skeleton(
                        "the first joint must be the root".into(),
                    ));
                }
                (_, None) => {
                    return Err(CoreError::Skeleton(format!(
                        "joint {:?} has no parent but is not the root",
                        j.name
                    )));
                }
                (_, Some(p)) if p >= i => {
                    return Err(CoreError::Skeleton(format!(
                        "joint {:?} comes before its parent",
                        j.name
                    )));
                }
                _ => {}
            }
            let mut seen = Vec::new();
            for c in &j.channels {
                if seen.contains(c) {
                    return Err(CoreError::Skeleton(format!(
                        "joint {:?} lists channel {} twice",
                        j.name,
                        c.name()
                    )));
                }
                seen.push(*c);
            }
        }
        Ok(Self { joints })
    }

    /// All joints, parents first.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Always false: a skeleton has at least its root.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// The joint at `index`.
    pub fn joint(&self, index: usize) -> &Joint {
        &self.joints[index]
    }

    /// Index of the joint called `name`.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Indices of the direct children of `index`, in order.
    pub fn children(&self, index: usize) -> impl Iterator<Item = usize> + '_ {
        self.joints
            .iter()
            .enumerate()
            .filter(move |(_, j)| j.parent == Some(index))
            .map(|(i, _)| i)
    }

    /// Total number of channels, the number of values on one BVH motion line.
    pub fn channel_count(&self) -> usize {
        self.joints.iter().map(|j| j.channels.len()).sum()
    }

    /// World transforms of every joint for one pose (forward kinematics).
    ///
    /// A joint's local transform is a translation by `offset + pose.translations[j]` followed
    /// by `pose.rotations[j]`; the position channels add to the offset (the root offsets of
    /// real files are zero, so this agrees with importers that replace it instead).
    pub fn world_transforms(&self, pose: &Pose) -> Vec<WorldTransform> {
        let mut out: Vec<WorldTransform> = Vec::with_capacity(self.joints.len());
        for (i, j) in self.joints.iter().enumerate() {
            let local_t = j.offset + pose.translations[i];
            let local_r = pose.rotations[i];
            let w = match j.parent {
                None => WorldTransform {
                    position: local_t,
                    rotation: local_r,
                },
                Some(p) => {
                    let pw = out[p];
                    WorldTransform {
                        position: pw.position + pw.rotation * local_t,
                        rotation: (pw.rotation * local_r).normalize(),
                    }
                }
            };
            out.push(w);
        }
        out
    }

    /// World positions of every joint origin for one pose.
    pub fn world_positions(&self, pose: &Pose) -> Vec<DVec3> {
        self.world_transforms(pose)
            .into_iter()
            .map(|w| w.position)
            .collect()
    }

    /// World positions of the end sites, as (joint index, position).
    pub fn end_site_positions(&self, world: &[WorldTransform]) -> Vec<(usize, DVec3)> {
        self.joints
            .iter()
            .enumerate()
            .filter_map(|(i, j)| {
                j.end_site
                    .map(|e| (i, world[i].position + world[i].rotation * e))
            })
            .collect()
    }

    /// The bone segments (parent origin → child origin, plus joint → end site) as index pairs
    /// into the list `world positions ++ end sites`, for drawing and for bone-length checks.
    pub fn bones(&self) -> Vec<(usize, usize)> {
        let mut bones: Vec<(usize, usize)> = self
            .joints
            .iter()
            .enumerate()
            .filter_map(|(i, j)| j.parent.map(|p| (p, i)))
            .collect();
        let mut next = self.joints.len();
        for (i, j) in self.joints.iter().enumerate() {
            if j.end_site.is_some() {
                bones.push((i, next));
                next += 1;
            }
        }
        bones
    }

    /// A copy with every offset (and end site) multiplied by `factor`, e.g. to change units.
    pub fn scaled(&self, factor: f64) -> Skeleton {
        let mut s = self.clone();
        for j in &mut s.joints {
            j.offset *= factor;
            j.end_site = j.end_site.map(|e| e * factor);
        }
        s
    }
}

/// One frame of motion: per joint, the translation added to its offset and its local rotation.
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    /// Position-channel values per joint (zero for joints without position channels).
    pub translations: Vec<DVec3>,
    /// Local rotation per joint, relative to the parent's frame.
    pub rotations: Vec<DQuat>,
}

impl Pose {
    /// The rest pose: no translation, no rotation.
    pub fn rest(joint_count: usize) -> Pose {
        Pose {
            translations: vec![DVec3::ZERO; joint_count],
            rotations: vec![DQuat::IDENTITY; joint_count],
        }
    }

    /// Interpolates between two poses: linear for translations, short-way slerp for rotations.
    pub fn interpolate(&self, other: &Pose, t: f64) -> Pose {
        Pose {
            translations: self
                .translations
                .iter()
                .zip(&other.translations)
                .map(|(a, b)| a.lerp(*b, t))
                .collect(),
            rotations: self
                .rotations
                .iter()
                .zip(&other.rotations)
                .map(|(a, b)| crate::rotation::slerp_short(*a, *b, t))
                .collect(),
        }
    }
}

/// A skeleton and its poses at a fixed frame rate.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    /// The joints every pose refers to.
    pub skeleton: Skeleton,
    /// Seconds per frame (BVH `Frame Time`).
    pub frame_time: f64,
    /// One pose per frame.
    pub frames: Vec<Pose>,
}

impl Motion {
    /// Frames per second.
    pub fn fps(&self) -> f64 {
        1.0 / self.frame_time
    }

    /// Length in seconds from the first to the last frame.
    pub fn duration(&self) -> f64 {
        self.frames.len().saturating_sub(1) as f64 * self.frame_time
    }

    /// The pose at `time` seconds, interpolated between the two nearest frames and clamped to
    /// the ends (used to resample 120 fps capture to a video's frame rate).
    pub fn sample(&self, time: f64) -> Pose {
        let n = self.frames.len();
        if n == 0 {
            return Pose::rest(self.skeleton.len());
        }
        let f = (time / self.frame_time).clamp(0.0, (n - 1) as f64);
        let i = f.floor() as usize;
        if i + 1 >= n {
            return self.frames[n - 1].clone();
        }
        self.frames[i].interpolate(&self.frames[i + 1], f - i as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm() -> Skeleton {
        let j = |name: &str, parent, offset| Joint {
            name: name.into(),
            parent,
            offset,
            channels: vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation],
            end_site: None,
        };
        let mut joints = vec![
            j("root", None, DVec3::ZERO),
            j("upper", Some(0), DVec3::new(1.0, 0.0, 0.0)),
            j("lower", Some(1), DVec3::new(2.0, 0.0, 0.0)),
        ];
        joints[2].end_site = Some(DVec3::new(0.5, 0.0, 0.0));
        Skeleton::new(joints).unwrap()
    }

    #[test]
    fn forward_kinematics_by_hand() {
        let s = arm();
        let mut pose = Pose::rest(3);
        pose.translations[0] = DVec3::new(0.0, 10.0, 0.0);
        // Bend the upper joint 90° about z: the lower segment now points along +y.
        pose.rotations[1] = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
        let w = s.world_transforms(&pose);
        assert!((w[1].position - DVec3::new(1.0, 10.0, 0.0)).length() < 1e-12);
        assert!((w[2].position - DVec3::new(1.0, 12.0, 0.0)).length() < 1e-12);
        let ends = s.end_site_positions(&w);
        assert_eq!(ends.len(), 1);
        assert!((ends[0].1 - DVec3::new(1.0, 12.5, 0.0)).length() < 1e-12);
        assert_eq!(s.bones(), vec![(0, 1), (1, 2), (2, 3)]);
    }

    #[test]
    fn rejects_bad_trees() {
        let mut s = arm().joints().to_vec();
        s[2].name = "upper".into();
        assert!(Skeleton::new(s).unwrap_err().to_string().contains("twice"));
        let mut s = arm().joints().to_vec();
        s[1].parent = Some(2);
        assert!(Skeleton::new(s).is_err());
    }

    #[test]
    fn rotation_order_from_channels() {
        let s = arm();
        assert_eq!(s.joint(0).rotation_order(), EulerOrder::Zxy);
        let mut j = s.joint(0).clone();
        j.channels = vec![Channel::Yrotation];
        assert_eq!(j.rotation_order(), EulerOrder::Yxz);
    }

    #[test]
    fn sampling_interpolates() {
        let s = arm();
        let mut a = Pose::rest(3);
        let mut b = Pose::rest(3);
        a.translations[0] = DVec3::ZERO;
        b.translations[0] = DVec3::new(2.0, 0.0, 0.0);
        b.rotations[1] = DQuat::from_rotation_z(1.0);
        let m = Motion {
            skeleton: s,
            frame_time: 0.5,
            frames: vec![a, b],
        };
        let p = m.sample(0.25);
        assert!((p.translations[0].x - 1.0).abs() < 1e-12);
        assert!(
            (crate::rotation::angle_between(p.rotations[1], DQuat::from_rotation_z(0.5))) < 1e-9
        );
        assert_eq!(m.sample(9.0), m.frames[1]);
    }
}
