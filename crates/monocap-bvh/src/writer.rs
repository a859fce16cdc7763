//! The BVH writer: each joint keeps its own CHANNELS list, so a file read and written again
//! reads back with identical channels.

use monocap_core::Motion;
use monocap_core::glam::{DQuat, DVec3};
use monocap_core::rotation::quat_to_euler;
use std::fmt::Write as _;

/// Decimals written for motion values (degrees and position units). Rounding to 9 decimals
/// moves an angle by at most 5e-10° and a position by 5e-10 units, far inside the 1e-6
/// round-trip tolerance even for world positions 1000 units from the root.
pub const MOTION_DECIMALS: usize = 9;

/// Appends `v` with at most [`MOTION_DECIMALS`] decimals, trailing zeros trimmed, never `-0`.
pub(crate) fn push_fixed(out: &mut String, v: f64) {
    let start = out.len();
    // Writing to a String cannot fail.
    let _ = write!(out, "{v:.MOTION_DECIMALS$}");
    if out[start..].contains('.') {
        let trimmed = out.trim_end_matches('0').trim_end_matches('.').len();
        out.truncate(trimmed);
    }
    if &out[start..] == "-0" {
        out.truncate(start);
        out.push('0');
    }
}

/// Appends `v` in Rust's shortest round-trip form (exact on reading back), never `-0`.
/// Used for offsets and the frame time, which must come back bit-identical.
pub(crate) fn push_exact(out: &mut String, v: f64) {
    if v == 0.0 {
        out.push('0');
    } else {
        let _ = write!(out, "{v}");
    }
}

/// Renders a motion as BVH text.
///
/// Joints are written depth-first (children in index order); a skeleton built that way — as
/// every parsed one is — reads back with the same joint indices. Rotations are written as
/// Euler degrees in each joint's own channel order. A joint with fewer than three rotation
/// channels gets its rotation projected onto them: the rotation is decomposed in the joint's
/// [`rotation_order`](monocap_core::Joint::rotation_order) and only the angles of the listed
/// axes are written, so any turn about a missing axis is lost. Likewise a translation component
/// without a position channel is dropped. Non-finite values are written as they are (`NaN`,
/// `inf`) and the reader will reject them; a pose with fewer entries than joints writes rest
/// values for the missing ones.
pub fn write(motion: &Motion) -> String {
    let skeleton = &motion.skeleton;
    let joints = skeleton.joints();
    let n = joints.len();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, j) in joints.iter().enumerate() {
        if let Some(p) = j.parent {
            children[p].push(i);
        }
    }

    let mut out =
        String::with_capacity(64 * n + motion.frames.len() * 10 * skeleton.channel_count());
    out.push_str("HIERARCHY\n");
    // Depth-first order of joints, built without recursion so that depth cannot overflow.
    let mut order = Vec::with_capacity(n);
    // (joint, depth, whether its children have been written)
    let mut stack: Vec<(usize, usize, bool)> = vec![(0, 0, false)];
    while let Some((j, depth, closing)) = stack.pop() {
        let indent = "\t".repeat(depth);
        let joint = &joints[j];
        if closing {
            if let Some(e) = joint.end_site {
                let _ = writeln!(out, "{indent}\tEnd Site\n{indent}\t{{");
                let _ = write!(out, "{indent}\t\tOFFSET ");
                push_vec(&mut out, e);
                let _ = writeln!(out, "\n{indent}\t}}");
            }
            let _ = writeln!(out, "{indent}}}");
            continue;
        }
        order.push(j);
        let keyword = if joint.parent.is_none() {
            "ROOT"
        } else {
            "JOINT"
        };
        let _ = writeln!(out, "{indent}{keyword} {}\n{indent}{{", joint.name);
        let _ = write!(out, "{indent}\tOFFSET ");
        push_vec(&mut out, joint.offset);
        let _ = write!(out, "\n{indent}\tCHANNELS {}", joint.channels.len());
        for c in &joint.channels {
            out.push(' ');
            out.push_str(c.name());
        }
        out.push('\n');
        stack.push((j, depth, true));
        for &c in children[j].iter().rev() {
            stack.push((c, depth + 1, false));
        }
    }

    out.push_str("MOTION\n");
    let _ = write!(out, "Frames: {}\nFrame Time: ", motion.frames.len());
    push_exact(&mut out, motion.frame_time);
    out.push('\n');
    let rotation_orders: Vec<_> = joints.iter().map(|j| j.rotation_order()).collect();
    for pose in &motion.frames {
        let mut first = true;
        for &j in &order {
            let joint = &joints[j];
            if joint.channels.is_empty() {
                continue;
            }
            // A pose shorter than the skeleton (a caller's bug) writes rest values, not a panic.
            let q = pose.rotations.get(j).copied().unwrap_or(DQuat::IDENTITY);
            let t = pose.translations.get(j).copied().unwrap_or(DVec3::ZERO);
            let angles = quat_to_euler(rotation_orders[j], q);
            let mut rot = 0;
            for c in &joint.channels {
                if !first {
                    out.push(' ');
                }
                first = false;
                let v = if c.is_rotation() {
                    rot += 1;
                    angles[rot - 1].to_degrees()
                } else {
                    t[c.axis().index()]
                };
                push_fixed(&mut out, v);
            }
        }
        out.push('\n');
    }
    out
}

fn push_vec(out: &mut String, v: DVec3) {
    push_exact(out, v.x);
    out.push(' ');
    push_exact(out, v.y);
    out.push(' ');
    push_exact(out, v.z);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixed(v: f64) -> String {
        let mut s = String::new();
        push_fixed(&mut s, v);
        s
    }

    #[test]
    fn non_depth_first_skeletons_are_written_depth_first() {
        use monocap_core::{Channel, Joint, Pose, Skeleton};
        // Parents-first but breadth-first: root, a, b, a's child. BVH nesting puts the child
        // right after `a`, so the file (and what reads back) has the order root, a, a1, b.
        let j = |name: &str, parent, x| Joint {
            name: name.into(),
            parent,
            offset: DVec3::new(x, 0.0, 0.0),
            channels: vec![Channel::Zrotation],
            end_site: None,
        };
        let skeleton = Skeleton::new(vec![
            j("root", None, 0.0),
            j("a", Some(0), 1.0),
            j("b", Some(0), 2.0),
            j("a1", Some(1), 3.0),
        ])
        .unwrap();
        let mut pose = Pose::rest(4);
        for (i, q) in pose.rotations.iter_mut().enumerate() {
            *q = DQuat::from_rotation_z((10.0 * i as f64).to_radians());
        }
        let m = Motion {
            skeleton,
            frame_time: 0.1,
            frames: vec![pose],
        };
        let text = write(&m);
        let names: Vec<&str> = text
            .lines()
            .filter_map(|l| l.trim().strip_prefix("JOINT "))
            .collect();
        assert_eq!(names, ["a", "a1", "b"]);
        assert_eq!(text.lines().last(), Some("0 10 30 20"));
        let back = crate::parse(&text, "dfs.bvh").unwrap();
        assert_eq!(back.skeleton.find("a1"), Some(2));
        assert_eq!(back.skeleton.joint(2).parent, Some(1));
        assert_eq!(back.skeleton.joint(3).name, "b");
    }

    #[test]
    fn number_format() {
        assert_eq!(fixed(0.0), "0");
        assert_eq!(fixed(-0.0), "0");
        assert_eq!(fixed(-1e-12), "0");
        assert_eq!(fixed(1.5), "1.5");
        assert_eq!(fixed(-90.0), "-90");
        assert_eq!(fixed(100.0), "100");
        assert_eq!(fixed(1.0 / 3.0), "0.333333333");
        assert_eq!(fixed(-2.0 / 3.0), "-0.666666667");
        let mut s = String::from("x ");
        push_exact(&mut s, -0.0);
        push_exact(&mut s, 1.0 / 120.0);
        assert_eq!(s, "x 00.008333333333333333");
    }
}
