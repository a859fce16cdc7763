//! Marker sets as data: which markers an actor wears, which limbs join them, their colours, and
//! which skeleton joints they stand for.

use crate::error::CoreError;
use crate::skeleton::Skeleton;
use glam::DVec3;
use serde::Deserialize;
use std::collections::HashMap;

/// An 8-bit sRGB colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub struct Colour {
    /// Red.
    pub r: u8,
    /// Green.
    pub g: u8,
    /// Blue.
    pub b: u8,
}

impl Colour {
    /// A colour from its three channels.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Colour {
        Colour { r, g, b }
    }

    /// The channels as an array.
    pub fn to_array(self) -> [u8; 3] {
        [self.r, self.g, self.b]
    }

    /// Parses a palette name (`red`, `green`, `blue`, `pink`, `yellow`) or `#rrggbb`.
    pub fn parse(text: &str) -> Option<Colour> {
        if let Some((_, c)) = PALETTE.iter().find(|(n, _)| n.eq_ignore_ascii_case(text)) {
            return Some(*c);
        }
        let hex = text.strip_prefix('#')?;
        if hex.len() != 6 || !hex.is_ascii() {
            return None;
        }
        let v = u32::from_str_radix(hex, 16).ok()?;
        Some(Colour::rgb((v >> 16) as u8, (v >> 8) as u8, v as u8))
    }

    /// The palette name of this colour, or its `#rrggbb` form.
    pub fn name(self) -> String {
        PALETTE
            .iter()
            .find(|(_, c)| *c == self)
            .map(|(n, _)| (*n).to_string())
            .unwrap_or_else(|| format!("#{:02x}{:02x}{:02x}", self.r, self.g, self.b))
    }
}

/// The default marker palette: five fluorescent colours as they look under UV light.
///
/// Saturated and far apart in hue (red 0°, yellow ~55°, green ~125°, blue ~225°, pink ~315°) so
/// that classification by hue stays robust to brightness changes.
pub const PALETTE: [(&str, Colour); 5] = [
    ("red", Colour::rgb(255, 40, 30)),
    ("green", Colour::rgb(40, 255, 70)),
    ("blue", Colour::rgb(50, 110, 255)),
    ("pink", Colour::rgb(255, 60, 210)),
    ("yellow", Colour::rgb(250, 240, 40)),
];

/// One marker the actor wears.
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    /// Name, from the actor's own point of view (`l_hand` is the actor's left hand).
    pub name: String,
    /// Joints whose mean origin the marker stands for; empty means "use the rig map".
    pub joints: Vec<String>,
    /// The colour the user fixed for the init pose, if any.
    pub colour: Option<Colour>,
}

/// A rigid segment between two markers, directed parent → child (the solver's tree).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limb {
    /// Index of the parent marker.
    pub parent: usize,
    /// Index of the child marker.
    pub child: usize,
}

/// A named set of markers and the limbs between them; the limbs form a forest.
#[derive(Clone, Debug, PartialEq)]
pub struct MarkerSet {
    /// The set's name (`full12`, `upper7`, or the user's).
    pub name: String,
    /// The markers in a fixed order; every per-marker table in monocap uses this order.
    pub markers: Vec<Marker>,
    /// Parent → child limbs.
    pub limbs: Vec<Limb>,
}

/// Names of the built-in marker sets.
pub const BUILTIN_SETS: [&str; 2] = ["full12", "upper7"];

impl MarkerSet {
    /// `full12`: hands, elbows, shoulders, hips, knees, feet.
    pub fn full12() -> MarkerSet {
        let names = [
            "l_hand",
            "r_hand",
            "l_elbow",
            "r_elbow",
            "l_shoulder",
            "r_shoulder",
            "l_hip",
            "r_hip",
            "l_knee",
            "r_knee",
            "l_foot",
            "r_foot",
        ];
        let limbs = [
            ("l_shoulder", "l_elbow"),
            ("l_elbow", "l_hand"),
            ("r_shoulder", "r_elbow"),
            ("r_elbow", "r_hand"),
            ("l_hip", "l_knee"),
            ("l_knee", "l_foot"),
            ("r_hip", "r_knee"),
            ("r_knee", "r_foot"),
            ("l_shoulder", "r_shoulder"),
            ("l_hip", "r_hip"),
        ];
        Self::builtin("full12", &names, &limbs)
    }

    /// `upper7`: hands, elbows, shoulders and one marker between the hips.
    pub fn upper7() -> MarkerSet {
        let names = [
            "l_hand",
            "r_hand",
            "l_elbow",
            "r_elbow",
            "l_shoulder",
            "r_shoulder",
            "hip",
        ];
        let limbs = [
            ("l_shoulder", "l_elbow"),
            ("l_elbow", "l_hand"),
            ("r_shoulder", "r_elbow"),
            ("r_elbow", "r_hand"),
            ("hip", "l_shoulder"),
            ("hip", "r_shoulder"),
        ];
        Self::builtin("upper7", &names, &limbs)
    }

    fn builtin(name: &str, names: &[&str], limbs: &[(&str, &str)]) -> MarkerSet {
        let markers = names
            .iter()
            .map(|n| Marker {
                name: (*n).into(),
                joints: Vec::new(),
                colour: None,
            })
            .collect();
        let idx = |n: &str| names.iter().position(|m| *m == n).expect("builtin limb");
        let limbs = limbs
            .iter()
            .map(|(p, c)| Limb {
                parent: idx(p),
                child: idx(c),
            })
            .collect();
        MarkerSet {
            name: name.into(),
            markers,
            limbs,
        }
    }

    /// A built-in set by name; the error lists the names that exist.
    pub fn builtin_by_name(name: &str) -> Result<MarkerSet, CoreError> {
        match name {
            "full12" => Ok(Self::full12()),
            "upper7" => Ok(Self::upper7()),
            other => Err(CoreError::MarkerSet {
                source_name: other.into(),
                message: format!(
                    "unknown marker set {other:?}; built-in sets are {} (or give a .toml file)",
                    BUILTIN_SETS.join(", ")
                ),
            }),
        }
    }

    /// Index of the marker called `name`.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.markers.iter().position(|m| m.name == name)
    }

    /// Parses a user marker set; `source_name` (usually the file path) goes into every error.
    ///
    /// ```toml
    /// name = "arms"
    /// [[markers]]
    /// name = "l_hand"
    /// joint = "LeftHand"            # or joints = ["LeftUpLeg", "RightUpLeg"] for a midpoint
    /// colour = "red"                # optional: a palette name or "#rrggbb"
    /// [[limbs]]
    /// parent = "l_elbow"
    /// child = "l_hand"
    /// ```
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<MarkerSet, CoreError> {
        let err = |message: String| CoreError::MarkerSet {
            source_name: source_name.into(),
            message,
        };
        let file: SetFile = toml::from_str(text).map_err(|e| err(e.to_string()))?;
        let mut markers = Vec::new();
        for (i, m) in file.markers.iter().enumerate() {
            check_marker_name(&m.name).map_err(|why| err(format!("marker #{}: {why}", i + 1)))?;
            if markers.iter().any(|x: &Marker| x.name == m.name) {
                return Err(err(format!("marker {:?} is defined twice", m.name)));
            }
            let mut joints = m.joints.clone();
            if let Some(j) = &m.joint {
                joints.insert(0, j.clone());
            }
            let colour = match &m.colour {
                None => None,
                Some(c) => Some(Colour::parse(c).ok_or_else(|| {
                    err(format!(
                        "marker {:?}: colour {c:?} is neither a palette name ({}) nor #rrggbb",
                        m.name,
                        PALETTE.map(|p| p.0).join(", ")
                    ))
                })?),
            };
            markers.push(Marker {
                name: m.name.clone(),
                joints,
                colour,
            });
        }
        if markers.is_empty() {
            return Err(err("no [[markers]] defined".into()));
        }
        let find = |n: &str| markers.iter().position(|m| m.name == n);
        let mut limbs = Vec::new();
        for l in &file.limbs {
            let parent = find(&l.parent).ok_or_else(|| {
                err(format!(
                    "limb {} -> {}: unknown marker {:?}",
                    l.parent, l.child, l.parent
                ))
            })?;
            let child = find(&l.child).ok_or_else(|| {
                err(format!(
                    "limb {} -> {}: unknown marker {:?}",
                    l.parent, l.child, l.child
                ))
            })?;
            limbs.push(Limb { parent, child });
        }
        let set = MarkerSet {
            name: file.name.unwrap_or_else(|| source_name.into()),
            markers,
            limbs,
        };
        set.check_forest().map_err(err)?;
        Ok(set)
    }

    /// [`MarkerSet::from_toml_str`] on a file's bytes; text that is not UTF-8 is refused with
    /// the byte offset of the first bad byte.
    pub fn from_toml_bytes(bytes: &[u8], source_name: &str) -> Result<MarkerSet, CoreError> {
        Self::from_toml_str(toml_text(bytes, source_name)?, source_name)
    }

    /// Checks that every marker has at most one parent limb and that the limbs have no cycle.
    pub fn check_forest(&self) -> Result<(), String> {
        let n = self.markers.len();
        let mut parent: Vec<Option<usize>> = vec![None; n];
        for l in &self.limbs {
            if l.parent == l.child {
                return Err(format!(
                    "limb {0} -> {0} joins a marker to itself",
                    self.markers[l.parent].name
                ));
            }
            if let Some(p) = parent[l.child] {
                return Err(format!(
                    "marker {:?} has two parent limbs ({} and {})",
                    self.markers[l.child].name, self.markers[p].name, self.markers[l.parent].name
                ));
            }
            parent[l.child] = Some(l.parent);
        }
        for start in 0..n {
            let mut path = vec![start];
            let mut at = start;
            while let Some(p) = parent[at] {
                if p == start {
                    path.push(p);
                    let names: Vec<&str> = path
                        .iter()
                        .rev()
                        .map(|&i| self.markers[i].name.as_str())
                        .collect();
                    return Err(format!("the limbs form a cycle: {}", names.join(" -> ")));
                }
                path.push(p);
                at = p;
                if path.len() > n + 1 {
                    break;
                }
            }
        }
        Ok(())
    }

    /// The parent limb of each marker, if any.
    pub fn parents(&self) -> Vec<Option<usize>> {
        let mut parent = vec![None; self.markers.len()];
        for l in &self.limbs {
            parent[l.child] = Some(l.parent);
        }
        parent
    }

    /// Markers joined to `marker` by a limb, in either direction.
    pub fn neighbours(&self, marker: usize) -> Vec<usize> {
        self.limbs
            .iter()
            .filter_map(|l| {
                if l.parent == marker {
                    Some(l.child)
                } else if l.child == marker {
                    Some(l.parent)
                } else {
                    None
                }
            })
            .collect()
    }

    /// A colour per marker: the user's where fixed, otherwise from [`PALETTE`], chosen greedily
    /// so that markers joined by a limb never share a colour and the palette is used evenly.
    pub fn colours(&self) -> Vec<Colour> {
        let n = self.markers.len();
        let mut out: Vec<Option<Colour>> = self.markers.iter().map(|m| m.colour).collect();
        let mut uses = [0usize; PALETTE.len()];
        for c in out.iter().flatten() {
            if let Some(k) = PALETTE.iter().position(|p| p.1 == *c) {
                uses[k] += 1;
            }
        }
        for i in 0..n {
            if out[i].is_some() {
                continue;
            }
            let taken: Vec<Colour> = self
                .neighbours(i)
                .into_iter()
                .filter_map(|j| out[j])
                .collect();
            let k = (0..PALETTE.len())
                .filter(|&k| !taken.contains(&PALETTE[k].1))
                .min_by_key(|&k| (uses[k], k))
                .unwrap_or(i % PALETTE.len());
            uses[k] += 1;
            out[i] = Some(PALETTE[k].1);
        }
        out.into_iter().map(|c| c.unwrap_or(PALETTE[0].1)).collect()
    }

    /// For each marker, the skeleton joints it stands for: the marker's own `joints` where the
    /// set names them, otherwise the first built-in or given rig map that covers this skeleton.
    pub fn resolve(
        &self,
        skeleton: &Skeleton,
        rig: Option<&RigMap>,
    ) -> Result<Vec<Vec<usize>>, CoreError> {
        let candidates: Vec<&RigMap> = match rig {
            Some(r) => vec![r],
            None => builtin_rigs().iter().collect(),
        };
        let mut last_missing = Vec::new();
        'rigs: for r in candidates {
            let mut out = Vec::new();
            let mut missing = Vec::new();
            for m in &self.markers {
                let names: Vec<String> = if !m.joints.is_empty() {
                    m.joints.clone()
                } else if let Some(j) = r.joints_for(&m.name) {
                    j
                } else {
                    missing.push(format!("{} (no joint mapped)", m.name));
                    continue;
                };
                let mut idx = Vec::new();
                for n in &names {
                    match skeleton.find(n) {
                        Some(i) => idx.push(i),
                        None => missing.push(format!("{} -> unknown joint {n:?}", m.name)),
                    }
                }
                out.push(idx);
            }
            if missing.is_empty() {
                return Ok(out);
            }
            last_missing = missing;
            if rig.is_some() {
                break 'rigs;
            }
        }
        Err(CoreError::MarkerSet {
            source_name: self.name.clone(),
            message: format!(
                "cannot place the markers on this skeleton (root {:?}): {}",
                skeleton.joint(0).name,
                last_missing.join("; ")
            ),
        })
    }
}

/// Where each marker sits on one rig: marker name → joint names (their mean origin).
#[derive(Clone, Debug, PartialEq)]
pub struct RigMap {
    /// A name for messages (`cmu`, `cmu-max`, or the file).
    pub name: String,
    /// Marker name → joints.
    pub sites: HashMap<String, Vec<String>>,
}

impl RigMap {
    /// The joints that marker `name` stands for: a direct entry, or for `hip` (the upper7 pelvis
    /// marker) the midpoint of the two hip joints.
    pub fn joints_for(&self, name: &str) -> Option<Vec<String>> {
        if let Some(j) = self.sites.get(name) {
            return Some(j.clone());
        }
        if name == "hip" {
            let l = self.sites.get("l_hip")?;
            let r = self.sites.get("r_hip")?;
            return Some(l.iter().chain(r).cloned().collect());
        }
        None
    }

    /// [`RigMap::from_toml_str`] on a file's bytes; text that is not UTF-8 is refused with the
    /// byte offset of the first bad byte.
    pub fn from_toml_bytes(bytes: &[u8], source_name: &str) -> Result<RigMap, CoreError> {
        Self::from_toml_str(toml_text(bytes, source_name)?, source_name)
    }

    /// Parses a `[markers]` table of marker → joint name (or list of names).
    ///
    /// ```toml
    /// name = "my rig"
    /// [markers]
    /// l_hand = "hand_L"
    /// hip = ["thigh_L", "thigh_R"]
    /// ```
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<RigMap, CoreError> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum OneOrMany {
            One(String),
            Many(Vec<String>),
        }
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct File {
            name: Option<String>,
            markers: HashMap<String, OneOrMany>,
        }
        let f: File = toml::from_str(text).map_err(|e| CoreError::MarkerSet {
            source_name: source_name.into(),
            message: e.to_string(),
        })?;
        Ok(RigMap {
            name: f.name.unwrap_or_else(|| source_name.into()),
            sites: f
                .markers
                .into_iter()
                .map(|(k, v)| {
                    let v = match v {
                        OneOrMany::One(s) => vec![s],
                        OneOrMany::Many(v) => v,
                    };
                    (k, v)
                })
                .collect(),
        })
    }

    fn from_pairs(name: &str, pairs: &[(&str, &str)]) -> RigMap {
        RigMap {
            name: name.into(),
            sites: pairs
                .iter()
                .map(|(m, j)| ((*m).to_string(), vec![(*j).to_string()]))
                .collect(),
        }
    }
}

/// The built-in rig maps: the two CMU BVH conversions in ../shared/data/bvh and monocap's own
/// take skeleton. Hand = wrist, foot = ankle, elbow/knee = origin of forearm/shin,
/// shoulder/hip = origin of upper arm/thigh.
pub fn builtin_rigs() -> &'static [RigMap] {
    static RIGS: std::sync::OnceLock<Vec<RigMap>> = std::sync::OnceLock::new();
    RIGS.get_or_init(|| {
        vec![
            // CMU's own BVH conversion (cgspeed "Hips, LHipJoint, LeftUpLeg, …").
            RigMap::from_pairs(
                "cmu",
                &[
                    ("l_hand", "LeftHand"),
                    ("r_hand", "RightHand"),
                    ("l_elbow", "LeftForeArm"),
                    ("r_elbow", "RightForeArm"),
                    ("l_shoulder", "LeftArm"),
                    ("r_shoulder", "RightArm"),
                    ("l_hip", "LeftUpLeg"),
                    ("r_hip", "RightUpLeg"),
                    ("l_knee", "LeftLeg"),
                    ("r_knee", "RightLeg"),
                    ("l_foot", "LeftFoot"),
                    ("r_foot", "RightFoot"),
                ],
            ),
            // The 3ds Max friendly conversion ("Hips, Chest, LeftCollar, LeftShoulder, …").
            RigMap::from_pairs(
                "cmu-max",
                &[
                    ("l_hand", "LeftWrist"),
                    ("r_hand", "RightWrist"),
                    ("l_elbow", "LeftElbow"),
                    ("r_elbow", "RightElbow"),
                    ("l_shoulder", "LeftShoulder"),
                    ("r_shoulder", "RightShoulder"),
                    ("l_hip", "LeftHip"),
                    ("r_hip", "RightHip"),
                    ("l_knee", "LeftKnee"),
                    ("r_knee", "RightKnee"),
                    ("l_foot", "LeftAnkle"),
                    ("r_foot", "RightAnkle"),
                ],
            ),
        ]
    })
}

/// Where each marker is, given the world positions of the skeleton's joints and the resolved
/// sites from [`MarkerSet::resolve`]: the mean of the joints each marker stands for.
pub fn marker_positions(world: &[DVec3], sites: &[Vec<usize>]) -> Vec<DVec3> {
    sites
        .iter()
        .map(|s| s.iter().map(|&j| world[j]).sum::<DVec3>() / s.len().max(1) as f64)
        .collect()
}

/// Why `name` cannot name a marker, if it cannot: marker names go unquoted into CSV files
/// (tracks.csv, gt_tracks.csv, corrections, sign fixes) whose readers split on commas and
/// trim cells, so a name must be non-empty, without surrounding spaces, and free of commas,
/// quotes and control characters (newlines, tabs).
pub fn check_marker_name(name: &str) -> Result<(), String> {
    if name.trim().is_empty() {
        return Err(format!("the marker name {name:?} is empty"));
    }
    if name.trim() != name {
        return Err(format!(
            "the marker name {name:?} starts or ends with white space"
        ));
    }
    if let Some(c) = name
        .chars()
        .find(|c| matches!(c, ',' | '"' | '\'' | '#') || c.is_control())
    {
        return Err(format!(
            "the marker name {name:?} contains {c:?} (names go into CSV files: no commas, \
             quotes, '#' (it starts a comment in corrections and sign fixes) or control \
             characters)"
        ));
    }
    Ok(())
}

/// `bytes` as UTF-8 text, or an error naming `source_name` and the first bad byte's offset.
fn toml_text<'a>(bytes: &'a [u8], source_name: &str) -> Result<&'a str, CoreError> {
    std::str::from_utf8(bytes).map_err(|e| CoreError::MarkerSet {
        source_name: source_name.into(),
        message: format!(
            "the file is not UTF-8 text (invalid byte at offset {})",
            e.valid_up_to()
        ),
    })
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SetFile {
    name: Option<String>,
    #[serde(default)]
    markers: Vec<MarkerEntry>,
    #[serde(default)]
    limbs: Vec<LimbEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MarkerEntry {
    name: String,
    joint: Option<String>,
    #[serde(default)]
    joints: Vec<String>,
    #[serde(alias = "color")]
    colour: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LimbEntry {
    parent: String,
    child: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_are_forests_with_distinct_neighbour_colours() {
        for set in [MarkerSet::full12(), MarkerSet::upper7()] {
            set.check_forest().unwrap();
            let c = set.colours();
            for l in &set.limbs {
                assert_ne!(c[l.parent], c[l.child], "{} limb {:?}", set.name, l);
            }
        }
        assert_eq!(MarkerSet::full12().markers.len(), 12);
        assert_eq!(MarkerSet::upper7().limbs.len(), 6);
    }

    #[test]
    fn unknown_builtin_lists_the_known_ones() {
        let e = MarkerSet::builtin_by_name("full13")
            .unwrap_err()
            .to_string();
        assert!(e.contains("full12, upper7"), "{e}");
    }

    #[test]
    fn toml_set_parses_and_validates() {
        let text = r##"
name = "arm"
[[markers]]
name = "a"
joint = "A"
colour = "red"
[[markers]]
name = "b"
joints = ["B", "C"]
colour = "#00ff00"
[[limbs]]
parent = "a"
child = "b"
"##;
        let s = MarkerSet::from_toml_str(text, "arm.toml").unwrap();
        assert_eq!(s.markers[1].joints, vec!["B", "C"]);
        assert_eq!(s.markers[1].colour, Some(Colour::rgb(0, 255, 0)));
        assert_eq!(
            s.limbs,
            vec![Limb {
                parent: 0,
                child: 1
            }]
        );

        let cyc = r#"
[[markers]]
name = "a"
[[markers]]
name = "b"
[[limbs]]
parent = "a"
child = "b"
[[limbs]]
parent = "b"
child = "a"
"#;
        let e = MarkerSet::from_toml_str(cyc, "cyc.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("cyc.toml") && e.contains("cycle"), "{e}");

        let unknown = "[[markers]]\nname = \"a\"\n[[limbs]]\nparent = \"a\"\nchild = \"zz\"\n";
        let e = MarkerSet::from_toml_str(unknown, "u.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown marker \"zz\""), "{e}");

        let bad_colour = "[[markers]]\nname = \"a\"\ncolour = \"mauve\"\n";
        let e = MarkerSet::from_toml_str(bad_colour, "c.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("mauve"), "{e}");
    }

    #[test]
    fn marker_names_that_would_break_csv_are_refused() {
        let set = |name: &str| {
            let quoted: String = name
                .chars()
                .map(|c| match c {
                    '"' | '\\' => format!("\\{c}"),
                    c if c.is_control() => format!("\\u{:04x}", c as u32),
                    c => c.to_string(),
                })
                .collect();
            let text = format!("[[markers]]\nname = \"ok\"\n[[markers]]\nname = \"{quoted}\"\n");
            MarkerSet::from_toml_str(&text, "names.toml")
        };
        for (name, why) in [
            ("l_hand,x", "contains ','"),
            ("hand#2", "contains '#'"),
            ("say \"hi\"", "contains '\"'"),
            ("two\nlines", "contains '\\n'"),
            ("tab\there", "contains '\\t'"),
            ("bell\u{7}", "contains '\\u{7}'"),
            ("", "is empty"),
            ("   ", "is empty"),
            (" l_hand", "starts or ends with white space"),
        ] {
            let e = set(name).unwrap_err().to_string();
            assert!(
                e.starts_with("marker set names.toml: marker #2: the marker name"),
                "{name:?}: {e}"
            );
            assert!(
                e.contains(&format!("{name:?}")) && e.contains(why),
                "{name:?}: {e}"
            );
        }
        // Names other tools accept stay valid: Unicode, dots, dashes, spaces inside.
        for name in ["l_hand", "linke Hand", "main.gauche", "hand-2", "Hüfte"] {
            assert!(set(name).is_ok(), "{name:?}");
        }
    }

    #[test]
    fn non_utf8_toml_names_the_byte_offset() {
        let mut bytes = b"[[markers]]\nname = \"a".to_vec();
        bytes.push(0xff);
        bytes.extend_from_slice(b"\"\n");
        let e = MarkerSet::from_toml_bytes(&bytes, "bad.toml")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "marker set bad.toml: the file is not UTF-8 text (invalid byte at offset 21)"
        );
        let e = RigMap::from_toml_bytes(&bytes, "rig.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("rig.toml") && e.contains("offset 21"), "{e}");
        let ok = MarkerSet::from_toml_bytes(b"[[markers]]\nname = \"a\"\n", "ok.toml").unwrap();
        assert_eq!(ok.markers[0].name, "a");
    }

    #[test]
    fn rig_map_toml_and_hip_midpoint() {
        let r = RigMap::from_toml_str(
            "[markers]\nl_hip = \"LH\"\nr_hip = \"RH\"\nl_hand = [\"W\"]\n",
            "r.toml",
        )
        .unwrap();
        assert_eq!(r.joints_for("hip"), Some(vec!["LH".into(), "RH".into()]));
        assert_eq!(r.joints_for("l_hand"), Some(vec!["W".into()]));
        assert_eq!(r.joints_for("r_hand"), None);
    }
}
