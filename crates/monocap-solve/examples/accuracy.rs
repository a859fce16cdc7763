//! Prints the solver's accuracy per scene against the renderer's ground truth:
//! `cargo run --release -p monocap-solve --example accuracy [-- --noise 0.2] [--seed 7]
//! [--repeat 1] [--no-floor] [--no-refine] [--no-size-cue] [--only SCENE]` (the seed of the pixel noise: the solve is sensitive to it, so compare variants
//! over several; the solve time printed is the fastest of `--repeat` runs; `--only` keeps one
//! scene, both marker sets).

#[path = "../tests/common/mod.rs"]
mod common;

use monocap_solve::{KeyMethod, Smoothing, solve};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let get = |k: &str| {
        args.iter()
            .position(|a| a == k)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse::<f64>().ok())
    };
    let noise = get("--noise").unwrap_or(0.2);
    let seed = get("--seed").map_or(7, |s| s as u64);
    let repeat = get("--repeat").map_or(1, |r| r.max(1.0) as usize);
    let fov: Option<Option<f64>> = if args.iter().any(|a| a == "--ortho") {
        Some(None)
    } else {
        get("--fov").map(Some)
    };
    let smooth = get("--cutoff");
    let no_smooth = args.iter().any(|a| a == "--no-smooth");
    let no_floor = args.iter().any(|a| a == "--no-floor");
    let no_refine = args.iter().any(|a| a == "--no-refine");
    let no_size = args.iter().any(|a| a == "--no-size-cue");
    println!(
        "noise {noise} px (seed {seed}), floor contact {}, refinement {}, size cue {}, fov {}, smoothing {}",
        if no_floor { "off" } else { "on" },
        if no_refine { "off" } else { "on" },
        if no_size { "off" } else { "on" },
        match fov {
            Some(None) => "orthographic".to_string(),
            Some(Some(f)) => format!("{f}°"),
            None => "default".into(),
        },
        if no_smooth {
            "off".to_string()
        } else {
            smooth.map_or("default".into(), |c| format!("{c} Hz"))
        }
    );
    println!(
        "| set | scene | frames | in-plane MAE ° | depth MAE ° | sign ok (|R2|>15°) | dir median ° | dir p90 ° | MPJPE mm | low-conf runs |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (set, scene) in [
        ("full12", "walk"),
        ("full12", "walk2"),
        ("full12", "hop"),
        ("full12", "arms"),
        ("full12", "occlusion"),
        ("upper7", "walk"),
        ("upper7", "arms"),
    ] {
        if let Some(i) = args.iter().position(|a| a == "--only")
            && args.get(i + 1).is_some_and(|o| o != scene)
        {
            continue;
        }
        let Some(sc) = common::scene(scene, set, None) else {
            return;
        };
        let tracks = common::tracks(&sc, noise, seed);
        let lengths = common::init_lengths(&tracks, &sc.set);
        let mut cfg = common::config(&sc);
        if let Some(f) = fov {
            cfg.fov_deg = f;
        }
        cfg.floor_contact = !no_floor;
        cfg.refine = !no_refine;
        cfg.size_cue = !no_size;
        if no_smooth {
            cfg.smoothing = Smoothing::Off;
        } else if let Some(c) = smooth {
            cfg.smoothing = Smoothing::Butterworth { cutoff_hz: c };
        }
        // The fastest of `--repeat` solves (default 1): the machine is shared, so one timing
        // says little.
        let mut el = f64::INFINITY;
        let mut solved = None;
        for _ in 0..repeat {
            let t0 = std::time::Instant::now();
            solved = Some(solve(&tracks, &sc.set, &lengths, &cfg));
            el = el.min(t0.elapsed().as_secs_f64());
        }
        let sol = match solved {
            Some(Ok(s)) => s,
            Some(Err(e)) => {
                println!("| {set} | {scene} | error: {e} |");
                continue;
            }
            None => continue,
        };
        let m = common::evaluate(&sc, &sol, common::init_frames(&sc));
        println!(
            "| {set} | {scene} | {} | {} | {} ({:.1} ms) |",
            tracks.frames.len(),
            m.cells(),
            sol.low_confidence_runs.len(),
            1000.0 * el
        );
        if set == "full12" && scene == "walk" {
            // Key frames on the true CMU walk at 25 fps (the renderer's pose per frame).
            let truth = common::true_motion(&sc);
            let big = |j: &str| {
                [
                    "LeftHip",
                    "LeftKnee",
                    "LeftShoulder",
                    "LeftElbow",
                    "RightHip",
                    "RightKnee",
                    "RightShoulder",
                    "RightElbow",
                    "Hips",
                ]
                .contains(&j)
            };
            let moving = |j: &str| {
                j != "Head" && !j.ends_with("Foot") && !j.ends_with("Hand") && j != "Neck"
            };
            for method in [KeyMethod::Thesis, KeyMethod::Split, KeyMethod::Cubic] {
                let k = monocap_solve::reduce(&truth, 0.5, method);
                eprintln!(
                    "true-walk keys {method:?}: {}",
                    common::key_line(&k, &truth, big)
                );
            }
            for method in [KeyMethod::Thesis, KeyMethod::Split, KeyMethod::Cubic] {
                let k = monocap_solve::reduce(&sol.motion, 0.5, method);
                eprintln!(
                    "solved-walk keys {method:?}: {}",
                    common::key_line(&k, &sol.motion, moving)
                );
            }
        }
    }
}
