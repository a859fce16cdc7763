//! monocap's tracker: finds the bright markers in each frame, learns their colours and names
//! from the init T-pose, and follows them through occlusions, crossings and dropouts.
//!
//! The central types are [`Calibration`] (what the init frame taught: names, colour classes,
//! positions, limb lengths), [`Tracker`] (one `step` per frame) and [`Tracks`] (marker x frame
//! positions with a [`TrackState`] each), written as tracks.csv by [`io`]:
//!
//! ```
//! use monocap_core::{MarkerSet, RgbImage};
//! use monocap_track::{detect::draw_disc, label::{label_init, template_for, LabelConfig}};
//! use monocap_track::{Tracker, TrackConfig, TrackState};
//! // Draw a T-pose of upper7 markers, then move every marker 2 px right in the next frame.
//! let set = MarkerSet::upper7();
//! let frame = |dx: f64| {
//!     let mut im = RgbImage::new(320, 240).unwrap();
//!     for (p, c) in template_for(&set).unwrap().iter().zip(set.colours()) {
//!         draw_disc(&mut im, 160.0 + 150.0 * p[0] + dx, 180.0 + 150.0 * p[1], 4.0, c.to_array());
//!     }
//!     im
//! };
//! let cal = label_init(&frame(0.0), 0, &set, &LabelConfig::default()).unwrap();
//! let mut tracker = Tracker::new(cal, TrackConfig::default());
//! tracker.step(&frame(0.0));
//! let pts = tracker.step(&frame(2.0));
//! let lh = set.find("l_hand").unwrap();
//! assert_eq!(pts[lh].state, TrackState::Tracked);
//! assert!((pts[lh].x - (160.0 + 150.0 * 0.72 + 2.0)).abs() < 0.1);
//! ```

// Index loops mirror the matrix and histogram formulas they implement; iterator chains would hide them.
#![allow(clippy::needless_range_loop)]

pub mod assign;
pub mod colour;
pub mod correct;
pub mod detect;
pub mod error;
pub mod fill;
pub mod io;
pub mod label;
pub mod track;

pub use colour::ColourClasses;
pub use correct::{parse_corrections, read_corrections};
pub use detect::{Blob, DetectConfig, Detection, Rect, Threshold, detect};
pub use error::TrackError;
pub use fill::{DEFAULT_MAX_GAP_FRAMES, fill_gaps};
pub use label::{Calibration, LabelConfig, label_init};
pub use track::{
    Correction, HelpKind, HelpRequest, TrackConfig, TrackPoint, TrackRun, TrackState, Tracker,
    Tracks, retrack, track_all,
};
