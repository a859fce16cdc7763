//! A take from 4:2:0 video (nearly every camera's, and every H.264 file's) solves as well as
//! from the same picture at full chroma: the size cue reads the markers' apparent sizes, and
//! those must not follow the chroma grid.

mod common;

use monocap_pipeline::CaptureConfig;
use monocap_pipeline::evaluate::{read_joints, score_joints};
use monocap_synth::Renderer;
use monocap_video::Y4mWriter;
use std::path::Path;

/// Captures `video` into `take` and returns its root-aligned MPJPE (mm) against the render in
/// `render` after the first `skip` frames.
fn mpjpe(video: &Path, take: &Path, render: &Path, skip: usize) -> f64 {
    common::run(&CaptureConfig::new(video.to_path_buf(), take.to_path_buf()));
    let set = monocap_core::MarkerSet::full12();
    let solved = read_joints(&take.join("joints.csv")).unwrap();
    let truth = read_joints(&render.join("gt_joints.csv")).unwrap();
    score_joints(&solved, &truth, &set, skip).mpjpe_mm
}

#[test]
#[cfg_attr(debug_assertions, ignore = "heavy: run with --release")]
fn a_420_take_solves_like_the_full_chroma_one() {
    let Some(bvh) = monocap_testkit::shared_data("bvh") else {
        return;
    };
    let scene = monocap_synth::scenes::scene("walk", "full12", &bvh).unwrap();
    let r = Renderer::new(&scene.motion, scene.config).unwrap();
    let c = r.config();
    let skip = ((c.init_s + c.blend_s) * c.fps).round() as usize;
    let tmp = tempfile::tempdir().unwrap();
    let render = tmp.path().join("render");
    common::render_y4m(&r, &render);
    // The same frames as 4:2:0 (what x264, DV and phones store), by monocap's own writer.
    let full = render.join("video.y4m");
    let sub = tmp.path().join("video420.y4m");
    let mut src = monocap_video::open(&full).unwrap();
    let info = src.info().clone();
    let mut w = Y4mWriter::new(&sub, info.width, info.height, info.fps).unwrap();
    while let Some(f) = src.next_frame().unwrap() {
        w.write_frame(&f.image).unwrap();
    }
    w.finish().unwrap();
    let e444 = mpjpe(&full, &tmp.path().join("t444"), &render, skip);
    let e420 = mpjpe(&sub, &tmp.path().join("t420"), &render, skip);
    // 26.3 and 29.7 mm; with the chroma replicated, 44.3 at 4:2:0 (the size cue mirrored the
    // left arm).
    assert!(e420 < e444 + 6.0, "4:4:4 {e444:.1} mm, 4:2:0 {e420:.1} mm");
}
