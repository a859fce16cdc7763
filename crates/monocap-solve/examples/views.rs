//! The occlusion walk from other views and other stretches of the motion (a development aid,
//! held out from the tuning: the standard scenes are one view each):
//! `cargo run --release -p monocap-solve --example views [-- --yaws 40,50 --starts 4.2]`.
//! Per variant: the tracker's hidden-marker guesses (mean px from the truth), measured points
//! more than 5 px from their own marker (identity errors), the solve through the tracker, and
//! the solve of the truth's 2-D points with 0.2 px noise (mean over noise seeds 1–4, and the
//! worst of them).
#[path = "../tests/common/mod.rs"]
mod common;

/// Yaws (degrees; 70 is the standard `occlusion` scene) and motion start times (s; 4.2 is the
/// standard one) of the variants.
const YAWS: [f64; 8] = [40.0, 50.0, 60.0, 70.0, 80.0, -50.0, -60.0, -70.0];
const STARTS: [f64; 3] = [3.6, 4.2, 5.0];

fn list(args: &[String], flag: &str, default: &[f64]) -> Vec<f64> {
    args.iter()
        .position(|a| a == flag)
        .and_then(|i| args.get(i + 1))
        .map(|v| v.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| default.to_vec())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let yaws = list(&args, "--yaws", &YAWS);
    let starts = list(&args, "--starts", &STARTS);
    println!(
        "| yaw ° | start s | hidden | guess px | id err | in-plane ° | depth ° | sign ok | dir med ° | dir p90 ° | MPJPE mm | truth 2-D MPJPE mm |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let (mut tracked, mut exact, mut guesses) = (Vec::new(), Vec::new(), Vec::new());
    for &yaw in &yaws {
        for &start in &starts {
            let Some(scene) = common::scene_with("occlusion", "full12", |c| {
                c.camera.yaw_deg = yaw;
                c.start_s = start;
            }) else {
                return;
            };
            let (tracks, lengths) = common::tracked(&scene);
            let (mut hidden, mut off, mut wrong) = (0usize, 0.0, 0usize);
            for (row, truth) in tracks.frames.iter().zip(&scene.truth) {
                for (p, t) in row.iter().zip(truth) {
                    let d = (p.x - t.x).hypot(p.y - t.y);
                    if p.state.is_measured() {
                        wrong += usize::from(d > 5.0);
                    } else {
                        hidden += 1;
                        off += d;
                    }
                }
            }
            let guess = off / hidden.max(1) as f64;
            let cfg = common::config(&scene);
            let from = common::init_frames(&scene);
            let sol = monocap_solve::solve(&tracks, &scene.set, &lengths, &cfg).expect("solve");
            let m = common::evaluate(&scene, &sol, from);
            let seeds: Vec<f64> = (1..=4)
                .map(|seed| {
                    let synth = common::tracks(&scene, 0.2, seed);
                    let sl = common::init_lengths(&synth, &scene.set);
                    let s = monocap_solve::solve(&synth, &scene.set, &sl, &cfg).expect("solve");
                    common::evaluate(&scene, &s, from).mpjpe_mm
                })
                .collect();
            let mean = seeds.iter().sum::<f64>() / seeds.len() as f64;
            let worst = seeds.iter().copied().fold(0.0, f64::max);
            println!(
                "| {yaw} | {start} | {hidden} | {guess:.2} | {wrong} | {} | {mean:.1} (worst {worst:.1}) |",
                m.cells()
            );
            tracked.push(m.mpjpe_mm);
            exact.extend(seeds);
            guesses.push(guess);
        }
    }
    let stats = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        let within = v.iter().filter(|&&x| x <= 40.0).count();
        (mean, v[v.len() / 2], within)
    };
    let (tm, tmed, tin) = stats(&mut tracked);
    let (sm, smed, sin) = stats(&mut exact);
    let gm = guesses.iter().sum::<f64>() / guesses.len().max(1) as f64;
    println!(
        "through the tracker: MPJPE mean {tm:.1} mm, median {tmed:.1}, {tin} of {} within 40 mm; \
         hidden-marker guesses {gm:.2} px off on average",
        tracked.len()
    );
    println!(
        "truth 2-D (0.2 px, 4 seeds each): MPJPE mean {sm:.1} mm, median {smed:.1}, {sin} of {} \
         solves within 40 mm",
        exact.len()
    );
}
