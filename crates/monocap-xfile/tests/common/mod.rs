//! Shared test helpers: a small BVH reader for the CMU files (monocap-core has no BVH reader;
//! this one is test-only). Tools and shared data come from monocap-testkit.
#![allow(dead_code)]

use monocap_core::glam::DVec3;
use monocap_core::rotation::euler_to_quat;
use monocap_core::{Channel, Joint, Motion, Pose, Skeleton};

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
