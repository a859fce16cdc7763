//! Shared test helpers: the data folder, a small BVH reader for the CMU files (monocap-core has
//! no BVH reader; this one is test-only), and assimp discovery.
#![allow(dead_code)]

use std::path::PathBuf;

use monocap_core::glam::DVec3;
use monocap_core::rotation::euler_to_quat;
use monocap_core::{Channel, Joint, Motion, Pose, Skeleton};

/// ../shared/data, or None (with a printed note) when it is absent.
pub fn data_dir(sub: &str) -> Option<PathBuf> {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .join(sub);
    if d.is_dir() {
        Some(d)
    } else {
        println!("note: {} is absent, test skipped", d.display());
        None
    }
}

/// Reads a BVH file's hierarchy and its first `max_frames` frames.
pub fn read_bvh(path: &std::path::Path, max_frames: usize) -> Motion {
    let text = std::fs::read_to_string(path).unwrap();
    let mut toks = text.split_whitespace().peekable();
    let mut joints: Vec<Joint> = Vec::new();
    let mut stack: Vec<Option<usize>> = Vec::new();
    let mut in_end = false;
    let num = |s: Option<&str>| s.unwrap().parse::<f64>().unwrap();
    while let Some(t) = toks.next() {
        match t {
            "HIERARCHY" => {}
            "ROOT" | "JOINT" => {
                let name = toks.next().unwrap().to_string();
                let parent = stack.last().copied().flatten();
                joints.push(Joint {
                    name,
                    parent,
                    offset: DVec3::ZERO,
                    channels: Vec::new(),
                    end_site: None,
                });
                stack.push(Some(joints.len() - 1));
            }
            "End" => {
                toks.next();
                in_end = true;
                stack.push(None);
            }
            "{" => {}
            "}" => {
                if stack.pop().flatten().is_none() {
                    in_end = false;
                }
            }
            "OFFSET" => {
                let v = DVec3::new(num(toks.next()), num(toks.next()), num(toks.next()));
                if in_end {
                    let owner = stack.iter().rev().find_map(|s| *s).unwrap();
                    joints[owner].end_site = Some(v);
                } else {
                    joints.last_mut().unwrap().offset = v;
                }
            }
            "CHANNELS" => {
                let n: usize = toks.next().unwrap().parse().unwrap();
                for _ in 0..n {
                    let c = Channel::parse(toks.next().unwrap()).unwrap();
                    joints.last_mut().unwrap().channels.push(c);
                }
            }
            "MOTION" => break,
            other => panic!("unexpected BVH token {other}"),
        }
    }
    assert_eq!(toks.next(), Some("Frames:"));
    let n: usize = toks.next().unwrap().parse().unwrap();
    assert_eq!(toks.next(), Some("Frame"));
    assert_eq!(toks.next(), Some("Time:"));
    let frame_time = num(toks.next());
    let skeleton = Skeleton::new(joints).unwrap();
    let mut frames = Vec::new();
    for _ in 0..n.min(max_frames) {
        let mut pose = Pose::rest(skeleton.len());
        for (j, joint) in skeleton.joints().iter().enumerate() {
            let mut angles = Vec::new();
            for c in &joint.channels {
                let v = num(toks.next());
                if c.is_rotation() {
                    angles.push(v.to_radians());
                } else {
                    pose.translations[j][c.axis().index()] = v;
                }
            }
            if angles.len() == 3 {
                pose.rotations[j] =
                    euler_to_quat(joint.rotation_order(), [angles[0], angles[1], angles[2]]);
            }
        }
        frames.push(pose);
    }
    Motion {
        skeleton,
        frame_time,
        frames,
    }
}

/// Path of the assimp command-line tool, or None (with a printed note).
pub fn assimp() -> Option<PathBuf> {
    let ok = std::process::Command::new("assimp")
        .arg("version")
        .output()
        .map(|o| o.status.success() || !o.stdout.is_empty())
        .unwrap_or(false);
    if ok {
        Some(PathBuf::from("assimp"))
    } else {
        println!("note: assimp (package assimp-utils) is not on PATH, importer check skipped");
        None
    }
}

/// `assimp info FILE` parsed into (key, value) pairs such as ("Nodes", "58").
pub fn assimp_info(file: &std::path::Path) -> Vec<(String, String)> {
    let out = std::process::Command::new("assimp")
        .arg("info")
        .arg(file)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "assimp info failed on {}: {text}",
        file.display()
    );
    text.lines()
        .filter_map(|l| {
            let (k, v) = l.split_once(':')?;
            Some((k.trim().to_string(), v.trim().to_string()))
        })
        .collect()
}

/// One value from [`assimp_info`].
pub fn info_value(info: &[(String, String)], key: &str) -> String {
    info.iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.clone())
        .unwrap_or_else(|| panic!("assimp info has no {key}: {info:?}"))
}

/// What `assimp dump FILE out.xml` says about one animation channel.
#[derive(Debug, Default)]
pub struct DumpChannel {
    /// (time, x, y, z)
    pub positions: Vec<(f64, [f64; 3])>,
    /// (time, [x, y, z, w]) as assxml prints them.
    pub rotations: Vec<(f64, [f64; 4])>,
    /// (time, x, y, z)
    pub scalings: Vec<(f64, [f64; 3])>,
}

/// One node of the dumped hierarchy.
#[derive(Debug)]
pub struct DumpNode {
    /// Node name.
    pub name: String,
    /// Index of the parent node.
    pub parent: Option<usize>,
    /// The node's transform (assimp's column-vector matrix, printed row by row).
    pub matrix: monocap_core::glam::DMat4,
}

/// An assimp XML dump reduced to what the tests compare.
#[derive(Debug, Default)]
pub struct Dump {
    /// Nodes in document order (parents first).
    pub nodes: Vec<DumpNode>,
    /// (name, duration in ticks, ticks per second) per animation.
    pub animations: Vec<(String, f64, f64)>,
    /// Per animation, its channels by node name.
    pub channels: Vec<std::collections::HashMap<String, DumpChannel>>,
}

fn attr(line: &str, key: &str) -> Option<String> {
    let start = line.find(&format!("{key}=\""))? + key.len() + 2;
    let end = line[start..].find('"')? + start;
    Some(line[start..end].to_string())
}

/// Runs `assimp dump` (ASSXML) on `file` and reads nodes, animations and key lists.
pub fn assimp_dump(file: &std::path::Path) -> Dump {
    let out_path = file.with_extension("assxml");
    let out = std::process::Command::new("assimp")
        .arg("dump")
        .arg(file)
        .arg(&out_path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "assimp dump failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&out_path).unwrap();
    let mut dump = Dump::default();
    let mut lines = text.lines();
    let mut current: Option<String> = None;
    let mut stack: Vec<usize> = Vec::new();
    let nums = |l: &str| -> Vec<f64> { l.split_whitespace().map(|v| v.parse().unwrap()).collect() };
    while let Some(line) = lines.next() {
        let l = line.trim();
        if l.starts_with("<Node name=") {
            let name = attr(l, "name").unwrap();
            let parent = stack.last().copied();
            assert_eq!(lines.next().unwrap().trim(), "<Matrix4>");
            let mut rows = Vec::new();
            for _ in 0..4 {
                rows.extend(nums(lines.next().unwrap()));
            }
            // Printed row by row: transpose into glam's columns.
            let matrix =
                monocap_core::glam::DMat4::from_cols_array(&<[f64; 16]>::try_from(rows).unwrap())
                    .transpose();
            dump.nodes.push(DumpNode {
                name,
                parent,
                matrix,
            });
            stack.push(dump.nodes.len() - 1);
        } else if l == "</Node>" {
            stack.pop();
        } else if l.starts_with("<Animation name=") {
            dump.animations.push((
                attr(l, "name").unwrap(),
                attr(l, "duration").unwrap().parse().unwrap(),
                attr(l, "tick_cnt").unwrap().parse().unwrap(),
            ));
            dump.channels.push(Default::default());
        } else if l.starts_with("<NodeAnim node=") {
            current = attr(l, "node");
        } else if let (Some(node), Some(chans)) = (&current, dump.channels.last_mut()) {
            if l.starts_with("<PositionKey time=") || l.starts_with("<ScalingKey time=") {
                let t: f64 = attr(l, "time").unwrap().parse().unwrap();
                let v = nums(lines.next().unwrap());
                let c = chans.entry(node.clone()).or_default();
                if l.starts_with("<Pos") {
                    c.positions.push((t, [v[0], v[1], v[2]]));
                } else {
                    c.scalings.push((t, [v[0], v[1], v[2]]));
                }
            } else if l.starts_with("<RotationKey time=") {
                let t: f64 = attr(l, "time").unwrap().parse().unwrap();
                let v = nums(lines.next().unwrap());
                chans
                    .entry(node.clone())
                    .or_default()
                    .rotations
                    .push((t, [v[0], v[1], v[2], v[3]]));
            }
        }
    }
    dump
}

impl Dump {
    /// World matrices of every node at key `k` of animation `anim` (a channel's key k, or its
    /// last key when it has fewer; nodes without a channel keep their matrix).
    pub fn world_at(&self, anim: usize, k: usize) -> Vec<monocap_core::glam::DMat4> {
        use monocap_core::glam::{DMat4, DQuat, DVec3};
        let mut world: Vec<DMat4> = Vec::new();
        for n in &self.nodes {
            let local = match self.channels[anim].get(&n.name) {
                Some(c) => {
                    let (mut s, mut r, mut t) = n.matrix.to_scale_rotation_translation();
                    if let Some((_, p)) =
                        c.positions.get(k.min(c.positions.len().saturating_sub(1)))
                    {
                        t = DVec3::from_array(*p);
                    }
                    if let Some((_, q)) =
                        c.rotations.get(k.min(c.rotations.len().saturating_sub(1)))
                    {
                        r = DQuat::from_xyzw(q[0], q[1], q[2], q[3]).normalize();
                    }
                    if let Some((_, v)) = c.scalings.get(k.min(c.scalings.len().saturating_sub(1)))
                    {
                        s = DVec3::from_array(*v);
                    }
                    DMat4::from_scale_rotation_translation(s, r, t)
                }
                None => n.matrix,
            };
            world.push(n.parent.map(|p| world[p] * local).unwrap_or(local));
        }
        world
    }

    /// Index of the node called `name`.
    pub fn node(&self, name: &str) -> usize {
        self.nodes
            .iter()
            .position(|n| n.name == name)
            .unwrap_or_else(|| panic!("no node {name}"))
    }
}
