//! `monocap inspect`: what a video is and which decoder monocap will use for it.

use crate::{Failure, progress};
use clap::Args;
use std::path::PathBuf;

/// Options of `monocap inspect`.
#[derive(Args, Debug)]
pub struct InspectArgs {
    /// The video (or image folder / `frame_%05d.png` pattern).
    pub video: PathBuf,
    /// Decode every frame (keeping none) to count them and check the whole file decodes.
    #[arg(long)]
    pub decode_all: bool,
    /// How the video is read (as `capture` would read it with the same options).
    #[command(flatten)]
    pub read: crate::read_args::ReadArgs,
}

/// Runs `monocap inspect`.
pub fn run(a: InspectArgs, quiet: bool) -> Result<(), Failure> {
    let opts = a.read.options();
    let report = monocap_video::inspect_with(&a.video, &opts, false).map_err(Failure::input)?;
    let text = report.to_string();
    println!("{}", text.trim_end());
    if a.decode_all {
        let mut src = monocap_video::open_with(&a.video, &opts).map_err(Failure::input)?;
        let bar = progress::frames_bar("decode", report.frame_count.unwrap_or(0), quiet);
        let start = std::time::Instant::now();
        let mut n = 0u64;
        let summary = monocap_video::decode_all(src.as_mut(), |_| {
            n += 1;
            bar.set_position(n);
        })
        .map_err(Failure::input)?;
        bar.finish_and_clear();
        let secs = start.elapsed().as_secs_f64();
        println!(
            "decoded:     {} frames in {:.2} s ({:.0} frames/s), mean level {:.2}",
            summary.frames,
            secs,
            summary.frames as f64 / secs.max(1e-9),
            summary.mean_level
        );
    }
    Ok(())
}
