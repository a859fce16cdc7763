#[path = "../tests/common/mod.rs"]
mod common;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let yaw: f64 = a[1].parse().unwrap();
    let start: f64 = a[2].parse().unwrap();
    let sc = common::scene_with("occlusion", "full12", |c| { c.camera.yaw_deg = yaw; c.start_s = start; }).unwrap();
    let (tracks, lengths) = if let Ok(s) = std::env::var("SYN") {
        let t = common::tracks(&sc, 0.2, s.parse().unwrap());
        let l = common::init_lengths(&t, &sc.set);
        (t, l)
    } else { common::tracked(&sc) };
    let mut cfg = common::config(&sc);
    if let Ok(v) = std::env::var("FORCE") {
        for f in v.split(';') {
            let p: Vec<usize> = f.split(',').map(|x| x.parse().unwrap()).collect();
            cfg.forced_signs.push(monocap_solve::ForcedSign { limb: p[0], first_frame: p[1], last_frame: p[2], sign: if p[3] == 0 { -1 } else { 1 } });
        }
    }
    let sol = monocap_solve::solve(&tracks, &sc.set, &lengths, &cfg).unwrap();
    let from = common::init_frames(&sc);
    let m = common::evaluate(&sc, &sol, from);
    println!("{}", m.cells());
    let show: Vec<usize> = std::env::var("SHOW").ok().map(|v| v.split(',').map(|x| x.parse().unwrap()).collect()).unwrap_or_default();
    for (i, l) in sol.limbs.iter().enumerate() {
        let (mut ok, mut nf) = (0, 0);
        let mut line = String::new();
        for t in from..sc.truth.len() {
            let g = sc.truth[t][l.child].cam - sc.truth[t][l.parent].cam;
            let s = sol.joints_cam[t][l.child] - sol.joints_cam[t][l.parent];
            let (gd, sd) = (monocap_core::angles::depth_deg(g), monocap_core::angles::depth_deg(s));
            let hid = !tracks.frames[t][l.child].state.is_measured() || !tracks.frames[t][l.parent].state.is_measured();
            if gd.abs() > 15.0 { nf += 1; if gd.signum() == sd.signum() { ok += 1; } }
            if (t - from) % 2 == 0 { line += &format!(" {}{}:{:.0}/{:.0}c{:.1}", t, if hid {"*"} else {""}, sd, gd, sol.confidences[t][i]); }
        }
        println!("{i} {:24} sign {ok}/{nf}", l.name);
        if show.contains(&i) { println!("   {line}"); }
    }
    for r in &sol.low_confidence_runs { if r.reason != monocap_solve::RunReason::Tracking { println!("run {:?}", r); } }
}
