//! The solver's outputs: angles.csv / joints.csv layouts, the skeleton placed by the core's
//! `cmu` rig map (so the synth renderer can re-render the solved motion), BVH round trip, key
//! frames whose bound holds at every frame, typed input errors, and one run through the real
//! tracker.

mod common;

use monocap_core::MarkerSet;
use monocap_core::markers::marker_positions;
use monocap_solve::{KeyMethod, SolveConfig, keys, solve};

fn walk() -> Option<(common::Scene, monocap_solve::Solution)> {
    let scene = common::scene("walk", "full12", Some(1.5))?;
    let tracks = common::tracks(&scene, 0.2, 5);
    let lengths = common::init_lengths(&tracks, &scene.set);
    let sol = solve(&tracks, &scene.set, &lengths, &common::config(&scene)).expect("solve");
    Some((scene, sol))
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn csv_layouts_match_the_renderers_ground_truth_files() {
    let Some((scene, sol)) = walk() else {
        return;
    };
    let n = scene.truth.len();
    let angles = sol.angles_csv();
    let lines: Vec<&str> = angles.lines().collect();
    assert_eq!(lines[0], "frame,limb,parent,child,in_plane_deg,depth_deg");
    assert_eq!(lines.len(), 1 + n * scene.set.limbs.len());
    // Row k of frame f names limb k like gt_angles.csv does, and R1 agrees with the truth.
    let row: Vec<&str> = lines[1 + 40 * scene.set.limbs.len() + 3]
        .split(',')
        .collect();
    assert_eq!(&row[..4], &["40", "3", "r_elbow", "r_hand"]);
    let l = scene.set.limbs[3];
    let (p, c) = (scene.truth[40][l.parent], scene.truth[40][l.child]);
    let r1: f64 = row[4].parse().unwrap();
    let truth = monocap_core::angles::in_plane_deg(c.x - p.x, c.y - p.y);
    assert!((r1 - truth).abs() < 2.0, "{r1} vs {truth}");

    let joints = sol.joints_csv();
    let lines: Vec<&str> = joints.lines().collect();
    assert_eq!(lines[0], "frame,time_s,joint,x,y,z");
    assert_eq!(lines.len(), 1 + n * 12);
    let row: Vec<&str> = lines[1 + 25 * 12].split(',').collect();
    assert_eq!(&row[..3], &["25", "1.000000", "l_hand"]);
    // The actor is in front of the camera (negative z), about as far as the truth says.
    let z: f64 = row[5].parse().unwrap();
    let tz = scene.truth[25][0].cam.z;
    assert!(z < 0.0 && (z - tz).abs() < 0.3, "{z} vs {tz}");

    let dir = tempfile::tempdir().unwrap();
    sol.write_angles_csv(&dir.path().join("angles.csv"))
        .unwrap();
    sol.write_joints_csv(&dir.path().join("joints.csv"))
        .unwrap();
    assert_eq!(
        std::fs::read_to_string(dir.path().join("angles.csv")).unwrap(),
        angles
    );
    let e = sol
        .write_joints_csv(&dir.path().join("no/such/dir/joints.csv"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no/such/dir"), "{e}");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn skeleton_takes_the_cmu_rig_map_and_survives_bvh_and_the_renderer() {
    let Some((scene, sol)) = walk() else {
        return;
    };
    let m = &sol.motion;
    assert_eq!(m.frames.len(), scene.truth.len());
    assert!((m.fps() - 25.0).abs() < 1e-9);
    let sites = MarkerSet::full12()
        .resolve(&m.skeleton, None)
        .expect("cmu map");
    // FK of the solved motion puts the markers where the solver reconstructed them (the torso
    // is one rigid segment, so shoulders may sit a little off).
    let mut worst: f64 = 0.0;
    for (t, pose) in m.frames.iter().enumerate() {
        let w = m.skeleton.world_positions(pose);
        for (a, b) in marker_positions(&w, &sites).iter().zip(&sol.joints_cam[t]) {
            worst = worst.max((*a - *b).length());
        }
    }
    assert!(worst < 0.08, "worst FK vs reconstruction {worst} m");
    // Root at the hip midpoint: hips and legs agree except in clamped limb-frames (there the
    // reconstruction keeps its point on the ray, the skeleton its length), so the median is
    // tight; the arms hang from the rigid torso, so their positions shift with it but their
    // directions are exact.
    let mut leg_errors: Vec<f64> = Vec::new();
    for (t, pose) in m.frames.iter().enumerate() {
        let p = marker_positions(&m.skeleton.world_positions(pose), &sites);
        for k in [6, 7, 8, 9, 10, 11] {
            leg_errors.push((p[k] - sol.joints_cam[t][k]).length());
        }
    }
    leg_errors.sort_by(f64::total_cmp);
    let median = leg_errors[leg_errors.len() / 2];
    assert!(median < 0.005, "median leg marker error {median} m");
    let w = m.skeleton.world_positions(&m.frames[50]);
    let p = marker_positions(&w, &sites);
    let j = &sol.joints_cam[50];
    for (a, b) in [(4, 2), (2, 0), (5, 3), (3, 1)] {
        let angle = (p[b] - p[a]).angle_between(j[b] - j[a]).to_degrees();
        assert!(angle < 0.5, "limb {a}->{b}: {angle}°");
    }
    // BVH round trip.
    let text = monocap_bvh::write(m);
    let back = monocap_bvh::parse(&text, "solved.bvh").expect("parse");
    let wb = back.skeleton.world_positions(&back.frames[50]);
    for (a, b) in w.iter().zip(&wb) {
        assert!((*a - *b).length() < 1e-3, "{a} vs {b}");
    }
    // The synth renderer accepts the solved motion and draws its markers.
    let cfg = monocap_synth::SceneConfig {
        duration_s: Some(0.5),
        start_s: 1.0,
        ..Default::default()
    };
    let r = monocap_synth::Renderer::new(m, cfg).expect("renderer on solved motion");
    let f = r.render(r.frame_count() - 1);
    assert!(f.truth.markers.iter().filter(|k| k.visible > 0.5).count() >= 8);
}

/// Asserts the bound at every frame by resampling (rotations within `tol_deg`, the root
/// translation within the translation tolerance), and the key lists' shape.
fn assert_bound(k: &keys::KeyedMotion, m: &monocap_core::Motion, tol_deg: f64, what: &str) {
    let n = m.frames.len();
    let back = k.to_motion();
    assert_eq!(back.frames.len(), n);
    for (j, jk) in k.joints.iter().enumerate() {
        assert_eq!(jk.frames.first(), Some(&0));
        assert_eq!(jk.frames.last(), Some(&(n - 1)));
        assert!(jk.frames.windows(2).all(|w| w[0] < w[1]));
        for t in 0..n {
            let e = monocap_core::rotation::angle_between(
                back.frames[t].rotations[j],
                m.frames[t].rotations[j],
            )
            .to_degrees();
            assert!(e <= tol_deg + 1e-9, "{what} joint {j} frame {t}: {e}°");
        }
    }
    for t in 0..n {
        let d = (back.frames[t].translations[0] - m.frames[t].translations[0]).length();
        assert!(
            d <= keys::TRANSLATION_TOLERANCE_M + 1e-12,
            "{what} root frame {t}: {d} m"
        );
    }
}

fn total(k: &keys::KeyedMotion) -> usize {
    k.joints.iter().map(|j| j.frames.len()).sum()
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn key_frames_hold_the_bound_at_every_frame() {
    let Some((_, sol)) = walk() else {
        return;
    };
    let m = &sol.motion;
    let reduced: Vec<_> = [KeyMethod::Thesis, KeyMethod::Split, KeyMethod::Cubic]
        .into_iter()
        .map(|method| {
            let k = keys::reduce(m, 0.5, method);
            assert_bound(&k, m, 0.5, &format!("solved walk {method:?}"));
            eprintln!(
                "solved-walk keys {method:?}: {}",
                common::key_line(&k, m, |_| true)
            );
            k
        })
        .collect();
    let [thesis, split, cubic] = [&reduced[0], &reduced[1], &reduced[2]];
    // take.x's one list for all joints: the union of the split keys, plus what the union's
    // tilted spans need.
    let shared = keys::reduce_shared(m, 0.5, KeyMethod::Split);
    assert_bound(&shared, m, 0.5, "solved walk shared");
    let mut union: Vec<usize> = split.joints.iter().flat_map(|j| j.frames.clone()).collect();
    union.extend(&split.root_frames);
    union.sort_unstable();
    union.dedup();
    assert!(union.iter().all(|f| shared.root_frames.contains(f)));
    eprintln!(
        "solved walk shared keys: {} of {} frames (union {})",
        shared.root_frames.len(),
        m.frames.len(),
        union.len()
    );
    // The split method keeps fewer keys than the thesis's, and cubic keys fewer than either.
    assert!(
        total(split) < total(thesis),
        "{} vs {}",
        total(split),
        total(thesis)
    );
    assert!(
        total(cubic) < total(split),
        "{} vs {}",
        total(cubic),
        total(split)
    );
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn key_frames_on_the_true_walk_keep_few_frames() {
    // The real CMU walk resampled to 25 fps (the renderer's pose of every frame).
    let Some(scene) = common::scene("walk", "full12", Some(3.0)) else {
        return;
    };
    let motion = common::true_motion(&scene);
    let reduced: Vec<_> = [KeyMethod::Thesis, KeyMethod::Split, KeyMethod::Cubic]
        .into_iter()
        .map(|method| {
            let k = keys::reduce(&motion, 0.5, method);
            assert_bound(&k, &motion, 0.5, &format!("true walk {method:?}"));
            eprintln!(
                "true-walk keys {method:?}: {}",
                common::key_line(&k, &motion, |_| true)
            );
            k
        })
        .collect();
    let [thesis, split, cubic] = [&reduced[0], &reduced[1], &reduced[2]];
    // Subject 131's file names the forearm joint LeftElbow.
    let stats = split.stats(&motion);
    let arm = stats.iter().find(|s| s.joint == "LeftElbow").unwrap();
    let frac = arm.keys as f64 / arm.frames as f64;
    // Slerp between keys cannot follow a 25 fps forearm swing within 0.5° with fewer than about
    // half the frames.
    assert!(frac < 0.65, "{arm:?}");
    assert!(
        total(split) < total(thesis),
        "{} vs {}",
        total(split),
        total(thesis)
    );
    // Cubic keys: at most 25 % of the frames on every joint (the jerky wrists and right thumb
    // are at 25 %, the rest at 4–23 %), and about 14 % over all joints. These fractions count
    // the 38 frames of the init pose and blend; on the 62 walking frames alone the truth's
    // ankles and wrists keep 27–34 % and the joints monocap solves (hips, knees, shoulders,
    // elbows, spine) at most 26 %. The target on monocap's own output, walking frames only:
    // `cubic_keys_of_the_tracked_walk_keep_a_quarter_of_its_frames`.
    let frac = |s: &keys::KeyStats| s.keys as f64 / s.frames as f64;
    for s in cubic.stats(&motion) {
        assert!(frac(&s) <= 0.25, "cubic keys {s:?}");
    }
    let all = total(cubic) as f64 / (motion.frames.len() * cubic.joints.len()) as f64;
    assert!(all < 0.16, "cubic keeps {all} of all joint-frames");
    // The per-joint check can fail: slerp keys miss it on most joints.
    let over = split
        .stats(&motion)
        .iter()
        .filter(|s| frac(s) > 0.25)
        .count();
    assert!(over > 15, "{over} joints over 25 % with slerp keys");
}

#[test]
fn key_bound_holds_on_random_curves() {
    // 200 random motions (two joints, 1–150 frames): smooth turns with random angular
    // acceleration, jitter, sudden jumps, sign flips of the stored quaternion, and a wandering
    // root; random tolerances 0.05–3°. Every method's keys, resampled at every frame, stay
    // within the tolerance on every joint and the root translation.
    use monocap_core::glam::{DQuat, DVec3};
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let skeleton = monocap_core::Skeleton::new(vec![
        monocap_core::Joint {
            name: "root".into(),
            parent: None,
            offset: DVec3::ZERO,
            channels: vec![monocap_core::Channel::Xposition],
            end_site: None,
        },
        monocap_core::Joint {
            name: "arm".into(),
            parent: Some(0),
            offset: DVec3::Y,
            channels: vec![monocap_core::Channel::Zrotation],
            end_site: None,
        },
    ])
    .unwrap();
    let mut kept = [0usize; 3];
    let mut frames_total = 0;
    for case in 0..200 {
        let n = rng.random_range(1..150);
        let tol_deg = rng.random_range(0.05..3.0);
        let jitter = if rng.random_bool(0.5) {
            rng.random_range(0.0..0.02)
        } else {
            0.0
        };
        let mut q = [DQuat::IDENTITY; 2];
        let mut w = [DVec3::ZERO; 2];
        let mut p = DVec3::ZERO;
        let mut v = DVec3::ZERO;
        let mut poses = Vec::new();
        for _ in 0..n {
            let mut pose = monocap_core::Pose::rest(2);
            for j in 0..2 {
                let mut unit = || {
                    DVec3::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                    )
                };
                let dw = unit() * 0.01;
                let dn = unit() * jitter;
                w[j] += dw;
                let jump = if rng.random_bool(0.02) { 0.5 } else { 0.0 };
                let dq = DQuat::from_scaled_axis(w[j] + DVec3::splat(jump));
                q[j] = (dq * q[j]).normalize();
                let noise = DQuat::from_scaled_axis(dn);
                let sign = if rng.random_bool(0.3) { -1.0 } else { 1.0 };
                pose.rotations[j] = noise * q[j] * sign;
            }
            v += DVec3::new(
                rng.random_range(-1.0..1.0),
                0.0,
                rng.random_range(-1.0..1.0),
            ) * 1e-3;
            p += v;
            pose.translations[0] = p;
            poses.push(pose);
        }
        let m = monocap_core::Motion {
            skeleton: skeleton.clone(),
            frame_time: 0.04,
            frames: poses,
        };
        frames_total += 2 * n;
        for (i, method) in [KeyMethod::Thesis, KeyMethod::Split, KeyMethod::Cubic]
            .into_iter()
            .enumerate()
        {
            let k = keys::reduce(&m, tol_deg, method);
            assert_eq!(k.method, method);
            assert_bound(
                &k,
                &m,
                tol_deg,
                &format!("case {case} ({n} frames, {tol_deg}°) {method:?}"),
            );
            kept[i] += total(&k);
        }
        // take.x's single key list: every curve holds the bound on it too.
        for method in [KeyMethod::Thesis, KeyMethod::Split] {
            let k = keys::reduce_shared(&m, tol_deg, method);
            assert!(k.joints.iter().all(|j| j.frames == k.root_frames));
            assert_bound(&k, &m, tol_deg, &format!("case {case} shared {method:?}"));
        }
    }
    eprintln!(
        "random curves: thesis {} keys, split {}, cubic {} of {frames_total} joint-frames",
        kept[0], kept[1], kept[2]
    );
    assert!(kept[2] < kept[1], "{kept:?}");
}

#[test]
fn bad_inputs_are_typed_errors_with_the_details() {
    let set = MarkerSet::upper7();
    let pt = monocap_track::TrackPoint {
        x: 1.0,
        y: 2.0,
        state: monocap_track::TrackState::Tracked,
        radius_px: None,
    };
    let tracks = monocap_track::Tracks {
        markers: set.markers.iter().map(|m| m.name.clone()).collect(),
        fps: 25.0,
        frames: vec![vec![pt; 7]; 3],
    };
    let cfg = SolveConfig::default();
    let e = solve(&tracks, &set, &[1.0; 5], &cfg)
        .unwrap_err()
        .to_string();
    assert!(e.contains("5 limb lengths for the 6 limbs"), "{e}");
    let e = solve(&tracks, &MarkerSet::full12(), &[1.0; 10], &cfg)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not the marker set full12"), "{e}");
    let mut bad = tracks.clone();
    bad.frames[1][2].x = f64::NAN;
    let e = solve(&bad, &set, &[1.0; 6], &cfg).unwrap_err().to_string();
    assert!(e.contains("frame 1 marker l_elbow"), "{e}");
    let e = solve(&tracks, &set, &[1.0, 1.0, 1.0, -2.0, 1.0, 1.0], &cfg)
        .unwrap_err()
        .to_string();
    assert!(e.contains("limb 3"), "{e}");
    let empty = monocap_track::Tracks {
        frames: Vec::new(),
        ..tracks.clone()
    };
    assert!(solve(&empty, &set, &[1.0; 6], &cfg).is_err());
    // Degenerate but valid: every marker on one pixel never panics.
    let sol = solve(&tracks, &set, &[10.0; 6], &cfg);
    assert!(sol.is_ok() || sol.is_err());
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn a_smoothed_solve_links_its_trees_where_the_sign_fixes_name_them() {
    // The init frame (10 here) with the left shoulder a hair nearer the left hip than the
    // right, and a few pixels nearer the right one in the frames around it: smoothing moves
    // it across the tie. The link limb a sign-fixes file names (`limb_names` of the tracks'
    // init frame) must be the solve's link, smoothed or not, and a fix on it must hold there.
    // (At frame 0 the filter's reflected padding keeps the point nearly where it is.)
    let Some(scene) = common::scene("walk", "full12", Some(1.0)) else {
        return;
    };
    let set = &scene.set;
    let mut tracks = common::tracks(&scene, 0.0, 1);
    let lengths = common::init_lengths(&tracks, set);
    let (ls, lh, rh) = (
        set.find("l_shoulder").unwrap(),
        set.find("l_hip").unwrap(),
        set.find("r_hip").unwrap(),
    );
    let init = 10;
    for (f, row) in tracks.frames.iter_mut().enumerate().take(2 * init) {
        // On the hips' perpendicular bisector at the shoulder's height, then nudged.
        let (a, b) = (row[lh], row[rh]);
        let (mx, my) = (0.5 * (a.x + b.x), 0.5 * (a.y + b.y));
        let (ux, uy) = (b.x - a.x, b.y - a.y);
        let n = ux.hypot(uy);
        let x = mx - uy * (row[ls].y - my) / ux;
        let toward_r = if f == init { -0.01 } else { 4.0 };
        row[ls].x = x + toward_r * ux / n;
        row[ls].y += toward_r * uy / n;
    }
    let at = |f: usize| -> Vec<[f64; 2]> { tracks.frames[f].iter().map(|p| [p.x, p.y]).collect() };
    let names = monocap_solve::limb_names(set, &at(init));
    assert!(names.contains(&"l_hip-l_shoulder".to_string()), "{names:?}");
    let around = monocap_solve::limb_names(set, &at(init + 1));
    assert!(
        around.contains(&"r_hip-l_shoulder".to_string()),
        "{around:?}"
    );
    let link = names.iter().position(|n| n == "l_hip-l_shoulder").unwrap();
    let fixes =
        monocap_solve::signfix::parse_sign_fixes("l_hip-l_shoulder,30,40,away", "t").unwrap();
    let cfg = SolveConfig {
        smoothing: monocap_solve::Smoothing::Butterworth { cutoff_hz: 3.0 },
        init_frame: init,
        forced_signs: monocap_solve::signfix::resolve(&fixes, &names, None, "t").unwrap(),
        ..common::config(&scene)
    };
    let sol = solve(&tracks, set, &lengths, &cfg).expect("solve");
    let solved: Vec<&str> = sol.limbs.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(solved, names, "the solve's limbs");
    for t in 30..=40 {
        assert_eq!(sol.signs[t][link], -1, "frame {t}");
    }
}

/// Scene `name` (cut to `seconds`) rendered, tracked by the real tracker, solved, and compared
/// with the truth after the init pose.
fn through_the_tracker(name: &str, seconds: Option<f64>) -> Option<common::Metrics> {
    let scene = common::scene(name, "full12", seconds)?;
    let (tracks, lengths) = common::tracked(&scene);
    let sol = solve(&tracks, &scene.set, &lengths, &common::config(&scene)).expect("solve");
    let m = common::evaluate(&scene, &sol, common::init_frames(&scene));
    eprintln!("{name} through the tracker: {m:?}");
    Some(m)
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn end_to_end_through_the_real_tracker() {
    let Some(m) = through_the_tracker("walk", Some(1.0)) else {
        return;
    };
    assert!(m.in_plane_mae < 2.0, "{m:?}");
    assert!(m.dir_median < 15.0, "{m:?}");
    assert!(m.mpjpe_mm < 200.0, "{m:?}");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_dropout_walk_through_the_tracker_follows_the_hidden_knee() {
    // The `dropout` scene's right knee is unseen for a second while the leg kicks. Filled
    // along a curve through the gap's ends it came out 70 px off and the take's MPJPE was
    // 50.5 mm; filled in the frame of the measured hip and foot, 39.8 mm (in-plane 3.66° →
    // 1.71°).
    let Some(m) = through_the_tracker("dropout", None) else {
        return;
    };
    assert!(m.mpjpe_mm < 44.0, "{m:?}");
    assert!(m.in_plane_mae < 2.5, "{m:?}");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_occlusion_walk_through_the_tracker_keeps_hidden_markers_behind_those_in_front() {
    // The `occlusion` walk ends with the far hip and the near one hidden behind the hand, and
    // the far shoulder behind the near one. Carried by their limb neighbours they drifted
    // 10–13 px (MPJPE 77.5 mm); reported at the marker they vanished behind, 57.8 mm.
    let Some(m) = through_the_tracker("occlusion", None) else {
        return;
    };
    assert!(m.mpjpe_mm < 65.0, "{m:?}");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn cubic_keys_of_the_tracked_walk_keep_a_quarter_of_its_frames() {
    // #5's key-frame target on what a user gets: five seconds of the held-out CMU walk
    // (walk2, 25 fps) rendered, through the real tracker and the solve, with the init pose cut
    // off (its still frames need almost no keys and would flatter the fraction). Cubic keys at
    // 0.5° keep at most a quarter of the 112 walking frames on every joint (14–22 % measured);
    // the slerp methods cannot on the same curves, so the per-joint check can fail. The
    // 2.5 s `walk` window alone keeps up to 26 %: it ends mid-stride, and the truth's own
    // curves there keep 26 % on the right hip.
    let Some(scene) = common::scene("walk2", "full12", Some(5.0)) else {
        return;
    };
    let (tracks, lengths) = common::tracked(&scene);
    let sol = solve(&tracks, &scene.set, &lengths, &common::config(&scene)).expect("solve");
    let walking = common::after_init(&scene, &sol.motion);
    assert!(
        walking.frames.len() >= 100,
        "{} frames",
        walking.frames.len()
    );
    let frac = |s: &keys::KeyStats| s.keys as f64 / s.frames as f64;
    let cubic = keys::reduce(&walking, 0.5, KeyMethod::Cubic);
    assert_bound(&cubic, &walking, 0.5, "tracked walk cubic");
    eprintln!(
        "tracked walk ({} frames) cubic keys: {}",
        walking.frames.len(),
        common::key_line(&cubic, &walking, |_| true)
    );
    for s in cubic.stats(&walking) {
        assert!(frac(&s) <= 0.25, "cubic keys {s:?}");
    }
    let split = keys::reduce(&walking, 0.5, KeyMethod::Split);
    let over = split
        .stats(&walking)
        .iter()
        .filter(|s| frac(s) > 0.25)
        .count();
    assert!(over >= 8, "{over} joints over 25 % with slerp keys");
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn the_solve_reports_its_progress_and_solves_the_same() {
    let Some((scene, plain)) = walk() else {
        return;
    };
    let tracks = common::tracks(&scene, 0.2, 5);
    let lengths = common::init_lengths(&tracks, &scene.set);
    for refine in [true, false] {
        let mut cfg = common::config(&scene);
        cfg.refine = refine;
        let mut seen = Vec::new();
        let sol =
            monocap_solve::solve_with_progress(&tracks, &scene.set, &lengths, &cfg, &mut |f| {
                seen.push(f)
            })
            .expect("solve");
        assert!(seen.len() >= 10, "refine {refine}: {seen:?}");
        assert!(
            seen.windows(2).all(|w| w[0] <= w[1]) && seen[0] >= 0.0,
            "refine {refine}: {seen:?}"
        );
        assert_eq!(seen.last(), Some(&1.0), "refine {refine}");
        if refine {
            assert_eq!(sol.joints_cam, plain.joints_cam);
        }
    }
}
