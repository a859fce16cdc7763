//! The stages after tracking: solve, key frames, and every export of the take folder.

use crate::report::{Report, StageTime};
use crate::take::TakeDir;
use crate::{CaptureConfig, CaptureError, GlbKeys, input, internal, io_error};
use monocap_core::MarkerSet;
use monocap_solve::signfix::{self, SignFix};
use monocap_solve::size::SizeCueOutcome;
use monocap_solve::{KeyMethod, KeyedMotion, RunReason, Smoothing, Solution, SolveConfig};
use monocap_track::Tracks;
use serde_json::json;
use std::time::Instant;

/// Key frames of take.glb with `--glb-keys cubic`: cubic Hermite keys (glTF CUBICSPLINE) keep
/// about a quarter of the frames where slerp between samples keeps over half, within the same
/// bound (see [`GlbKeys`] for why it is not the default).
const GLB_CUBIC_METHOD: KeyMethod = KeyMethod::Cubic;
/// Key frames of take.x and character.x: the DirectX animation template has linear keys only.
const X_KEY_METHOD: KeyMethod = KeyMethod::Split;

/// Solves the tracks (a `solve` stage of `progress`, in frames), reduces key frames, writes
/// joints.csv, angles.csv, take.bvh, take.x, take.glb, take.trc (and character.x when a
/// character was given, read before tracking); fills the report.
#[allow(clippy::too_many_arguments)]
pub fn solve_and_export(
    (config, character): (&CaptureConfig, Option<&monocap_xfile::XFile>),
    take: &TakeDir,
    tracks: &Tracks,
    limb_lengths_px: &[f64],
    image_size: (u32, u32),
    (sign_fixes, signs_source): (&[SignFix], &str),
    report: &mut Report,
    progress: &mut dyn crate::Progress,
) -> Result<(), CaptureError> {
    let t = Instant::now();
    // The fixes name limbs; the solver takes their indices, named here from the same init
    // pose the solve links the marker set's trees at.
    let init: Vec<[f64; 2]> = tracks.frames[0].iter().map(|p| [p.x, p.y]).collect();
    let names = monocap_solve::limb_names(&config.markers, &init);
    let forced = signfix::resolve(sign_fixes, &names, Some(tracks.frames.len()), signs_source)
        .map_err(input)?;
    let solve_cfg = solve_config(config, image_size, forced);
    let frames = tracks.frames.len() as u64;
    progress.begin("solve", Some(frames));
    let solved = monocap_solve::solve_with_progress(
        tracks,
        &config.markers,
        limb_lengths_px,
        &solve_cfg,
        &mut |f| progress.advance((f.clamp(0.0, 1.0) * frames as f64).round() as u64),
    );
    progress.end();
    let solution = solved.map_err(input)?;
    if let Some(given) = &config.signs {
        // Used without an error: the take keeps it for later re-runs.
        take.keep_sign_fixes(given)?;
    }
    report.stage_times.push(StageTime::new("solve", t));
    report
        .stages
        .insert("solve".into(), solve_section(&solution));

    let t = Instant::now();
    let tol = config.key_tolerance_deg;
    let keyed = monocap_solve::reduce(&solution.motion, tol, X_KEY_METHOD);
    let keyed_glb = match config.glb_keys {
        GlbKeys::Linear => keyed.clone(),
        GlbKeys::Cubic => monocap_solve::reduce(&solution.motion, tol, GLB_CUBIC_METHOD),
    };
    let mut section = key_section(&keyed_glb, &solution.motion, tol);
    section["file"] = json!("take.glb");
    // take.x: every joint's Animation its own keys, the root translation its own.
    let mut x_section = key_section(&keyed, &solution.motion, tol);
    x_section["file"] = json!("take.x");
    section["x"] = x_section;
    if !keyed_glb.method.is_cubic() {
        // What `--glb-keys cubic` would keep (not written): the sparser keys a user can
        // choose, reported beside the linear ones every importer plays exactly.
        let cubic = monocap_solve::reduce(&solution.motion, tol, GLB_CUBIC_METHOD);
        section["cubic"] = key_section(&cubic, &solution.motion, tol);
    }
    report.stages.insert("keys".into(), section);
    report.stage_times.push(StageTime::new("keys", t));

    let t = Instant::now();
    let io = |what: &str, e: &dyn std::fmt::Display| io_error(format!("{what}: {e}"));
    solution
        .write_angles_csv(&take.staged("angles.csv"))
        .map_err(|e| io("angles.csv", &e))?;
    solution
        .write_joints_csv(&take.staged("joints.csv"))
        .map_err(|e| io("joints.csv", &e))?;
    monocap_bvh::write_to(&take.staged("take.bvh"), &solution.motion)
        .map_err(|e| io("take.bvh", &e))?;
    let name = take_name(config);
    let x = monocap_xfile::write_take(
        &solution.motion,
        &name,
        &monocap_xfile::TakeOptions {
            joint_key_frames: Some(keyed.joints.iter().map(|j| j.frames.clone()).collect()),
            position_key_frames: Some(keyed.root_frames.clone()),
            ..monocap_xfile::TakeOptions::default()
        },
    )
    .map_err(|e| internal(format!("take.x: {e}")))?;
    take.write("take.x", x.as_bytes())?;
    let glb_options = if keyed_glb.method.is_cubic() {
        monocap_gltf::GlbOptions {
            cubic: Some(cubic_animation(&keyed_glb)),
            ..Default::default()
        }
    } else {
        // Each channel gets the keys its reduction checked: the root's translation its own.
        monocap_gltf::GlbOptions {
            key_frames: Some(keyed_glb.joints.iter().map(|j| j.frames.clone()).collect()),
            root_translation_frames: Some(keyed_glb.root_frames.clone()),
            ..Default::default()
        }
    };
    monocap_gltf::write_glb_to(
        &take.staged("take.glb"),
        &solution.motion,
        &name,
        &glb_options,
    )
    .map_err(|e| io("take.glb", &e))?;
    let trc = trc_of(&solution, &config.markers, tracks);
    monocap_trc::write_to(&take.staged("take.trc"), &trc).map_err(|e| io("take.trc", &e))?;
    if let (Some(ch), Some(character)) = (&config.character, character) {
        let map = monocap_xfile::JointMap::default_for(&solution.motion, character);
        // A character bone can combine several take joints, so it gets the one list that
        // holds every take curve within the bound.
        let x_frames =
            monocap_solve::reduce_shared(&solution.motion, tol, X_KEY_METHOD).root_frames;
        let applied = monocap_xfile::apply_with(
            character,
            &solution.motion,
            &map,
            &name,
            &monocap_xfile::ApplyOptions {
                align_rest_directions: true,
                key_frames: Some(x_frames),
            },
        )
        .map_err(input)?;
        applied
            .write(take.staged("character.x"))
            .map_err(|e| io("character.x", &e))?;
        report
            .stages
            .insert("character".into(), json!({"file": ch, "map": map.name}));
    }
    report.stage_times.push(StageTime::new("export", t));
    Ok(())
}

/// The solver's settings for a capture.
fn solve_config(
    config: &CaptureConfig,
    image_size: (u32, u32),
    forced_signs: Vec<monocap_solve::ForcedSign>,
) -> SolveConfig {
    SolveConfig {
        height_m: config.height_m,
        smoothing: match config.smooth_hz {
            Some(cutoff_hz) => Smoothing::Butterworth { cutoff_hz },
            None if config.smooth_off => Smoothing::Off,
            None => SolveConfig::default().smoothing,
        },
        key_tolerance_deg: config.key_tolerance_deg,
        fov_deg: config.fov_deg,
        image_size,
        init_frame: 0,
        floor_contact: config.floor_contact,
        refine: config.refine,
        size_cue: config.size_cue,
        second_look: config.second_look,
        forced_signs,
        ..SolveConfig::default()
    }
}

/// Frames of the init pose the check before tracking solves ([`check_solvable`]).
const CHECK_FRAMES: usize = 4;

/// Solves the init frame alone (held for [`CHECK_FRAMES`] frames, unsmoothed) with the run's
/// settings and applies it onto the character, if there is one: a marker set the solver or the
/// skeleton cannot use, or a character the take cannot go onto, stops the run before tracking.
pub fn check_solvable(
    config: &CaptureConfig,
    calibration: &monocap_track::Calibration,
    fps: f64,
    character: Option<&monocap_xfile::XFile>,
) -> Result<(), CaptureError> {
    let row: Vec<monocap_track::TrackPoint> = calibration
        .init_positions
        .iter()
        .map(|p| monocap_track::TrackPoint {
            x: p[0],
            y: p[1],
            state: monocap_track::TrackState::Tracked,
            radius_px: None,
        })
        .collect();
    let tracks = Tracks {
        markers: config
            .markers
            .markers
            .iter()
            .map(|m| m.name.clone())
            .collect(),
        fps,
        frames: vec![row; CHECK_FRAMES],
    };
    let mut cfg = solve_config(config, (calibration.width, calibration.height), Vec::new());
    cfg.smoothing = Smoothing::Off;
    let before = " (found on the init frame, before tracking)";
    let solution =
        monocap_solve::solve(&tracks, &config.markers, &calibration.limb_lengths_px, &cfg)
            .map_err(|e| input(format!("{e}{before}")))?;
    if let (Some(character), Some(path)) = (character, &config.character) {
        let map = monocap_xfile::JointMap::default_for(&solution.motion, character);
        monocap_xfile::apply_with(
            character,
            &solution.motion,
            &map,
            &take_name(config),
            &monocap_xfile::ApplyOptions {
                align_rest_directions: true,
                key_frames: None,
            },
        )
        .map_err(|e| input(format!("{}: {e}{before}", path.display())))?;
    }
    Ok(())
}

/// report.json's account of one set of key frames: method, kept fraction and errors per joint.
fn key_section(k: &KeyedMotion, motion: &monocap_core::Motion, tol: f64) -> serde_json::Value {
    let stats = k.stats(motion);
    let frames = motion.frames.len().max(1);
    let kept: usize = stats.iter().map(|s| s.keys).sum();
    json!({
        "method": k.method.name(),
        "tolerance_deg": tol,
        "kept_fraction": kept as f64 / (frames * stats.len().max(1)) as f64,
        "max_error_deg": stats.iter().map(|s| s.max_error_deg).fold(0.0, f64::max),
        "mean_error_deg": stats.iter().map(|s| s.mean_error_deg).sum::<f64>() / stats.len().max(1) as f64,
        "joints": stats.iter().map(|s| json!({
            "joint": s.joint, "keys": s.keys, "frames": s.frames,
            "max_error_deg": s.max_error_deg, "mean_error_deg": s.mean_error_deg,
        })).collect::<Vec<_>>(),
    })
}

/// Cubic keys as the glTF writer's CUBICSPLINE curves (same components, tangents per frame).
fn cubic_animation(k: &KeyedMotion) -> monocap_gltf::CubicAnimation {
    monocap_gltf::CubicAnimation {
        rotations: k
            .joints
            .iter()
            .map(|j| monocap_gltf::CubicCurve {
                frames: j.frames.clone(),
                values: j.rotations.iter().map(|q| q.to_array()).collect(),
                in_tangents: j.tangents.iter().map(|t| t[0].to_array()).collect(),
                out_tangents: j.tangents.iter().map(|t| t[1].to_array()).collect(),
            })
            .collect(),
        root_translation: monocap_gltf::CubicCurve {
            frames: k.root_frames.clone(),
            values: k.root_translations.iter().map(|v| v.to_array()).collect(),
            in_tangents: k.root_tangents.iter().map(|t| t[0].to_array()).collect(),
            out_tangents: k.root_tangents.iter().map(|t| t[1].to_array()).collect(),
        },
    }
}

/// The take's name in the exports: the take folder's name, as an identifier.
fn take_name(config: &CaptureConfig) -> String {
    config
        .out
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "take".into())
}

/// The 3-D markers for TRC: a marker the tracker never measured nor bridged is left empty.
fn trc_of(solution: &Solution, set: &MarkerSet, tracks: &Tracks) -> monocap_trc::TrcData {
    let frames = solution
        .joints_cam
        .iter()
        .zip(&tracks.frames)
        .map(|(joints, pts)| {
            joints
                .iter()
                .zip(pts)
                .map(|(p, t)| (t.state != monocap_track::TrackState::Lost).then_some(*p))
                .collect()
        })
        .collect();
    monocap_trc::TrcData {
        markers: set.markers.iter().map(|m| m.name.clone()).collect(),
        fps: solution.fps,
        units: monocap_trc::Units::Metres,
        frames,
    }
}

/// The solve section of report.json: limbs, low-confidence depth runs to check.
fn solve_section(s: &Solution) -> serde_json::Value {
    json!({
        "limbs": s.limbs.iter().map(|l| json!({"limb": l.name, "length_m": l.length_m})).collect::<Vec<_>>(),
        "low_confidence_runs": s.low_confidence_runs.iter().map(|r| {
            let mut run = json!({
                "limb": r.limb, "name": r.name, "first_frame": r.first_frame,
                "last_frame": r.last_frame, "reason": format!("{:?}", r.reason).to_lowercase(),
                "min_confidence": r.min_confidence,
            });
            if matches!(r.reason, RunReason::Sign | RunReason::Flipped | RunReason::Tracking) {
                // What a person pastes into a sign-fixes file (--signs) to flip the run (a
                // flipped run: back to the first reading; a run with a hidden marker: its
                // sign is as much a guess as the marker's place). A clamped run lies in the
                // image plane, where both signs are the same.
                run["flip"] = json!(signfix::flip_lines(s, r.limb, r.first_frame, r.last_frame));
            }
            run
        }).collect::<Vec<_>>(),
        "sign_fixes": s.config.forced_signs.len(),
        "root_depth_m": {
            "min": s.root_depth_m.iter().copied().fold(f64::INFINITY, f64::min),
            "max": s.root_depth_m.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        },
        "size_cue": match s.size_cue {
            SizeCueOutcome::Used { ratio, sigma_px } => {
                json!({"outcome": "used", "test_ratio": ratio, "radius_noise_px": sigma_px})
            }
            SizeCueOutcome::Rejected { ratio } => json!({"outcome": "rejected", "test_ratio": ratio}),
            o => json!({"outcome": o.name()}),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use monocap_core::glam::{DQuat, DVec3};
    use monocap_core::{Channel, Joint, Motion, Pose, Skeleton};

    /// Two joints swinging at 25 fps for 3 s, the root walking.
    fn swing() -> Motion {
        let rot = vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation];
        let skeleton = Skeleton::new(vec![
            Joint {
                name: "hips".into(),
                parent: None,
                offset: DVec3::ZERO,
                channels: rot.clone(),
                end_site: None,
            },
            Joint {
                name: "leg".into(),
                parent: Some(0),
                offset: DVec3::new(0.0, -0.5, 0.0),
                channels: rot,
                end_site: Some(DVec3::new(0.0, -0.4, 0.0)),
            },
        ])
        .unwrap();
        let frames = (0..75)
            .map(|f| {
                let t = f as f64 / 25.0;
                let mut p = Pose::rest(2);
                p.translations[0] = DVec3::new(1.2 * t, 0.9 + 0.02 * (9.0 * t).sin(), 0.0);
                p.rotations[0] = DQuat::from_rotation_y(0.1 * (4.5 * t).sin());
                p.rotations[1] = DQuat::from_rotation_x(0.6 * (4.5 * t).sin());
                p
            })
            .collect();
        Motion {
            skeleton,
            frame_time: 0.04,
            frames,
        }
    }

    #[test]
    fn report_names_each_files_method_and_the_curves_are_the_keys() {
        let m = swing();
        let cubic = monocap_solve::reduce(&m, 0.5, GLB_CUBIC_METHOD);
        let split = monocap_solve::reduce(&m, 0.5, X_KEY_METHOD);
        let s = key_section(&cubic, &m, 0.5);
        assert_eq!(s["method"], "cubic");
        assert_eq!(key_section(&split, &m, 0.5)["method"], "split");
        assert!(s["max_error_deg"].as_f64().unwrap() <= 0.5 + 1e-9);
        // Cubic keys are the sparser: that is what `--glb-keys cubic` is for.
        let kept = |v: &serde_json::Value| v["kept_fraction"].as_f64().unwrap();
        assert!(kept(&s) < kept(&key_section(&split, &m, 0.5)), "{s}");
        // The curves carry exactly the keys, component order x, y, z, w.
        let a = cubic_animation(&cubic);
        assert_eq!(a.rotations.len(), 2);
        assert_eq!(a.rotations[1].frames, cubic.joints[1].frames);
        let q = cubic.joints[1].rotations[1];
        assert_eq!(a.rotations[1].values[1], [q.x, q.y, q.z, q.w]);
        assert_eq!(
            a.rotations[1].in_tangents[1],
            cubic.joints[1].tangents[1][0].to_array()
        );
        assert_eq!(a.root_translation.frames, cubic.root_frames);
        let opts = monocap_gltf::GlbOptions {
            cubic: Some(a),
            ..Default::default()
        };
        assert!(monocap_gltf::write_glb(&m, "t", &opts).is_ok());
    }
}
