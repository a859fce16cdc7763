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
}

/// An assimp XML dump reduced to what the tests compare.
#[derive(Debug, Default)]
pub struct Dump {
    /// Node names in document order.
    pub nodes: Vec<String>,
    /// (name, duration in ticks, ticks per second) per animation.
    pub animations: Vec<(String, f64, f64)>,
    /// Channels of the first animation by node name.
    pub channels: std::collections::HashMap<String, DumpChannel>,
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
    let mut anim_index = 0usize;
    let nums = |l: &str| -> Vec<f64> { l.split_whitespace().map(|v| v.parse().unwrap()).collect() };
    while let Some(line) = lines.next() {
        let l = line.trim();
        if l.starts_with("<Node name=") {
            dump.nodes.push(attr(l, "name").unwrap());
        } else if l.starts_with("<Animation name=") {
            anim_index += 1;
            dump.animations.push((
                attr(l, "name").unwrap(),
                attr(l, "duration").unwrap().parse().unwrap(),
                attr(l, "tick_cnt").unwrap().parse().unwrap(),
            ));
        } else if l.starts_with("<NodeAnim node=") {
            current = if anim_index == 1 {
                attr(l, "node")
            } else {
                None
            };
        } else if let Some(node) = &current {
            if l.starts_with("<PositionKey time=") {
                let t: f64 = attr(l, "time").unwrap().parse().unwrap();
                let v = nums(lines.next().unwrap());
                dump.channels
                    .entry(node.clone())
                    .or_default()
                    .positions
                    .push((t, [v[0], v[1], v[2]]));
            } else if l.starts_with("<RotationKey time=") {
                let t: f64 = attr(l, "time").unwrap().parse().unwrap();
                let v = nums(lines.next().unwrap());
                dump.channels
                    .entry(node.clone())
                    .or_default()
                    .rotations
                    .push((t, [v[0], v[1], v[2], v[3]]));
            }
        }
    }
    dump
}
