//! `monocap`: the command-line tool. Thin glue over the library crates; every library error is
//! turned into a message a person can act on, and into an exit code scripts can test.

mod apply;
mod capture;
mod demo;
mod inspect;
mod progress;
mod read_args;
mod synth;
mod track;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Exit code for input the user can fix (a bad file, an unknown option value).
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code for an output that could not be written (a full disk, no permission): sysexits'
/// EX_IOERR, so a script can tell it from bad input and from a bug.
pub const EXIT_IO: u8 = 74;
/// Exit code for a failure inside monocap itself.
pub const EXIT_INTERNAL: u8 = 70;

/// Motion capture from one ordinary camera and coloured markers.
#[derive(Parser)]
#[command(name = "monocap", version, about, long_about = None)]
struct Cli {
    /// Print nothing but errors.
    #[arg(long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render the bundled CMU walk, capture it and print the accuracy against the ground truth.
    Demo(demo::DemoArgs),
    /// Capture a take from a video: tracks, 3-D joints, animation (BVH, .x, glTF, TRC), report.
    Capture(capture::CaptureArgs),
    /// Track the markers of a video (no solve, no exports) and list where help is needed.
    Track(track::TrackArgs),
    /// Apply a take onto a DirectX .x character as a new animation set.
    Apply(apply::ApplyArgs),
    /// Show a video's container, codec, size, fps, frame count and the decoder monocap uses.
    Inspect(inspect::InspectArgs),
    /// Render a marker video with exact ground truth from a BVH motion (the test renderer).
    Synth(synth::SynthArgs),
}

/// An error with the exit code it maps to.
pub struct Failure {
    /// What to print.
    pub message: String,
    /// The process exit code.
    pub code: u8,
    /// Print it as a JSON event (`--log-format json`) instead of a line of text.
    pub json: bool,
}

impl Failure {
    /// A problem with the user's input.
    pub fn input(message: impl std::fmt::Display) -> Self {
        Failure {
            message: message.to_string(),
            code: EXIT_BAD_INPUT,
            json: false,
        }
    }

    /// An output that could not be written.
    pub fn io(message: impl std::fmt::Display) -> Self {
        Failure {
            message: message.to_string(),
            code: EXIT_IO,
            json: false,
        }
    }

    /// The same failure, printed as `format` asks.
    pub fn in_format(self, format: capture::LogFormat) -> Self {
        Failure {
            json: format == capture::LogFormat::Json,
            ..self
        }
    }
}

/// Clap value parser for a finite number: NaN and infinities are refused, naming the flag.
pub fn finite_f64(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if !v.is_finite() {
        return Err(format!("`{s}` is not a finite number"));
    }
    Ok(v)
}

/// Clap value parser for a finite number within `range` (a message names the range).
pub fn finite_in(
    range: std::ops::RangeInclusive<f64>,
) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync + 'static {
    move |s: &str| {
        let v = finite_f64(s)?;
        if !range.contains(&v) {
            return Err(format!(
                "`{s}` is outside {}..={}",
                range.start(),
                range.end()
            ));
        }
        Ok(v)
    }
}

/// Clap value parser for a finite number greater than zero (a duration, a size).
pub fn positive_f64(s: &str) -> Result<f64, String> {
    let v = finite_f64(s)?;
    if v <= 0.0 {
        return Err(format!("{v} must be greater than 0"));
    }
    Ok(v)
}

/// Exit code after Ctrl-C (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: i32 = 130;

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Ctrl-C (or SIGTERM) mid-run: the take being written goes back to how it was (the
    // staging folder, the lock file and a folder the run created are removed), then exit.
    // Without a handler the process died with its staging folder left in the take.
    let _ = ctrlc::set_handler(|| {
        monocap_pipeline::take::clean_up_after_interrupt();
        eprintln!("monocap: interrupted; the take folder is as it was before the run");
        std::process::exit(EXIT_INTERRUPTED);
    });
    let result = match cli.command {
        Command::Synth(args) => synth::run(args, cli.quiet),
        Command::Capture(args) => capture::run(args, cli.quiet),
        Command::Track(args) => track::run(args, cli.quiet),
        Command::Demo(args) => demo::run(args, cli.quiet),
        Command::Apply(args) => apply::run(args, cli.quiet),
        Command::Inspect(args) => inspect::run(args, cli.quiet),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            if f.json {
                // One event per line, as the progress events are, so a log reader gets it too.
                let event =
                    serde_json::json!({"event": "error", "code": f.code, "message": f.message});
                eprintln!("{event}");
            } else {
                eprintln!("monocap: error: {}", f.message);
            }
            ExitCode::from(f.code)
        }
    }
}
