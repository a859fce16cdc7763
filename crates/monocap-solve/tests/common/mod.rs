//! Shared by the tests and the accuracy example: ground truth from the renderer (no pixels
//! drawn: the renderer's own marker positions and camera), tracks built from it, and the
//! comparison of a solution with the truth.
#![allow(dead_code)]

use monocap_core::MarkerSet;
use monocap_core::angles::{depth_deg, in_plane_deg};
use monocap_core::glam::DVec3;
use monocap_solve::Solution;
use monocap_synth::{Renderer, scenes};
use monocap_track::{TrackPoint, TrackState, Tracks};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use std::path::PathBuf;

/// The CMU BVH folder of ../shared/data (a skip, or a failure under MONOCAP_REQUIRE_TOOLS=1).
pub fn bvh_dir() -> Option<PathBuf> {
    monocap_testkit::shared_data("bvh")
}

/// One marker's truth in one frame.
#[derive(Clone, Copy, Debug)]
pub struct Truth {
    pub x: f64,
    pub y: f64,
    pub cam: DVec3,
}

/// A scene's renderer and per-frame truth (marker set order).
pub struct Scene {
    pub renderer: Renderer,
    pub truth: Vec<Vec<Truth>>,
    pub set: MarkerSet,
}

/// Builds scene `name` for `markers`, optionally cut to `seconds` of motion after the init.
pub fn scene(name: &str, markers: &str, seconds: Option<f64>) -> Option<Scene> {
    scene_with(name, markers, |cfg| {
        if let Some(sec) = seconds {
            cfg.duration_s = Some(sec);
        }
    })
}

/// Builds scene `name` for `markers` with its configuration changed by `edit` (a variant of a
/// standard scene: another view, another stretch of the motion).
pub fn scene_with(
    name: &str,
    markers: &str,
    edit: impl FnOnce(&mut monocap_synth::SceneConfig),
) -> Option<Scene> {
    let dir = bvh_dir()?;
    let s = scenes::scene(name, markers, &dir).expect("scene");
    let mut cfg = s.config;
    edit(&mut cfg);
    let set = cfg.marker_set.clone();
    let renderer = Renderer::new(&s.motion, cfg).expect("renderer");
    let fps = renderer.config().fps;
    let cam = renderer.camera().clone();
    let truth = (0..renderer.frame_count())
        .map(|i| {
            renderer
                .marker_world(i as f64 / fps)
                .into_iter()
                .map(|w| {
                    let c = cam.to_camera(w);
                    let (x, y) = cam.project(c).unwrap_or((f64::NAN, f64::NAN));
                    Truth { x, y, cam: c }
                })
                .collect()
        })
        .collect();
    Some(Scene {
        renderer,
        truth,
        set,
    })
}

/// Tracks from the truth with Gaussian pixel noise of `sigma_px` on the positions and on the
/// markers' apparent radii (all points `tracked`; the radii's noise has its own stream, so the
/// positions are what they were before the tracks carried radii).
pub fn tracks(scene: &Scene, sigma_px: f64, seed: u64) -> Tracks {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut rng_r = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x005e_ed0f_5a11);
    let normal = Normal::new(0.0, sigma_px.max(1e-12)).expect("normal");
    let focal = scene.renderer.camera().focal_px;
    let radius_m = scene.renderer.config().marker_radius_m;
    let frames = scene
        .truth
        .iter()
        .map(|row| {
            row.iter()
                .map(|t| {
                    let (dx, dy) = if sigma_px > 0.0 {
                        (normal.sample(&mut rng), normal.sample(&mut rng))
                    } else {
                        (0.0, 0.0)
                    };
                    // The width of a small sphere's image: f·R over its depth (off the
                    // optical axis its image is an ellipse longer along the radial direction).
                    let r = focal * radius_m / -t.cam.z;
                    TrackPoint {
                        x: t.x + dx,
                        y: t.y + dy,
                        state: TrackState::Tracked,
                        radius_px: Some(r + normal.sample(&mut rng_r)),
                    }
                })
                .collect()
        })
        .collect();
    Tracks {
        markers: scene.set.markers.iter().map(|m| m.name.clone()).collect(),
        fps: scene.renderer.config().fps,
        frames,
    }
}

/// Limb lengths (px) in frame 0 of the tracks, as the tracker's calibration measures them.
pub fn init_lengths(tracks: &Tracks, set: &MarkerSet) -> Vec<f64> {
    let f = &tracks.frames[0];
    set.limbs
        .iter()
        .map(|l| (f[l.child].x - f[l.parent].x).hypot(f[l.child].y - f[l.parent].y))
        .collect()
}

/// The solver config matching a scene's camera size.
pub fn config(scene: &Scene) -> monocap_solve::SolveConfig {
    let c = scene.renderer.config();
    monocap_solve::SolveConfig {
        image_size: (c.width, c.height),
        ..Default::default()
    }
}

/// Accuracy figures of one solve against the truth.
#[derive(Clone, Debug, Default)]
pub struct Metrics {
    pub in_plane_mae: f64,
    pub depth_mae: f64,
    pub sign_ok: f64,
    pub sign_frames: usize,
    pub dir_median: f64,
    pub dir_p90: f64,
    pub mpjpe_mm: f64,
}

/// Root of a marker set for MPJPE: the hip midpoint (full12) or the hip marker (upper7).
fn root(set: &MarkerSet, p: &[DVec3]) -> DVec3 {
    match (set.find("l_hip"), set.find("r_hip"), set.find("hip")) {
        (Some(l), Some(r), _) => 0.5 * (p[l] + p[r]),
        (_, _, Some(h)) => p[h],
        _ => p[0],
    }
}

fn percentile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let i = ((v.len() - 1) as f64 * q).round() as usize;
    v[i]
}

/// Compares from frame `from` on (skip the init T-pose, where everything is trivially right).
pub fn evaluate(scene: &Scene, sol: &Solution, from: usize) -> Metrics {
    let set = &scene.set;
    let (mut ip, mut dp, mut cnt) = (0.0, 0.0, 0usize);
    let (mut ok, mut sf) = (0usize, 0usize);
    let mut dirs = Vec::new();
    let (mut mp, mut mc) = (0.0, 0usize);
    for t in from..scene.truth.len() {
        let tr = &scene.truth[t];
        for (k, l) in set.limbs.iter().enumerate() {
            let a = sol.angles[t * set.limbs.len() + k];
            let (p, c) = (tr[l.parent], tr[l.child]);
            let t_ip = in_plane_deg(c.x - p.x, c.y - p.y);
            let v_true = c.cam - p.cam;
            let t_dp = depth_deg(v_true);
            let mut d = (a.in_plane_deg - t_ip).abs();
            if d > 180.0 {
                d = 360.0 - d;
            }
            ip += d;
            dp += (a.depth_deg - t_dp).abs();
            cnt += 1;
            if t_dp.abs() > 15.0 {
                sf += 1;
                if a.depth_deg.signum() == t_dp.signum() {
                    ok += 1;
                }
            }
            let v = sol.joints_cam[t][l.child] - sol.joints_cam[t][l.parent];
            dirs.push(v.angle_between(v_true).to_degrees());
        }
        let truth_cam: Vec<DVec3> = tr.iter().map(|x| x.cam).collect();
        let (rs, rt) = (root(set, &sol.joints_cam[t]), root(set, &truth_cam));
        for (s, g) in sol.joints_cam[t].iter().zip(&truth_cam) {
            mp += ((*s - rs) - (*g - rt)).length();
            mc += 1;
        }
    }
    Metrics {
        in_plane_mae: ip / cnt.max(1) as f64,
        depth_mae: dp / cnt.max(1) as f64,
        sign_ok: ok as f64 / sf.max(1) as f64,
        sign_frames: sf,
        dir_median: percentile(&mut dirs.clone(), 0.5),
        dir_p90: percentile(&mut dirs, 0.9),
        mpjpe_mm: 1000.0 * mp / mc.max(1) as f64,
    }
}

/// Frames of the init T-pose and blend (skipped by `evaluate`).
pub fn init_frames(scene: &Scene) -> usize {
    let c = scene.renderer.config();
    ((c.init_s + c.blend_s) * c.fps).round() as usize
}

/// `motion` without the scene's init pose and blend ([`init_frames`]): the frames a key-frame
/// fraction is fair on (still frames need almost no keys).
pub fn after_init(scene: &Scene, motion: &monocap_core::Motion) -> monocap_core::Motion {
    monocap_core::Motion {
        frames: motion.frames[init_frames(scene).min(motion.frames.len())..].to_vec(),
        ..motion.clone()
    }
}

impl Metrics {
    /// The table cells after the frame count: in-plane, depth, sign, direction median and p90,
    /// MPJPE (the accuracy and tracked examples print the same columns).
    pub fn cells(&self) -> String {
        format!(
            "{:.2} | {:.2} | {:.1} % of {} | {:.2} | {:.2} | {:.1}",
            self.in_plane_mae,
            self.depth_mae,
            100.0 * self.sign_ok,
            self.sign_frames,
            self.dir_median,
            self.dir_p90,
            self.mpjpe_mm
        )
    }
}

/// The scene's true motion at its frame rate (the renderer's pose of every frame).
pub fn true_motion(scene: &Scene) -> monocap_core::Motion {
    let r = &scene.renderer;
    let fps = r.config().fps;
    monocap_core::Motion {
        skeleton: r.skeleton().clone(),
        frame_time: 1.0 / fps,
        frames: (0..r.frame_count())
            .map(|i| r.pose_at(i as f64 / fps))
            .collect(),
    }
}

/// Keys per joint (those `keep` accepts) as a percentage of the frames, with the max and mean
/// error, one line.
pub fn key_line(
    k: &monocap_solve::KeyedMotion,
    original: &monocap_core::Motion,
    keep: impl Fn(&str) -> bool,
) -> String {
    k.stats(original)
        .iter()
        .filter(|s| keep(&s.joint))
        .map(|s| {
            format!(
                "{} {:.0}% (max {:.2}°, mean {:.3}°)",
                s.joint,
                100.0 * s.keys as f64 / s.frames as f64,
                s.max_error_deg,
                s.mean_error_deg
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// The scene rendered, labelled from frame 0, tracked by the real tracker and gap-filled as
/// `monocap capture` does: the tracks and the calibration's limb lengths (px).
pub fn tracked(scene: &Scene) -> (Tracks, Vec<f64>) {
    let r = &scene.renderer;
    let images: Vec<_> = (0..r.frame_count()).map(|i| r.render(i).image).collect();
    let cal = monocap_track::label_init(
        &images[0],
        0,
        &scene.set,
        &monocap_track::LabelConfig::default(),
    )
    .expect("label");
    let run = monocap_track::track_all(
        images.iter(),
        &cal,
        &monocap_track::TrackConfig {
            fps: r.config().fps,
            ..Default::default()
        },
        &[],
    )
    .expect("track");
    let mut tracks = run.tracks;
    monocap_track::fill_gaps(
        &mut tracks,
        &scene.set,
        monocap_track::DEFAULT_MAX_GAP_FRAMES,
    );
    (tracks, cal.limb_lengths_px)
}
