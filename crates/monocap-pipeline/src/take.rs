//! The take folder: safe writes, the window of the video a take covers, the manifest that lets
//! it be re-run, and the corrections it keeps.

use crate::{CaptureConfig, CaptureError, input, internal, io_error};
use monocap_core::MarkerSet;
use monocap_track::correct::{self, CorrectionBounds};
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

/// A take folder being written. A run writes into a staging folder inside it
/// ([`STAGING_DIR`]) and [`TakeDir::commit`] moves the files into place only once everything
/// succeeded; a run that fails (or panics) removes its staging folder on drop, so the take
/// keeps the earlier run's files untouched and a new folder is left empty or removed.
///
/// While it lives it holds an OS lock on the take's [`LOCK_FILE`], so a second run into the
/// same folder is refused instead of mixing its files with this one's (the OS drops the lock
/// when the process ends, however it ends), and it is listed for
/// [`clean_up_after_interrupt`].
pub struct TakeDir {
    dir: PathBuf,
    staging: PathBuf,
    created: bool,
    committed: bool,
    /// The open lock file; `None` only after drop has released it.
    lock: Option<std::fs::File>,
    /// This take's entry in [`LIVE`].
    id: u64,
}

/// What a run may do to a take folder that already holds a take.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Replace {
    /// `--force`: replace the take (its kept files stay).
    pub force: bool,
    /// A re-run with corrections or sign fixes, which needs no `--force`.
    pub correcting: bool,
    /// The run writes tracks only (`monocap track`).
    pub track_only: bool,
}

/// The lock file a run holds in its take folder while it writes (removed when it ends).
pub const LOCK_FILE: &str = ".monocap-lock";

/// What an interrupted run must remove: a live take's staging folder, its lock file, and the
/// take folder when the run created it.
struct Live {
    id: u64,
    staging: PathBuf,
    lock: PathBuf,
    created: Option<PathBuf>,
}

/// The takes being written in this process. A commit holds this lock while it moves files, so
/// an interrupt waits for a commit to finish rather than cut it in half.
static LIVE: std::sync::Mutex<Vec<Live>> = std::sync::Mutex::new(Vec::new());

/// Ids for [`LIVE`]'s entries.
static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

fn live() -> std::sync::MutexGuard<'static, Vec<Live>> {
    // A panic elsewhere while holding it leaves the list as it was: still usable.
    LIVE.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Removes what every take being written in this process has left (staging folder, lock
/// file, a take folder the run created and nothing else fills): for a Ctrl-C handler, which
/// then ends the process, so the takes stay as they were before the run. Takes that have
/// committed are no longer listed.
pub fn clean_up_after_interrupt() {
    let mut live = live();
    for l in live.drain(..) {
        let _ = std::fs::remove_dir_all(&l.staging);
        let _ = std::fs::remove_file(&l.lock);
        if let Some(dir) = &l.created {
            let _ = std::fs::remove_dir(dir);
        }
    }
    // Held until the process exits: a run cannot start a commit after this.
    std::mem::forget(live);
}

/// The manifest: what a take was made from, so it can be re-run and checked.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Manifest {
    /// monocap's version.
    pub monocap: String,
    /// The input video as given.
    pub video: PathBuf,
    /// Its size in bytes (an image sequence: its frames' total), to notice a changed input.
    pub video_bytes: u64,
    /// The input video's absolute path (symlinks resolved), to notice another video.
    #[serde(default)]
    pub video_path: Option<PathBuf>,
    /// Its modification time (nanoseconds since 1970), to notice a rewritten input. An integer:
    /// serde_json reads some floats back a unit in the last place off, and a time compared as
    /// seconds in f64 then differed from itself now and then.
    #[serde(default)]
    pub video_modified_ns: Option<u64>,
    /// The frames covered.
    pub window: Window,
    /// Every parameter of the run.
    pub parameters: serde_json::Value,
}

/// A corrections file read and checked once; its lines stay for a second check against the
/// take's length when the video did not tell it before tracking.
#[derive(Debug, Default)]
pub struct CheckedCorrections {
    lines: Vec<correct::CorrectionLine>,
    source: String,
    /// The corrections, sorted by frame.
    pub corrections: Vec<Correction>,
}

impl CheckedCorrections {
    /// Checks the same lines again against `bounds` (the take's length now known).
    pub fn recheck(&self, bounds: &CorrectionBounds) -> Result<(), CaptureError> {
        correct::check_corrections(&self.lines, bounds, &self.source)
            .map(|_| ())
            .map_err(input)
    }
}

/// What an earlier run of a take left to re-track from.
#[derive(Debug)]
pub enum Previous {
    /// No earlier tracks (or no readable manifest): track from frame 0.
    None,
    /// The earlier run's tracks, of the same video, window and markers.
    Tracks(Tracks),
    /// The earlier run was made from other input: why, in words.
    Other(String),
}

impl Manifest {
    /// Why a run of `video` (`info`), `window` and `markers` is not the run this manifest
    /// records, or `None` when it is the same as far as the manifest can tell.
    pub fn differs(
        &self,
        video: &Path,
        window: &Window,
        markers: &MarkerSet,
        info: &VideoInfo,
    ) -> Option<String> {
        // The resolved paths decide when both are known (the same relative path run from
        // another folder is another file); the path as given only when one is not.
        let now = video.canonicalize().ok();
        let was = self.video_path.clone();
        let other = match (&was, &now) {
            (Some(a), Some(b)) => a != b,
            _ => self.video != video,
        };
        if other {
            return Some(format!(
                "the take was captured from {}, not {}",
                self.video.display(),
                video.display()
            ));
        }
        let (bytes, modified_now) = fingerprint(video);
        if self.video_bytes != bytes {
            return Some(format!(
                "{} is {bytes} bytes, the take's video was {}",
                video.display(),
                self.video_bytes
            ));
        }
        let modified = (self.video_modified_ns, modified_now);
        if matches!(modified, (Some(a), Some(b)) if a != b) {
            return Some(format!(
                "{} was modified after the take was captured",
                video.display()
            ));
        }
        if self.window != *window {
            return Some("the window (--start/--end) is not the take's".into());
        }
        let p = &self.parameters;
        let names: Vec<&str> = markers.markers.iter().map(|m| m.name.as_str()).collect();
        let was_names: Option<Vec<&str>> = p["marker_names"]
            .as_array()
            .map(|a| a.iter().filter_map(|v| v.as_str()).collect());
        if was_names.is_some_and(|w| w != names) {
            return Some("the marker set is not the take's".into());
        }
        let same_picture = p["width"].as_u64() == Some(u64::from(info.width))
            && p["height"].as_u64() == Some(u64::from(info.height))
            && p["fps"]
                .as_f64()
                .is_some_and(|f| (f - info.fps.as_f64()).abs() <= 1e-9 * f.abs());
        if !same_picture {
            return Some("the video's size or frame rate is not the take's".into());
        }
        None
    }
}

/// What tells a re-run that its video changed: a file's size and modification time, or for an
/// image sequence (a folder or a `frame_%05d.png` pattern) its frames' total size and latest
/// modification (the folder's own entry does not change when a frame is rewritten in place,
/// and a pattern is no file at all: re-rendered frames went unnoticed).
fn fingerprint(video: &Path) -> (u64, Option<u64>) {
    if video.is_file() {
        let bytes = std::fs::metadata(video).map(|m| m.len()).unwrap_or(0);
        return (bytes, modified_ns(video));
    }
    let files = monocap_video::ImageSequence::frame_files(video).unwrap_or_default();
    let bytes = files
        .iter()
        .filter_map(|f| std::fs::metadata(f).ok())
        .map(|m| m.len())
        .sum();
    (bytes, files.iter().filter_map(|f| modified_ns(f)).max())
}

/// A file's modification time in seconds since 1970, when the system gives one.
fn modified_ns(path: &Path) -> Option<u64> {
    let t = std::fs::metadata(path).ok()?.modified().ok()?;
    u64::try_from(t.duration_since(std::time::UNIX_EPOCH).ok()?.as_nanos()).ok()
}

/// Opens and locks the take folder's [`LOCK_FILE`], refusing a folder another run is writing.
fn lock_take(dir: &Path) -> Result<std::fs::File, CaptureError> {
    let path = dir.join(LOCK_FILE);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| {
            io_error(format!(
                "{}: cannot create the lock file: {e}",
                path.display()
            ))
        })?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(input(format!(
            "{}: another monocap run is writing this take (it holds {}); wait for it to end, or choose another --out",
            dir.display(),
            path.display()
        ))),
        // A file system without locks (some network mounts) runs unlocked, as runs did before
        // there was a lock, rather than refuse every capture there.
        Err(std::fs::TryLockError::Error(_)) => Ok(file),
    }
}

/// Removes a file, if there is one.
fn remove_if_present(path: &Path) -> std::io::Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    }
}

impl Drop for TakeDir {
    /// A run that did not commit leaves nothing of its own: the staging folder goes, and so
    /// does a take folder this run created, if nothing else is in it.
    fn drop(&mut self) {
        live().retain(|l| l.id != self.id);
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
        // The lock file goes before the lock is released, so no other run can lock the file
        // and then see it vanish.
        let _ = std::fs::remove_file(self.dir.join(LOCK_FILE));
        self.lock = None;
        if !self.committed && self.created {
            let _ = std::fs::remove_dir(&self.dir);
        }
    }
}

/// Names of the files a take folder holds; an existing folder with any of them is a take.
pub const TAKE_FILES: [&str; 4] = ["manifest.json", "report.json", "tracks.csv", "take.bvh"];

/// Every file a run writes into a take, report.json and manifest.json last (they are moved
/// into place last, so a take with them is complete). A file of these the run did not write
/// (take.bvh of a `monocap track` run, character.x without `--character`) is removed when the
/// run commits, so a take never mixes two runs (init_annotated.png, which a run that cannot
/// label its init frame leaves as a diagnostic, goes with the next run that can).
pub const OUTPUT_FILES: [&str; 12] = [
    "init_annotated.png",
    "tracks.csv",
    "preview.png",
    "joints.csv",
    "angles.csv",
    "take.bvh",
    "take.x",
    "take.glb",
    "take.trc",
    "character.x",
    "report.json",
    "manifest.json",
];

/// The user's files a take keeps between runs; replaced only by a run given a new one.
pub const KEPT_FILES: [&str; 2] = ["corrections.csv", "signs.csv"];

/// The folder inside a take where a run writes before it commits.
pub const STAGING_DIR: &str = ".monocap-staging";

/// Refuses a take folder `dir` that would overwrite one of the run's own `inputs` (what the
/// input is, e.g. "the video", and its path): the same file (symlinks and hard links too) as a
/// file the take writes, or an input folder that is the take folder itself.
pub fn check_inputs(dir: &Path, inputs: &[(&str, &Path)]) -> Result<(), CaptureError> {
    for (what, p) in inputs {
        if p.is_dir() && monocap_core::fsutil::same_file(p, dir) {
            return Err(input(format!(
                "--out {}: is {what} itself; the take would be written among its files, choose another folder",
                dir.display()
            )));
        }
        let names = OUTPUT_FILES.iter().chain(&KEPT_FILES);
        if let Some(name) = names
            .filter(|n| !(*what == "the corrections file" && **n == "corrections.csv"))
            .filter(|n| !(*what == "the sign-fixes file" && **n == "signs.csv"))
            .find(|n| monocap_core::fsutil::same_file(p, &dir.join(n)))
        {
            return Err(input(format!(
                "--out {}: {what} {} is the take's {name}, which this run writes; monocap never modifies its input, choose another folder",
                dir.display(),
                p.display()
            )));
        }
    }
    Ok(())
}

impl TakeDir {
    /// Creates the folder, refusing to overwrite an existing take unless `--force` or a
    /// re-run with corrections or sign fixes is asked for (`replace`), refusing to turn a full
    /// take into tracks only without `--force`, and refusing a take file's name that is not a
    /// regular file (a folder, a FIFO).
    pub fn prepare(dir: &Path, replace: Replace) -> Result<TakeDir, CaptureError> {
        let existing = TAKE_FILES.iter().any(|f| dir.join(f).exists());
        if existing && !replace.force && !replace.correcting {
            return Err(input(format!(
                "{} already holds a take; pass --force to overwrite it (its corrections.csv and signs.csv are kept), or --corrections FILE or --signs FILE to re-run with them",
                dir.display()
            )));
        }
        // A track-only run commits no animation, and the commit removes what a run did not
        // write: a correction re-run with `monocap track` took a full take's exports with it.
        if replace.track_only && !replace.force && dir.join("take.bvh").exists() {
            return Err(input(format!(
                "{} holds a full take (take.bvh and the other exports); `monocap track` writes tracks only and would remove them: re-run it with `monocap capture` (with the same --corrections), or pass --force to keep only the tracks",
                dir.display()
            )));
        }
        if dir.exists() && !dir.is_dir() {
            return Err(input(format!("--out {}: is not a folder", dir.display())));
        }
        for name in OUTPUT_FILES.iter().chain(&KEPT_FILES) {
            monocap_core::fsutil::check_replaceable(&dir.join(name)).map_err(input)?;
        }
        let created = !dir.exists();
        std::fs::create_dir_all(dir).map_err(|e| {
            io_error(format!(
                "{}: cannot create the take folder: {e}",
                dir.display()
            ))
        })?;
        let lock = lock_take(dir)?;
        let staging = dir.join(STAGING_DIR);
        let id = NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        // Listed before the staging folder exists, so an interrupt from here on removes it.
        live().push(Live {
            id,
            staging: staging.clone(),
            lock: dir.join(LOCK_FILE),
            created: created.then(|| dir.to_path_buf()),
        });
        // From here on, drop undoes what this run did.
        let take = TakeDir {
            dir: dir.to_path_buf(),
            staging,
            created,
            committed: false,
            lock: Some(lock),
            id,
        };
        // What an interrupted run left (no other run is writing: the lock says so).
        let _ = std::fs::remove_dir_all(&take.staging);
        let _ = std::fs::remove_file(&take.staging);
        std::fs::create_dir(&take.staging).map_err(|e| {
            io_error(format!(
                "{}: cannot create the staging folder: {e}",
                take.staging.display()
            ))
        })?;
        Ok(take)
    }

    /// The path of a file in the take as it is (an earlier run's, until this run commits).
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Where this run writes the take's file `name` before it commits.
    pub fn staged(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    /// Writes a file of this run atomically (into the staging folder).
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), CaptureError> {
        let p = self.staged(name);
        monocap_core::fsutil::write_atomic(&p, bytes)
            .map_err(|e| io_error(format!("{}: cannot write: {e}", self.path(name).display())))
    }

    /// Writes a value as pretty JSON.
    pub fn write_json<T: Serialize>(&self, name: &str, value: &T) -> Result<(), CaptureError> {
        let text = serde_json::to_string_pretty(value).map_err(internal)?;
        self.write(name, text.as_bytes())
    }

    /// Moves this run's files into the take: an earlier run's report.json and manifest.json
    /// go first (so an interruption leaves no complete-looking mix), then every output this
    /// run wrote replaces its old one and every output it did not write is removed, report.json
    /// and manifest.json last. Kept files this run did not replace stay.
    pub fn commit(&mut self) -> Result<(), CaptureError> {
        // An interrupt waits until the files are in place (see LIVE).
        let mut live = live();
        let io = |p: &Path, e: std::io::Error| io_error(format!("{}: {e}", p.display()));
        for name in ["manifest.json", "report.json"] {
            remove_if_present(&self.path(name)).map_err(|e| io(&self.path(name), e))?;
        }
        // The kept files first and manifest.json last (OUTPUT_FILES ends with it): a crash
        // part-way never leaves a manifest over files of another run.
        for name in KEPT_FILES.iter().chain(&OUTPUT_FILES) {
            let (from, to) = (self.staged(name), self.path(name));
            if from.exists() {
                monocap_core::fsutil::check_replaceable(&to).map_err(input)?;
                std::fs::rename(&from, &to).map_err(|e| io(&to, e))?;
            } else if OUTPUT_FILES.contains(name) {
                remove_if_present(&to).map_err(|e| io(&to, e))?;
            }
        }
        self.committed = true;
        let _ = std::fs::remove_dir_all(&self.staging);
        // Committed: an interrupt now leaves the take as it is, lock file aside (an unlocked
        // lock file is harmless: the next run locks it).
        live.retain(|l| l.id != self.id);
        Ok(())
    }

    /// The corrections to apply, checked against the take (`bounds`) so each error names the
    /// file and line: a given file is kept in the take as corrections.csv once it passes;
    /// without one, the take's own corrections.csv (from an earlier run) is used.
    pub fn corrections(
        &self,
        given: Option<&Path>,
        bounds: &CorrectionBounds,
    ) -> Result<CheckedCorrections, CaptureError> {
        let read = |p: &Path, bytes: &[u8]| {
            let source = p.display().to_string();
            let lines = correct::correction_lines(bytes, &source).map_err(input)?;
            let corrections = correct::check_corrections(&lines, bounds, &source).map_err(input)?;
            Ok(CheckedCorrections {
                lines,
                source,
                corrections,
            })
        };
        Ok(self
            .kept_file(given, "corrections.csv", true, read)?
            .unwrap_or_default())
    }

    /// Whether the take keeps a corrections.csv with a correction in it (one that cannot be
    /// read or parsed counts: it is the take's file whatever it says).
    pub fn keeps_corrections(&self) -> bool {
        let kept = self.path("corrections.csv");
        match std::fs::read(&kept) {
            Ok(bytes) => correct::correction_lines(&bytes, "").map_or(true, |l| !l.is_empty()),
            Err(_) => kept.exists(),
        }
    }

    /// The sign fixes to apply: a given file, else the take's signs.csv from an earlier run.
    /// A given file is kept only once the solve has used it ([`TakeDir::keep_sign_fixes`]):
    /// a limb it names may turn out not to exist.
    pub fn sign_fixes(
        &self,
        given: Option<&Path>,
    ) -> Result<Vec<monocap_solve::signfix::SignFix>, CaptureError> {
        match self.kept_file(given, "signs.csv", false, |p, _| {
            monocap_solve::signfix::read_sign_fixes(p).map_err(input)
        })? {
            Some(f) => Ok(f),
            None => Ok(Vec::new()),
        }
    }

    /// Keeps a copy of the sign-fixes file `given` as the take's signs.csv.
    pub fn keep_sign_fixes(&self, given: &Path) -> Result<(), CaptureError> {
        self.kept_file(Some(given), "signs.csv", true, |_, _| Ok(()))
            .map(|_| ())
    }

    /// A user's file the take keeps a copy of as `name`: `given` is read once and parsed by
    /// `parse` (path and bytes), and with `copy` those same bytes are kept once they parse;
    /// else the kept copy from an earlier run is read; `None` when neither exists.
    fn kept_file<T>(
        &self,
        given: Option<&Path>,
        name: &str,
        copy: bool,
        parse: impl Fn(&Path, &[u8]) -> Result<T, CaptureError>,
    ) -> Result<Option<T>, CaptureError> {
        let kept = self.path(name);
        let read = |p: &Path| std::fs::read(p).map_err(|e| input(format!("{}: {e}", p.display())));
        match given {
            Some(p) => {
                let bytes = read(p)?;
                let value = parse(p, &bytes)?;
                if copy && !monocap_core::fsutil::same_file(p, &kept) {
                    self.write(name, &bytes)?;
                }
                Ok(Some(value))
            }
            None if kept.exists() => parse(&kept, &read(&kept)?).map(Some),
            None => Ok(None),
        }
    }

    /// The tracks of an earlier run of the same video (path, size, modification time), window,
    /// marker set and picture, if the take has them; else why not.
    pub fn previous_tracks(
        &self,
        video: &Path,
        window: &Window,
        markers: &MarkerSet,
        info: &VideoInfo,
    ) -> Result<Previous, CaptureError> {
        let (m, t) = (self.path("manifest.json"), self.path("tracks.csv"));
        if !m.exists() || !t.exists() {
            return Ok(Previous::None);
        }
        let Ok(text) = std::fs::read_to_string(&m) else {
            return Ok(Previous::None);
        };
        let Ok(manifest) = serde_json::from_str::<Manifest>(&text) else {
            return Ok(Previous::None);
        };
        if let Some(why) = manifest.differs(video, window, markers, info) {
            return Ok(Previous::Other(why));
        }
        monocap_track::io::read_tracks_csv(&t)
            .map(Previous::Tracks)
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
        let (video_bytes, video_modified_ns) = fingerprint(&c.video);
        let manifest = Manifest {
            monocap: env!("CARGO_PKG_VERSION").to_string(),
            video: c.video.clone(),
            video_bytes,
            video_path: c.video.canonicalize().ok(),
            video_modified_ns,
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
                "second_look": c.second_look,
                "fov_deg": c.fov_deg,
                "key_tolerance_deg": c.key_tolerance_deg,
                "glb_keys": c.glb_keys.name(),
                "max_gap_frames": c.max_gap_frames,
                "track_only": c.track_only,
                "fps_given": c.video_options.fps.map(|r| format!("{}/{}", r.num, r.den)),
                "fields": c.video_options.fields.name(),
                "prefer_ffmpeg": c.video_options.prefer_ffmpeg,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_manifest_read_back_matches_its_own_video() {
        // The modification time was kept as f64 seconds: serde_json read about one in eight
        // back a unit in the last place off, and a --corrections re-run tracked from frame 0.
        // NTSC's 30000/1001 fps is read back to within rounding too.
        let tmp = tempfile::tempdir().unwrap();
        let video = tmp.path().join("v.y4m");
        std::fs::write(&video, b"frames").unwrap();
        let info = VideoInfo {
            width: 320,
            height: 240,
            fps: monocap_video::Rational {
                num: 30000,
                den: 1001,
            },
            frame_count: Some(1),
            container: "Y4M".into(),
            codec: "yuv444p".into(),
            decoder: "built-in Y4M".into(),
            rotation: 0,
            notes: Vec::new(),
            field_order: None,
        };
        let window = Window {
            first: 0,
            last: Some(1),
        };
        let set = MarkerSet::full12();
        let file = std::fs::File::options().write(true).open(&video).unwrap();
        for i in 0..64u64 {
            let t = std::time::UNIX_EPOCH
                + std::time::Duration::from_nanos(1_766_384_675_000_000_000 + i * 123_456_789);
            file.set_modified(t).unwrap();
            let m = Manifest {
                monocap: "test".into(),
                video: video.clone(),
                video_bytes: 6,
                video_path: video.canonicalize().ok(),
                video_modified_ns: modified_ns(&video),
                window,
                parameters: serde_json::json!({
                    "marker_names": set.markers.iter().map(|m| m.name.clone()).collect::<Vec<_>>(),
                    "fps": info.fps.as_f64(),
                    "width": info.width,
                    "height": info.height,
                }),
            };
            let back: Manifest =
                serde_json::from_str(&serde_json::to_string_pretty(&m).unwrap()).unwrap();
            assert_eq!(back.differs(&video, &window, &set, &info), None, "time {i}");
        }
        file.set_modified(std::time::SystemTime::now()).unwrap();
    }

    #[test]
    fn a_run_that_does_not_commit_leaves_the_take_as_it_was() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("take");
        // Into a new folder: nothing is left.
        let t = TakeDir::prepare(&dir, Replace::default()).unwrap();
        t.write("tracks.csv", b"new").unwrap();
        drop(t);
        assert!(!dir.exists());
        // A committed run replaces its outputs and removes those it did not write.
        std::fs::create_dir(&dir).unwrap();
        for f in ["tracks.csv", "take.bvh", "corrections.csv"] {
            std::fs::write(dir.join(f), b"old").unwrap();
        }
        let t = TakeDir::prepare(
            &dir,
            Replace {
                force: true,
                ..Replace::default()
            },
        )
        .unwrap();
        t.write("tracks.csv", b"new").unwrap();
        drop(t);
        assert_eq!(std::fs::read(dir.join("tracks.csv")).unwrap(), b"old");
        let mut t = TakeDir::prepare(
            &dir,
            Replace {
                force: true,
                ..Replace::default()
            },
        )
        .unwrap();
        t.write("tracks.csv", b"new").unwrap();
        t.commit().unwrap();
        assert_eq!(std::fs::read(dir.join("tracks.csv")).unwrap(), b"new");
        assert!(!dir.join("take.bvh").exists() && !dir.join(STAGING_DIR).exists());
        assert_eq!(std::fs::read(dir.join("corrections.csv")).unwrap(), b"old");
    }
}
