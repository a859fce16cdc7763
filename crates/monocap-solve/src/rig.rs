//! The take's skeleton (CMU joint names, so monocap-core's `cmu` rig map places the markers on
//! it) and its local rotations from the reconstructed marker positions.

use crate::SolveError;
use crate::body;
use monocap_core::glam::{DMat3, DQuat, DVec3};
use monocap_core::rotation::make_hemisphere_consistent;
use monocap_core::{Channel, Joint, MarkerSet, Motion, Pose, Skeleton};

/// Nominal proportions (fractions of height) for parts the markers do not measure: hip joint
/// width when there are no hip markers, neck and head above the shoulders, hand and foot.
const NOMINAL_HIP_WIDTH: f64 = 0.11;
const NOMINAL_NECK: f64 = 0.06;
const NOMINAL_HEAD: f64 = 0.12;
const NOMINAL_HAND: f64 = 0.09;
const NOMINAL_FOOT: f64 = 0.12;

/// Marker indices the skeleton needs.
struct Sites {
    l_sh: usize,
    r_sh: usize,
    l_el: usize,
    r_el: usize,
    l_ha: usize,
    r_ha: usize,
    hips: Hips,
    legs: Option<[usize; 4]>,
}

enum Hips {
    Pair(usize, usize),
    Single(usize),
}

fn sites(set: &MarkerSet) -> Result<Sites, SolveError> {
    let f = |n: &str| {
        set.find(n).ok_or_else(|| {
            SolveError::Input(format!(
                "marker set {}: the skeleton needs a marker called {n:?} (full12/upper7 names)",
                set.name
            ))
        })
    };
    let hips = match (set.find("l_hip"), set.find("r_hip"), set.find("hip")) {
        (Some(l), Some(r), _) => Hips::Pair(l, r),
        (_, _, Some(h)) => Hips::Single(h),
        _ => {
            return Err(SolveError::Input(format!(
                "marker set {}: the skeleton needs l_hip and r_hip, or hip",
                set.name
            )));
        }
    };
    let legs = match (
        set.find("l_knee"),
        set.find("r_knee"),
        set.find("l_foot"),
        set.find("r_foot"),
    ) {
        (Some(a), Some(b), Some(c), Some(d)) if matches!(hips, Hips::Pair(..)) => {
            Some([a, b, c, d])
        }
        _ => None,
    };
    Ok(Sites {
        l_sh: f("l_shoulder")?,
        r_sh: f("r_shoulder")?,
        l_el: f("l_elbow")?,
        r_el: f("r_elbow")?,
        l_ha: f("l_hand")?,
        r_ha: f("r_hand")?,
        hips,
        legs,
    })
}

/// Joint indices of the built skeleton.
const HIPS: usize = 0;
const L_UPLEG: usize = 1;
const L_LEG: usize = 2;
const R_UPLEG: usize = 4;
const R_LEG: usize = 5;
const SPINE: usize = 7;
const L_ARM: usize = 10;
const L_FOREARM: usize = 11;
const R_ARM: usize = 13;
const R_FOREARM: usize = 14;

/// Builds the skeleton and the motion from per-frame marker positions (camera frame, metres).
/// `init` is the frame whose positions give segment lengths the limbs do not (torso, widths).
pub fn build_motion(
    set: &MarkerSet,
    joints: &[Vec<DVec3>],
    init: usize,
    height_m: f64,
    fps: f64,
) -> Result<Motion, SolveError> {
    let s = sites(set)?;
    let p0 = &joints[init.min(joints.len() - 1)];
    let dist = |a: usize, b: usize| (p0[a] - p0[b]).length();
    let (hip_mid0, hw) = match s.hips {
        Hips::Pair(l, r) => (0.5 * (p0[l] + p0[r]), dist(l, r)),
        Hips::Single(h) => (p0[h], NOMINAL_HIP_WIDTH * height_m),
    };
    let sh_mid0 = 0.5 * (p0[s.l_sh] + p0[s.r_sh]);
    let torso = (sh_mid0 - hip_mid0).length();
    let sw = dist(s.l_sh, s.r_sh);
    let (thigh, shank) = match s.legs {
        Some([lk, rk, lf, rf]) => {
            let (lh, rh) = match s.hips {
                Hips::Pair(l, r) => (l, r),
                Hips::Single(h) => (h, h),
            };
            ([dist(lh, lk), dist(rh, rk)], [dist(lk, lf), dist(rk, rf)])
        }
        None => {
            let t = body::THIGH_RATIO * height_m;
            let k = body::SHANK_RATIO * height_m;
            ([t, t], [k, k])
        }
    };
    let upper = [dist(s.l_sh, s.l_el), dist(s.r_sh, s.r_el)];
    let fore = [dist(s.l_el, s.l_ha), dist(s.r_el, s.r_ha)];
    let rot = vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation];
    let j = |name: &str, parent: Option<usize>, offset: DVec3, end: Option<DVec3>| Joint {
        name: name.into(),
        parent,
        offset,
        channels: if parent.is_none() {
            vec![
                Channel::Xposition,
                Channel::Yposition,
                Channel::Zposition,
                Channel::Zrotation,
                Channel::Xrotation,
                Channel::Yrotation,
            ]
        } else {
            rot.clone()
        },
        end_site: end,
    };
    let h = height_m;
    let joints_list = vec![
        j("Hips", None, DVec3::ZERO, None),
        j("LeftUpLeg", Some(0), DVec3::new(0.5 * hw, 0.0, 0.0), None),
        j("LeftLeg", Some(1), DVec3::new(0.0, -thigh[0], 0.0), None),
        j(
            "LeftFoot",
            Some(2),
            DVec3::new(0.0, -shank[0], 0.0),
            Some(DVec3::new(0.0, 0.0, NOMINAL_FOOT * h)),
        ),
        j("RightUpLeg", Some(0), DVec3::new(-0.5 * hw, 0.0, 0.0), None),
        j("RightLeg", Some(4), DVec3::new(0.0, -thigh[1], 0.0), None),
        j(
            "RightFoot",
            Some(5),
            DVec3::new(0.0, -shank[1], 0.0),
            Some(DVec3::new(0.0, 0.0, NOMINAL_FOOT * h)),
        ),
        j("Spine", Some(0), DVec3::ZERO, None),
        j("Neck", Some(7), DVec3::new(0.0, torso, 0.0), None),
        j(
            "Head",
            Some(8),
            DVec3::new(0.0, NOMINAL_NECK * h, 0.0),
            Some(DVec3::new(0.0, NOMINAL_HEAD * h, 0.0)),
        ),
        j("LeftArm", Some(8), DVec3::new(0.5 * sw, 0.0, 0.0), None),
        j(
            "LeftForeArm",
            Some(10),
            DVec3::new(upper[0], 0.0, 0.0),
            None,
        ),
        j(
            "LeftHand",
            Some(11),
            DVec3::new(fore[0], 0.0, 0.0),
            Some(DVec3::new(NOMINAL_HAND * h, 0.0, 0.0)),
        ),
        j("RightArm", Some(8), DVec3::new(-0.5 * sw, 0.0, 0.0), None),
        j(
            "RightForeArm",
            Some(13),
            DVec3::new(-upper[1], 0.0, 0.0),
            None,
        ),
        j(
            "RightHand",
            Some(14),
            DVec3::new(-fore[1], 0.0, 0.0),
            Some(DVec3::new(-NOMINAL_HAND * h, 0.0, 0.0)),
        ),
    ];
    let skeleton = Skeleton::new(joints_list).map_err(|e| SolveError::Input(e.to_string()))?;
    let nj = skeleton.len();

    let mut frames: Vec<Pose> = Vec::with_capacity(joints.len());
    let mut prev: Option<Pose> = None;
    for p in joints {
        let mut pose = Pose::rest(nj);
        let (hip_mid, hip_line) = match s.hips {
            Hips::Pair(l, r) => (0.5 * (p[l] + p[r]), Some(p[l] - p[r])),
            Hips::Single(hh) => (p[hh], None),
        };
        let sh_line = p[s.l_sh] - p[s.r_sh];
        let up = 0.5 * (p[s.l_sh] + p[s.r_sh]) - hip_mid;
        // World orientations: hips from the hip line (or the shoulders) with the torso's up;
        // the chest exactly along the torso with the shoulder line made perpendicular.
        let r_hips = match hip_line {
            Some(x) => frame_x_first(x, up),
            None => frame_y_first(up, sh_line),
        };
        let r_chest = frame_y_first(up, sh_line);
        let fallback = |j: usize| prev.as_ref().map_or(DQuat::IDENTITY, |q| q.rotations[j]);
        let r_hips = r_hips.unwrap_or_else(|| fallback(HIPS));
        let r_chest = r_chest.unwrap_or(r_hips);
        pose.translations[HIPS] = hip_mid;
        pose.rotations[HIPS] = r_hips;
        pose.rotations[SPINE] = (r_hips.conjugate() * r_chest).normalize();
        // Limbs: minimal swing from the rest direction in the parent's frame (no roll).
        let mut swing = |joint: usize, parent_world: DQuat, rest: DVec3, v: DVec3| -> DQuat {
            let local = parent_world.conjugate() * v;
            let q = if local.length_squared() > 1e-18 {
                DQuat::from_rotation_arc(rest, local.normalize())
            } else {
                fallback(joint)
            };
            pose.rotations[joint] = q;
            (parent_world * q).normalize()
        };
        let w = swing(L_ARM, r_chest, DVec3::X, p[s.l_el] - p[s.l_sh]);
        swing(L_FOREARM, w, DVec3::X, p[s.l_ha] - p[s.l_el]);
        let w = swing(R_ARM, r_chest, -DVec3::X, p[s.r_el] - p[s.r_sh]);
        swing(R_FOREARM, w, -DVec3::X, p[s.r_ha] - p[s.r_el]);
        if let (Some([lk, rk, lf, rf]), Hips::Pair(lh, rh)) = (s.legs, &s.hips) {
            let w = swing(L_UPLEG, r_hips, -DVec3::Y, p[lk] - p[*lh]);
            swing(L_LEG, w, -DVec3::Y, p[lf] - p[lk]);
            let w = swing(R_UPLEG, r_hips, -DVec3::Y, p[rk] - p[*rh]);
            swing(R_LEG, w, -DVec3::Y, p[rf] - p[rk]);
        }
        prev = Some(pose.clone());
        frames.push(pose);
    }
    for j in 0..nj {
        let mut q: Vec<DQuat> = frames.iter().map(|f| f.rotations[j]).collect();
        make_hemisphere_consistent(&mut q);
        for (f, q) in frames.iter_mut().zip(q) {
            f.rotations[j] = q;
        }
    }
    Ok(Motion {
        skeleton,
        frame_time: 1.0 / fps,
        frames,
    })
}

/// Rotation whose x axis is `x` exactly and whose y axis is `y` made perpendicular.
fn frame_x_first(x: DVec3, y: DVec3) -> Option<DQuat> {
    let x = x.try_normalize()?;
    let y = (y - x * y.dot(x)).try_normalize()?;
    Some(DQuat::from_mat3(&DMat3::from_cols(x, y, x.cross(y))).normalize())
}

/// Rotation whose y axis is `y` exactly and whose x axis is `x` made perpendicular.
fn frame_y_first(y: DVec3, x: DVec3) -> Option<DQuat> {
    let y = y.try_normalize()?;
    let x = (x - y * x.dot(y)).try_normalize()?;
    Some(DQuat::from_mat3(&DMat3::from_cols(x, y, x.cross(y))).normalize())
}
