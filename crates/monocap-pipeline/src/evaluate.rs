//! Scoring a take against the renderer's ground truth files (gt_tracks.csv, gt_angles.csv,
//! gt_joints.csv):
//! what `monocap demo` prints and the benchmarks record. It reads only files, so the truth
//! never passes through the code under test.

use crate::CaptureError;
use monocap_core::MarkerSet;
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

/// 3-D positions by frame and marker name (camera frame, metres), as joints.csv and
/// gt_joints.csv hold them.
pub type JointTable = Vec<HashMap<String, [f64; 3]>>;

/// Reads a joints CSV (`frame,time_s,joint,x,y,z`) into frame → marker name → position.
pub fn read_joints(path: &Path) -> Result<JointTable, CaptureError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CaptureError::Input(format!("{}: {e}", path.display())))?;
    let mut out: JointTable = Vec::new();
    for (ln, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 6 {
            return Err(bad(path, ln + 1, "expected 6 fields"));
        }
        let frame: usize = f[0].parse().map_err(|_| bad(path, ln + 1, "bad frame"))?;
        let num = |s: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(path, ln + 1, "bad number"))
        };
        let p = [num(f[3])?, num(f[4])?, num(f[5])?];
        if out.len() <= frame {
            out.resize_with(frame + 1, HashMap::new);
        }
        out[frame].insert(f[2].to_string(), p);
    }
    Ok(out)
}

/// How well the solved 3-D joints match gt_joints.csv: #5's direction and MPJPE measures.
#[derive(Clone, Debug, Default, Serialize)]
pub struct JointScore {
    /// Frames compared.
    pub frames: usize,
    /// Limb-frames compared.
    pub limbs_compared: usize,
    /// Median angle between the solved and the true 3-D limb directions, degrees.
    pub direction_median_deg: f64,
    /// 90th percentile of that angle, degrees.
    pub direction_p90_deg: f64,
    /// Mean per-joint position error after putting both roots together, millimetres.
    pub mpjpe_mm: f64,
}

/// The root the position error is aligned on: between the hips, else the hip marker, else
/// the markers' centroid (`None` when the frame has none of them).
fn root_of(set: &MarkerSet, frame: &HashMap<String, [f64; 3]>) -> Option<[f64; 3]> {
    let get = |n: &str| frame.get(n).copied();
    if let (Some(l), Some(r)) = (get("l_hip"), get("r_hip")) {
        return Some(std::array::from_fn(|i| 0.5 * (l[i] + r[i])));
    }
    if let Some(h) = get("hip") {
        return Some(h);
    }
    let pts: Vec<[f64; 3]> = set.markers.iter().filter_map(|m| get(&m.name)).collect();
    (!pts.is_empty())
        .then(|| std::array::from_fn(|i| pts.iter().map(|p| p[i]).sum::<f64>() / pts.len() as f64))
}

/// Scores solved joints against the truth over `set`'s limbs and markers, skipping the init
/// second (`skip_frames`). Both roots are found by the same rule in each frame.
pub fn score_joints(
    solved: &JointTable,
    truth: &JointTable,
    set: &MarkerSet,
    skip_frames: usize,
) -> JointScore {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let mut s = JointScore::default();
    let mut dirs = Vec::new();
    let (mut err, mut joints) = (0.0, 0usize);
    for (sf, tf) in solved.iter().zip(truth).skip(skip_frames) {
        let (Some(rs), Some(rt)) = (root_of(set, sf), root_of(set, tf)) else {
            continue;
        };
        s.frames += 1;
        for l in &set.limbs {
            let (p, c) = (&set.markers[l.parent].name, &set.markers[l.child].name);
            let (Some(sp), Some(sc), Some(tp), Some(tc)) =
                (sf.get(p), sf.get(c), tf.get(p), tf.get(c))
            else {
                continue;
            };
            let (a, b) = (sub(*sc, *sp), sub(*tc, *tp));
            let (na, nb) = (norm(a), norm(b));
            if na > 0.0 && nb > 0.0 {
                let cos = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (na * nb);
                dirs.push(cos.clamp(-1.0, 1.0).acos().to_degrees());
            }
        }
        for m in &set.markers {
            if let (Some(a), Some(b)) = (sf.get(&m.name), tf.get(&m.name)) {
                err += norm(sub(sub(*a, rs), sub(*b, rt)));
                joints += 1;
            }
        }
    }
    s.limbs_compared = dirs.len();
    dirs.sort_by(f64::total_cmp);
    let at = |q: f64| {
        if dirs.is_empty() {
            f64::NAN
        } else {
            dirs[((dirs.len() - 1) as f64 * q).round() as usize]
        }
    };
    s.direction_median_deg = at(0.5);
    s.direction_p90_deg = at(0.9);
    s.mpjpe_mm = if joints > 0 {
        1000.0 * err / joints as f64
    } else {
        f64::NAN
    };
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A full12 frame: the markers at fixed places shifted by `shift`, each hand at `hand`
    /// from its elbow.
    fn frame(shift: [f64; 3], hand: [f64; 3]) -> HashMap<String, [f64; 3]> {
        let set = MarkerSet::full12();
        let at = |i: usize| [0.1 * i as f64, 0.05 * i as f64, -5.0];
        set.markers
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let elbow = match m.name.as_str() {
                    "l_hand" => set.find("l_elbow"),
                    "r_hand" => set.find("r_elbow"),
                    _ => None,
                };
                let p = match elbow {
                    Some(e) => std::array::from_fn(|k| at(e)[k] + hand[k]),
                    None => at(i),
                };
                (m.name.clone(), std::array::from_fn(|k| p[k] + shift[k]))
            })
            .collect()
    }

    #[test]
    fn joints_score_zero_when_equal_up_to_the_root_and_see_mirrored_forearms() {
        let set = MarkerSet::full12();
        let truth: JointTable = (0..4).map(|_| frame([0.0; 3], [0.3, 0.0, 0.0])).collect();
        // The whole body 2 m nearer: no error once the roots are put together.
        let moved: JointTable = (0..4)
            .map(|_| frame([0.0, 0.0, 2.0], [0.3, 0.0, 0.0]))
            .collect();
        let s = score_joints(&moved, &truth, &set, 1);
        assert_eq!((s.frames, s.limbs_compared), (3, 30));
        assert!(
            s.mpjpe_mm.abs() < 1e-9 && s.direction_p90_deg.abs() < 1e-6,
            "{s:?}"
        );
        // Both forearms mirrored in depth, 30° out of the image plane each way: two limbs of
        // ten 60° off (the 90th percentile), two markers of twelve 2 · 0.15 m off.
        let (c, d) = (
            0.3 * 30f64.to_radians().cos(),
            0.3 * 30f64.to_radians().sin(),
        );
        let truth: JointTable = (0..4).map(|_| frame([0.0; 3], [c, 0.0, d])).collect();
        let flipped: JointTable = (0..4).map(|_| frame([0.0; 3], [c, 0.0, -d])).collect();
        let s = score_joints(&flipped, &truth, &set, 0);
        assert!(
            (s.mpjpe_mm - 1000.0 * 2.0 * (2.0 * d) / 12.0).abs() < 1e-6,
            "{s:?}"
        );
        assert!(s.direction_median_deg.abs() < 1e-6, "{s:?}");
        assert!((s.direction_p90_deg - 60.0).abs() < 1e-6, "{s:?}");
    }

    #[test]
    fn a_bad_joints_row_names_the_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("joints.csv");
        std::fs::write(
            &path,
            "frame,time_s,joint,x,y,z\n0,0.0,l_hand,1,2,-3\n1,0.04,l_hand,1,NaN,-3\n",
        )
        .unwrap();
        let e = read_joints(&path).unwrap_err().to_string();
        assert!(
            e.contains("joints.csv:3") && e.contains("bad number"),
            "{e}"
        );
        std::fs::write(&path, "frame,time_s,joint,x,y,z\n0,0.0,l_hand,1,2\n").unwrap();
        let e = read_joints(&path).unwrap_err().to_string();
        assert!(e.contains("joints.csv:2") && e.contains("6 fields"), "{e}");
    }
}
