//! What the solver knows about a human body: which limb of a marker set is which (by marker
//! names), anthropometric proportions to turn pixels into metres, and the anatomical priors
//! (knee hinge, hip and shoulder ranges, torso twist) that decide depth signs.

use monocap_core::MarkerSet;
use monocap_core::glam::DVec3;

/// The anatomical role of a solver limb, read from its marker names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Shoulder → elbow; `left` is the actor's own side.
    UpperArm {
        /// Actor's left.
        left: bool,
    },
    /// Elbow → hand.
    Forearm {
        /// Actor's left.
        left: bool,
    },
    /// Hip → knee.
    Thigh {
        /// Actor's left.
        left: bool,
    },
    /// Knee → foot.
    Shank {
        /// Actor's left.
        left: bool,
    },
    /// Left shoulder ↔ right shoulder.
    ShoulderLine,
    /// Left hip ↔ right hip.
    HipLine,
    /// A hip-to-shoulder segment (upper7's limbs, or the solver's link between full12's trees).
    Torso {
        /// Toward the actor's left shoulder (`None` for a midline segment).
        left: Option<bool>,
    },
    /// Anything the names do not tell.
    Other,
}

/// Segment lengths as fractions of standing height (head top to sole), for joint centres.
///
/// Measured on the T-poses of the two CMU subjects in ../shared/data (01 and 131), averaged:
/// upper arm 0.192/0.173, forearm 0.130/0.134, thigh 0.274/0.288, shank 0.282/0.276. Each
/// limb differs by up to 10 % between the two, but the sum over the four (which sets the
/// scale) differs by 0.8 %: only the four limb kinds set the pixel-to-metre scale because they
/// are rigid. (Winter's skin-landmark table gives 0.186/0.146/0.245/0.246: shorter legs,
/// because its "thigh" starts at the greater trochanter, not the hip joint centre.)
pub const UPPER_ARM_RATIO: f64 = 0.183;
/// Elbow to wrist, fraction of height (see [`UPPER_ARM_RATIO`]).
pub const FOREARM_RATIO: f64 = 0.132;
/// Hip joint to knee, fraction of height.
pub const THIGH_RATIO: f64 = 0.281;
/// Knee to ankle, fraction of height.
pub const SHANK_RATIO: f64 = 0.279;

/// The height fraction of a limb kind that sets the scale, if it is one of the four.
pub fn height_ratio(role: Role) -> Option<f64> {
    match role {
        Role::UpperArm { .. } => Some(UPPER_ARM_RATIO),
        Role::Forearm { .. } => Some(FOREARM_RATIO),
        Role::Thigh { .. } => Some(THIGH_RATIO),
        Role::Shank { .. } => Some(SHANK_RATIO),
        _ => None,
    }
}

/// Side and body part of a marker name: `l_elbow` → (Some(true), "elbow"), `hip` → (None, "hip").
pub fn part(name: &str) -> (Option<bool>, &str) {
    if let Some(r) = name.strip_prefix("l_") {
        (Some(true), r)
    } else if let Some(r) = name.strip_prefix("r_") {
        (Some(false), r)
    } else {
        (None, name)
    }
}

/// The role of the limb from marker `parent` to marker `child`.
pub fn role(parent: &str, child: &str) -> Role {
    let (ps, p) = part(parent);
    let (cs, c) = part(child);
    let same = ps.is_some() && ps == cs;
    match (p, c) {
        ("shoulder", "elbow") if same => Role::UpperArm {
            left: ps == Some(true),
        },
        ("elbow", "hand") | ("elbow", "wrist") if same => Role::Forearm {
            left: ps == Some(true),
        },
        ("hip", "knee") if same => Role::Thigh {
            left: ps == Some(true),
        },
        ("knee", "foot") | ("knee", "ankle") if same => Role::Shank {
            left: ps == Some(true),
        },
        ("shoulder", "shoulder") if ps.is_some() && cs.is_some() && ps != cs => Role::ShoulderLine,
        ("hip", "hip") if ps.is_some() && cs.is_some() && ps != cs => Role::HipLine,
        ("hip", "shoulder") | ("shoulder", "hip") => Role::Torso {
            left: if p == "shoulder" { ps } else { cs },
        },
        _ => Role::Other,
    }
}

/// A limb of the solver: a marker set limb or a link the solver added between its trees.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverLimb {
    /// Parent marker index.
    pub parent: usize,
    /// Child marker index.
    pub child: usize,
    /// Length in init pixels.
    pub length_px: f64,
    /// What it is.
    pub role: Role,
    /// Index in the marker set's limb list, `None` for an added link.
    pub set_limb: Option<usize>,
}

/// A knee may hyperextend this far (degrees) before the prior objects: real knees lock at
/// 0–5°, and marker noise adds a few degrees.
pub const KNEE_HYPEREXTENSION_DEG: f64 = 8.0;
/// The thigh may point this far behind the torso's line (hip extension, degrees): ~20° in
/// walking, ~30° at the anatomical limit.
pub const HIP_EXTENSION_DEG: f64 = 35.0;
/// The upper arm may point this far behind the body (shoulder extension is ~60°).
pub const SHOULDER_EXTENSION_DEG: f64 = 65.0;
/// An upper arm may point this far toward the body's midline more than it points forward
/// (degrees): hanging, it lies against the side, and behind the back the humerus adducts ~20°;
/// across the chest it must be in front. Without it, the far arm of the three-quarter
/// `occlusion` walk was solved pointing through the chest on most noise seeds (MPJPE 84 → 62
/// mm over eight seeds with it; 10° cost the walk 2.6 mm, 30° the occlusion 1.6 mm).
pub const ARM_ADDUCTION_DEG: f64 = 20.0;
/// Raised more than this above horizontal (degrees), an upper arm may point toward the midline
/// without pointing forward: arms crossed or hands clapped over the head.
pub const ARM_OVERHEAD_DEG: f64 = 45.0;
/// Shoulder and hip lines may differ by this much (spine twist stays under ~45°).
pub const TORSO_TWIST_DEG: f64 = 50.0;
/// With the upper arm within this angle of straight down (up to 10° above horizontal), the
/// elbow cannot bend the hand backward: the humerus turns at most ~90° outward, which points a
/// horizontal arm's bend straight up, never behind. Raised higher, the hand may go behind the
/// head. At 50° (hanging arms only) the `arms` scene's signs were 71 % right, at 100° 78 %
/// (eight seeds; no other scene moved by more than 0.7 mm).
pub const ARM_DOWN_DEG: f64 = 100.0;
/// How far (degrees, as the bend's backward component) a lowered arm's elbow may seem to bend
/// the hand backward before the prior objects: marker noise and carrying angle.
pub const ELBOW_BACK_DEG: f64 = 10.0;
/// The trunk may lean back this far from vertical (lumbar extension is ~25°; the camera is
/// assumed roughly level, so camera y stands for vertical).
pub const TRUNK_EXTENSION_DEG: f64 = 25.0;
/// Knee bends (as |thigh − shank| of unit directions, ~2 sin(flexion / 2)) below this say
/// nothing about where the actor faces: about 12° of flexion.
pub const BEND_MIN: f64 = 0.2;
/// The hip line may turn this far from perpendicular to the knees' forward direction (pelvic
/// rotation in walking is ±5–10°, hip rotation adds some).
pub const HIP_LINE_TOL_DEG: f64 = 15.0;
/// The shoulder line may turn this far (shoulders counter-rotate against the pelvis).
pub const SHOULDER_LINE_TOL_DEG: f64 = 30.0;
/// Weight of a prior violation, per radian squared: a 20° knee hyperextension costs about as
/// much as ten frames of a wrong-sign kink, so anatomy wins over smoothness.
pub const PRIOR_WEIGHT: f64 = 1.0;

/// Limb indices by role, for evaluating the priors on a vector of limb directions. Built by
/// [`BodyIndex::new`] only: the body-frame limbs and the limits are read once there.
#[derive(Clone, Debug)]
pub struct BodyIndex {
    /// Upper arm per side (0 = left, 1 = right).
    pub upper_arm: [Option<usize>; 2],
    /// Forearm per side.
    pub forearm: [Option<usize>; 2],
    /// Thigh per side.
    pub thigh: [Option<usize>; 2],
    /// Shank per side.
    pub shank: [Option<usize>; 2],
    /// The shoulder line and its orientation factor (+1 when it runs left → right).
    shoulder_line: Option<(usize, f64)>,
    /// The hip line and its orientation factor (+1 when it runs left → right).
    hip_line: Option<(usize, f64)>,
    /// Torso segments (hip → shoulder) and which side each reaches.
    torso: Vec<(usize, Option<bool>)>,
    /// Per torso segment, +1 when it runs from its hip up to its shoulder, −1 the other way
    /// (read once from the names: the sign solve evaluates the prior for every candidate state
    /// of every frame).
    torso_up: Vec<f64>,
    /// The limbs the body frame is computed from ([`BodyIndex::frame`]).
    frame_limbs: Vec<usize>,
    /// The priors' limits with their sines and cosines.
    limits: Limits,
}

/// How far (squared, radians) an angle goes past its limit.
fn over(v: f64, limit_deg: f64) -> f64 {
    (v - limit_deg.to_radians()).max(0.0).powi(2)
}

/// Below this (in a sine or cosine) an angle is surely within its limit, whatever the rounding
/// of the arcsine, arctangent or arccosine that [`over`] would be given.
const WITHIN_MARGIN: f64 = 1e-12;

/// A prior's limit (degrees) with its sine and cosine, computed once: the sign solve evaluates
/// the priors for every candidate state of every frame, and most angles are well within their
/// limits, where the inverse trigonometric function can be skipped. The costs are the same to
/// the bit.
#[derive(Clone, Copy, Debug)]
struct Limit {
    deg: f64,
    sin: f64,
    cos: f64,
}

impl Limit {
    fn new(deg: f64) -> Limit {
        let r = deg.to_radians();
        Limit {
            deg,
            sin: r.sin(),
            cos: r.cos(),
        }
    }

    /// Whether `y.atan2(x)` may exceed the limit (one in [0°, 90°)): only left of the ray at
    /// the limit, and not below the x axis.
    fn atan2_may_pass(self, y: f64, x: f64) -> bool {
        y >= 0.0 && y * self.cos - x * self.sin >= -WITHIN_MARGIN * (x.abs() + y.abs())
    }

    /// [`over`] of `x.asin()` (x in [−1, 1]).
    fn past_asin(self, x: f64) -> f64 {
        if x < self.sin - WITHIN_MARGIN {
            0.0
        } else {
            over(x.asin(), self.deg)
        }
    }

    /// [`over`] of `y.atan2(x)`.
    fn past_atan2(self, y: f64, x: f64) -> f64 {
        if self.atan2_may_pass(y, x) {
            over(y.atan2(x), self.deg)
        } else {
            0.0
        }
    }

    /// [`over`] of `c.acos()` (c in [−1, 1]).
    fn past_acos(self, c: f64) -> f64 {
        if c > self.cos + WITHIN_MARGIN {
            0.0
        } else {
            over(c.acos(), self.deg)
        }
    }
}

/// The limits [`BodyIndex::prior_masked`] checks.
#[derive(Clone, Copy, Debug)]
struct Limits {
    knee: Limit,
    hip: Limit,
    shoulder: Limit,
    adduction: Limit,
    overhead: Limit,
    arm_down: Limit,
    elbow_back: Limit,
    trunk: Limit,
    hip_line: Limit,
    shoulder_line: Limit,
    twist: Limit,
}

impl Limits {
    fn new() -> Limits {
        Limits {
            knee: Limit::new(KNEE_HYPEREXTENSION_DEG),
            hip: Limit::new(HIP_EXTENSION_DEG),
            shoulder: Limit::new(SHOULDER_EXTENSION_DEG),
            adduction: Limit::new(ARM_ADDUCTION_DEG),
            overhead: Limit::new(ARM_OVERHEAD_DEG),
            arm_down: Limit::new(ARM_DOWN_DEG),
            elbow_back: Limit::new(ELBOW_BACK_DEG),
            trunk: Limit::new(TRUNK_EXTENSION_DEG),
            hip_line: Limit::new(HIP_LINE_TOL_DEG),
            shoulder_line: Limit::new(SHOULDER_LINE_TOL_DEG),
            twist: Limit::new(TORSO_TWIST_DEG),
        }
    }
}

impl BodyIndex {
    /// Builds the index for a list of solver limbs.
    pub fn new(limbs: &[SolverLimb], set: &MarkerSet) -> BodyIndex {
        let mut b = BodyIndex {
            upper_arm: [None; 2],
            forearm: [None; 2],
            thigh: [None; 2],
            shank: [None; 2],
            shoulder_line: None,
            hip_line: None,
            torso: Vec::new(),
            torso_up: Vec::new(),
            frame_limbs: Vec::new(),
            limits: Limits::new(),
        };
        let side = |l: bool| if l { 0 } else { 1 };
        for (i, l) in limbs.iter().enumerate() {
            match l.role {
                Role::UpperArm { left } => b.upper_arm[side(left)] = Some(i),
                Role::Forearm { left } => b.forearm[side(left)] = Some(i),
                Role::Thigh { left } => b.thigh[side(left)] = Some(i),
                Role::Shank { left } => b.shank[side(left)] = Some(i),
                Role::ShoulderLine | Role::HipLine => {
                    // +1 when the limb runs from the left marker to the right one.
                    let f = if part(&set.markers[l.parent].name).0 == Some(true) {
                        1.0
                    } else {
                        -1.0
                    };
                    if l.role == Role::ShoulderLine {
                        b.shoulder_line = Some((i, f));
                    } else {
                        b.hip_line = Some((i, f));
                    }
                }
                Role::Torso { left } => {
                    b.torso.push((i, left));
                    b.torso_up
                        .push(if part(&set.markers[l.parent].name).1 == "hip" {
                            1.0
                        } else {
                            -1.0
                        });
                }
                Role::Other => {}
            }
        }
        b.frame_limbs = b.torso.iter().map(|t| t.0).collect();
        if let Some((i, _)) = b.hip_line.or(b.shoulder_line) {
            b.frame_limbs.push(i);
        }
        b
    }

    /// The actor's left and up directions from the limb directions, if the set tells them.
    pub fn frame(&self, dirs: &[DVec3]) -> Option<Frame> {
        let torso_dir = |k: usize| dirs[self.torso[k].0] * self.torso_up[k];
        let left = if let Some((i, f)) = self.hip_line {
            -dirs[i] * f
        } else if let Some((i, f)) = self.shoulder_line {
            -dirs[i] * f
        } else {
            let l = self.torso.iter().position(|t| t.1 == Some(true))?;
            let r = self.torso.iter().position(|t| t.1 == Some(false))?;
            torso_dir(l) - torso_dir(r)
        };
        let up = if self.torso.is_empty() {
            return None;
        } else {
            (0..self.torso.len()).map(torso_dir).sum::<DVec3>()
        };
        let left = left.normalize_or_zero();
        let up = (up - left * up.dot(left)).normalize_or_zero();
        if left == DVec3::ZERO || up == DVec3::ZERO {
            return None;
        }
        Some(Frame {
            left,
            up,
            forward: left.cross(up),
        })
    }

    /// The total prior cost of one frame's limb directions (unit vectors per solver limb).
    pub fn prior(&self, dirs: &[DVec3]) -> f64 {
        self.prior_masked(dirs, &vec![true; dirs.len()])
    }

    /// The prior cost counting only the terms whose limbs are all `active` (limbs whose sign
    /// is not decided yet must not pull on the others).
    pub fn prior_masked(&self, dirs: &[DVec3], active: &[bool]) -> f64 {
        if !self.frame_limbs.iter().all(|&i| active[i]) {
            return 0.0;
        }
        let Some(fr) = self.frame(dirs) else {
            return 0.0;
        };
        self.prior_in(dirs, active, &fr)
    }

    /// The limbs the body frame is computed from: while their directions stay, so does the
    /// frame, and a caller trying other signs for other limbs can compute it once.
    pub fn frame_limbs(&self) -> &[usize] {
        &self.frame_limbs
    }

    /// [`BodyIndex::prior_masked`] in the body frame `fr` (the [`BodyIndex::frame`] of
    /// `dirs`), for a caller that has checked that the frame limbs are active.
    pub(crate) fn prior_in(&self, dirs: &[DVec3], active: &[bool], fr: &Frame) -> f64 {
        let on = |i: Option<usize>| i.filter(|&i| active[i]);
        let lim = &self.limits;
        let mut cost = 0.0;
        for s in 0..2 {
            if let (Some(t), Some(k)) = (on(self.thigh[s]), on(self.shank[s])) {
                let (t, k) = (dirs[t], dirs[k]);
                // Signed knee flexion in the sagittal plane: positive when the foot goes back.
                let (y, x) = (t.cross(k).dot(fr.left), t.dot(k));
                if lim.knee.atan2_may_pass(-y, x) {
                    cost += over(-y.atan2(x), KNEE_HYPEREXTENSION_DEG);
                }
            }
            if let Some(t) = on(self.thigh[s]) {
                let t = dirs[t];
                // Hip extension: 0 hanging down, positive when the thigh points back.
                cost += lim.hip.past_atan2(-t.dot(fr.forward), -t.dot(fr.up));
            }
            if let Some(u) = on(self.upper_arm[s]) {
                let u = dirs[u];
                cost += 0.5
                    * lim
                        .shoulder
                        .past_asin((-u.dot(fr.forward)).clamp(-1.0, 1.0));
                // Toward the midline only in front of the body: the arm cannot pass through it.
                // Raised high, it may cross over the head. (The forward part is never negative,
                // so a limb that does not lean inward past the limit is within it.)
                if u.dot(fr.up) < lim.overhead.sin {
                    let medial = if s == 0 { -fr.left } else { fr.left };
                    let x = u.dot(medial).clamp(-1.0, 1.0);
                    if x >= lim.adduction.sin - WITHIN_MARGIN {
                        let inward = x.asin();
                        let ahead = u.dot(fr.forward).clamp(0.0, 1.0).asin();
                        cost += 0.5 * over(inward - ahead, ARM_ADDUCTION_DEG);
                    }
                }
                if let Some(f) = on(self.forearm[s]) {
                    let f = dirs[f];
                    if (-u.dot(fr.up)) > lim.arm_down.cos {
                        let perp = f - u * f.dot(u);
                        cost += 0.5
                            * lim
                                .elbow_back
                                .past_asin((-perp.dot(fr.forward)).clamp(-1.0, 1.0));
                    }
                }
            }
        }
        // The trunk bends forward far more than back: with the camera about level, lean is the
        // torso's tilt toward the horizontal forward direction.
        let fwd_h = fr.left.cross(DVec3::Y);
        if fwd_h.length() > 0.3 {
            let f = fwd_h.normalize();
            cost += lim.trunk.past_atan2(-fr.up.dot(f), fr.up.dot(DVec3::Y));
        }
        // The legs' bends say where the actor faces, whatever the hip line says: a bent knee
        // points forward. The hip and shoulder lines stay near-perpendicular to that.
        let mut bend = DVec3::ZERO;
        for s in 0..2 {
            if let (Some(t), Some(k)) = (on(self.thigh[s]), on(self.shank[s])) {
                let d = dirs[t] - dirs[k];
                bend += d - fr.up * d.dot(fr.up);
            }
        }
        if bend.length() > BEND_MIN {
            let f = bend.normalize();
            for (line, tol) in [
                (self.hip_line, lim.hip_line),
                (self.shoulder_line, lim.shoulder_line),
            ] {
                if let Some((i, _)) = line.filter(|l| active[l.0]) {
                    cost += tol.past_asin(dirs[i].dot(f).abs().clamp(0.0, 1.0));
                }
            }
        }
        if let (Some((s, fs)), Some((h, fh))) = (self.shoulder_line, self.hip_line)
            && active[s]
            && active[h]
        {
            let c = (dirs[s] * fs).dot(dirs[h] * fh).clamp(-1.0, 1.0);
            cost += lim.twist.past_acos(c);
        }
        PRIOR_WEIGHT * cost
    }
}

/// The actor's body axes in the camera frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Toward the actor's left.
    pub left: DVec3,
    /// Up the torso.
    pub up: DVec3,
    /// Where the actor faces.
    pub forward: DVec3,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_skipped_limit_check_costs_what_the_full_one_does() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let limits = [0.0, 8.0, 10.0, 20.0, 25.0, 35.0, 50.0, 65.0, 89.0];
        for _ in 0..200_000 {
            let l = Limit::new(limits[rng.random_range(0..limits.len())]);
            let (y, x): (f64, f64) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            assert_eq!(
                l.past_atan2(y, x).to_bits(),
                over(y.atan2(x), l.deg).to_bits(),
                "atan2({y}, {x}) at {}°",
                l.deg
            );
            let c: f64 = rng.random_range(-1.0..=1.0);
            assert_eq!(l.past_asin(c).to_bits(), over(c.asin(), l.deg).to_bits());
            assert_eq!(l.past_acos(c).to_bits(), over(c.acos(), l.deg).to_bits());
        }
        // On the limits themselves, a few units in the last place either side, and the axes.
        let near = |v: f64| {
            let (mut lo, mut hi) = (v, v);
            let mut out = vec![v];
            for _ in 0..4 {
                lo = lo.next_down();
                hi = hi.next_up();
                out.extend([lo, hi]);
            }
            out
        };
        for deg in limits {
            let l = Limit::new(deg);
            let mut rays = vec![
                (0.0, -1.0),
                (-0.0, -1.0),
                (0.0, 1.0),
                (1.0, 0.0),
                (-0.0, 0.0),
            ];
            for y in near(l.sin) {
                rays.extend(near(l.cos).into_iter().map(|x| (y, x)));
            }
            for (y, x) in rays {
                assert_eq!(
                    l.past_atan2(y, x).to_bits(),
                    over(y.atan2(x), deg).to_bits()
                );
            }
            for c in [near(l.sin), near(l.cos), vec![-1.0, 1.0, 0.0, -0.0]].concat() {
                let c = c.clamp(-1.0, 1.0);
                assert_eq!(l.past_asin(c).to_bits(), over(c.asin(), deg).to_bits());
                assert_eq!(l.past_acos(c).to_bits(), over(c.acos(), deg).to_bits());
            }
        }
    }

    #[test]
    fn a_knee_bent_backward_past_its_limit_costs_and_one_bent_forward_does_not() {
        // A left leg under a torso facing the camera (+z): the hip line runs left to right
        // along −x, so the actor's left is +x and forward +z.
        let set = MarkerSet::full12();
        let m = |n: &str| set.find(n).unwrap();
        let limb = |parent: &str, child: &str| SolverLimb {
            parent: m(parent),
            child: m(child),
            length_px: 50.0,
            role: role(parent, child),
            set_limb: None,
        };
        let limbs = [
            limb("l_hip", "l_knee"),
            limb("l_knee", "l_foot"),
            limb("l_hip", "r_hip"),
            limb("l_hip", "l_shoulder"),
        ];
        let index = BodyIndex::new(&limbs, &set);
        // The shank turned from straight down by `deg`, its foot going back (−z) for a bend.
        let cost = |deg: f64| {
            let (s, c) = f64::to_radians(deg).sin_cos();
            let dirs = [-DVec3::Y, DVec3::new(0.0, -c, -s), -DVec3::X, DVec3::Y];
            index.prior(&dirs)
        };
        assert_eq!(cost(20.0), 0.0);
        assert_eq!(cost(-5.0), 0.0);
        let past = (20.0 - KNEE_HYPEREXTENSION_DEG).to_radians().powi(2);
        assert!(
            (cost(-20.0) - PRIOR_WEIGHT * past).abs() < 1e-12,
            "{}",
            cost(-20.0)
        );
    }

    #[test]
    fn roles_from_names() {
        assert_eq!(role("l_shoulder", "l_elbow"), Role::UpperArm { left: true });
        assert_eq!(role("r_knee", "r_foot"), Role::Shank { left: false });
        assert_eq!(role("l_hip", "r_hip"), Role::HipLine);
        assert_eq!(role("hip", "r_shoulder"), Role::Torso { left: Some(false) });
        assert_eq!(role("l_elbow", "r_hand"), Role::Other);
    }
}
