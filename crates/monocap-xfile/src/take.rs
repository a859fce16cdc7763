//! A take (a [`Motion`]) as a self-contained .x file: the skeleton as a Frame hierarchy in its
//! bind pose, a small skinned mesh (one octahedron per bone) so that a viewer shows the figure,
//! and one AnimationSet with a rotation track per joint and position tracks.
//!
//! Conventions, derived once here:
//! - monocap is right-handed y-up, .x left-handed y-up: mirror z, `M = diag(1, 1, -1)`.
//!   A position `p` becomes `M p`; a rotation `R` becomes `M R M`. For a rotation of angle θ
//!   about axis `a`, `M R M` is the rotation of angle −θ about `M a` (a mirror reverses the
//!   sense of rotation), i.e. of θ about `−M a = (−ax, −ay, az)`: the quaternion
//!   (w, x, y, z) becomes (w, −x, −y, z).
//! - A rotation key holds w, x, y, z of the conjugate of the column-vector rotation (assimp
//!   reads the four values and inverts; D3DX's row-vector matrices are transposes), so the key
//!   for monocap's `q` is conj(w, −x, −y, z) = (w, x, y, −z).
//! - `FrameTransformMatrix` is the row-vector matrix: the column-vector transform `T` (after
//!   mirroring) written column by column, translation in elements 12–14.
//! - Faces: D3D's front faces are clockwise as seen in its left-handed space. Mirroring keeps
//!   the winding a mirrored viewer sees, so a face that is counter-clockwise from outside in
//!   monocap's space is written with its indices reversed (assimp flips them back on import).

use monocap_core::Motion;
use monocap_core::glam::{DMat4, DQuat, DVec3};
use monocap_core::rotation::make_hemisphere_consistent;

use crate::error::XError;
use crate::tree::{Child, DataObject, Item, Value, XFile};

/// How a take is written.
#[derive(Clone, Debug)]
pub struct TakeOptions {
    /// Frame indices to write keys at (ascending); None writes every frame. The key-reduction
    /// stage supplies its list here.
    pub key_frames: Option<Vec<usize>>,
    /// Per skeleton joint, the frames of its own rotation keys (same rules as `key_frames`);
    /// when given, it replaces `key_frames` for the rotations. .x gives every Animation its own
    /// AnimationKey, so each joint keeps only what its curve needs (a list shared by all
    /// joints keeps ~97 % of the frames on real motion, as some joint needs nearly every one).
    pub joint_key_frames: Option<Vec<Vec<usize>>>,
    /// With `joint_key_frames`: the frames of the animated positions (the root translation);
    /// None keys them at `key_frames`.
    pub position_key_frames: Option<Vec<usize>>,
    /// Write the octahedron mesh (skinned to the frames) so viewers show the figure.
    pub mesh: bool,
    /// Octahedron half-width as a fraction of the bone length.
    pub bone_width: f64,
}

/// A tenth of the bone's length reads as a limb without hiding the joints.
pub const DEFAULT_BONE_WIDTH: f64 = 0.1;

impl Default for TakeOptions {
    fn default() -> Self {
        TakeOptions {
            key_frames: None,
            joint_key_frames: None,
            position_key_frames: None,
            mesh: true,
            bone_width: DEFAULT_BONE_WIDTH,
        }
    }
}

/// Bones shorter than this (in the motion's units) get no octahedron: CMU rigs have
/// zero-length joints (e.g. LHipJoint's parent offset) that would make degenerate faces.
const MIN_BONE_LENGTH: f64 = 1e-6;

/// A frame rate within this relative distance of an integer is that integer (CMU's
/// `Frame Time: .0083333` is 120.0005 fps): then one tick is one frame.
const INTEGER_FPS_TOLERANCE: f64 = 1e-4;

/// Ticks per frame when the frame rate is not an integer (29.97 fps → 29970 ticks/s), so that
/// key times stay integers as the format demands.
const FRACTIONAL_FPS_TICKS_PER_FRAME: u32 = 1000;

/// Mirrors a position between monocap's right-handed and .x's left-handed space.
pub fn mirror_point(p: DVec3) -> DVec3 {
    DVec3::new(p.x, p.y, -p.z)
}

/// Mirrors a rotation between the two spaces (see the module docs).
pub fn mirror_rotation(q: DQuat) -> DQuat {
    DQuat::from_xyzw(-q.x, -q.y, q.z, q.w)
}

/// The four rotation-key values (w, x, y, z) for a rotation already in .x space.
pub fn rotation_key_values(q_x_space: DQuat) -> [f64; 4] {
    let c = q_x_space.conjugate();
    [c.w, c.x, c.y, c.z]
}

/// The rotation (in .x space, column-vector convention) that key values w, x, y, z stand for.
pub fn rotation_from_key_values(v: &[f64]) -> Option<DQuat> {
    match v {
        [w, x, y, z] => Some(DQuat::from_xyzw(*x, *y, *z, *w).conjugate()),
        _ => None,
    }
}

/// Ticks per second and ticks per frame for a frame rate (see the constants).
pub fn ticks_for_fps(fps: f64) -> (u32, u32) {
    let r = fps.round();
    if r >= 1.0 && ((fps - r) / fps).abs() < INTEGER_FPS_TOLERANCE {
        (r as u32, 1)
    } else {
        let t = FRACTIONAL_FPS_TICKS_PER_FRAME;
        ((fps * t as f64).round().max(1.0) as u32, t)
    }
}

/// Makes a name usable as a .x identifier (letters, digits, `_`, `-`; not starting with a
/// digit or sign).
pub fn identifier(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || !s.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_') {
        s.insert(0, '_');
    }
    s
}

pub(crate) fn floats(values: &[f64]) -> Vec<Value> {
    values.iter().map(|v| Value::Float(*v)).collect()
}

pub(crate) fn matrix_object(m: DMat4) -> DataObject {
    let mut o = DataObject::new("FrameTransformMatrix", None);
    o.values = floats(&m.to_cols_array());
    o
}

/// Builds an `AnimationKey` object from keys (time, values).
pub(crate) fn key_object(code: i64, name: &str, keys: &[(u32, Vec<f64>)]) -> DataObject {
    let mut o = DataObject::new("AnimationKey", Some(name));
    o.values.push(Value::Int(code));
    o.values.push(Value::Int(keys.len() as i64));
    for (t, vals) in keys {
        o.values.push(Value::Int(*t as i64));
        o.values.push(Value::Int(vals.len() as i64));
        o.values.extend(floats(vals));
    }
    o
}

/// Template declarations a take uses, written so that readers needing them (D3DX) find them.
pub(crate) const TAKE_TEMPLATES: &[&str] = &[
    "Vector",
    "MeshFace",
    "Mesh",
    "ColorRGBA",
    "ColorRGB",
    "Material",
    "MeshMaterialList",
    "Matrix4x4",
    "FrameTransformMatrix",
    "Frame",
    "XSkinMeshHeader",
    "SkinWeights",
    "FloatKeys",
    "TimedFloatKeys",
    "AnimationKey",
    "Animation",
    "AnimationSet",
    "AnimTicksPerSecond",
];

/// Appends an octahedron from `a` to `b` (monocap space) to the vertex/face lists; faces are
/// counter-clockwise seen from outside.
fn octahedron(a: DVec3, b: DVec3, width: f64, verts: &mut Vec<DVec3>, faces: &mut Vec<[u32; 3]>) {
    let d = b - a;
    let len = d.length();
    let axis = d / len;
    let u = axis.any_orthonormal_vector();
    let v = axis.cross(u);
    let centre = a + d * 0.2;
    let r = width * len;
    let base = verts.len() as u32;
    verts.push(a);
    verts.push(b);
    for k in 0..4 {
        let t = k as f64 * std::f64::consts::FRAC_PI_2;
        verts.push(centre + (u * t.cos() + v * t.sin()) * r);
    }
    for k in 0..4u32 {
        let p = base + 2 + k;
        let q = base + 2 + (k + 1) % 4;
        // Ring counter-clockwise about the axis (u × v = axis): (p, q, tip) faces outward at
        // the b end, (q, p, a) at the a end.
        faces.push([p, q, base + 1]);
        faces.push([q, p, base]);
    }
}

/// The key frame list to use: the given one after checking it (non-empty, strictly ascending,
/// inside the motion), or every frame.
pub(crate) fn checked_key_frames(
    given: Option<&[usize]>,
    n_frames: usize,
) -> Result<Vec<usize>, XError> {
    match given {
        Some(k) => {
            if k.is_empty() {
                return Err(XError::Apply("the key frame list is empty".into()));
            }
            if let Some(bad) = k.iter().find(|&&i| i >= n_frames) {
                return Err(XError::Apply(format!(
                    "key frame {bad} is past the motion's last frame {}",
                    n_frames.saturating_sub(1)
                )));
            }
            if k.windows(2).any(|w| w[0] >= w[1]) {
                return Err(XError::Apply(
                    "key frames must be strictly ascending".into(),
                ));
            }
            Ok(k.to_vec())
        }
        None => Ok((0..n_frames).collect()),
    }
}

/// The take as a tree (see the module docs for every convention).
pub fn take_tree(motion: &Motion, name: &str, options: &TakeOptions) -> Result<XFile, XError> {
    let sk = &motion.skeleton;
    let n_frames = motion.frames.len();
    if n_frames == 0 {
        return Err(XError::Apply("the motion has no frames".into()));
    }
    let key_frames = checked_key_frames(options.key_frames.as_deref(), n_frames)?;
    let joint_keys: Vec<Vec<usize>> = match &options.joint_key_frames {
        Some(per) => {
            if per.len() != sk.len() {
                return Err(XError::Apply(format!(
                    "{} joint key lists for a skeleton of {} joints",
                    per.len(),
                    sk.len()
                )));
            }
            per.iter()
                .zip(sk.joints())
                .map(|(k, j)| {
                    checked_key_frames(Some(k), n_frames)
                        .map_err(|e| XError::Apply(format!("joint {}: {e}", j.name)))
                })
                .collect::<Result<_, _>>()?
        }
        None => vec![key_frames.clone(); sk.len()],
    };
    let position_keys = match &options.position_key_frames {
        Some(k) => checked_key_frames(Some(k), n_frames)
            .map_err(|e| XError::Apply(format!("position keys: {e}")))?,
        None => key_frames.clone(),
    };
    let (ticks, per_frame) = ticks_for_fps(motion.fps());

    // Unique identifiers for the frames.
    let mut names: Vec<String> = Vec::with_capacity(sk.len());
    for j in sk.joints() {
        let mut id = identifier(&j.name);
        while names.contains(&id) {
            id.push('_');
        }
        names.push(id);
    }

    // Frame hierarchy in the bind pose: translation by the offset, no rotation.
    let mut frames: Vec<DataObject> = sk
        .joints()
        .iter()
        .zip(&names)
        .map(|(j, n)| {
            let mut f = DataObject::new("Frame", Some(n));
            f.children
                .push(Child::Object(matrix_object(DMat4::from_translation(
                    mirror_point(j.offset),
                ))));
            f
        })
        .collect();
    for i in (1..sk.len()).rev() {
        let f = std::mem::take(&mut frames[i]);
        if let Some(p) = sk.joint(i).parent {
            frames[p].children.insert(1, Child::Object(f));
        }
    }
    // insert(1, ..) in reverse order keeps the children in skeleton order after the matrix.
    let root_frame = std::mem::take(&mut frames[0]);

    let mut items: Vec<Item> = TAKE_TEMPLATES
        .iter()
        .filter_map(|t| crate::writer::standard_template(t))
        .map(|t| Item::Template(t.clone()))
        .collect();
    let mut ticks_obj = DataObject::new("AnimTicksPerSecond", None);
    ticks_obj.values.push(Value::Int(ticks as i64));
    items.push(Item::Object(ticks_obj));

    let mut top = DataObject::new("Frame", Some(&format!("{}_scene", identifier(name))));
    top.children
        .push(Child::Object(matrix_object(DMat4::IDENTITY)));
    top.children.push(Child::Object(root_frame));
    if options.mesh
        && let Some(mesh) = take_mesh(motion, &names, options.bone_width)
    {
        let mut body = DataObject::new("Frame", Some("monocap_body"));
        body.children
            .push(Child::Object(matrix_object(DMat4::IDENTITY)));
        body.children.push(Child::Object(mesh));
        top.children.push(Child::Object(body));
    }
    items.push(Item::Object(top));

    let mut set = DataObject::new("AnimationSet", Some(&identifier(name)));
    for (j, joint) in sk.joints().iter().enumerate() {
        let key_frames = &joint_keys[j];
        let mut rots: Vec<DQuat> = key_frames
            .iter()
            .map(|&f| mirror_rotation(motion.frames[f].rotations[j]))
            .collect();
        make_hemisphere_consistent(&mut rots);
        let rot_keys: Vec<(u32, Vec<f64>)> = key_frames
            .iter()
            .zip(&rots)
            .map(|(&f, q)| ((f as u32) * per_frame, rotation_key_values(*q).to_vec()))
            .collect();
        let animated_position = joint.parent.is_none() || joint.has_position();
        let pos_frames: &[usize] = if animated_position {
            &position_keys
        } else {
            &key_frames[..1]
        };
        let pos_keys: Vec<(u32, Vec<f64>)> = pos_frames
            .iter()
            .map(|&f| {
                let p = mirror_point(joint.offset + motion.frames[f].translations[j]);
                ((f as u32) * per_frame, vec![p.x, p.y, p.z])
            })
            .collect();
        let mut a = DataObject::new("Animation", Some(&format!("anim_{}", names[j])));
        a.children.push(Child::Reference {
            name: names[j].clone(),
            guid: None,
        });
        a.children
            .push(Child::Object(key_object(0, "rot", &rot_keys)));
        a.children
            .push(Child::Object(key_object(2, "pos", &pos_keys)));
        set.children.push(Child::Object(a));
    }
    items.push(Item::Object(set));
    Ok(XFile {
        items,
        source: format!("take {name}"),
        ..Default::default()
    })
}

/// The octahedron mesh skinned to the frames (None if the skeleton has no bones).
fn take_mesh(motion: &Motion, names: &[String], width: f64) -> Option<DataObject> {
    let sk = &motion.skeleton;
    let rest = monocap_core::Pose::rest(sk.len());
    let world = sk.world_positions(&rest);
    let mut verts: Vec<DVec3> = Vec::new();
    let mut faces: Vec<[u32; 3]> = Vec::new();
    // Vertex ranges per bone-owning joint.
    let mut owned: Vec<Vec<u32>> = vec![Vec::new(); sk.len()];
    let mut add =
        |owner: usize, a: DVec3, b: DVec3, verts: &mut Vec<DVec3>, faces: &mut Vec<[u32; 3]>| {
            if (b - a).length() < MIN_BONE_LENGTH {
                return;
            }
            let start = verts.len() as u32;
            octahedron(a, b, width, verts, faces);
            owned[owner].extend(start..verts.len() as u32);
        };
    for (i, j) in sk.joints().iter().enumerate() {
        if let Some(p) = j.parent {
            add(p, world[p], world[i], &mut verts, &mut faces);
        }
        if let Some(e) = j.end_site {
            add(i, world[i], world[i] + e, &mut verts, &mut faces);
        }
    }
    if verts.is_empty() {
        return None;
    }
    let mut mesh = DataObject::new("Mesh", Some("monocap_body_mesh"));
    mesh.values.push(Value::Int(verts.len() as i64));
    for v in &verts {
        let m = mirror_point(*v);
        mesh.values.extend(floats(&[m.x, m.y, m.z]));
    }
    mesh.values.push(Value::Int(faces.len() as i64));
    for f in &faces {
        // Reversed for D3D's clockwise front faces (see the module docs).
        mesh.values.push(Value::Int(3));
        mesh.values
            .extend([f[2], f[1], f[0]].iter().map(|&i| Value::Int(i as i64)));
    }
    let mut mat_list = DataObject::new("MeshMaterialList", None);
    mat_list.values.push(Value::Int(1));
    mat_list.values.push(Value::Int(faces.len() as i64));
    mat_list
        .values
        .extend(std::iter::repeat_n(Value::Int(0), faces.len()));
    let mut mat = DataObject::new("Material", Some("monocap_grey"));
    mat.values = floats(&[0.7, 0.7, 0.75, 1.0, 20.0, 0.2, 0.2, 0.2, 0.0, 0.0, 0.0]);
    mat_list.children.push(Child::Object(mat));
    mesh.children.push(Child::Object(mat_list));
    let bones: Vec<usize> = (0..sk.len()).filter(|&i| !owned[i].is_empty()).collect();
    let mut header = DataObject::new("XSkinMeshHeader", None);
    header.values = vec![Value::Int(1), Value::Int(1), Value::Int(bones.len() as i64)];
    mesh.children.push(Child::Object(header));
    for &b in &bones {
        let mut sw = DataObject::new("SkinWeights", None);
        sw.values.push(Value::Str(names[b].clone()));
        sw.values.push(Value::Int(owned[b].len() as i64));
        sw.values
            .extend(owned[b].iter().map(|&i| Value::Int(i as i64)));
        sw.values
            .extend(std::iter::repeat_n(Value::Float(1.0), owned[b].len()));
        // Offset matrix: mesh space → the bone's space in the bind pose.
        let offset = DMat4::from_translation(-mirror_point(world[b]));
        sw.values.extend(floats(&offset.to_cols_array()));
        mesh.children.push(Child::Object(sw));
    }
    Some(mesh)
}

/// The take as `xof 0303txt 0032` text (see [`take_tree`]).
pub fn write_take(motion: &Motion, name: &str, options: &TakeOptions) -> Result<String, XError> {
    Ok(take_tree(motion, name, options)?.to_text())
}
