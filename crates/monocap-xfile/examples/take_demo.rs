//! Writes a take from a BVH-less synthetic motion for a quick look in a viewer:
//! `cargo run -p monocap-xfile --example take_demo -- OUT.x`.

use monocap_core::glam::{DQuat, DVec3};
use monocap_core::{Channel, Joint, Motion, Pose, Skeleton};

fn main() {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "take_demo.x".into());
    let ch = vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation];
    let j = |name: &str, parent, offset: DVec3| Joint {
        name: name.into(),
        parent,
        offset,
        channels: ch.clone(),
        end_site: None,
    };
    let mut joints = vec![
        j("hips", None, DVec3::new(0.0, 1.0, 0.0)),
        j("spine", Some(0), DVec3::new(0.0, 0.3, 0.0)),
        j("neck", Some(1), DVec3::new(0.0, 0.3, 0.0)),
        j("l_arm", Some(1), DVec3::new(0.2, 0.25, 0.0)),
        j("l_forearm", Some(3), DVec3::new(0.3, 0.0, 0.0)),
    ];
    joints[2].end_site = Some(DVec3::new(0.0, 0.2, 0.0));
    joints[4].end_site = Some(DVec3::new(0.25, 0.0, 0.0));
    let skeleton = Skeleton::new(joints).expect("valid skeleton");
    let frames = (0..60)
        .map(|f| {
            let t = f as f64 / 30.0;
            let mut p = Pose::rest(skeleton.len());
            p.rotations[4] = DQuat::from_rotation_z((t * 3.0).sin());
            p.rotations[0] = DQuat::from_rotation_y(t);
            p
        })
        .collect();
    let motion = Motion {
        skeleton,
        frame_time: 1.0 / 30.0,
        frames,
    };
    let text = monocap_xfile::write_take(&motion, "demo", &Default::default()).expect("take");
    std::fs::write(&out, text).expect("write");
    println!("wrote {out}");
}
