//! The capture pipeline: one video in, one take folder out. Decode → label the init pose →
//! track → fill gaps → solve → key frames → exports, with a report of what happened and a
//! manifest that lets the take be re-run (a corrections file re-tracks only from the earliest
//! corrected frame).
//!
//! The central types are [`CaptureConfig`] (what to do), [`Progress`] (how the caller watches)
//! and [`Report`] (what happened, written as report.json):
//!
//! ```no_run
//! use monocap_pipeline::{capture, CaptureConfig, NoProgress};
//! let cfg = CaptureConfig::new("walk.y4m".into(), "take".into());
//! let report = capture(&cfg, &mut NoProgress)?;
//! println!("{} frames, {} markers", report.frames, report.markers.len());
//! # Ok::<(), monocap_pipeline::CaptureError>(())
//! ```

pub mod evaluate;
pub mod export;
pub mod preview;
pub mod report;
pub mod take;

pub use report::{MarkerCounts, Report, StageTime};

use monocap_core::MarkerSet;
use monocap_track::{LabelConfig, TrackConfig, Tracks};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What `capture` should do.
#[derive(Clone, Debug)]
pub struct CaptureConfig {
    /// The input video (never modified).
    pub video: PathBuf,
    /// The take folder to write.
    pub out: PathBuf,
    /// The markers the actor wears.
    pub markers: MarkerSet,
    /// The actor's height in metres (scales the 3-D output).
    pub height_m: f64,
    /// Start of the window in seconds (the init pose must be held here).
    pub start_s: Option<f64>,
    /// End of the window in seconds (exclusive).
    pub end_s: Option<f64>,
    /// A character .x to apply the take onto (written as `character.x`).
    pub character: Option<PathBuf>,
    /// A corrections file (marker, frame, x, y) pinning markers; copied into the take.
    pub corrections: Option<PathBuf>,
    /// A sign-fixes file (limb, first frame, last frame, toward/away) forcing depth signs, e.g.
    /// a low-confidence run's `flip` lines from report.json; copied into the take as signs.csv.
    pub signs: Option<PathBuf>,
    /// Zero-phase low-pass cut-off in Hz for the tracks before solving; `None` = the solver's
    /// default (measured best), unless `smooth_off`.
    pub smooth_hz: Option<f64>,
    /// Solve the tracks as they are, without smoothing.
    pub smooth_off: bool,
    /// Let a still, lowest foot stand on the floor when choosing depth signs
    /// (`SolveConfig::floor_contact`); off for takes without a floor under the feet.
    pub floor_contact: bool,
    /// Refine the reconstruction jointly after the signs (`SolveConfig::refine`).
    pub refine: bool,
    /// Read the markers' apparent sizes as a depth cue (`SolveConfig::size_cue`): right for
    /// spheres; off for markers whose image size does not follow their distance.
    pub size_cue: bool,
    /// Solve again with a thigh flipped where the first reading leaves a seen limb too long
    /// (`SolveConfig::second_look`).
    pub second_look: bool,
    /// Vertical field of view of the camera in degrees; `None` = scaled orthographic.
    pub fov_deg: Option<f64>,
    /// Key-frame reduction tolerance in degrees.
    pub key_tolerance_deg: f64,
    /// How take.glb interpolates between its key frames.
    pub glb_keys: GlbKeys,
    /// Overwrite an existing take folder.
    pub force: bool,
    /// Longest gap (frames) that gap filling bridges.
    pub max_gap_frames: usize,
    /// Stop after tracking (tracks.csv, preview.png, report.json): `monocap track`.
    pub track_only: bool,
    /// How the video is read: frame rate, interlacing, decoder.
    pub video_options: monocap_video::OpenOptions,
}

/// take.glb's key frames.
///
/// Linear is the default because every importer plays it as written; cubic keeps about a
/// quarter of the frames instead of over half, but Blender's glTF importer (3.4) drops the
/// CUBICSPLINE tangents and plays such a file up to 28° off between keys (BENCHMARKS.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum GlbKeys {
    /// LINEAR samplers (slerp), keys from the split reduction, as in take.x.
    #[default]
    Linear,
    /// CUBICSPLINE samplers, keys and tangents from the cubic Hermite reduction.
    Cubic,
}

impl GlbKeys {
    /// The name used on the command line and in manifest.json.
    pub fn name(self) -> &'static str {
        match self {
            GlbKeys::Linear => "linear",
            GlbKeys::Cubic => "cubic",
        }
    }
}

/// Gaps up to a second at 25 fps are bridged by interpolation; longer ones stay predicted.
pub use monocap_track::DEFAULT_MAX_GAP_FRAMES;
/// Frames shown in the overlay preview strip.
pub const PREVIEW_FRAMES: usize = 6;

impl CaptureConfig {
    /// Defaults for everything but the input and output.
    pub fn new(video: PathBuf, out: PathBuf) -> Self {
        CaptureConfig {
            video,
            out,
            markers: MarkerSet::full12(),
            height_m: 1.75,
            start_s: None,
            end_s: None,
            character: None,
            corrections: None,
            signs: None,
            smooth_hz: None,
            smooth_off: false,
            floor_contact: true,
            refine: true,
            size_cue: true,
            second_look: true,
            fov_deg: Some(monocap_solve::DEFAULT_FOV_DEG),
            key_tolerance_deg: 0.5,
            glb_keys: GlbKeys::Linear,
            force: false,
            max_gap_frames: DEFAULT_MAX_GAP_FRAMES,
            track_only: false,
            video_options: monocap_video::OpenOptions::default(),
        }
    }
}

/// How a caller watches a long run: one stage after another, each with a frame count.
pub trait Progress {
    /// A stage begins; `total` frames if known.
    fn begin(&mut self, stage: &str, total: Option<u64>);
    /// `done` frames of the current stage are finished.
    fn advance(&mut self, done: u64);
    /// The current stage is over.
    fn end(&mut self);
    /// Something the user should know about how the run goes (e.g. why it tracks from frame 0).
    fn note(&mut self, _message: &str) {}
}

/// Watches nothing.
pub struct NoProgress;

impl Progress for NoProgress {
    fn begin(&mut self, _: &str, _: Option<u64>) {}
    fn advance(&mut self, _: u64) {}
    fn end(&mut self) {}
}

/// Why a capture stopped, sorted by what the user should do about it.
#[derive(Debug, thiserror::Error)]
pub enum CaptureError {
    /// The input cannot be used as given (bad video, no markers, bad window, ...).
    #[error("{0}")]
    Input(String),
    /// The take was written but the tracker needs help at the frames listed.
    #[error("{message}")]
    NeedsCorrection {
        /// What to correct, most important first.
        message: String,
        /// The report that was written.
        report: Box<Report>,
    },
    /// A file of the take could not be written or moved into place (a full disk, no write
    /// permission): the message names the file.
    #[error("{0}")]
    Io(String),
    /// A failure inside monocap (a bug).
    #[error("{0}")]
    Internal(String),
}

impl CaptureError {
    /// The process exit code for this error: 2 bad input, 3 needs correction, 74 a file that
    /// could not be written (sysexits' EX_IOERR), 70 internal (EX_SOFTWARE).
    pub fn exit_code(&self) -> u8 {
        match self {
            CaptureError::Input(_) => 2,
            CaptureError::NeedsCorrection { .. } => 3,
            CaptureError::Io(_) => 74,
            CaptureError::Internal(_) => 70,
        }
    }
}

fn input(e: impl std::fmt::Display) -> CaptureError {
    CaptureError::Input(e.to_string())
}

fn internal(e: impl std::fmt::Display) -> CaptureError {
    CaptureError::Internal(e.to_string())
}

fn io_error(e: impl std::fmt::Display) -> CaptureError {
    CaptureError::Io(e.to_string())
}

/// Decoded frames queued ahead of the tracker: enough to ride out a slow frame, few enough
/// that memory stays flat (8 PAL frames are 10 MB).
pub const DECODE_QUEUE_FRAMES: usize = 8;

/// Runs the whole pipeline and writes the take folder; see the crate docs.
pub fn capture(
    config: &CaptureConfig,
    progress: &mut dyn Progress,
) -> Result<Report, CaptureError> {
    let t_all = Instant::now();
    take::check_inputs(&config.out, &inputs(config))?;
    let mut take = take::TakeDir::prepare(
        &config.out,
        take::Replace {
            force: config.force,
            correcting: config.corrections.is_some() || config.signs.is_some(),
            track_only: config.track_only,
        },
    )?;
    // Sign fixes are read before the long stages, so a bad line stops the run at once.
    let sign_fixes = take.sign_fixes(config.signs.as_deref())?;
    let signs_source = config
        .signs
        .clone()
        .unwrap_or_else(|| take.path("signs.csv"))
        .display()
        .to_string();
    // So is the character: a missing or broken file stops the run before tracking.
    let character = config
        .character
        .as_deref()
        .map(|p| monocap_xfile::XFile::read(p).map_err(input))
        .transpose()?;
    let mut times: Vec<StageTime> = Vec::new();

    // Decode: open and find the window.
    let t = Instant::now();
    let mut source =
        monocap_video::open_with(&config.video, &config.video_options).map_err(input)?;
    let info = source.info().clone();
    for n in &info.notes {
        progress.note(&format!("{}: {n}", config.video.display()));
    }
    let fps = info.fps.as_f64();
    if fps <= 0.0 {
        return Err(input(format!(
            "{}: the video has no usable frame rate",
            config.video.display()
        )));
    }
    let window = take::window(&config.video, &info, config.start_s, config.end_s)?;
    // Whether the take was made from other input, decided before the take's kept files are
    // checked against this video: they belong to the video they were made for (applied to
    // another one they pinned its markers and limbs at that video's places), and judged
    // against this one a line past its end was reported instead of whose file it is.
    let previous = take.previous_tracks(&config.video, &window, &config.markers, &info)?;
    if let take::Previous::Other(why) = &previous {
        let kept: Vec<&str> = [
            (
                "corrections.csv",
                config.corrections.is_none() && take.keeps_corrections(),
            ),
            (
                "signs.csv",
                config.signs.is_none() && !sign_fixes.is_empty(),
            ),
        ]
        .into_iter()
        .filter_map(|(name, kept)| kept.then_some(name))
        .collect();
        if !kept.is_empty() {
            return Err(input(format!(
                "{}: {why}, and its {} belong to that take; move {} out of the folder to capture into it, or choose another --out",
                config.out.display(),
                kept.join(" and "),
                if kept.len() == 1 { "it" } else { "them" }
            )));
        }
    }
    if window.first > 0 {
        source.seek(window.first).map_err(input)?;
    }
    let init = source.next_frame().map_err(input)?.ok_or_else(|| {
        input(format!(
            "{}: no frame at {:.3} s",
            config.video.display(),
            window.first as f64 / fps
        ))
    })?;
    times.push(StageTime::new("open", t));

    // Label the init pose.
    let t = Instant::now();
    let annotated = take.path("init_annotated.png");
    let calibration = monocap_track::label_init(
        &init.image,
        0,
        &config.markers,
        &LabelConfig {
            threshold: None,
            annotate_on_failure: Some(annotated.clone()),
        },
    )
    .map_err(|e| {
        input(format!(
            "{}: frame {} (t = {:.2} s): {e}\n  {}\n  the init frame with the blobs found is in {}",
            config.video.display(),
            window.first,
            window.first as f64 / fps,
            brightness_note(&init.image),
            annotated.display()
        ))
    })?;
    times.push(StageTime::new("label", t));
    // The limbs the solve will have are known from the init pose: a sign fix naming another, or
    // frames past the end, stops the run before anything in the take is rewritten.
    monocap_solve::signfix::resolve(
        &sign_fixes,
        &monocap_solve::limb_names(&config.markers, &calibration.init_positions),
        window.len().map(|n| n as usize),
        &signs_source,
    )
    .map_err(input)?;

    // Corrections: the user's, or the ones the take already keeps, checked against the take.
    let mut bounds = monocap_track::correct::CorrectionBounds {
        markers: &config.markers,
        frames: window.len().map(|n| n as usize),
        width: calibration.width,
        height: calibration.height,
    };
    let checked = take.corrections(config.corrections.as_deref(), &bounds)?;
    let corrections = &checked.corrections;
    if !config.track_only {
        // The solver and the skeleton (and the character) on the init frame alone, so a marker
        // set they cannot use stops the run now, not after tracking.
        export::check_solvable(config, &calibration, fps, character.as_ref())?;
    }
    let previous = match previous {
        take::Previous::Tracks(t) => Some(t),
        take::Previous::Other(why) => {
            if !corrections.is_empty() {
                progress.note(&format!(
                    "{}: {why}; tracking from frame 0 rather than from the first correction",
                    config.out.display()
                ));
            }
            None
        }
        take::Previous::None => None,
    };

    // Track (decode runs on its own thread ahead of the tracker).
    let t = Instant::now();
    let track_cfg = TrackConfig {
        fps,
        ..TrackConfig::default()
    };
    let total = window.len();
    let restart = match (&previous, corrections.iter().map(|c| c.frame).min()) {
        (Some(prev), Some(first)) if first < prev.frames.len() => Some(first),
        _ => None,
    };
    progress.begin("track", total);
    let mut preview = preview::Collector::new(total.unwrap_or(0), PREVIEW_FRAMES);
    let run = {
        let start_index = restart.unwrap_or(0) as u64;
        let mut first_frame = Some(init);
        if start_index > 0 {
            // Re-tracking from a correction: decode from that frame, the earlier ones are kept.
            source.seek(window.first + start_index).map_err(input)?;
            first_frame = None;
        }
        let decoder = monocap_video::spawn_decoder(source, DECODE_QUEUE_FRAMES);
        let recycler = decoder.recycler();
        let mut decode_error: Option<monocap_video::VideoError> = None;
        let limit = window.len().map(|l| l - start_index);
        let frames = first_frame
            .into_iter()
            .map(Ok)
            .chain(decoder)
            .map_while(|r| match r {
                Ok(f) => Some(f),
                Err(e) => {
                    decode_error = Some(e);
                    None
                }
            })
            .take(limit.map_or(usize::MAX, |l| l as usize))
            .map(|f| {
                let i = f.index.saturating_sub(window.first) as usize;
                preview.offer(i, &f.image);
                progress.advance(i as u64 + 1);
                Recycled {
                    image: Some(f.image),
                    to: recycler.clone(),
                }
            });
        let run = match (&previous, restart) {
            (Some(prev), Some(_)) => {
                monocap_track::retrack(prev, frames, &calibration, &track_cfg, corrections)
            }
            _ => monocap_track::track_all(frames, &calibration, &track_cfg, corrections),
        }
        .map_err(input)?;
        if let Some(e) = decode_error {
            // Frames before the corrupt one were tracked; say where the video broke.
            return Err(input(format!(
                "{e} (after {} good frames of the window; the take was not written)",
                run.tracks.frames.len()
            )));
        }
        run
    };
    progress.end();
    times.push(StageTime::new("track", t));
    let mut tracks: Tracks = run.tracks;
    if tracks.frames.is_empty() {
        return Err(input(format!(
            "{}: the window holds no frames",
            config.video.display()
        )));
    }
    if !corrections.is_empty() && bounds.frames != Some(tracks.frames.len()) {
        // The video's length was not known before tracking: check the frames again.
        bounds.frames = Some(tracks.frames.len());
        checked.recheck(&bounds)?;
    }

    // Fill gaps.
    let t = Instant::now();
    let filled = monocap_track::fill_gaps(&mut tracks, &config.markers, config.max_gap_frames);
    times.push(StageTime::new("fill", t));

    let help: Vec<report::Help> = run
        .help
        .iter()
        .map(|h| report::Help {
            frame: h.frame,
            marker: h.marker.clone(),
            kind: h.kind,
            reason: h.reason.clone(),
            importance: h.importance,
        })
        .collect();
    let mut report = Report::new(&config.video, &info, &window, &tracks, filled, help);
    if !info.notes.is_empty() {
        report
            .stages
            .insert("video".into(), serde_json::json!({ "notes": info.notes }));
    }
    report.stage_times = times;
    report.tracked_from_frame = restart.unwrap_or(0);

    // The tracking outputs need only the tracks, so a second thread writes them while the
    // solve (the longest stage after tracking) runs.
    let (written, solved) = std::thread::scope(|scope| {
        let writer = scope.spawn(|| -> Result<StageTime, CaptureError> {
            let t = Instant::now();
            take.write(
                "tracks.csv",
                monocap_track::io::tracks_to_csv(&tracks).as_bytes(),
            )?;
            take.write(
                "preview.png",
                &preview.strip(&config.markers, &tracks).map_err(internal)?,
            )?;
            Ok(StageTime::new("write", t))
        });
        let solved = if config.track_only {
            Ok(())
        } else {
            export::solve_and_export(
                (config, character.as_ref()),
                &take,
                &tracks,
                &calibration.limb_lengths_px,
                (info.width, info.height),
                (&sign_fixes, &signs_source),
                &mut report,
                progress,
            )
        };
        match writer.join() {
            Ok(written) => (written, solved),
            Err(panic) => std::panic::resume_unwind(panic),
        }
    });
    // The write stage goes after fill, where it happened in the data flow.
    let at = report
        .stage_times
        .iter()
        .position(|s| s.stage == "fill")
        .map_or(0, |i| i + 1);
    match (written, solved) {
        (Ok(w), Ok(())) => report.stage_times.insert(at, w),
        (Err(w), Ok(())) => return Err(w),
        (Ok(_), Err(s)) => return Err(s),
        // Both failed (a full disk, say): the solve's error leads, the write's is not lost.
        (Err(w), Err(s)) => {
            return Err(match s {
                CaptureError::Input(m) => CaptureError::Input(format!("{m}; also: {w}")),
                CaptureError::Io(m) => CaptureError::Io(format!("{m}; also: {w}")),
                other => CaptureError::Internal(format!("{other}; also: {w}")),
            });
        }
    }
    report.total_s = t_all.elapsed().as_secs_f64();
    take.write_json("report.json", &report)?;
    take.write_manifest(config, &info, &window)?;
    // Everything succeeded: the files go into place (a failure above left the take as it was).
    take.commit()?;

    let urgent: Vec<&report::Help> = report
        .corrections_needed
        .iter()
        .filter(|h| h.kind.needs_correction())
        .collect();
    if !urgent.is_empty() {
        let list: Vec<String> = urgent
            .iter()
            .take(10)
            .map(|h| format!("  frame {}: {} ({})", h.frame, h.marker, h.reason))
            .collect();
        return Err(CaptureError::NeedsCorrection {
            message: format!(
                "the take in {} needs correction at {} place(s); add lines `marker,frame,x,y` to a corrections file and re-run with --corrections:\n{}",
                config.out.display(),
                urgent.len(),
                list.join("\n")
            ),
            report: Box::new(report),
        });
    }
    Ok(report)
}

/// One line on how bright the init frame is, so "no markers" can be told from "too dark" or
/// "lit but not saturated": the brightest pixel, the share of near-saturated pixels, the mean.
fn brightness_note(image: &monocap_core::RgbImage) -> String {
    let px = image.as_bytes().chunks_exact(3);
    let n = (image.width() as usize * image.height() as usize).max(1);
    let (mut best, mut best_max, mut bright, mut sum) = ([0u8; 3], 0u8, 0usize, 0u64);
    for p in px {
        let m = p[0].max(p[1]).max(p[2]);
        if m > best_max {
            best_max = m;
            best = [p[0], p[1], p[2]];
        }
        if m >= BRIGHT_LEVEL {
            bright += 1;
        }
        sum += u64::from(p[0]) + u64::from(p[1]) + u64::from(p[2]);
    }
    format!(
        "frame brightness: brightest pixel rgb({},{},{}), {:.3}% of pixels at level {BRIGHT_LEVEL} or above, mean level {:.1}{}",
        best[0],
        best[1],
        best[2],
        100.0 * bright as f64 / n as f64,
        sum as f64 / (3 * n) as f64,
        if best_max < BRIGHT_LEVEL {
            " — nothing in this frame is bright enough to be a marker: are the markers lit (UV light, LEDs on) and the exposure right?"
        } else {
            ""
        }
    )
}

/// A marker pixel has at least one channel this bright (markers are near-saturated colours in
/// a dim room; the tracker's automatic threshold sits well below this).
const BRIGHT_LEVEL: u8 = 160;

/// The run's input files with what they are, to refuse a take folder that would overwrite one.
fn inputs(config: &CaptureConfig) -> Vec<(&'static str, &Path)> {
    let mut v: Vec<(&'static str, &Path)> = vec![("the video", &config.video)];
    let optional = [
        ("the character", &config.character),
        ("the corrections file", &config.corrections),
        ("the sign-fixes file", &config.signs),
    ];
    v.extend(
        optional
            .iter()
            .filter_map(|(w, p)| p.as_deref().map(|p| (*w, p))),
    );
    v
}

/// A decoded frame's image that goes back to the decoder when the tracker is done with it, so
/// the decoder converts a later frame into it instead of allocating (`monocap_video::Recycler`).
struct Recycled {
    image: Option<monocap_core::RgbImage>,
    to: monocap_video::Recycler,
}

impl std::borrow::Borrow<monocap_core::RgbImage> for Recycled {
    fn borrow(&self) -> &monocap_core::RgbImage {
        self.image.as_ref().expect("taken only on drop")
    }
}

impl Drop for Recycled {
    fn drop(&mut self) {
        if let Some(image) = self.image.take() {
            self.to.give(image);
        }
    }
}
