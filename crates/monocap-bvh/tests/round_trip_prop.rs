//! Property test: random motions on a fixed small hierarchy with random channel orders survive
//! write→parse within the tolerances.

mod common;

use monocap_core::glam::{DQuat, DVec3};
use monocap_core::{Channel, Joint, Motion, Pose, Skeleton};
use proptest::prelude::*;

const ALL: [Channel; 6] = [
    Channel::Xposition,
    Channel::Yposition,
    Channel::Zposition,
    Channel::Xrotation,
    Channel::Yrotation,
    Channel::Zrotation,
];

/// One joint's channels: all three rotations plus any subset of positions, in a random order.
fn channels() -> impl Strategy<Value = Vec<Channel>> {
    (
        Just(ALL.to_vec()).prop_shuffle(),
        proptest::collection::vec(any::<bool>(), 3),
    )
        .prop_map(|(order, keep_pos)| {
            order
                .into_iter()
                .filter(|c| match c {
                    Channel::Xposition => keep_pos[0],
                    Channel::Yposition => keep_pos[1],
                    Channel::Zposition => keep_pos[2],
                    _ => true,
                })
                .collect()
        })
}

fn offset() -> impl Strategy<Value = DVec3> {
    (-50.0f64..50.0, -50.0f64..50.0, -50.0f64..50.0).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

fn rotation() -> impl Strategy<Value = DQuat> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
        .prop_filter("not near zero", |(w, x, y, z)| {
            w * w + x * x + y * y + z * z > 1e-3
        })
        .prop_map(|(w, x, y, z)| DQuat::from_xyzw(x, y, z, w).normalize())
}

/// The fixed tree, in depth-first order (as BVH nesting stores it): root → spine → left →
/// hand, spine → right; end sites on hand and right.
const PARENTS: [Option<usize>; 5] = [None, Some(0), Some(1), Some(2), Some(1)];

fn motion() -> impl Strategy<Value = Motion> {
    (
        proptest::collection::vec((channels(), offset()), PARENTS.len()),
        1usize..4,
        0.001f64..1.0,
    )
        .prop_flat_map(|(joints, frames, frame_time)| {
            let n = joints.len();
            let pose = (
                proptest::collection::vec(rotation(), n),
                proptest::collection::vec(offset(), n),
            );
            (
                Just(joints),
                proptest::collection::vec(pose, frames),
                Just(frame_time),
            )
        })
        .prop_map(|(joints, poses, frame_time)| {
            let joints: Vec<Joint> = joints
                .into_iter()
                .enumerate()
                .map(|(i, (channels, offset))| Joint {
                    name: format!("j{i}"),
                    parent: PARENTS[i],
                    offset,
                    channels,
                    end_site: (i == 3 || i == 4).then_some(DVec3::new(0.25, -1.5, 3.0)),
                })
                .collect();
            let frames = poses
                .into_iter()
                .map(|(rotations, moves)| Pose {
                    // Only axes with a position channel can carry a translation.
                    translations: moves
                        .iter()
                        .zip(&joints)
                        .map(|(m, j)| {
                            let mut t = DVec3::ZERO;
                            for c in j.channels.iter().filter(|c| !c.is_rotation()) {
                                let a = c.axis().index();
                                t[a] = m[a];
                            }
                            t
                        })
                        .collect(),
                    rotations,
                })
                .collect();
            Motion {
                skeleton: Skeleton::new(joints).expect("valid tree"),
                frame_time,
                frames,
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn write_then_parse(m in motion()) {
        let text = monocap_bvh::write(&m);
        let back = monocap_bvh::parse(&text, "prop.bvh").map_err(|e| TestCaseError::fail(e.to_string()))?;
        common::assert_same_motion(&m, &back, "proptest");
        for (a, b) in m.frames.iter().zip(&back.frames) {
            for (ta, tb) in a.translations.iter().zip(&b.translations) {
                prop_assert!((*ta - *tb).length() < common::POSITION_TOL);
            }
        }
    }
}
