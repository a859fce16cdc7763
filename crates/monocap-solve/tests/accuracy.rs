//! The solver against the renderer's ground truth on short scenes from real CMU motion, with
//! thresholds looser than the benchmark's figures that a broken solver still fails (the
//! all-signs-near negative control below must fail the sign test). Run in release mode.

mod common;

use monocap_solve::{ForcedSign, Smoothing, signfix, solve};
use rand::SeedableRng;
use rand_distr::Distribution;

/// Frames of motion after the init pose and blend in these short scenes.
const SECONDS: f64 = 2.0;

struct Run {
    scene: common::Scene,
    metrics: common::Metrics,
    solution: monocap_solve::Solution,
}

fn run(name: &str, set: &str, force_near: bool) -> Option<Run> {
    let scene = common::scene(name, set, Some(SECONDS))?;
    let tracks = common::tracks(&scene, 0.2, 11);
    let lengths = common::init_lengths(&tracks, &scene.set);
    let mut cfg = common::config(&scene);
    if force_near {
        // Negative control: every limb's depth forced to the nearer solution in every frame.
        let n = tracks.frames.len();
        let limbs = scene.set.limbs.len() + 1;
        cfg.forced_signs = (0..limbs)
            .map(|limb| ForcedSign {
                limb,
                first_frame: 0,
                last_frame: n - 1,
                sign: 1,
            })
            .collect();
        if set == "upper7" {
            cfg.forced_signs.pop();
        }
    }
    let solution = solve(&tracks, &scene.set, &lengths, &cfg).expect("solve");
    let metrics = common::evaluate(&scene, &solution, common::init_frames(&scene));
    eprintln!("{name}/{set} force_near={force_near}: {metrics:?}");
    Some(Run {
        scene,
        metrics,
        solution,
    })
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn walk_full12_against_ground_truth() {
    let Some(r) = run("walk", "full12", false) else {
        return;
    };
    let m = &r.metrics;
    // Measured: depth MAE 4.1°, sign 98 %, direction median 1.6°, MPJPE 70 mm.
    assert!(m.in_plane_mae < 1.0, "{m:?}");
    assert!(m.depth_mae < 10.0, "{m:?}");
    assert!(m.sign_frames > 100, "{m:?}");
    assert!(m.sign_ok > 0.75, "{m:?}");
    assert!(m.dir_median < 5.0, "{m:?}");
    assert!(m.mpjpe_mm < 120.0, "{m:?}");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_feet_decide_the_last_stride_and_the_arm_swing() {
    // Ground contact, two effects on the whole walk:
    // - it ends in a stride with the left thigh 17° back, held still near the image plane:
    //   foreshortening and smoothness cannot tell its sign, the floor can (the wrong sign lifts
    //   the left foot ~6 cm);
    // - the steps it sees switch on the counter-swing (an arm swings against its own leg),
    //   which puts the right upper arm on its side (4 / 12 / 12 / 12 wrong frames off, 4 / 0 /
    //   0 / 0 on).
    // Measured over these seeds: sign 82.8–91.9 % off, 95.1–98.3 % on. Without the markers'
    // sizes, which decide most of the same signs on their own (with them: 98.5 → 99.3 %).
    let Some(scene) = common::scene("walk", "full12", None) else {
        return;
    };
    let arm = scene
        .set
        .limbs
        .iter()
        .position(|l| {
            scene.set.markers[l.parent].name == "r_shoulder"
                && scene.set.markers[l.child].name == "r_elbow"
        })
        .expect("right upper arm");
    let from = common::init_frames(&scene);
    let mut on_signs = Vec::new();
    for seed in [1, 2, 3, 7] {
        let tracks = common::tracks(&scene, 0.2, seed);
        let lengths = common::init_lengths(&tracks, &scene.set);
        let mut cfg = common::config(&scene);
        cfg.size_cue = false;
        let mut m = [true, false].map(|floor| {
            cfg.floor_contact = floor;
            let sol = solve(&tracks, &scene.set, &lengths, &cfg).expect("solve");
            (
                common::evaluate(&scene, &sol, from),
                wrong_signs(&scene, &sol, arm, from),
            )
        });
        let [(on, arm_on), (off, arm_off)] = std::mem::take(&mut m);
        eprintln!(
            "seed {seed}: on {on:?}, right upper arm wrong {arm_on}\n        off {off:?}, {arm_off}"
        );
        assert!(
            on.sign_ok > off.sign_ok + 0.02,
            "seed {seed}: {on:?} vs {off:?}"
        );
        assert!(
            on.depth_mae < off.depth_mae,
            "seed {seed}: {on:?} vs {off:?}"
        );
        assert!(
            arm_on <= 4,
            "seed {seed}: right upper arm wrong in {arm_on} frames"
        );
        on_signs.push(on.sign_ok);
    }
    let mean = on_signs.iter().sum::<f64>() / on_signs.len() as f64;
    assert!(mean >= 0.92, "mean sign with the floor {mean}");
}

/// Frames from `from` on where marker-set limb `limb` has |true depth angle| > 15° and the
/// solution's depth sign differs.
fn wrong_signs(
    scene: &common::Scene,
    sol: &monocap_solve::Solution,
    limb: usize,
    from: usize,
) -> usize {
    let n = scene.set.limbs.len();
    (from..scene.truth.len())
        .filter(|&t| {
            let l = &scene.set.limbs[limb];
            let truth = scene.truth[t][l.child].cam - scene.truth[t][l.parent].cam;
            let d = monocap_core::angles::depth_deg(truth);
            d.abs() > 15.0 && d.signum() != sol.angles[t * n + limb].depth_deg.signum()
        })
        .count()
}

/// Per solution, the limb-frames (after the init pose) of the set's limb `parent` → `child`
/// whose depth sign is right, and how many limb-frames have a sign to get right (true depth
/// angle over 15°).
fn signs_right(
    scene: &common::Scene,
    sols: &[monocap_solve::Solution],
    parent: &str,
    child: &str,
) -> (Vec<usize>, usize) {
    let from = common::init_frames(scene);
    let (p, c) = (scene.set.find(parent), scene.set.find(child));
    let limb = scene
        .set
        .limbs
        .iter()
        .position(|l| Some(l.parent) == p && Some(l.child) == c)
        .expect("the set has the limb");
    let l = &scene.set.limbs[limb];
    let frames = (from..scene.truth.len())
        .filter(|&t| {
            let v = scene.truth[t][l.child].cam - scene.truth[t][l.parent].cam;
            monocap_core::angles::depth_deg(v).abs() > 15.0
        })
        .count();
    let right = sols
        .iter()
        .map(|s| frames - wrong_signs(scene, s, limb, from))
        .collect();
    (right, frames)
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_floor_and_the_lean_from_motion_are_left_out_of_orthographic_solves() {
    // Parallel rays: a sign moves a foot in depth only, so the floor cannot tell the signs
    // apart; before it was left out, its cost broke ties at random (seed 1: sign 83.5 → 80.0 %).
    let Some(scene) = common::scene("walk", "full12", None) else {
        return;
    };
    let tracks = common::tracks(&scene, 0.2, 1);
    let lengths = common::init_lengths(&tracks, &scene.set);
    let mut cfg = common::config(&scene);
    cfg.fov_deg = None;
    let [on, off] = [true, false].map(|floor| {
        cfg.floor_contact = floor;
        solve(&tracks, &scene.set, &lengths, &cfg).expect("solve")
    });
    let differ = on
        .signs
        .iter()
        .zip(&off.signs)
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differ, 0, "{differ} frames' signs differ with the floor on");
    // Nor the lean from motion: the orthographic root depth is a scale, not a distance, and
    // its "acceleration" once put the shoulders metres off (MPJPE 15 m).
    let m = common::evaluate(&scene, &on, common::init_frames(&scene));
    assert!(
        m.mpjpe_mm < 200.0,
        "orthographic walk MPJPE {} mm",
        m.mpjpe_mm
    );
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn hop_root_depth_follows_the_thighs() {
    // The hop leans and stretches the torso: with the torso bounding the root depth the root
    // came out ~8 % too near and every limb looked foreshortened (this 2 s scene: depth MAE
    // 16.1°, direction median 15.4°, MPJPE 174 mm); with the thighs' exact bound 5.9°, 3.4°,
    // 92 mm.
    let Some(r) = run("hop", "full12", false) else {
        return;
    };
    let m = &r.metrics;
    eprintln!("hop {m:?}");
    assert!(m.depth_mae < 10.0, "{m:?}");
    assert!(m.dir_median < 6.0, "{m:?}");
    assert!(m.mpjpe_mm < 130.0, "{m:?}");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_hops_root_turns_its_corners_at_take_off_and_landing() {
    // A two-footed jump stands, flies at ~1.4 m/s and stands again: the smooth root curve
    // rounded those corners, 5–6 % near in the crouch before each take-off, where the sign
    // solve then mirrored a thigh (MPJPE over seeds 1, 2, 3: 60.9 mm). Around the flights the
    // curve may now turn corners: 33.0 mm.
    let Some((scene, sols)) = solve_seeds("hop", &[1, 2, 3]) else {
        return;
    };
    let m = metrics_of(&scene, &sols);
    let (mpjpe, sign) = (mean_of(&m, |x| x.mpjpe_mm), mean_of(&m, |x| x.sign_ok));
    eprintln!("hop: MPJPE {mpjpe:.1} mm, sign {:.1} %", 100.0 * sign);
    assert!(mpjpe < 45.0, "hop MPJPE {mpjpe:.1} mm");
    assert!(sign > 0.93, "hop sign {:.1} %", 100.0 * sign);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn all_signs_near_fails_the_sign_test() {
    let (Some(good), Some(bad)) = (run("walk", "full12", false), run("walk", "full12", true))
    else {
        return;
    };
    // The same threshold the real solver passes above must fail here.
    assert!(bad.metrics.sign_ok < 0.75, "{:?}", bad.metrics);
    assert!(
        bad.metrics.sign_ok + 0.15 < good.metrics.sign_ok,
        "{:?} vs {:?}",
        bad.metrics,
        good.metrics
    );
    assert!(
        bad.metrics.dir_p90 > good.metrics.dir_p90,
        "{:?}",
        bad.metrics
    );
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn arms_and_upper7_against_ground_truth() {
    for (scene, set) in [("arms", "full12"), ("walk", "upper7")] {
        let Some(r) = run(scene, set, false) else {
            return;
        };
        let m = &r.metrics;
        assert!(m.in_plane_mae < 1.0, "{scene}/{set} {m:?}");
        assert!(m.depth_mae < 20.0, "{scene}/{set} {m:?}");
        assert!(m.dir_median < 10.0, "{scene}/{set} {m:?}");
        assert!(m.mpjpe_mm < 150.0, "{scene}/{set} {m:?}");
    }
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn flip_changes_the_run_and_flipping_back_restores_it() {
    let Some(r) = run("walk", "full12", false) else {
        return;
    };
    let sol = &r.solution;
    let n = sol.signs.len();
    // Flip the left thigh (limb 4) over a stretch where its true depth is large.
    let limb = 4;
    let (a, b) = (n / 2, n / 2 + 8);
    let flipped = sol.flip(limb, a, b).expect("flip");
    for t in a..=b {
        assert_eq!(flipped.signs[t][limb], -sol.signs[t][limb], "frame {t}");
    }
    // Ground truth judges it: the thigh's direction error grows inside the flipped range.
    let err = |s: &monocap_solve::Solution, t: usize| {
        let l = r.scene.set.limbs[limb];
        let v = s.joints_cam[t][l.child] - s.joints_cam[t][l.parent];
        let g = r.scene.truth[t][l.child].cam - r.scene.truth[t][l.parent].cam;
        v.angle_between(g).to_degrees()
    };
    let before: f64 = (a..=b).map(|t| err(sol, t)).sum();
    let after: f64 = (a..=b).map(|t| err(&flipped, t)).sum();
    assert!(after > before, "{after} vs {before}");
    // Frames far from the flip keep their solution.
    assert_eq!(flipped.signs[5], sol.signs[5]);
    // Flipping the same frames again brings the original signs back.
    let back = flipped.flip(limb, a, b).expect("flip back");
    for t in a..=b {
        assert_eq!(back.signs[t][limb], sol.signs[t][limb], "frame {t}");
    }
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn forced_signs_that_change_mid_swing_leave_the_other_limbs_alone() {
    // A person may force any frames, not only where the solve itself may switch a sign (near
    // the image plane). The sign solve allowed switches only there, so two forced stretches of
    // opposite signs meeting mid-swing left the limbs' group no path at all and every limb of
    // it came out "toward" (the occlusion walk with a forearm forced to the truth's signs in
    // every frame: 270–375 mm on two of sixteen seeds). Here a forearm more than 30° out of
    // the image plane is forced its own sign over the first half of that stretch and the other
    // over the second.
    let Some((_, sols)) = solve_seeds("occlusion", &[1]) else {
        return;
    };
    let sol = &sols[0];
    let n = sol.signs.len();
    let depth = |t: usize, l: usize| {
        let limb = sol.limbs[l].set_limb?;
        sol.angles
            .iter()
            .find(|x| x.frame == t && x.limb == limb)
            .map(|x| x.depth_deg)
    };
    // The longest such stretch of a forearm (nothing hangs from it).
    let mut best: Option<(usize, usize, usize)> = None;
    for l in (0..sol.limbs.len()).filter(|&l| sol.limbs[l].name.ends_with("_hand")) {
        let mut t = 0;
        while t < n {
            if depth(t, l).is_some_and(|d| d.abs() > 30.0) {
                let s = t;
                while t < n && depth(t, l).is_some_and(|d| d.abs() > 30.0) {
                    t += 1;
                }
                if best.is_none_or(|(_, a, b)| t - s > b - a + 1) {
                    best = Some((l, s, t - 1));
                }
            }
            t += 1;
        }
    }
    let (limb, a, b) = best.expect("a forearm out of the plane");
    assert!(b - a >= 6, "stretch {a}..={b}");
    let mid = (a + b) / 2;
    let own = sol.signs[mid][limb];
    let forced = vec![
        monocap_solve::ForcedSign {
            limb,
            first_frame: a,
            last_frame: mid,
            sign: own,
        },
        monocap_solve::ForcedSign {
            limb,
            first_frame: mid + 1,
            last_frame: b,
            sign: -own,
        },
    ];
    let fixed = sol.with_forced_signs(forced).expect("solve");
    for t in a..=b {
        let want = if t <= mid { own } else { -own };
        assert_eq!(fixed.signs[t][limb], want, "frame {t}");
    }
    for l in (0..sol.limbs.len()).filter(|&l| l != limb) {
        let same = (0..n)
            .filter(|&t| fixed.signs[t][l] == sol.signs[t][l])
            .count();
        assert!(
            same * 10 >= n * 9,
            "{}: {same} of {n} frames keep their sign with {} forced over {a}..={mid}, {}..={b}",
            sol.limbs[l].name,
            sol.limbs[limb].name,
            mid + 1
        );
    }
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn a_listed_runs_flip_lines_flip_it_as_solution_flip_does() {
    // The three-quarter walk lists doubtful sign runs; the lines a person pastes into a
    // sign-fixes file (`monocap capture --signs`) must do what a flip does.
    let Some((_, sols)) = solve_seeds("occlusion", &[1]) else {
        return;
    };
    let sol = &sols[0];
    let run = sol
        .low_confidence_runs
        .iter()
        .find(|r| r.reason == monocap_solve::RunReason::Sign && r.last_frame > r.first_frame)
        .expect("a sign run of more than one frame");
    let lines = signfix::flip_lines(sol, run.limb, run.first_frame, run.last_frame);
    assert!(!lines.is_empty());
    let file = format!("{}\n{}\n", signfix::SIGNS_HEADER, lines.join("\n"));
    let fixes = signfix::parse_sign_fixes(&file, "signs.csv").expect("parse");
    assert!(fixes.iter().all(|f| f.limb == run.name), "{lines:?}");
    let forced = signfix::forced_signs(&fixes, sol, "signs.csv").expect("resolve");
    let fixed = sol.with_forced_signs(forced).expect("solve");
    let flipped = sol
        .flip(run.limb, run.first_frame, run.last_frame)
        .expect("flip");
    for t in run.first_frame..=run.last_frame {
        assert_eq!(
            fixed.signs[t][run.limb], -sol.signs[t][run.limb],
            "frame {t}"
        );
    }
    assert_eq!(fixed.signs, flipped.signs);
    // Across a change of sign the lines are one per stretch, each turning its own.
    let (limb, t) = (0..sol.limbs.len())
        .flat_map(|l| (5..sol.signs.len() - 5).map(move |t| (l, t)))
        .find(|&(l, t)| sol.signs[t][l] != sol.signs[t + 1][l])
        .expect("a sign change");
    let lines = signfix::flip_lines(sol, limb, t - 3, t + 3);
    let changes = (t - 3..t + 3)
        .filter(|&f| sol.signs[f][limb] != sol.signs[f + 1][limb])
        .count();
    assert!(changes >= 1);
    assert_eq!(lines.len(), changes + 1, "{lines:?}");
    let fixes = signfix::parse_sign_fixes(&lines.join("\n"), "x").unwrap();
    let fixed = sol
        .with_forced_signs(signfix::forced_signs(&fixes, sol, "x").unwrap())
        .unwrap();
    for f in t - 3..=t + 3 {
        assert_eq!(fixed.signs[f][limb], -sol.signs[f][limb], "frame {f}");
    }
    // A limb the take does not have is named, with the ones it has.
    let bad = signfix::parse_sign_fixes("l_hand-r_hand,1,2,away", "s.csv").unwrap();
    let e = signfix::forced_signs(&bad, sol, "s.csv")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("s.csv:1:") && e.contains("r_elbow-r_hand"),
        "{e}"
    );
    let late = signfix::parse_sign_fixes("r_elbow-r_hand,1,999,away", "s.csv").unwrap();
    let e = signfix::forced_signs(&late, sol, "s.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("last frame"), "{e}");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn smoothing_is_measured_not_assumed() {
    // At 0.5 px noise the optional low-pass must not make the in-plane angle worse.
    let Some(scene) = common::scene("walk", "full12", Some(SECONDS)) else {
        return;
    };
    let tracks = common::tracks(&scene, 0.5, 3);
    let lengths = common::init_lengths(&tracks, &scene.set);
    let mut cfg = common::config(&scene);
    cfg.smoothing = Smoothing::Butterworth {
        cutoff_hz: monocap_solve::DEFAULT_CUTOFF_HZ,
    };
    let on = solve(&tracks, &scene.set, &lengths, &cfg).expect("solve");
    cfg.smoothing = Smoothing::Off;
    let off = solve(&tracks, &scene.set, &lengths, &cfg).expect("solve");
    let from = common::init_frames(&scene);
    let (m_on, m_off) = (
        common::evaluate(&scene, &on, from),
        common::evaluate(&scene, &off, from),
    );
    eprintln!("smoothing on {m_on:?}\nsmoothing off {m_off:?}");
    assert!(
        m_on.in_plane_mae <= m_off.in_plane_mae,
        "{m_on:?} {m_off:?}"
    );
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_shoulders_stand_over_the_hips() {
    // A hip-to-shoulder limb of fixed length put the shoulders 5–10 cm off in depth (the torso
    // is not rigid, and it is near the image plane, where foreshortening says nothing); with
    // the shoulders' centre at the hips' depth unless the spine clearly leans, the two walks'
    // MPJPE over seeds 2, 3, 7 was 47 mm on average (57–63 mm before); with the lean the hips'
    // motion predicts there (into the acceleration, forward while stepping), 43 mm.
    let mut all = Vec::new();
    for name in ["walk", "walk2"] {
        let Some(scene) = common::scene(name, "full12", None) else {
            return;
        };
        for seed in [2, 3, 7] {
            let tracks = common::tracks(&scene, 0.2, seed);
            let lengths = common::init_lengths(&tracks, &scene.set);
            let sol = solve(&tracks, &scene.set, &lengths, &common::config(&scene)).expect("solve");
            let m = common::evaluate(&scene, &sol, common::init_frames(&scene));
            eprintln!("{name} seed {seed}: {m:?}");
            all.push(m.mpjpe_mm);
        }
    }
    let mean = all.iter().sum::<f64>() / all.len() as f64;
    assert!(mean < 45.0, "mean MPJPE {mean} mm over {all:?}");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_right_thigh_swings_through_the_plane_at_push_off() {
    // At push-off (frames ~61–67) the walk's right thigh swings through the image plane to 15°
    // behind it and back in six frames. A fixed 4 Hz low-pass of its squared depth fraction
    // filled that dip, so the thigh turned back 15° short of the plane and the right foot was
    // 65–68 mm off over the take on every noise seed; the adaptive low-pass keeps the dip
    // (seeds 2, 3, 7: 44 / 42 / 22 mm).
    let Some(scene) = common::scene("walk", "full12", None) else {
        return;
    };
    let (lh, rh, foot) = (
        scene.set.find("l_hip").unwrap(),
        scene.set.find("r_hip").unwrap(),
        scene.set.find("r_foot").unwrap(),
    );
    let from = common::init_frames(&scene);
    let mut errors = Vec::new();
    for seed in [2, 3, 7] {
        let tracks = common::tracks(&scene, 0.2, seed);
        let lengths = common::init_lengths(&tracks, &scene.set);
        let sol = solve(&tracks, &scene.set, &lengths, &common::config(&scene)).expect("solve");
        let mut sum = 0.0;
        for t in from..scene.truth.len() {
            let (s, g) = (&sol.joints_cam[t], &scene.truth[t]);
            let solved = s[foot] - 0.5 * (s[lh] + s[rh]);
            let truth = g[foot].cam - 0.5 * (g[lh].cam + g[rh].cam);
            sum += (solved - truth).length();
        }
        errors.push(1000.0 * sum / (scene.truth.len() - from) as f64);
    }
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    assert!(mean < 50.0, "right foot {mean:.1} mm over {errors:?}");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn a_set_with_hips_and_shoulders_but_no_feet_solves() {
    // Hips and shoulders give the upright torso and its lean; without foot markers there are
    // no feet to take steps, and the step gate once came back empty and panicked the solve.
    let Some(scene) = common::scene("walk", "full12", Some(1.5)) else {
        return;
    };
    let mut tracks = common::tracks(&scene, 0.2, 7);
    let lengths = common::init_lengths(&tracks, &scene.set);
    let mut set = scene.set.clone();
    for m in set.markers.iter_mut() {
        if let Some(side) = m.name.strip_suffix("_foot") {
            m.name = format!("{side}_heel");
        }
    }
    tracks.markers = set.markers.iter().map(|m| m.name.clone()).collect();
    let sol = solve(&tracks, &set, &lengths, &common::config(&scene)).expect("solve");
    assert!(
        sol.joints_cam.iter().flatten().all(|p| p.is_finite()),
        "non-finite joints"
    );
    let m = common::evaluate(&scene, &sol, common::init_frames(&scene));
    assert!(m.mpjpe_mm < 150.0, "MPJPE {} mm without feet", m.mpjpe_mm);
}

/// Solves scene `name` (full12, the whole scene) with 0.2 px of noise for each seed.
fn solve_seeds(name: &str, seeds: &[u64]) -> Option<(common::Scene, Vec<monocap_solve::Solution>)> {
    solve_seeds_with(name, seeds, |_| {})
}

/// Each solution's metrics against the scene's truth, after its init frames.
fn metrics_of(scene: &common::Scene, sols: &[monocap_solve::Solution]) -> Vec<common::Metrics> {
    let from = common::init_frames(scene);
    sols.iter()
        .map(|s| common::evaluate(scene, s, from))
        .collect()
}

/// The mean of one metric over `m`.
fn mean_of(m: &[common::Metrics], f: impl Fn(&common::Metrics) -> f64) -> f64 {
    m.iter().map(f).sum::<f64>() / m.len() as f64
}

/// [`solve_seeds`] with the scene's config changed by `tweak`.
fn solve_seeds_with(
    name: &str,
    seeds: &[u64],
    tweak: impl Fn(&mut monocap_solve::SolveConfig),
) -> Option<(common::Scene, Vec<monocap_solve::Solution>)> {
    let scene = common::scene(name, "full12", None)?;
    let sols = seeds
        .iter()
        .map(|&seed| {
            let tracks = common::tracks(&scene, 0.2, seed);
            let lengths = common::init_lengths(&tracks, &scene.set);
            let mut cfg = common::config(&scene);
            tweak(&mut cfg);
            solve(&tracks, &scene.set, &lengths, &cfg).expect("solve")
        })
        .collect();
    Some((scene, sols))
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_t_pose_reads_in_the_image_plane() {
    // The lengths are measured in the init frame, so there the root depth is the one that makes
    // them hold exactly. The envelope of the thighs' noisy depth bounds sat 1.5 % nearer (walk,
    // hop), which read every limb of the standing T-pose foreshortened: a mean |depth angle| of
    // 4.4° / 3.4° (seeds 2, 3, 7), 3.3° / 2.8° with the root scaled to meet it there.
    let mut means = Vec::new();
    for name in ["walk", "hop"] {
        let Some((scene, sols)) = solve_seeds(name, &[2, 3, 7]) else {
            return;
        };
        let c = scene.renderer.config();
        let still = (c.init_s * c.fps).round() as usize;
        let (sum, count) = sols
            .iter()
            .flat_map(|s| s.angles.iter().filter(|a| a.frame < still))
            .fold((0.0, 0), |(s, n), a| (s + a.depth_deg.abs(), n + 1));
        means.push(sum / f64::from(count));
    }
    let mean = means.iter().sum::<f64>() / means.len() as f64;
    assert!(
        mean < 3.5,
        "T-pose mean |depth angle| {mean:.2}° ({means:?})"
    );
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_shoulders_centre_is_placed_where_the_lean_puts_it() {
    // The left shoulder was placed with the previous pass's twist and the right one hung from
    // it by the shoulder line: a shoulder placed nearer sees the line shorter, reads more
    // twist, and is placed nearer still, so the shoulders' centre drifted off the spine's lean
    // (walk2's centre 39.5 mm off in depth over seeds 2, 3, 7). Both shoulders placed about the
    // centre at once: 27.6 mm.
    let Some((scene, sols)) = solve_seeds("walk2", &[2, 3, 7]) else {
        return;
    };
    let f = |n: &str| scene.set.find(n).unwrap();
    let (ls, rs, lh, rh) = (f("l_shoulder"), f("r_shoulder"), f("l_hip"), f("r_hip"));
    let lean = |p: &[monocap_core::glam::DVec3]| 0.5 * ((p[ls] + p[rs]).z - (p[lh] + p[rh]).z);
    let from = common::init_frames(&scene);
    let mut errors = Vec::new();
    for sol in &sols {
        for t in from..scene.truth.len() {
            let truth: Vec<_> = scene.truth[t].iter().map(|x| x.cam).collect();
            errors.push((lean(&sol.joints_cam[t]) - lean(&truth)).abs());
        }
    }
    let mean_mm = 1000.0 * errors.iter().sum::<f64>() / errors.len() as f64;
    assert!(
        mean_mm < 34.0,
        "shoulders' centre {mean_mm:.1} mm off in depth"
    );
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn lowered_arms_bend_their_hands_forward_not_behind() {
    // The arms scene bends the elbows forward while the arms swing ±40° in depth and rise and
    // fall ±55° about the horizontal. The prior that a hand cannot bend behind the arm held
    // only for arms hanging within 50° of down; up to 10° above horizontal (the humerus turns
    // at most ~90° outward), the forearms' signs over seeds 2, 3, 7 went from 69.6 % to 86.1 %
    // right.
    let Some((scene, sols)) = solve_seeds("arms", &[2, 3, 7]) else {
        return;
    };
    let from = common::init_frames(&scene);
    let (mut right, mut all) = (0, 0);
    for sol in &sols {
        for name in ["l", "r"] {
            let (e, h) = (
                scene.set.find(&format!("{name}_elbow")).unwrap(),
                scene.set.find(&format!("{name}_hand")).unwrap(),
            );
            for t in from..scene.truth.len() {
                let g = scene.truth[t][h].cam - scene.truth[t][e].cam;
                let s = sol.joints_cam[t][h] - sol.joints_cam[t][e];
                let (gd, sd) = (
                    monocap_core::angles::depth_deg(g),
                    monocap_core::angles::depth_deg(s),
                );
                if gd.abs() > 15.0 {
                    all += 1;
                    right += usize::from(gd.signum() == sd.signum());
                }
            }
        }
    }
    let share = right as f64 / all as f64;
    eprintln!("forearm signs {:.1} % right of {all}", 100.0 * share);
    assert!(share > 0.78, "forearm signs {:.1} % right", 100.0 * share);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_far_arm_of_a_three_quarter_walk_stays_out_of_the_chest() {
    // In the occlusion scene's three-quarter view the far arm was solved pointing toward the
    // body's midline, behind or through the chest, on most noise seeds (right upper arm signs
    // 5 and 9 of 57 right on seeds 1 and 2; MPJPE 87.5 mm over seeds 1, 2, 3). An upper arm
    // may point toward the midline only as far as it also points forward (ARM_ADDUCTION_DEG):
    // 64.9 mm.
    let Some((scene, sols)) = solve_seeds("occlusion", &[1, 2, 3]) else {
        return;
    };
    let m = metrics_of(&scene, &sols);
    let mpjpe: Vec<f64> = m.iter().map(|x| x.mpjpe_mm).collect();
    let mean = mean_of(&m, |x| x.mpjpe_mm);
    eprintln!("occlusion MPJPE {mpjpe:?}");
    assert!(mean < 70.0, "occlusion MPJPE {mean:.1} mm ({mpjpe:?})");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_joint_refinement_lowers_the_walks_and_hops_errors() {
    // Limb by limb, each child hangs from its parent's error and the root follows the thighs'
    // bounds alone; refined jointly (lengths, smooth paths, standing feet that stay put), the
    // walk's MPJPE over seeds 1, 2, 3 went from 38.6 to 32.7 mm and the hop's from 64.0 to
    // 60.9 mm, and the feet standing in the truth moved 6.3 → 2.5 mm a frame (hop: 19.2 →
    // 14.7, where a thigh's wrong sign moves its standing foot).
    for (name, gain, still) in [("walk", 3.0, 0.6), ("hop", 1.5, 0.9)] {
        let (Some((scene, on)), Some((_, off))) = (
            solve_seeds(name, &[1, 2, 3]),
            solve_seeds_with(name, &[1, 2, 3], |c| c.refine = false),
        ) else {
            return;
        };
        let from = common::init_frames(&scene);
        let mean =
            |sols: &[monocap_solve::Solution]| mean_of(&metrics_of(&scene, sols), |x| x.mpjpe_mm);
        let (a, b) = (mean(&on), mean(&off));
        eprintln!("{name}: MPJPE refined {a:.1} mm, limb by limb {b:.1} mm");
        assert!(
            a < b - gain,
            "{name}: refined {a:.1} mm, limb by limb {b:.1} mm"
        );
        // Feet that stand still in the truth (under 5 cm/s) move less from frame to frame.
        let feet = [
            scene.set.find("l_foot").unwrap(),
            scene.set.find("r_foot").unwrap(),
        ];
        let fps = scene.renderer.config().fps;
        let step = |sols: &[monocap_solve::Solution]| {
            let (mut sum, mut count) = (0.0, 0usize);
            for s in sols {
                for t in from..scene.truth.len() - 1 {
                    for &f in &feet {
                        let truth = (scene.truth[t + 1][f].cam - scene.truth[t][f].cam).length();
                        if truth * fps < 0.05 {
                            sum += (s.joints_cam[t + 1][f] - s.joints_cam[t][f]).length();
                            count += 1;
                        }
                    }
                }
            }
            1000.0 * sum / count.max(1) as f64
        };
        let (a, b) = (step(&on), step(&off));
        eprintln!("{name}: standing feet move {a:.1} mm a frame refined, {b:.1} mm limb by limb");
        assert!(
            a < still * b,
            "{name}: standing feet {a:.1} vs {b:.1} mm a frame"
        );
    }
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_markers_sizes_tell_the_arms_from_their_mirror_images() {
    // The arms scene swings the forearms through the image plane, and a forearm's motion and
    // its mirror image across the plane are equally smooth: without the sizes the sign solve
    // mirrors whole swings (seeds 1–3: MPJPE 27–103 mm, with them 13–18). A marker that is
    // nearer looks bigger.
    let Some((scene, on)) = solve_seeds_with("arms", &[1, 2, 3], |_| {}) else {
        return;
    };
    let (_, off) = solve_seeds_with("arms", &[1, 2, 3], |c| c.size_cue = false).expect("scene");
    let (on, off) = (metrics_of(&scene, &on), metrics_of(&scene, &off));
    let mpjpe = |m: &[common::Metrics]| mean_of(m, |x| x.mpjpe_mm);
    eprintln!("sizes on {on:?}\nsizes off {off:?}");
    assert!(mpjpe(&on) < 25.0, "with sizes {:.1} mm", mpjpe(&on));
    assert!(mean_of(&on, |x| x.sign_ok) > 0.97, "{on:?}");
    assert!(
        mpjpe(&off) > mpjpe(&on) + 20.0,
        "without sizes {:.1} mm",
        mpjpe(&off)
    );

    // Radii that do not follow the depth (an LED's glow: each marker's frame-0 size, with the
    // same 0.2 px of noise as the real radii) fail the solve's own test of the cue and change
    // nothing.
    let mut tracks = common::tracks(&scene, 0.2, 1);
    let first: Vec<Option<f64>> = common::tracks(&scene, 0.0, 1).frames[0]
        .iter()
        .map(|p| p.radius_px)
        .collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let normal = rand_distr::Normal::new(0.0, 0.2).expect("normal");
    for f in tracks.frames.iter_mut() {
        for (p, r0) in f.iter_mut().zip(&first) {
            p.radius_px = r0.map(|r| r + normal.sample(&mut rng));
        }
    }
    let lengths = common::init_lengths(&tracks, &scene.set);
    let mut cfg = common::config(&scene);
    let led = solve(&tracks, &scene.set, &lengths, &cfg).expect("solve");
    cfg.size_cue = false;
    let none = solve(&tracks, &scene.set, &lengths, &cfg).expect("solve");
    assert_eq!(led.joints_cam, none.joints_cam);

    // Through the real tracker, whose radii come from the blobs' widths.
    let [on, off] = tracked_with_and_without_sizes(&scene);
    eprintln!("tracked: on {on:?}\n         off {off:?}");
    assert!(on.mpjpe_mm < 20.0 && on.sign_ok > 0.97, "{on:?}");
    assert!(off.mpjpe_mm > on.mpjpe_mm + 20.0, "{off:?}");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn through_the_tracker_the_sizes_lower_the_walks_and_the_hops_errors() {
    // The tracker's radii (intensity-weighted widths of round blobs of one marker) pass the
    // solve's own test of the cue on these scenes too. Measured without → with the cue: walk
    // 32.1 → 26.1 mm, walk2 52.4 → 24.1, hop 30.7 → 29.0 (before the thighs' crossing at
    // the bisector, twelfth sitting: 32.6 → 26.6, 33.4 → 24.0, 51.6 → 29.1).
    for name in ["walk", "walk2", "hop"] {
        let Some(scene) = common::scene(name, "full12", None) else {
            return;
        };
        let [on, off] = tracked_with_and_without_sizes(&scene);
        eprintln!("{name}: on {on:?}\n      off {off:?}");
        assert!(on.mpjpe_mm < 33.0, "{name}: {on:?}");
        assert!(
            on.mpjpe_mm < off.mpjpe_mm - 1.0,
            "{name}: {on:?} vs {off:?}"
        );
        assert!(on.sign_ok > 0.98, "{name}: {on:?}");
    }
}

/// The scene through the real tracker, solved with the size cue and without it.
fn tracked_with_and_without_sizes(scene: &common::Scene) -> [common::Metrics; 2] {
    let (tracks, lengths) = common::tracked(scene);
    let mut cfg = common::config(scene);
    [true, false].map(|cue| {
        cfg.size_cue = cue;
        let sol = solve(&tracks, &scene.set, &lengths, &cfg).expect("solve");
        common::evaluate(scene, &sol, common::init_frames(scene))
    })
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn a_dash_across_the_image_is_not_pulled_toward_the_camera() {
    // The `fast` scene dashes 1 m left, 2 m right and back in 0.12 s each (≈280 px a frame).
    // The joint refinement held each marker's 3-D acceleration to 10 m/s²; the image fixes the
    // lateral path at any depth, and the lateral acceleration shrinks with the depth, so the
    // refinement brought the actor up to 37 % nearer during each dash (MPJPE over seeds 1, 2,
    // 3: 103.5 mm; 14 mm without the refinement). Held in depth only: 13.6 mm.
    let Some((scene, sols)) = solve_seeds("fast", &[1, 2, 3]) else {
        return;
    };
    let m = metrics_of(&scene, &sols);
    let mean = mean_of(&m, |x| x.mpjpe_mm);
    eprintln!(
        "fast MPJPE {:?}",
        m.iter().map(|x| x.mpjpe_mm).collect::<Vec<_>>()
    );
    assert!(mean < 30.0, "fast MPJPE {mean:.1} mm");
    // The root stays at its depth through the dashes.
    let from = common::init_frames(&scene);
    let set = &scene.set;
    let (l, r) = (set.find("l_hip").unwrap(), set.find("r_hip").unwrap());
    for sol in &sols {
        for t in from..scene.truth.len() {
            let solved = 0.5 * (sol.joints_cam[t][l].z + sol.joints_cam[t][r].z);
            let truth = 0.5 * (scene.truth[t][l].cam.z + scene.truth[t][r].cam.z);
            assert!(
                (solved / truth - 1.0).abs() < 0.1,
                "frame {t}: root depth {:.2} m, truly {:.2}",
                -solved,
                -truth
            );
        }
    }
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_walking_shoulders_lean_where_the_actor_faces() {
    // The spine leans forward while walking. Sided by the hips' travel in depth, the lean
    // followed the root's depth, the least sure thing the solve has: the three-quarter
    // occlusion walk's root drifts far over its last frames, read as walking away, and the
    // shoulders were put behind the truth (their depth offset from the hips' centre, mean over
    // the frames and seeds 1, 2, 3: 44 mm behind). Sided by where the hip line faces: 28 mm.
    let Some((scene, sols)) = solve_seeds("occlusion", &[1, 2, 3]) else {
        return;
    };
    let set = &scene.set;
    let id = |n: &str| set.find(n).expect("marker");
    let offset = |p: &dyn Fn(usize) -> monocap_core::glam::DVec3| {
        let hips = 0.5 * (p(id("l_hip")) + p(id("r_hip")));
        let shoulders = 0.5 * (p(id("l_shoulder")) + p(id("r_shoulder")));
        shoulders.z - hips.z
    };
    let from = common::init_frames(&scene);
    let (mut sum, mut n) = (0.0, 0.0);
    for sol in &sols {
        for t in from..scene.truth.len() {
            let truth = offset(&|m| scene.truth[t][m].cam);
            let solved = offset(&|m| sol.joints_cam[t][m]);
            sum += solved - truth;
            n += 1.0;
        }
    }
    let bias_mm = 1000.0 * sum / n;
    eprintln!("shoulders' depth offset from the hips: {bias_mm:+.1} mm against the truth");
    assert!(
        bias_mm.abs() < 35.0,
        "shoulders {bias_mm:+.1} mm off in depth"
    );
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_root_stays_put_where_the_actor_stands_off_axis() {
    // The three-quarter walk stops ~20° off the optical axis and stands: neither thigh is near
    // perpendicular to its ray, so the thighs' bounds on the root depth are loose, and the root
    // drifted far on them (last 15 frames, seeds 1–3: 1.056 / 1.066 / 1.058 × the true depth;
    // MPJPE 66.2 / 66.0 / 55.1 mm). The upper arms' bounds, with their slack, hold it: 1.020 /
    // 1.029 / 1.039, MPJPE 47.7 / 50.8 / 47.9 (40.6 mm over the three once the elbow's bend is
    // kept smooth, which sets the far forearm right). Over the stand itself the final
    // reconstruction trusts the arms' bounds more and holds the depth still
    // (STAND_ARM_SLACK_M): 1.002 / 1.016 / 1.015, MPJPE 37.5.
    let Some((scene, sols)) = solve_seeds("occlusion", &[1, 2, 3]) else {
        return;
    };
    let n = scene.truth.len();
    let set = &scene.set;
    let (l, r) = (set.find("l_hip").unwrap(), set.find("r_hip").unwrap());
    let ratios: Vec<f64> = sols
        .iter()
        .map(|sol| {
            (n - 15..n)
                .map(|t| {
                    (sol.joints_cam[t][l].z + sol.joints_cam[t][r].z)
                        / (scene.truth[t][l].cam.z + scene.truth[t][r].cam.z)
                })
                .sum::<f64>()
                / 15.0
        })
        .collect();
    let m = metrics_of(&scene, &sols);
    let mpjpe = mean_of(&m, |x| x.mpjpe_mm);
    eprintln!("standing root depth / truth {ratios:?}, MPJPE {mpjpe:.1} mm");
    assert!(
        ratios.iter().all(|r| (r - 1.0).abs() < 0.02),
        "root depth {ratios:.3?} × the truth"
    );
    assert!(mpjpe < 39.0, "MPJPE {mpjpe:.1} mm");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_far_forearm_keeps_its_elbow_a_hinge() {
    // The three-quarter walk's far (right) forearm: its mirror about the image plane switches
    // at the same crossings as the truth and costs a little less acceleration, and no prior
    // tells them apart, so the whole arm came out mirrored (seeds 1, 3, 4: 6, 16 and 4 of 35
    // limb-frames with the right sign). The elbow's bend (its hinge axis times the sine of the
    // flexion) moves smoothly only in the truth: 35, 35, 34 of 35 with its smoothness
    // (ELBOW_BEND_WEIGHT), MPJPE 47.5 → 36.6 mm.
    let Some((scene, sols)) = solve_seeds("occlusion", &[1, 3, 4]) else {
        return;
    };
    let (right, frames) = signs_right(&scene, &sols, "r_elbow", "r_hand");
    let m = metrics_of(&scene, &sols);
    let mpjpe = mean_of(&m, |x| x.mpjpe_mm);
    eprintln!("right forearm signs right {right:?} of {frames}, MPJPE {mpjpe:.1} mm");
    let share = right.iter().sum::<usize>() as f64 / (frames * right.len()) as f64;
    assert!(
        share >= 0.85,
        "right forearm signs {right:?} of {frames} each"
    );
    assert!(mpjpe < 42.0, "MPJPE {mpjpe:.1} mm");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn a_thigh_crossing_the_image_plane_is_not_turned_back() {
    // The three-quarter walk's far (right) thigh crosses the image plane; with the root 1 % off
    // its two candidates are ±8° apart there, so taking either at the crossing paid a kink a
    // turn-back short of the plane did not, and on seeds 8 and 15 the thigh came out mirrored
    // after it, unflagged (10 of 24 limb-frames with the right sign on each). With the
    // crossing frame at the candidates' bisector (`add_crossing_acceleration`): 24 of 24.
    let Some((scene, sols)) = solve_seeds("occlusion", &[8, 15]) else {
        return;
    };
    let (right, frames) = signs_right(&scene, &sols, "r_hip", "r_knee");
    eprintln!("right thigh signs right {right:?} of {frames}");
    assert!(frames >= 20, "{frames} signed frames");
    for r in &right {
        assert!(
            10 * r >= 9 * frames,
            "right thigh signs {right:?} of {frames} each"
        );
    }
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn upper7_root_depth_rests_among_the_torsos_bounds() {
    // Without thighs the root depth comes from the torso's midpoint bounds, which the spine's
    // stretch scatters to both sides of the truth; an envelope as asymmetric as the thighs'
    // (0.99) rested on their low excursions. Walk, seeds 1–6, MPJPE mm: at 0.99 85.2 / 89.5
    // / 77.1 / 121.9 / 95.5 / 104.0 (mean 95.5, depth MAE 7.2°); at 0.9
    // (MIDPOINT_ENVELOPE_ASYMMETRY) 63.5 / 97.1 / 62.7 / 109.5 / 63.8 / 82.9 (79.9, 6.25°).
    let Some(scene) = common::scene("walk", "upper7", None) else {
        return;
    };
    let from = common::init_frames(&scene);
    let m: Vec<common::Metrics> = (1..=6)
        .map(|seed| {
            let tracks = common::tracks(&scene, 0.2, seed);
            let lengths = common::init_lengths(&tracks, &scene.set);
            let sol = solve(&tracks, &scene.set, &lengths, &common::config(&scene)).expect("solve");
            common::evaluate(&scene, &sol, from)
        })
        .collect();
    let (mpjpe, depth) = (mean_of(&m, |x| x.mpjpe_mm), mean_of(&m, |x| x.depth_mae));
    eprintln!("upper7 walk: MPJPE {mpjpe:.1} mm, depth MAE {depth:.2}°");
    assert!(mpjpe < 88.0, "MPJPE {mpjpe:.1} mm");
    assert!(depth < 7.0, "depth MAE {depth:.2}°");
}

/// The three-quarter `occlusion` walk seen from a yaw of −50°, from 5 s: it ends in a still
/// stride (`examples/views`).
fn still_stride_from_minus_50() -> Option<common::Scene> {
    common::scene_with("occlusion", "full12", |c| {
        c.camera.yaw_deg = -50.0;
        c.start_s = 5.0;
    })
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn a_still_stride_keeps_its_thighs_where_the_floor_puts_the_feet() {
    // The three-quarter walk seen from −50°, from 5 s: it ends in a still stride 7 m away
    // with no limb near the image plane, so no depth bound is tight. The solve put the root
    // 35 cm far and flipped both thighs, which lifted one foot 10 cm above the other; a still
    // foot counted as standing only within 8 cm of the lowest, so the lifted one lost its
    // floor cost, the one cue against the mirror (seed 1: 134 mm, both thighs wrong over the
    // last 35 frames). A foot still for a stand's length now stands within 12 cm: 51.5 mm
    // (seed 2: 62.4), neither thigh wrong over the last 30 frames.
    let Some(scene) = still_stride_from_minus_50() else {
        return;
    };
    let thighs: Vec<usize> = ["l", "r"]
        .iter()
        .map(|s| {
            let (p, c) = (
                scene.set.find(&format!("{s}_hip")),
                scene.set.find(&format!("{s}_knee")),
            );
            scene
                .set
                .limbs
                .iter()
                .position(|l| Some(l.parent) == p && Some(l.child) == c)
                .unwrap()
        })
        .collect();
    let last = scene.truth.len() - 30;
    for seed in [1, 2] {
        let tracks = common::tracks(&scene, 0.2, seed);
        let lengths = common::init_lengths(&tracks, &scene.set);
        let sol = solve(&tracks, &scene.set, &lengths, &common::config(&scene)).expect("solve");
        let m = common::evaluate(&scene, &sol, common::init_frames(&scene));
        let wrong: Vec<usize> = thighs
            .iter()
            .map(|&k| wrong_signs(&scene, &sol, k, last))
            .collect();
        eprintln!(
            "seed {seed}: MPJPE {:.1} mm, thighs wrong in the last 30 frames {wrong:?}",
            m.mpjpe_mm
        );
        assert!(
            wrong.iter().all(|&w| w <= 3),
            "seed {seed}: thigh signs wrong {wrong:?}"
        );
        assert!(m.mpjpe_mm < 70.0, "seed {seed}: MPJPE {:.1} mm", m.mpjpe_mm);
    }
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn a_stand_solved_with_its_legs_mirrored_is_turned_on_a_second_look() {
    // The occlusion walk's closing stand from a yaw of −50° (examples/views), from the truth's
    // 2-D points on noise seed 3: first solved with both thighs mirrored in depth and the body
    // 35–50 cm too far, so the right shank looks up to 14 % longer than it can be (MPJPE
    // 125.1 mm); flipped on a second look, 48.4 mm.
    let Some(scene) = still_stride_from_minus_50() else {
        return;
    };
    let tracks = common::tracks(&scene, 0.2, 3);
    let lengths = common::init_lengths(&tracks, &scene.set);
    let from = common::init_frames(&scene);
    let mut seen = Vec::new();
    let sol = monocap_solve::solve_with_progress(
        &tracks,
        &scene.set,
        &lengths,
        &common::config(&scene),
        &mut |f| seen.push(f),
    )
    .expect("solve");
    let m = common::evaluate(&scene, &sol, from);
    assert!(m.mpjpe_mm < 70.0, "MPJPE {:.1} mm", m.mpjpe_mm);
    // The re-solves show as progress, rising to the end, not as a bar stuck at 100 %.
    let share = 1.0 - monocap_solve::second_look::PROGRESS_SHARE;
    assert!(seen.windows(2).all(|w| w[0] <= w[1]), "{seen:?}");
    assert!(seen.iter().any(|&f| f > share && f < 1.0), "{seen:?}");
    assert_eq!(seen.last(), Some(&1.0));
    let limb = |name: &str| sol.limbs.iter().position(|l| l.name == name).unwrap();
    let l_thigh = limb("l_hip-l_knee");
    let run = sol
        .low_confidence_runs
        .iter()
        .find(|r| r.reason == monocap_solve::RunReason::Flipped)
        .expect("a flipped run is listed for review");
    assert_eq!(run.limb, l_thigh, "{run:?}");
    // The left thigh points away from the camera through the stand, as the truth's does.
    let stand = run.first_frame.max(70)..=run.last_frame;
    let l = scene.set.limbs[l_thigh];
    for t in stand.clone() {
        let depth = |v: monocap_core::glam::DVec3| monocap_core::angles::depth_deg(v);
        let truth = depth(scene.truth[t][l.child].cam - scene.truth[t][l.parent].cam);
        let solved = depth(sol.joints_cam[t][l.child] - sol.joints_cam[t][l.parent]);
        assert!(
            truth < -15.0 && solved < -15.0,
            "frame {t}: {solved:.1}° vs {truth:.1}°"
        );
        assert!(sol.confidences[t][l_thigh] < monocap_solve::LOW_CONFIDENCE);
    }
    // Flipping the listed run takes the first reading back, and the second look leaves a
    // person's choice alone.
    let back = sol
        .flip(run.limb, run.first_frame, run.last_frame)
        .expect("flip");
    let mut first = common::config(&scene);
    first.second_look = false;
    let original = solve(&tracks, &scene.set, &lengths, &first).expect("solve");
    for t in stand {
        assert_eq!(
            back.signs[t][l_thigh], original.signs[t][l_thigh],
            "frame {t}"
        );
        assert_eq!(back.signs[t][l_thigh], -sol.signs[t][l_thigh], "frame {t}");
    }
    assert!(
        !back
            .low_confidence_runs
            .iter()
            .any(|r| r.reason == monocap_solve::RunReason::Flipped)
    );
    // A person's fix of an arm in the stretch says nothing about the legs: the second look
    // still turns them (it used to stand down for a fix of any limb there, and a reviewer's
    // flip of the hidden far forearm put the mirrored stand back: 56.3 → 137.3 mm).
    let fore = limb("r_elbow-r_hand");
    let arm = sol
        .flip(fore, run.first_frame, run.last_frame)
        .expect("flip");
    for t in run.first_frame.max(70)..=run.last_frame {
        assert_eq!(arm.signs[t][l_thigh], sol.signs[t][l_thigh], "frame {t}");
        assert_eq!(arm.signs[t][fore], -sol.signs[t][fore], "frame {t}");
    }
    assert!(
        arm.low_confidence_runs
            .iter()
            .any(|r| r.reason == monocap_solve::RunReason::Flipped && r.limb == l_thigh)
    );
}
