//! The ground-contact prior: a foot that stands still in the image while it is the lowest
//! foot is on the floor, and the floor is one plane for the whole take.
//!
//! Which way a thigh points (toward or away from the camera) moves its foot along the foot's
//! ray, and so up or down in the camera frame: at 3.5 m with the foot 0.8 m under the camera,
//! a wrong thigh sign lifts the foot ~6–10 cm. Foreshortening and smoothness cannot tell the
//! two apart when a limb stops near the image plane (a walk ending in a stride), but the floor
//! can: the other stance frames of the take say where it is. The floor is fitted to the
//! previous pass's reconstruction (robustly, so the wrong frames do not drag it), and the sign
//! solve pays for every standing foot away from it.

use monocap_core::glam::DVec3;

/// A foot standing still moves less than this (m/s) over a ±2-frame window: a stance ankle
/// rolls at a few cm/s, a swinging foot moves at metres per second.
pub const STANCE_SPEED_M_S: f64 = 0.25;
/// A still foot counts as standing only when it is within this (m) of the lowest foot's height:
/// a foot held up (a hop) can also be still for a moment.
pub const LOWEST_FOOT_TOL_M: f64 = 0.08;
/// A foot still for a stand's length ([`STAND_MIN_S`]) stands within this (m) of the lowest
/// foot. The heights come from the previous pass, which may have the stance mirrored: the
/// `occlusion` walk's closing stride seen from a yaw of −50° (`examples/views`) was
/// solved with both thighs flipped and the root 35 cm far, which put one foot 10 cm above the
/// other, so that foot no longer stood and its floor cost, the one cue against the mirror, was
/// gone (MPJPE 134 → 52 mm with it). A foot held up in a one-leg stand is 20 cm or more above
/// the floor; in the rendered scenes no foot still for that long is ever more than 2 cm above
/// the other. At 15 cm the tracked `walk2` counted a foot solved 12–15 cm up and measured
/// 24.1 → 24.7 mm; at 12 cm nothing changed there (BENCHMARKS.md, seventeenth sitting).
pub const STAND_FOOT_TOL_M: f64 = 0.12;
/// Spread of a standing foot marker's height about the floor (m): the ankle marker rises a
/// little at heel-off, and the root depth errs by 1–2 %.
pub const FLOOR_SIGMA_M: f64 = 0.03;
/// Heights within this (m) of the floor cost nothing: the fitted floor and the root depth err
/// by a centimetre or two, which must not choose between two nearly level solutions, while a
/// wrong thigh sign lifts the foot 5 cm or more.
pub const FLOOR_DEAD_ZONE_M: f64 = 0.01;
/// A standing foot's cost stops growing at this many sigmas (the contact guess may be wrong).
pub const FLOOR_CAP_SIGMAS: f64 = 3.0;
/// Weight of one standing foot-frame at one sigma, in the sign solve's cost units (a
/// wrong-sign kink costs ~0.01–0.03).
pub const FLOOR_WEIGHT: f64 = 0.02;
/// Every foot higher than this (m) above the floor: the actor is in the air. Standing ankle
/// markers spread ~3 cm about the floor, and a wrong thigh sign lifts a foot 6–10 cm, so a
/// mis-signed stance foot under a swinging one must not pass (the hop's flights rise 15–30 cm;
/// 6 cm measured the same there: 37.3 mm against 37.8).
pub const FLIGHT_HEIGHT_M: f64 = 0.10;
/// A flight lasts at least this long (s; at least 3 frames): a jump's flight is 0.2 s or more,
/// while a foot fitted a few centimetres high for a frame or two is not one (walk2 had such
/// blips).
pub const FLIGHT_MIN_S: f64 = 0.12;
/// Fewest standing foot-frames for a floor fit.
const MIN_CONTACTS: usize = 8;
/// A stance shorter than this many frames is not used for the fit (at 25 fps a walking stance
/// lasts ~15 frames; one or two still frames are more likely a turning point of a swing).
const MIN_STANCE_FRAMES: usize = 3;

/// One foot: its marker, the solver limbs from the root down to it, and per frame whether it
/// stands on the floor.
#[derive(Clone, Debug)]
pub struct Foot {
    /// The foot's marker.
    pub marker: usize,
    /// Solver limbs from the root to the foot, root first.
    pub chain: Vec<usize>,
    /// Per frame: standing (still and lowest).
    pub contact: Vec<bool>,
}

/// The floor in the camera frame: height `y = a + b z + c x`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Floor {
    /// Height at the camera (m).
    pub a: f64,
    /// Slope with depth (the camera's pitch).
    pub b: f64,
    /// Slope sideways (the camera's roll).
    pub c: f64,
}

impl Floor {
    /// How far (m) point `p` is above the floor.
    pub fn height(&self, p: DVec3) -> f64 {
        p.y - (self.a + self.b * p.z + self.c * p.x)
    }

    /// The prior's cost of a standing foot at `p`.
    pub fn cost(&self, p: DVec3) -> f64 {
        let r = ((self.height(p).abs() - FLOOR_DEAD_ZONE_M).max(0.0) / FLOOR_SIGMA_M)
            .min(FLOOR_CAP_SIGMAS);
        FLOOR_WEIGHT * r * r
    }
}

/// Marks the frames where each foot stands: still in the image (angular speed times its depth
/// `depth[t][m]`, from the unit-depth `rays`) and no higher than the lowest foot by more than
/// [`LOWEST_FOOT_TOL_M`] (each foot's height at its own depth: feet half a metre apart in
/// depth differ by ~10 cm at the root's), or by more than [`STAND_FOOT_TOL_M`] when it is still
/// for a stand's length ([`STAND_MIN_S`]). `measured[t][m]` says whether a marker was seen.
pub fn mark_contacts(
    feet: &mut [Foot],
    rays: &[Vec<DVec3>],
    depth: &[Vec<f64>],
    measured: &[Vec<bool>],
    fps: f64,
) {
    let n = rays.len();
    let long = (STAND_MIN_S * fps).round().max(1.0) as usize;
    // Per foot per frame: still, and still within a run of at least `long` frames.
    let still: Vec<(Vec<bool>, Vec<bool>)> = feet
        .iter()
        .map(|f| {
            let s: Vec<bool> = (0..n)
                .map(|t| {
                    image_speed(rays, depth, measured, f.marker, t, fps)
                        .is_some_and(|v| v <= STANCE_SPEED_M_S)
                })
                .collect();
            let mut in_long = vec![false; n];
            let mut t = 0;
            while t < n {
                let start = t;
                while t < n && s[t] {
                    t += 1;
                }
                if t - start >= long {
                    in_long[start..t].fill(true);
                }
                t += 1;
            }
            (s, in_long)
        })
        .collect();
    for t in 0..n {
        let lowest = feet
            .iter()
            .filter(|f| measured[t][f.marker])
            .map(|f| rays[t][f.marker].y * depth[t][f.marker])
            .fold(f64::INFINITY, f64::min);
        for (f, (s, in_long)) in feet.iter_mut().zip(&still) {
            let above = rays[t][f.marker].y * depth[t][f.marker] - lowest;
            f.contact[t] =
                (s[t] && above <= LOWEST_FOOT_TOL_M) || (in_long[t] && above <= STAND_FOOT_TOL_M);
        }
    }
}

/// How fast (m/s) marker `m` moves across the image around frame `t`: over a ±2-frame window,
/// at its depth `depth[t][m]`. `None` where the window has an unmeasured frame or only one.
fn image_speed(
    rays: &[Vec<DVec3>],
    depth: &[Vec<f64>],
    measured: &[Vec<bool>],
    m: usize,
    t: usize,
    fps: f64,
) -> Option<f64> {
    let n = rays.len();
    let (lo, hi) = (t.saturating_sub(2), (t + 2).min(n.saturating_sub(1)));
    (hi > lo && (lo..=hi).all(|k| measured[k][m])).then(|| {
        (rays[hi][m] - rays[lo][m]).truncate().length() * depth[t][m] * fps / (hi - lo) as f64
    })
}

/// A stand lasts at least this long (s): both feet and the root still for a moment also happen
/// in a walk's double support and a hop's crouch, which last 0.1–0.2 s.
pub const STAND_MIN_S: f64 = 0.3;

/// Per frame: the actor stands — the `root` marker and every foot still in the image (each
/// slower than [`STANCE_SPEED_M_S`] at its depth, as [`mark_contacts`] measures it) for at
/// least [`STAND_MIN_S`], outside the `excluded` frames. All false without feet: a still root
/// alone may be walking straight at the camera.
pub fn standing(
    feet: &[Foot],
    root: usize,
    rays: &[Vec<DVec3>],
    depth: &[Vec<f64>],
    measured: &[Vec<bool>],
    excluded: &[bool],
    fps: f64,
) -> Vec<bool> {
    let n = rays.len();
    let slow = |m: usize, t: usize| {
        image_speed(rays, depth, measured, m, t, fps).is_some_and(|v| v <= STANCE_SPEED_M_S)
    };
    let mut out: Vec<bool> = (0..n)
        .map(|t| {
            !feet.is_empty()
                && !excluded[t]
                && slow(root, t)
                && feet.iter().all(|f| slow(f.marker, t))
        })
        .collect();
    let min_len = (STAND_MIN_S * fps).round().max(1.0) as usize;
    let mut t = 0;
    while t < n {
        if !out[t] {
            t += 1;
            continue;
        }
        let start = t;
        while t < n && out[t] {
            t += 1;
        }
        if t - start < min_len {
            out[start..t].fill(false);
        }
    }
    out
}

/// Per frame of `n`: the feet take steps around it — within `window` frames each of two feet
/// stood while the other did not (a two-footed jump lands both together, so it does not count).
/// All false unless there are exactly two feet (a marker set without foot markers has none).
pub fn stepping(feet: &[Foot], window: usize, n: usize) -> Vec<bool> {
    let [a, b] = feet else {
        return vec![false; n];
    };
    let (a, b) = (&a.contact, &b.contact);
    let n = n.min(a.len()).min(b.len());
    (0..n)
        .map(|t| {
            let (lo, hi) = (
                t.saturating_sub(window),
                (t + window).min(n.saturating_sub(1)),
            );
            (lo..=hi).any(|k| a[k] && !b[k]) && (lo..=hi).any(|k| b[k] && !a[k])
        })
        .collect()
}

/// Per frame: the actor is in the air, every foot of `feet` more than [`FLIGHT_HEIGHT_M`] above
/// `floor` in the reconstruction `joints` (markers by index), for [`FLIGHT_MIN_S`] or longer at
/// `fps`. All false unless there are two feet or more (one foot swinging is not a flight).
pub fn flights(feet: &[Foot], floor: &Floor, joints: &[Vec<DVec3>], fps: f64) -> Vec<bool> {
    let n = joints.len();
    let min_frames = ((FLIGHT_MIN_S * fps).round() as usize).max(3);
    let up: Vec<bool> = joints
        .iter()
        .map(|f| {
            feet.len() >= 2
                && feet.iter().all(|ft| {
                    f.get(ft.marker)
                        .is_some_and(|p| floor.height(*p) > FLIGHT_HEIGHT_M)
                })
        })
        .collect();
    let mut out = vec![false; n];
    let mut t = 0;
    while t < n {
        let end = (t..n).find(|&k| !up[k]).unwrap_or(n);
        if end - t >= min_frames {
            out[t..end].fill(true);
        }
        t = end.max(t + 1);
    }
    out
}

/// Fits the floor to the standing feet of a reconstruction (`joints[t][m]`): least squares with
/// the slopes held near level (a ridge term), then twice more without the points farther than
/// three robust sigmas (or 2 cm) from the median residual. Only the frames where foot `k`'s
/// chain was seen (`seen[k][t]`: the root and every marker down to the foot measured) count,
/// unless they are too few, when every standing frame does. `None` with too few standing
/// frames.
///
/// A stance placed through a hidden marker rests on the tracker's guess: on the tracked
/// occlusion walk two of its eight stances were placed 23 and 80 cm near, the fit tilted to
/// take them, and the left foot, seen throughout, ended 76 mm off (BENCHMARKS.md, sixteenth
/// sitting).
pub fn fit_floor(feet: &[Foot], joints: &[Vec<DVec3>], seen: &[Vec<bool>]) -> Option<Floor> {
    fit_stances(feet, joints, |k, t| seen[k][t]).or_else(|| fit_stances(feet, joints, |_, _| true))
}

/// [`fit_floor`] on the standing frames where `usable(foot, frame)`.
fn fit_stances(
    feet: &[Foot],
    joints: &[Vec<DVec3>],
    usable: impl Fn(usize, usize) -> bool,
) -> Option<Floor> {
    // One point per stance (a run of standing frames of one foot, at its mean position): a
    // long stand, such as the init pose, must not outvote the steps that show the floor's
    // slope, and its frames are not independent anyway.
    let mut pts: Vec<DVec3> = Vec::new();
    let mut frames = 0;
    for (k, f) in feet.iter().enumerate() {
        let stands = |t: usize| f.contact[t] && usable(k, t);
        let mut t = 0;
        while t < f.contact.len() {
            if !stands(t) {
                t += 1;
                continue;
            }
            let start = t;
            while t < f.contact.len() && stands(t) {
                t += 1;
            }
            if t - start >= MIN_STANCE_FRAMES {
                let sum: DVec3 = (start..t).map(|k| joints[k][f.marker]).sum();
                pts.push(sum / (t - start) as f64);
                frames += t - start;
            }
        }
    }
    if frames < MIN_CONTACTS || pts.is_empty() {
        return None;
    }
    let mut keep = vec![true; pts.len()];
    let mut floor = None;
    for _ in 0..3 {
        // Normal equations of y = a + b (z − z̄) + c (x − x̄) with a ridge on b and c.
        let used: Vec<DVec3> = pts
            .iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(p, _)| *p)
            .collect();
        if used.is_empty() {
            break;
        }
        let m = used.len() as f64;
        let zm = used.iter().map(|p| p.z).sum::<f64>() / m;
        let xm = used.iter().map(|p| p.x).sum::<f64>() / m;
        let ym = used.iter().map(|p| p.y).sum::<f64>() / m;
        let ridge = 0.05 * m; // as if every point also said "level" over ±0.22 m
        let (mut szz, mut sxx, mut szx, mut szy, mut sxy) = (ridge, ridge, 0.0, 0.0, 0.0);
        for p in &used {
            let (dz, dx, dy) = (p.z - zm, p.x - xm, p.y - ym);
            szz += dz * dz;
            sxx += dx * dx;
            szx += dz * dx;
            szy += dz * dy;
            sxy += dx * dy;
        }
        let det = szz * sxx - szx * szx;
        let (b, c) = if det.abs() > 1e-12 {
            ((szy * sxx - sxy * szx) / det, (sxy * szz - szy * szx) / det)
        } else {
            (0.0, 0.0)
        };
        let fl = Floor {
            a: ym - b * zm - c * xm,
            b,
            c,
        };
        // Outliers are judged around the median residual, not around the fit: lifted feet
        // drag a least-squares fit toward themselves, and would mask each other otherwise.
        let mut res: Vec<f64> = used.iter().map(|p| fl.height(*p)).collect();
        res.sort_by(f64::total_cmp);
        let med = res[res.len() / 2];
        let mut dev: Vec<f64> = res.iter().map(|r| (r - med).abs()).collect();
        dev.sort_by(f64::total_cmp);
        let limit = (3.0 * 1.4826 * dev[dev.len() / 2]).max(0.02);
        for (k, p) in keep.iter_mut().zip(&pts) {
            *k = (fl.height(*p) - med).abs() <= limit;
        }
        floor = Some(fl);
    }
    floor
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feet numbered as their markers, standing where `contact` says (no chains: the fit does
    /// not read them).
    fn feet_standing(contact: impl IntoIterator<Item = Vec<bool>>) -> Vec<Foot> {
        contact
            .into_iter()
            .enumerate()
            .map(|(marker, contact)| Foot {
                marker,
                chain: vec![],
                contact,
            })
            .collect()
    }

    #[test]
    fn floor_fit_counts_stances_ignores_lifted_ones_and_finds_the_pitch() {
        // A floor tilted by the camera's pitch. Two feet: a 100-frame init stand at 3 m that
        // the reconstruction put 6 cm high, then a walk away from the camera, each stance 6
        // frames at its own spot, every fourth stance lifted 10 cm (a wrong sign), 3 mm of
        // noise on every frame.
        let truth = Floor {
            a: -1.2,
            b: 0.1,
            c: 0.0,
        };
        let init = 100;
        let n = init + 12 * 16;
        let mut joints = vec![vec![DVec3::ZERO; 2]; n];
        let mut contact = [vec![false; n], vec![false; n]];
        let mut lifted = Vec::new();
        for t in 0..n {
            for (foot, c) in contact.iter_mut().enumerate() {
                let x = if foot == 0 { 0.1 } else { -0.1 };
                // Stance k of this foot: frames init + 12k + 6·foot, 6 long; between, it swings.
                let (z, lift, stands) = if t < init {
                    (-3.0, 0.06, true)
                } else {
                    let k = (t - init) / 12;
                    let phase = (t - init) % 12;
                    let start = 6 * foot;
                    let stands = (start..start + 6).contains(&phase);
                    let lift = if k % 4 == 1 { 0.10 } else { 0.0 };
                    if stands && lift > 0.0 {
                        lifted.push(t);
                    }
                    (
                        -3.0 - 0.25 * k as f64,
                        if stands { lift } else { 0.15 },
                        stands,
                    )
                };
                let y = truth.a + truth.b * z + lift + 0.003 * ((t * 7 + foot) as f64).sin();
                joints[t][foot] = DVec3::new(x, y, z);
                c[t] = stands;
            }
        }
        let feet = feet_standing(contact);
        let all_seen = vec![vec![true; n]; 2];
        let f = fit_floor(&feet, &joints, &all_seen).expect("enough contacts");
        // Per frame, the init stand's 200 foot-frames would outvote the 190 of the steps and
        // put the floor near its height; per stance it is two points among 34, and the steps
        // set the floor (the pitch shrunk ~5 % by the ridge).
        assert!((f.b - truth.b).abs() < 0.01, "{f:?}");
        for t in init..n {
            for foot in 0..2 {
                if !lifted.contains(&t) && feet[foot].contact[t] {
                    assert!(f.height(joints[t][foot]).abs() < 0.015, "t{t} {f:?}");
                }
            }
        }
        assert!((f.height(joints[10][0]) - 0.06).abs() < 0.015, "{f:?}");
        // Too few standing frames, or only stances of one or two frames: no floor.
        let few = feet_standing((0..2).map(|_| (0..n).map(|t| t % 3 == 0).collect()));
        assert!(fit_floor(&few, &joints, &all_seen).is_none());
    }

    #[test]
    fn stances_placed_through_hidden_markers_do_not_tilt_the_floor() {
        // A level floor at −0.8 m; eight stances of 6 frames, walking from 8.4 m to 6.6 m. The
        // two nearest were placed through a hidden marker 4 and 6 cm high: among so few
        // points they tilt an unmasked fit, which the robust pass cannot tell from a slope.
        let (n, per) = (48, 6);
        let mut joints = vec![vec![DVec3::ZERO; 2]; n];
        let mut contact = [vec![false; n], vec![false; n]];
        let mut seen = vec![vec![true; n]; 2];
        for s in 0..8 {
            let foot = s % 2;
            let z = -8.4 + 0.25 * s as f64;
            let lift = match s {
                6 => 0.04,
                7 => 0.06,
                _ => 0.0,
            };
            for t in s * per..(s + 1) * per {
                joints[t][foot] = DVec3::new(0.1 - 0.2 * foot as f64, -0.8 + lift, z);
                contact[foot][t] = true;
                seen[foot][t] = lift == 0.0;
            }
        }
        let feet = feet_standing(contact);
        let at_near_end = |f: &Floor| f.a + f.b * -6.6;
        let masked = fit_floor(&feet, &joints, &seen).expect("six seen stances");
        assert!((at_near_end(&masked) + 0.8).abs() < 0.003, "{masked:?}");
        let all = vec![vec![true; n]; 2];
        let unmasked = fit_floor(&feet, &joints, &all).expect("eight stances");
        assert!((at_near_end(&unmasked) + 0.8).abs() > 0.01, "{unmasked:?}");
        // Nothing seen: every stance counts, as if all were.
        let none = vec![vec![false; n]; 2];
        assert_eq!(fit_floor(&feet, &joints, &none), Some(unmasked));
    }

    #[test]
    fn a_stand_needs_the_root_and_both_feet_still_for_long_enough() {
        // 4 m away at 25 fps: a still init (excluded), single support with the root moving,
        // a 0.2 s stop, single support on the other foot, then a stand to the end.
        let (n, fps, depth) = (60, 25.0, 4.0);
        let moving = |m: usize, t: usize| match m {
            0 => (10..30).contains(&t) || (35..45).contains(&t),
            1 => (35..45).contains(&t),
            _ => (10..30).contains(&t),
        };
        let speed = [1.2, 2.4, 2.4];
        let mut rays = vec![vec![DVec3::new(0.0, 0.0, -1.0); 3]; n];
        for t in 1..n {
            for m in 0..3 {
                let step = if moving(m, t - 1) {
                    speed[m] / fps
                } else {
                    0.0
                };
                rays[t][m] = rays[t - 1][m] + DVec3::new(step / depth, 0.0, 0.0);
            }
        }
        let depths = vec![vec![depth; 3]; n];
        let measured = vec![vec![true; 3]; n];
        let excluded: Vec<bool> = (0..n).map(|t| t < 10).collect();
        let feet: Vec<Foot> = (1..3)
            .map(|marker| Foot {
                marker,
                chain: Vec::new(),
                contact: vec![false; n],
            })
            .collect();
        let stand = standing(&feet, 0, &rays, &depths, &measured, &excluded, fps);
        // The ±2-frame window sees the last step until frame 46; the stop is still for two
        // frames only (32, 33), under STAND_MIN_S.
        let expect: Vec<bool> = (0..n).map(|t| t >= 47).collect();
        assert_eq!(stand, expect);
        // A foot unseen in frame 49 breaks the stand where its window reaches (47–51), which
        // leaves eight frames; in frame 50, seven, too few. No feet, no stand.
        let mut gap = measured.clone();
        gap[49][2] = false;
        let cut = standing(&feet, 0, &rays, &depths, &gap, &excluded, fps);
        assert_eq!(cut, (0..n).map(|t| t >= 52).collect::<Vec<_>>());
        gap[49][2] = true;
        gap[50][2] = false;
        let cut = standing(&feet, 0, &rays, &depths, &gap, &excluded, fps);
        assert!(!cut.contains(&true));
        assert!(!standing(&[], 0, &rays, &depths, &measured, &excluded, fps).contains(&true));
    }

    #[test]
    fn flights_need_both_feet_up_for_three_frames() {
        let floor = Floor {
            a: -1.0,
            b: 0.0,
            c: 0.0,
        };
        let feet: Vec<Foot> = (0..2)
            .map(|m| Foot {
                marker: m,
                chain: Vec::new(),
                contact: vec![false; 12],
            })
            .collect();
        // Foot 0 up in frames 2..=7; foot 1 up in 3..=6 and alone in frame 9; both up in 10
        // only (too short) and from 12 to the end (a flight running off the take).
        let up0 = |t: usize| (2..=7).contains(&t) || t == 10 || t >= 12;
        let up1 = |t: usize| (3..=6).contains(&t) || t == 9 || t == 10 || t >= 12;
        let joints: Vec<Vec<DVec3>> = (0..16)
            .map(|t| {
                let y = |up: bool| if up { -0.85 } else { -0.98 };
                vec![
                    DVec3::new(0.0, y(up0(t)), -4.0),
                    DVec3::new(0.2, y(up1(t)), -4.0),
                ]
            })
            .collect();
        let air = flights(&feet, &floor, &joints, 25.0);
        let expect: Vec<bool> = (0..16).map(|t| (3..=6).contains(&t) || t >= 12).collect();
        assert_eq!(air, expect);
        // One foot is never a flight (it swings), and no feet neither.
        assert!(
            flights(&feet[..1], &floor, &joints, 25.0)
                .iter()
                .all(|a| !a)
        );
        assert!(flights(&[], &floor, &joints, 25.0).iter().all(|a| !a));
        // At 100 fps four frames are too short (0.12 s is 12 there).
        assert!(flights(&feet, &floor, &joints, 100.0).iter().all(|a| !a));
    }

    #[test]
    fn a_still_lowest_foot_stands_and_a_swinging_or_raised_one_does_not() {
        // Foot 0 stands still low; foot 1 swings fast as low as foot 0 for 10 frames (only
        // its speed can rule it out), then is held up still.
        let n = 20;
        let rays: Vec<Vec<DVec3>> = (0..n)
            .map(|t| {
                let (swing, y) = if t < 10 {
                    (0.02 * t as f64, -0.25)
                } else {
                    (0.2, -0.20)
                };
                vec![
                    DVec3::new(0.0, -0.25, -1.0),
                    DVec3::new(0.1 + swing, y, -1.0),
                ]
            })
            .collect();
        let depth = vec![vec![3.5; 2]; n];
        let measured = vec![vec![true; 2]; n];
        let mut feet = vec![
            Foot {
                marker: 0,
                chain: vec![],
                contact: vec![false; n],
            },
            Foot {
                marker: 1,
                chain: vec![],
                contact: vec![false; n],
            },
        ];
        mark_contacts(&mut feet, &rays, &depth, &measured, 25.0);
        assert!(feet[0].contact.iter().all(|c| *c));
        // Swinging at 0.02 × 3.5 × 25 = 1.75 m/s, then still but 17.5 cm above the lowest.
        assert!(feet[1].contact.iter().all(|c| !*c));
        // Held 10 cm up (a mirrored stride's foot) after a swing: still for 3 frames it is
        // raised, still for 8 (0.32 s, a stand's length) it stands. The speed's ±2-frame window
        // reaches into the swing for the first two still frames.
        for (from, stands) in [(15, false), (10, true)] {
            let mut rays = rays.clone();
            for (t, r) in rays.iter_mut().enumerate() {
                let x = if t < from { 0.02 * t as f64 } else { 0.3 };
                r[1] = DVec3::new(x, -0.25 + 0.1 / 3.5, -1.0);
            }
            mark_contacts(&mut feet, &rays, &depth, &measured, 25.0);
            let c = &feet[1].contact;
            assert!(c[from + 2..].iter().all(|&c| c == stands), "{from}: {c:?}");
            assert!(c[..from].iter().all(|&c| !c), "{from}: {c:?}");
        }
    }
}
