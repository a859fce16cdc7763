//! Typed views on the generic tree: frames, meshes with skin weights, animation sets. They
//! read the values by the standard templates' layout and check every count against the
//! values actually present, so a malformed file gives an error instead of a panic.

use monocap_core::glam::{DMat4, DVec3};

use crate::error::XError;
use crate::tree::{DataObject, Value, XFile};

/// One `Frame` of the hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameInfo {
    /// Frame name (empty for an unnamed frame).
    pub name: String,
    /// Index of the enclosing frame in the list, None for a top-level frame.
    pub parent: Option<usize>,
    /// The 16 `FrameTransformMatrix` values as written (row-vector layout, translation in
    /// elements 12–14), None when the frame has none.
    pub matrix: Option<[f64; 16]>,
}

impl FrameInfo {
    /// The frame's local transform for column vectors (the file's matrix transposed), in the
    /// file's own left-handed space; identity when the frame has no matrix.
    pub fn local(&self) -> DMat4 {
        self.matrix
            .map(|m| DMat4::from_cols_array(&m))
            .unwrap_or(DMat4::IDENTITY)
    }
}

/// One `SkinWeights` block: which vertices a frame moves and by how much.
#[derive(Clone, Debug, PartialEq)]
pub struct SkinWeightsInfo {
    /// The frame (bone) these weights bind to.
    pub frame: String,
    /// Vertex indices into the mesh.
    pub indices: Vec<u32>,
    /// One weight per index.
    pub weights: Vec<f64>,
    /// The offset matrix (mesh space to bone space), 16 values as written.
    pub offset: [f64; 16],
}

/// One `Mesh`: geometry and skinning.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshInfo {
    /// Mesh name, if any.
    pub name: Option<String>,
    /// Name of the frame that holds the mesh (None at top level).
    pub frame: Option<String>,
    /// Vertex positions as written.
    pub vertices: Vec<DVec3>,
    /// Faces as vertex index lists.
    pub faces: Vec<Vec<u32>>,
    /// The skin weights, one block per bone.
    pub skin_weights: Vec<SkinWeightsInfo>,
}

/// What an `AnimationKey` animates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KeyKind {
    /// keyType 0: quaternions w, x, y, z.
    Rotation,
    /// keyType 1: x, y, z scale.
    Scale,
    /// keyType 2: x, y, z position.
    Position,
    /// keyType 3 (Microsoft's documentation) or 4 (what exporters write): 16 matrix values.
    Matrix,
}

impl KeyKind {
    /// The kind for a keyType code, or None.
    pub fn from_code(code: i64) -> Option<KeyKind> {
        Some(match code {
            0 => KeyKind::Rotation,
            1 => KeyKind::Scale,
            2 => KeyKind::Position,
            3 | 4 => KeyKind::Matrix,
            _ => return None,
        })
    }

    /// How many values each key of this kind holds.
    pub fn value_count(self) -> usize {
        match self {
            KeyKind::Rotation => 4,
            KeyKind::Scale | KeyKind::Position => 3,
            KeyKind::Matrix => 16,
        }
    }
}

/// One key: a time in ticks and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Key {
    /// Time in ticks (see [`XFile::ticks_per_second`]).
    pub time: u32,
    /// The values (4 for rotation, 3 for scale/position, 16 for matrix).
    pub values: Vec<f64>,
}

/// One `AnimationKey` block.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimationKeyInfo {
    /// What it animates.
    pub kind: KeyKind,
    /// The keyType code as written (3 and 4 both mean matrix).
    pub code: u32,
    /// The keys in file order.
    pub keys: Vec<Key>,
}

/// One `Animation`: the keys for one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimationInfo {
    /// The Animation object's own name, if any.
    pub name: Option<String>,
    /// The animated frame (from the `{ Frame }` reference).
    pub target: Option<String>,
    /// The key blocks.
    pub keys: Vec<AnimationKeyInfo>,
    /// `AnimationOptions` (openclosed, positionquality), if present.
    pub options: Option<[u32; 2]>,
}

/// One `AnimationSet`.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimationSetInfo {
    /// Set name, if any.
    pub name: Option<String>,
    /// Its animations.
    pub animations: Vec<AnimationInfo>,
}

/// Reads values of one object in order, with errors that name the object and its position.
struct Cursor<'a> {
    obj: &'a DataObject,
    pos: usize,
    file: &'a str,
}

impl<'a> Cursor<'a> {
    fn new(obj: &'a DataObject, file: &'a str) -> Cursor<'a> {
        Cursor { obj, pos: 0, file }
    }
    fn err(&self, m: impl Into<String>) -> XError {
        let what = match &self.obj.name {
            Some(n) => format!("{} {n}", self.obj.template),
            None => self.obj.template.clone(),
        };
        XError::parse(
            self.file,
            self.obj.location,
            format!("{what}: {}", m.into()),
        )
    }
    fn next(&mut self, what: &str) -> Result<&'a Value, XError> {
        let v = self.obj.values.get(self.pos).ok_or_else(|| {
            self.err(format!(
                "{what} missing (only {} values)",
                self.obj.values.len()
            ))
        })?;
        self.pos += 1;
        Ok(v)
    }
    fn remaining(&self) -> usize {
        self.obj.values.len() - self.pos
    }
    fn int(&mut self, what: &str) -> Result<i64, XError> {
        let v = self.next(what)?;
        v.as_i64()
            .ok_or_else(|| self.err(format!("{what} should be an integer, found {v:?}")))
    }
    fn uint(&mut self, what: &str) -> Result<u32, XError> {
        let i = self.int(what)?;
        u32::try_from(i).map_err(|_| self.err(format!("{what} {i} is not a DWORD")))
    }
    /// A count of items that take at least `per_item` values each, checked against the values
    /// left so that nothing is allocated for a count the file cannot hold.
    fn count(&mut self, what: &str, per_item: usize) -> Result<usize, XError> {
        let n = self.uint(what)? as usize;
        if n.saturating_mul(per_item) > self.remaining() {
            return Err(self.err(format!(
                "{what} is {n} but only {} values follow",
                self.remaining()
            )));
        }
        Ok(n)
    }
    fn float(&mut self, what: &str) -> Result<f64, XError> {
        let v = self.next(what)?;
        v.as_f64()
            .ok_or_else(|| self.err(format!("{what} should be a number, found {v:?}")))
    }
    fn string(&mut self, what: &str) -> Result<String, XError> {
        let v = self.next(what)?;
        v.as_str()
            .map(str::to_string)
            .ok_or_else(|| self.err(format!("{what} should be a string, found {v:?}")))
    }
    fn matrix(&mut self, what: &str) -> Result<[f64; 16], XError> {
        let mut m = [0.0; 16];
        for x in &mut m {
            *x = self.float(what)?;
        }
        Ok(m)
    }
}

fn parse_skin_weights(
    o: &DataObject,
    mesh: &MeshInfo,
    file: &str,
) -> Result<SkinWeightsInfo, XError> {
    let mut c = Cursor::new(o, file);
    let frame = c.string("transformNodeName")?;
    let n = c.count("nWeights", 2)?;
    let mut indices = Vec::with_capacity(n);
    for _ in 0..n {
        let i = c.int("vertex index")?;
        if i < 0 || i as usize >= mesh.vertices.len() {
            return Err(XError::parse(
                file,
                o.location,
                format!(
                    "SkinWeights for frame {frame}: vertex index {i} out of range (mesh {} has {} vertices)",
                    mesh.name.as_deref().unwrap_or("(unnamed)"),
                    mesh.vertices.len()
                ),
            ));
        }
        indices.push(i as u32);
    }
    let mut weights = Vec::with_capacity(n);
    for _ in 0..n {
        weights.push(c.float("weight")?);
    }
    let offset = c.matrix("matrixOffset")?;
    Ok(SkinWeightsInfo {
        frame,
        indices,
        weights,
        offset,
    })
}

/// Reads one Mesh object (its vertices, faces and skin weights).
pub(crate) fn parse_mesh(
    o: &DataObject,
    frame: Option<&str>,
    file: &str,
) -> Result<MeshInfo, XError> {
    let mut c = Cursor::new(o, file);
    let nv = c.count("nVertices", 3)?;
    let mut vertices = Vec::with_capacity(nv);
    for _ in 0..nv {
        let x = c.float("vertex x")?;
        let y = c.float("vertex y")?;
        let z = c.float("vertex z")?;
        vertices.push(DVec3::new(x, y, z));
    }
    let nf = c.count("nFaces", 1)?;
    let mut faces = Vec::with_capacity(nf);
    for f in 0..nf {
        let k = c.count("nFaceVertexIndices", 1)?;
        let mut face = Vec::with_capacity(k);
        for _ in 0..k {
            let i = c.uint("face vertex index")?;
            if i as usize >= nv {
                return Err(c.err(format!(
                    "face {f}: vertex index {i} out of range (mesh has {nv} vertices)"
                )));
            }
            face.push(i);
        }
        faces.push(face);
    }
    let mut mesh = MeshInfo {
        name: o.name.clone(),
        frame: frame.map(str::to_string),
        vertices,
        faces,
        skin_weights: Vec::new(),
    };
    for child in o.objects().filter(|c| c.template == "SkinWeights") {
        let sw = parse_skin_weights(child, &mesh, file)?;
        mesh.skin_weights.push(sw);
    }
    Ok(mesh)
}

fn parse_animation(o: &DataObject, file: &str) -> Result<AnimationInfo, XError> {
    let mut anim = AnimationInfo {
        name: o.name.clone(),
        target: o.references().next().map(str::to_string),
        keys: Vec::new(),
        options: None,
    };
    for child in o.objects() {
        match child.template.as_str() {
            "AnimationKey" => {
                let mut c = Cursor::new(child, file);
                let code = c.uint("keyType")?;
                let kind = KeyKind::from_code(code as i64)
                    .ok_or_else(|| c.err(format!("unknown keyType {code}")))?;
                let n = c.count("nKeys", 2)?;
                let mut keys = Vec::with_capacity(n);
                for k in 0..n {
                    let time = c.uint("key time")?;
                    let count = c.uint("key value count")? as usize;
                    if count != kind.value_count() {
                        return Err(c.err(format!(
                            "key {k} of a {kind:?} key has {count} values, expected {}",
                            kind.value_count()
                        )));
                    }
                    let mut values = Vec::with_capacity(count);
                    for _ in 0..count {
                        values.push(c.float("key value")?);
                    }
                    keys.push(Key { time, values });
                }
                anim.keys.push(AnimationKeyInfo { kind, code, keys });
            }
            "AnimationOptions" => {
                let mut c = Cursor::new(child, file);
                anim.options = Some([c.uint("openclosed")?, c.uint("positionquality")?]);
            }
            // Some exporters nest the target frame instead of referring to it.
            "Frame" if anim.target.is_none() => anim.target = child.name.clone(),
            _ => {}
        }
    }
    Ok(anim)
}

impl XFile {
    /// The frame hierarchy, parents before children (depth first, file order).
    pub fn frames(&self) -> Vec<FrameInfo> {
        fn walk(o: &DataObject, parent: Option<usize>, out: &mut Vec<FrameInfo>) {
            let me = out.len();
            let matrix = o.child("FrameTransformMatrix").and_then(|m| {
                let vals: Vec<f64> = m.values.iter().filter_map(Value::as_f64).collect();
                <[f64; 16]>::try_from(vals.get(..16)?).ok()
            });
            out.push(FrameInfo {
                name: o.name.clone().unwrap_or_default(),
                parent,
                matrix,
            });
            for c in o.objects().filter(|c| c.template == "Frame") {
                walk(c, Some(me), out);
            }
        }
        let mut out = Vec::new();
        for o in self.objects().filter(|o| o.template == "Frame") {
            walk(o, None, &mut out);
        }
        out
    }

    /// Every mesh (in frames or at top level), with its skin weights checked against it.
    pub fn meshes(&self) -> Result<Vec<MeshInfo>, XError> {
        fn walk(
            o: &DataObject,
            frame: Option<&str>,
            file: &str,
            out: &mut Vec<MeshInfo>,
        ) -> Result<(), XError> {
            if o.template == "Mesh" {
                out.push(parse_mesh(o, frame, file)?);
                return Ok(());
            }
            if o.template == "Frame" {
                let name = o.name.as_deref();
                for c in o.objects() {
                    walk(c, name, file, out)?;
                }
            }
            Ok(())
        }
        let mut out = Vec::new();
        for o in self.objects() {
            walk(o, None, &self.source, &mut out)?;
        }
        Ok(out)
    }

    /// Every AnimationSet with its animations and keys.
    pub fn animation_sets(&self) -> Result<Vec<AnimationSetInfo>, XError> {
        let mut out = Vec::new();
        for set in self.objects().filter(|o| o.template == "AnimationSet") {
            let mut info = AnimationSetInfo {
                name: set.name.clone(),
                animations: Vec::new(),
            };
            for a in set.objects().filter(|o| o.template == "Animation") {
                info.animations.push(parse_animation(a, &self.source)?);
            }
            out.push(info);
        }
        Ok(out)
    }

    /// The `AnimTicksPerSecond` value, None when the file has none (then key times have no
    /// stated unit; DirectX assumes 4800 ticks per second).
    pub fn ticks_per_second(&self) -> Option<u32> {
        self.objects()
            .find(|o| o.template == "AnimTicksPerSecond")
            .and_then(|o| o.values.first())
            .and_then(Value::as_i64)
            .and_then(|v| u32::try_from(v).ok())
    }

    /// Builds every view once, so that a file whose content contradicts itself fails to load.
    pub fn validate(&self) -> Result<(), XError> {
        self.meshes()?;
        self.animation_sets()?;
        Ok(())
    }
}
