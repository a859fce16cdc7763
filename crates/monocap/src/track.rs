//! `monocap track`: detection, init labelling and tracking only — tracks.csv, the preview
//! strip and report.json — and the frames where the tracker needs help, most important first.

use crate::Failure;
use crate::capture::{CliProgress, LogFormat, failure, summary_line};
use clap::Args;
use monocap_pipeline::{CaptureConfig, CaptureError};
use std::path::PathBuf;

/// Options of `monocap track`.
#[derive(Args, Debug)]
pub struct TrackArgs {
    /// The video.
    pub video: PathBuf,
    /// The take folder to write (tracks.csv, preview.png, report.json, manifest.json).
    #[arg(long)]
    pub out: PathBuf,
    /// Marker set: full12, upper7, or a .toml file.
    #[arg(long, default_value = "full12")]
    pub markers: String,
    /// Start in seconds (the init T-pose is held here).
    #[arg(long, value_parser = crate::finite_f64)]
    pub start: Option<f64>,
    /// End in seconds.
    #[arg(long, value_parser = crate::finite_f64)]
    pub end: Option<f64>,
    /// A corrections file (`marker,frame,x,y`); re-tracks from the earliest corrected frame.
    #[arg(long)]
    pub corrections: Option<PathBuf>,
    /// Overwrite an existing take folder.
    #[arg(long)]
    pub force: bool,
    /// How the video is read.
    #[command(flatten)]
    pub read: crate::read_args::ReadArgs,
    /// Progress and summary format.
    #[arg(long, value_enum, default_value_t = LogFormat::Text)]
    pub log_format: LogFormat,
}

/// How many help requests to print; report.json lists them all.
const SHOWN_REQUESTS: usize = 20;

/// Runs `monocap track`.
pub fn run(a: TrackArgs, quiet: bool) -> Result<(), Failure> {
    let format = a.log_format;
    run_in_format(a, quiet).map_err(|f| f.in_format(format))
}

/// The run itself; its failure is printed in the run's log format.
fn run_in_format(a: TrackArgs, quiet: bool) -> Result<(), Failure> {
    let mut c = CaptureConfig::new(a.video.clone(), a.out.clone());
    c.markers = crate::synth::load_marker_set(&a.markers)?;
    c.start_s = a.start;
    c.end_s = a.end;
    c.corrections = a.corrections.clone();
    c.force = a.force;
    c.video_options = a.read.options();
    c.track_only = true;
    let mut progress = CliProgress::new(a.log_format, quiet);
    let (report, err) = match monocap_pipeline::capture(&c, &mut progress) {
        Ok(r) => (r, None),
        Err(CaptureError::NeedsCorrection { report, message }) => (*report, Some(message)),
        Err(e) => return Err(failure(e)),
    };
    if !quiet {
        println!(
            "{}",
            summary_line(&report, &a.out).replacen("captured", "tracked", 1)
        );
        if report.corrections_needed.is_empty() {
            println!("the tracker needs no help");
        } else {
            println!("where the tracker needs help, most important first:");
            for h in report.corrections_needed.iter().take(SHOWN_REQUESTS) {
                println!(
                    "  frame {:>5}  {:<12} {} (importance {:.1})",
                    h.frame, h.marker, h.reason, h.importance
                );
            }
            if report.corrections_needed.len() > SHOWN_REQUESTS {
                println!(
                    "  … {} more in report.json",
                    report.corrections_needed.len() - SHOWN_REQUESTS
                );
            }
        }
    }
    match err {
        Some(message) => Err(Failure {
            message,
            code: 3,
            json: false,
        }),
        None => Ok(()),
    }
}
