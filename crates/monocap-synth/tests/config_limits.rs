//! Settings a render cannot use are refused when the renderer is built, at once: a duration
//! of 1e9 s used to spend hours in the auto-fit before drawing a frame.

use monocap_synth::{Distractor, Renderer, SceneConfig, SynthError};
use std::time::{Duration, Instant};

fn walk() -> monocap_core::Motion {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/sample_walk.bvh");
    monocap_bvh::read(&path).unwrap()
}

/// Builds a renderer for `cfg`, which must be refused (quickly) for the setting `name`.
#[track_caller]
fn refused(cfg: SceneConfig, name: &str) -> String {
    let start = Instant::now();
    let e = Renderer::new(&walk(), cfg).expect_err("refused");
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "took {:?}",
        start.elapsed()
    );
    match e {
        SynthError::Config { name: n, message } => {
            assert_eq!(n, name, "{message}");
            message
        }
        e => panic!("{e:?}"),
    }
}

fn small() -> SceneConfig {
    SceneConfig {
        width: 64,
        height: 48,
        ..SceneConfig::default()
    }
}

#[test]
fn absurd_and_non_finite_settings_are_refused() {
    let m = refused(
        SceneConfig {
            duration_s: Some(1e9),
            ..small()
        },
        "duration",
    );
    assert!(
        m.contains("longer than the most a render may be (3600 s)"),
        "{m}"
    );
    let mut cfg = small();
    cfg.camera.yaw_deg = f64::NAN;
    refused(cfg, "yaw");
    let mut cfg = small();
    cfg.camera.yaw_deg = 1e308;
    refused(cfg, "yaw");
    let mut cfg = small();
    cfg.camera.elevation_deg = 1e308;
    refused(cfg, "elevation");
    refused(
        SceneConfig {
            start_s: f64::NAN,
            ..small()
        },
        "start",
    );
    refused(
        SceneConfig {
            fps: 0.5,
            ..small()
        },
        "fps",
    );
    let d = Distractor {
        x: f64::NAN,
        y: f64::NAN,
        radius_px: f64::NAN,
        colour: [255, 255, 255],
        first_frame: 0,
        last_frame: usize::MAX,
    };
    refused(
        SceneConfig {
            distractors: vec![d],
            ..small()
        },
        "distractor",
    );
    // A render past the motion's end (its last pose held) stays a valid library request.
    let r = Renderer::new(
        &walk(),
        SceneConfig {
            duration_s: Some(10.0),
            ..small()
        },
    )
    .unwrap();
    assert_eq!(r.frame_count(), 275);
}
