//! How much of the solver's error is its choice of depth signs (a development aid): solves each
//! scene as it is, again with every limb's sign forced to the truth's, and once more as a
//! person reviewing the low-confidence runs would (flip each listed sign run or run with a
//! hidden marker, as report.json gives flip lines for, that is mostly wrong, one action
//! each, re-solving after every flip; `--sign-runs-only` reviews the sign runs alone), on
//! synthetic tracks, and prints the three rows: `cargo run --release -p monocap-solve --example
//! oracle -- [SCENE...] [--seeds 8] [--noise 0.2] [--only 1,3] [--tracked] [--view YAW,START]
//! [--sign-runs-only]` (`--only` forces only those solver limbs, as the
//! debug example numbers them; `--tracked` solves the real tracker's tracks of one render instead of
//! synthetic ones; `--view` films the scenes from the camera yaw YAW° with the motion from
//! START s, as `examples/views` does; default scenes: walk, walk2, hop, arms, occlusion).
#[path = "../tests/common/mod.rs"]
mod common;

use monocap_solve::{ForcedSign, solve};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |k: &str| {
        args.iter()
            .position(|a| a == k)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let tracked = args.iter().any(|a| a == "--tracked");
    let sign_only = args.iter().any(|a| a == "--sign-runs-only");
    let seeds: u64 = if tracked {
        1
    } else {
        value("--seeds").and_then(|v| v.parse().ok()).unwrap_or(8)
    };
    let noise: f64 = value("--noise").and_then(|v| v.parse().ok()).unwrap_or(0.2);
    let view: Option<(f64, f64)> = value("--view").and_then(|v| {
        let (y, s) = v.split_once(',')?;
        Some((y.trim().parse().ok()?, s.trim().parse().ok()?))
    });
    let only: Option<Vec<usize>> =
        value("--only").map(|v| v.split(',').filter_map(|x| x.trim().parse().ok()).collect());
    let mut named = Vec::new();
    let mut skip = false;
    for a in &args {
        if skip {
            skip = false;
        } else if a == "--tracked" {
        } else if a.starts_with("--") {
            skip = true;
        } else {
            named.push(a.clone());
        }
    }
    if named.is_empty() {
        named = ["walk", "walk2", "hop", "arms", "occlusion"]
            .map(String::from)
            .to_vec();
    }
    if tracked {
        println!("the real tracker's tracks (one render), forced limbs: {only:?} (None = all)");
    } else {
        println!("noise {noise} px, seeds 1..={seeds}, forced limbs: {only:?} (None = all)");
    }
    println!(
        "| scene | signs | in-plane MAE ° | depth MAE ° | sign ok (|R2|>15°) | dir median ° | dir p90 ° | MPJPE mm |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for name in &named {
        let sc = match view {
            Some((yaw, start)) => common::scene_with(name, "full12", |c| {
                c.camera.yaw_deg = yaw;
                c.start_s = start;
            }),
            None => common::scene(name, "full12", None),
        };
        let Some(sc) = sc else {
            return;
        };
        let from = common::init_frames(&sc);
        let mut rows = [Vec::new(), Vec::new(), Vec::new()];
        let mut flips = 0usize;
        for seed in 1..=seeds {
            let (tracks, lengths) = if tracked {
                common::tracked(&sc)
            } else {
                let tracks = common::tracks(&sc, noise, seed);
                let lengths = common::init_lengths(&tracks, &sc.set);
                (tracks, lengths)
            };
            let cfg = common::config(&sc);
            let sol = solve(&tracks, &sc.set, &lengths, &cfg).expect("solve");
            rows[0].push(common::evaluate(&sc, &sol, from));
            let (reviewed, n) = review(&sc, sol.clone(), from, sign_only);
            flips += n;
            rows[2].push(common::evaluate(&sc, &reviewed, from));
            let mut forced = Vec::new();
            for (i, l) in sol.limbs.iter().enumerate() {
                if only.as_ref().is_some_and(|o| !o.contains(&i)) {
                    continue;
                }
                for t in 0..sc.truth.len() {
                    forced.push(ForcedSign {
                        limb: i,
                        first_frame: t,
                        last_frame: t,
                        sign: true_sign(&sc, l.parent, l.child, t),
                    });
                }
            }
            let cfg = monocap_solve::SolveConfig {
                forced_signs: forced,
                ..cfg
            };
            let sol = solve(&tracks, &sc.set, &lengths, &cfg).expect("solve");
            rows[1].push(common::evaluate(&sc, &sol, from));
        }
        let review_label = format!(
            "flagged runs reviewed ({:.1} flips)",
            flips as f64 / seeds as f64
        );
        for (label, ms) in ["solved", "from the truth", review_label.as_str()]
            .iter()
            .zip(&rows)
        {
            let mean = |f: &dyn Fn(&common::Metrics) -> f64| {
                ms.iter().map(f).sum::<f64>() / ms.len().max(1) as f64
            };
            println!(
                "| {name} | {label} | {:.2} | {:.2} | {:.1} % | {:.2} | {:.1} | {:.1} |",
                mean(&|m| m.in_plane_mae),
                mean(&|m| m.depth_mae),
                100.0 * mean(&|m| m.sign_ok),
                mean(&|m| m.dir_median),
                mean(&|m| m.dir_p90),
                mean(&|m| m.mpjpe_mm)
            );
        }
    }
}

/// The truth's sign of solver limb (parent, child) in frame `t`: +1 where the true child is the
/// nearer of the two points of its ray at the limb's length from the true parent.
fn true_sign(sc: &common::Scene, parent: usize, child: usize, t: usize) -> i8 {
    let (p, c) = (sc.truth[t][parent].cam, sc.truth[t][child].cam);
    let ray = c.normalize();
    let other = 2.0 * ray.dot(p) - c.length();
    if c.length() <= other { 1 } else { -1 }
}

/// A person going through the listed runs that have flip lines (sign runs, and runs with a
/// hidden marker unless `sign_only`): each run whose sign is wrong in most of its
/// frames where the true limb is more than 10° out of the image plane gets flipped (one action,
/// the solver re-solves), until no listed run is wrong or 40 flips. Returns the last solution
/// and the flips made.
fn review(
    sc: &common::Scene,
    mut sol: monocap_solve::Solution,
    from: usize,
    sign_only: bool,
) -> (monocap_solve::Solution, usize) {
    let mut done = Vec::new();
    for n in 0..40 {
        let wrong = sol.low_confidence_runs.iter().find(|r| {
            let listed = r.reason == monocap_solve::RunReason::Sign
                || (!sign_only && r.reason == monocap_solve::RunReason::Tracking);
            if !listed || done.contains(&(r.limb, r.first_frame, r.last_frame)) {
                return false;
            }
            let l = &sol.limbs[r.limb];
            let (mut bad, mut out) = (0, 0);
            for t in r.first_frame.max(from)..=r.last_frame {
                let v = sc.truth[t][l.child].cam - sc.truth[t][l.parent].cam;
                if monocap_core::angles::depth_deg(v).abs() > 10.0 {
                    out += 1;
                    if sol.signs[t][r.limb] != true_sign(sc, l.parent, l.child, t) {
                        bad += 1;
                    }
                }
            }
            2 * bad > out
        });
        let Some(r) = wrong.cloned() else {
            return (sol, n);
        };
        done.push((r.limb, r.first_frame, r.last_frame));
        sol = sol.flip(r.limb, r.first_frame, r.last_frame).expect("flip");
    }
    (sol, 40)
}
