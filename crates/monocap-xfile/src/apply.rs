//! Applying a take onto an existing character: its joints are mapped onto the character's
//! frames and one new AnimationSet is added; everything else in the file stays as it was.
//!
//! Retargeting choice: **world-space deltas**. For each mapped joint the change of its world
//! orientation from the take's rest pose, `ΔW = W(t) · W(rest)⁻¹`, is carried into the
//! character's space (mirrored into left-handed .x space and turned about the vertical to the
//! character's facing) and applied on top of the frame's bind-pose world orientation; the
//! frame's local rotation follows from its parent's animated world orientation. So the take's
//! rest pose becomes the character's bind pose, as asked. Local deltas (`bind · q`) were not
//! chosen because they assume both rigs have the same local axes, which two rigs from
//! different tools almost never have (BCN's bones have axes along the bone, CMU's are aligned
//! with the world); world deltas only assume that the two rest poses look alike, and joints
//! that one rig has and the other lacks (CMU's LHipJoint, BCN's B_Spine3) do not disturb the
//! mapped ones. The root's translation is the take's root displacement from its first frame,
//! scaled by the ratio of the two rigs' sizes.
//!
//! A map file (TOML):
//! ```toml
//! name = "my rig"          # optional, for messages
//! [joints]
//! Hips = "Pelvis"          # take joint = character frame
//! LeftUpLeg = "Thigh_L"
//! ```
//! Take joints not listed are matched to a frame of the same name when there is one.

use std::collections::{BTreeMap, HashMap};

use monocap_core::glam::{DMat4, DQuat, DVec3};
use monocap_core::rotation::make_hemisphere_consistent;
use monocap_core::{Motion, Pose};
use serde::Deserialize;

use crate::error::XError;
use crate::take::{identifier, key_object, mirror_point, mirror_rotation, rotation_key_values};
use crate::tree::{Child, DataObject, Item, XFile};
use crate::views::FrameInfo;

/// DirectX's tick rate when a file has no AnimTicksPerSecond (D3DX assumes 4800 per second).
pub const DEFAULT_TICKS_PER_SECOND: u32 = 4800;

/// Take joints → character frames.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct JointMap {
    /// A name for messages.
    pub name: String,
    /// Take joint name → character frame name.
    pub joints: BTreeMap<String, String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MapFile {
    name: Option<String>,
    joints: BTreeMap<String, String>,
}

/// CMU's own BVH conversion (cgspeed: Hips, LHipJoint, LeftUpLeg, …) onto BCN_Epileptic.X.
const CMU_TO_BCN: &[(&str, &str)] = &[
    ("Hips", "B_Root_Pelvis_L"),
    ("LeftUpLeg", "B_Hip_Left"),
    ("LeftLeg", "B_Knee_Left"),
    ("LeftFoot", "B_Ankle_Left"),
    ("LeftToeBase", "B_Toe_Left"),
    ("RightUpLeg", "B_Hip_Right"),
    ("RightLeg", "B_Knee_Right"),
    ("RightFoot", "B_Ankle_Right"),
    ("RightToeBase", "B_Toe_Right"),
    ("LowerBack", "B_Spine1"),
    ("Spine", "B_Spine2"),
    // The clavicles hang off Spine1 in CMU and off B_Spine4 in BCN: map those two.
    ("Spine1", "B_Spine4"),
    ("Neck", "B_Root_Neck_T"),
    ("Neck1", "B_Root_Neck_H"),
    ("Head", "B_Neck"),
    ("LeftShoulder", "B_Clavicle_Left"),
    ("LeftArm", "B_UpperArm_Left"),
    ("LeftForeArm", "B_ForeArm_Left"),
    ("LeftHand", "B_Hand_Left"),
    ("RightShoulder", "B_Clavicle_Right"),
    ("RightArm", "B_UpperArm_Right"),
    ("RightForeArm", "B_ForeArm_Right"),
    ("RightHand", "B_Hand_Right"),
];

/// The 3ds Max friendly CMU conversion (Hips, LeftHip, LeftKnee, …) onto BCN_Epileptic.X.
const CMU_MAX_TO_BCN: &[(&str, &str)] = &[
    ("Hips", "B_Root_Pelvis_L"),
    ("LeftHip", "B_Hip_Left"),
    ("LeftKnee", "B_Knee_Left"),
    ("LeftAnkle", "B_Ankle_Left"),
    ("LeftToe", "B_Toe_Left"),
    ("RightHip", "B_Hip_Right"),
    ("RightKnee", "B_Knee_Right"),
    ("RightAnkle", "B_Ankle_Right"),
    ("RightToe", "B_Toe_Right"),
    ("lowerback", "B_Spine1"),
    ("Chest", "B_Spine2"),
    ("Chest2", "B_Spine4"),
    ("lowerneck", "B_Root_Neck_T"),
    ("Neck", "B_Root_Neck_H"),
    ("Head", "B_Neck"),
    ("LeftCollar", "B_Clavicle_Left"),
    ("LeftShoulder", "B_UpperArm_Left"),
    ("LeftElbow", "B_ForeArm_Left"),
    ("LeftWrist", "B_Hand_Left"),
    ("RightCollar", "B_Clavicle_Right"),
    ("RightShoulder", "B_UpperArm_Right"),
    ("RightElbow", "B_ForeArm_Right"),
    ("RightWrist", "B_Hand_Right"),
];

impl JointMap {
    /// No entries: every take joint is matched by its exact name.
    pub fn by_name() -> JointMap {
        JointMap {
            name: "by name".into(),
            joints: BTreeMap::new(),
        }
    }

    fn from_pairs(name: &str, pairs: &[(&str, &str)]) -> JointMap {
        JointMap {
            name: name.into(),
            joints: pairs
                .iter()
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect(),
        }
    }

    /// The built-in maps: `cmu-bcn` (cgspeed CMU rig onto BCN_Epileptic) and `cmu-max-bcn`
    /// (the 3ds Max friendly CMU rig onto BCN_Epileptic).
    pub fn builtin() -> Vec<JointMap> {
        vec![
            JointMap::from_pairs("cmu-bcn", CMU_TO_BCN),
            JointMap::from_pairs("cmu-max-bcn", CMU_MAX_TO_BCN),
        ]
    }

    /// The built-in map called `name`.
    pub fn builtin_named(name: &str) -> Option<JointMap> {
        JointMap::builtin().into_iter().find(|m| m.name == name)
    }

    /// The first built-in map whose every entry fits this take and this character.
    pub fn builtin_for(motion: &Motion, character: &XFile) -> Option<JointMap> {
        let frames: Vec<String> = character.frames().into_iter().map(|f| f.name).collect();
        JointMap::builtin().into_iter().find(|m| {
            m.joints
                .iter()
                .all(|(j, f)| motion.skeleton.find(j).is_some() && frames.contains(f))
        })
    }

    /// The map to use when the user gave none: a fitting built-in map, else names alone
    /// (what `monocap apply` without `--map` does).
    pub fn default_for(motion: &Motion, character: &XFile) -> JointMap {
        JointMap::builtin_for(motion, character).unwrap_or_else(JointMap::by_name)
    }

    /// Parses a map file (see the module docs for the layout).
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<JointMap, XError> {
        let f: MapFile = toml::from_str(text).map_err(|e| XError::Map {
            source_name: source_name.into(),
            message: e.to_string(),
        })?;
        Ok(JointMap {
            name: f.name.unwrap_or_else(|| source_name.to_string()),
            joints: f.joints,
        })
    }

    /// Reads a map file.
    pub fn read(path: impl AsRef<std::path::Path>) -> Result<JointMap, XError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| XError::Io {
            file: name.clone(),
            source,
        })?;
        JointMap::from_toml_str(&text, &name)
    }

    /// Pairs (take joint index, character frame index); every map entry must name a take
    /// joint and a frame that exist, and no frame may be driven twice.
    pub fn resolve(
        &self,
        motion: &Motion,
        frames: &[FrameInfo],
    ) -> Result<Vec<(usize, usize)>, XError> {
        let frame_index = |name: &str| frames.iter().position(|f| f.name == name);
        let mut out = Vec::new();
        for (j, joint) in motion.skeleton.joints().iter().enumerate() {
            let target = match self.joints.get(&joint.name) {
                Some(f) => Some(frame_index(f).ok_or_else(|| {
                    XError::Apply(format!(
                        "map {}: take joint {} maps to frame {f:?}, which the character does not have",
                        self.name, joint.name
                    ))
                })?),
                None => frame_index(&joint.name),
            };
            if let Some(f) = target {
                if let Some((other, _)) = out.iter().find(|(_, g)| *g == f) {
                    return Err(XError::Apply(format!(
                        "map {}: frame {} is driven by both {} and {}",
                        self.name,
                        frames[f].name,
                        motion.skeleton.joint(*other).name,
                        joint.name
                    )));
                }
                out.push((j, f));
            }
        }
        for j in self.joints.keys() {
            if motion.skeleton.find(j).is_none() {
                return Err(XError::Apply(format!(
                    "map {}: take joint {j:?} is not in the take's skeleton",
                    self.name
                )));
            }
        }
        if out.is_empty() {
            return Err(XError::Apply(format!(
                "map {}: no take joint matches a frame of the character",
                self.name
            )));
        }
        Ok(out)
    }
}

/// Splits an affine matrix into (scale, rotation, translation), tolerating the small shear
/// that exporters' rounding leaves.
fn srt(m: DMat4) -> (DVec3, DQuat, DVec3) {
    let (s, r, t) = m.to_scale_rotation_translation();
    (s, r.normalize(), t)
}

/// World matrices of the frames for the given locals (frames are parents first).
fn world_of(frames: &[FrameInfo], locals: &[DMat4]) -> Vec<DMat4> {
    let mut w: Vec<DMat4> = Vec::with_capacity(frames.len());
    for (i, f) in frames.iter().enumerate() {
        let m = match f.parent {
            Some(p) => w[p] * locals[i],
            None => locals[i],
        };
        w.push(m);
    }
    w
}

/// The rotation about the vertical axis that best turns the take's rest pose (already in .x
/// space) onto the character's bind pose: a 2-D Procrustes fit of the mapped joints'
/// horizontal positions relative to the mapped root.
fn facing(take: &[DVec3], character: &[DVec3]) -> DQuat {
    let (mut cross, mut dot) = (0.0, 0.0);
    for (a, b) in take.iter().zip(character) {
        // Rotation about +y by θ maps (x, z) to (x cosθ + z sinθ, −x sinθ + z cosθ).
        cross += a.z * b.x - a.x * b.z;
        dot += a.x * b.x + a.z * b.z;
    }
    if cross == 0.0 && dot == 0.0 {
        return DQuat::IDENTITY;
    }
    DQuat::from_rotation_y(cross.atan2(dot))
}

/// How [`apply_with`] retargets.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ApplyOptions {
    /// false (the default): the take's rest pose is the character's bind pose, exactly.
    /// true: first turn each mapped bone of the character so that it points where the take's
    /// bone points in the take's rest pose (a shortest-arc correction per bone, towards the
    /// bone's first mapped child), then apply the take's world deltas; each bone then points
    /// the way the actor's bone points at every frame. Use it when the two rest poses differ,
    /// e.g. BCN_Epileptic is bound with the arms hanging while CMU's rest pose is a T-pose
    /// (80–95° apart, see tests/pose_match.rs).
    pub align_rest_directions: bool,
    /// Frame indices to key (ascending); None keys every frame (as [`crate::TakeOptions`]).
    pub key_frames: Option<Vec<usize>>,
}

/// Adds the take as a new AnimationSet called `take_name` to a copy of `character`, with the
/// take's rest pose on the character's bind pose ([`ApplyOptions::default`]).
pub fn apply(
    character: &XFile,
    motion: &Motion,
    map: &JointMap,
    take_name: &str,
) -> Result<XFile, XError> {
    apply_with(character, motion, map, take_name, &ApplyOptions::default())
}

/// [`apply`] with options.
pub fn apply_with(
    character: &XFile,
    motion: &Motion,
    map: &JointMap,
    take_name: &str,
    options: &ApplyOptions,
) -> Result<XFile, XError> {
    if motion.frames.is_empty() {
        return Err(XError::Apply("the take has no frames".into()));
    }
    let frames = character.frames();
    let pairs = map.resolve(motion, &frames)?;
    let set_name = identifier(take_name);
    if character
        .objects()
        .any(|o| o.template == "AnimationSet" && o.name.as_deref() == Some(set_name.as_str()))
    {
        return Err(XError::Apply(format!(
            "the character already has an AnimationSet named {set_name}"
        )));
    }
    let sk = &motion.skeleton;
    let ticks = character
        .ticks_per_second()
        .unwrap_or(DEFAULT_TICKS_PER_SECOND);
    let tick_of = |f: usize| (f as f64 * ticks as f64 / motion.fps()).round() as u32;

    // Bind pose of the character, rest pose of the take (in .x space).
    let bind_local: Vec<DMat4> = frames.iter().map(FrameInfo::local).collect();
    let bind_world = world_of(&frames, &bind_local);
    let rest = sk.world_transforms(&Pose::rest(sk.len()));
    let root_pair = pairs.iter().find(|(j, _)| *j == 0).copied();
    let origin_take = mirror_point(rest[pairs[0].0].position);
    let origin_char = bind_world[pairs[0].1].w_axis.truncate();
    let take_pts: Vec<DVec3> = pairs
        .iter()
        .map(|(j, _)| mirror_point(rest[*j].position) - origin_take)
        .collect();
    let char_pts: Vec<DVec3> = pairs
        .iter()
        .map(|(_, f)| bind_world[*f].w_axis.truncate() - origin_char)
        .collect();
    let turn = facing(&take_pts, &char_pts);
    let size = |pts: &[DVec3]| pts.iter().map(|p| p.length()).sum::<f64>();
    let scale = if size(&take_pts) > 0.0 {
        size(&char_pts) / size(&take_pts)
    } else {
        1.0
    };

    let driven: HashMap<usize, usize> = pairs.iter().map(|(j, f)| (*f, *j)).collect();
    // Per driven frame, the correction applied before the deltas (identity unless aligning).
    let frame_of: HashMap<usize, usize> = pairs.iter().copied().collect();
    let correction: HashMap<usize, DQuat> = pairs
        .iter()
        .map(|&(j, f)| {
            if !options.align_rest_directions {
                return (f, DQuat::IDENTITY);
            }
            let child = sk
                .children(j)
                .find_map(|c| frame_of.get(&c).map(|g| (c, *g)));
            let q = match child {
                Some((c, g)) => {
                    let take_dir = turn * mirror_point(rest[c].position - rest[j].position);
                    let char_dir =
                        bind_world[g].w_axis.truncate() - bind_world[f].w_axis.truncate();
                    if take_dir.length() > 0.0 && char_dir.length() > 0.0 {
                        DQuat::from_rotation_arc(char_dir.normalize(), take_dir.normalize())
                    } else {
                        DQuat::IDENTITY
                    }
                }
                None => DQuat::IDENTITY,
            };
            (f, q)
        })
        .collect();
    let first = sk.world_transforms(&motion.frames[0]);
    let mut rot_tracks: HashMap<usize, Vec<DQuat>> = HashMap::new();
    let mut pos_tracks: HashMap<usize, Vec<DVec3>> = HashMap::new();
    let key_frames =
        crate::take::checked_key_frames(options.key_frames.as_deref(), motion.frames.len())?;
    for &kf in &key_frames {
        let pose = &motion.frames[kf];
        let w = sk.world_transforms(pose);
        let mut locals = bind_local.clone();
        let mut world: Vec<DMat4> = Vec::with_capacity(frames.len());
        for (i, fr) in frames.iter().enumerate() {
            let parent_world = fr.parent.map(|p| world[p]).unwrap_or(DMat4::IDENTITY);
            if let Some(&j) = driven.get(&i) {
                let (s, _, t_bind) = srt(bind_local[i]);
                let delta = mirror_rotation(w[j].rotation * rest[j].rotation.inverse());
                let delta = turn * delta * turn.inverse();
                let (_, bind_world_rot, _) = srt(bind_world[i]);
                let (_, parent_rot, _) = srt(parent_world);
                let local_rot =
                    (parent_rot.inverse() * delta * correction[&i] * bind_world_rot).normalize();
                let t = if Some((j, i)) == root_pair {
                    let disp = mirror_point(w[j].position - first[j].position);
                    let target = bind_world[i].w_axis.truncate() + turn * (disp * scale);
                    parent_world.inverse().transform_point3(target)
                } else {
                    t_bind
                };
                locals[i] = DMat4::from_scale_rotation_translation(s, local_rot, t);
                rot_tracks.entry(i).or_default().push(local_rot);
                pos_tracks.entry(i).or_default().push(t);
            }
            world.push(parent_world * locals[i]);
        }
    }

    let mut set = DataObject::new("AnimationSet", Some(&set_name));
    for &(j, f) in &pairs {
        let mut rots = rot_tracks.remove(&f).unwrap_or_default();
        make_hemisphere_consistent(&mut rots);
        let rot_keys: Vec<(u32, Vec<f64>)> = rots
            .iter()
            .enumerate()
            .map(|(k, q)| (tick_of(key_frames[k]), rotation_key_values(*q).to_vec()))
            .collect();
        let positions = pos_tracks.remove(&f).unwrap_or_default();
        let moving = Some((j, f)) == root_pair;
        let pos_keys: Vec<(u32, Vec<f64>)> = positions
            .iter()
            .enumerate()
            .take(if moving { positions.len() } else { 1 })
            .map(|(k, p)| (tick_of(key_frames[k]), vec![p.x, p.y, p.z]))
            .collect();
        let (s, _, _) = srt(bind_local[f]);
        let scale_keys = vec![(tick_of(key_frames[0]), vec![s.x, s.y, s.z])];
        let mut a = DataObject::new("Animation", Some(&format!("{set_name}-{}", frames[f].name)));
        a.children.push(Child::Reference {
            name: frames[f].name.clone(),
            guid: None,
        });
        a.children
            .push(Child::Object(key_object(0, "rot", &rot_keys)));
        a.children
            .push(Child::Object(key_object(1, "scale", &scale_keys)));
        a.children
            .push(Child::Object(key_object(2, "pos", &pos_keys)));
        set.children.push(Child::Object(a));
    }
    let mut out = character.clone();
    out.items.push(Item::Object(set));
    Ok(out)
}
