//! A corrections file pins a marker and re-tracks only from the earliest corrected frame; the
//! take keeps the file, and a later re-run uses it again.

mod common;

use common::run;
use monocap_pipeline::CaptureConfig;
use monocap_synth::{Renderer, SceneConfig};
use monocap_track::TrackState;
use std::path::Path;

#[test]
fn a_correction_retracks_from_its_frame_only() {
    let clip = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/sample_walk.bvh");
    let motion = monocap_bvh::read(&clip).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let render = tmp.path().join("render");
    let r = Renderer::new(
        &motion,
        SceneConfig {
            start_s: 0.2,
            duration_s: Some(1.5),
            ..SceneConfig::default()
        },
    )
    .unwrap();
    common::render_y4m(&r, &render);

    let take = tmp.path().join("take");
    let mut cfg = CaptureConfig::new(render.join("video.y4m"), take.clone());
    let first = run(&cfg);
    assert_eq!(first.tracked_from_frame, 0);
    let before = monocap_track::io::read_tracks_csv(&take.join("tracks.csv")).unwrap();

    // Pin l_hand at frame 40 to where the renderer says it is, nudged by 1.5 px so the pin is
    // visible in the output.
    let truth = r.render(40).truth;
    let k = r.marker_set().find("l_hand").unwrap();
    let (x, y) = (truth.markers[k].x + 1.5, truth.markers[k].y);
    let corrections = tmp.path().join("fix.csv");
    std::fs::write(
        &corrections,
        format!("marker,frame,x,y\nl_hand,40,{x},{y}\n"),
    )
    .unwrap();
    cfg.corrections = Some(corrections.clone());
    let second = run(&cfg);
    assert_eq!(
        second.tracked_from_frame, 40,
        "re-tracked from the corrected frame"
    );
    let after = monocap_track::io::read_tracks_csv(&take.join("tracks.csv")).unwrap();
    assert_eq!(after.frames.len(), before.frames.len());
    assert_eq!(
        &after.frames[..40],
        &before.frames[..40],
        "frames before the correction are kept"
    );
    let p = after.frames[40][k];
    assert_eq!(p.state, TrackState::Manual);
    assert!((p.x - x).abs() < 1e-3 && (p.y - y).abs() < 1e-3, "{p:?}");
    // The take keeps the corrections, and a forced re-run without --corrections uses them.
    assert!(take.join("corrections.csv").is_file());
    std::fs::remove_file(&corrections).unwrap();
    cfg.corrections = None;
    cfg.force = true;
    run(&cfg);
    let again = monocap_track::io::read_tracks_csv(&take.join("tracks.csv")).unwrap();
    assert_eq!(again.frames[40][k].state, TrackState::Manual);
    // Every export was rewritten by the re-runs.
    for f in [
        "angles.csv",
        "joints.csv",
        "take.bvh",
        "take.x",
        "take.glb",
        "take.trc",
    ] {
        assert!(take.join(f).is_file(), "{f}");
    }
}
