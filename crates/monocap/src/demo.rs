//! `monocap demo`: render the bundled CMU walk as a marker video, capture it, and score the
//! take against the renderer's ground truth — the whole system on a fresh clone, no network,
//! no ffmpeg.

use crate::capture::{CliProgress, LogFormat, summary_line};
use crate::{Failure, progress};
use clap::Args;
use monocap_pipeline::evaluate;
use monocap_pipeline::{CaptureConfig, CaptureError};
use monocap_synth::output::{OutputOptions, write_render};
use monocap_synth::{Renderer, SceneConfig, SynthError};
use std::path::{Path, PathBuf};

/// The bundled clip: 4.2 s of CMU subject 131 walking and stopping (assets/README.md says where it is from).
const SAMPLE_BVH: &str = include_str!("../../../assets/sample_walk.bvh");

/// Options of `monocap demo`.
#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Where to put the render and the take.
    #[arg(long, default_value = "demo-out")]
    pub out: PathBuf,
    /// Marker set: full12 or upper7.
    #[arg(long, default_value = "full12")]
    pub markers: String,
    /// Seconds of walking after the init pose (at most 3.98: the bundled clip after its start).
    #[arg(long, default_value_t = 3.5, value_parser = crate::positive_f64)]
    pub duration: f64,
}

/// The take's `name` and the render's `gt_` file of it, read by `read`, when the take wrote
/// one (a take that stopped after tracking has no angles or joints).
fn scored<T>(
    take: &Path,
    render: &Path,
    name: &str,
    read: fn(&Path) -> Result<T, CaptureError>,
) -> Result<Option<(T, T)>, CaptureError> {
    let solved = take.join(name);
    if !solved.exists() {
        return Ok(None);
    }
    Ok(Some((
        read(&solved)?,
        read(&render.join(format!("gt_{name}")))?,
    )))
}

/// Runs `monocap demo`.
pub fn run(a: DemoArgs, quiet: bool) -> Result<(), Failure> {
    let internal = |e: String| Failure {
        message: e,
        code: crate::EXIT_INTERNAL,
        json: false,
    };
    let motion = monocap_bvh::parse(SAMPLE_BVH, "assets/sample_walk.bvh")
        .map_err(|e| internal(e.to_string()))?;
    let set = crate::synth::load_marker_set(&a.markers)?;
    let cfg = SceneConfig {
        marker_set: set.clone(),
        start_s: 0.2,
        duration_s: Some(a.duration),
        ..SceneConfig::default()
    };
    let source = "the bundled walk (assets/sample_walk.bvh)";
    crate::synth::check_duration(&motion, &cfg, source)?;
    let renderer = Renderer::new(&motion, cfg).map_err(|e| match e {
        // Only --duration and --markers come from the user; the clip itself is known good.
        SynthError::Config { .. } => crate::synth::render_failure(e, source),
        e => internal(e.to_string()),
    })?;
    let render_dir = a.out.join("render");
    let take_dir = a.out.join("take");
    let bar = progress::frames_bar("render", renderer.frame_count() as u64, quiet);
    write_render(
        &renderer,
        &render_dir,
        &OutputOptions {
            png: false,
            y4m: true,
            encoded: Vec::new(),
        },
        &mut |done, _| bar.set_position(done as u64),
    )
    .map_err(|e| match e {
        SynthError::Io { .. } => Failure::io(e),
        e => internal(e.to_string()),
    })?;
    bar.finish_and_clear();

    let mut cc = CaptureConfig::new(render_dir.join("video.y4m"), take_dir.clone());
    cc.markers = set.clone();
    // At the rendered actor's height, so the position error is in true millimetres.
    cc.height_m = renderer.config().actor_height_m;
    cc.force = true;
    let mut progress = CliProgress::new(LogFormat::Text, quiet);
    let report = match monocap_pipeline::capture(&cc, &mut progress) {
        Ok(r) => r,
        // The demo shows what happened even when the tracker asks for help.
        Err(CaptureError::NeedsCorrection { report, .. }) => *report,
        Err(e) => return Err(crate::capture::failure(e)),
    };

    let tracks = monocap_track::io::read_tracks_csv(&take_dir.join("tracks.csv"))
        .map_err(|e| internal(e.to_string()))?;
    let truth = evaluate::read_truth_tracks(&render_dir.join("gt_tracks.csv"), &tracks.markers)
        .map_err(|e| internal(e.to_string()))?;
    let ts = evaluate::score_tracks(&tracks, &truth);
    let skip = renderer.config().fps as usize;
    let ascore = scored(&take_dir, &render_dir, "angles.csv", evaluate::read_angles)
        .map_err(|e| internal(e.to_string()))?
        .map(|(solved, gt)| evaluate::score_angles(&solved, &gt, skip));
    let jscore = scored(&take_dir, &render_dir, "joints.csv", evaluate::read_joints)
        .map_err(|e| internal(e.to_string()))?
        .map(|(solved, gt)| evaluate::score_joints(&solved, &gt, &set, skip));
    if quiet {
        return Ok(());
    }
    println!("{}", summary_line(&report, &take_dir));
    println!();
    println!(
        "accuracy against the renderer's ground truth ({} markers, {} frames):",
        set.markers.len(),
        report.frames
    );
    println!("  {:<34} {:>10}", "measure", "value");
    println!("  {:<34} {:>10.3}", "tracking RMSE (px)", ts.rmse_px);
    println!(
        "  {:<34} {:>10}",
        "identity errors (marker-frames)", ts.identity_errors
    );
    println!("  {:<34} {:>10}", "lost (marker-frames)", ts.lost);
    println!(
        "  {:<34} {:>10}",
        "visible but not measured", ts.missed_visible
    );
    if let Some(s) = &ascore {
        println!(
            "  {:<34} {:>10.2}",
            "in-plane angle MAE (deg)", s.in_plane_mae_deg
        );
        println!(
            "  {:<34} {:>10.2}",
            "depth angle MAE (deg)", s.depth_mae_deg
        );
        println!(
            "  {:<34} {:>9.1}%",
            "depth sign correct (|depth|>15°)",
            100.0 * s.sign_correct
        );
    }
    if let Some(s) = &jscore {
        println!(
            "  {:<34} {:>10.2}",
            "3-D direction error median (deg)", s.direction_median_deg
        );
        println!(
            "  {:<34} {:>10.2}",
            "3-D direction error p90 (deg)", s.direction_p90_deg
        );
        println!("  {:<34} {:>10.1}", "MPJPE, root-aligned (mm)", s.mpjpe_mm);
    }
    let keys = report.stages.get("keys");
    let kept = |k: Option<&serde_json::Value>| k?.get("kept_fraction")?.as_f64();
    if let Some(kept) = kept(keys) {
        println!(
            "  {:<34} {:>9.1}%",
            "key frames kept (take.glb, linear)",
            100.0 * kept
        );
    }
    if let Some(kept) = kept(keys.and_then(|k| k.get("cubic"))) {
        println!("  {:<34} {:>9.1}%", "  with --glb-keys cubic", 100.0 * kept);
    }
    println!();
    println!(
        "render (video.y4m, gt_*.csv, scene.json): {}",
        render_dir.display()
    );
    println!(
        "take (tracks, joints, angles, take.bvh/.x/.glb/.trc, preview.png, report.json): {}",
        take_dir.display()
    );
    Ok(())
}
