//! The stages after tracking: solve, key frames, and every export of the take folder.

use crate::report::{Report, StageTime};
use crate::take::TakeDir;
use crate::{CaptureConfig, CaptureError, input, internal};
use monocap_core::MarkerSet;
use monocap_solve::{KeyMethod, Smoothing, Solution, SolveConfig};
use monocap_track::Tracks;
use serde_json::json;
use std::time::Instant;

/// Solves the tracks, reduces key frames, writes joints.csv, angles.csv, take.bvh, take.x,
/// take.glb, take.trc (and character.x when a character was given); fills the report.
pub fn solve_and_export(
    config: &CaptureConfig,
    take: &TakeDir,
    tracks: &Tracks,
    limb_lengths_px: &[f64],
    image_size: (u32, u32),
    report: &mut Report,
) -> Result<(), CaptureError> {
    let t = Instant::now();
    let solve_cfg = SolveConfig {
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
        ..SolveConfig::default()
    };
    let solution = monocap_solve::solve(tracks, &config.markers, limb_lengths_px, &solve_cfg)
        .map_err(input)?;
    report.stage_times.push(StageTime::new("solve", t));
    report
        .stages
        .insert("solve".into(), solve_section(&solution));

    let t = Instant::now();
    let keyed = monocap_solve::reduce(&solution.motion, config.key_tolerance_deg, KeyMethod::Split);
    let stats = keyed.stats(&solution.motion);
    let frames = solution.motion.frames.len().max(1);
    let kept: usize = stats.iter().map(|s| s.keys).sum();
    report.stages.insert(
        "keys".into(),
        json!({
            "method": "split",
            "tolerance_deg": config.key_tolerance_deg,
            "kept_fraction": kept as f64 / (frames * stats.len().max(1)) as f64,
            "max_error_deg": stats.iter().map(|s| s.max_error_deg).fold(0.0, f64::max),
            "mean_error_deg": stats.iter().map(|s| s.mean_error_deg).sum::<f64>() / stats.len().max(1) as f64,
            "joints": stats.iter().map(|s| json!({
                "joint": s.joint, "keys": s.keys, "frames": s.frames,
                "max_error_deg": s.max_error_deg, "mean_error_deg": s.mean_error_deg,
            })).collect::<Vec<_>>(),
        }),
    );
    report.stage_times.push(StageTime::new("keys", t));

    let t = Instant::now();
    let io = |what: &str, e: &dyn std::fmt::Display| internal(format!("{what}: {e}"));
    solution
        .write_angles_csv(&take.path("angles.csv"))
        .map_err(|e| io("angles.csv", &e))?;
    solution
        .write_joints_csv(&take.path("joints.csv"))
        .map_err(|e| io("joints.csv", &e))?;
    monocap_bvh::write_to(&take.path("take.bvh"), &solution.motion)
        .map_err(|e| io("take.bvh", &e))?;
    let per_joint: Vec<Vec<usize>> = keyed.joints.iter().map(|j| j.frames.clone()).collect();
    let mut union: Vec<usize> = per_joint
        .iter()
        .flatten()
        .copied()
        .chain(keyed.root_frames.iter().copied())
        .collect();
    union.sort_unstable();
    union.dedup();
    let name = take_name(config);
    let x = monocap_xfile::write_take(
        &solution.motion,
        &name,
        &monocap_xfile::TakeOptions {
            key_frames: Some(union.clone()),
            ..monocap_xfile::TakeOptions::default()
        },
    )
    .map_err(|e| io("take.x", &e))?;
    take.write("take.x", x.as_bytes())?;
    monocap_gltf::write_glb_to(
        &take.path("take.glb"),
        &solution.motion,
        &name,
        &monocap_gltf::GlbOptions {
            scale: 1.0,
            key_frames: Some(per_joint),
        },
    )
    .map_err(|e| io("take.glb", &e))?;
    let trc = trc_of(&solution, &config.markers, tracks);
    monocap_trc::write_to(&take.path("take.trc"), &trc).map_err(|e| io("take.trc", &e))?;
    if let Some(ch) = &config.character {
        let character = monocap_xfile::XFile::read(ch).map_err(input)?;
        let map = monocap_xfile::JointMap::default_for(&solution.motion, &character);
        let applied = monocap_xfile::apply_with(
            &character,
            &solution.motion,
            &map,
            &name,
            &monocap_xfile::ApplyOptions {
                align_rest_directions: true,
                key_frames: Some(union),
            },
        )
        .map_err(input)?;
        applied
            .write(take.path("character.x"))
            .map_err(|e| io("character.x", &e))?;
        report
            .stages
            .insert("character".into(), json!({"file": ch, "map": map.name}));
    }
    report.stage_times.push(StageTime::new("export", t));
    Ok(())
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
        "low_confidence_runs": s.low_confidence_runs.iter().map(|r| json!({
            "limb": r.limb, "name": r.name, "first_frame": r.first_frame, "last_frame": r.last_frame,
            "reason": format!("{:?}", r.reason).to_lowercase(), "min_confidence": r.min_confidence,
        })).collect::<Vec<_>>(),
        "root_depth_m": {
            "min": s.root_depth_m.iter().copied().fold(f64::INFINITY, f64::min),
            "max": s.root_depth_m.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        },
    })
}
