//! The take folder: safe writes, the window of the video a take covers, the manifest that lets
//! it be re-run, and the corrections it keeps.

use crate::{CaptureConfig, CaptureError, input, internal};
use monocap_track::{Correction, Tracks};
use monocap_video::VideoInfo;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The frames of the video a take covers: `first` to `last` (exclusive, `None` = to the end).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Window {
    /// First video frame (the init pose).
    pub first: u64,
    /// One past the last video frame, when bounded.
    pub last: Option<u64>,
}

impl Window {
    /// Number of frames, when known.
    pub fn len(&self) -> Option<u64> {
        self.last.map(|l| l - self.first)
    }

    /// True for a window known to hold no frame.
    pub fn is_empty(&self) -> bool {
        self.len() == Some(0)
    }
}

/// Turns --start/--end seconds into a frame window, refusing values outside the video.
pub fn window(
    video: &Path,
    info: &VideoInfo,
    start_s: Option<f64>,
    end_s: Option<f64>,
) -> Result<Window, CaptureError> {
    let fps = info.fps.as_f64();
    let duration = info.duration_s();
    let dur_text = duration.map_or("unknown length".to_string(), |d| format!("{d:.2} s long"));
    let check = |name: &str, v: f64| -> Result<u64, CaptureError> {
        if !v.is_finite() || v < 0.0 {
            return Err(input(format!(
                "--{name} {v}: must be a time in seconds ≥ 0"
            )));
        }
        if duration.is_some_and(|d| v > d + 0.5 / fps) {
            return Err(input(format!(
                "--{name} {v} s is beyond the end of {} ({dur_text}, {} frames at {fps:.3} fps)",
                video.display(),
                info.frame_count.unwrap_or(0),
            )));
        }
        Ok((v * fps).round() as u64)
    };
    let first = start_s.map(|s| check("start", s)).transpose()?.unwrap_or(0);
    let mut last = end_s.map(|e| check("end", e)).transpose()?;
    if last.is_none() {
        last = info.frame_count;
    }
    if let Some(l) = last.filter(|l| *l <= first) {
        return Err(input(format!(
            "the window --start {:.3} s to --end {:.3} s of {} holds no frames ({dur_text})",
            first as f64 / fps,
            l as f64 / fps,
            video.display()
        )));
    }
    if let Some(n) = info.frame_count.filter(|n| first >= *n) {
        return Err(input(format!(
            "--start {:.3} s is beyond the end of {} ({n} frames, {dur_text})",
            first as f64 / fps,
            video.display()
        )));
    }
    Ok(Window { first, last })
}

/// A take folder being written.
pub struct TakeDir {
    dir: PathBuf,
}

/// The manifest: what a take was made from, so it can be re-run and checked.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Manifest {
    /// monocap's version.
    pub monocap: String,
    /// The input video as given.
    pub video: PathBuf,
    /// Its size in bytes, to notice a changed input.
    pub video_bytes: u64,
    /// The frames covered.
    pub window: Window,
    /// Every parameter of the run.
    pub parameters: serde_json::Value,
}

/// Names of the files a take folder holds; an existing folder with any of them is a take.
pub const TAKE_FILES: [&str; 4] = ["manifest.json", "report.json", "tracks.csv", "take.bvh"];

impl TakeDir {
    /// Creates the folder, refusing to overwrite an existing take unless `force` or a
    /// re-run with corrections or sign fixes (`correcting`) is asked for.
    pub fn prepare(dir: &Path, force: bool, correcting: bool) -> Result<TakeDir, CaptureError> {
        let existing = TAKE_FILES.iter().any(|f| dir.join(f).exists());
        if existing && !force && !correcting {
            return Err(input(format!(
                "{} already holds a take; pass --force to overwrite it (its corrections.csv and signs.csv are kept), or --corrections FILE or --signs FILE to re-run with them",
                dir.display()
            )));
        }
        std::fs::create_dir_all(dir).map_err(|e| {
            input(format!(
                "{}: cannot create the take folder: {e}",
                dir.display()
            ))
        })?;
        Ok(TakeDir {
            dir: dir.to_path_buf(),
        })
    }

    /// The path of a file in the take.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Writes a file atomically.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), CaptureError> {
        let p = self.path(name);
        monocap_core::fsutil::write_atomic(&p, bytes)
            .map_err(|e| internal(format!("{}: cannot write: {e}", p.display())))
    }

    /// Writes a value as pretty JSON.
    pub fn write_json<T: Serialize>(&self, name: &str, value: &T) -> Result<(), CaptureError> {
        let text = serde_json::to_string_pretty(value).map_err(internal)?;
        self.write(name, text.as_bytes())
    }

    /// The corrections to apply: a given file is read and kept in the take as corrections.csv;
    /// without one, the take's own corrections.csv (from an earlier run) is used.
    pub fn corrections(&self, given: Option<&Path>) -> Result<Vec<Correction>, CaptureError> {
        match self.kept_file(given, "corrections.csv", true, |p| {
            monocap_track::read_corrections(p).map_err(input)
        })? {
            Some(c) => Ok(c),
            None => Ok(Vec::new()),
        }
    }

    /// The sign fixes to apply: a given file, else the take's signs.csv from an earlier run.
    /// A given file is kept only once the solve has used it ([`TakeDir::keep_sign_fixes`]):
    /// a limb it names may turn out not to exist.
    pub fn sign_fixes(
        &self,
        given: Option<&Path>,
    ) -> Result<Vec<monocap_solve::signfix::SignFix>, CaptureError> {
        match self.kept_file(given, "signs.csv", false, |p| {
            monocap_solve::signfix::read_sign_fixes(p).map_err(input)
        })? {
            Some(f) => Ok(f),
            None => Ok(Vec::new()),
        }
    }

    /// Keeps a copy of the sign-fixes file `given` as the take's signs.csv.
    pub fn keep_sign_fixes(&self, given: &Path) -> Result<(), CaptureError> {
        self.kept_file(Some(given), "signs.csv", true, |_| Ok(()))
            .map(|_| ())
    }

    /// A user's file the take keeps a copy of as `name`: `given` is read (and, with `copy`,
    /// copied in once it parses), else the kept copy from an earlier run is read; `None` when
    /// neither exists.
    fn kept_file<T>(
        &self,
        given: Option<&Path>,
        name: &str,
        copy: bool,
        read: impl Fn(&Path) -> Result<T, CaptureError>,
    ) -> Result<Option<T>, CaptureError> {
        let kept = self.path(name);
        match given {
            Some(p) => {
                let value = read(p)?;
                if copy && p.canonicalize().ok() != kept.canonicalize().ok() {
                    let text =
                        std::fs::read(p).map_err(|e| input(format!("{}: {e}", p.display())))?;
                    self.write(name, &text)?;
                }
                Ok(Some(value))
            }
            None if kept.exists() => read(&kept).map(Some),
            None => Ok(None),
        }
    }

    /// The tracks of an earlier run of the same video and window, if the take has them.
    pub fn previous_tracks(
        &self,
        video: &Path,
        window: &Window,
    ) -> Result<Option<Tracks>, CaptureError> {
        let (m, t) = (self.path("manifest.json"), self.path("tracks.csv"));
        if !m.exists() || !t.exists() {
            return Ok(None);
        }
        let Ok(text) = std::fs::read_to_string(&m) else {
            return Ok(None);
        };
        let Ok(manifest) = serde_json::from_str::<Manifest>(&text) else {
            return Ok(None);
        };
        let bytes = std::fs::metadata(video).map(|m| m.len()).unwrap_or(0);
        if manifest.window != *window || manifest.video_bytes != bytes {
            return Ok(None);
        }
        monocap_track::io::read_tracks_csv(&t)
            .map(Some)
            .map_err(input)
    }

    /// The file of `name`'s kind this run used: the one given, else the take's kept copy.
    fn in_force(&self, given: Option<&Path>, name: &str) -> Option<PathBuf> {
        given
            .map(Path::to_path_buf)
            .or_else(|| Some(self.path(name)).filter(|p| p.exists()))
    }

    /// Writes manifest.json.
    pub fn write_manifest(
        &self,
        c: &CaptureConfig,
        info: &VideoInfo,
        window: &Window,
    ) -> Result<(), CaptureError> {
        let manifest = Manifest {
            monocap: env!("CARGO_PKG_VERSION").to_string(),
            video: c.video.clone(),
            video_bytes: std::fs::metadata(&c.video).map(|m| m.len()).unwrap_or(0),
            window: *window,
            parameters: serde_json::json!({
                "markers": c.markers.name,
                "marker_names": c.markers.markers.iter().map(|m| m.name.clone()).collect::<Vec<_>>(),
                "height_m": c.height_m,
                "start_s": c.start_s,
                "end_s": c.end_s,
                "character": c.character,
                "corrections": self.in_force(c.corrections.as_deref(), "corrections.csv"),
                "signs": self.in_force(c.signs.as_deref(), "signs.csv"),
                "smooth_hz": c.smooth_hz,
                "smooth_off": c.smooth_off,
                "floor_contact": c.floor_contact,
                "refine": c.refine,
                "size_cue": c.size_cue,
                "fov_deg": c.fov_deg,
                "key_tolerance_deg": c.key_tolerance_deg,
                "glb_keys": c.glb_keys.name(),
                "max_gap_frames": c.max_gap_frames,
                "track_only": c.track_only,
                "video_container": info.container,
                "video_codec": info.codec,
                "decoder": info.decoder,
                "fps": info.fps.as_f64(),
                "width": info.width,
                "height": info.height,
            }),
        };
        self.write_json("manifest.json", &manifest)
    }
}
