//! Depth from the markers' apparent size: a sphere's image shrinks with its depth, so a
//! marker's radius in pixels times its depth is the same in every frame (focal length times
//! the marker's radius). It is the depth along the optical axis, not the distance: off the
//! axis a sphere's image is an ellipse whose width across the radial direction is f·R/depth
//! (its length along it grows by another 1/cos of the angle off axis), and the tracker
//! measures the width. Calibrated per marker on the frames of the init pose, where the
//! reconstruction is certain, it tells which of a limb's two candidate positions (near or far)
//! the picture shows. It is a weak cue frame by frame (0.15 px of radius noise on a 5 px
//! marker is 3 % of the depth, 12 cm at 4 m), but the sign solve sums it over the frames of
//! a whole run, where smoothness alone cannot tell a limb's motion from its mirror image.
//!
//! Markers whose size does not follow their depth (LEDs, whose glow is as large as it is
//! bright; flat stripes that turn) fail a test on the take itself ([`SizeCue::new`]), and the
//! cue is left out of that take. The test is for the take as a whole: one LED among balls is
//! read like the balls (with the noise level measured on the whole take).

use monocap_core::glam::DVec3;

/// Weight of the size cue against the sign solve's other costs (smoothness, anatomy, floor).
/// Eight seeds, MPJPE mm, walk / walk2 / hop / arms: 0.05 → 32.1 / 29.7 / 37.3 / 16.0; 0.1 →
/// 32.0 / 31.6 / 37.2 / 15.7; 0.2 → 31.6 / 31.2 / 38.0 / 16.3; 0.4 → 33.1 / 32.9 / 40.2 /
/// 16.8; through the tracker 0.05–0.4 are within 2.4 mm of each other. 1 over-trusted single
/// frames and 0.01 gave half the arms' gain (both with an earlier noise model).
pub const SIZE_WEIGHT: f64 = 0.1;
/// Smallest radius noise assumed (px): the renderer's clean spheres measure 0.1–0.2 px, and a
/// perfect-looking take must not make the cue absolute.
pub const RADIUS_SIGMA_MIN_PX: f64 = 0.15;
/// Depth noise (m) added to every measured depth difference: the markers sit on the skin, a few
/// centimetres off the joint centres the limbs join, and the init pose is not exactly flat.
pub const DEPTH_FLOOR_M: f64 = 0.02;
/// Residuals beyond this many standard deviations cost linearly (Huber): a marker partly
/// hidden or split from a touching one looks smaller than it is.
pub const HUBER_K: f64 = 2.0;
/// Fewest init-pose frames with a measured radius for a marker to be calibrated.
pub const MIN_CALIBRATION_FRAMES: usize = 3;
/// Smallest init-pose radius (px) whose changes are read. The `occlusion` scene's markers,
/// 2.8 px from 8.5 m, change by 0.1 px for 30 cm of depth, and their weights' offset drifts by
/// 3 % as the actor comes nearer: through the tracker, MPJPE with them 81.3 mm, without 78.0
/// (with pixel-count radii, before the weighted moments: 92). The walks' 3.8–7 px markers are
/// read.
pub const MIN_RADIUS_PX: f64 = 3.0;

/// The radii must follow the limbs clearly better than they stay constant: the mean square
/// residual of each limb's depth difference (from its two markers' radii) against the nearer
/// of its two candidates at most this fraction of that against the limb's mean. Constant radii
/// (an LED's glow) fail it and the cue is left out.
pub const EXPLAINED_MAX: f64 = 0.8;

/// Half-width (frames) of the window over which [`SizeCue::new`] averages a limb's measured
/// depth differences before testing them.
pub const TEST_WINDOW: usize = 4;
/// Residuals are clipped at this (m) for the test of [`EXPLAINED_MAX`]: a marker partly hidden
/// reads far away, and one such frame must not decide it.
pub const CLIP_M: f64 = 0.5;

/// The median of `v` (reordered), `None` when empty.
fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// One limb-frame as [`SizeCue::new`] tests it.
#[derive(Clone, Copy)]
struct Sample {
    t: usize,
    /// Depth difference child − parent (m) that the radii say.
    measured: f64,
    /// The same for the two candidates.
    cand: [f64; 2],
    /// Metres of that difference's noise per pixel of radius noise.
    per_px: f64,
}

/// The calibrated size cue of one take.
#[derive(Clone, Debug)]
pub struct SizeCue {
    /// Per marker, radius (px) × depth (m), when calibrated.
    k: Vec<Option<f64>>,
    /// Radius noise (px).
    sigma_px: f64,
    /// The take's test: mean square residual against the candidates over that against a
    /// constant (at most [`EXPLAINED_MAX`]).
    ratio: f64,
}

/// What became of the size cue in a solve, for the take's report.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SizeCueOutcome {
    /// Turned off (`SolveConfig::size_cue`), or the camera is orthographic.
    Off,
    /// No marker could be calibrated: no radii in the init pose (tracks from before radii
    /// were recorded, a hand-made tracks.csv) or every marker under [`MIN_RADIUS_PX`].
    Uncalibrated,
    /// The radii did not follow the depths (the test's ratio, above [`EXPLAINED_MAX`]).
    Rejected {
        /// Mean square residual against the candidates over that against a constant.
        ratio: f64,
    },
    /// Read, with this noise level.
    Used {
        /// The test's ratio.
        ratio: f64,
        /// The radius noise assumed (px).
        sigma_px: f64,
    },
}

impl SizeCueOutcome {
    /// One word for reports: off, uncalibrated, rejected or used.
    pub fn name(&self) -> &'static str {
        match self {
            SizeCueOutcome::Off => "off",
            SizeCueOutcome::Uncalibrated => "uncalibrated",
            SizeCueOutcome::Rejected { .. } => "rejected",
            SizeCueOutcome::Used { .. } => "used",
        }
    }
}

impl SizeCue {
    /// Calibrates from the frames flagged `still` (the init pose), where `positions[t][m]` is
    /// the reconstruction's marker position (camera frame, m) and `radii[t][m]` the measured
    /// radius (px); then tests the cue on the take's limbs (`limbs[i]` = (parent, child),
    /// `children(t, i)` = the limb's two candidate child positions). Sign-free: in each
    /// limb-frame one of the two candidates should match the depth difference the radii say.
    /// `None` when no marker can be calibrated, or when the radii do not follow the
    /// candidates clearly better than they stay constant ([`EXPLAINED_MAX`]). The noise level
    /// is the larger of [`RADIUS_SIGMA_MIN_PX`] and the robust spread (1.4826 · median) of the
    /// frame-by-frame residuals against the nearer candidate, per pixel of radius.
    pub fn new(
        radii: &[Vec<Option<f64>>],
        positions: &[Vec<DVec3>],
        still: &[bool],
        limbs: &[(usize, usize)],
        children: impl Fn(usize, usize) -> [DVec3; 2],
    ) -> Result<SizeCue, SizeCueOutcome> {
        let nm = radii.first().map_or(0, Vec::len);
        let k: Vec<Option<f64>> = (0..nm)
            .map(|m| {
                let v: Vec<f64> = (0..radii.len())
                    .filter(|&t| still[t])
                    .filter_map(|t| radii[t][m].map(|r| r * -positions[t][m].z))
                    .collect();
                let r: Vec<f64> = (0..radii.len())
                    .filter(|&t| still[t])
                    .filter_map(|t| radii[t][m])
                    .collect();
                let mean_r = r.iter().sum::<f64>() / r.len().max(1) as f64;
                (v.len() >= MIN_CALIBRATION_FRAMES && mean_r >= MIN_RADIUS_PX)
                    .then(|| v.iter().sum::<f64>() / v.len() as f64)
            })
            .collect();
        if k.iter().all(Option::is_none) {
            return Err(SizeCueOutcome::Uncalibrated);
        }
        let mut cue = SizeCue {
            k,
            sigma_px: RADIUS_SIGMA_MIN_PX,
            ratio: 0.0,
        };
        // Per limb-frame: the measured depth difference and the two candidates' (depth of the
        // candidate child minus the parent's).
        let mut samples: Vec<Vec<Sample>> = vec![Vec::new(); limbs.len()];
        for t in 0..radii.len() {
            for (i, &(pm, cm)) in limbs.iter().enumerate() {
                let (Some((dp, sp)), Some((dc, sc))) =
                    (cue.depth(pm, radii[t][pm]), cue.depth(cm, radii[t][cm]))
                else {
                    continue;
                };
                let p = -positions[t][pm].z;
                let cand = children(t, i).map(|c| -c.z - p);
                samples[i].push(Sample {
                    t,
                    measured: dc - dp,
                    cand,
                    per_px: (sp * sp + sc * sc).sqrt() / cue.sigma_px,
                });
            }
        }
        // Frame by frame the noise is as large as the signal (0.2 px of radius is 17 cm at
        // 4.5 m), so the test reads each limb's measured differences averaged over a short
        // window, where the noise drops and a limb's swing in depth stays.
        let (mut near, mut constant, mut per_px) = (Vec::new(), Vec::new(), Vec::new());
        for v in &samples {
            let mean = v.iter().map(|s| s.measured).sum::<f64>() / v.len().max(1) as f64;
            for (j, s) in v.iter().enumerate() {
                let win: Vec<f64> = v
                    [j.saturating_sub(TEST_WINDOW)..(j + TEST_WINDOW + 1).min(v.len())]
                    .iter()
                    .filter(|w| w.t.abs_diff(s.t) <= TEST_WINDOW)
                    .map(|w| w.measured)
                    .collect();
                let avg = win.iter().sum::<f64>() / win.len() as f64;
                let e = |x: f64| {
                    s.cand
                        .map(|c| (c - x).abs())
                        .into_iter()
                        .fold(f64::INFINITY, f64::min)
                };
                near.push(e(avg));
                constant.push((avg - mean).abs());
                per_px.push(e(s.measured) / s.per_px);
            }
        }
        // Mean squares, not medians: in a take where only the hands move in depth, the limbs
        // that stay put are most of the residuals, and a median sees only them.
        let mean_square =
            |v: &[f64]| v.iter().map(|e| e.min(CLIP_M).powi(2)).sum::<f64>() / v.len() as f64;
        let (ms, ms_const) = (mean_square(&near), mean_square(&constant));
        if near.is_empty() {
            return Err(SizeCueOutcome::Uncalibrated);
        }
        let ratio = if ms_const > 0.0 {
            ms / ms_const
        } else {
            f64::INFINITY
        };
        if ratio > EXPLAINED_MAX {
            return Err(SizeCueOutcome::Rejected { ratio });
        }
        cue.ratio = ratio;
        cue.sigma_px = median(&mut per_px).map_or(RADIUS_SIGMA_MIN_PX, |m| {
            (1.4826 * m).max(RADIUS_SIGMA_MIN_PX)
        });
        Ok(cue)
    }

    /// The radius noise this take's cue assumes (px).
    pub fn sigma_px(&self) -> f64 {
        self.sigma_px
    }

    /// The outcome to report for a cue in use.
    pub fn outcome(&self) -> SizeCueOutcome {
        SizeCueOutcome::Used {
            ratio: self.ratio,
            sigma_px: self.sigma_px,
        }
    }

    /// Depth (m) of marker `m` in front of the camera that radius `r` (px) says, and its standard
    /// deviation; `None` for an uncalibrated marker or no radius.
    pub fn depth(&self, m: usize, r: Option<f64>) -> Option<(f64, f64)> {
        let (k, r) = (self.k.get(m).copied().flatten()?, r?);
        (r > 0.0).then(|| (k / r, k / r * self.sigma_px / r))
    }

    /// The cost of a limb whose child would be at `child` with its parent at `parent`, against
    /// what the two markers' radii say about their difference in depth: Huber on the
    /// residual in standard deviations, times [`SIZE_WEIGHT`]. Zero when either marker has no
    /// radius.
    pub fn limb_cost(
        &self,
        (pm, pr): (usize, Option<f64>),
        (cm, cr): (usize, Option<f64>),
        parent: DVec3,
        child: DVec3,
    ) -> f64 {
        let (Some((dp, sp)), Some((dc, sc))) = (self.depth(pm, pr), self.depth(cm, cr)) else {
            return 0.0;
        };
        let sigma = (sp * sp + sc * sc + DEPTH_FLOOR_M * DEPTH_FLOOR_M).sqrt();
        let u = ((parent.z - child.z) - (dc - dp)).abs() / sigma;
        let huber = if u <= HUBER_K {
            0.5 * u * u
        } else {
            HUBER_K * u - 0.5 * HUBER_K * HUBER_K
        };
        SIZE_WEIGHT * huber
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-marker "limb" 0.3 m long at 4 m, held in the image plane for ten frames, then
    /// swinging in depth; `radius(t, m, true_radius)` gives what is measured.
    struct Take {
        radii: Vec<Vec<Option<f64>>>,
        pos: Vec<Vec<DVec3>>,
        still: Vec<bool>,
    }

    fn take(radius: impl Fn(usize, usize, f64) -> f64) -> Take {
        let k = 800.0 * 0.03;
        let (mut radii, mut pos) = (Vec::new(), Vec::new());
        for t in 0..60 {
            let a = if t < 10 {
                0.0
            } else {
                0.8 * (0.15 * t as f64).sin()
            };
            let p = DVec3::new(0.0, 0.0, -4.0);
            let c = p + 0.3 * DVec3::new(a.cos(), 0.0, a.sin());
            radii.push(vec![
                Some(radius(t, 0, k / -p.z)),
                Some(radius(t, 1, k / -c.z)),
            ]);
            pos.push(vec![p, c]);
        }
        let still = (0..60).map(|t| t < 10).collect();
        Take { radii, pos, still }
    }

    /// The near candidate and its mirror across the parent's depth.
    fn mirrored(p: DVec3, c: DVec3) -> [DVec3; 2] {
        [c, DVec3::new(c.x, c.y, p.z - (c.z - p.z))]
    }

    fn cue(tk: &Take) -> Result<SizeCue, SizeCueOutcome> {
        SizeCue::new(&tk.radii, &tk.pos, &tk.still, &[(0, 1)], |t, _| {
            mirrored(tk.pos[t][0], tk.pos[t][1])
        })
    }

    #[test]
    fn the_true_candidate_costs_less_than_its_mirror() {
        let tk = take(|_, _, r| r);
        let cue = cue(&tk).expect("calibrated");
        assert_eq!(cue.sigma_px(), RADIUS_SIGMA_MIN_PX);
        assert!(
            matches!(cue.outcome(), SizeCueOutcome::Used { ratio, .. } if ratio < 0.5),
            "{:?}",
            cue.outcome()
        );
        // Frame 10: the child 0.22 m nearer than the parent.
        let [near, far] = mirrored(tk.pos[10][0], tk.pos[10][1]);
        let cost =
            |c: DVec3| cue.limb_cost((0, tk.radii[10][0]), (1, tk.radii[10][1]), tk.pos[10][0], c);
        assert!(cost(near) < 1e-9, "{}", cost(near));
        // 0.43 m apart, σ ≈ 0.14 m at 6 px radii: a clear preference, Huber-limited.
        assert!(cost(far) > 0.3 && cost(far) < 1.0, "{}", cost(far));
        // Without a radius there is no opinion.
        assert_eq!(
            cue.limb_cost((0, None), (1, tk.radii[10][1]), tk.pos[10][0], far),
            0.0
        );
    }

    #[test]
    fn noisier_radii_weigh_less() {
        // ±0.3 px, independent per marker and frame.
        let jitter = |t: usize, m: usize, r: f64| {
            let bit = ((2 * t + m) as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 63;
            r + if bit == 1 { 0.3 } else { -0.3 }
        };
        let noisy = take(jitter);
        let clean = take(|_, _, r| r);
        let (cn, cc) = (cue(&noisy).expect("noisy"), cue(&clean).expect("clean"));
        assert!(
            cn.sigma_px() > 1.5 * cc.sigma_px(),
            "{} vs {}",
            cn.sigma_px(),
            cc.sigma_px()
        );
        // The same evidence (the clean radii of frame 10 against the mirrored candidate)
        // costs less under the noisier take's calibration.
        let [_, far] = mirrored(clean.pos[10][0], clean.pos[10][1]);
        let c = |cue: &SizeCue| {
            let r = &clean.radii[10];
            cue.limb_cost((0, r[0]), (1, r[1]), clean.pos[10][0], far)
        };
        assert!(c(&cn) < 0.8 * c(&cc), "{} vs {}", c(&cn), c(&cc));
    }

    #[test]
    fn radii_that_do_not_follow_the_depth_are_left_out() {
        // An LED's glow: the same size whatever its depth, measured with ±0.15 px of noise.
        let led = |t: usize, m: usize, _: f64| {
            let bit = ((2 * t + m) as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 63;
            [6.0, 5.0][m] + if bit == 1 { 0.15 } else { -0.15 }
        };
        assert!(
            matches!(cue(&take(led)), Err(SizeCueOutcome::Rejected { ratio }) if ratio > 1.0),
            "{:?}",
            cue(&take(led)).map(|c| c.outcome())
        );
    }

    #[test]
    fn no_calibration_without_radii_in_the_init_pose_or_on_tiny_markers() {
        let mut tk = take(|_, _, r| r);
        for row in tk.radii.iter_mut().take(10) {
            *row = vec![None, None];
        }
        assert!(matches!(cue(&tk), Err(SizeCueOutcome::Uncalibrated)));
        assert!(
            matches!(
                cue(&take(|_, _, r| r / 3.0)),
                Err(SizeCueOutcome::Uncalibrated)
            ),
            "2 px markers"
        );
    }
}
