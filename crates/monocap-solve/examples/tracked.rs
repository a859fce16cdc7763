//! The solver through the real tracker on the rendered scenes (a development aid):
//! `cargo run --release -p monocap-solve --example tracked [-- SCENE...] [--no-floor] [--no-refine]
//! [--no-size-cue] [--cutoff HZ | --no-smooth]` (default scenes: walk, walk2, hop, arms,
//! occlusion; the tracks' smoothing as `SolveConfig::default()` unless given). `ROOTZ=1` adds
//! the root's solved depth over the true one, every third frame. `--render-seeds N` renders
//! each scene N times with sensor noise (`--sensor-noise LEVELS`, default 3 of 255, for scenes
//! rendered clean) and prints the mean of each figure and the MPJPE's range: one render's
//! figure is one draw of the noise.
#[path = "../tests/common/mod.rs"]
mod common;
fn main() {
    let no_floor = std::env::args().any(|a| a == "--no-floor");
    let no_refine = std::env::args().any(|a| a == "--no-refine");
    let no_size = std::env::args().any(|a| a == "--no-size-cue");
    let args: Vec<String> = std::env::args().collect();
    let cutoff: Option<f64> = args
        .iter()
        .position(|a| a == "--cutoff")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok());
    let no_smooth = args.iter().any(|a| a == "--no-smooth");
    let value = |k: &str| {
        args.iter()
            .position(|a| a == k)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse::<f64>().ok())
    };
    let render_seeds = value("--render-seeds").map(|v| v.round().max(1.0) as u64);
    // The solve's configuration for a scene, with the flags above.
    let configure = |scene: &common::Scene| {
        let mut cfg = common::config(scene);
        cfg.floor_contact = !no_floor;
        cfg.refine = !no_refine;
        cfg.size_cue = !no_size;
        if no_smooth {
            cfg.smoothing = monocap_solve::Smoothing::Off;
        } else if let Some(c) = cutoff {
            cfg.smoothing = monocap_solve::Smoothing::Butterworth { cutoff_hz: c };
        }
        cfg
    };
    let sensor_noise = value("--sensor-noise").unwrap_or(3.0);
    println!(
        "| scene | frames | in-plane MAE ° | depth MAE ° | sign ok | dir median ° | dir p90 ° | MPJPE mm |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let named: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--") && a.parse::<f64>().is_err())
        .collect();
    let default = ["walk", "walk2", "hop", "arms", "occlusion"].map(String::from);
    for name in if named.is_empty() {
        &default[..]
    } else {
        &named[..]
    } {
        if let Some(seeds) = render_seeds {
            let mut runs = Vec::new();
            for seed in 1..=seeds {
                let Some(scene) = common::scene_with(name, "full12", |c| {
                    c.seed = seed;
                    if c.noise_sigma == 0.0 {
                        c.noise_sigma = sensor_noise;
                    }
                }) else {
                    return;
                };
                let (tracks, lengths) = common::tracked(&scene);
                let sol = monocap_solve::solve(&tracks, &scene.set, &lengths, &configure(&scene))
                    .expect("solve");
                runs.push(common::evaluate(&scene, &sol, common::init_frames(&scene)));
            }
            let k = runs.len() as f64;
            let mean = |f: fn(&common::Metrics) -> f64| runs.iter().map(f).sum::<f64>() / k;
            let (lo, hi) = runs.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), m| {
                (lo.min(m.mpjpe_mm), hi.max(m.mpjpe_mm))
            });
            println!(
                "| {name} ({seeds} renders) | | {:.2} | {:.2} | {:.1} % | {:.2} | {:.2} | {:.1} ({lo:.1}–{hi:.1}) |",
                mean(|m| m.in_plane_mae),
                mean(|m| m.depth_mae),
                100.0 * mean(|m| m.sign_ok),
                mean(|m| m.dir_median),
                mean(|m| m.dir_p90),
                mean(|m| m.mpjpe_mm),
            );
            continue;
        }
        let Some(scene) = common::scene(name, "full12", None) else {
            return;
        };
        let (tracks, lengths) = common::tracked(&scene);
        let cfg = configure(&scene);
        let sol = monocap_solve::solve(&tracks, &scene.set, &lengths, &cfg).expect("solve");
        let m = common::evaluate(&scene, &sol, common::init_frames(&scene));
        println!("| {name} | {} | {} |", tracks.frames.len(), m.cells());
        if std::env::var("ROOTZ").is_ok()
            && let (Some(a), Some(b)) = (scene.set.find("l_hip"), scene.set.find("r_hip"))
        {
            // The hips' depth, solved over true, every third frame.
            let v: Vec<String> = (0..scene.truth.len())
                .step_by(3)
                .map(|t| {
                    let s = 0.5 * (sol.joints_cam[t][a] + sol.joints_cam[t][b]);
                    let g = 0.5 * (scene.truth[t][a].cam + scene.truth[t][b].cam);
                    format!("{:.4}", s.z / g.z)
                })
                .collect();
            println!("z {}", v.join(" "));
        }
        // Key frames of the solved motion after the init pose (cubic, 0.5°), the joints that
        // keep most first: #5's target is ≤ 25 % on every joint.
        let moving = common::after_init(&scene, &sol.motion);
        let k = monocap_solve::reduce(&moving, 0.5, monocap_solve::KeyMethod::Cubic);
        let mut fr: Vec<(f64, String)> = k
            .stats(&moving)
            .iter()
            .filter(|s| s.frames > 0)
            .map(|s| (s.keys as f64 / s.frames as f64, s.joint.clone()))
            .collect();
        fr.sort_by(|a, b| b.0.total_cmp(&a.0));
        let top: Vec<String> = fr
            .iter()
            .take(3)
            .map(|(f, j)| format!("{j} {:.0}%", 100.0 * f))
            .collect();
        eprintln!("{name} cubic keys, most kept: {}", top.join(", "));
    }
}
