//! Frame-to-frame tracking: a constant-acceleration Kalman filter per marker predicts; blobs are
//! searched in windows around the predictions (full frame when a marker is missing, so a marker
//! that reappears far from where it vanished is re-acquired); one global min-cost assignment on
//! distance, colour and limb-length consistency gives every marker at most one blob and every
//! blob at most as many markers as it holds (merged markers share one blob until they separate;
//! touching markers of different colours are first split into one blob per colour).

use crate::TrackError;
use crate::assign::{INFEASIBLE, hungarian};
use crate::colour::CLASS_MAX_DISTANCE;
use crate::detect::{Blob, Detector, Rect, split_by_colour};
use crate::label::Calibration;
use monocap_core::RgbImage;
use std::borrow::Borrow;

/// What a marker's position in one frame rests on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrackState {
    /// Measured: a blob was assigned to the marker in this frame.
    Tracked,
    /// Not seen for a few frames; the position is the filter's prediction.
    Predicted,
    /// Not seen for longer; the position is carried along with a neighbouring marker.
    Occluded,
    /// Not seen for so long that the position means little; needs a correction.
    Lost,
    /// Pinned by a correction.
    Manual,
}

impl TrackState {
    /// Every state, in the order used by summaries.
    pub const ALL: [TrackState; 5] = [
        TrackState::Tracked,
        TrackState::Predicted,
        TrackState::Occluded,
        TrackState::Lost,
        TrackState::Manual,
    ];

    /// The name used in tracks.csv.
    pub fn as_str(self) -> &'static str {
        match self {
            TrackState::Tracked => "tracked",
            TrackState::Predicted => "predicted",
            TrackState::Occluded => "occluded",
            TrackState::Lost => "lost",
            TrackState::Manual => "manual",
        }
    }

    /// Parses a tracks.csv state name.
    pub fn parse(text: &str) -> Option<TrackState> {
        TrackState::ALL.into_iter().find(|s| s.as_str() == text)
    }

    /// True when the position was measured or given by a person (not predicted).
    pub fn is_measured(self) -> bool {
        matches!(self, TrackState::Tracked | TrackState::Manual)
    }
}

/// One marker in one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackPoint {
    /// Pixels, x right (centre of the top-left pixel at 0).
    pub x: f64,
    /// Pixels, y down.
    pub y: f64,
    /// What the position rests on.
    pub state: TrackState,
    /// The marker's apparent radius in pixels ([`crate::Blob::radius_px`]) when it had a whole,
    /// round blob of its own this frame (not shared with another marker, not one colour's part
    /// of touching markers, not cut by a search window or the image's edge): a sphere's image
    /// shrinks with its depth, which the solver reads as a depth cue.
    pub radius_px: Option<f64>,
}

/// All markers over all frames of a take.
#[derive(Clone, Debug, PartialEq)]
pub struct Tracks {
    /// Marker names, in the marker set's order.
    pub markers: Vec<String>,
    /// Frames per second (time_s = frame / fps).
    pub fps: f64,
    /// `frames[f][m]`: marker `m` in frame `f`.
    pub frames: Vec<Vec<TrackPoint>>,
}

/// What kind of help a [`HelpRequest`] asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HelpKind {
    /// The marker is gone for longer than the tracker bridges: it needs a correction.
    Lost,
    /// Two same-colour markers may have swapped: it needs a correction if they did.
    IdentityDoubtful,
    /// The marker came back after a gap and was re-acquired: worth a look, usually right.
    Reacquired,
}

impl HelpKind {
    /// True for the kinds that need a correction rather than a look.
    pub fn needs_correction(self) -> bool {
        !matches!(self, HelpKind::Reacquired)
    }
}

/// A frame where the tracker needs a person to look.
#[derive(Clone, Debug, PartialEq)]
pub struct HelpRequest {
    /// Frame index.
    pub frame: usize,
    /// Marker name.
    pub marker: String,
    /// What kind of help.
    pub kind: HelpKind,
    /// Why (identity doubtful, lost, re-acquired after a long gap).
    pub reason: String,
    /// Bigger is more important; requests are reported in decreasing order.
    pub importance: f64,
}

/// Frames a missing marker stays `predicted` before it becomes `occluded` (carried with its
/// neighbour): the filter's extrapolation is good for a few frames, then drifts.
pub const PREDICTED_MAX_FRAMES: usize = 3;
/// Seconds a marker may stay unseen before it is called `lost`.
pub const LOST_AFTER_S: f64 = 4.0;
/// Jerk noise of the constant-acceleration model (px² per frame⁵-ish): human limbs change their
/// acceleration quickly at 25 fps, so the filter must be ready to follow.
pub const JERK_VARIANCE: f64 = 30.0;
/// Variance of a single-blob centroid measurement (px²): sub-pixel on clean frames, ~1 px with
/// noise and blur.
pub const MEASUREMENT_VARIANCE: f64 = 1.0;
/// Gate half-size in standard deviations of the prediction.
pub const GATE_SIGMAS: f64 = 3.0;
/// A marker's blob gives its radius (`TrackPoint::radius_px`) only while it is this round: a
/// disc partly hidden by the body or by a marker in front loses its width across the cut (the
/// walk's far hip read 1–4 px small, 16–60 %, behind the swinging hand), and reads that much
/// farther away. Through the tracker, walk MPJPE with the size cue always on (before the
/// solve's own test of the radii, which now leaves the walk's out): no limit 49.8 mm, 1.3
/// 49.9, 1.2 30.6, 1.1 34.9 (pixel-grid elongation of small discs starts to drop good frames).
/// Motion blur longer than about a quarter of the marker's diameter is dropped too (2 px on a
/// 5 px disc reads 1.18).
pub const ROUND_MAX_ELONGATION: f64 = 1.2;
/// Whether a marker's blob tells its size: its own (not `shared` with another marker, not one
/// colour's part of touching markers, whose outline is partly the other's), whole (not cut by
/// a search window nor by the image's edge), round ([`ROUND_MAX_ELONGATION`]) and of at least
/// [`MIN_RECORDED_RADIUS_PX`].
fn sizable(b: &Blob, shared: bool, width: u32, height: u32) -> bool {
    let r = &b.bbox;
    !shared
        && !b.cut
        && !b.split
        && r.x0 > 0
        && r.y0 > 0
        && r.x1 < width
        && r.y1 < height
        && b.elongation() <= ROUND_MAX_ELONGATION
        && b.radius_px() >= MIN_RECORDED_RADIUS_PX
}

/// Blobs narrower than this (px of radius) give no radius: a pixel or two of a mostly hidden
/// marker has no size to read.
pub const MIN_RECORDED_RADIUS_PX: f64 = 1.0;
/// Extra gate margin in marker radii (a blob's centroid may sit a radius off in blur).
pub const GATE_RADII: f64 = 2.0;
/// The wide gate (full-frame search after a miss in the tight one) is this many tight gates...
pub const WIDE_GATE_FACTOR: f64 = 3.0;
/// ...plus this fraction of the marker's longest limb: a sudden change of direction moves a
/// marker by about its limb's length at most between two frames.
pub const WIDE_GATE_LIMBS: f64 = 1.0;
/// A marker predicted outside the image may take only a blob within this many marker radii
/// of the nearest image point to its prediction: where it left, it comes back (a close
/// camera's knee, predicted a pixel below the frame, took an elbow's blob 220 px up, and a hip
/// past the right edge a hand's at the top). At 5, `fast_motion` left more than 5 % of its
/// visible marker-frames unmeasured.
pub const EDGE_RETURN_RADII: f64 = 10.0;
/// Each frame a marker is unseen its gate grows by this factor (the thesis's growing window).
pub const GATE_GROWTH: f64 = 1.5;
/// A limb's 2-D length may exceed its init length by this factor (the actor walking toward the
/// camera) before the assignment pays for it; projection alone only shortens limbs.
pub const LIMB_STRETCH: f64 = 1.3;
/// Per frame, a limb measured longer than its believed length moves this fraction of the way
/// toward the measurement: fast enough to follow an actor walking toward the camera, slow
/// enough that one wrong pairing cannot open the reach.
pub const LIMB_GROWTH_RATE: f64 = 0.2;
/// Penalty weight of a limb stretched beyond [`LIMB_STRETCH`] (per (10 % of its length)²).
pub const LIMB_PENALTY: f64 = 4.0;
/// Weight of the colour distance in the assignment (per 0.1 chroma units, squared).
pub const COLOUR_WEIGHT: f64 = 1.0;
/// Cost of leaving a marker unassigned: above any feasible pairing, so a marker with a blob in
/// its gate takes it unless another marker needs that blob more.
pub const MISS_COST: f64 = 1e6;
/// Extra cost for the second and later marker sharing one merged blob, so separate blobs are
/// preferred whenever they exist.
pub const SHARE_COST: f64 = 9.0;
/// Extra cost of a marker unseen last frame, so that it loses a contested blob to a marker
/// tracked up to now. A flat fee, not one per unseen frame: between two unseen markers the
/// distances to their predictions decide. Growing with the frames unseen (up to ten), it gave a
/// reappearing hand's blob to a foot hidden for one frame 50 px away, and the two swapped (the
/// three-quarter walk of the `occlusion` scene).
pub const UNSEEN_COST: f64 = 5.0;
/// Extra cost of a blob for a marker none of whose limb neighbours has a position to check it
/// against (found this frame, pinned, or tracked last frame; a marker with no limbs always
/// pays): nothing holds its guess to the skeleton. A tie between a hidden hand carried past the
/// hip and the reappearing hip of the same colour goes to the hip. Without it, in 4:2:0 video
/// of the `occlusion` scene the hand took the hip's blob and the two swapped (56 marker-frames
/// tracked more than 9 px off; 7 with it; none in any other scene, with or without).
pub const UNANCHORED_COST: f64 = 2.0;
/// Two same-coloured markers whose swapped assignment costs less than this more than the chosen
/// one are flagged as a doubtful identity.
pub const AMBIGUITY_COST: f64 = 1.0;
/// A common shift of the predictions is sought when at least this many (and half of all)
/// markers are missed in their tight gates at once, and accepted when it explains at least
/// this many and three quarters of them.
pub const GLOBAL_SHIFT_MIN_MARKERS: usize = 3;
/// A tracked marker may not take a blob lying within this many radii of the prediction of a
/// same-coloured marker unseen for at most [`PREDICTED_MAX_FRAMES`] frames…
pub const CLAIM_NEAR_RADII: f64 = 2.5;
/// … when the blob is more than this many radii from its own prediction. On the `occlusion`
/// walk seen from a yaw of 40° the right hand, its own blob hidden by the body, took the left
/// hip's (the same colour) 16 px off its prediction while the hip, unseen two frames under
/// the passing hand, was predicted 0.3 px from it; the two swapped for the rest of the take
/// (29 identity errors, MPJPE 201 mm; with the rule 0 and 51 mm). 1 and 1.25 radii near let
/// the swap through; 1.5–2 near with 3–4 far measured the same. From −60° (start 5 s) the
/// right hip, unseen one frame, was predicted 2.1 radii from a sliver of its own blob, and the
/// left elbow, hidden four frames, took the sliver 9 radii off its guess for two frames: its
/// upper arm read a third too long and pulled the root's depth 2 m near (MPJPE 182 mm; with
/// 2.5 near and 8 far for a hidden taker, 138). No other view or scene changed.
pub const CLAIM_FAR_RADII: f64 = 3.0;
/// … or more than this many from its own prediction for a marker unseen itself. From a yaw of
/// −50° (start 4.2 s) the left foot, hidden two frames, took the same-coloured left hand's
/// blob 88 px off its own guess, above its knee, while the hand, hidden as long, was predicted
/// 9 px from it (MPJPE 158 mm; with the rule 70). At 3 radii, as for a tracked marker, two
/// same-coloured markers crossing while both were hidden (yaw 70°, 5 s) could not swap back
/// (24 identity errors); 4–25 radii measured the same then. At 10, the −60° view's hidden
/// elbow took a sliver of the hip's blob 9 radii off its guess ([`CLAIM_NEAR_RADII`]).
pub const CLAIM_FAR_UNSEEN_RADII: f64 = 8.0;
/// An unseen marker may take a slot of a merged blob only if its prediction lies within this
/// many marker radii of the blob's bounding box.
pub const MERGED_REJOIN_RADII: f64 = 2.0;
/// Weight of the newest frame in a neighbour's offset wobble: about the last ten frames, a
/// step or an arm's swing.
pub const WOBBLE_MEMORY: f64 = 0.1;
/// Velocity kept per frame once a marker is occluded, so the extrapolation settles.
const OCCLUDED_VELOCITY_DAMPING: f64 = 0.6;
/// Velocity kept per frame while a marker is briefly unseen (`predicted`).
const PREDICTED_VELOCITY_DAMPING: f64 = 0.7;
/// A marker that vanishes with its prediction within this many marker radii of another marker
/// found that frame is taken to be behind it (a hand passing in front of the hips, the far
/// shoulder behind the near one in a side view) and is reported at that marker while it stays
/// unseen, instead of where its limb neighbour carries it. On 24 views and stretches of the
/// `occlusion` walk (yaw -70° to 80°) the hidden markers' guesses went 6.67 → 5.89 px off on
/// average, the tracked MPJPE 101.7 → 89.9 mm (the standard scene 77.5 → 57.8). At 2 radii
/// (6.50 px, 100.1 mm) the far hip, 8.9 px from the hand in front of it when it vanished, was
/// left to drift. No other standard scene has such a marker.
pub const BEHIND_REACH_RADII: f64 = 5.0;
/// Fraction of the offset to the marker in front kept each frame: a marker fully hidden by
/// another is under its centre, so the offset at the moment of vanishing closes (0.5 and 0.7
/// measured alike; 1.0, never closing: 6.42 px, 102.8 mm on the 24 views).
pub const BEHIND_OFFSET_KEPT: f64 = 0.5;
/// Once the marker in front is more than this many radii from where the skeleton would carry
/// the hidden one, it has moved off and the hidden marker is carried as before (never
/// letting go: 6.00 px, 90.7 mm).
pub const BEHIND_RELEASE_RADII: f64 = 10.0;

/// Tracker settings.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackConfig {
    /// Frames per second of the take.
    pub fps: f64,
    /// Search windows around the predictions (fast); `false` detects the full frame every frame
    /// (the reference path: both must give identical answers).
    pub windowed: bool,
    /// Detection threshold; `None` uses the calibration's.
    pub threshold: Option<u8>,
    /// Frames a marker may stay unseen before it is `lost`; `None` is [`LOST_AFTER_S`] seconds.
    pub lost_after_frames: Option<usize>,
}

impl Default for TrackConfig {
    fn default() -> Self {
        Self {
            fps: 25.0,
            windowed: true,
            threshold: None,
            lost_after_frames: None,
        }
    }
}

/// A constant-acceleration Kalman filter on one axis (state: position, velocity, acceleration).
#[derive(Clone, Copy, Debug)]
struct Axis {
    x: [f64; 3],
    p: [[f64; 3]; 3],
}

impl Axis {
    fn new(pos: f64) -> Axis {
        Axis {
            x: [pos, 0.0, 0.0],
            p: [
                [MEASUREMENT_VARIANCE, 0.0, 0.0],
                [0.0, 100.0, 0.0],
                [0.0, 0.0, 100.0],
            ],
        }
    }

    fn predict(&mut self) {
        let [p, v, a] = self.x;
        self.x = [p + v + 0.5 * a, v + a, a];
        let f = [[1.0, 1.0, 0.5], [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]];
        let mut fp = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                fp[i][j] = (0..3).map(|k| f[i][k] * self.p[k][j]).sum();
            }
        }
        let q = [
            [1.0 / 20.0, 1.0 / 8.0, 1.0 / 6.0],
            [1.0 / 8.0, 1.0 / 3.0, 1.0 / 2.0],
            [1.0 / 6.0, 1.0 / 2.0, 1.0],
        ];
        for i in 0..3 {
            for j in 0..3 {
                self.p[i][j] =
                    (0..3).map(|k| fp[i][k] * f[j][k]).sum::<f64>() + JERK_VARIANCE * q[i][j];
            }
        }
    }

    fn update(&mut self, z: f64, r: f64) {
        let s = self.p[0][0] + r;
        let k = [self.p[0][0] / s, self.p[1][0] / s, self.p[2][0] / s];
        let innov = z - self.x[0];
        for i in 0..3 {
            self.x[i] += k[i] * innov;
        }
        let row0 = self.p[0];
        for i in 0..3 {
            for j in 0..3 {
                self.p[i][j] -= k[i] * row0[j];
            }
        }
    }
}

#[derive(Clone, Debug)]
struct MarkerTrack {
    ax: Axis,
    ay: Axis,
    missed: usize,
    carry: Option<(usize, [f64; 2])>,
    /// The marker found this frame that an unseen marker vanished behind, and the offset from
    /// it that the reported position keeps (closing by [`BEHIND_OFFSET_KEPT`] per frame).
    behind: Option<(usize, [f64; 2])>,
}

/// The frame-by-frame tracker.
#[derive(Debug)]
pub struct Tracker {
    calib: Calibration,
    config: TrackConfig,
    threshold: u8,
    min_area: u32,
    radius: f64,
    area: f64,
    neighbours: Vec<Vec<(usize, f64)>>,
    /// Per marker, per entry of `neighbours`: how much their offset wobbles from frame to
    /// frame while both are measured (px², [`WOBBLE_MEMORY`]-weighted mean; infinite until they
    /// have been), so a marker that vanishes rides with the neighbour that moved most rigidly
    /// with it.
    wobble: Vec<Vec<f64>>,
    parents: Vec<Option<usize>>,
    tracks: Vec<MarkerTrack>,
    out: Vec<TrackPoint>,
    frame: usize,
    det: Detector,
    blobs: Vec<Blob>,
    rects: Vec<Rect>,
    help: Vec<HelpRequest>,
    lost_help: Vec<Option<usize>>,
    last_doubt: Vec<Option<usize>>,
    stats: SearchStats,
}

/// Counts of the search paths taken, for tests and benchmarks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SearchStats {
    /// Frames searched only in windows around the predictions.
    pub windowed: usize,
    /// Full-frame detections (a marker missing, a blob cut by a window, or windows disabled).
    pub full: usize,
}

impl Tracker {
    /// A tracker starting at the calibration's init positions (all `tracked`, at rest). The
    /// calibration must be consistent ([`Calibration::check`]; [`track_all`] checks it).
    pub fn new(calibration: Calibration, config: TrackConfig) -> Tracker {
        let set = &calibration.marker_set;
        let n = set.markers.len();
        let mut neighbours = vec![Vec::new(); n];
        for (k, l) in set.limbs.iter().enumerate() {
            let len = calibration.limb_lengths_px.get(k).copied().unwrap_or(0.0);
            neighbours[l.parent].push((l.child, len));
            neighbours[l.child].push((l.parent, len));
        }
        let tracks = calibration
            .init_positions
            .iter()
            .map(|p| MarkerTrack {
                ax: Axis::new(p[0]),
                ay: Axis::new(p[1]),
                missed: 0,
                carry: None,
                behind: None,
            })
            .collect();
        let out = calibration
            .init_positions
            .iter()
            .map(|p| TrackPoint {
                x: p[0],
                y: p[1],
                state: TrackState::Tracked,
                radius_px: None,
            })
            .collect();
        let area = calibration.median_area().max(1.0);
        Tracker {
            threshold: config.threshold.unwrap_or(calibration.threshold),
            min_area: calibration.min_area(),
            radius: (area / std::f64::consts::PI).sqrt(),
            area,
            parents: set.parents(),
            wobble: neighbours
                .iter()
                .map(|v| vec![f64::INFINITY; v.len()])
                .collect(),
            neighbours,
            tracks,
            out,
            frame: 0,
            det: Detector::default(),
            blobs: Vec::new(),
            rects: Vec::new(),
            help: Vec::new(),
            lost_help: vec![None; n],
            last_doubt: vec![None; n],
            stats: SearchStats::default(),
            calib: calibration,
            config,
        }
    }

    /// Restarts tracking at frame `frame` from earlier tracks (frames before `frame`), seeding
    /// each marker's filter from its last measured positions: how a correction re-tracks forward.
    pub fn resume(
        calibration: Calibration,
        config: TrackConfig,
        tracks: &Tracks,
        frame: usize,
    ) -> Tracker {
        let mut t = Tracker::new(calibration, config);
        let init_out = t.out.clone();
        t.frame = frame;
        let upto = frame.min(tracks.frames.len());
        let lost_after = t.config.lost_after();
        for m in 0..t.tracks.len() {
            if upto == 0 {
                break;
            }
            let lo = upto.saturating_sub(4);
            let window: Vec<(usize, TrackPoint)> = (lo..upto)
                .filter_map(|f| tracks.frames[f].get(m).map(|p| (f, *p)))
                .collect();
            let Some(&(_, last)) = window.last() else {
                continue;
            };
            let mut tr = MarkerTrack {
                ax: Axis::new(last.x),
                ay: Axis::new(last.y),
                missed: 0,
                carry: None,
                behind: None,
            };
            // Replay the last few measured positions through the filter for a velocity, then
            // predict up to the frame before `frame`.
            let measured: Vec<(usize, TrackPoint)> = window
                .iter()
                .copied()
                .filter(|(_, p)| p.state.is_measured())
                .collect();
            if let Some(&(f0, p0)) = measured.first() {
                tr.ax = Axis::new(p0.x);
                tr.ay = Axis::new(p0.y);
                let mut f = f0;
                for &(fi, pi) in &measured[1..] {
                    while f < fi {
                        tr.ax.predict();
                        tr.ay.predict();
                        f += 1;
                    }
                    tr.ax.update(pi.x, MEASUREMENT_VARIANCE);
                    tr.ay.update(pi.y, MEASUREMENT_VARIANCE);
                }
                while f + 1 < upto {
                    tr.ax.predict();
                    tr.ay.predict();
                    f += 1;
                }
            }
            tr.missed = (0..upto)
                .rev()
                .take(lost_after + 1)
                .take_while(|&f| {
                    tracks.frames[f]
                        .get(m)
                        .is_some_and(|p| !p.state.is_measured())
                })
                .count();
            t.tracks[m] = tr;
            t.out[m] = last;
        }
        // The offsets' wobble, replayed over every frame before from the init positions, as an
        // uninterrupted run would have built it.
        let mut prev = init_out;
        for cur in tracks.frames.iter().take(upto) {
            if cur.len() != prev.len() {
                break;
            }
            let measured: Vec<bool> = prev
                .iter()
                .zip(cur)
                .map(|(p, c)| p.state.is_measured() && c.state.is_measured())
                .collect();
            update_wobble(&mut t.wobble, &t.neighbours, &prev, cur, &measured);
            prev.clone_from(cur);
        }
        t
    }

    /// The calibration in use.
    pub fn calibration(&self) -> &Calibration {
        &self.calib
    }

    /// Index of the next frame [`Tracker::step`] will process.
    pub fn frame(&self) -> usize {
        self.frame
    }

    /// The frames needing help found so far (unsorted).
    pub fn help_requests(&self) -> &[HelpRequest] {
        &self.help
    }

    /// Tracks one frame.
    pub fn step(&mut self, image: &RgbImage) -> &[TrackPoint] {
        self.step_with_pins(image, &[])
    }

    /// Tracks one frame with some markers pinned by corrections: `(marker, x, y)`. A pinned
    /// marker takes the given position (state `manual`), claims the blob under it, and its
    /// filter restarts there.
    pub fn step_with_pins(
        &mut self,
        image: &RgbImage,
        pins: &[(usize, f64, f64)],
    ) -> &[TrackPoint] {
        let n = self.tracks.len();
        let frame = self.frame;
        self.frame += 1;
        let prev_out = self.out.clone();
        // 1. Predict.
        let mut pred = vec![[0.0; 2]; n];
        let mut sigma = vec![0.0; n];
        for (i, t) in self.tracks.iter_mut().enumerate() {
            if t.missed > 0 {
                // Unseen: extrapolating an acceleration runs away within frames; keep a
                // decaying velocity instead.
                let damp = if t.missed > PREDICTED_MAX_FRAMES {
                    OCCLUDED_VELOCITY_DAMPING
                } else {
                    PREDICTED_VELOCITY_DAMPING
                };
                t.ax.x[1] *= damp;
                t.ay.x[1] *= damp;
                t.ax.x[2] = 0.0;
                t.ay.x[2] = 0.0;
            }
            t.ax.predict();
            t.ay.predict();
            pred[i] = [t.ax.x[0], t.ay.x[0]];
            sigma[i] = (t.ax.p[0][0].max(t.ay.p[0][0]) + MEASUREMENT_VARIANCE).sqrt();
        }
        // Occluded markers ride along with their carrying neighbour's prediction.
        for _ in 0..n {
            for i in 0..n {
                if self.tracks[i].missed > PREDICTED_MAX_FRAMES
                    && let Some((k, off)) = self.tracks[i].carry
                {
                    pred[i] = [pred[k][0] + off[0], pred[k][1] + off[1]];
                }
            }
        }
        // Two gates: a tight one (the search windows) and, when something is not found in it,
        // a wide one over the full frame.
        let gate: Vec<f64> = (0..n)
            .map(|i| {
                let g = GATE_SIGMAS * sigma[i] + GATE_RADII * self.radius + 2.0;
                g * GATE_GROWTH.powi(self.tracks[i].missed.min(20) as i32)
            })
            .collect();
        let wide_gate: Vec<f64> = (0..n)
            .map(|i| {
                let limb = self.neighbours[i].iter().map(|l| l.1).fold(0.0, f64::max);
                gate[i] * WIDE_GATE_FACTOR + WIDE_GATE_LIMBS * limb
            })
            .collect();
        let reacquire: Vec<bool> = self
            .tracks
            .iter()
            .map(|t| t.missed > PREDICTED_MAX_FRAMES)
            .collect();
        // 2. Detect: windows when every marker was found last frame, else the full frame.
        let (w, h) = (image.width(), image.height());
        let mut full = !self.config.windowed || self.tracks.iter().any(|t| t.missed > 0);
        if !full {
            self.rects.clear();
            for i in 0..n {
                if let Some(r) = Rect::around(pred[i][0], pred[i][1], gate[i], w, h) {
                    self.rects.push(r);
                }
            }
            self.blobs.clear();
            for r in &self.rects {
                self.det
                    .detect_rect(image, *r, self.threshold, self.min_area, &mut self.blobs);
            }
            // Windows overlap: keep one copy of each blob, drop cut pieces of blobs that some
            // other window saw whole; a blob no window saw whole needs the full frame.
            dedupe_blobs(&mut self.blobs);
            self.split_mixed(image);
            if self.blobs.iter().any(|b| b.cut) {
                full = true;
            }
        }
        if full {
            self.detect_full(image);
        } else {
            self.stats.windowed += 1;
        }
        // Pins claim the blob under them.
        let mut pinned = vec![None; n];
        self.claim_pins(pins, &mut pinned);
        // The tight stage places only the markers tracked up to now; those unseen last frame
        // join in the later stages, where a tracked marker that left its tight gate competes
        // with them on cost (`UNSEEN_COST`) instead of finding its blob already taken: a hidden
        // marker's gate grows past 250 px in two frames, and through H.264 the hidden hand took
        // the blob of its foot (same colour), which had swung 40 px out of its tight gate; the
        // two swapped for the rest of the take (the `occlusion` scene's MP4, 20 identity
        // errors).
        let mut result = self.assign(&pred, &sigma, &gate, &reacquire, &pinned, None, false);
        // Found in the tight gate by a marker also found last frame: trusted for limb lengths.
        let confident = |r: &[Option<Match>], tracks: &[MarkerTrack]| -> Vec<bool> {
            (0..n)
                .map(|i| tracks[i].missed == 0 && r[i].is_some_and(|m| !m.shared))
                .collect()
        };
        let mut trusted = confident(&result, &self.tracks);
        if !missing(&result, &pinned).is_empty() {
            // Something left its window: look at the whole frame before calling it missing.
            if !full {
                self.detect_full(image);
                self.claim_pins(pins, &mut pinned);
                // Same blobs near every marker as in the windows, so the same answer; this
                // gives it indices into the full-frame list.
                result = self.assign(&pred, &sigma, &gate, &reacquire, &pinned, None, false);
                trusted = confident(&result, &self.tracks);
            }
            // Many markers tracked up to now missed by the same jump (the whole actor dashing
            // sideways): find the common shift and look again with the tight gates around the
            // shifted predictions. Markers already unseen say nothing about a jump.
            let lost: Vec<usize> = missing(&result, &pinned)
                .into_iter()
                .filter(|&i| self.tracks[i].missed == 0)
                .collect();
            if lost.len() >= GLOBAL_SHIFT_MIN_MARKERS.max(n / 2)
                && let Some(d) = self.common_shift(&lost, &pred, &gate)
            {
                for &k in &lost {
                    pred[k] = [pred[k][0] + d[0], pred[k][1] + d[1]];
                }
                let prior = Some(result.as_slice());
                result = self.assign(&pred, &sigma, &gate, &reacquire, &pinned, prior, true);
            }
            if !missing(&result, &pinned).is_empty() {
                let prior = Some(result.as_slice());
                result = self.assign(&pred, &sigma, &wide_gate, &reacquire, &pinned, prior, true);
            }
        }
        // 3. Update.
        let lost_after = self.config.lost_after();
        let mut done = vec![false; n];
        let singles: Vec<f64> = result
            .iter()
            .flatten()
            .filter(|m| !m.shared)
            .map(|m| f64::from(self.blobs[m.blob].area))
            .collect();
        if !singles.is_empty() {
            let mut s = singles;
            s.sort_by(f64::total_cmp);
            // Follow the markers' apparent size slowly (the actor moving in depth).
            self.area = 0.9 * self.area + 0.1 * s[s.len() / 2];
        }
        for i in 0..n {
            let t = &mut self.tracks[i];
            if let Some(p) = pinned[i] {
                t.ax = Axis::new(p[0]);
                t.ay = Axis::new(p[1]);
                t.missed = 0;
                t.carry = None;
                t.behind = None;
                self.out[i] = TrackPoint {
                    x: p[0],
                    y: p[1],
                    state: TrackState::Manual,
                    radius_px: None,
                };
                done[i] = true;
                continue;
            }
            if let Some(m) = &result[i] {
                if t.missed > PREDICTED_MAX_FRAMES {
                    let gap = t.missed;
                    self.help.push(HelpRequest {
                        frame,
                        marker: self.calib.marker_set.markers[i].name.clone(),
                        kind: HelpKind::Reacquired,
                        reason: format!(
                            "re-acquired after {gap} frames unseen: check its identity"
                        ),
                        importance: gap as f64,
                    });
                    t.ax = Axis::new(m.pos[0]);
                    t.ay = Axis::new(m.pos[1]);
                } else if t.missed > 0
                    || (m.pos[0] - pred[i][0]).hypot(m.pos[1] - pred[i][1]) > gate[i]
                {
                    // Found again after a miss, or far outside the tight gate (a jump, a sudden
                    // stop): the filter's velocity says nothing about this; restart it here.
                    t.ax = Axis::new(m.pos[0]);
                    t.ay = Axis::new(m.pos[1]);
                } else {
                    let r = if m.shared {
                        self.radius * self.radius
                    } else {
                        MEASUREMENT_VARIANCE
                    };
                    t.ax.update(m.pos[0], r);
                    t.ay.update(m.pos[1], r);
                }
                t.missed = 0;
                t.carry = None;
                t.behind = None;
                self.lost_help[i] = None;
                let b = &self.blobs[m.blob];
                // A merged blob's slots are placed from its shape and can fall past the edge
                // (a hand against the top of the frame: y −2.3); a reported point stays on it.
                let (w, h) = (f64::from(image.width()), f64::from(image.height()));
                self.out[i] = TrackPoint {
                    x: m.pos[0].clamp(0.0, w - 1.0),
                    y: m.pos[1].clamp(0.0, h - 1.0),
                    state: TrackState::Tracked,
                    radius_px: sizable(b, m.shared, image.width(), image.height())
                        .then(|| b.radius_px()),
                };
                done[i] = true;
            }
        }
        // Found this frame (a blob or a pin): what an unseen marker is carried by and held to.
        let found: Vec<bool> = (0..n)
            .map(|i| pinned[i].is_some() || result[i].is_some())
            .collect();
        // Missing markers: choose a carrier when they vanish, then place them.
        for i in 0..n {
            if done[i] {
                continue;
            }
            if self.tracks[i].missed == 0 {
                self.tracks[i].behind = self.occluder(i, pred[i], &result);
            }
            if self.tracks[i].missed == 0 {
                // The neighbour it moved with most rigidly (a hip rides with the other hip
                // or the shoulder, not with a knee swinging 20 px about it); the parent on ties.
                let best = self.neighbours[i]
                    .iter()
                    .zip(&self.wobble[i])
                    .filter(|((k, _), _)| found[*k])
                    .min_by(|((a, _), wa), ((b, _), wb)| {
                        wa.total_cmp(wb).then_with(|| {
                            ((self.parents[i] != Some(*a)) as u8)
                                .cmp(&((self.parents[i] != Some(*b)) as u8))
                        })
                    })
                    .map(|((k, _), _)| *k);
                // Where it stood relative to that neighbour when last seen.
                let prev = prev_out[i];
                self.tracks[i].carry =
                    best.map(|k| (k, [prev.x - prev_out[k].x, prev.y - prev_out[k].y]));
            }
            self.tracks[i].missed += 1;
        }
        for _ in 0..n {
            for i in 0..n {
                if done[i] {
                    continue;
                }
                let t = &self.tracks[i];
                let pos = if t.missed > PREDICTED_MAX_FRAMES {
                    match t.carry {
                        Some((k, off)) if done[k] => {
                            Some([self.out[k].x + off[0], self.out[k].y + off[1]])
                        }
                        Some(_) => None,
                        None => Some(pred[i]),
                    }
                } else {
                    Some(pred[i])
                };
                let Some(mut pos) = pos else { continue };
                // An unseen marker stays within reach of its neighbours found this frame; held
                // also to other unseen markers' guesses, the hidden far arm drifted with them
                // (the `occlusion` scene's unseen points: 12.0 px off on average, 13.0 so).
                for &(k, len) in &self.neighbours[i] {
                    if !found[k] || len <= 0.0 {
                        continue;
                    }
                    let max = len * LIMB_STRETCH;
                    let d = [pos[0] - self.out[k].x, pos[1] - self.out[k].y];
                    let dl = d[0].hypot(d[1]);
                    if dl > max {
                        pos = [
                            self.out[k].x + d[0] / dl * max,
                            self.out[k].y + d[1] / dl * max,
                        ];
                    }
                }
                pos[0] = pos[0].clamp(0.0, f64::from(w) - 1.0);
                pos[1] = pos[1].clamp(0.0, f64::from(h) - 1.0);
                let missed = t.missed;
                let state = if missed > lost_after {
                    TrackState::Lost
                } else if missed > PREDICTED_MAX_FRAMES {
                    TrackState::Occluded
                } else {
                    TrackState::Predicted
                };
                {
                    // Keep the filter where the marker is believed to be.
                    let t = &mut self.tracks[i];
                    t.ax.x[0] = pos[0];
                    t.ay.x[0] = pos[1];
                }
                if state == TrackState::Lost {
                    match self.lost_help[i] {
                        Some(h) => self.help[h].importance += 1.0,
                        None => {
                            self.lost_help[i] = Some(self.help.len());
                            self.help.push(HelpRequest {
                                frame,
                                marker: self.calib.marker_set.markers[i].name.clone(),
                                kind: HelpKind::Lost,
                                reason: format!("lost: unseen for {missed} frames"),
                                importance: 1000.0,
                            });
                        }
                    }
                }
                // Reported where it vanished behind another marker while that one is seen near
                // where the skeleton would carry it. Its own filter and carry stay as they are,
                // so its identity is decided as without it; a marker it carries follows the
                // reported place (carried by the place before it, upper7's hidden markers were
                // 14.5 px off in the `occlusion` walk instead of 12.8).
                if let Some((k, off)) = self.tracks[i].behind {
                    let front = [self.out[k].x, self.out[k].y];
                    let apart = (front[0] - pos[0]).hypot(front[1] - pos[1]);
                    if result[k].is_some() && apart < BEHIND_RELEASE_RADII * self.radius {
                        pos = [
                            (front[0] + off[0]).clamp(0.0, f64::from(w) - 1.0),
                            (front[1] + off[1]).clamp(0.0, f64::from(h) - 1.0),
                        ];
                        self.tracks[i].behind = Some((
                            k,
                            [off[0] * BEHIND_OFFSET_KEPT, off[1] * BEHIND_OFFSET_KEPT],
                        ));
                    } else {
                        self.tracks[i].behind = None;
                    }
                }
                self.out[i] = TrackPoint {
                    x: pos[0],
                    y: pos[1],
                    state,
                    radius_px: None,
                };
                done[i] = true;
            }
        }
        // Limbs seen longer than believed (the actor nearer the camera, an init pose that
        // foreshortened them): let the reach grow toward what is measured.
        for l in 0..self.calib.marker_set.limbs.len() {
            let limb = self.calib.marker_set.limbs[l];
            let (a, b) = (limb.parent, limb.child);
            if !(trusted[a]
                && trusted[b]
                && result[a].is_some_and(|m| !m.shared)
                && result[b].is_some_and(|m| !m.shared))
            {
                continue;
            }
            let obs = (self.out[a].x - self.out[b].x).hypot(self.out[a].y - self.out[b].y);
            let len = self.neighbours[a]
                .iter()
                .find(|e| e.0 == b)
                .map_or(0.0, |e| e.1);
            if obs > len {
                let new = len + LIMB_GROWTH_RATE * (obs - len);
                for (from, to) in [(a, b), (b, a)] {
                    for e in self.neighbours[from].iter_mut().filter(|e| e.0 == to) {
                        e.1 = new;
                    }
                }
            }
        }
        let measured: Vec<bool> = (0..n)
            .map(|i| found[i] && prev_out[i].state.is_measured())
            .collect();
        update_wobble(
            &mut self.wobble,
            &self.neighbours,
            &prev_out,
            &self.out,
            &measured,
        );
        self.flag_doubts(frame, &result, &pred, &sigma);
        &self.out
    }

    /// The marker found by a blob this frame nearest to where marker `i`, just vanished, was
    /// predicted, if within [`BEHIND_REACH_RADII`]: what it is taken to be behind, with the
    /// offset between them.
    fn occluder(
        &self,
        i: usize,
        pred: [f64; 2],
        result: &[Option<Match>],
    ) -> Option<(usize, [f64; 2])> {
        (0..result.len())
            .filter(|&k| k != i && result[k].is_some())
            .map(|k| {
                let off = [pred[0] - self.out[k].x, pred[1] - self.out[k].y];
                (k, off, off[0].hypot(off[1]))
            })
            .filter(|&(_, _, d)| d <= BEHIND_REACH_RADII * self.radius)
            .min_by(|a, b| a.2.total_cmp(&b.2))
            .map(|(k, off, _)| (k, off))
    }

    /// Detects over the whole frame, in the one blob order every path uses.
    fn detect_full(&mut self, image: &RgbImage) {
        self.stats.full += 1;
        self.blobs.clear();
        self.det.detect_rect(
            image,
            Rect::full(image),
            self.threshold,
            self.min_area,
            &mut self.blobs,
        );
        self.split_mixed(image);
        sort_blobs(&mut self.blobs);
    }

    /// Splits each blob that looks like several markers, or whose colour is no class's, into
    /// one blob per colour class where its pixels hold two or more ([`split_by_colour`]).
    fn split_mixed(&mut self, image: &RgbImage) {
        let classes = &self.calib.classes;
        let mut k = 0;
        while k < self.blobs.len() {
            let b = &self.blobs[k];
            let mixed = b.marker_count(self.area) > 1 || classes.classify(b.chroma).is_none();
            let parts = mixed
                .then(|| {
                    split_by_colour(image, b, self.threshold, self.min_area, |c| {
                        classes.classify(c).map(|(class, _)| class)
                    })
                })
                .flatten();
            match parts {
                Some(parts) => {
                    let m = parts.len();
                    self.blobs.splice(k..=k, parts);
                    k += m;
                }
                None => k += 1,
            }
        }
    }

    /// Records the pins and removes the blob under each from this frame's candidates.
    fn claim_pins(&mut self, pins: &[(usize, f64, f64)], pinned: &mut [Option<[f64; 2]>]) {
        for &(m, x, y) in pins {
            if m < pinned.len() {
                pinned[m] = Some([x, y]);
                // The nearest: the parts of a split blob of touching markers are all close.
                if let Some((j, _)) = self
                    .blobs
                    .iter()
                    .map(|b| (b.x - x).hypot(b.y - y))
                    .enumerate()
                    .filter(|&(_, d)| d < 2.0 * self.radius + 2.0)
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                {
                    self.blobs.remove(j);
                }
            }
        }
    }

    /// The image shift that brings the most of the `lost` markers' predictions within their
    /// tight gate of a blob of their colour; `None` unless it explains at least
    /// [`GLOBAL_SHIFT_MIN_MARKERS`] of them. Candidates are every (marker, blob) offset.
    fn common_shift(&self, lost: &[usize], pred: &[[f64; 2]], gate: &[f64]) -> Option<[f64; 2]> {
        let matches = |k: usize, b: &Blob| {
            self.calib
                .classes
                .distance(self.calib.marker_class[k], b.chroma)
                <= CLASS_MAX_DISTANCE
        };
        let mut best: Option<(usize, f64, [f64; 2])> = None;
        for &i in lost {
            for b in self.blobs.iter().filter(|b| matches(i, b)) {
                let d = [b.x - pred[i][0], b.y - pred[i][1]];
                let mut support = 0;
                let mut spread = 0.0;
                for &k in lost {
                    let q = [pred[k][0] + d[0], pred[k][1] + d[1]];
                    let near = self
                        .blobs
                        .iter()
                        .filter(|b| matches(k, b))
                        .map(|b| (b.x - q[0]).hypot(b.y - q[1]))
                        .fold(f64::INFINITY, f64::min);
                    if near <= gate[k] {
                        support += 1;
                        spread += near;
                    }
                }
                let better = match best {
                    None => true,
                    Some((s, sp, _)) => support > s || (support == s && spread < sp),
                };
                if better {
                    best = Some((support, spread, d));
                }
            }
        }
        // Chance agreement of a few same-coloured markers is easy; a real jump moves nearly all.
        let need = GLOBAL_SHIFT_MIN_MARKERS.max((lost.len() * 3).div_ceil(4));
        best.filter(|b| b.0 >= need).map(|b| b.2)
    }

    /// How often each search path ran.
    pub fn stats(&self) -> SearchStats {
        self.stats
    }

    /// One global assignment of markers to blob slots. With `prior` (the tight stage's result)
    /// only the markers it left unassigned are placed, on the slots it left free, and a limb
    /// stretched beyond [`LIMB_STRETCH`] is forbidden rather than penalised: the wide gate must
    /// not reshuffle what the tight one found. Markers unseen last frame take part only with
    /// `unseen`.
    #[allow(clippy::too_many_arguments)]
    fn assign(
        &self,
        pred: &[[f64; 2]],
        sigma: &[f64],
        gate: &[f64],
        reacquire: &[bool],
        pinned: &[Option<[f64; 2]>],
        prior: Option<&[Option<Match>]>,
        unseen: bool,
    ) -> Vec<Option<Match>> {
        let n = self.tracks.len();
        let strict = prior.is_some();
        let mut out: Vec<Option<Match>> = match prior {
            Some(p) => p.to_vec(),
            None => vec![None; n],
        };
        // Rows: the markers still without a blob; those unseen last frame only if `unseen`.
        let rows: Vec<usize> = (0..n)
            .filter(|&i| pinned[i].is_none() && out[i].is_none())
            .filter(|&i| unseen || self.tracks[i].missed == 0)
            .collect();
        let mut used = vec![0usize; self.blobs.len()];
        for m in out.iter().flatten() {
            used[m.blob] += 1;
        }
        // Columns: one slot per marker a blob may still hold.
        let mut slots: Vec<(usize, usize)> = Vec::new();
        for (j, b) in self.blobs.iter().enumerate() {
            for s in used[j]..b.marker_count(self.area) {
                slots.push((j, s));
            }
        }
        let r = rows.len();
        let c = slots.len() + r;
        // A reference position per marker for limb checks: this frame's measurement where the
        // tight stage found one, else the prediction of markers found last frame (or the pin).
        let reference: Vec<Option<[f64; 2]>> = (0..n)
            .map(|i| {
                pinned[i]
                    .or(out[i].map(|m| [self.blobs[m.blob].x, self.blobs[m.blob].y]))
                    .or((self.tracks[i].missed == 0).then_some(pred[i]))
            })
            .collect();
        if r > 0 {
            let mut cost = vec![INFEASIBLE; r * c];
            for (ri, &i) in rows.iter().enumerate() {
                let class = self.calib.marker_class[i];
                for (si, &(j, s)) in slots.iter().enumerate() {
                    let b = &self.blobs[j];
                    let merged = b.marker_count(self.area) > 1;
                    let cd = f64::from(self.calib.classes.distance(class, b.chroma));
                    let cmax = f64::from(CLASS_MAX_DISTANCE) * if merged { 2.0 } else { 1.0 };
                    if cd > cmax {
                        continue;
                    }
                    let d = (b.x - pred[i][0]).hypot(b.y - pred[i][1]);
                    if !reacquire[i] && d > gate[i] {
                        continue;
                    }
                    // A blob on the prediction of a marker unseen for a frame or two is its,
                    // not another marker's from several radii away (many, for a marker unseen
                    // itself: its guess is weak, and two hidden markers crossing each other
                    // must still be able to swap places).
                    let far = if self.tracks[i].missed == 0 {
                        CLAIM_FAR_RADII
                    } else {
                        CLAIM_FAR_UNSEEN_RADII
                    };
                    let claimed = d > far * self.radius
                        && (0..n).any(|k| {
                            k != i
                                && (1..=PREDICTED_MAX_FRAMES).contains(&self.tracks[k].missed)
                                && self.calib.marker_class[k] == class
                                && (b.x - pred[k][0]).hypot(b.y - pred[k][1])
                                    <= CLAIM_NEAR_RADII * self.radius
                        });
                    if claimed {
                        continue;
                    }
                    // A marker predicted past the image's edge has left the frame: it comes
                    // back through that edge, not as a blob across the image (a close
                    // camera's hip, predicted 6 px past the right edge, took a hand's blob
                    // 138 px away at the top).
                    let (w, h) = (f64::from(self.calib.width), f64::from(self.calib.height));
                    let edge = [
                        pred[i][0].clamp(0.0, w - 1.0),
                        pred[i][1].clamp(0.0, h - 1.0),
                    ];
                    if edge != pred[i]
                        && (b.x - edge[0]).hypot(b.y - edge[1]) > EDGE_RETURN_RADII * self.radius
                    {
                        continue;
                    }
                    // A marker unseen last frame may join a blob that looks like several
                    // markers only where its guess falls on the blob: a merged blob has a slot
                    // for anyone, and the hidden far shoulder took the near hand's from 46 px
                    // away (the `occlusion` scene), while a hand coming out from behind the hip
                    // reappears on the merged blob right where it was expected.
                    if merged
                        && self.tracks[i].missed > 0
                        && outside(&b.bbox, pred[i]) > MERGED_REJOIN_RADII * self.radius
                    {
                        continue;
                    }
                    let sg = sigma[i] + self.radius;
                    let mut cst = (d / sg).powi(2) + COLOUR_WEIGHT * (cd / 0.1).powi(2);
                    if s > 0 {
                        cst += SHARE_COST * s as f64;
                    }
                    // A marker unseen last frame yields a contested blob to one that was
                    // tracked up to now: its own gate is wide and its guess is weak.
                    if self.tracks[i].missed > 0 {
                        cst += UNSEEN_COST;
                    }
                    // Limb reach is a hard rule for the wide stage and for markers already
                    // unseen (their gates have grown); a soft cost for markers tracked last frame.
                    let strict = strict || reacquire[i] || self.tracks[i].missed > 0;
                    let mut feasible = true;
                    let mut anchored = false;
                    for &(k, len) in &self.neighbours[i] {
                        let Some(rp) = reference[k] else { continue };
                        if len <= 0.0 {
                            continue;
                        }
                        anchored = true;
                        let dn = (b.x - rp[0]).hypot(b.y - rp[1]);
                        let allowed = len * LIMB_STRETCH + 2.0 * sigma[k] + 2.0 * self.radius;
                        if dn > allowed {
                            if strict {
                                feasible = false;
                            }
                            cst += LIMB_PENALTY * ((dn - allowed) / (0.1 * len + 1.0)).powi(2);
                        }
                    }
                    if !anchored {
                        cst += UNANCHORED_COST;
                    }
                    if strict && !anchored {
                        // No neighbour to hold on to: two limbs away must still be in reach.
                        for &(k, l1) in &self.neighbours[i] {
                            for &(g, l2) in &self.neighbours[k] {
                                let Some(rp) = reference[g].filter(|_| g != i) else {
                                    continue;
                                };
                                let dn = (b.x - rp[0]).hypot(b.y - rp[1]);
                                if dn > (l1 + l2) * LIMB_STRETCH + 2.0 * self.radius {
                                    feasible = false;
                                }
                            }
                        }
                    }
                    if feasible {
                        cost[ri * c + si] = cst;
                    }
                }
                cost[ri * c + slots.len() + ri] = MISS_COST;
            }
            let a = hungarian(&cost, r, c);
            for (ri, &i) in rows.iter().enumerate() {
                let col = a[ri];
                if col < slots.len() && cost[ri * c + col] < INFEASIBLE {
                    out[i] = Some(Match {
                        blob: slots[col].0,
                        pos: [0.0; 2],
                        shared: false,
                    });
                }
            }
        }
        let mut holders: Vec<Vec<usize>> = vec![Vec::new(); self.blobs.len()];
        for (i, m) in out.iter().enumerate() {
            if let Some(m) = m {
                holders[m.blob].push(i);
            }
        }
        for (j, hs) in holders.iter().enumerate() {
            let b = &self.blobs[j];
            if hs.len() == 1 {
                if let Some(m) = out[hs[0]].as_mut() {
                    m.pos = [b.x, b.y];
                    m.shared = false;
                }
                continue;
            }
            // Merged markers: keep their predicted spread around the blob's centroid, no wider
            // than the blob itself.
            let k = hs.len() as f64;
            let mean = [
                hs.iter().map(|&i| pred[i][0]).sum::<f64>() / k,
                hs.iter().map(|&i| pred[i][1]).sum::<f64>() / k,
            ];
            let half = [
                f64::from(b.bbox.x1 - b.bbox.x0) / 2.0,
                f64::from(b.bbox.y1 - b.bbox.y0) / 2.0,
            ];
            for &i in hs {
                let off = [
                    (pred[i][0] - mean[0]).clamp(-half[0], half[0]),
                    (pred[i][1] - mean[1]).clamp(-half[1], half[1]),
                ];
                if let Some(m) = out[i].as_mut() {
                    m.pos = [b.x + off[0], b.y + off[1]];
                    m.shared = true;
                }
            }
        }
        out
    }

    fn flag_doubts(
        &mut self,
        frame: usize,
        result: &[Option<Match>],
        pred: &[[f64; 2]],
        sigma: &[f64],
    ) {
        let n = self.tracks.len();
        let fps = self.config.fps.max(1.0) as usize;
        for i in 0..n {
            for k in i + 1..n {
                if self.calib.marker_class[i] != self.calib.marker_class[k] {
                    continue;
                }
                let (Some(mi), Some(mk)) = (&result[i], &result[k]) else {
                    continue;
                };
                if mi.blob == mk.blob {
                    continue;
                }
                let bi = &self.blobs[mi.blob];
                let bk = &self.blobs[mk.blob];
                let c = |m: usize, b: &Blob| {
                    ((b.x - pred[m][0]).hypot(b.y - pred[m][1]) / (sigma[m] + self.radius)).powi(2)
                };
                let chosen = c(i, bi) + c(k, bk);
                let swapped = c(i, bk) + c(k, bi);
                if swapped - chosen < AMBIGUITY_COST {
                    let recent = |x: Option<usize>| x.is_some_and(|f| frame < f + fps);
                    if recent(self.last_doubt[i]) || recent(self.last_doubt[k]) {
                        continue;
                    }
                    self.last_doubt[i] = Some(frame);
                    self.last_doubt[k] = Some(frame);
                    let names = &self.calib.marker_set.markers;
                    self.help.push(HelpRequest {
                        frame,
                        marker: names[i].name.clone(),
                        kind: HelpKind::IdentityDoubtful,
                        reason: format!(
                            "identity doubtful: {} and {} are the same colour and could be swapped",
                            names[i].name, names[k].name
                        ),
                        importance: 10.0 + (AMBIGUITY_COST - (swapped - chosen)),
                    });
                }
            }
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Match {
    blob: usize,
    pos: [f64; 2],
    shared: bool,
}

impl TrackConfig {
    fn lost_after(&self) -> usize {
        self.lost_after_frames
            .unwrap_or((LOST_AFTER_S * self.fps).round().max(1.0) as usize)
    }
}

/// Adds one frame to `wobble` (per marker, per entry of its `neighbours`) for every limb whose
/// two markers are `measured` (in both the frame `prev` and the frame `cur`).
fn update_wobble(
    wobble: &mut [Vec<f64>],
    neighbours: &[Vec<(usize, f64)>],
    prev: &[TrackPoint],
    cur: &[TrackPoint],
    measured: &[bool],
) {
    for (i, nb) in neighbours.iter().enumerate() {
        for (e, &(k, _)) in nb.iter().enumerate() {
            if !(measured[i] && measured[k]) {
                continue;
            }
            let dx = (cur[i].x - cur[k].x) - (prev[i].x - prev[k].x);
            let dy = (cur[i].y - cur[k].y) - (prev[i].y - prev[k].y);
            let w = &mut wobble[i][e];
            let sample = dx * dx + dy * dy;
            // Infinite until the pair has been measured together once: unknown, never the most
            // rigid.
            *w = if w.is_finite() {
                (1.0 - WOBBLE_MEMORY) * *w + WOBBLE_MEMORY * sample
            } else {
                sample
            };
        }
    }
}

/// How far (px) point `p` lies outside the pixels of rectangle `r` (0 on them).
fn outside(r: &Rect, p: [f64; 2]) -> f64 {
    // Pixel centres: the last column and row inside are x1 − 1 and y1 − 1.
    let dx = (f64::from(r.x0) - p[0])
        .max(p[0] - (f64::from(r.x1) - 1.0))
        .max(0.0);
    let dy = (f64::from(r.y0) - p[1])
        .max(p[1] - (f64::from(r.y1) - 1.0))
        .max(0.0);
    dx.hypot(dy)
}

/// Markers neither assigned nor pinned.
fn missing(result: &[Option<Match>], pinned: &[Option<[f64; 2]>]) -> Vec<usize> {
    (0..result.len())
        .filter(|&i| result[i].is_none() && pinned[i].is_none())
        .collect()
}

/// One blob order for every search path, so ties in the assignment break the same way.
fn sort_blobs(blobs: &mut [Blob]) {
    blobs.sort_by_key(|b| (b.bbox.y0, b.bbox.x0, b.bbox.y1, b.bbox.x1, b.area));
}

/// Removes duplicate blobs found by overlapping windows (identical bounding box and area) and
/// cut pieces lying inside a blob found whole. A blob wholly inside a window has exactly the
/// full-frame statistics (same pixels, same raster order), so windowed and full-frame search
/// agree.
fn dedupe_blobs(blobs: &mut Vec<Blob>) {
    blobs.sort_by_key(|b| (b.cut, b.bbox.y0, b.bbox.x0, b.bbox.y1, b.bbox.x1, b.area));
    let mut keep: Vec<Blob> = Vec::with_capacity(blobs.len());
    for b in blobs.drain(..) {
        let dup = keep.iter().any(|k| {
            if b.cut {
                k.bbox.x0 <= b.bbox.x0
                    && k.bbox.y0 <= b.bbox.y0
                    && k.bbox.x1 >= b.bbox.x1
                    && k.bbox.y1 >= b.bbox.y1
            } else {
                k.bbox == b.bbox && k.area == b.area
            }
        });
        if !dup {
            keep.push(b);
        }
    }
    // Raster order of the first pixel, as full-frame detection returns them.
    sort_blobs(&mut keep);
    *blobs = keep;
}

/// The result of tracking a take.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackRun {
    /// The tracks.
    pub tracks: Tracks,
    /// Frames needing help, most important first.
    pub help: Vec<HelpRequest>,
}

/// A correction: marker `marker` is at (x, y) in frame `frame`.
#[derive(Clone, Debug, PartialEq)]
pub struct Correction {
    /// Marker name.
    pub marker: String,
    /// Frame index.
    pub frame: usize,
    /// Pixels.
    pub x: f64,
    /// Pixels.
    pub y: f64,
}

/// Tracks every frame (frame 0 first) with the given corrections pinned; the frames must all
/// have the calibration's size.
pub fn track_all<I, F>(
    frames: I,
    calibration: &Calibration,
    config: &TrackConfig,
    corrections: &[Correction],
) -> Result<TrackRun, TrackError>
where
    I: IntoIterator<Item = F>,
    F: Borrow<RgbImage>,
{
    calibration.check()?;
    let tracker = Tracker::new(calibration.clone(), config.clone());
    run_tracker(tracker, frames, corrections, Vec::new())
}

/// Re-tracks from the earliest correction forward: frames before it are kept from `previous`,
/// and `frames_from` must yield the frames from that index on.
pub fn retrack<I, F>(
    previous: &Tracks,
    frames_from: I,
    calibration: &Calibration,
    config: &TrackConfig,
    corrections: &[Correction],
) -> Result<TrackRun, TrackError>
where
    I: IntoIterator<Item = F>,
    F: Borrow<RgbImage>,
{
    let start = corrections
        .iter()
        .map(|c| c.frame)
        .min()
        .unwrap_or(previous.frames.len())
        .min(previous.frames.len());
    calibration.check()?;
    if previous.markers.len() != calibration.marker_set.markers.len() {
        return Err(TrackError::Invalid(format!(
            "previous tracks have {} markers, the calibration {}",
            previous.markers.len(),
            calibration.marker_set.markers.len()
        )));
    }
    let tracker = Tracker::resume(calibration.clone(), config.clone(), previous, start);
    let kept = previous.frames[..start].to_vec();
    run_tracker(tracker, frames_from, corrections, kept)
}

fn run_tracker<I, F>(
    mut tracker: Tracker,
    frames: I,
    corrections: &[Correction],
    mut out: Vec<Vec<TrackPoint>>,
) -> Result<TrackRun, TrackError>
where
    I: IntoIterator<Item = F>,
    F: Borrow<RgbImage>,
{
    let set = tracker.calib.marker_set.clone();
    let mut pins: Vec<(usize, usize, f64, f64)> = Vec::new();
    for c in corrections {
        let m = set.find(&c.marker).ok_or_else(|| {
            TrackError::Invalid(format!(
                "correction for frame {}: unknown marker {:?} (markers: {})",
                c.frame,
                c.marker,
                set.markers
                    .iter()
                    .map(|m| m.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?;
        pins.push((c.frame, m, c.x, c.y));
    }
    for img in frames {
        let img = img.borrow();
        let f = tracker.frame();
        if img.width() != tracker.calib.width || img.height() != tracker.calib.height {
            return Err(TrackError::Invalid(format!(
                "frame {f} is {}x{} but the calibration frame was {}x{}",
                img.width(),
                img.height(),
                tracker.calib.width,
                tracker.calib.height
            )));
        }
        let here: Vec<(usize, f64, f64)> = pins
            .iter()
            .filter(|p| p.0 == f)
            .map(|p| (p.1, p.2, p.3))
            .collect();
        out.push(tracker.step_with_pins(img, &here).to_vec());
    }
    let mut help = tracker.help.clone();
    help.sort_by(|a, b| {
        b.importance
            .total_cmp(&a.importance)
            .then(a.frame.cmp(&b.frame))
    });
    Ok(TrackRun {
        tracks: Tracks {
            markers: set.markers.iter().map(|m| m.name.clone()).collect(),
            fps: tracker.config.fps,
            frames: out,
        },
        help,
    })
}
