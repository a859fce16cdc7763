//! report.json: what a capture found and did, for a person and for scripts.

use crate::take::Window;
use monocap_track::{TrackState, Tracks};
use monocap_video::VideoInfo;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// Per-marker counts of frames in each tracking state.
#[derive(Clone, Debug, Default, Serialize, PartialEq, Eq)]
pub struct MarkerCounts {
    /// Marker name.
    pub marker: String,
    /// Frames measured by the tracker.
    pub tracked: usize,
    /// Frames bridged by prediction or gap filling.
    pub predicted: usize,
    /// Frames where the marker was hidden.
    pub occluded: usize,
    /// Frames where the tracker had given up.
    pub lost: usize,
    /// Frames pinned by a correction.
    pub manual: usize,
}

/// A place where the tracker needs a person's help.
#[derive(Clone, Debug, Serialize)]
pub struct Help {
    /// Frame of the take.
    pub frame: usize,
    /// Marker name.
    pub marker: String,
    /// Lost, identity doubtful (both need a correction) or re-acquired (a look).
    pub kind: monocap_track::HelpKind,
    /// Why.
    pub reason: String,
    /// Higher is more urgent.
    pub importance: f64,
}

/// How long one stage took.
#[derive(Clone, Debug, Serialize)]
pub struct StageTime {
    /// Stage name.
    pub stage: String,
    /// Wall-clock seconds.
    pub seconds: f64,
}

impl StageTime {
    /// The time since `start` for `stage`.
    pub fn new(stage: &str, start: Instant) -> StageTime {
        StageTime {
            stage: stage.to_string(),
            seconds: start.elapsed().as_secs_f64(),
        }
    }
}

/// Everything report.json holds.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The input video.
    pub video: String,
    /// Container / codec / decoder.
    pub decoder: String,
    /// Frames in the take.
    pub frames: usize,
    /// Frames per second.
    pub fps: f64,
    /// First video frame of the take.
    pub first_video_frame: u64,
    /// First take frame this run tracked: 0 for a full run, the earliest corrected frame when
    /// a correction re-run kept the earlier frames of the take's tracks.csv.
    pub tracked_from_frame: usize,
    /// Per-marker state counts (after gap filling).
    pub markers: Vec<MarkerCounts>,
    /// Marker-frames bridged by gap filling.
    pub gap_filled: usize,
    /// Where the tracker needs help, most important first.
    pub corrections_needed: Vec<Help>,
    /// Extra sections filled by later stages (solve, keys, exports).
    pub stages: serde_json::Map<String, serde_json::Value>,
    /// Time per stage.
    pub stage_times: Vec<StageTime>,
    /// Wall-clock seconds of the whole run.
    pub total_s: f64,
}

impl Report {
    /// A report of the tracking part of a capture.
    pub fn new(
        video: &Path,
        info: &VideoInfo,
        window: &Window,
        tracks: &Tracks,
        gap_filled: usize,
        mut help: Vec<Help>,
    ) -> Report {
        help.sort_by(|a, b| {
            b.importance
                .total_cmp(&a.importance)
                .then(a.frame.cmp(&b.frame))
        });
        Report {
            video: video.display().to_string(),
            decoder: format!("{} / {} / {}", info.container, info.codec, info.decoder),
            frames: tracks.frames.len(),
            fps: tracks.fps,
            first_video_frame: window.first,
            tracked_from_frame: 0,
            markers: counts(tracks),
            gap_filled,
            corrections_needed: help,
            stages: serde_json::Map::new(),
            stage_times: Vec::new(),
            total_s: 0.0,
        }
    }

    /// Frames per second of the whole run.
    pub fn frames_per_second(&self) -> f64 {
        if self.total_s > 0.0 {
            self.frames as f64 / self.total_s
        } else {
            0.0
        }
    }
}

/// Counts each marker's frames per state.
pub fn counts(tracks: &Tracks) -> Vec<MarkerCounts> {
    tracks
        .markers
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let mut c = MarkerCounts {
                marker: name.clone(),
                ..MarkerCounts::default()
            };
            for f in &tracks.frames {
                match f[k].state {
                    TrackState::Tracked => c.tracked += 1,
                    TrackState::Predicted => c.predicted += 1,
                    TrackState::Occluded => c.occluded += 1,
                    TrackState::Lost => c.lost += 1,
                    TrackState::Manual => c.manual += 1,
                }
            }
            c
        })
        .collect()
}
