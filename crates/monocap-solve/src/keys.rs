//! Key-frame reduction of quaternion curves, with a bound that holds at every frame.
//!
//! Three methods: the thesis's ([`KeyMethod::Thesis`]: every local extremum of each quaternion
//! component is a key, then keys are inserted where slerp between neighbouring keys strays
//! beyond the tolerance, repeated until nothing strays) and a Douglas–Peucker-style split
//! ([`KeyMethod::Split`]: start from the two ends, split each span at its worst frame while it
//! strays, then drop every key whose removal keeps the merged span within the tolerance), both
//! with slerp between sampled keys, and [`KeyMethod::Cubic`]: glTF's CUBICSPLINE (a cubic
//! Hermite spline on the quaternion components, normalised), tangents fitted by least squares
//! and the fewest keys found by dynamic programming (see [`cubic`]). The error is the angle
//! between the interpolated and the true rotation; every method checks every frame with the
//! interpolation an importer does, so resampling the keys never strays more than the tolerance.

pub mod cubic;

use cubic::HermiteKey;
use monocap_core::glam::{DQuat, DVec3, DVec4};
use monocap_core::rotation::{angle_between, make_hemisphere_consistent, slerp_short};
use monocap_core::{Motion, Pose, Skeleton};

/// Tolerance for the root translation keys (m): 2 mm is below what one camera resolves.
pub const TRANSLATION_TOLERANCE_M: f64 = 0.002;

/// Which reduction to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KeyMethod {
    /// Extrema, then insertion where interpolation strays (the thesis).
    Thesis,
    /// Recursive split at the worst frame, then key removal.
    Split,
    /// Cubic Hermite keys (glTF CUBICSPLINE) with least-squares tangents, fewest keys.
    Cubic,
}

impl KeyMethod {
    /// The method's name in reports ("thesis", "split", "cubic").
    pub fn name(self) -> &'static str {
        match self {
            KeyMethod::Thesis => "thesis",
            KeyMethod::Split => "split",
            KeyMethod::Cubic => "cubic",
        }
    }

    /// Whether the keys carry tangents (cubic) rather than being joined by slerp / lerp.
    pub fn is_cubic(self) -> bool {
        self == KeyMethod::Cubic
    }
}

/// One joint's keys: sorted frame indices and the rotation at each.
#[derive(Clone, Debug, PartialEq)]
pub struct JointKeys {
    /// Key frame indices, sorted, always including the first and last frame.
    pub frames: Vec<usize>,
    /// The local rotation at each key (for [`KeyMethod::Cubic`] the spline's key value:
    /// hemisphere-consistent from key to key, not normalised after the f32 rounding).
    pub rotations: Vec<DQuat>,
    /// [`KeyMethod::Cubic`] only: per key the in- and out-tangent (per frame) of the quaternion
    /// components in `DQuat::to_array` order (x, y, z, w); empty for the slerp methods.
    pub tangents: Vec<[DVec4; 2]>,
}

/// A motion as key frames.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyedMotion {
    /// The skeleton.
    pub skeleton: Skeleton,
    /// Seconds per frame of the original motion.
    pub frame_time: f64,
    /// Number of frames of the original motion.
    pub frame_count: usize,
    /// Keys per joint, in skeleton order.
    pub joints: Vec<JointKeys>,
    /// Key frames of the root translation.
    pub root_frames: Vec<usize>,
    /// The root translation at each of `root_frames`.
    pub root_translations: Vec<DVec3>,
    /// [`KeyMethod::Cubic`] only: in- and out-tangent (per frame) of each root key.
    pub root_tangents: Vec<[DVec3; 2]>,
    /// The method that made the keys (it says how to interpolate them).
    pub method: KeyMethod,
}

/// How well one joint's keys follow the original.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyStats {
    /// Joint name.
    pub joint: String,
    /// Keys kept.
    pub keys: usize,
    /// Frames in the motion.
    pub frames: usize,
    /// Largest angle (degrees) between resampled and original rotation over all frames.
    pub max_error_deg: f64,
    /// Mean of that angle.
    pub mean_error_deg: f64,
}

/// Reduces every joint's rotation curve (tolerance in degrees) and the root translation.
pub fn reduce(motion: &Motion, tolerance_deg: f64, method: KeyMethod) -> KeyedMotion {
    if method.is_cubic() {
        return reduce_cubic(motion, tolerance_deg);
    }
    let n = motion.frames.len();
    let tol = tolerance_deg.max(0.0).to_radians();
    let joints = (0..motion.skeleton.len())
        .map(|j| {
            let q: Vec<DQuat> = motion.frames.iter().map(|f| f.rotations[j]).collect();
            let frames = reduce_rotations(&q, tol, method);
            let rotations = frames.iter().map(|&f| q[f]).collect();
            JointKeys {
                frames,
                rotations,
                tangents: Vec::new(),
            }
        })
        .collect();
    let tr: Vec<DVec3> = motion.frames.iter().map(|f| f.translations[0]).collect();
    let err = |a: usize, b: usize, t: usize| {
        let u = (t - a) as f64 / (b - a) as f64;
        (tr[a].lerp(tr[b], u) - tr[t]).length()
    };
    let root_frames = match method {
        KeyMethod::Split | KeyMethod::Cubic => split_keys(n, &err, TRANSLATION_TOLERANCE_M),
        KeyMethod::Thesis => {
            let ext = extrema(n, |t, c| tr[t][c], 3);
            insert_keys(n, ext, &err, TRANSLATION_TOLERANCE_M)
        }
    };
    let root_translations = root_frames.iter().map(|&f| tr[f]).collect();
    KeyedMotion {
        skeleton: motion.skeleton.clone(),
        frame_time: motion.frame_time,
        frame_count: n,
        joints,
        root_frames,
        root_translations,
        root_tangents: Vec::new(),
        method,
    }
}

/// One key list shared by every joint and the root translation, for outputs whose curves mix
/// several joints (character.x: a bone the joint map drives from a chain of take joints): the
/// union of each curve's own keys from [`reduce`] (a slerp method), then the thesis's insertion loop over all curves at once, because a key another
/// joint needs can make this joint's slerp stray where its own keys did not (the span on either
/// side of the new key tilts toward that frame's value). The bound then holds on every curve.
///
/// # Panics
/// With [`KeyMethod::Cubic`]: a shared list of sampled values has no use for fitted tangents.
pub fn reduce_shared(motion: &Motion, tolerance_deg: f64, method: KeyMethod) -> KeyedMotion {
    assert!(!method.is_cubic(), "shared keys are for slerp methods");
    let own = reduce(motion, tolerance_deg, method);
    let tol = tolerance_deg.max(0.0).to_radians();
    let mut keys: Vec<usize> = own
        .joints
        .iter()
        .flat_map(|j| j.frames.iter().copied())
        .chain(own.root_frames.iter().copied())
        .collect();
    keys.sort_unstable();
    keys.dedup();
    let curves: Vec<Vec<DQuat>> = (0..motion.skeleton.len())
        .map(|j| motion.frames.iter().map(|f| f.rotations[j]).collect())
        .collect();
    let tr: Vec<DVec3> = motion.frames.iter().map(|f| f.translations[0]).collect();
    loop {
        let mut add = Vec::new();
        for w in keys.windows(2) {
            for q in &curves {
                let err = |a: usize, b: usize, t: usize| {
                    let u = (t - a) as f64 / (b - a) as f64;
                    angle_between(slerp_short(q[a], q[b], u), q[t])
                };
                if let Some((t, e)) = worst(w[0], w[1], &err)
                    && e > tol
                {
                    add.push(t);
                }
            }
            let err = |a: usize, b: usize, t: usize| {
                let u = (t - a) as f64 / (b - a) as f64;
                (tr[a].lerp(tr[b], u) - tr[t]).length()
            };
            if let Some((t, e)) = worst(w[0], w[1], &err)
                && e > TRANSLATION_TOLERANCE_M
            {
                add.push(t);
            }
        }
        if add.is_empty() {
            break;
        }
        keys.extend(add);
        keys.sort_unstable();
        keys.dedup();
    }
    KeyedMotion {
        joints: curves
            .iter()
            .map(|q| JointKeys {
                frames: keys.clone(),
                rotations: keys.iter().map(|&f| q[f]).collect(),
                tangents: Vec::new(),
            })
            .collect(),
        root_translations: keys.iter().map(|&f| tr[f]).collect(),
        root_frames: keys,
        ..own
    }
}

/// [`KeyMethod::Cubic`] for every joint and the root translation.
fn reduce_cubic(motion: &Motion, tolerance_deg: f64) -> KeyedMotion {
    let tol = tolerance_deg.max(0.0).to_radians();
    // Joints are independent and the cubic search costs ~1 µs per frame and joint (a
    // 10-minute take: ~17 ms per joint), so they are shared out over the cores.
    let nj = motion.skeleton.len();
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, nj.max(1));
    let curve = |j: usize| -> Vec<DQuat> { motion.frames.iter().map(|f| f.rotations[j]).collect() };
    let mut joints: Vec<(usize, JointKeys)> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads)
            .map(|i| {
                s.spawn(move || {
                    (i..nj)
                        .step_by(threads)
                        .map(|j| (j, cubic_rotations(&curve(j), tol)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    });
    joints.sort_by_key(|(j, _)| *j);
    let joints = joints.into_iter().map(|(_, k)| k).collect();
    let tr: Vec<[f64; 3]> = motion
        .frames
        .iter()
        .map(|f| f.translations[0].to_array())
        .collect();
    let (root_frames, keys) = cubic::reduce_within(
        &tr,
        &cubic::DistanceBound::new(&tr, TRANSLATION_TOLERANCE_M),
    );
    KeyedMotion {
        skeleton: motion.skeleton.clone(),
        frame_time: motion.frame_time,
        frame_count: motion.frames.len(),
        joints,
        root_frames,
        root_translations: keys.iter().map(|k| DVec3::from_array(k.value)).collect(),
        root_tangents: keys
            .iter()
            .map(|k| {
                [
                    DVec3::from_array(k.in_tangent),
                    DVec3::from_array(k.out_tangent),
                ]
            })
            .collect(),
        method: KeyMethod::Cubic,
    }
}

/// Cubic keys of one rotation curve; `tol` in radians.
pub fn cubic_rotations(q: &[DQuat], tol: f64) -> JointKeys {
    let mut h: Vec<DQuat> = q.iter().map(|r| r.normalize()).collect();
    make_hemisphere_consistent(&mut h);
    let x: Vec<[f64; 4]> = h.iter().map(|r| r.to_array()).collect();
    let (frames, keys) = cubic::reduce_within(&x, &cubic::AngleBound::new(&x, tol));
    JointKeys {
        frames,
        rotations: keys.iter().map(|k| quat_of(k.value)).collect(),
        tangents: keys
            .iter()
            .map(|k| {
                [
                    DVec4::from_array(k.in_tangent),
                    DVec4::from_array(k.out_tangent),
                ]
            })
            .collect(),
    }
}

/// The quaternion with components `[x, y, z, w]` (`DQuat::to_array` order), not normalised.
fn quat_of(p: [f64; 4]) -> DQuat {
    DQuat::from_xyzw(p[0], p[1], p[2], p[3])
}

/// Key frames of one rotation curve; `tol` in radians.
pub fn reduce_rotations(q: &[DQuat], tol: f64, method: KeyMethod) -> Vec<usize> {
    let n = q.len();
    let err = |a: usize, b: usize, t: usize| {
        let u = (t - a) as f64 / (b - a) as f64;
        angle_between(slerp_short(q[a], q[b], u), q[t])
    };
    match method {
        KeyMethod::Split => split_keys(n, &err, tol),
        KeyMethod::Cubic => cubic_rotations(q, tol).frames,
        KeyMethod::Thesis => {
            // Components of a hemisphere-consistent copy, so a sign flip is not an "extremum".
            let mut h = q.to_vec();
            make_hemisphere_consistent(&mut h);
            let ext = extrema(n, |t, c| h[t].to_array()[c], 4);
            insert_keys(n, ext, &err, tol)
        }
    }
}

/// First, last, and every frame where one of `dims` components has a local extremum.
fn extrema(n: usize, v: impl Fn(usize, usize) -> f64, dims: usize) -> Vec<usize> {
    let mut keys = vec![0];
    for t in 1..n.saturating_sub(1) {
        let is_ext = (0..dims).any(|c| {
            let (a, b, d) = (v(t - 1, c), v(t, c), v(t + 1, c));
            (b > a && b >= d) || (b < a && b <= d)
        });
        if is_ext {
            keys.push(t);
        }
    }
    if n > 1 {
        keys.push(n - 1);
    }
    keys
}

/// The worst frame strictly inside (a, b) and its error.
fn worst(a: usize, b: usize, err: &dyn Fn(usize, usize, usize) -> f64) -> Option<(usize, f64)> {
    (a + 1..b)
        .map(|t| (t, err(a, b, t)))
        .max_by(|x, y| x.1.total_cmp(&y.1))
}

/// The thesis's loop: insert the worst frame of every straying span until none strays.
fn insert_keys(
    n: usize,
    mut keys: Vec<usize>,
    err: &dyn Fn(usize, usize, usize) -> f64,
    tol: f64,
) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    loop {
        let mut add = Vec::new();
        for w in keys.windows(2) {
            if let Some((t, e)) = worst(w[0], w[1], err)
                && e > tol
            {
                add.push(t);
            }
        }
        if add.is_empty() {
            return keys;
        }
        keys.extend(add);
        keys.sort_unstable();
        keys.dedup();
    }
}

/// Douglas–Peucker split from the two ends, then greedy removal of keys that are not needed.
fn split_keys(n: usize, err: &dyn Fn(usize, usize, usize) -> f64, tol: f64) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    if n == 1 {
        return vec![0];
    }
    let mut keys = vec![0, n - 1];
    let mut stack = vec![(0, n - 1)];
    while let Some((a, b)) = stack.pop() {
        if let Some((t, e)) = worst(a, b, err)
            && e > tol
        {
            keys.push(t);
            stack.push((a, t));
            stack.push((t, b));
        }
    }
    keys.sort_unstable();
    // Removal: a key goes when the span from its left to its right neighbour stays in bounds.
    let mut i = 1;
    while i + 1 < keys.len() {
        let (a, b) = (keys[i - 1], keys[i + 1]);
        if worst(a, b, err).is_none_or(|(_, e)| e <= tol) {
            keys.remove(i);
        } else {
            i += 1;
        }
    }
    keys
}

impl KeyedMotion {
    /// Resamples the keys at every frame: slerp for rotations and lerp for the root translation,
    /// or for [`KeyMethod::Cubic`] the cubic Hermite spline (rotations normalised afterwards),
    /// exactly as a glTF importer evaluates CUBICSPLINE.
    pub fn to_motion(&self) -> Motion {
        let nj = self.skeleton.len();
        // The Hermite keys are built once, not per frame (that made resampling quadratic in
        // the take's length).
        let (rotation_keys, root_keys) = if self.method.is_cubic() {
            let rotations: Vec<Vec<HermiteKey<4>>> = self
                .joints
                .iter()
                .map(|k| {
                    hermite_keys(
                        &k.rotations,
                        &k.tangents,
                        |q| q.to_array(),
                        |v| v.to_array(),
                    )
                })
                .collect();
            let root = hermite_keys(
                &self.root_translations,
                &self.root_tangents,
                |v| v.to_array(),
                |v| v.to_array(),
            );
            (rotations, root)
        } else {
            (Vec::new(), Vec::new())
        };
        let frames = (0..self.frame_count)
            .map(|t| {
                let mut p = Pose::rest(nj);
                if self.method.is_cubic() {
                    for (j, (k, keys)) in self.joints.iter().zip(&rotation_keys).enumerate() {
                        p.rotations[j] = quat_of(cubic::sample(&k.frames, keys, t)).normalize();
                    }
                    p.translations[0] =
                        DVec3::from_array(cubic::sample(&self.root_frames, &root_keys, t));
                    return p;
                }
                for (j, k) in self.joints.iter().enumerate() {
                    p.rotations[j] =
                        sample(&k.frames, &k.rotations, t, |a, b, u| slerp_short(*a, *b, u));
                }
                p.translations[0] =
                    sample(&self.root_frames, &self.root_translations, t, |a, b, u| {
                        a.lerp(*b, u)
                    });
                p
            })
            .collect();
        Motion {
            skeleton: self.skeleton.clone(),
            frame_time: self.frame_time,
            frames,
        }
    }

    /// Keys kept and the error against `original` per joint (resampled at every frame).
    pub fn stats(&self, original: &Motion) -> Vec<KeyStats> {
        let m = self.to_motion();
        (0..self.skeleton.len())
            .map(|j| {
                let errs: Vec<f64> = m
                    .frames
                    .iter()
                    .zip(&original.frames)
                    .map(|(a, b)| angle_between(a.rotations[j], b.rotations[j]).to_degrees())
                    .collect();
                KeyStats {
                    joint: self.skeleton.joint(j).name.clone(),
                    keys: self.joints[j].frames.len(),
                    frames: self.frame_count,
                    max_error_deg: errs.iter().copied().fold(0.0, f64::max),
                    mean_error_deg: errs.iter().sum::<f64>() / errs.len().max(1) as f64,
                }
            })
            .collect()
    }
}

/// Rebuilds Hermite keys from values and (in, out) tangent pairs.
fn hermite_keys<V, T: Copy, const N: usize>(
    values: &[V],
    tangents: &[[T; 2]],
    value: impl Fn(&V) -> [f64; N],
    tangent: impl Fn(T) -> [f64; N],
) -> Vec<HermiteKey<N>> {
    values
        .iter()
        .zip(tangents)
        .map(|(v, [i, o])| HermiteKey {
            in_tangent: tangent(*i),
            value: value(v),
            out_tangent: tangent(*o),
        })
        .collect()
}

fn sample<T: Copy>(frames: &[usize], values: &[T], t: usize, mix: impl Fn(&T, &T, f64) -> T) -> T {
    let i = frames.partition_point(|&f| f <= t);
    if i == 0 {
        return values[0];
    }
    if i >= frames.len() {
        return values[frames.len() - 1];
    }
    let (a, b) = (frames[i - 1], frames[i]);
    if a == t {
        return values[i - 1];
    }
    mix(&values[i - 1], &values[i], (t - a) as f64 / (b - a) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_keys_hold_the_bound_where_the_plain_union_does_not() {
        // Joint 0 turns steadily with a ±0.45° wobble at frames 3 and 6, so its own keys are
        // just the ends; joint 1 kinks at frame 6. In the union {0, 6, 10}, joint 0's span 0→6
        // ends on the wobble and misses frame 3 by 0.675°.
        use monocap_core::{Joint, Pose, Skeleton};
        let deg = |d: f64| d.to_radians();
        let wobble = |t: usize| match t {
            3 => 0.45,
            6 => -0.45,
            _ => 0.0,
        };
        let joint = |name: &str, parent: Option<usize>| Joint {
            name: name.into(),
            parent,
            offset: DVec3::Y,
            channels: Vec::new(),
            end_site: None,
        };
        let skeleton = Skeleton::new(vec![joint("A", None), joint("B", Some(0))]).unwrap();
        let frames = (0..11)
            .map(|t| Pose {
                rotations: vec![
                    DQuat::from_rotation_z(deg(2.0 * t as f64 + wobble(t))),
                    DQuat::from_rotation_x(deg(10.0 * t.saturating_sub(6) as f64)),
                ],
                translations: vec![DVec3::ZERO; 2],
            })
            .collect();
        let motion = Motion {
            skeleton,
            frame_time: 0.04,
            frames,
        };
        let own = reduce(&motion, 0.5, KeyMethod::Split);
        assert_eq!(own.joints[0].frames, vec![0, 10]);
        assert_eq!(own.joints[1].frames, vec![0, 6, 10]);
        let as_union = |keys: &[usize]| {
            let mut k = own.clone();
            for (j, jk) in k.joints.iter_mut().enumerate() {
                jk.frames = keys.to_vec();
                jk.rotations = keys
                    .iter()
                    .map(|&f| motion.frames[f].rotations[j])
                    .collect();
            }
            k
        };
        let union = as_union(&[0, 6, 10]);
        let worst_union = union.stats(&motion)[0].max_error_deg;
        assert!(worst_union > 0.6, "{worst_union}");
        let shared = reduce_shared(&motion, 0.5, KeyMethod::Split);
        assert_eq!(shared.joints[0].frames, shared.joints[1].frames);
        assert_eq!(shared.root_frames, shared.joints[0].frames);
        for st in shared.stats(&motion) {
            assert!(st.max_error_deg <= 0.5 + 1e-9, "{st:?}");
        }
        assert!(
            shared.joints[0].frames.contains(&3),
            "{:?}",
            shared.joints[0].frames
        );
    }

    #[test]
    fn constant_speed_rotation_needs_two_keys() {
        let q: Vec<DQuat> = (0..50)
            .map(|t| DQuat::from_rotation_y(0.02 * t as f64))
            .collect();
        for m in [KeyMethod::Split, KeyMethod::Thesis] {
            assert_eq!(reduce_rotations(&q, 0.1f64.to_radians(), m), vec![0, 49]);
        }
        // Cubic spans are at most 40 frames long; the dynamic programme's tie-break (least
        // squared error) then puts the middle key anywhere, so only the count is fixed.
        let k = reduce_rotations(&q, 0.1f64.to_radians(), KeyMethod::Cubic);
        assert_eq!(k.len(), 3, "{k:?}");
        // A turn back (an extremum) needs a key there.
        let q: Vec<DQuat> = (0..50)
            .map(|t| DQuat::from_rotation_y(0.5 - (0.02 * t as f64 - 0.5).abs()))
            .collect();
        for m in [KeyMethod::Split, KeyMethod::Cubic] {
            assert_eq!(
                reduce_rotations(&q, 0.1f64.to_radians(), m),
                vec![0, 25, 49]
            );
        }
    }

    #[test]
    fn cubic_keys_follow_a_smooth_swing_with_few_keys() {
        // A pendulum-like swing, 60° amplitude, period 40 frames, over 120 frames: slerp needs
        // a key every few frames at 0.5°, cubic keys about 4 per period. Hand-checked bound:
        // to_motion resamples with the spline and every frame stays within 0.5°.
        let q: Vec<DQuat> = (0..120)
            .map(|t| {
                let a = 60f64.to_radians() * (std::f64::consts::TAU * t as f64 / 40.0).sin();
                DQuat::from_rotation_x(a) * DQuat::from_rotation_y(0.3 * a)
            })
            .collect();
        let tol = 0.5f64.to_radians();
        let split = reduce_rotations(&q, tol, KeyMethod::Split);
        let k = cubic_rotations(&q, tol);
        assert!(k.frames.len() <= 20, "{:?}", k.frames);
        assert!(
            2 * k.frames.len() < split.len(),
            "{} vs {}",
            k.frames.len(),
            split.len()
        );
        assert_eq!(k.tangents.len(), k.frames.len());
        // The stored end tangents outside the curve are zero (the spec's note).
        assert_eq!(k.tangents[0][0], DVec4::ZERO);
        assert_eq!(k.tangents[k.frames.len() - 1][1], DVec4::ZERO);
    }
}
