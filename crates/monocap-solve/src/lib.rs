//! monocap's solver: from 2-D marker tracks of one camera to 3-D motion.
//!
//! For every limb and frame it gives the thesis's two angles (in-plane R1 and signed depth R2,
//! defined once in [`monocap_core::angles`]), reconstructs the markers in the camera frame
//! (C. J. Taylor's single-view method, CVIU 2000, generalised to a pinhole camera: each child
//! lies where its pixel's ray meets the sphere of the limb's length around its parent, two
//! solutions, near or far), decides the depth signs for the whole take at once, and turns the
//! result into skeleton rotations, `joints.csv`, `angles.csv`, BVH and key frames.
//!
//! The central items are [`SolveConfig`], [`solve`] and [`Solution`]:
//!
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use monocap_core::MarkerSet;
//! use monocap_solve::{solve, SolveConfig};
//! let tracks = monocap_track::io::read_tracks_csv("take/tracks.csv".as_ref())?;
//! let set = MarkerSet::full12();
//! let lengths_px = vec![80.0; set.limbs.len()]; // from the tracker's Calibration
//! let solution = solve(&tracks, &set, &lengths_px, &SolveConfig::default())?;
//! solution.write_angles_csv("take/angles.csv".as_ref())?;
//! solution.write_joints_csv("take/joints.csv".as_ref())?;
//! monocap_bvh::write_to("take/motion.bvh".as_ref(), &solution.motion)?;
//! for run in &solution.low_confidence_runs {
//!     println!("{} frames {}..={}: {:?}", run.name, run.first_frame, run.last_frame, run.reason);
//! }
//! // A person disagrees with a sign: flip it and everything around it is solved again.
//! let fixed = solution.flip(3, 40, 52)?;
//! # let _ = fixed; Ok(()) }
//! ```
//!
//! How it works, step by step:
//! 1. Optional smoothing of the tracks ([`Smoothing`]): zero-phase Butterworth (filtfilt).
//! 2. Scale: the init limb lengths in pixels become metres through the actor's height and
//!    the joint-centre proportions of [`body`] (upper arm, forearm, thigh, shank).
//! 3. Root depth per frame: a thigh of length L reaches its knee's ray only if the hip is
//!    within L of that ray, which bounds the hip's depth exactly (sets without thighs: the
//!    torso segments, whose midpoint can be no farther than `F·L/l`); the root depth is the
//!    smooth lower envelope of those bounds (asymmetric Whittaker smoothing,
//!    [`smooth::lower_envelope`]), corrected for each limb's depth offset on later passes; on
//!    the last pass, with ground contact on, it may turn corners around a jump's flight (both
//!    feet off the floor, [`floor::flights`], [`smooth::lower_envelope_kinks`]). With
//!    `fov_deg = None` the camera is orthographic (F → ∞) and this is Taylor's per-frame scale.
//! 4. Candidates: for each limb-frame the near (+) and far (−) child position (ray–sphere);
//!    when noise makes the limb look longer than it is, the closest point is used (clamped)
//!    and the confidence drops.
//! 5. Signs: groups of up to six limbs (lower body with torso; shoulders and arms) get a
//!    second-order Viterbi over their joint sign states for the whole take ([`signs`]),
//!    minimising angular acceleration plus anatomical priors ([`body`]: knee hinge, hip and
//!    shoulder extension, elbow, torso twist, trunk lean-back limit (camera about level),
//!    hip and shoulder lines square to the knees'
//!    forward direction, every limb in the plane while the actor holds the init T-pose) and
//!    ground contact ([`floor`]: a still, lowest foot stands on one floor plane; where the feet
//!    show steps, each arm swings against its own leg) and the markers' apparent sizes
//!    ([`size`]: a nearer sphere looks bigger; tested on the take and left out where the
//!    radii do not follow the depths), with
//!    a sign change only where the two solutions nearly meet (a thigh's costed as crossing
//!    at their bisector); groups are solved in turn (coordinate descent, two rounds).
//! 6. Exact reconstruction with the chosen signs (from the second pass on, the shoulders'
//!    centre at the hips' depth unless the spine clearly leans: the torso is not rigid, so its
//!    foreshortening near the image plane says nothing); steps 3–6 run three times. Before the
//!    last one, over a stand on a straight leg with both thighs out of the image plane
//!    ([`floor::standing`]), the root depth is recomputed with the upper arms' bounds trusted
//!    more and held still ([`smooth::lower_envelope_held`]), for the reconstruction only.
//! 7. Confidence per limb-frame from the sign margin (min-marginal), clamping and the tracks'
//!    states; low-confidence runs are listed for [`Solution::flip`], or for a person's
//!    sign-fixes file ([`signfix`]: each run's [`signfix::flip_lines`], applied with
//!    [`Solution::with_forced_signs`]).
//! 8. Joint refinement ([`refine`], [`SolveConfig::refine`]): every marker's depth along its
//!    ray, over the whole take (in overlapping windows), by Levenberg–Marquardt on limb
//!    lengths, smooth depths, standing feet that stay put and the init frame's root depth,
//!    each marker held within about 10 cm of step 6 (so the signs stay as decided; the signs,
//!    confidences and runs reported are step 7's).
//! 9. Skeleton (CMU joint names, [`rig`]) and local rotations: minimal swing from the rest
//!    direction in the parent's frame, so roll about each limb stays at its rest value.
//!
//! Solver limbs are the marker set's limbs in order, followed by links the solver adds to join
//! the set's trees (full12: `l_hip → l_shoulder`); limb indices in [`Solution::signs`],
//! [`Solution::confidences`], runs and [`Solution::flip`] refer to that list (a sign-fixes
//! file names limbs `parent-child` instead, which does not depend on it).

#![warn(missing_docs)]
// Numeric code over parallel per-frame and per-limb arrays reads best with index loops.
#![allow(clippy::needless_range_loop)]

pub mod body;
pub mod floor;
pub mod keys;
pub mod refine;
pub mod rig;
pub mod second_look;
pub mod signfix;
pub mod signs;
pub mod size;
pub mod smooth;
mod solve;

pub use keys::{KeyMethod, KeyStats, KeyedMotion, reduce, reduce_shared};
pub use solve::{
    ADAPTIVE_STRAY, CLAMP_SCALE, DEPTH_FAST_CUTOFF_HZ, DEPTH_SMOOTHING_PERIOD_S, LOW_CONFIDENCE,
    ORTHO_FOCAL_PX, ORTHO_NOMINAL_DEPTH_M, SWITCH_MAX_DEG, ray_sphere,
};

use monocap_core::glam::DVec3;
use monocap_core::{MarkerSet, Motion};
use monocap_track::Tracks;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Errors of the solver.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    /// Inputs that do not fit together (markers, lengths, settings); the message says which.
    #[error("solve: {0}")]
    Input(String),
    /// A line of an input file (a sign-fixes file) that cannot be used: where and why.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// Line number (from 1).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Writing an output file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
}

/// Smoothing of the 2-D tracks before solving.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Smoothing {
    /// Use the tracks as they are.
    Off,
    /// Zero-phase second-order Butterworth low-pass (run forward and back).
    Butterworth {
        /// Cut-off frequency in Hz.
        cutoff_hz: f64,
    },
}

/// Suggested cut-off when track smoothing is switched on: human limb motion has little above
/// 6 Hz. Smoothing is off by default because measurement said so: at 0.2 px noise it made
/// depth worse on 4 of 6 scenes (arms 4.8° → 9.3° depth MAE) and in-plane angles worse on all
/// (0.29° → 0.41° on the walk); at 0.5 px it helps the in-plane angle slightly (see
/// /work/notes/solve-bench.md).
pub const DEFAULT_CUTOFF_HZ: f64 = 6.0;
/// Vertical field of view assumed by default (degrees): a camcorder at its wide end, the same
/// as the renderer's default. Measured against the orthographic model (`None`): lower depth
/// MAE on 4 of 6 scenes (occlusion 14.8° vs 22.4°) and lower median direction error on all 6;
/// the orthographic model gets more signs right on the arm scenes (see the bench notes).
pub const DEFAULT_FOV_DEG: f64 = 40.0;

/// Default cut-off of the depth-fraction low-pass (Hz): limb swings reach 1–2 Hz, so their
/// squared depth up to ~4 Hz; chosen by measurement (see the bench notes). It is the slow half
/// of an adaptive pair: where it strays from the samples, an 8 Hz one takes over
/// ([`DEPTH_FAST_CUTOFF_HZ`]).
pub const DEFAULT_DEPTH_CUTOFF_HZ: f64 = 4.0;

/// A sign a person fixed: limb `limb` takes solution `sign` (+1 the nearer child position, −1
/// the farther) in frames `first_frame..=last_frame`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ForcedSign {
    /// Solver limb index.
    pub limb: usize,
    /// First frame.
    pub first_frame: usize,
    /// Last frame (inclusive).
    pub last_frame: usize,
    /// +1 or −1.
    pub sign: i8,
}

/// Solver settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveConfig {
    /// The actor's standing height in metres: sets the scale of everything 3-D.
    pub height_m: f64,
    /// Track smoothing before the solve.
    pub smoothing: Smoothing,
    /// Tolerance of the key-frame reduction, degrees.
    pub key_tolerance_deg: f64,
    /// Vertical field of view of the camera (degrees); `None` = scaled orthographic.
    pub fov_deg: Option<f64>,
    /// Image width and height in pixels (for the principal point and the focal length).
    pub image_size: (u32, u32),
    /// The frame of the init T-pose (where the limb lengths were measured).
    pub init_frame: usize,
    /// Signs fixed by a person (see [`Solution::flip`] and [`signfix`]); later entries win
    /// where two cover the same limb-frame.
    pub forced_signs: Vec<ForcedSign>,
    /// Cut-off (Hz) of the low-pass on each limb's squared depth fraction before the square
    /// root (removes the noise bias near the image plane), blended to
    /// [`DEPTH_FAST_CUTOFF_HZ`] where it strays from the samples; `None` = off.
    pub depth_cutoff_hz: Option<f64>,
    /// Ground contact: a foot standing still as the lowest foot is on the floor, one plane for
    /// the whole take ([`floor`]); where the feet show steps, each upper arm swings against
    /// its own thigh, and the spine leans forward, toward where the hip line faces. Off for takes
    /// without a floor under the feet (sitting on a stool, a trampoline, the feet out of shot).
    /// Perspective only: ignored when `fov_deg` is `None`.
    pub floor_contact: bool,
    /// Refine the reconstruction jointly over the take after the signs are decided
    /// ([`refine`]: limb lengths, smooth depths, standing feet that stay put). On by
    /// default; off gives the limb-by-limb reconstruction alone. The reported signs,
    /// confidences and runs are those decided before it (a limb within a few degrees of the
    /// image plane may end up just across it).
    pub refine: bool,
    /// Read the markers' apparent sizes (the tracks' `radius_px`) as a depth cue in the sign
    /// solve ([`size`]): right for spheres; left out of a take whose radii fail the solve's own
    /// test (sizes that do not follow depth). On by default; perspective only.
    pub size_cue: bool,
    /// Take a second look where the solve leaves a seen limb longer than it can be over a
    /// stretch ([`second_look`]): solve again with each thigh flipped there, and keep the
    /// reading that explains the picture and the floor clearly better (listed for review as a
    /// [`RunReason::Flipped`] run). On by default; perspective only.
    pub second_look: bool,
}

impl Default for SolveConfig {
    fn default() -> Self {
        SolveConfig {
            height_m: 1.75,
            smoothing: Smoothing::Off,
            key_tolerance_deg: 0.5,
            fov_deg: Some(DEFAULT_FOV_DEG),
            image_size: (720, 576),
            init_frame: 0,
            forced_signs: Vec::new(),
            depth_cutoff_hz: Some(DEFAULT_DEPTH_CUTOFF_HZ),
            floor_contact: true,
            refine: true,
            size_cue: true,
            second_look: true,
        }
    }
}

/// The thesis's two angles of one limb in one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimbAngles {
    /// Frame index.
    pub frame: usize,
    /// Index in the marker set's limb list.
    pub limb: usize,
    /// R1 in (-180, 180], image y up.
    pub in_plane_deg: f64,
    /// R2 in [-90, 90], positive when the child is nearer the camera.
    pub depth_deg: f64,
}

/// Why a run of limb-frames has low confidence.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunReason {
    /// The other depth sign costs little more: a person should check it.
    Sign,
    /// The limb looks longer than it can be (noise or a wrong length): depth clamped to 0.
    Clamped,
    /// A marker was predicted, occluded or lost by the tracker.
    Tracking,
    /// The solve flipped this limb's sign on a second look ([`second_look`]): its first
    /// reading left a seen limb longer than it can be, or its standing feet off one floor. A
    /// person should check it.
    Flipped,
}

/// A run of consecutive low-confidence frames of one limb.
#[derive(Clone, Debug, PartialEq)]
pub struct LowConfidenceRun {
    /// Solver limb index.
    pub limb: usize,
    /// `parent-child` marker names.
    pub name: String,
    /// First frame.
    pub first_frame: usize,
    /// Last frame (inclusive).
    pub last_frame: usize,
    /// The main reason (at the run's first frame).
    pub reason: RunReason,
    /// Lowest confidence in the run.
    pub min_confidence: f64,
}

/// A solver limb as the solution reports it.
#[derive(Clone, Debug, PartialEq)]
pub struct SolvedLimb {
    /// Parent marker index.
    pub parent: usize,
    /// Child marker index.
    pub child: usize,
    /// `parent-child` marker names.
    pub name: String,
    /// Length in metres.
    pub length_m: f64,
    /// Index in the marker set's limbs, `None` for a link the solver added.
    pub set_limb: Option<usize>,
}

/// Everything a solve produced.
#[derive(Clone, Debug)]
pub struct Solution {
    /// Skeleton (CMU joint names, metres, camera frame as world) and local rotations per frame.
    pub motion: Motion,
    /// R1/R2 per frame per marker-set limb, frame-major.
    pub angles: Vec<LimbAngles>,
    /// Marker positions per frame in the camera frame (metres, actor at negative z).
    pub joints_cam: Vec<Vec<DVec3>>,
    /// Marker names, in the order of `joints_cam`.
    pub marker_names: Vec<String>,
    /// Frames per second.
    pub fps: f64,
    /// The solver's limbs (the set's, then added links).
    pub limbs: Vec<SolvedLimb>,
    /// Which of the two solutions each limb-frame took: +1 the nearer child position, −1 the
    /// farther (in the orthographic limit exactly the sign of the depth angle; under
    /// perspective an off-centre limb in the image plane can be either).
    pub signs: Vec<Vec<i8>>,
    /// Confidence in [0, 1] per frame per solver limb.
    pub confidences: Vec<Vec<f64>>,
    /// Runs of limb-frames with confidence below [`LOW_CONFIDENCE`].
    pub low_confidence_runs: Vec<LowConfidenceRun>,
    /// Root depth (m, distance in front of the camera) per frame.
    pub root_depth_m: Vec<f64>,
    /// Pixels per metre at the init frame.
    pub px_per_m_init: f64,
    /// What became of the markers' sizes as a depth cue (the last pass's).
    pub size_cue: size::SizeCueOutcome,
    /// The settings used.
    pub config: SolveConfig,
    inputs: solve::Inputs,
}

/// Solves a take: `tracks` in `set`'s marker order, `limb_lengths_px` per `set.limbs` as the
/// tracker measured them in the init frame.
pub fn solve(
    tracks: &Tracks,
    set: &MarkerSet,
    limb_lengths_px: &[f64],
    config: &SolveConfig,
) -> Result<Solution, SolveError> {
    solve_with_progress(tracks, set, limb_lengths_px, config, &mut |_| {})
}

/// [`solve`], telling `progress` the fraction of the work done (0 to 1, rising) as it goes:
/// a long take's solve takes seconds to tens of seconds, after the tracking's progress ends.
pub fn solve_with_progress(
    tracks: &Tracks,
    set: &MarkerSet,
    limb_lengths_px: &[f64],
    config: &SolveConfig,
    progress: &mut dyn FnMut(f64),
) -> Result<Solution, SolveError> {
    let inputs = solve::Inputs {
        tracks: tracks.clone(),
        set: set.clone(),
        lengths: limb_lengths_px.to_vec(),
    };
    solve_inputs(inputs, config.clone(), progress)
}

fn solve_inputs(
    inputs: solve::Inputs,
    config: SolveConfig,
    progress: &mut dyn FnMut(f64),
) -> Result<Solution, SolveError> {
    // The second looks' share of the progress: they are rare, so a take without one jumps
    // from this fraction to done, and a take with some never sits at 100 % while they run.
    let first = 1.0 - second_look::PROGRESS_SHARE;
    let core = solve::run(&inputs, &config, &mut |f| progress(f * first))?;
    let core = second_look::second_look(&inputs, &config, core, &mut |f| {
        progress(first + f * second_look::PROGRESS_SHARE)
    });
    progress(1.0);
    let motion = rig::build_motion(
        &inputs.set,
        &core.joints,
        config.init_frame,
        config.height_m,
        inputs.tracks.fps,
    )?;
    let limbs = core
        .limbs
        .iter()
        .zip(&core.lengths_m)
        .map(|(l, len)| SolvedLimb {
            parent: l.parent,
            child: l.child,
            name: limb_name(&inputs.set, l.parent, l.child),
            length_m: *len,
            set_limb: l.set_limb,
        })
        .collect();
    Ok(Solution {
        motion,
        angles: core.angles,
        joints_cam: core.joints,
        marker_names: inputs.set.markers.iter().map(|m| m.name.clone()).collect(),
        fps: inputs.tracks.fps,
        limbs,
        signs: core.signs,
        confidences: core.confidence,
        low_confidence_runs: core.runs,
        root_depth_m: core.root_depth_m,
        size_cue: core.size_cue,
        px_per_m_init: core.px_per_m_init,
        config,
        inputs,
    })
}

/// The names (`parent-child`) of the limbs a solve of a take with these init positions (px,
/// per marker of `set`) will have, in [`Solution::limbs`] order: the set's limbs, then the
/// links the solver adds between its trees (which depend on the init pose, as measured:
/// smoothing does not move them). Lets a sign-fixes file be checked before the long stages
/// run.
/// With fewer positions than markers only the set's own limbs are named.
pub fn limb_names(set: &MarkerSet, init_positions: &[[f64; 2]]) -> Vec<String> {
    if init_positions.len() < set.markers.len() {
        return set
            .limbs
            .iter()
            .map(|l| limb_name(set, l.parent, l.child))
            .collect();
    }
    let lengths = vec![1.0; set.limbs.len()];
    solve::solver_limbs(set, init_positions, &lengths)
        .0
        .iter()
        .map(|l| limb_name(set, l.parent, l.child))
        .collect()
}

/// A limb's name: its parent's and child's marker names joined by `-`.
pub(crate) fn limb_name(set: &MarkerSet, parent: usize, child: usize) -> String {
    format!("{}-{}", set.markers[parent].name, set.markers[child].name)
}

/// Flips the depth sign of `limb` over `frames` and re-solves (see [`Solution::flip`]).
pub fn flip(
    solution: &Solution,
    limb: usize,
    frames: std::ops::RangeInclusive<usize>,
) -> Result<Solution, SolveError> {
    solution.flip(limb, *frames.start(), *frames.end())
}

impl Solution {
    /// Forces the opposite of the current sign of solver limb `limb` in frames
    /// `first..=last` and solves again: the neighbouring frames and the limbs coupled to it
    /// (the rest of its group) adapt, and earlier flips stay in force.
    pub fn flip(&self, limb: usize, first: usize, last: usize) -> Result<Solution, SolveError> {
        if limb >= self.limbs.len() || first > last || last >= self.signs.len() {
            return Err(SolveError::Input(format!(
                "flip limb {limb} frames {first}..={last}: there are {} limbs and {} frames",
                self.limbs.len(),
                self.signs.len()
            )));
        }
        // One forced sign per frame, so a run whose sign changes inside is flipped frame by frame.
        self.with_forced_signs(
            (first..=last)
                .map(|t| ForcedSign {
                    limb,
                    first_frame: t,
                    last_frame: t,
                    sign: -self.signs[t][limb],
                })
                .collect(),
        )
    }

    /// Solves again with `forced` added to the signs already forced (later ones win where they
    /// cover the same limb-frame), as a sign-fixes file asks ([`signfix`]).
    pub fn with_forced_signs(&self, forced: Vec<ForcedSign>) -> Result<Solution, SolveError> {
        let mut config = self.config.clone();
        config.forced_signs.extend(forced);
        solve_inputs(self.inputs.clone(), config, &mut |_| {})
    }

    /// Key frames of the motion at the configured tolerance.
    pub fn keys(&self, method: KeyMethod) -> KeyedMotion {
        keys::reduce(&self.motion, self.config.key_tolerance_deg, method)
    }

    /// angles.csv text: `frame,limb,parent,child,in_plane_deg,depth_deg` (the layout of the
    /// renderer's gt_angles.csv, so the two compare line by line).
    pub fn angles_csv(&self) -> String {
        let set = &self.inputs.set;
        let mut s = String::from("frame,limb,parent,child,in_plane_deg,depth_deg\n");
        for a in &self.angles {
            let l = set.limbs[a.limb];
            let _ = writeln!(
                s,
                "{},{},{},{},{},{}",
                a.frame,
                a.limb,
                set.markers[l.parent].name,
                set.markers[l.child].name,
                num(a.in_plane_deg, 4),
                num(a.depth_deg, 4)
            );
        }
        s
    }

    /// joints.csv text: `frame,time_s,joint,x,y,z`, one row per marker, camera frame, metres.
    pub fn joints_csv(&self) -> String {
        let mut s = String::from("frame,time_s,joint,x,y,z\n");
        for (f, row) in self.joints_cam.iter().enumerate() {
            let t = num(f as f64 / self.fps, 6);
            for (name, p) in self.marker_names.iter().zip(row) {
                let _ = writeln!(
                    s,
                    "{f},{t},{name},{},{},{}",
                    num(p.x, 6),
                    num(p.y, 6),
                    num(p.z, 6)
                );
            }
        }
        s
    }

    /// Writes [`Solution::angles_csv`] to `path`.
    pub fn write_angles_csv(&self, path: &Path) -> Result<(), SolveError> {
        write_file(path, &self.angles_csv())
    }

    /// Writes [`Solution::joints_csv`] to `path`.
    pub fn write_joints_csv(&self, path: &Path) -> Result<(), SolveError> {
        write_file(path, &self.joints_csv())
    }
}

/// Writes [`Solution::angles_csv`] to `path`.
pub fn write_angles_csv(solution: &Solution, path: &Path) -> Result<(), SolveError> {
    solution.write_angles_csv(path)
}

/// Writes [`Solution::joints_csv`] to `path`.
pub fn write_joints_csv(solution: &Solution, path: &Path) -> Result<(), SolveError> {
    solution.write_joints_csv(path)
}

fn write_file(path: &Path, text: &str) -> Result<(), SolveError> {
    let io = |source| SolveError::Io {
        path: path.to_path_buf(),
        source,
    };
    // Via a temporary name, so an interrupted write never leaves a complete-looking file.
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    let tmp = path.with_file_name(name);
    std::fs::write(&tmp, text).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

/// Fixed decimals without a negative zero (as the renderer's CSVs).
fn num(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}
