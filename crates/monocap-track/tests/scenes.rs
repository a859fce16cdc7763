//! Tracking the renderer's named scenes, asserted against the renderer's ground truth only.
//!
//! Heavy: run with `cargo test -p monocap-track --release`. Skipped (with a note) when
//! ../shared/data/bvh is absent.

mod common;

use monocap_core::RgbImage;
use monocap_synth::{FrameTruth, Renderer, SceneConfig, Scratch, scenes};
use monocap_track::{
    Calibration, LabelConfig, TrackConfig, TrackPoint, TrackState, Tracker, label_init,
};
use std::path::PathBuf;

/// The CMU BVH files of ../shared/data (a skip, or a failure under MONOCAP_REQUIRE_TOOLS=1).
fn bvh_dir() -> Option<PathBuf> {
    monocap_testkit::shared_data("bvh")
}

/// A marker counts as visible for identity checks when this much of its disc is drawn.
const VISIBLE: f64 = 0.5;
/// A tracked point this close to its own marker's truth is right whatever else is near: a
/// marker radius at the default camera (~7 px; a half-hidden marker's visible part has its
/// centroid up to about a radius off), plus 2 px.
const IDENTITY_TOLERANCE_PX: f64 = 9.0;

#[derive(Debug, Default)]
struct Report {
    frames: usize,
    /// Frames x markers where a visible marker's measured point was nearer another visible
    /// marker's truth than its own (and more than IDENTITY_TOLERANCE_PX from its own).
    identity_errors: Vec<(usize, String, f64)>,
    lost: usize,
    /// Visible (> VISIBLE) marker-frames not in state tracked.
    visible_untracked: usize,
    /// RMSE over isolated, fully visible, tracked marker-frames.
    clean_rmse: f64,
    clean_samples: usize,
    /// Largest error of a tracked point on a visible marker.
    max_tracked_error: f64,
    states: [usize; 5],
    help: usize,
    /// Help requests that need a correction (lost, identity doubtful), not just a look.
    corrections: usize,
    /// Measured points more than IDENTITY_TOLERANCE_PX from their own marker's truth, hidden
    /// markers included (a hidden marker measured on another's blob is wrong too); for a
    /// marker partly out of the frame, from the nearest image point to its truth (its visible
    /// part is what the tracker sees).
    measured_off: usize,
    /// Unmeasured (predicted, occluded) marker-frames and the sum of their distances (px) from
    /// the truth: how well a hidden marker is carried.
    unseen: usize,
    unseen_error: f64,
    /// Points reported outside the image (a hidden marker's guess must stay in it: a correction
    /// of it could not be given there).
    outside: usize,
}

impl Report {
    /// Mean distance (px) of an unmeasured point from its marker's truth.
    fn unseen_mean(&self) -> f64 {
        self.unseen_error / self.unseen.max(1) as f64
    }
}

fn render_all(r: &Renderer) -> (Vec<RgbImage>, Vec<FrameTruth>) {
    let mut scratch = Scratch::default();
    let cfg = r.config();
    let mut frames = Vec::new();
    let mut truths = Vec::new();
    for i in 0..r.frame_count() {
        let mut im = RgbImage::new(cfg.width, cfg.height).unwrap();
        truths.push(r.render_into(i, &mut im, &mut scratch));
        frames.push(im);
    }
    (frames, truths)
}

fn run(name: &str, set: &str, tweak: impl FnOnce(&mut SceneConfig)) -> Option<Report> {
    run_frames(name, set, tweak, |_| {})
}

/// The render encoded as H.264 High (libx264, B-frames, crf 18: the capture bench's MP4s) by
/// the ffmpeg CLI and decoded by monocap-video's own decoder; `None` (the test skips) without
/// ffmpeg.
fn through_h264(frames: &mut Vec<RgbImage>, fps: f64) -> Option<()> {
    if !monocap_testkit::have_tool("ffmpeg", "-version") {
        return None;
    }
    let (w, h) = (frames[0].width(), frames[0].height());
    let path = std::env::temp_dir().join(format!("monocap-track-h264-{}.mp4", std::process::id()));
    let mut enc = monocap_video::FfmpegWriter::with_args(
        &path,
        w,
        h,
        monocap_video::Rational::new(fps.round() as u32, 1),
        monocap_video::FfmpegFormat::H264Mp4 { crf: 18 },
        &["-profile:v", "high", "-bf", "3", "-preset", "medium"],
        &monocap_video::FfmpegLocation::Auto,
    )
    .expect("start ffmpeg");
    for f in frames.iter() {
        enc.write_frame(f).expect("encode");
    }
    enc.finish().expect("finish the MP4");
    let mut src = monocap_video::open(&path).expect("open the MP4");
    frames.clear();
    while let Some(f) = src.next_frame().expect("decode") {
        frames.push(f.image);
    }
    let _ = std::fs::remove_file(&path);
    Some(())
}

fn run_frames(
    name: &str,
    set: &str,
    tweak: impl FnOnce(&mut SceneConfig),
    post: impl Fn(&mut RgbImage),
) -> Option<Report> {
    run_video(name, set, tweak, |frames, _| {
        frames.iter_mut().for_each(&post);
        Some(())
    })
}

/// [`run_frames`] with the whole rendered sequence passed through `video` (frames, fps) before
/// tracking; `None` from it skips.
fn run_video(
    name: &str,
    set: &str,
    tweak: impl FnOnce(&mut SceneConfig),
    video: impl FnOnce(&mut Vec<RgbImage>, f64) -> Option<()>,
) -> Option<Report> {
    let dir = bvh_dir()?;
    let scene = scenes::scene(name, set, &dir).expect("scene");
    let mut cfg = scene.config.clone();
    tweak(&mut cfg);
    let r = Renderer::new(&scene.motion, cfg).expect("renderer");
    let (mut frames, truths) = render_all(&r);
    video(&mut frames, r.config().fps)?;
    assert_eq!(frames.len(), truths.len(), "{name}: frames decoded");
    let cal = label_init(&frames[0], 0, r.marker_set(), &LabelConfig::default()).expect("label");
    check_labels(&cal, &truths[0]);
    let mut tracker = Tracker::new(
        cal,
        TrackConfig {
            fps: r.config().fps,
            ..TrackConfig::default()
        },
    );
    let mut out: Vec<Vec<TrackPoint>> = Vec::new();
    for f in &frames {
        out.push(tracker.step(f).to_vec());
    }
    let rep = score(
        &out,
        &truths,
        r.marker_set(),
        (r.config().width, r.config().height),
    );
    let rep = Report {
        help: tracker.help_requests().len(),
        corrections: tracker
            .help_requests()
            .iter()
            .filter(|h| h.kind.needs_correction())
            .count(),
        ..rep
    };
    println!(
        "{name}/{set}: {} frames, clean RMSE {:.3} px over {} samples, max tracked error {:.2} px, \
         identity errors {} (measured off {}), lost {}, visible-but-untracked {}, states {:?} (tracked, predicted, \
         occluded, lost, manual), help requests {} ({} to correct), search {:?}",
        rep.frames,
        rep.clean_rmse,
        rep.clean_samples,
        rep.max_tracked_error,
        rep.identity_errors.len(),
        rep.measured_off,
        rep.lost,
        rep.visible_untracked,
        rep.states,
        rep.help,
        rep.corrections,
        tracker.stats()
    );
    // MONOCAP_TRACK_DEBUG=dir writes overlays (tracks + green truth crosses) of error frames.
    if let Some(dir) = std::env::var_os("MONOCAP_TRACK_DEBUG") {
        let dir = PathBuf::from(dir);
        let first = rep.identity_errors.first().map_or(0, |e| e.0);
        for f in first.saturating_sub(10)..(first + 3).min(frames.len()) {
            if rep.identity_errors.is_empty() {
                break;
            }
            let mut im = monocap_track::io::draw_overlay(&frames[f], r.marker_set(), &out[f]);
            for t in &truths[f].markers {
                monocap_track::io::draw_line(&mut im, t.x - 4.0, t.y, t.x + 4.0, t.y, [0, 255, 0]);
                monocap_track::io::draw_line(&mut im, t.x, t.y - 4.0, t.x, t.y + 4.0, [0, 255, 0]);
            }
            let _ = monocap_track::io::write_png(&im, &dir.join(format!("{name}_{set}_{f}.png")));
        }
    }
    // MONOCAP_TRACK_TRACE=marker prints that marker's track beside its truth.
    if let Ok(m) = std::env::var("MONOCAP_TRACK_TRACE")
        && let Some(k) = r.marker_set().find(&m)
    {
        for (f, (p, t)) in out.iter().zip(&truths).enumerate() {
            let t = t.markers[k];
            println!(
                "  {f}: {:?} ({:.1}, {:.1}) truth ({:.1}, {:.1}) vis {:.2}",
                p[k].state, p[k].x, p[k].y, t.x, t.y, t.visible
            );
        }
    }
    for e in rep.identity_errors.iter().take(10) {
        println!(
            "  identity error: frame {} {} ({:.1} px from own truth)",
            e.0, e.1, e.2
        );
    }
    Some(rep)
}

fn check_labels(cal: &Calibration, truth: &FrameTruth) {
    for (i, p) in cal.init_positions.iter().enumerate() {
        let t = truth.markers[i];
        let e = (p[0] - t.x).hypot(p[1] - t.y);
        assert!(
            e < 1.0,
            "init label {}: {e:.2} px from truth",
            cal.marker_set.markers[i].name
        );
    }
}

fn score(
    out: &[Vec<TrackPoint>],
    truths: &[FrameTruth],
    set: &monocap_core::MarkerSet,
    (width, height): (u32, u32),
) -> Report {
    let mut rep = Report {
        frames: out.len(),
        ..Report::default()
    };
    let mut se = 0.0;
    for (f, (pts, tr)) in out.iter().zip(truths).enumerate() {
        for (m, p) in pts.iter().enumerate() {
            let k = TrackState::ALL.iter().position(|s| *s == p.state).unwrap();
            rep.states[k] += 1;
            if p.state == TrackState::Lost {
                rep.lost += 1;
            }
            let inside = |v: f64, n: u32| (0.0..=f64::from(n) - 1.0).contains(&v);
            if !(inside(p.x, width) && inside(p.y, height)) {
                rep.outside += 1;
            }
            let t = tr.markers[m];
            let own = (p.x - t.x).hypot(p.y - t.y);
            let (ex, ey) = (
                t.x.clamp(0.0, f64::from(width) - 1.0),
                t.y.clamp(0.0, f64::from(height) - 1.0),
            );
            if p.state.is_measured() && (p.x - ex).hypot(p.y - ey) > IDENTITY_TOLERANCE_PX {
                rep.measured_off += 1;
            }
            if !p.state.is_measured() {
                rep.unseen += 1;
                rep.unseen_error += own;
            }
            if t.visible <= VISIBLE {
                continue;
            }
            if p.state != TrackState::Tracked {
                rep.visible_untracked += 1;
            } else {
                rep.max_tracked_error = rep.max_tracked_error.max(own);
            }
            let nearest_other = tr
                .markers
                .iter()
                .enumerate()
                .filter(|(j, o)| *j != m && o.visible > VISIBLE)
                .map(|(_, o)| (p.x - o.x).hypot(p.y - o.y))
                .fold(f64::INFINITY, f64::min);
            // Identity: a measured point must sit on its own marker, never on another one.
            // (Unmeasured points are counted in `visible_untracked` instead.)
            if p.state.is_measured() && own > IDENTITY_TOLERANCE_PX && nearest_other < own {
                rep.identity_errors
                    .push((f, set.markers[m].name.clone(), own));
            }
            // Clean centroid accuracy: fully visible, tracked, no other marker within 4 radii
            // (about 30 px at the default camera).
            let isolated = tr
                .markers
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != m)
                .all(|(_, o)| (o.x - t.x).hypot(o.y - t.y) > 30.0);
            if t.visible >= 0.999 && isolated && p.state == TrackState::Tracked {
                se += own * own;
                rep.clean_samples += 1;
            }
        }
    }
    rep.clean_rmse = (se / rep.clean_samples.max(1) as f64).sqrt();
    rep
}

fn assert_clean(rep: &Report, what: &str) {
    assert_tracked(rep, what, 0);
}

/// No more than `identity_errors` identity errors (nor measured points off their own marker,
/// hidden ones included), nothing lost, and few visible markers left unmeasured.
fn assert_tracked(rep: &Report, what: &str, identity_errors: usize) {
    assert!(
        rep.identity_errors.len() <= identity_errors,
        "{what}: identity errors {:?}",
        &rep.identity_errors[..rep.identity_errors.len().min(10)]
    );
    // A hidden marker measured on another's blob is as wrong, though the identity count
    // (visible markers only) does not see it.
    assert!(
        rep.measured_off <= identity_errors,
        "{what}: {} measured points off their own marker",
        rep.measured_off
    );
    assert_eq!(rep.lost, 0, "{what}: lost frames");
    // Visible markers left unmeasured (half-hidden behind a limb, merged with a same-coloured
    // one) must stay rare: under 5 % of all marker-frames.
    let total: usize = rep.states.iter().sum();
    assert!(
        rep.visible_untracked * 20 < total,
        "{what}: {} of {total} visible marker-frames not tracked",
        rep.visible_untracked
    );
}

#[test]
fn walk_full12_and_upper7() {
    for set in ["full12", "upper7"] {
        let Some(rep) = run("walk", set, |_| {}) else {
            return;
        };
        assert_clean(&rep, &format!("walk/{set}"));
        assert!(
            rep.clean_rmse <= 0.25,
            "walk/{set}: clean RMSE {}",
            rep.clean_rmse
        );
        assert!(
            rep.clean_samples > 300,
            "walk/{set}: {} clean samples",
            rep.clean_samples
        );
    }
}

fn both_sets(name: &str, extra: impl Fn(&Report, &str)) {
    for set in ["full12", "upper7"] {
        let Some(rep) = run(name, set, |_| {}) else {
            return;
        };
        let what = format!("{name}/{set}");
        assert_clean(&rep, &what);
        extra(&rep, &what);
    }
}

#[test]
fn hop() {
    both_sets("hop", |_, _| {});
}

#[test]
fn arms() {
    both_sets("arms", |_, _| {});
}

#[test]
fn fast_motion() {
    both_sets("fast", |_, _| {});
}

#[test]
fn occlusion() {
    // A hidden marker rides with the neighbour it moved with most rigidly, and is held only to
    // neighbours found this frame. Carried by the first neighbour found, the near hip rode with
    // its swinging knee, 30 px off for 15 frames: the unseen points were 14.4 px off on
    // average (full12), 13.0 with the rigid carrier alone, 12.0 with both. A marker vanishing
    // next to another one is reported at it (the far hip behind the hand at the closing stand,
    // the far shoulder behind the near one): 12.2 → 10.8 px, upper7 16.8 → 12.8.
    both_sets("occlusion", |rep, what| {
        println!(
            "{what}: unseen points {:.1} px off on average",
            rep.unseen_mean()
        );
        assert!(rep.unseen > 0, "{what}: nothing was hidden");
        // upper7 has no knees or second hip to ride with.
        let bound = if what.ends_with("upper7") { 14.0 } else { 11.5 };
        assert!(
            rep.unseen_mean() < bound,
            "{what}: unseen points {:.1} px off on average",
            rep.unseen_mean()
        );
    });
}

#[test]
fn a_hand_resting_against_the_hip_leaves_the_hip_tracked() {
    // The walk run on to its end (the capture bench's 12 s timing clip): the actor stops with
    // the left hand hanging against the left hip, and their markers (red, green) make one blob
    // by brightness whose mixed colour is neither's. The hip went unmeasured from frame 83
    // (71 % of it visible) and was lost at frame 183, a help request; split by colour, it stays
    // tracked, its visible part's centroid 1.3 px from its centre on average.
    let Some(rep) = run("walk", "full12", |c| c.duration_s = Some(12.0)) else {
        return;
    };
    assert_clean(&rep, "walk to its end");
    assert_eq!(rep.corrections, 0, "walk to its end: corrections asked for");
    assert!(
        rep.visible_untracked <= 5,
        "walk to its end: {} visible marker-frames not tracked",
        rep.visible_untracked
    );
}

#[test]
fn a_blob_on_a_briefly_hidden_markers_guess_stays_its_own() {
    // The occlusion walk from other views. From a yaw of 40° (motion from 3.6 s) the right
    // hand passes in front of the left hip (the same colour), hiding it for two frames, then
    // goes behind the body itself: its blob gone, the hand took the hip's, 16 px off its own
    // prediction and 0.3 px off the hip's, and the two swapped for the rest of the take (29
    // identity errors). From −50° (4.2 s) the left foot, hidden two frames, took the hidden
    // left hand's blob (the same colour) 88 px off its own guess: 5 measured points on the
    // wrong marker, which the identity count (visible markers only) does not see. From −60°
    // (5 s) the left elbow, hidden four frames, took a sliver of the right hip's blob 25 px
    // off its own guess while the hip, unseen one frame, was predicted 5.8 px (2.1 radii) from
    // it: 2 measured points on the wrong marker.
    for (yaw, start) in [(40.0, 3.6), (-50.0, 4.2), (-60.0, 5.0)] {
        let Some(rep) = run("occlusion", "full12", |c| {
            c.camera.yaw_deg = yaw;
            c.start_s = start;
        }) else {
            return;
        };
        assert_tracked(&rep, &format!("occlusion from {yaw}°, {start} s"), 0);
    }
}

#[test]
fn markers_leaving_the_frame_are_reported_inside_it() {
    // A close camera: the walk's hands and feet leave a 320x240 frame. A hand that vanished
    // next to another marker was reported where that one was plus its offset, past the edge
    // (x 328.7 of 319), so its place could not be corrected.
    let Some(rep) = run("walk", "full12", |c| {
        c.width = 320;
        c.height = 240;
        c.camera.distance_m = Some(2.5);
    }) else {
        return;
    };
    assert!(rep.unseen > 0, "nothing left the frame");
    assert_eq!(rep.outside, 0, "points outside the image");
    // Close, a marker's blob grows with its nearness: the right elbow's round blob, 1.7
    // markers big, was taken for two, and the left knee, leaving the frame below, shared it
    // from 220 px away for five frames; a hip predicted past the right edge took a hand's blob
    // at the top.
    assert_eq!(
        rep.measured_off, 0,
        "measured points off their own marker (or its visible part)"
    );
}

#[test]
fn occlusion_in_4_2_0_chroma() {
    // The three-quarter walk's markers are ~3 px in radius, and at half chroma resolution the
    // hidden far hand, carried past the near hip of the same colour, took the hip's blob when
    // the hip reappeared: a tie, now broken against the marker none of whose neighbours can
    // check its guess (UNANCHORED_COST). Without it: 29 identity errors, and 56 marker-frames
    // measured more than IDENTITY_TOLERANCE_PX from their own truth (hidden ones included:
    // at this scale that tolerance is three marker radii, so it is counted too).
    for set in ["full12", "upper7"] {
        let Some(rep) = run_frames("occlusion", set, |_| {}, common::through_420) else {
            return;
        };
        let what = format!("occlusion/{set} in 4:2:0");
        assert_tracked(&rep, &what, 2);
        assert!(
            rep.measured_off <= 10,
            "{what}: {} measured points off their own marker",
            rep.measured_off
        );
    }
}

#[test]
fn occlusion_in_h264() {
    // Through a real H.264 encoder the foot swinging 40 px a frame left its tight gate, and the
    // hand hidden two frames (its gate grown past 250 px) took the foot's blob first: the two
    // swapped for the rest of the take (the capture bench's MP4 row had 20 identity errors).
    // Markers unseen last frame are now left out of the tight stage, so the foot competes with
    // the hand in the wide one, on cost.
    let Some(rep) = run_video("occlusion", "full12", |_| {}, through_h264) else {
        return;
    };
    assert_tracked(&rep, "occlusion/full12 in H.264", 0);
}

#[test]
fn same_colour_hands_crossing() {
    both_sets("crossing", |_, _| {});
}

#[test]
fn dropouts_10_and_25_frames() {
    both_sets("dropout", |rep, what| {
        // The forced dropouts must show as unseen frames, not as measurements of something else.
        assert!(
            rep.states[2] >= 20,
            "{what}: occluded count {:?}",
            rep.states
        );
    });
}

#[test]
fn distractor_light() {
    both_sets("distractor", |_, _| {});
}

#[test]
fn noise_and_motion_blur() {
    both_sets("noise_blur", |rep, what| {
        assert!(rep.clean_rmse < 0.5, "{what}: RMSE {}", rep.clean_rmse);
    });
}

/// ripgrep's SearcherTester idea: windowed search and full-frame search must give identical
/// tracks (the windows only skip pixels that cannot matter).
#[test]
fn windowed_and_full_frame_search_agree() {
    let Some(dir) = bvh_dir() else { return };
    for name in ["walk", "fast"] {
        let scene = scenes::scene(name, "full12", &dir).expect("scene");
        let r = Renderer::new(&scene.motion, scene.config.clone()).expect("renderer");
        let (frames, _) = render_all(&r);
        let cal = label_init(&frames[0], 0, r.marker_set(), &LabelConfig::default()).unwrap();
        let run = |windowed: bool| {
            let cfg = TrackConfig {
                windowed,
                ..TrackConfig::default()
            };
            let out = monocap_track::track_all(&frames, &cal, &cfg, &[]).unwrap();
            out.tracks
        };
        let (a, b) = (run(true), run(false));
        assert_eq!(a, b, "{name}: windowed and full-frame tracks differ");
    }
}

/// Gap filling on the dropout scene: the filled points of the forced dropouts must be closer
/// to the truth than the tracker's own carried guesses were, and keep their states.
#[test]
fn gap_filling_on_dropouts_against_truth() {
    let Some(dir) = bvh_dir() else { return };
    let scene = scenes::scene("dropout", "full12", &dir).expect("scene");
    let r = Renderer::new(&scene.motion, scene.config.clone()).expect("renderer");
    let (frames, truths) = render_all(&r);
    let set = r.marker_set().clone();
    let cal = label_init(&frames[0], 0, &set, &LabelConfig::default()).unwrap();
    let run = monocap_track::track_all(&frames, &cal, &TrackConfig::default(), &[]).unwrap();
    let mut filled = run.tracks.clone();
    let n = monocap_track::fill_gaps(&mut filled, &set, 50);
    assert!(n > 0);
    // Per marker: RMSE over the frames the tracker did not measure.
    let err = |t: &monocap_track::Tracks, m: usize| {
        let mut se = 0.0;
        let mut k = 0;
        for (f, pts) in t.frames.iter().enumerate() {
            if !run.tracks.frames[f][m].state.is_measured() {
                let tr = truths[f].markers[m];
                se += (pts[m].x - tr.x).powi(2) + (pts[m].y - tr.y).powi(2);
                k += 1;
            }
        }
        ((se / k.max(1) as f64).sqrt(), k)
    };
    for (m, name) in set.markers.iter().map(|m| &m.name).enumerate() {
        let (before, k) = err(&run.tracks, m);
        let (after, _) = err(&filled, m);
        if k > 0 {
            println!(
                "gap filling {name}: {k} unmeasured frames, RMSE {before:.2} px carried, {after:.2} px filled"
            );
        }
    }
    // The 10-frame l_hand dropout, a smooth arm swing: the curve must beat carrying the hand
    // along with the elbow. The 25-frame r_knee dropout spans a kick no curve through the
    // gap's ends can know about (one put it 70.7 px RMSE off, worse than carrying it along,
    // 53.9): in the frame of the measured hip and foot it follows the leg (31.1).
    for (name, gain) in [("l_hand", 1.0), ("r_knee", 0.7)] {
        let m = set.find(name).unwrap();
        let (before, k) = err(&run.tracks, m);
        let (after, _) = err(&filled, m);
        assert!(k >= 10, "{name}: {k}");
        assert!(
            after < gain * before,
            "{name} filled RMSE {after} vs carried {before}"
        );
    }
    for (a, b) in filled.frames.iter().zip(&run.tracks.frames) {
        for (p, q) in a.iter().zip(b) {
            assert_eq!(p.state, q.state);
        }
    }
}

/// A correction pins a marker (state `manual`) and re-tracking forward from it keeps the
/// earlier frames and tracks the rest against the truth.
#[test]
fn correction_pins_and_retracks_forward() {
    let Some(dir) = bvh_dir() else { return };
    let scene = scenes::scene("arms", "upper7", &dir).expect("scene");
    let r = Renderer::new(&scene.motion, scene.config.clone()).expect("renderer");
    let (frames, truths) = render_all(&r);
    let set = r.marker_set().clone();
    let cal = label_init(&frames[0], 0, &set, &LabelConfig::default()).unwrap();
    let cfg = TrackConfig::default();
    let first = monocap_track::track_all(&frames, &cal, &cfg, &[]).unwrap();
    let f = 60;
    let m = set.find("l_hand").unwrap();
    let t = truths[f].markers[m];
    let corr = vec![monocap_track::Correction {
        marker: "l_hand".into(),
        frame: f,
        x: t.x + 0.5,
        y: t.y,
    }];
    let again = monocap_track::retrack(&first.tracks, &frames[f..], &cal, &cfg, &corr).unwrap();
    assert_eq!(again.tracks.frames.len(), frames.len());
    assert_eq!(&again.tracks.frames[..f], &first.tracks.frames[..f]);
    assert_eq!(again.tracks.frames[f][m].state, TrackState::Manual);
    assert!((again.tracks.frames[f][m].x - (t.x + 0.5)).abs() < 1e-9);
    for (g, (pts, tru)) in again
        .tracks
        .frames
        .iter()
        .zip(&truths)
        .enumerate()
        .skip(f + 1)
    {
        for (k, p) in pts.iter().enumerate() {
            let tr = tru.markers[k];
            if tr.visible > VISIBLE && p.state == TrackState::Tracked {
                let e = (p.x - tr.x).hypot(p.y - tr.y);
                assert!(
                    e < IDENTITY_TOLERANCE_PX,
                    "frame {g} {}: {e:.1} px",
                    set.markers[k].name
                );
            }
        }
    }
    let e = monocap_track::track_all(
        &frames[..2],
        &cal,
        &cfg,
        &[monocap_track::Correction {
            marker: "nose".into(),
            frame: 0,
            x: 0.0,
            y: 0.0,
        }],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("nose") && e.contains("l_hand"), "{e}");
}

/// The dropout scene's forced gaps come back as help requests (re-acquired markers to check),
/// most important first.
#[test]
fn help_requests_name_the_dropouts() {
    let Some(dir) = bvh_dir() else { return };
    let scene = scenes::scene("dropout", "full12", &dir).expect("scene");
    let r = Renderer::new(&scene.motion, scene.config.clone()).expect("renderer");
    let (frames, _) = render_all(&r);
    let cal = label_init(&frames[0], 0, r.marker_set(), &LabelConfig::default()).unwrap();
    let run = monocap_track::track_all(&frames, &cal, &TrackConfig::default(), &[]).unwrap();
    for w in run.help.windows(2) {
        assert!(w[0].importance >= w[1].importance);
    }
    for (marker, first) in [("l_hand", 45usize), ("r_knee", 60)] {
        let h = run
            .help
            .iter()
            .find(|h| h.marker == marker && h.reason.contains("re-acquired") && h.frame > first)
            .unwrap_or_else(|| panic!("no re-acquisition request for {marker}: {:?}", run.help));
        assert!(h.importance >= 9.0, "{h:?}");
    }
}
