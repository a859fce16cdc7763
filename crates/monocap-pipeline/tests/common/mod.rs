//! Helpers shared by the pipeline's integration tests.

use monocap_pipeline::{CaptureConfig, CaptureError, NoProgress, Report, capture};
use monocap_synth::Renderer;
use monocap_synth::output::{OutputOptions, write_render};
use std::path::Path;

/// Captures as `cfg` says and returns the report, also when the tracker asks for help (the
/// take is written either way).
pub fn run(cfg: &CaptureConfig) -> Report {
    match capture(cfg, &mut NoProgress) {
        Ok(r) => r,
        Err(CaptureError::NeedsCorrection { report, .. }) => *report,
        Err(e) => panic!("{e}"),
    }
}

/// Renders `r` into `dir` as video.y4m (4:4:4) and the ground-truth files, without PNGs.
pub fn render_y4m(r: &Renderer, dir: &Path) {
    let opts = OutputOptions {
        png: false,
        y4m: true,
        encoded: Vec::new(),
    };
    write_render(r, dir, &opts, &mut |_, _| {}).unwrap();
}
