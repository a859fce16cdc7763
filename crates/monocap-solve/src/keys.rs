//! Key-frame reduction of quaternion curves, with a bound that holds at every frame.
//!
//! Two methods: the thesis's ([`KeyMethod::Thesis`]: every local extremum of each quaternion
//! component is a key, then keys are inserted where slerp between neighbouring keys strays
//! beyond the tolerance, repeated until nothing strays) and a Douglas–Peucker-style split
//! ([`KeyMethod::Split`]: start from the two ends, split each span at its worst frame while it
//! strays, then drop every key whose removal keeps the merged span within the tolerance). The
//! error is the angle between the slerp-interpolated and the true rotation; both methods check
//! every frame, so resampling the keys never strays more than the tolerance.

use monocap_core::glam::{DQuat, DVec3};
use monocap_core::rotation::{angle_between, slerp_short};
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
}

/// One joint's keys: sorted frame indices and the rotation at each.
#[derive(Clone, Debug, PartialEq)]
pub struct JointKeys {
    /// Key frame indices, sorted, always including the first and last frame.
    pub frames: Vec<usize>,
    /// The local rotation at each key.
    pub rotations: Vec<DQuat>,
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
    let n = motion.frames.len();
    let tol = tolerance_deg.max(0.0).to_radians();
    let joints = (0..motion.skeleton.len())
        .map(|j| {
            let q: Vec<DQuat> = motion.frames.iter().map(|f| f.rotations[j]).collect();
            let frames = reduce_rotations(&q, tol, method);
            let rotations = frames.iter().map(|&f| q[f]).collect();
            JointKeys { frames, rotations }
        })
        .collect();
    let tr: Vec<DVec3> = motion.frames.iter().map(|f| f.translations[0]).collect();
    let err = |a: usize, b: usize, t: usize| {
        let u = (t - a) as f64 / (b - a) as f64;
        (tr[a].lerp(tr[b], u) - tr[t]).length()
    };
    let root_frames = match method {
        KeyMethod::Split => split_keys(n, &err, TRANSLATION_TOLERANCE_M),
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
    }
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
        KeyMethod::Thesis => {
            // Components of a hemisphere-consistent copy, so a sign flip is not an "extremum".
            let mut h = q.to_vec();
            monocap_core::rotation::make_hemisphere_consistent(&mut h);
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
    /// Resamples the keys at every frame (slerp for rotations, lerp for the root translation).
    pub fn to_motion(&self) -> Motion {
        let nj = self.skeleton.len();
        let frames = (0..self.frame_count)
            .map(|t| {
                let mut p = Pose::rest(nj);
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
    fn constant_speed_rotation_needs_two_keys() {
        let q: Vec<DQuat> = (0..50)
            .map(|t| DQuat::from_rotation_y(0.02 * t as f64))
            .collect();
        for m in [KeyMethod::Split, KeyMethod::Thesis] {
            assert_eq!(reduce_rotations(&q, 0.1f64.to_radians(), m), vec![0, 49]);
        }
        // A turn back (an extremum) needs a key there.
        let q: Vec<DQuat> = (0..50)
            .map(|t| DQuat::from_rotation_y(0.5 - (0.02 * t as f64 - 0.5).abs()))
            .collect();
        let k = reduce_rotations(&q, 0.1f64.to_radians(), KeyMethod::Split);
        assert_eq!(k, vec![0, 25, 49]);
    }
}
