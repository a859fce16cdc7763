//! Scoring a take against the renderer's ground truth files (gt_tracks.csv, gt_angles.csv):
//! what `monocap demo` prints and the benchmarks record. It reads only files, so the truth
//! never passes through the code under test.

use crate::CaptureError;
use monocap_track::{TrackState, Tracks};
use serde::Serialize;
use std::collections::HashMap;
use std::path::Path;

/// A tracked point closer than this to its own marker is right whatever else is near.
pub const IDENTITY_MIN_ERROR_PX: f64 = 3.0;

/// A marker counts as visible in the truth when at least this fraction of it is drawn.
pub const VISIBLE_FRACTION: f64 = 0.5;

/// How well a take's tracks match the truth.
#[derive(Clone, Debug, Default, Serialize)]
pub struct TrackScore {
    /// Marker-frames compared (visible in the truth and measured by the tracker).
    pub compared: usize,
    /// Root mean square position error over those, pixels.
    pub rmse_px: f64,
    /// Marker-frames where the tracked point is more than [`IDENTITY_MIN_ERROR_PX`] from its
    /// own marker and less than half as far from another one: it follows the wrong marker.
    /// (A point midway between two touching markers, a merged blob, is not counted here; it
    /// shows in the RMSE.)
    pub identity_errors: usize,
    /// Marker-frames in state `lost`.
    pub lost: usize,
    /// Visible marker-frames the tracker did not measure (predicted/occluded while visible).
    pub missed_visible: usize,
}

/// One ground-truth row of gt_tracks.csv.
#[derive(Clone, Copy, Debug)]
pub struct TruthPoint {
    /// Pixels.
    pub x: f64,
    /// Pixels.
    pub y: f64,
    /// Fraction drawn.
    pub visible: f64,
}

fn bad(path: &Path, line: usize, what: &str) -> CaptureError {
    CaptureError::Input(format!("{}:{line}: {what}", path.display()))
}

/// Reads gt_tracks.csv into frame × marker (markers in `names` order).
pub fn read_truth_tracks(
    path: &Path,
    names: &[String],
) -> Result<Vec<Vec<TruthPoint>>, CaptureError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CaptureError::Input(format!("{}: {e}", path.display())))?;
    let index: HashMap<&str, usize> = names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.as_str(), i))
        .collect();
    let mut frames: Vec<Vec<TruthPoint>> = Vec::new();
    for (ln, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 6 {
            return Err(bad(path, ln + 1, "expected 6 fields"));
        }
        let frame: usize = f[0].parse().map_err(|_| bad(path, ln + 1, "bad frame"))?;
        let Some(&m) = index.get(f[2]) else { continue };
        let num = |s: &str| {
            s.parse::<f64>()
                .map_err(|_| bad(path, ln + 1, "bad number"))
        };
        while frames.len() <= frame {
            frames.push(vec![
                TruthPoint {
                    x: f64::NAN,
                    y: f64::NAN,
                    visible: 0.0
                };
                names.len()
            ]);
        }
        frames[frame][m] = TruthPoint {
            x: num(f[3])?,
            y: num(f[4])?,
            visible: num(f[5])?,
        };
    }
    Ok(frames)
}

/// Scores tracks against the truth, frame by frame.
pub fn score_tracks(tracks: &Tracks, truth: &[Vec<TruthPoint>]) -> TrackScore {
    let mut s = TrackScore::default();
    let mut sq = 0.0;
    for (pts, gt) in tracks.frames.iter().zip(truth) {
        for (k, p) in pts.iter().enumerate() {
            if p.state == TrackState::Lost {
                s.lost += 1;
            }
            let g = gt[k];
            if g.visible < VISIBLE_FRACTION {
                continue;
            }
            if !p.state.is_measured() {
                s.missed_visible += 1;
                continue;
            }
            let e = (p.x - g.x).hypot(p.y - g.y);
            let nearest_other = gt
                .iter()
                .enumerate()
                .filter(|(j, o)| *j != k && o.visible >= VISIBLE_FRACTION)
                .map(|(_, o)| (p.x - o.x).hypot(p.y - o.y))
                .fold(f64::INFINITY, f64::min);
            if e > IDENTITY_MIN_ERROR_PX && nearest_other < 0.5 * e {
                s.identity_errors += 1;
                continue;
            }
            s.compared += 1;
            sq += e * e;
        }
    }
    s.rmse_px = if s.compared > 0 {
        (sq / s.compared as f64).sqrt()
    } else {
        f64::NAN
    };
    s
}

/// How well the solved angles match gt_angles.csv.
#[derive(Clone, Debug, Default, Serialize)]
pub struct AngleScore {
    /// Limb-frames compared.
    pub compared: usize,
    /// Mean absolute in-plane angle error, degrees.
    pub in_plane_mae_deg: f64,
    /// Mean absolute depth angle error, degrees.
    pub depth_mae_deg: f64,
    /// Share of limb-frames with |true depth| > 15° whose depth sign is right.
    pub sign_correct: f64,
    /// Limb-frames with |true depth| > 15°.
    pub sign_compared: usize,
}

/// Depth signs are scored only where the limb is clearly out of the image plane.
pub const SIGN_MIN_DEPTH_DEG: f64 = 15.0;

/// Angles by (frame, limb): (in-plane, depth) in degrees.
pub type AngleTable = HashMap<(usize, usize), (f64, f64)>;

/// Reads an angles CSV (`frame,limb,parent,child,in_plane_deg,depth_deg`) into (frame, limb) → (in-plane, depth).
pub fn read_angles(path: &Path) -> Result<AngleTable, CaptureError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CaptureError::Input(format!("{}: {e}", path.display())))?;
    let mut out = HashMap::new();
    for (ln, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 6 {
            return Err(bad(path, ln + 1, "expected 6 fields"));
        }
        let u = |s: &str| {
            s.parse::<usize>()
                .map_err(|_| bad(path, ln + 1, "bad index"))
        };
        let n = |s: &str| {
            s.parse::<f64>()
                .map_err(|_| bad(path, ln + 1, "bad number"))
        };
        out.insert((u(f[0])?, u(f[1])?), (n(f[4])?, n(f[5])?));
    }
    Ok(out)
}

/// Scores solved angles against the truth, skipping the init second (`skip_frames`).
pub fn score_angles(solved: &AngleTable, truth: &AngleTable, skip_frames: usize) -> AngleScore {
    let mut s = AngleScore::default();
    let (mut ip, mut dp, mut right) = (0.0, 0.0, 0usize);
    for (key, (t_ip, t_d)) in truth {
        if key.0 < skip_frames {
            continue;
        }
        let Some((s_ip, s_d)) = solved.get(key) else {
            continue;
        };
        let mut d = (s_ip - t_ip).abs() % 360.0;
        if d > 180.0 {
            d = 360.0 - d;
        }
        ip += d;
        dp += (s_d - t_d).abs();
        s.compared += 1;
        if t_d.abs() > SIGN_MIN_DEPTH_DEG {
            s.sign_compared += 1;
            if s_d.signum() == t_d.signum() {
                right += 1;
            }
        }
    }
    if s.compared > 0 {
        s.in_plane_mae_deg = ip / s.compared as f64;
        s.depth_mae_deg = dp / s.compared as f64;
    }
    s.sign_correct = if s.sign_compared > 0 {
        right as f64 / s.sign_compared as f64
    } else {
        f64::NAN
    };
    s
}
