//! `monocap capture`: a video in, a take folder out.

use crate::{Failure, progress};
use clap::{Args, ValueEnum};
use monocap_pipeline::{CaptureConfig, CaptureError, Progress, Report};
use std::path::PathBuf;
use std::time::Instant;

/// How progress and the summary are printed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LogFormat {
    /// Progress bars and a one-line summary for a person.
    Text,
    /// One JSON object per line on stderr, for scripts.
    Json,
}

/// Options of `monocap capture`.
#[derive(Args, Debug)]
pub struct CaptureArgs {
    /// The video (MP4/MOV H.264 or HEVC, AVI MJPEG, Y4M, an image folder or `frame_%05d.png`,
    /// anything ffmpeg reads when it is installed).
    pub video: PathBuf,
    /// The take folder to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Marker set: full12, upper7, or a .toml file.
    #[arg(long, default_value = "full12")]
    pub markers: String,
    /// The actor's height in metres (scales the 3-D output).
    #[arg(long, default_value_t = 1.75, value_parser = crate::positive_f64)]
    pub height: f64,
    /// Start of the take in seconds: the actor holds the T-pose here.
    #[arg(long, value_parser = crate::finite_f64)]
    pub start: Option<f64>,
    /// End of the take in seconds.
    #[arg(long, value_parser = crate::finite_f64)]
    pub end: Option<f64>,
    /// A character (.x) to apply the take onto.
    #[arg(long)]
    pub character: Option<PathBuf>,
    /// A corrections file (`marker,frame,x,y` lines); the take keeps a copy.
    #[arg(long)]
    pub corrections: Option<PathBuf>,
    /// A sign-fixes file (`limb,first_frame,last_frame,toward|away` lines; toward = the nearer
    /// of the two places the child's ray allows) forcing which way limbs point in depth: add a
    /// low-confidence run's `flip` lines from report.json to TAKE/signs.csv and pass that to
    /// flip the run; a file from elsewhere replaces the take's signs.csv.
    #[arg(long)]
    pub signs: Option<PathBuf>,
    /// Smooth the tracks before solving with a zero-phase Butterworth at this cut-off in Hz,
    /// or `off` (the default, measured best: smoothing blurs the in-plane angles).
    #[arg(long, value_name = "HZ|off")]
    pub smooth: Option<String>,
    /// The camera's vertical field of view in degrees (default 40: a phone's main camera or a
    /// common webcam filming 16:9), or `ortho` for scaled orthographic. Worth getting right:
    /// 15 degrees off doubles the 3-D error on some takes.
    #[arg(long, value_name = "DEG|ortho")]
    pub fov: Option<String>,
    /// Do not assume a floor: by default a foot that stands still as the lowest foot is taken
    /// to be on one floor plane, which decides thighs near the image plane. Use this when the
    /// actor sits, jumps on a trampoline, or the feet are out of shot.
    #[arg(long)]
    pub no_floor: bool,
    /// Keep the limb-by-limb reconstruction: by default every marker's depth is refined
    /// jointly over the take after the signs are decided (limb lengths, depths smooth in time,
    /// standing feet that stay put).
    #[arg(long)]
    pub no_refine: bool,
    /// Ignore the markers' apparent sizes: by default a marker's image radius (a sphere looks
    /// smaller farther away) helps decide whether a limb points toward the camera or away.
    /// Off for markers whose size does not follow distance (flat stripes, LEDs' glow).
    #[arg(long)]
    pub no_size_cue: bool,
    /// Keep the solve's first reading: by default, where it leaves a seen limb longer than it
    /// can be over a stretch, the take is solved again with each thigh flipped there, and a
    /// reading that explains the picture and the floor clearly better is kept (report.json
    /// lists it as a `flipped` run, with the `flip` lines that turn it back).
    #[arg(long)]
    pub no_second_look: bool,
    /// Key-frame tolerance in degrees.
    #[arg(long, default_value_t = 0.5, value_parser = crate::finite_in(0.0..=180.0))]
    pub key_tolerance: f64,
    /// take.glb's interpolation: `linear` plays exactly in every importer; `cubic` (glTF
    /// CUBICSPLINE) keeps about half as many keys, but Blender's importer ignores its tangents.
    #[arg(long, value_enum, default_value_t = GlbKeysArg::Linear)]
    pub glb_keys: GlbKeysArg,
    /// Overwrite an existing take folder (its corrections.csv and signs.csv are kept).
    #[arg(long)]
    pub force: bool,
    /// How the video is read.
    #[command(flatten)]
    pub read: crate::read_args::ReadArgs,
    /// Progress and summary format.
    #[arg(long, value_enum, default_value_t = LogFormat::Text)]
    pub log_format: LogFormat,
}

/// Progress as indicatif bars, JSON lines, or nothing.
pub struct CliProgress {
    format: LogFormat,
    quiet: bool,
    bar: Option<indicatif::ProgressBar>,
    stage: String,
    started: Instant,
    last_json: Instant,
    total: Option<u64>,
}

impl CliProgress {
    /// A progress reporter in `format`, silent when `quiet`.
    pub fn new(format: LogFormat, quiet: bool) -> Self {
        CliProgress {
            format,
            quiet,
            bar: None,
            stage: String::new(),
            started: Instant::now(),
            last_json: Instant::now(),
            total: None,
        }
    }

    fn json(&self, event: &str, done: u64) {
        let secs = self.started.elapsed().as_secs_f64();
        let fps = if secs > 0.0 { done as f64 / secs } else { 0.0 };
        let line = serde_json::json!({
            "event": event, "stage": self.stage, "done": done, "total": self.total,
            "fps": (fps * 10.0).round() / 10.0, "elapsed_s": (secs * 1000.0).round() / 1000.0,
        });
        eprintln!("{line}");
    }
}

impl Progress for CliProgress {
    fn begin(&mut self, stage: &str, total: Option<u64>) {
        self.stage = stage.to_string();
        self.total = total;
        self.started = Instant::now();
        match self.format {
            LogFormat::Text => {
                self.bar = Some(progress::frames_bar(stage, total.unwrap_or(0), self.quiet));
            }
            LogFormat::Json => self.json("begin", 0),
        }
    }

    fn advance(&mut self, done: u64) {
        match self.format {
            LogFormat::Text => {
                if let Some(b) = &self.bar {
                    b.set_position(done);
                }
            }
            LogFormat::Json => {
                // At most a few lines a second: scripts want progress, not a flood.
                if self.last_json.elapsed().as_millis() >= 500 {
                    self.last_json = Instant::now();
                    self.json("progress", done);
                }
            }
        }
    }

    fn end(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
        if self.format == LogFormat::Json {
            self.json("end", self.total.unwrap_or(0));
        }
    }

    fn note(&mut self, message: &str) {
        match self.format {
            LogFormat::Text if !self.quiet => eprintln!("monocap: note: {message}"),
            LogFormat::Text => {}
            LogFormat::Json => eprintln!(
                "{}",
                serde_json::json!({"event": "note", "message": message})
            ),
        }
    }
}

/// `--glb-keys` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum GlbKeysArg {
    /// LINEAR samplers, the same keys as take.x.
    Linear,
    /// CUBICSPLINE samplers with fitted tangents.
    Cubic,
}

/// Parses `--fov`: degrees in (1, 170), or `ortho`.
fn parse_fov(s: Option<&str>) -> Result<Option<f64>, Failure> {
    match s {
        None => Ok(Some(monocap_solve::DEFAULT_FOV_DEG)),
        Some("ortho") => Ok(None),
        Some(v) => match v.parse::<f64>() {
            Ok(d) if d > 1.0 && d < 170.0 => Ok(Some(d)),
            _ => Err(Failure::input(format!(
                "--fov {v:?}: expected the vertical field of view in degrees (1 to 170) or ortho"
            ))),
        },
    }
}

/// Parses `--smooth`: a positive cut-off in Hz or `off`.
fn parse_smooth(s: Option<&str>) -> Result<Option<f64>, Failure> {
    match s {
        None | Some("off") => Ok(None),
        Some(v) => match v.parse::<f64>() {
            Ok(hz) if hz > 0.0 && hz.is_finite() => Ok(Some(hz)),
            _ => Err(Failure::input(format!(
                "--smooth {v:?}: expected a cut-off in Hz (e.g. 6) or off"
            ))),
        },
    }
}

/// Turns a pipeline error into a message and exit code.
pub fn failure(e: CaptureError) -> Failure {
    Failure {
        code: e.exit_code(),
        message: e.to_string(),
        json: false,
    }
}

/// The one-line summary printed at the end.
pub fn summary_line(r: &Report, out: &std::path::Path) -> String {
    let lost: usize = r.markers.iter().map(|m| m.lost).sum();
    let predicted: usize = r.markers.iter().map(|m| m.predicted + m.occluded).sum();
    let urgent = r
        .corrections_needed
        .iter()
        .filter(|h| h.kind.needs_correction())
        .count();
    format!(
        "captured {} frames ({} markers) in {:.1} s ({:.0} frames/s): {} predicted/occluded, {} lost marker-frames, {} places need correction, {} to check → {}",
        r.frames,
        r.markers.len(),
        r.total_s,
        r.frames_per_second(),
        predicted,
        lost,
        urgent,
        r.corrections_needed.len() - urgent,
        out.display()
    )
}

/// What to do about the depth-sign runs a person may want to flip, if there are any.
pub fn sign_runs_line(r: &Report, out: &std::path::Path) -> Option<String> {
    let runs = r.stages.get("solve")?["low_confidence_runs"].as_array()?;
    let n = runs_to_check(runs);
    (n > 0).then(|| {
        format!(
            "{n} depth-sign run(s) to check, near a tie, under a hidden marker or turned on a second look (report.json, stages.solve.low_confidence_runs): to flip one, add its \"flip\" lines to {} and re-run with --signs {}",
            out.join("signs.csv").display(),
            out.join("signs.csv").display()
        )
    })
}

/// The listed runs a person can flip: those report.json gives `flip` lines (a sign near a
/// tie, a limb with a hidden marker, a second look's flip).
fn runs_to_check(runs: &[serde_json::Value]) -> usize {
    runs.iter().filter(|run| run.get("flip").is_some()).count()
}

/// Builds the pipeline configuration from the command line.
pub fn config(a: &CaptureArgs) -> Result<CaptureConfig, Failure> {
    if !(a.height > 0.5 && a.height < 3.0) {
        return Err(Failure::input(format!(
            "--height {}: expected the actor's height in metres (0.5 to 3)",
            a.height
        )));
    }
    let mut c = CaptureConfig::new(a.video.clone(), a.out.clone());
    c.markers = crate::synth::load_marker_set(&a.markers)?;
    c.height_m = a.height;
    c.start_s = a.start;
    c.end_s = a.end;
    c.character = a.character.clone();
    c.corrections = a.corrections.clone();
    c.signs = a.signs.clone();
    c.smooth_hz = parse_smooth(a.smooth.as_deref())?;
    c.smooth_off = a.smooth.as_deref() == Some("off");
    c.floor_contact = !a.no_floor;
    c.refine = !a.no_refine;
    c.size_cue = !a.no_size_cue;
    c.second_look = !a.no_second_look;
    c.fov_deg = parse_fov(a.fov.as_deref())?;
    c.key_tolerance_deg = a.key_tolerance;
    c.glb_keys = match a.glb_keys {
        GlbKeysArg::Linear => monocap_pipeline::GlbKeys::Linear,
        GlbKeysArg::Cubic => monocap_pipeline::GlbKeys::Cubic,
    };
    c.force = a.force;
    c.video_options = a.read.options();
    Ok(c)
}

/// Runs `monocap capture`.
pub fn run(a: CaptureArgs, quiet: bool) -> Result<(), Failure> {
    let format = a.log_format;
    run_in_format(a, quiet).map_err(|f| f.in_format(format))
}

/// The run itself; its failure is printed in the run's log format.
fn run_in_format(a: CaptureArgs, quiet: bool) -> Result<(), Failure> {
    let cfg = config(&a)?;
    let mut progress = CliProgress::new(a.log_format, quiet);
    let result = monocap_pipeline::capture(&cfg, &mut progress);
    match result {
        Ok(report) => {
            match a.log_format {
                LogFormat::Json => eprintln!(
                    "{}",
                    serde_json::json!({"event": "done", "frames": report.frames, "fps": report.frames_per_second(), "out": a.out})
                ),
                LogFormat::Text if !quiet => {
                    println!("{}", summary_line(&report, &a.out));
                    if let Some(line) = sign_runs_line(&report, &a.out) {
                        println!("{line}");
                    }
                }
                LogFormat::Text => {}
            }
            Ok(())
        }
        Err(e) => {
            if let (CaptureError::NeedsCorrection { report, .. }, false) = (&e, quiet) {
                println!("{}", summary_line(report, &a.out));
                if let Some(line) = sign_runs_line(report, &a.out) {
                    println!("{line}");
                }
            }
            Err(failure(e))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_run_with_flip_lines_is_counted_for_checking() {
        let runs = serde_json::json!([
            {"reason": "sign", "flip": ["l_hip-l_knee,30,43,away"]},
            {"reason": "tracking", "flip": ["r_elbow-r_hand,41,88,away"]},
            {"reason": "flipped", "flip": ["l_hip-l_knee,70,99,toward"]},
            {"reason": "clamped"},
        ]);
        assert_eq!(runs_to_check(runs.as_array().unwrap()), 3);
    }
}
