//! assimp's command-line tool (package assimp-utils): `assimp info` (the scene summary: node,
//! mesh, animation, bone counts) and `assimp dump` (its ASSXML scene dump: the node hierarchy
//! with matrices, and every animation's duration and key lists). The caller checks
//! [`crate::have_tool`]`("assimp", "version")` first.

use crate::run;
use monocap_core::glam::{DMat4, DQuat, DVec3};
use std::collections::HashMap;
use std::path::Path;
use std::process::Command;

/// The summary `assimp info` prints, as (key, value) pairs such as ("Nodes", "58").
#[derive(Debug, Clone)]
pub struct Info {
    /// The summary text (no progress percentages, no listings after it).
    pub text: String,
    /// (key, value) per summary line that has a colon, in order.
    pub pairs: Vec<(String, String)>,
}

impl Info {
    /// The first value under `key` (without the colon); fails the test when there is none.
    pub fn value(&self, key: &str) -> &str {
        self.pairs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
            .unwrap_or_else(|| panic!("assimp info has no {key:?} line:\n{}", self.text))
    }

    /// The value under `key` as a count.
    pub fn count(&self, key: &str) -> usize {
        let v = self.value(key);
        v.parse()
            .unwrap_or_else(|_| panic!("assimp info: {key} is {v:?}, not a count"))
    }
}

/// Runs `assimp info FILE` and reads its summary.
pub fn info(file: &Path) -> Info {
    parse_info(&run(Command::new("assimp").arg("info").arg(file)))
}

/// Parses the output of `assimp info`.
pub fn parse_info(raw: &str) -> Info {
    // Keep the summary, not the progress percentages or the listings that follow it.
    let text: String = raw
        .lines()
        .take_while(|l| !l.starts_with("Named Animations"))
        .filter(|l| !l.trim_end().ends_with('%'))
        .collect::<Vec<_>>()
        .join("\n");
    let pairs = text
        .lines()
        .filter_map(|l| {
            let (k, v) = l.split_once(':')?;
            Some((k.trim().to_string(), v.trim().to_string()))
        })
        .collect();
    Info { text, pairs }
}

/// What the dump says about one animation channel.
#[derive(Debug, Default, Clone)]
pub struct DumpChannel {
    /// (time in ticks, [x, y, z])
    pub positions: Vec<(f64, [f64; 3])>,
    /// (time in ticks, [x, y, z, w]) as assxml prints them.
    pub rotations: Vec<(f64, [f64; 4])>,
    /// (time in ticks, [x, y, z])
    pub scalings: Vec<(f64, [f64; 3])>,
}

/// One node of the dumped hierarchy.
#[derive(Debug, Clone)]
pub struct DumpNode {
    /// Node name.
    pub name: String,
    /// Index of the parent node.
    pub parent: Option<usize>,
    /// The node's transform (assimp's column-vector matrix, printed row by row).
    pub matrix: DMat4,
}

/// One animation of the dump.
#[derive(Debug, Clone)]
pub struct DumpAnimation {
    /// Animation name.
    pub name: String,
    /// Duration in ticks.
    pub duration: f64,
    /// Ticks per second.
    pub ticks_per_second: f64,
    /// Channels by node name.
    pub channels: HashMap<String, DumpChannel>,
}

impl DumpAnimation {
    /// Duration in seconds.
    pub fn duration_s(&self) -> f64 {
        self.duration / self.ticks_per_second
    }
}

/// An assimp XML dump reduced to what the tests compare.
#[derive(Debug, Default, Clone)]
pub struct Dump {
    /// Nodes in document order (parents first).
    pub nodes: Vec<DumpNode>,
    /// Animations in order.
    pub animations: Vec<DumpAnimation>,
}

fn attr(line: &str, key: &str) -> String {
    let pat = format!("{key}=\"");
    let start = line
        .find(&pat)
        .map(|i| i + pat.len())
        .unwrap_or_else(|| panic!("no {key}=\"…\" in {line:?}"));
    let end = line[start..]
        .find('"')
        .unwrap_or_else(|| panic!("no closing quote in {line:?}"))
        + start;
    line[start..end].to_string()
}

fn num(s: &str) -> f64 {
    s.parse()
        .unwrap_or_else(|_| panic!("assimp dump: {s:?} is no number"))
}

fn nums(line: Option<&str>) -> Vec<f64> {
    line.unwrap_or_else(|| panic!("assimp dump ends early"))
        .split_whitespace()
        .map(num)
        .collect()
}

/// Runs `assimp dump FILE FILE.assxml` and reads nodes, animations and key lists.
pub fn dump(file: &Path) -> Dump {
    let xml_path = file.with_extension("assxml");
    run(Command::new("assimp").arg("dump").arg(file).arg(&xml_path));
    let text = std::fs::read_to_string(&xml_path)
        .unwrap_or_else(|e| panic!("{}: {e}", xml_path.display()));
    parse_dump(&text)
}

/// Parses an ASSXML dump.
pub fn parse_dump(text: &str) -> Dump {
    let mut dump = Dump::default();
    let mut lines = text.lines();
    let mut current: Option<String> = None;
    let mut stack: Vec<usize> = Vec::new();
    while let Some(line) = lines.next() {
        let l = line.trim();
        if l.starts_with("<Node name=") {
            let name = attr(l, "name");
            let parent = stack.last().copied();
            assert_eq!(lines.next().map(str::trim), Some("<Matrix4>"), "{name}");
            let mut rows = Vec::new();
            for _ in 0..4 {
                rows.extend(nums(lines.next()));
            }
            let rows = <[f64; 16]>::try_from(rows)
                .unwrap_or_else(|r| panic!("{name}: a 4×4 matrix, not {r:?}"));
            // Printed row by row: transpose into glam's columns.
            let matrix = DMat4::from_cols_array(&rows).transpose();
            dump.nodes.push(DumpNode {
                name,
                parent,
                matrix,
            });
            stack.push(dump.nodes.len() - 1);
        } else if l == "</Node>" {
            stack.pop();
        } else if l.starts_with("<Animation name=") || l.starts_with("<Animation ") {
            dump.animations.push(DumpAnimation {
                name: attr(l, "name"),
                duration: num(&attr(l, "duration")),
                ticks_per_second: num(&attr(l, "tick_cnt")),
                channels: HashMap::new(),
            });
        } else if l.starts_with("<NodeAnim node=") {
            current = Some(attr(l, "node"));
        } else if let (Some(node), Some(anim)) = (&current, dump.animations.last_mut()) {
            const KEYS: [&str; 3] = [
                "<PositionKey time=",
                "<RotationKey time=",
                "<ScalingKey time=",
            ];
            if let Some(kind) = KEYS.iter().position(|p| l.starts_with(p)) {
                let t = num(&attr(l, "time"));
                let v = nums(lines.next());
                assert!(
                    v.len() >= 3 + usize::from(kind == 1),
                    "short key {l:?}: {v:?}"
                );
                let c = anim.channels.entry(node.clone()).or_default();
                match kind {
                    0 => c.positions.push((t, [v[0], v[1], v[2]])),
                    1 => c.rotations.push((t, [v[0], v[1], v[2], v[3]])),
                    _ => c.scalings.push((t, [v[0], v[1], v[2]])),
                }
            }
        }
    }
    dump
}

/// Key `k` of a key list, or its last key when it has fewer; `None` when it is empty.
fn key_at<T: Copy>(keys: &[(f64, T)], k: usize) -> Option<T> {
    keys.get(k.min(keys.len().saturating_sub(1)))
        .map(|(_, v)| *v)
}

impl Dump {
    /// World matrices of every node at key `k` of animation `anim` (a channel's key k, or its
    /// last key when it has fewer; nodes without a channel keep their matrix).
    pub fn world_at(&self, anim: usize, k: usize) -> Vec<DMat4> {
        let mut world: Vec<DMat4> = Vec::new();
        for n in &self.nodes {
            let local = match self.animations[anim].channels.get(&n.name) {
                Some(c) => {
                    let (s, r, t) = n.matrix.to_scale_rotation_translation();
                    let s = key_at(&c.scalings, k).map_or(s, DVec3::from_array);
                    let r = key_at(&c.rotations, k)
                        .map_or(r, |q| DQuat::from_xyzw(q[0], q[1], q[2], q[3]).normalize());
                    let t = key_at(&c.positions, k).map_or(t, DVec3::from_array);
                    DMat4::from_scale_rotation_translation(s, r, t)
                }
                None => n.matrix,
            };
            world.push(n.parent.map(|p| world[p] * local).unwrap_or(local));
        }
        world
    }

    /// Index of the node called `name`; fails the test when there is none.
    pub fn node(&self, name: &str) -> usize {
        self.nodes
            .iter()
            .position(|n| n.name == name)
            .unwrap_or_else(|| panic!("no node {name}"))
    }

    /// Node names in document order.
    pub fn node_names(&self) -> Vec<String> {
        self.nodes.iter().map(|n| n.name.clone()).collect()
    }
}

/// The numbers assimp reports for one file: `assimp info`'s counts and `assimp dump`'s scene.
#[derive(Debug, Clone)]
pub struct AssimpView {
    /// "Nodes:" of the summary.
    pub nodes: usize,
    /// "Meshes:" of the summary.
    pub meshes: usize,
    /// "Animations:" of the summary.
    pub animations: usize,
    /// "Bones:" of the summary.
    pub bones: usize,
    /// "Animation Channels:" of the summary (assimp merges a node's tracks into one channel).
    pub channels: usize,
    /// Node names of the dump, in document order.
    pub node_names: Vec<String>,
    /// The summary itself, for messages.
    pub info: Info,
    /// The whole dump.
    pub dump: Dump,
}

impl AssimpView {
    /// The first animation's duration in seconds; fails the test when there is no animation.
    pub fn duration_s(&self) -> f64 {
        self.dump
            .animations
            .first()
            .unwrap_or_else(|| panic!("no <Animation> in the dump:\n{}", self.info.text))
            .duration_s()
    }
}

/// Runs `assimp info` and `assimp dump` on `file`.
pub fn view(file: &Path) -> AssimpView {
    let info = info(file);
    let dump = dump(file);
    AssimpView {
        nodes: info.count("Nodes"),
        meshes: info.count("Meshes"),
        animations: info.count("Animations"),
        bones: info.count("Bones"),
        channels: info.count("Animation Channels"),
        node_names: dump.node_names(),
        info,
        dump,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn info_keeps_the_summary_and_its_first_values() {
        // Trimmed from `assimp info BCN_Epileptic.X` (assimp 5.2).
        let raw = "Launching asset import ...           OK\n0 %\n51.5152 %\n\
            Nodes:              58\nMaximum depth       14\nMeshes:             3\n\
            Animation Channels: 57\n\nMeshes:  (name) [vertices / bones / faces]\n\
            \x20   0 (Torso): [1448 / 24 / 1966 | triangle]\nNamed Animations:\n\
            \x20    'Epileptisch'\nNodes: 99\n";
        let info = parse_info(raw);
        assert_eq!(info.count("Nodes"), 58);
        assert_eq!(info.count("Meshes"), 3);
        assert_eq!(info.count("Animation Channels"), 57);
        assert!(!info.text.contains('%'));
        assert!(!info.text.contains("Epileptisch"));
    }

    #[test]
    fn dump_reads_hierarchy_animation_and_keys() {
        // The ASSXML layout `assimp dump` writes, cut to two nodes and one channel.
        let xml = r#"<Node name="root">
<Matrix4>
1 0 0 0
0 1 0 2
0 0 1 0
0 0 0 1
</Matrix4>
<Node name="arm">
<Matrix4>
1 0 0 0.5
0 1 0 0
0 0 1 0
0 0 0 1
</Matrix4>
</Node>
</Node>
<Animation name="walk" duration="4.000000e+01" tick_cnt="2.000000e+01">
<NodeAnim node="arm">
<RotationKey time="0.000000e+00">
0 0 0.7071068 0.7071068
</RotationKey>
<PositionKey time="4.000000e+01">
0.5 0 0
</PositionKey>
</NodeAnim>
</Animation>"#;
        let d = parse_dump(xml);
        assert_eq!(d.node_names(), ["root", "arm"]);
        assert_eq!(d.nodes[1].parent, Some(0));
        assert_eq!(d.animations.len(), 1);
        assert_eq!(d.animations[0].duration_s(), 2.0);
        let world = d.world_at(0, 0);
        // The arm turned 90° about z (x y z w), its offset (0.5, 0, 0) under root's (0, 2, 0).
        let p = world[d.node("arm")].transform_point3(DVec3::new(1.0, 0.0, 0.0));
        assert!((p - DVec3::new(0.5, 3.0, 0.0)).length() < 1e-6, "{p:?}");
    }
}
