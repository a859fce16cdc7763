//! Per-limb breakdown of the solver's errors on one scene (a development aid):
//! `cargo run --release -p monocap-solve --example debug -- walk full12 [noise] [seed]`; `LIMB=i` adds
//! that limb's depth per frame, `CAND=i` both of its candidates from the solved parent (from frame `CFROM`, default the first after the init); `NOFLOOR=1`
//! solves without ground contact, `NOREFINE=1` without the joint refinement; `ROOTZ=1` prints
//! the root's solved depth over the true one, every third frame.
#[path = "../tests/common/mod.rs"]
mod common;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene = args.get(1).map(String::as_str).unwrap_or("walk");
    let set = args.get(2).map(String::as_str).unwrap_or("full12");
    let noise = args.get(3).and_then(|v| v.parse().ok()).unwrap_or(0.2);
    let sc = common::scene(scene, set, None).unwrap();
    let seed = args.get(4).and_then(|v| v.parse().ok()).unwrap_or(7);
    let tracks = common::tracks(&sc, noise, seed);
    let lengths = common::init_lengths(&tracks, &sc.set);
    let mut cfg = common::config(&sc);
    cfg.floor_contact = std::env::var("NOFLOOR").is_err();
    cfg.refine = std::env::var("NOREFINE").is_err();
    let sol = monocap_solve::solve(&tracks, &sc.set, &lengths, &cfg).unwrap();
    let from = common::init_frames(&sc);
    for (i, l) in sol.limbs.iter().enumerate() {
        let (mut dmae, mut ok, mut nf, mut cnt) = (0.0, 0, 0, 0);
        let mut flagged = 0;
        let mut false_flags = 0;
        let mut dirs = Vec::new();
        let mut tl = 0.0;
        for t in from..sc.truth.len() {
            let g = sc.truth[t][l.child].cam - sc.truth[t][l.parent].cam;
            let s = sol.joints_cam[t][l.child] - sol.joints_cam[t][l.parent];
            let (gd, sd) = (
                monocap_core::angles::depth_deg(g),
                monocap_core::angles::depth_deg(s),
            );
            tl += g.length();
            dmae += (gd - sd).abs();
            dirs.push(g.angle_between(s).to_degrees());
            cnt += 1;
            if gd.abs() > 15.0 {
                nf += 1;
                if gd.signum() == sd.signum() {
                    ok += 1;
                    if sol.confidences[t][i] < monocap_solve::LOW_CONFIDENCE {
                        false_flags += 1;
                    }
                } else if sol.confidences[t][i] < monocap_solve::LOW_CONFIDENCE {
                    flagged += 1;
                }
            }
        }
        dirs.sort_by(f64::total_cmp);
        println!(
            "{i} {:24} len {:.3} true {:.3} ({:+.1} %) depth MAE {:5.1} dir med {:5.1} p90 {:5.1} sign {:3}/{:3} (wrong and flagged {}, right but flagged {})",
            l.name,
            l.length_m,
            tl / cnt as f64,
            100.0 * (l.length_m / (tl / cnt as f64) - 1.0),
            dmae / cnt as f64,
            dirs[dirs.len() / 2],
            dirs[dirs.len() * 9 / 10],
            ok,
            nf,
            flagged,
            false_flags
        );
    }
    if let Some(lk) = std::env::var("CAND")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        // Both candidates of limb `lk` from the solved parent, as depth angles.
        let l = &sol.limbs[lk];
        let f = cfg.fov_deg.map_or(monocap_solve::ORTHO_FOCAL_PX, |fov| {
            0.5 * f64::from(cfg.image_size.1) / (0.5 * fov.to_radians()).tan()
        });
        let (cx, cy) = (
            0.5 * (f64::from(cfg.image_size.0) - 1.0),
            0.5 * (f64::from(cfg.image_size.1) - 1.0),
        );
        let c0 = std::env::var("CFROM")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(from);
        for t in c0..sc.truth.len() {
            let q = tracks.frames[t][l.child];
            let ray = monocap_core::glam::DVec3::new((q.x - cx) / f, -(q.y - cy) / f, -1.0);
            let p = sol.joints_cam[t][l.parent];
            let (a, b, c) = monocap_solve::ray_sphere(p, ray, l.length_m);
            let g = sc.truth[t][l.child].cam - sc.truth[t][l.parent].cam;
            println!(
                "c{t} true {:6.1} near {:6.1} far {:6.1} clamp {:.3} chosen {}",
                monocap_core::angles::depth_deg(g),
                monocap_core::angles::depth_deg(a - p),
                monocap_core::angles::depth_deg(b - p),
                c,
                sol.signs[t][lk]
            );
        }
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
    // Root-aligned position error per marker (the MPJPE's terms).
    let mut per = vec![0.0; sc.set.markers.len()];
    let mut frames = 0;
    for t in from..sc.truth.len() {
        let tc: Vec<_> = sc.truth[t].iter().map(|x| x.cam).collect();
        let (rs, rt) = (hip(&sol.joints_cam[t]), hip(&tc));
        for (m, e) in per.iter_mut().enumerate() {
            *e += ((sol.joints_cam[t][m] - rs) - (tc[m] - rt)).length();
        }
        frames += 1;
    }
    let line: Vec<String> = sc
        .set
        .markers
        .iter()
        .zip(&per)
        .map(|(mk, e)| format!("{} {:.0}", mk.name, 1000.0 * e / frames as f64))
        .collect();
    println!("position error mm: {}", line.join(", "));
    let (mut e, mut c, mut rel) = (0.0, 0, 0.0);
    for t in from..sc.truth.len() {
        let tc: Vec<_> = sc.truth[t].iter().map(|x| x.cam).collect();
        let (s, g) = (hip(&sol.joints_cam[t]).z, hip(&tc).z);
        e += (s - g).abs();
        rel += s / g;
        c += 1;
    }
    {
        let tc: Vec<_> = sc.truth[0].iter().map(|x| x.cam).collect();
        let r0 = hip(&sol.joints_cam[0]).z / hip(&tc).z;
        println!(
            "init solved/true {:.4}, motion mean solved/true {:.4}, motion/init {:.4}",
            r0,
            rel / c as f64,
            rel / c as f64 / r0
        );
    }
    println!(
        "root z MAE {:.3} m, mean solved/true {:.3}",
        e / c as f64,
        rel / c as f64
    );
    if std::env::var("ROOTZ").is_ok() {
        // The root's depth, solved over true, every third frame.
        for t in (from..sc.truth.len()).step_by(3) {
            let tc: Vec<_> = sc.truth[t].iter().map(|x| x.cam).collect();
            println!("z{t} {:.4}", hip(&sol.joints_cam[t]).z / hip(&tc).z);
        }
    }
    if std::env::var("RHO").is_ok() {
        let f = 0.5 * f64::from(cfg.image_size.1)
            / (0.5 * cfg.fov_deg.unwrap_or(40.0).to_radians()).tan();
        for l in &sol.limbs {
            let mut best: (f64, usize) = (0.0, 0);
            for t in from..sc.truth.len() {
                let (a, b) = (sc.truth[t][l.parent], sc.truth[t][l.child]);
                let lp = (b.x - a.x).hypot(b.y - a.y);
                let z = -0.5 * (a.cam.z + b.cam.z);
                let r = lp * z / (f * l.length_m);
                if r > best.0 {
                    best = (r, t);
                }
            }
            println!("{:24} true max rho {:.3} at t{}", l.name, best.0, best.1);
        }
    }
    if let Some(t) = std::env::var("FRAME")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        for (m, mk) in sc.set.markers.iter().enumerate() {
            let (g, s) = (sc.truth[t][m].cam, sol.joints_cam[t][m]);
            println!(
                "t{t} {:12} true {:.3} {:.3} {:.3} solved {:.3} {:.3} {:.3}",
                mk.name, g.x, g.y, g.z, s.x, s.y, s.z
            );
        }
    }
    if std::env::var("TLEN").is_ok() {
        for t in (0..sc.truth.len()).step_by(6) {
            let row: Vec<String> = sol
                .limbs
                .iter()
                .map(|l| {
                    format!(
                        "{:.3}",
                        (sc.truth[t][l.child].cam - sc.truth[t][l.parent].cam).length()
                    )
                })
                .collect();
            println!("t{t} true lengths {}", row.join(" "));
        }
    }
    if std::env::var("ROOT").is_ok() {
        for t in (from..sc.truth.len()).step_by(5) {
            let tc: Vec<_> = sc.truth[t].iter().map(|x| x.cam).collect();
            println!(
                "t{t} root z {:.3} true {:.3}",
                hip(&sol.joints_cam[t]).z,
                hip(&tc).z
            );
        }
    }
}
