#[path = "../tests/common/mod.rs"]
mod common;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene = args.get(1).map(String::as_str).unwrap_or("walk");
    let set = args.get(2).map(String::as_str).unwrap_or("full12");
    let sc = common::scene(scene, set, None).unwrap();
    let tracks = common::tracks(&sc, 0.0, 7);
    let lengths = common::init_lengths(&tracks, &sc.set);
    let cfg = common::config(&sc);
    let sol = monocap_solve::solve(&tracks, &sc.set, &lengths, &cfg).unwrap();
    println!(
        "px/m {:.2} focal {:.1}",
        sol.px_per_m_init,
        sc.renderer.camera().focal_px
    );
    for l in &sol.limbs {
        let t = &sc.truth[0];
        println!(
            "{} len {:.3} true {:.3}",
            l.name,
            l.length_m,
            (t[l.child].cam - t[l.parent].cam).length()
        );
    }
    let f = sc.renderer.camera().focal_px;
    for l in &sol.limbs {
        let a = tracks.frames[0][l.parent];
        let b = tracks.frames[0][l.child];
        let lp = (a.x - b.x).hypot(a.y - b.y);
        let pc = sol.joints_cam[0][l.parent];
        let cc = sol.joints_cam[0][l.child];
        println!(
            "{} l {:.1} bound {:.3} zp {:.3} zc {:.3} truth zp {:.3} zc {:.3}",
            l.name,
            lp,
            f * l.length_m / lp,
            pc.z,
            cc.z,
            sc.truth[0][l.parent].cam.z,
            sc.truth[0][l.child].cam.z
        );
    }
    println!("signs t0 {:?}", sol.signs[0]);
    println!("signs t30 {:?}", sol.signs[30]);
    println!(
        "conf t0 {:?}",
        sol.confidences[0]
            .iter()
            .map(|c| format!("{c:.2}"))
            .collect::<Vec<_>>()
    );
    for t in (0..sc.truth.len()).step_by(5) {
        let tr = &sc.truth[t];
        let hip = sc.set.find("l_hip").or(sc.set.find("hip")).unwrap();
        let lines: Vec<String> = sc
            .set
            .limbs
            .iter()
            .enumerate()
            .map(|(k, l)| {
                let a = sol.angles[t * sc.set.limbs.len() + k];
                let td = monocap_core::angles::depth_deg(tr[l.child].cam - tr[l.parent].cam);
                format!("{:.0}/{:.0}", a.depth_deg, td)
            })
            .collect();
        println!(
            "t{t} z0 {:.3} true {:.3} | {}",
            sol.root_depth_m[t],
            -tr[hip].cam.z,
            lines.join(" ")
        );
    }
}
#[allow(dead_code)]
fn unused() {}
