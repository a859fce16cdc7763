//! monocap's glTF 2.0 writer: a take as a binary `.glb` that three.js, Godot, Unity, Unreal and
//! Blender load.
//!
//! The file holds one node per joint (TRS: translation = the joint's offset, rotation = the rest
//! pose, which is the identity in monocap), a skin whose inverse bind matrices undo each joint's
//! rest world transform, a small skinned mesh (an octahedron per bone, every vertex bound to
//! the bone's parent joint with weight 1) so a viewer shows something, and one animation: per
//! joint a LINEAR rotation sampler (unit quaternions x,y,z,w, hemisphere-consistent from key to
//! key so interpolation never takes the long way) and a translation sampler for the root and
//! any joint with position channels. Key times are seconds, `frame index × frame time`.
//!
//! With [`GlbOptions::cubic`] the rotations and the root translation are CUBICSPLINE samplers
//! instead (glTF 2.0 spec, appendix C): per key the output holds in-tangent, value, out-tangent;
//! the tangents are stored per second, so an importer's `key interval × tangent` is the
//! per-frame tangent times the frames in the span. Joints other than the root with position
//! channels keep a LINEAR translation sampler keyed at every frame.
//!
//! glTF is right-handed, +Y up, metres; monocap's motions are right-handed and +Y up as well,
//! so only the unit changes: [`GlbOptions::scale`] gives metres per skeleton unit.
//!
//! The JSON is built with the `gltf-json` crate; the GLB container (header, JSON chunk padded
//! with spaces, BIN chunk padded with zeros, 4-byte alignment) is packed here.
//!
//! ```
//! use monocap_core::{Channel, Joint, Motion, Pose, Skeleton, glam::{DQuat, DVec3}};
//! let rot = vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation];
//! let skeleton = Skeleton::new(vec![
//!     Joint { name: "hips".into(), parent: None, offset: DVec3::ZERO,
//!             channels: rot.clone(), end_site: None },
//!     Joint { name: "spine".into(), parent: Some(0), offset: DVec3::new(0.0, 0.5, 0.0),
//!             channels: rot, end_site: Some(DVec3::new(0.0, 0.4, 0.0)) },
//! ]).unwrap();
//! let mut bent = Pose::rest(2);
//! bent.rotations[1] = DQuat::from_rotation_z(0.5);
//! let motion = Motion { skeleton, frame_time: 1.0 / 30.0, frames: vec![Pose::rest(2), bent] };
//! let glb = monocap_gltf::write_glb(&motion, "take", &Default::default()).unwrap();
//! assert_eq!(&glb[0..4], b"glTF");
//! assert_eq!(glb.len() % 4, 0);
//! ```

#![warn(missing_docs)]

use gltf_json as json;
use json::validation::Checked::Valid;
use json::{Index, Root};
use monocap_core::glam::{DMat4, DQuat, DVec3};
use monocap_core::rotation::make_hemisphere_consistent;
use monocap_core::{Motion, Pose};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// GLB magic "glTF" as a little-endian u32 (glTF 2.0 spec, section "GLB File Format").
const GLB_MAGIC: u32 = 0x4654_6C67;
/// GLB container version.
const GLB_VERSION: u32 = 2;
/// Chunk type "JSON".
const CHUNK_JSON: u32 = 0x4E4F_534A;
/// Chunk type "BIN\0".
const CHUNK_BIN: u32 = 0x004E_4942;
/// Bones shorter than this (metres) get no octahedron: a zero-length CMU joint such as
/// `LHipJoint` would only add degenerate triangles, which validators report.
const MIN_BONE_LENGTH_M: f64 = 1e-4;
/// Octahedron half-width as a fraction of the bone length: thin enough to read as a bone.
const BONE_WIDTH_FRACTION: f64 = 0.1;
/// Where along the bone the octahedron is widest, as a fraction of its length (the classic
/// "bone" glyph of 3-D packages).
const BONE_WAIST_FRACTION: f64 = 0.2;
/// Length (metres) of the marker octahedron drawn when a skeleton has no bone at all, so the
/// mesh is never empty.
const LONE_JOINT_MARKER_M: f64 = 0.05;
/// glTF stores joint indices of a vertex as unsigned shorts here, so at most this many joints.
const MAX_JOINTS: usize = u16::MAX as usize;

/// How to write the file.
#[derive(Clone, Debug, PartialEq)]
pub struct GlbOptions {
    /// Metres per skeleton unit (1 for monocap's own takes in metres; e.g. 0.0254 for a BVH
    /// file in inches). Applied to offsets, translations and the mesh.
    pub scale: f64,
    /// Per joint (in skeleton order), the frame indices to write as keys, strictly increasing
    /// and starting at frame 0 (the key-reduction stage provides them). `None` keys every
    /// frame. A joint whose list ends before the last frame holds its last key (glTF clamps).
    pub key_frames: Option<Vec<Vec<usize>>>,
    /// With `key_frames`: the root translation's own key frames (same rules), so a reduction
    /// that keys the root's rotation and translation apart is written as it was checked.
    /// `None` keys the root translation with the root's rotation list.
    pub root_translation_frames: Option<Vec<usize>>,
    /// Cubic Hermite curves to write as CUBICSPLINE samplers instead of LINEAR keys (the
    /// key-reduction stage fits them); excludes `key_frames`.
    pub cubic: Option<CubicAnimation>,
}

impl Default for GlbOptions {
    fn default() -> Self {
        Self {
            scale: 1.0,
            key_frames: None,
            root_translation_frames: None,
            cubic: None,
        }
    }
}

/// A take's cubic Hermite curves, one per joint rotation plus the root translation.
#[derive(Clone, Debug, PartialEq)]
pub struct CubicAnimation {
    /// Per joint (skeleton order), the local rotation as quaternion components x, y, z, w.
    /// An importer normalises after interpolating; the key values should be unit and
    /// hemisphere-consistent from key to key (written as given: flipping a key's sign would
    /// change the spline on both sides of it).
    pub rotations: Vec<CubicCurve<4>>,
    /// The root's translation channel (skeleton units, as `Pose::translations[0]`).
    pub root_translation: CubicCurve<3>,
}

/// One cubic Hermite curve: keys at frames, each with a value and in-/out-tangents per frame.
#[derive(Clone, Debug, PartialEq)]
pub struct CubicCurve<const N: usize> {
    /// Key frame indices, strictly increasing, starting at frame 0.
    pub frames: Vec<usize>,
    /// Value at each key.
    pub values: Vec<[f64; N]>,
    /// Tangent arriving at each key (units per frame).
    pub in_tangents: Vec<[f64; N]>,
    /// Tangent leaving each key (units per frame).
    pub out_tangents: Vec<[f64; N]>,
}

/// Everything that can go wrong writing a glTF file.
#[derive(Debug, thiserror::Error)]
pub enum GltfError {
    /// The motion cannot be written as it is (no frames, bad frame time, non-finite values…).
    #[error("cannot write glTF: {0}")]
    Motion(String),
    /// The options do not fit the motion.
    #[error("cannot write glTF: bad options: {0}")]
    Options(String),
    /// The JSON could not be serialised.
    #[error("cannot write glTF: JSON serialisation failed: {0}")]
    Json(#[from] serde_json::Error),
    /// Writing or renaming the file failed.
    #[error("{}: cannot {action}: {error}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// What was being done.
        action: &'static str,
        /// The operating system's error.
        #[source]
        error: std::io::Error,
    },
}

/// Writes `motion` as a binary glTF (.glb) file image; `name` names the animation and the scene.
pub fn write_glb(motion: &Motion, name: &str, options: &GlbOptions) -> Result<Vec<u8>, GltfError> {
    let (root, bin) = build(motion, name, options)?;
    let json = serde_json::to_vec(&root)?;
    pack_glb(&json, &bin)
}

/// Writes `motion` as a .glb file at `path`. The bytes go to a temporary file in the same folder
/// that is renamed into place once complete, so an interrupted write never leaves a file that
/// looks whole.
pub fn write_glb_to(
    path: &Path,
    motion: &Motion,
    name: &str,
    options: &GlbOptions,
) -> Result<(), GltfError> {
    let bytes = write_glb(motion, name, options)?;
    monocap_core::fsutil::write_atomic(path, &bytes).map_err(|error| GltfError::Io {
        path: path.to_path_buf(),
        action: "write",
        error,
    })
}

/// Packs a JSON chunk and a BIN chunk into a GLB container: 12-byte header, JSON padded with
/// spaces (0x20) and BIN padded with zeros to 4-byte boundaries, as the spec requires.
fn pack_glb(json: &[u8], bin: &[u8]) -> Result<Vec<u8>, GltfError> {
    let pad = |n: usize| (4 - n % 4) % 4;
    let json_len = json.len() + pad(json.len());
    let bin_len = bin.len() + pad(bin.len());
    let total = 12 + 8 + json_len + if bin.is_empty() { 0 } else { 8 + bin_len };
    let too_big = |what: &str| {
        GltfError::Motion(format!(
            "the {what} is larger than GLB's 32-bit length fields allow ({total} bytes in all)"
        ))
    };
    let total32 = u32::try_from(total).map_err(|_| too_big("file"))?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(&GLB_MAGIC.to_le_bytes());
    out.extend_from_slice(&GLB_VERSION.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    out.extend_from_slice(&(json_len as u32).to_le_bytes());
    out.extend_from_slice(&CHUNK_JSON.to_le_bytes());
    out.extend_from_slice(json);
    out.resize(out.len() + pad(json.len()), b' ');
    if !bin.is_empty() {
        out.extend_from_slice(&(bin_len as u32).to_le_bytes());
        out.extend_from_slice(&CHUNK_BIN.to_le_bytes());
        out.extend_from_slice(bin);
        out.resize(out.len() + pad(bin.len()), 0);
    }
    debug_assert_eq!(out.len(), total);
    Ok(out)
}

/// The binary buffer under construction: every buffer view starts on a 4-byte boundary, which
/// satisfies the alignment rule for every component type used here.
struct Bin {
    data: Vec<u8>,
}

impl Bin {
    fn view(
        &mut self,
        root: &mut Root,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
    ) -> Index<json::buffer::View> {
        self.data.resize(self.data.len().next_multiple_of(4), 0);
        let offset = self.data.len();
        self.data.extend_from_slice(bytes);
        root.push(json::buffer::View {
            buffer: Index::new(0),
            byte_length: bytes.len().into(),
            byte_offset: Some(offset.into()),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: Default::default(),
        })
    }
}

/// Which accessor to make: element type and component type.
struct Layout {
    type_: json::accessor::Type,
    component: json::accessor::ComponentType,
}

const F32_SCALAR: Layout = Layout {
    type_: json::accessor::Type::Scalar,
    component: json::accessor::ComponentType::F32,
};
const F32_VEC3: Layout = Layout {
    type_: json::accessor::Type::Vec3,
    component: json::accessor::ComponentType::F32,
};
const F32_VEC4: Layout = Layout {
    type_: json::accessor::Type::Vec4,
    component: json::accessor::ComponentType::F32,
};
const F32_MAT4: Layout = Layout {
    type_: json::accessor::Type::Mat4,
    component: json::accessor::ComponentType::F32,
};
const U16_VEC4: Layout = Layout {
    type_: json::accessor::Type::Vec4,
    component: json::accessor::ComponentType::U16,
};
const U32_SCALAR: Layout = Layout {
    type_: json::accessor::Type::Scalar,
    component: json::accessor::ComponentType::U32,
};

/// Adds an accessor over a fresh buffer view holding `bytes` (`count` elements).
#[allow(clippy::too_many_arguments)]
fn accessor(
    root: &mut Root,
    bin: &mut Bin,
    bytes: &[u8],
    count: usize,
    layout: Layout,
    target: Option<json::buffer::Target>,
    min_max: Option<(Vec<f32>, Vec<f32>)>,
    name: Option<String>,
) -> Index<json::Accessor> {
    let view = bin.view(root, bytes, target);
    let (min, max) = match min_max {
        Some((lo, hi)) => (Some(json::Value::from(lo)), Some(json::Value::from(hi))),
        None => (None, None),
    };
    root.push(json::Accessor {
        buffer_view: Some(view),
        byte_offset: None,
        count: count.into(),
        component_type: Valid(json::accessor::GenericComponentType(layout.component)),
        extensions: None,
        extras: Default::default(),
        type_: Valid(layout.type_),
        min,
        max,
        name,
        normalized: false,
        sparse: None,
    })
}

fn f32_bytes(values: impl IntoIterator<Item = f32>) -> Vec<u8> {
    values.into_iter().flat_map(f32::to_le_bytes).collect()
}

/// Component-wise minimum and maximum of VEC3 values.
fn bounds(points: &[[f32; 3]]) -> (Vec<f32>, Vec<f32>) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo.to_vec(), hi.to_vec())
}

fn to_f32(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// Checks the motion and options; returns the key frame list of every joint.
fn check(motion: &Motion, options: &GlbOptions) -> Result<Vec<Vec<usize>>, GltfError> {
    let joints = motion.skeleton.joints();
    let n = joints.len();
    let frames = motion.frames.len();
    if frames == 0 {
        return Err(GltfError::Motion("the motion has no frames".into()));
    }
    if !(motion.frame_time.is_finite() && motion.frame_time > 0.0) {
        return Err(GltfError::Motion(format!(
            "frame time {} s is not a positive number",
            motion.frame_time
        )));
    }
    if !(options.scale.is_finite() && options.scale > 0.0) {
        return Err(GltfError::Options(format!(
            "scale {} is not a positive number",
            options.scale
        )));
    }
    if n > MAX_JOINTS {
        return Err(GltfError::Motion(format!(
            "{n} joints; at most {MAX_JOINTS} fit the unsigned-short JOINTS_0 attribute"
        )));
    }
    for j in joints {
        let fine = j.offset.is_finite() && j.end_site.is_none_or(|e| e.is_finite());
        if !fine {
            return Err(GltfError::Motion(format!(
                "joint {:?}: offset or end site is not finite",
                j.name
            )));
        }
    }
    for (f, pose) in motion.frames.iter().enumerate() {
        if pose.rotations.len() != n || pose.translations.len() != n {
            return Err(GltfError::Motion(format!(
                "frame {f} has {} rotations and {} translations for {n} joints",
                pose.rotations.len(),
                pose.translations.len()
            )));
        }
        for (j, joint) in joints.iter().enumerate() {
            let q = pose.rotations[j];
            if !(q.is_finite() && q.length() > 0.0) {
                return Err(GltfError::Motion(format!(
                    "frame {f}, joint {:?}: rotation {q:?} is not a usable quaternion",
                    joint.name
                )));
            }
            if !pose.translations[j].is_finite() {
                return Err(GltfError::Motion(format!(
                    "frame {f}, joint {:?}: translation is not finite",
                    joint.name
                )));
            }
        }
    }
    let keys = match &options.key_frames {
        None => vec![(0..frames).collect::<Vec<usize>>(); n],
        Some(lists) => {
            if lists.len() != n {
                return Err(GltfError::Options(format!(
                    "{} key frame lists for {n} joints",
                    lists.len()
                )));
            }
            for (j, list) in lists.iter().enumerate() {
                check_list(list, frames, &format!("joint {:?}", joints[j].name))?;
            }
            lists.clone()
        }
    };
    if let Some(list) = &options.root_translation_frames {
        if options.key_frames.is_none() {
            return Err(GltfError::Options(
                "root_translation_frames needs key_frames".into(),
            ));
        }
        check_list(list, frames, "the root translation")?;
    }
    if let Some(c) = &options.cubic {
        if options.key_frames.is_some() {
            return Err(GltfError::Options(
                "key_frames and cubic curves exclude each other".into(),
            ));
        }
        if c.rotations.len() != n {
            return Err(GltfError::Options(format!(
                "{} cubic rotation curves for {n} joints",
                c.rotations.len()
            )));
        }
        for (j, curve) in c.rotations.iter().enumerate() {
            let what = format!("cubic rotation of joint {:?}", joints[j].name);
            check_curve(curve, frames, &what)?;
            if let Some(k) = curve
                .values
                .iter()
                .position(|v| v.iter().all(|&x| x == 0.0))
            {
                return Err(GltfError::Options(format!(
                    "{what}: key {k} is the zero quaternion"
                )));
            }
        }
        check_curve(&c.root_translation, frames, "cubic root translation")?;
    }
    Ok(keys)
}

/// A key list must start at frame 0, increase strictly and end within the motion.
fn check_list(list: &[usize], frames: usize, what: &str) -> Result<(), GltfError> {
    if list.first() != Some(&0) {
        return Err(GltfError::Options(format!(
            "key frames of {what} must start at frame 0"
        )));
    }
    if let Some(w) = list.windows(2).find(|w| w[1] <= w[0]) {
        return Err(GltfError::Options(format!(
            "key frames of {what} are not strictly increasing ({} then {})",
            w[0], w[1]
        )));
    }
    if let Some(&last) = list.last().filter(|&&k| k >= frames) {
        return Err(GltfError::Options(format!(
            "key frame {last} of {what} is past the last frame ({})",
            frames - 1
        )));
    }
    Ok(())
}

/// A cubic curve: a good key list, one value and two tangents per key, all finite.
fn check_curve<const N: usize>(
    c: &CubicCurve<N>,
    frames: usize,
    what: &str,
) -> Result<(), GltfError> {
    check_list(&c.frames, frames, what)?;
    let k = c.frames.len();
    if c.values.len() != k || c.in_tangents.len() != k || c.out_tangents.len() != k {
        return Err(GltfError::Options(format!(
            "{what}: {k} key frames but {} values, {} in- and {} out-tangents",
            c.values.len(),
            c.in_tangents.len(),
            c.out_tangents.len()
        )));
    }
    let all = c.values.iter().chain(&c.in_tangents).chain(&c.out_tangents);
    if all.flatten().any(|x| !x.is_finite()) {
        return Err(GltfError::Options(format!(
            "{what}: a value or tangent is not finite"
        )));
    }
    Ok(())
}

/// Builds the glTF document and its binary buffer.
fn build(motion: &Motion, name: &str, options: &GlbOptions) -> Result<(Root, Vec<u8>), GltfError> {
    let keys = check(motion, options)?;
    let skeleton = motion.skeleton.scaled(options.scale);
    let joints = skeleton.joints();
    let n = joints.len();
    let mut root = Root {
        asset: json::Asset {
            generator: Some(format!("monocap-gltf {}", env!("CARGO_PKG_VERSION"))),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut bin = Bin { data: Vec::new() };

    // Joint nodes first, so node index = joint index = skin joint index.
    for (i, j) in joints.iter().enumerate() {
        let children: Vec<Index<json::Node>> =
            skeleton.children(i).map(|c| Index::new(c as u32)).collect();
        root.push(json::Node {
            name: Some(j.name.clone()),
            translation: Some(to_f32(j.offset)),
            // monocap's rest pose has no rotation; animated nodes must use TRS, not `matrix`.
            rotation: Some(json::scene::UnitQuaternion([0.0, 0.0, 0.0, 1.0])),
            children: (!children.is_empty()).then_some(children),
            ..Default::default()
        });
    }

    // Inverse bind matrices: the inverse of each joint's rest world transform, column-major.
    let rest = skeleton.world_transforms(&Pose::rest(n));
    let mut ibm = Vec::with_capacity(n * 16);
    for w in &rest {
        let m = DMat4::from_rotation_translation(w.rotation, w.position).inverse();
        let mut cols = m.to_cols_array().map(|v| v as f32);
        // The spec requires the fourth row to be exactly 0, 0, 0, 1.
        cols[3] = 0.0;
        cols[7] = 0.0;
        cols[11] = 0.0;
        cols[15] = 1.0;
        ibm.extend(cols);
    }
    let ibm_accessor = accessor(
        &mut root,
        &mut bin,
        &f32_bytes(ibm),
        n,
        F32_MAT4,
        None,
        None,
        Some("inverseBindMatrices".into()),
    );

    // Geometry: an octahedron per bone in the bind pose, bound to the bone's parent joint.
    let mut segments: Vec<(usize, DVec3, DVec3)> = Vec::new();
    for (i, j) in joints.iter().enumerate() {
        if let Some(p) = j.parent {
            segments.push((p, rest[p].position, rest[i].position));
        }
        if let Some(e) = j.end_site {
            let a = rest[i].position;
            segments.push((i, a, a + rest[i].rotation * e));
        }
    }
    segments.retain(|(_, a, b)| (*b - *a).length() >= MIN_BONE_LENGTH_M);
    if segments.is_empty() {
        let a = rest[0].position;
        segments.push((0, a, a + DVec3::Y * LONE_JOINT_MARKER_M));
    }
    let mut positions: Vec<[f32; 3]> = Vec::new();
    let mut bone_of_vertex: Vec<u16> = Vec::new();
    let mut indices: Vec<u32> = Vec::new();
    for (joint, a, b) in &segments {
        let base = positions.len() as u32;
        let (verts, tris) = octahedron(*a, *b);
        positions.extend(verts.iter().map(|v| to_f32(*v)));
        bone_of_vertex.extend(std::iter::repeat_n(*joint as u16, verts.len()));
        indices.extend(tris.iter().flatten().map(|k| base + *k));
    }
    let vertex_count = positions.len();
    let pos_accessor = accessor(
        &mut root,
        &mut bin,
        &f32_bytes(positions.iter().flatten().copied()),
        vertex_count,
        F32_VEC3,
        Some(json::buffer::Target::ArrayBuffer),
        Some(bounds(&positions)),
        None,
    );
    let joints_bytes: Vec<u8> = bone_of_vertex
        .iter()
        .flat_map(|&b| [b, 0, 0, 0])
        .flat_map(u16::to_le_bytes)
        .collect();
    let joints_accessor = accessor(
        &mut root,
        &mut bin,
        &joints_bytes,
        vertex_count,
        U16_VEC4,
        Some(json::buffer::Target::ArrayBuffer),
        None,
        None,
    );
    let weights_accessor = accessor(
        &mut root,
        &mut bin,
        &f32_bytes((0..vertex_count).flat_map(|_| [1.0, 0.0, 0.0, 0.0])),
        vertex_count,
        F32_VEC4,
        Some(json::buffer::Target::ArrayBuffer),
        None,
        None,
    );
    let index_accessor = accessor(
        &mut root,
        &mut bin,
        &indices
            .iter()
            .flat_map(|i| i.to_le_bytes())
            .collect::<Vec<u8>>(),
        indices.len(),
        U32_SCALAR,
        Some(json::buffer::Target::ElementArrayBuffer),
        None,
        None,
    );
    let attributes = BTreeMap::from([
        (Valid(json::mesh::Semantic::Positions), pos_accessor),
        (Valid(json::mesh::Semantic::Joints(0)), joints_accessor),
        (Valid(json::mesh::Semantic::Weights(0)), weights_accessor),
    ]);
    let mesh = root.push(json::Mesh {
        extensions: None,
        extras: Default::default(),
        name: Some("bones".into()),
        primitives: vec![json::mesh::Primitive {
            attributes,
            extensions: None,
            extras: Default::default(),
            indices: Some(index_accessor),
            material: None,
            mode: Valid(json::mesh::Mode::Triangles),
            targets: None,
        }],
        weights: None,
    });
    let skin = root.push(json::Skin {
        extensions: None,
        extras: Default::default(),
        inverse_bind_matrices: Some(ibm_accessor),
        joints: (0..n).map(|i| Index::new(i as u32)).collect(),
        name: Some("skeleton".into()),
        skeleton: Some(Index::new(0)),
    });
    // The skinned mesh node sits at the scene root with no transform of its own (the spec says
    // a skinned mesh's node transform is ignored; validators warn when it has one).
    let mesh_node = root.push(json::Node {
        name: Some("bones".into()),
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });
    let scene = root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: Some(name.to_string()),
        nodes: vec![Index::new(0), mesh_node],
    });
    root.scene = Some(scene);

    // Animation. Samplers with the same key list share one time accessor.
    let mut times = TimeInputs {
        cache: HashMap::new(),
        frame_time: motion.frame_time,
    };
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    let ft = motion.frame_time;
    let rotation = json::animation::Property::Rotation;
    let translation = json::animation::Property::Translation;
    for (j, joint) in joints.iter().enumerate() {
        let is_root = joint.parent.is_none();
        if let Some(c) = &options.cubic {
            // Rotations as the caller's spline: its values are already hemisphere-consistent
            // (flipping a key here would change the spans on both sides of it).
            let curve = &c.rotations[j];
            let input = times.get(&mut root, &mut bin, &curve.frames)?;
            let out = cubic_output(&mut root, &mut bin, curve, F32_VEC4, |v| v, 1.0 / ft);
            let s = (input, out, json::animation::Interpolation::CubicSpline);
            push_channel(&mut samplers, &mut channels, s, j, rotation);
            if is_root {
                let curve = &c.root_translation;
                let input = times.get(&mut root, &mut bin, &curve.frames)?;
                let scale = options.scale;
                let off = joint.offset.to_array();
                // Values are the joint's offset plus the channel; tangents only get the scale.
                let value = |v: [f64; 3]| std::array::from_fn(|c| off[c] + v[c] * scale);
                let out = cubic_output(&mut root, &mut bin, curve, F32_VEC3, value, scale / ft);
                let s = (input, out, json::animation::Interpolation::CubicSpline);
                push_channel(&mut samplers, &mut channels, s, j, translation);
            } else if joint.has_position() {
                let all: Vec<usize> = (0..motion.frames.len()).collect();
                let input = times.get(&mut root, &mut bin, &all)?;
                let out = linear_translations(&mut root, &mut bin, motion, j, joint, &all, options);
                let s = (input, out, json::animation::Interpolation::Linear);
                push_channel(&mut samplers, &mut channels, s, j, translation);
            }
            continue;
        }
        let list = &keys[j];
        let input = times.get(&mut root, &mut bin, list)?;
        let mut quats: Vec<DQuat> = list
            .iter()
            .map(|&k| motion.frames[k].rotations[j].normalize())
            .collect();
        make_hemisphere_consistent(&mut quats);
        // monocap keeps (w, x, y, z); glTF wants x, y, z, w.
        let rot_out = accessor(
            &mut root,
            &mut bin,
            &f32_bytes(
                quats
                    .iter()
                    .flat_map(|q| [q.x as f32, q.y as f32, q.z as f32, q.w as f32]),
            ),
            list.len(),
            F32_VEC4,
            None,
            None,
            None,
        );
        let s = (input, rot_out, json::animation::Interpolation::Linear);
        push_channel(&mut samplers, &mut channels, s, j, rotation);
        if is_root || joint.has_position() {
            let own = options.root_translation_frames.as_ref().filter(|_| is_root);
            let (list, input) = match own {
                Some(l) => (l, times.get(&mut root, &mut bin, l)?),
                None => (list, input),
            };
            let out = linear_translations(&mut root, &mut bin, motion, j, joint, list, options);
            let s = (input, out, json::animation::Interpolation::Linear);
            push_channel(&mut samplers, &mut channels, s, j, translation);
        }
    }
    root.push(json::Animation {
        extensions: None,
        extras: Default::default(),
        channels,
        name: Some(name.to_string()),
        samplers,
    });

    let byte_length = bin.data.len();
    root.push(json::Buffer {
        byte_length: byte_length.into(),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    Ok((root, bin.data))
}

/// Key times in seconds as the file stores them (f32), checked to be strictly increasing after
/// the rounding to f32.
fn key_times(list: &[usize], frame_time: f64) -> Result<Vec<f32>, GltfError> {
    let times: Vec<f32> = list
        .iter()
        .map(|&k| (k as f64 * frame_time) as f32)
        .collect();
    if let Some(i) = (1..times.len()).find(|&i| times[i] <= times[i - 1]) {
        return Err(GltfError::Motion(format!(
            "frames {} and {} get the same 32-bit key time {} s (frame time {frame_time} s is \
             too small for this length)",
            list[i - 1],
            list[i],
            times[i]
        )));
    }
    Ok(times)
}

/// Time accessors already written, by key list.
struct TimeInputs {
    cache: HashMap<Vec<usize>, Index<json::Accessor>>,
    frame_time: f64,
}

impl TimeInputs {
    /// The input accessor of `list` (key times in seconds), written on first use.
    fn get(
        &mut self,
        root: &mut Root,
        bin: &mut Bin,
        list: &[usize],
    ) -> Result<Index<json::Accessor>, GltfError> {
        if let Some(&a) = self.cache.get(list) {
            return Ok(a);
        }
        let times = key_times(list, self.frame_time)?;
        let (lo, hi) = (times[0], times[times.len() - 1]);
        let a = accessor(
            root,
            bin,
            &f32_bytes(times),
            list.len(),
            F32_SCALAR,
            None,
            Some((vec![lo], vec![hi])),
            None,
        );
        self.cache.insert(list.to_vec(), a);
        Ok(a)
    }
}

/// The LINEAR translation output of joint `j` at the frames of `list` (offset + channel value).
fn linear_translations(
    root: &mut Root,
    bin: &mut Bin,
    motion: &Motion,
    j: usize,
    joint: &monocap_core::Joint,
    list: &[usize],
    options: &GlbOptions,
) -> Index<json::Accessor> {
    let scale = options.scale;
    let translations = list
        .iter()
        .flat_map(|&k| to_f32(joint.offset + motion.frames[k].translations[j] * scale));
    accessor(
        root,
        bin,
        &f32_bytes(translations),
        list.len(),
        F32_VEC3,
        None,
        None,
        None,
    )
}

/// A CUBICSPLINE output accessor: per key in-tangent, value, out-tangent (glTF's order), the
/// values through `value` and the per-frame tangents times `tangent_factor` (1 / frame time
/// makes them per second, as the spec stores them; a length scale multiplies in).
fn cubic_output<const N: usize>(
    root: &mut Root,
    bin: &mut Bin,
    curve: &CubicCurve<N>,
    layout: Layout,
    value: impl Fn([f64; N]) -> [f64; N],
    tangent_factor: f64,
) -> Index<json::Accessor> {
    let per_s = |v: &[f64; N]| v.map(|x| (x * tangent_factor) as f32);
    let mut out: Vec<f32> = Vec::with_capacity(3 * N * curve.frames.len());
    for k in 0..curve.frames.len() {
        out.extend(per_s(&curve.in_tangents[k]));
        out.extend(value(curve.values[k]).map(|x| x as f32));
        out.extend(per_s(&curve.out_tangents[k]));
    }
    accessor(
        root,
        bin,
        &f32_bytes(out),
        3 * curve.frames.len(),
        layout,
        None,
        None,
        None,
    )
}

fn push_channel(
    samplers: &mut Vec<json::animation::Sampler>,
    channels: &mut Vec<json::animation::Channel>,
    (input, output, interpolation): (
        Index<json::Accessor>,
        Index<json::Accessor>,
        json::animation::Interpolation,
    ),
    node: usize,
    path: json::animation::Property,
) {
    let sampler = Index::new(samplers.len() as u32);
    samplers.push(json::animation::Sampler {
        extensions: None,
        extras: Default::default(),
        input,
        interpolation: Valid(interpolation),
        output,
    });
    channels.push(json::animation::Channel {
        sampler,
        target: json::animation::Target {
            extensions: None,
            extras: Default::default(),
            node: Index::new(node as u32),
            path: Valid(path),
        },
        extensions: None,
        extras: Default::default(),
    });
}

/// A bone glyph from `a` to `b`: six vertices (the two tips and a square waist) and eight
/// triangles wound counter-clockwise seen from outside (glTF front faces).
fn octahedron(a: DVec3, b: DVec3) -> ([DVec3; 6], [[u32; 3]; 8]) {
    let d = b - a;
    let len = d.length();
    let axis = d / len;
    let u = axis.any_orthonormal_vector();
    let v = axis.cross(u);
    let waist = a + d * BONE_WAIST_FRACTION;
    let r = len * BONE_WIDTH_FRACTION;
    let verts = [
        a,
        b,
        waist + u * r,
        waist + v * r,
        waist - u * r,
        waist - v * r,
    ];
    let mut tris = [[0u32; 3]; 8];
    for i in 0..4u32 {
        let r0 = 2 + i;
        let r1 = 2 + (i + 1) % 4;
        tris[i as usize] = [0, r0, r1];
        tris[4 + i as usize] = [1, r1, r0];
    }
    // Fix the winding from geometry rather than reasoning about handedness: the waist centre
    // lies inside the convex glyph, so an outward normal points away from it.
    for t in &mut tris {
        let [p0, p1, p2] = t.map(|k| verts[k as usize]);
        let normal = (p1 - p0).cross(p2 - p0);
        if normal.dot((p0 + p1 + p2) / 3.0 - waist) < 0.0 {
            t.swap(1, 2);
        }
    }
    (verts, tris)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glb_container_layout_by_hand() {
        // 5-byte JSON → padded to 8 with spaces; 3-byte BIN → padded to 4 with zeros.
        let out = pack_glb(b"{\"a\"}", &[1, 2, 3]).unwrap();
        assert_eq!(out.len(), 12 + 8 + 8 + 8 + 4);
        assert_eq!(&out[0..4], b"glTF");
        assert_eq!(u32::from_le_bytes(out[4..8].try_into().unwrap()), 2);
        assert_eq!(u32::from_le_bytes(out[8..12].try_into().unwrap()), 40);
        assert_eq!(u32::from_le_bytes(out[12..16].try_into().unwrap()), 8);
        assert_eq!(&out[16..20], b"JSON");
        assert_eq!(&out[20..28], b"{\"a\"}   ");
        assert_eq!(u32::from_le_bytes(out[28..32].try_into().unwrap()), 4);
        assert_eq!(&out[32..36], b"BIN\0");
        assert_eq!(&out[36..40], &[1, 2, 3, 0]);
    }

    #[test]
    fn octahedron_faces_point_outward() {
        let a = DVec3::new(0.1, 0.2, 0.3);
        let b = DVec3::new(0.4, -0.5, 0.9);
        let (verts, tris) = octahedron(a, b);
        let centre = verts.iter().copied().sum::<DVec3>() / 6.0;
        for t in tris {
            let [p0, p1, p2] = t.map(|k| verts[k as usize]);
            let n = (p1 - p0).cross(p2 - p0);
            assert!(n.dot((p0 + p1 + p2) / 3.0 - centre) > 0.0, "{t:?}");
        }
    }
}
