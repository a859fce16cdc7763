//! Scratch: true upper-arm direction in the body frame, occlusion scene.
#[path = "../tests/common/mod.rs"]
mod common;
use monocap_core::glam::DVec3;
fn main() {
    let sc = common::scene("occlusion", "full12", None).unwrap();
    let f = |n: &str| sc.set.find(n).unwrap();
    let (ls, rs, lh, rh, re, rhand, lk, rk, lf, rf) = (
        f("l_shoulder"),
        f("r_shoulder"),
        f("l_hip"),
        f("r_hip"),
        f("r_elbow"),
        f("r_hand"),
        f("l_knee"),
        f("r_knee"),
        f("l_foot"),
        f("r_foot"),
    );
    let tracks = common::tracks(&sc, 0.2, 1);
    let lengths = common::init_lengths(&tracks, &sc.set);
    let sol = monocap_solve::solve(&tracks, &sc.set, &lengths, &common::config(&sc)).unwrap();
    for t in (38..100).step_by(6) {
        for (name, p) in [
            (
                "true",
                sc.truth[t].iter().map(|x| x.cam).collect::<Vec<_>>(),
            ),
            ("solv", sol.joints_cam[t].clone()),
        ] {
            let left = ((p[ls] - p[rs]) + (p[lh] - p[rh])).normalize();
            let up0 = 0.5 * (p[ls] + p[rs]) - 0.5 * (p[lh] + p[rh]);
            let up = (up0 - left * up0.dot(left)).normalize();
            let fwd = left.cross(up);
            let u = (p[re] - p[rs]).normalize();
            let fa = (p[rhand] - p[re]).normalize();
            let th = (p[rk] - p[rh]).normalize();
            let d = |v: DVec3| {
                format!(
                    "fwd {:+.2} up {:+.2} left {:+.2}",
                    v.dot(fwd),
                    v.dot(up),
                    v.dot(left)
                )
            };
            let _ = (lk, lf, rf);
            println!(
                "t{t} {name} fwd_cam ({:+.2},{:+.2},{:+.2}) | r_upper {} | r_fore {} | r_thigh {}",
                fwd.x,
                fwd.y,
                fwd.z,
                d(u),
                d(fa),
                d(th)
            );
        }
    }
}
