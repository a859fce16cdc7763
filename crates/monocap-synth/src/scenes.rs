//! The named test scenes every later stage reuses: real CMU motion (walk, hop) and procedural
//! motion on a CMU skeleton (arm-heavy, same-colour hands crossing), with the hard cases the
//! thesis's tracker failed on (fast motion, occlusion, dropouts, a distractor, noise and blur).

use crate::actor;
use crate::{CameraConfig, Dash, Distractor, Dropout, SceneConfig, SynthError};
use monocap_core::glam::DQuat;
use monocap_core::{MarkerSet, Motion, Pose, Skeleton};
use std::path::Path;

/// Names of the scenes, in the order a test suite usually runs them.
pub const NAMES: [&str; 9] = [
    "walk",
    "hop",
    "arms",
    "fast",
    "occlusion",
    "crossing",
    "dropout",
    "distractor",
    "noise_blur",
];

/// Scenes outside the suite above: `walk2`, a second walk kept for checking solver changes on
/// a clip they were not tuned on.
pub const HELD_OUT: [&str; 1] = ["walk2"];

/// A scene: the motion to render and how.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Scene name.
    pub name: String,
    /// The source motion (skeleton units as in its file).
    pub motion: Motion,
    /// The render settings.
    pub config: SceneConfig,
}

/// Camera distance of the `occlusion` scene (m): far enough that its walk across the
/// three-quarter view stays inside the image from the first frame to the last.
pub const OCCLUSION_DISTANCE_M: f64 = 8.5;

/// The CMU walk: subject 131, "start, walk, stop".
pub const WALK_FILE: &str = "cmu_131_01.bvh";
/// A second CMU walk, slower and styled (subject 131, "start, walk, stop", take 2): held out
/// from the nine-scene suite, for checking that a solver change that helps `walk` is not
/// tuned to one clip.
pub const WALK2_FILE: &str = "cmu_131_02.bvh";
/// The CMU hop: subject 1, "playground, forward jumps, turn around".
pub const HOP_FILE: &str = "cmu_01_01.bvh";

/// Builds scene `name` for marker set `markers` (`full12`/`upper7`) from the CMU BVH files in
/// `bvh_dir` (the repository's tests pass `../shared/data/bvh`).
pub fn scene(name: &str, markers: &str, bvh_dir: &Path) -> Result<Scene, SynthError> {
    let set = MarkerSet::builtin_by_name(markers)?;
    let read = |file: &str| {
        monocap_bvh::read(&bvh_dir.join(file)).map_err(|e| SynthError::Read(e.to_string()))
    };
    let base = SceneConfig {
        marker_set: set.clone(),
        ..SceneConfig::default()
    };
    let (motion, config) = match name {
        "walk" => (read(WALK_FILE)?, walk_config(base)),
        "walk2" => (
            read(WALK2_FILE)?,
            SceneConfig {
                // Its walking stretch (the actor starts at 2.5 s and stops at 9.5 s).
                start_s: 4.0,
                duration_s: Some(3.0),
                ..base
            },
        ),
        "hop" => (
            read(HOP_FILE)?,
            SceneConfig {
                // Two forward jumps of CMU subject 1.
                start_s: 1.2,
                duration_s: Some(3.0),
                ..base
            },
        ),
        "arms" => (
            arms_motion(&read(HOP_FILE)?.skeleton, &set, 4.0)?,
            SceneConfig {
                duration_s: Some(3.5),
                ..base
            },
        ),
        "fast" => (
            arms_motion(&read(HOP_FILE)?.skeleton, &set, 4.0)?,
            SceneConfig {
                duration_s: Some(2.5),
                // Arms swing while the actor jumps 1 m left, 2 m right (≈280 px in one frame at
                // the peak) and back: the thesis's tracker lost markers beyond ~200 px/frame.
                dash: Some(Dash {
                    waypoints: vec![
                        (1.6, 0.0),
                        (1.72, -1.0),
                        (2.2, -1.0),
                        (2.32, 1.0),
                        (2.8, 1.0),
                        (2.92, 0.0),
                    ],
                }),
                ..base
            },
        ),
        "occlusion" => (
            read(WALK_FILE)?,
            SceneConfig {
                // A three-quarter view: the far arm and leg pass behind the body. From 8.5 m
                // the whole walk stays in the image (the auto-fit distance let the walker leave
                // it after 58 of 100 frames, so the scene tested leaving the frame instead).
                camera: CameraConfig {
                    yaw_deg: 70.0,
                    distance_m: Some(OCCLUSION_DISTANCE_M),
                    ..CameraConfig::default()
                },
                ..walk_config(base)
            },
        ),
        "crossing" => {
            let motion = crossing_motion(&read(HOP_FILE)?.skeleton, &set, 5.0)?;
            let mut colours = set.colours();
            // Both hands the same colour, different from their elbows.
            let (l, r) = (set.find("l_hand"), set.find("r_hand"));
            if let (Some(l), Some(r)) = (l, r) {
                colours[r] = colours[l];
                for n in set.neighbours(r) {
                    if colours[n] == colours[r] {
                        colours[n] = colours[set.neighbours(l)[0]];
                    }
                }
            }
            (
                motion,
                SceneConfig {
                    duration_s: Some(4.0),
                    colours: Some(colours),
                    ..base
                },
            )
        }
        "dropout" => {
            let fps = base.fps;
            let at = |s: f64| (s * fps).round() as usize;
            let mut dropouts = vec![Dropout {
                marker: "l_hand".into(),
                first_frame: at(1.8),
                last_frame: at(1.8) + 9,
            }];
            let second = if set.find("r_knee").is_some() {
                "r_knee"
            } else {
                "r_elbow"
            };
            dropouts.push(Dropout {
                marker: second.into(),
                first_frame: at(2.4),
                last_frame: at(2.4) + 24,
            });
            (
                read(WALK_FILE)?,
                SceneConfig {
                    dropouts,
                    ..walk_config(base)
                },
            )
        }
        "distractor" => {
            let cfg = walk_config(base);
            let d = Distractor {
                // Near the right hand's path, in the palette's white-yellow: a lamp in shot.
                x: 0.5 * f64::from(cfg.width) + 110.0,
                y: 0.5 * f64::from(cfg.height) + 20.0,
                radius_px: 7.0,
                colour: [255, 250, 235],
                first_frame: (1.2 * cfg.fps) as usize,
                last_frame: usize::MAX,
            };
            (
                read(WALK_FILE)?,
                SceneConfig {
                    distractors: vec![d],
                    ..cfg
                },
            )
        }
        "noise_blur" => (
            read(HOP_FILE)?,
            SceneConfig {
                start_s: 1.2,
                duration_s: Some(3.0),
                noise_sigma: 6.0,
                blur_subframes: 5,
                ..base
            },
        ),
        other => return Err(SynthError::UnknownScene(other.into())),
    };
    Ok(Scene {
        name: name.into(),
        motion,
        config,
    })
}

/// The walking part of the CMU walk (it starts with a dance-like turn and a crouch).
fn walk_config(base: SceneConfig) -> SceneConfig {
    SceneConfig {
        start_s: 4.2,
        duration_s: Some(3.0),
        ..base
    }
}

/// 120 fps, the CMU capture rate, so procedural clips resample like real ones.
const PROCEDURAL_FPS: f64 = 120.0;

/// Motion built from the T-pose by turning the upper arms and forearms in world space.
/// `arm(t)` gives (left shoulder, left elbow, right shoulder, right elbow) world rotations.
fn procedural(
    skeleton: &Skeleton,
    set: &MarkerSet,
    seconds: f64,
    arm: impl Fn(f64) -> [DQuat; 4],
) -> Result<Motion, SynthError> {
    let sites = set.resolve(skeleton, None)?;
    let tpose = actor::tpose(skeleton, set, &sites);
    let world = skeleton.world_transforms(&tpose);
    let joint = |name: &str| -> Result<usize, SynthError> {
        let m = set
            .find(name)
            .ok_or_else(|| SynthError::Motion(format!("marker set has no {name}")))?;
        sites[m]
            .first()
            .copied()
            .ok_or_else(|| SynthError::Motion(format!("{name} has no joint")))
    };
    let joints = [
        joint("l_shoulder")?,
        joint("l_elbow")?,
        joint("r_shoulder")?,
        joint("r_elbow")?,
    ];
    let n = (seconds * PROCEDURAL_FPS).round() as usize + 1;
    let frames = (0..n)
        .map(|i| {
            let r = arm(i as f64 / PROCEDURAL_FPS);
            let mut pose: Pose = tpose.clone();
            for side in 0..2 {
                let (sh, el) = (joints[2 * side], joints[2 * side + 1]);
                let (r_sh, r_el) = (r[2 * side], r[2 * side + 1]);
                let parent = skeleton
                    .joint(sh)
                    .parent
                    .map(|p| world[p].rotation)
                    .unwrap_or(DQuat::IDENTITY);
                // The shoulder turns the whole arm; the elbow turns the forearm in the T-pose
                // frame, so its local rotation does not depend on the shoulder's.
                pose.rotations[sh] = parent.conjugate() * r_sh * world[sh].rotation;
                let el_parent = skeleton
                    .joint(el)
                    .parent
                    .map(|p| world[p].rotation)
                    .unwrap_or(DQuat::IDENTITY);
                pose.rotations[el] = el_parent.conjugate() * r_el * world[el].rotation;
                // Joints between shoulder and elbow (none on the CMU rigs) keep the T-pose.
            }
            pose
        })
        .collect();
    Ok(Motion {
        skeleton: skeleton.clone(),
        frame_time: 1.0 / PROCEDURAL_FPS,
        frames,
    })
}

/// Arm-heavy motion: raising, swinging forward and back, bending the elbows, each arm at its
/// own rhythm.
pub fn arms_motion(
    skeleton: &Skeleton,
    set: &MarkerSet,
    seconds: f64,
) -> Result<Motion, SynthError> {
    procedural(skeleton, set, seconds, |t| {
        let tau = std::f64::consts::TAU;
        // Left arm: abduction about +z (raises +x toward +y), swing about -y (toward the camera).
        let l_abd = 55f64.to_radians() * (tau * 0.45 * t).sin();
        let l_swing = 40f64.to_radians() * (tau * 0.3 * t + 0.5).sin();
        let l_bend = 70f64.to_radians() * 0.5 * (1.0 - (tau * 0.6 * t).cos());
        let r_abd = 50f64.to_radians() * (tau * 0.37 * t + 1.0).sin();
        let r_swing = 45f64.to_radians() * (tau * 0.25 * t + 2.0).sin();
        let r_bend = 80f64.to_radians() * 0.5 * (1.0 - (tau * 0.5 * t + 0.7).cos());
        [
            DQuat::from_rotation_z(l_abd) * DQuat::from_rotation_y(-l_swing),
            DQuat::from_rotation_y(-l_bend),
            DQuat::from_rotation_z(-r_abd) * DQuat::from_rotation_y(r_swing),
            DQuat::from_rotation_y(r_bend),
        ]
    })
}

/// Jumping-jack arms that clap above the head, then cross past each other (the left hand a
/// little in front), in the image plane so the same-colour hands really cross in the picture.
pub fn crossing_motion(
    skeleton: &Skeleton,
    set: &MarkerSet,
    seconds: f64,
) -> Result<Motion, SynthError> {
    procedural(skeleton, set, seconds, |t| {
        let tau = std::f64::consts::TAU;
        // Abduction goes -60° (down by the sides) → peak and back every 1.6 s; odd beats clap
        // (hands meet at 109°), even beats cross (127°).
        let beat = (t / 1.6).floor() as i64;
        let phase = (t / 1.6).fract();
        let peak = if beat % 2 == 0 { 109.0 } else { 127.0 };
        let lift = 0.5 * (1.0 - (tau * phase).cos());
        let abd = (-60.0 + (peak + 60.0) * lift).to_radians();
        let forward = if beat % 2 == 0 {
            0.0
        } else {
            12f64.to_radians() * lift
        };
        [
            DQuat::from_rotation_z(abd) * DQuat::from_rotation_y(-forward),
            DQuat::IDENTITY,
            // Only the left arm swings forward, so the hands pass at different depths.
            DQuat::from_rotation_z(-abd),
            DQuat::IDENTITY,
        ]
    })
}
