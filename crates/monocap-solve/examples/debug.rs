//! Per-limb breakdown of the solver's errors on one scene (a development aid):
//! `cargo run --release -p monocap-solve --example debug -- walk full12`.
#[path = "../tests/common/mod.rs"]
mod common;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene = args.get(1).map(String::as_str).unwrap_or("walk");
    let set = args.get(2).map(String::as_str).unwrap_or("full12");
    let sc = common::scene(scene, set, None).unwrap();
    let tracks = common::tracks(&sc, 0.2, 7);
    let lengths = common::init_lengths(&tracks, &sc.set);
    let cfg = common::config(&sc);
    let sol = monocap_solve::solve(&tracks, &sc.set, &lengths, &cfg).unwrap();
    let from = common::init_frames(&sc);
    for (i, l) in sol.limbs.iter().enumerate() {
        let (mut dmae, mut ok, mut nf, mut cnt) = (0.0, 0, 0, 0);
        for t in from..sc.truth.len() {
            let g = sc.truth[t][l.child].cam - sc.truth[t][l.parent].cam;
            let s = sol.joints_cam[t][l.child] - sol.joints_cam[t][l.parent];
            let (gd, sd) = (
                monocap_core::angles::depth_deg(g),
                monocap_core::angles::depth_deg(s),
            );
            dmae += (gd - sd).abs();
            cnt += 1;
            if gd.abs() > 15.0 {
                nf += 1;
                if gd.signum() == sd.signum() {
                    ok += 1;
                }
            }
        }
        println!(
            "{i} {:28} depth MAE {:5.1}  sign {:3}/{:3}",
            l.name,
            dmae / cnt as f64,
            ok,
            nf
        );
    }
    let hip = |p: &[monocap_core::glam::DVec3]| match (
        sc.set.find("l_hip"),
        sc.set.find("r_hip"),
        sc.set.find("hip"),
    ) {
        (Some(a), Some(b), _) => 0.5 * (p[a] + p[b]),
        (_, _, Some(h)) => p[h],
        _ => p[0],
    };
    if let Some(lk) = std::env::var("LIMB")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        let l = &sol.limbs[lk];
        for t in (from..sc.truth.len()).step_by(3) {
            let g = sc.truth[t][l.child].cam - sc.truth[t][l.parent].cam;
            let s = sol.joints_cam[t][l.child] - sol.joints_cam[t][l.parent];
            println!(
                "t{t} {} true {:.0} solved {:.0} sign {} conf {:.2} len {:.3}/{:.3}",
                l.name,
                monocap_core::angles::depth_deg(g),
                monocap_core::angles::depth_deg(s),
                sol.signs[t][lk],
                sol.confidences[t][lk],
                s.length(),
                g.length()
            );
        }
    }
    for t in (from..sc.truth.len()).step_by(10) {
        let tc: Vec<_> = sc.truth[t].iter().map(|x| x.cam).collect();
        println!(
            "t{t} root z {:.3} true {:.3}",
            hip(&sol.joints_cam[t]).z,
            hip(&tc).z
        );
    }
}
