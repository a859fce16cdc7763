//! The solve itself: depth scale, per-limb depth candidates (ray–sphere under perspective,
//! Taylor's ±sqrt((sL)² − l²) in the orthographic limit), sign decision, exact reconstruction,
//! confidences and angles.

use crate::body::{self, BodyIndex, Role, SolverLimb};
use crate::floor::{self, Floor, Foot};
use crate::refine;
use crate::signs::{self, GroupLimb, MAX_GROUP};
use crate::size::{SizeCue, SizeCueOutcome};
use crate::smooth;
use crate::{LimbAngles, LowConfidenceRun, RunReason, Smoothing, SolveConfig, SolveError};
use monocap_core::MarkerSet;
use monocap_core::angles::{depth_deg, in_plane_deg};
use monocap_core::glam::DVec3;
use monocap_track::{TrackState, Tracks};

/// Focal length standing in for "infinite" in the orthographic mode: at 10⁶ px the actor is
/// kilometres away and perspective differences between limbs vanish below 10⁻⁴.
pub const ORTHO_FOCAL_PX: f64 = 1e6;
/// The root depth (m) reported in orthographic mode at the init frame, where the true depth is
/// unknown: a typical distance for a full-body shot.
pub const ORTHO_NOMINAL_DEPTH_M: f64 = 3.5;
/// Period (s) below which the root-depth curve is smoothed away: walking toward the camera is
/// slow next to the limbs' swings, which move the per-frame depth bounds at 1–2 Hz. Measured
/// over 0.6–2 s: 0.8 s was best on walk and hop and level elsewhere (walk depth MAE 9.8° at
/// 0.6 s, 6.5° at 0.8 s, 12.2° at 1.5 s; the solve is sensitive to it, see the bench notes).
pub const DEPTH_SMOOTHING_PERIOD_S: f64 = 0.8;
/// Asymmetry of the depth envelope: bounds that the curve exceeds pull this much harder
/// (relative) than bounds it stays under, because every limb only gives an upper bound.
pub const ENVELOPE_ASYMMETRY: f64 = 0.99;
/// [`ENVELOPE_ASYMMETRY`] for the torso's midpoint bounds (marker sets without thighs): the
/// spine stretches by 2–5 %, so those "bounds" scatter on both sides of the true depth, and a
/// curve resting on their low excursions read the root near. Sixteen seeds, upper7 walk /
/// arms MPJPE mm at 0.2 px: 0.99 95.9 / 45.2, 0.95 79.2 / 44.6, **0.9 75.7 / 44.4**, 0.8
/// 79.4 / 44.2, 0.7 76.0 / 44.0; at 0.5 px 111.4 / 63.1 → 102.7 / 60.3 (0.7: walk 127.5).
/// The thighs' exact bounds keep 0.99 (0.9 there: full12 walk 30.0 → 36.0).
pub const MIDPOINT_ENVELOPE_ASYMMETRY: f64 = 0.9;
/// Seconds either side of a flight (both feet off the floor) where the root-depth curve may
/// turn corners ([`smooth::lower_envelope_kinks`]): the crouch before a take-off and the
/// landing (rounded to frames: 13 at 25 fps). Sixteen seeds, hop MPJPE: 0.24 s 40.3 mm, 0.32
/// s 40.7, 0.4 s 38.8, 0.48 s 37.5, 0.5 s 37.3, 0.6 s 37.2 (without: 62.4); no other scene has
/// a flight.
pub const KINK_WINDOW_S: f64 = 0.5;
/// The curvature (m/s², per frame² times fps²) below which a kink still costs its square:
/// larger, the corners stay rounded (0.6 m/s², with a 0.32 s window: hop 46.1 mm against 40.7
/// at 0.3).
pub const KINK_ACCEL_M_S2: f64 = 0.3;
/// Iterations of the asymmetric reweighting (it settles in well under this).
const ENVELOPE_ITERATIONS: usize = 25;
/// Outer iterations: depth scale → signs → reconstruction → perspective offsets → again.
const OUTER_ITERATIONS: usize = 3;
/// Rounds of group-wise coordinate descent over the sign groups.
const SIGN_ROUNDS: usize = 2;
/// A limb's sign may change between two frames only if at one of them its depth angle is
/// within this many degrees of the image plane (a fast forearm moves ~20°/frame at 25 fps, so
/// one of the two frames around a crossing is always within ~12°).
pub const SWITCH_MAX_DEG: f64 = 25.0;
/// Below this |depth angle| a wrong sign costs little, so the sign never lowers confidence.
pub const SIGN_FREE_DEG: f64 = 12.0;
/// Margin (cost units) at which the sign confidence reaches 63 %: about one wrong-sign kink.
pub const MARGIN_SCALE: f64 = 0.02;
/// Projected length exceeding the scaled length by this fraction halves the confidence.
pub const CLAMP_SCALE: f64 = 0.06;
/// Weight of the init-frame prior that every limb lies in the image plane (per unit z² of the
/// limb direction): the tracker's init pose is a T-pose facing the camera, and under
/// perspective the other solution of an off-centre limb is tilted by twice its off-axis angle.
pub const INIT_PLANE_WEIGHT: f64 = 10.0;
/// A frame counts as still in the init pose when no marker is farther than this (px) from its
/// init position: a few times the tracking noise, far below any real movement.
pub const INIT_STILL_PX: f64 = 2.0;
/// Limb-frames under this confidence are listed as low-confidence runs.
pub const LOW_CONFIDENCE: f64 = 0.5;
/// Low-confidence runs separated by at most this many frames are merged into one.
pub const RUN_MERGE_GAP: usize = 2;

/// Camera model for the solve: focal length (px) and principal point.
#[derive(Clone, Copy, Debug)]
struct Intrinsics {
    focal: f64,
    cx: f64,
    cy: f64,
    ortho: bool,
}

/// Everything a solve keeps for re-solving after a flip.
#[derive(Clone, Debug)]
pub(crate) struct Inputs {
    pub tracks: Tracks,
    pub set: MarkerSet,
    pub lengths: Vec<f64>,
}

/// The numeric core's output before the skeleton is built.
pub(crate) struct Core {
    pub limbs: Vec<SolverLimb>,
    pub joints: Vec<Vec<DVec3>>,
    pub signs: Vec<Vec<i8>>,
    pub confidence: Vec<Vec<f64>>,
    pub runs: Vec<LowConfidenceRun>,
    pub angles: Vec<LimbAngles>,
    pub px_per_m_init: f64,
    pub root_depth_m: Vec<f64>,
    pub lengths_m: Vec<f64>,
    pub size_cue: SizeCueOutcome,
    /// Per frame per limb: by what fraction the limb, both markers seen, looks longer than it
    /// can be in the final reconstruction ([`unexplained`]; empty in the orthographic mode).
    pub excess: Vec<Vec<f64>>,
    /// What the final reconstruction leaves unexplained ([`unexplained`]).
    pub implausibility: f64,
}

fn track_weight(s: TrackState) -> f64 {
    match s {
        TrackState::Tracked | TrackState::Manual => 1.0,
        TrackState::Predicted => 0.6,
        TrackState::Occluded => 0.3,
        TrackState::Lost => 0.0,
    }
}

/// What a group's sign solve reads besides the candidates: which limbs are active and the
/// other limbs' signs.
type GroupInputs = (Vec<bool>, Vec<Vec<usize>>);

pub(crate) fn run(
    inputs: &Inputs,
    config: &SolveConfig,
    progress: &mut dyn FnMut(f64),
) -> Result<Core, SolveError> {
    let Inputs {
        tracks,
        set,
        lengths,
    } = inputs;
    check(tracks, set, lengths, config)?;
    let n = tracks.frames.len();
    let nm = set.markers.len();
    // 2-D points, smoothed if asked.
    let mut pts: Vec<Vec<[f64; 2]>> = tracks
        .frames
        .iter()
        .map(|f| f.iter().map(|p| [p.x, p.y]).collect())
        .collect();
    if let Smoothing::Butterworth { cutoff_hz } = config.smoothing {
        for m in 0..nm {
            for c in 0..2 {
                let v: Vec<f64> = pts.iter().map(|f| f[m][c]).collect();
                let s = smooth::butterworth_filtfilt(&v, tracks.fps, cutoff_hz);
                for (f, x) in pts.iter_mut().zip(s) {
                    f[m][c] = x;
                }
            }
        }
    }
    let states: Vec<Vec<TrackState>> = tracks
        .frames
        .iter()
        .map(|f| f.iter().map(|p| p.state).collect())
        .collect();
    let init = config.init_frame.min(n - 1);
    // Radii only where the marker was measured (a gap filled by interpolation has none).
    let radii: Vec<Vec<Option<f64>>> = tracks
        .frames
        .iter()
        .map(|f| {
            f.iter()
                .map(|p| p.radius_px.filter(|_| p.state.is_measured()))
                .collect()
        })
        .collect();

    // The trees are linked at the measured init pose, not the smoothed one: the limbs a take's
    // sign fixes name ([`crate::limb_names`], from the tracks' own init frame) are then the
    // limbs of every solve of it, smoothed or not (a near tie of distances could link at
    // another marker after smoothing, and a fix naming the link limb no longer applied).
    let raw_init: Vec<[f64; 2]> = tracks.frames[init].iter().map(|p| [p.x, p.y]).collect();
    let (limbs, root) = solver_limbs(set, &raw_init, lengths);
    let order = bfs_order(root, &limbs, nm);

    // Pixels → metres at the init frame, from the limbs of known proportion.
    let (mut px, mut m) = (0.0, 0.0);
    for l in &limbs {
        if let Some(r) = body::height_ratio(l.role) {
            px += l.length_px;
            m += r * config.height_m;
        }
    }
    if m <= 0.0 {
        return Err(SolveError::Input(format!(
            "marker set {}: no upper arm, forearm, thigh or shank limb to scale by (names like \
             l_shoulder → l_elbow)",
            set.name
        )));
    }
    let px_per_m = px / m;
    let len_m: Vec<f64> = limbs.iter().map(|l| l.length_px / px_per_m).collect();

    let intr = match config.fov_deg {
        Some(fov) => Intrinsics {
            focal: 0.5 * f64::from(config.image_size.1) / (0.5 * fov.to_radians()).tan(),
            cx: 0.5 * (f64::from(config.image_size.0) - 1.0),
            cy: 0.5 * (f64::from(config.image_size.1) - 1.0),
            ortho: false,
        },
        None => Intrinsics {
            focal: ORTHO_FOCAL_PX,
            cx: 0.5 * (f64::from(config.image_size.0) - 1.0),
            cy: 0.5 * (f64::from(config.image_size.1) - 1.0),
            ortho: true,
        },
    };
    let rays: Vec<Vec<DVec3>> = pts
        .iter()
        .map(|f| {
            f.iter()
                .map(|p| {
                    DVec3::new(
                        (p[0] - intr.cx) / intr.focal,
                        -(p[1] - intr.cy) / intr.focal,
                        -1.0,
                    )
                })
                .collect()
        })
        .collect();

    // Frames still in the init pose: every marker within INIT_STILL_PX of where it was.
    let still: Vec<bool> = pts
        .iter()
        .map(|f| {
            f.iter()
                .zip(&pts[init])
                .all(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]) <= INIT_STILL_PX)
        })
        .collect();
    // The thighs (and the upper arms) bound the root depth when the set has thighs, else the
    // torso segments do.
    let bound_kind = if limbs.iter().any(|l| matches!(l.role, Role::Thigh { .. })) {
        DepthBound::Exact
    } else {
        DepthBound::Midpoint
    };
    let mut feet = find_feet(&limbs, root, n);
    let torso = find_torso(set);
    let measured_m: Vec<Vec<bool>> = states
        .iter()
        .map(|f| f.iter().map(|s| s.is_measured()).collect())
        .collect();
    // Per foot per frame: its chain seen, the root and every marker down to the foot (the
    // floor is fitted to those frames' stances).
    let chain_seen: Vec<Vec<bool>> = feet
        .iter()
        .map(|f| {
            measured_m
                .iter()
                .map(|row| row[root] && f.chain.iter().all(|&i| row[limbs[i].child]))
                .collect()
        })
        .collect();
    let index = BodyIndex::new(&limbs, set);
    let groups = make_groups(&limbs);
    let forced = forced_bits(config, &limbs, n)?;
    let lambda = (DEPTH_SMOOTHING_PERIOD_S * tracks.fps / std::f64::consts::TAU).powi(4);

    // Depth of every marker relative to the root, per frame (0 at first).
    let mut rel_depth = vec![vec![0.0; nm]; n];
    let mut signs_bits = vec![vec![0usize; limbs.len()]; n];
    let mut margins = vec![vec![f64::INFINITY; limbs.len()]; n];
    let mut joints = vec![vec![DVec3::ZERO; nm]; n];
    let mut clamp = vec![vec![0.0; limbs.len()]; n];
    let mut z0 = vec![0.0; n];
    let mut gap = vec![vec![0.0; limbs.len()]; n];
    let mut size_outcome = SizeCueOutcome::Off;
    // Progress: each outer pass and the refinement are a unit of work each.
    let units = (OUTER_ITERATIONS + usize::from(config.refine)) as f64;
    for outer in 0..OUTER_ITERATIONS {
        // 1. Root depth: a limb of length L reaches the child's ray only if its parent is
        // within L of it, which bounds the parent's depth; the root is at most that plus the
        // parent's depth offset from the root (see `depth_bound`).
        let bounds = |arm_slack: &dyn Fn(usize) -> f64| {
            root_depth_bounds(
                bound_kind,
                &limbs,
                &rays,
                &rel_depth,
                &len_m,
                &measured_m,
                arm_slack,
            )
        };
        let (y, w) = bounds(&|_| ARM_BOUND_SLACK_M);
        if w.iter().all(|v| *v == 0.0) {
            return Err(SolveError::Input(
                "no frame has a measured limb to estimate the depth from".into(),
            ));
        }
        // The floor, from the standing feet of the previous pass's reconstruction. Not in the
        // orthographic mode: its rays are parallel, so a sign moves a foot in depth only, never
        // up or down, and the floor's cost would only break ties at random.
        // The previous pass's joint depths, read by the floor's contacts and the stand (step 3b).
        let prev_depth = (outer > 0).then(|| depths(&joints));
        let floor_fit = if let Some(depth) = prev_depth
            .as_ref()
            .filter(|_| config.floor_contact && !intr.ortho)
        {
            floor::mark_contacts(&mut feet, &rays, depth, &measured_m, tracks.fps);
            floor::fit_floor(&feet, &joints, &chain_seen)
        } else {
            None
        };
        // Around a jump the root's pace changes within a frame or two (take-off, landing), and
        // a smooth curve rounds those corners: the hop's root read 5–6 % near in the crouch
        // before each take-off, where both thighs are out of the image plane and no bound is
        // tight, and the sign solve mirrored a thigh there. So within KINK_WINDOW_S of a
        // flight (both feet off the floor in the previous pass) the curve may turn corners.
        // The flights are read from a reconstruction that had the floor's help (the second
        // pass's, on the third): the first pass's feet are too rough (hop 53.3 mm with them,
        // 37.3 with the second pass's). No floor (ground contact off, orthographic, too few
        // standing frames to fit one): no flights, and the curve stays smooth.
        let kinks = match floor_fit.as_ref().filter(|_| outer >= 2) {
            Some(fl) => {
                let air = floor::flights(&feet, fl, &joints, tracks.fps);
                let k = (KINK_WINDOW_S * tracks.fps).round() as usize;
                (0..n)
                    .map(|t| air[t.saturating_sub(k)..(t + k + 1).min(n)].contains(&true))
                    .collect()
            }
            None => Vec::new(),
        };
        let kink = KINK_ACCEL_M_S2 / (tracks.fps * tracks.fps);
        let asymmetry = match bound_kind {
            DepthBound::Exact => ENVELOPE_ASYMMETRY,
            DepthBound::Midpoint => MIDPOINT_ENVELOPE_ASYMMETRY,
        };
        let depth_curve = |y: &[f64], w: &[f64], holds: &[f64]| {
            let mut z = smooth::lower_envelope_held(
                y,
                w,
                (lambda, asymmetry, ENVELOPE_ITERATIONS),
                (&kinks, kink),
                holds,
            );
            // The init frame is where the lengths were measured (the caller's `lengths` come from
            // `config.init_frame`), so there the root stands at the depth that makes them hold
            // exactly; the envelope of noisy per-frame bounds sits 0.5–2.2 % nearer (it rests on
            // their low excursions), and a near root reads every in-plane limb that much
            // foreshortened. So the whole curve is scaled to meet that depth at the init frame. The
            // cost: in a stride, with fewer tight bounds than the standing T-pose, the root now
            // reads 1–3 % far, so more limb-frames are clamped (low-confidence runs on the seed-7
            // occlusion scene 11 → 17). Only with the thighs' bound: the torso's (upper7) errs by
            // the spine's own stretch, 2–5 % in a walk, and scaled so it measured far worse (upper7
            // walk MPJPE 102 → 154 mm). Not in the orthographic mode, whose root depth is a scale
            // (measured worse there: sign 83 → 79 %).
            if bound_kind == DepthBound::Exact && !intr.ortho && z[init] > 0.0 {
                let k = intr.focal / px_per_m / z[init];
                for v in z.iter_mut() {
                    *v *= k;
                }
            }
            z
        };
        z0 = depth_curve(&y, &w, &[]);

        let root_est: Vec<DVec3> = (0..n).map(|t| rays[t][root] * z0[t]).collect();
        let stepping = floor::stepping(&feet, (STEP_WINDOW_S * tracks.fps).round() as usize, n);
        let ground = floor_fit.as_ref().map(|f| Ground {
            floor: f,
            feet: &feet,
            stepping: &stepping,
            root: &root_est,
            len: &len_m,
        });

        // 2. Candidates per limb-frame: near (+) and far (−) child positions.
        let est: Vec<Vec<DVec3>> = (0..n)
            .map(|t| {
                (0..nm)
                    .map(|mk| rays[t][mk] * (z0[t] - rel_depth[t][mk]))
                    .collect()
            })
            .collect();
        let mut cand = vec![vec![[DVec3::ZERO; 2]; limbs.len()]; n];
        for (i, l) in limbs.iter().enumerate() {
            let parents: Vec<DVec3> = est.iter().map(|e| e[l.parent]).collect();
            let sols = limb_solutions(&parents, &rays, l.child, len_m[i], config, tracks.fps);
            for t in 0..n {
                let p = parents[t];
                cand[t][i] = [
                    (sols[t].0 - p).normalize_or_zero(),
                    (sols[t].1 - p).normalize_or_zero(),
                ];
            }
        }
        for t in 0..n {
            for i in 0..limbs.len() {
                gap[t][i] = cand[t][i][0].angle_between(cand[t][i][1]);
            }
        }
        // The markers' apparent sizes, calibrated on this pass's init-pose reconstruction. Not
        // in the orthographic mode, whose distances are a scale, not metres.
        let pairs: Vec<(usize, usize)> = limbs.iter().map(|l| (l.parent, l.child)).collect();
        let cue = if config.size_cue && !intr.ortho {
            SizeCue::new(&radii, &est, &still, &pairs, |t, i| {
                let p = est[t][limbs[i].parent];
                cand[t][i].map(|d| p + d * len_m[i])
            })
        } else {
            Err(SizeCueOutcome::Off)
        };
        size_outcome = match &cue {
            Ok(c) => c.outcome(),
            Err(o) => *o,
        };
        let cue = cue.ok();
        let mut size_cost = vec![vec![[0.0f64; 2]; limbs.len()]; n];
        if let Some(cue) = &cue {
            for t in 0..n {
                for (i, l) in limbs.iter().enumerate() {
                    let p = est[t][l.parent];
                    for b in 0..2 {
                        size_cost[t][i][b] = cue.limb_cost(
                            (l.parent, radii[t][l.parent]),
                            (l.child, radii[t][l.child]),
                            p,
                            p + cand[t][i][b] * len_m[i],
                        );
                    }
                }
            }
        }
        // 3. Signs, group by group. Margins (the confidences) are only read after the last
        // outer iteration, so earlier solves skip the backward pass that yields them. A group
        // whose inputs — the other limbs' signs and which limbs are active — are what they were
        // at its last solve in this iteration would get the same answer, so it is not re-solved.
        let want_margins = outer + 1 == OUTER_ITERATIONS;
        let mut active = vec![false; limbs.len()];
        let mut last_inputs: Vec<Option<GroupInputs>> = vec![None; groups.len()];
        // A pass's sign solves are most of its time.
        let solves = (SIGN_ROUNDS * groups.len()).max(1) as f64;
        for round in 0..SIGN_ROUNDS {
            for (gi, g) in groups.iter().enumerate() {
                let done = (round * groups.len() + gi) as f64 / solves;
                progress((outer as f64 + 0.9 * done) / units);
                for &i in g {
                    active[i] = true;
                }
                let others: Vec<Vec<usize>> = signs_bits
                    .iter()
                    .map(|f| {
                        f.iter()
                            .enumerate()
                            .map(|(i, b)| if g.contains(&i) { 0 } else { *b })
                            .collect()
                    })
                    .collect();
                let inputs = (active.clone(), others);
                if last_inputs[gi].as_ref() == Some(&inputs) {
                    continue;
                }
                last_inputs[gi] = Some(inputs);
                let sol = solve_signs(
                    g,
                    &cand,
                    &gap,
                    &signs_bits,
                    &forced,
                    &index,
                    &limbs,
                    &active,
                    &states,
                    &still,
                    ground.as_ref(),
                    want_margins,
                    &size_cost,
                );
                for t in 0..n {
                    for (j, &i) in g.iter().enumerate() {
                        signs_bits[t][i] = (sol.states[t] >> j) & 1;
                        if want_margins {
                            margins[t][i] = sol.margin[t][j];
                        }
                    }
                }
            }
        }
        // 3b. For the last reconstruction, the root depth of a stand on a straight leg with
        // both thighs out of the image plane (see STAND_ARM_SLACK_M): the upper arms' bounds
        // nearly as they are, and the depth held still. Not for the sign solve, which
        // measured worse with it.
        if outer + 1 == OUTER_ITERATIONS
            && let Some(depth) = &prev_depth
            && bound_kind == DepthBound::Exact
            && !intr.ortho
        {
            // Where the actor stands, read from the previous pass's reconstruction.
            let stand = floor::standing(&feet, root, &rays, depth, &measured_m, &still, tracks.fps);
            let held: Vec<bool> = (0..n)
                .map(|t| {
                    stand[t]
                        && thighs_off_plane(&limbs, &joints[t], &rays[t])
                        && on_a_straight_leg(&index, &limbs, &joints[t])
                })
                .collect();
            if held.contains(&true) {
                let (y, w) = bounds(&|t| {
                    if held[t] {
                        STAND_ARM_SLACK_M
                    } else {
                        ARM_BOUND_SLACK_M
                    }
                });
                let holds: Vec<f64> = held
                    .windows(2)
                    .map(|p| if p[0] && p[1] { lambda } else { 0.0 })
                    .collect();
                z0 = depth_curve(&y, &w, &holds);
            }
        }
        // 4. Reconstruction with the chosen signs, limb by limb down the tree.
        let mut p = vec![vec![DVec3::ZERO; nm]; n];
        let mut placed = vec![false; nm];
        for t in 0..n {
            p[t][root] = rays[t][root] * z0[t];
        }
        placed[root] = true;
        let mut leaning: Option<Vec<f64>> = None;
        let mut line_fixed: Option<usize> = None;
        for &i in &order {
            let l = &limbs[i];
            let parents: Vec<DVec3> = p.iter().map(|f| f[l.parent]).collect();
            let sols = limb_solutions(&parents, &rays, l.child, len_m[i], config, tracks.fps);
            for t in 0..n {
                if line_fixed != Some(i) {
                    p[t][l.child] = if signs_bits[t][i] == 0 {
                        sols[t].0
                    } else {
                        sols[t].1
                    };
                }
                clamp[t][i] = sols[t].2;
            }
            if outer > 0
                && let Some(tr) = &torso
                && let Some(k) = tr.shoulders.iter().position(|&sh| sh == l.child)
                && matches!(l.role, Role::Torso { .. })
                && tr.hips.iter().all(|&h| placed[h])
            {
                // The lean from motion needs metric depth, which the orthographic model lacks
                // (its root depth is a scale, not a distance). Once per pass: the hips are
                // placed before either shoulder.
                let leaning = leaning.get_or_insert_with(|| {
                    if intr.ortho {
                        vec![0.0; n]
                    } else {
                        let hips: Vec<DVec3> = p
                            .iter()
                            .map(|f| {
                                tr.hips.iter().map(|&h| f[h]).sum::<DVec3>() / tr.hips.len() as f64
                            })
                            .collect();
                        let facing: Vec<f64> = p
                            .iter()
                            .map(|f| facing_depth(f[tr.hips[0]] - f[tr.hips[1]]))
                            .collect();
                        lean_from_motion(&hips, &facing, &stepping, tracks.fps)
                    }
                });
                let [sh, other] = [tr.shoulders[k], tr.shoulders[1 - k]];
                if let Some(mid) =
                    shoulder_centre_depth(&p, tr, &rays, &signs_bits, i, init, leaning)
                {
                    // Where the shoulder line hangs from this shoulder, both shoulders are
                    // placed about that centre at once (symmetric_line); otherwise this one
                    // keeps the previous pass's depth difference from the other.
                    if let Some(j) = limbs
                        .iter()
                        .position(|m| m.parent == sh && m.child == other)
                    {
                        symmetric_line(
                            &mut p,
                            [sh, other],
                            &mid,
                            &rays,
                            len_m[j],
                            &signs_bits,
                            j,
                            config,
                            tracks.fps,
                        );
                        line_fixed = Some(j);
                    } else {
                        for t in 0..n {
                            // depth(other) − depth(sh)
                            let twist = joints[t][sh].z - joints[t][other].z;
                            p[t][sh] = rays[t][sh] * (mid[t] - 0.5 * twist);
                        }
                    }
                }
            }
            placed[l.child] = true;
        }
        for t in 0..n {
            for mk in 0..nm {
                if !placed[mk] {
                    p[t][mk] = rays[t][mk] * z0[t];
                }
                rel_depth[t][mk] = z0[t] - (-p[t][mk].z);
            }
        }
        joints = p;
    }

    // Confidences and runs.
    let mut confidence = vec![vec![0.0; limbs.len()]; n];
    let mut reasons = vec![vec![RunReason::Sign; limbs.len()]; n];
    for t in 0..n {
        for (i, l) in limbs.iter().enumerate() {
            let c_sign = if gap[t][i] < 2.0 * SIGN_FREE_DEG.to_radians() {
                1.0
            } else {
                1.0 - (-margins[t][i] / MARGIN_SCALE).exp()
            };
            let c_clamp = (-(clamp[t][i] / CLAMP_SCALE).powi(2) * std::f64::consts::LN_2).exp();
            let c_track = track_weight(states[t][l.parent]).min(track_weight(states[t][l.child]));
            let (c, r) = [
                (c_sign, RunReason::Sign),
                (c_clamp, RunReason::Clamped),
                (c_track, RunReason::Tracking),
            ]
            .into_iter()
            .fold(
                (2.0, RunReason::Sign),
                |acc, x| if x.0 < acc.0 { x } else { acc },
            );
            confidence[t][i] = c;
            reasons[t][i] = r;
        }
    }
    let runs = low_confidence_runs(&confidence, &reasons, &limbs, set);

    progress(OUTER_ITERATIONS as f64 / units);
    if config.refine {
        refine_joints(
            &mut joints,
            &mut z0,
            &rays,
            &limbs,
            &len_m,
            &feet,
            &measured_m,
            torso.as_ref(),
            tracks.fps,
            (init, root),
            intr.focal,
            &mut |f| progress((OUTER_ITERATIONS as f64 + f) / units),
        );
    }
    progress(1.0);
    let (excess, implausibility) = if intr.ortho {
        (Vec::new(), 0.0)
    } else {
        unexplained(
            &joints,
            &rays,
            (&limbs, &len_m),
            &measured_m,
            (&feet, &chain_seen),
            tracks.fps,
            config.floor_contact,
        )
    };

    // Orthographic mode: put the root at a nominal depth that follows the scale change.
    if intr.ortho {
        let z_init = z0[init];
        for t in 0..n {
            let nominal = ORTHO_NOMINAL_DEPTH_M * z0[t] / z_init;
            let shift = z0[t] - nominal;
            for p in joints[t].iter_mut() {
                p.z += shift;
            }
        }
        for z in z0.iter_mut() {
            *z = ORTHO_NOMINAL_DEPTH_M * *z / z_init;
        }
    }

    let mut angles = Vec::with_capacity(n * set.limbs.len());
    for t in 0..n {
        for (k, l) in set.limbs.iter().enumerate() {
            let (a, b) = (pts[t][l.parent], pts[t][l.child]);
            angles.push(LimbAngles {
                frame: t,
                limb: k,
                in_plane_deg: in_plane_deg(b[0] - a[0], b[1] - a[1]),
                depth_deg: depth_deg(joints[t][l.child] - joints[t][l.parent]),
            });
        }
    }
    let signs = signs_bits
        .iter()
        .map(|f| f.iter().map(|b| if *b == 0 { 1 } else { -1 }).collect())
        .collect();
    Ok(Core {
        limbs,
        joints,
        signs,
        confidence,
        runs,
        angles,
        px_per_m_init: px_per_m,
        root_depth_m: z0,
        lengths_m: len_m,
        size_cue: size_outcome,
        excess,
        implausibility,
    })
}

/// What a reconstruction leaves unexplained: per frame per limb, by what fraction a limb with
/// both markers seen looks longer than it can be from where its parent was put (0 where it
/// fits), and a total: those fractions squared, plus (with ground contact) the floor cost of
/// the standing feet on a floor fitted to this reconstruction. A stance solved with its legs
/// mirrored in depth puts the body too far for its own limbs and its feet off the floor the
/// other stances show: the `occlusion` walk's closing stand from a yaw of −50° scores 1.96
/// as first solved (MPJPE 137 mm) and 0.25 with the left thigh flipped (56 mm).
fn unexplained(
    joints: &[Vec<DVec3>],
    rays: &[Vec<DVec3>],
    (limbs, len_m): (&[SolverLimb], &[f64]),
    measured: &[Vec<bool>],
    (feet, chain_seen): (&[Foot], &[Vec<bool>]),
    fps: f64,
    floor_contact: bool,
) -> (Vec<Vec<f64>>, f64) {
    let excess: Vec<Vec<f64>> = (0..joints.len())
        .map(|t| {
            limbs
                .iter()
                .zip(len_m)
                .map(|(l, &len)| {
                    if l.set_limb.is_none() || !(measured[t][l.parent] && measured[t][l.child]) {
                        return 0.0;
                    }
                    ray_sphere(joints[t][l.parent], rays[t][l.child], len).2
                })
                .collect()
        })
        .collect();
    let mut cost: f64 = excess.iter().flatten().map(|e| e * e).sum();
    if floor_contact {
        let mut feet = feet.to_vec();
        floor::mark_contacts(&mut feet, rays, &depths(joints), measured, fps);
        if let Some(fl) = floor::fit_floor(&feet, joints, chain_seen) {
            for f in &feet {
                for (t, _) in f.contact.iter().enumerate().filter(|(_, c)| **c) {
                    cost += fl.cost(joints[t][f.marker]);
                }
            }
        }
    }
    (excess, cost)
}

fn check(
    tracks: &Tracks,
    set: &MarkerSet,
    lengths: &[f64],
    config: &SolveConfig,
) -> Result<(), SolveError> {
    let bad = |m: String| Err(SolveError::Input(m));
    if tracks.frames.is_empty() {
        return bad("the tracks have no frames".into());
    }
    if !(tracks.fps > 0.0 && tracks.fps.is_finite()) {
        return bad(format!("frame rate {} is not positive", tracks.fps));
    }
    let names: Vec<&str> = set.markers.iter().map(|m| m.name.as_str()).collect();
    if tracks
        .markers
        .iter()
        .map(String::as_str)
        .ne(names.iter().copied())
    {
        return bad(format!(
            "the tracks' markers ({}) are not the marker set {}'s ({})",
            tracks.markers.join(", "),
            set.name,
            names.join(", ")
        ));
    }
    for (f, row) in tracks.frames.iter().enumerate() {
        if row.len() != names.len() {
            return bad(format!(
                "frame {f} has {} points for {} markers",
                row.len(),
                names.len()
            ));
        }
        if let Some((m, _)) = row
            .iter()
            .enumerate()
            .find(|(_, p)| !(p.x.is_finite() && p.y.is_finite()))
        {
            return bad(format!(
                "frame {f} marker {}: position is not finite",
                names[m]
            ));
        }
    }
    if lengths.len() != set.limbs.len() {
        return bad(format!(
            "{} limb lengths for the {} limbs of {}",
            lengths.len(),
            set.limbs.len(),
            set.name
        ));
    }
    if let Some((i, l)) = lengths
        .iter()
        .enumerate()
        .find(|(_, l)| !(**l > 0.0 && l.is_finite()))
    {
        return bad(format!(
            "limb {i} has length {l} px; lengths must be positive"
        ));
    }
    if !(0.3..=3.0).contains(&config.height_m) {
        return bad(format!("height {} m is outside 0.3..=3 m", config.height_m));
    }
    if let Some(f) = config.fov_deg.filter(|f| !(1.0..=170.0).contains(f)) {
        return bad(format!("field of view {f}° is outside 1..=170°"));
    }
    if config.image_size.0 == 0 || config.image_size.1 == 0 {
        return bad("image size must be non-zero".into());
    }
    set.check_forest()
        .map_err(|e| SolveError::Input(format!("marker set {}: {e}", set.name)))?;
    Ok(())
}

/// Slack (m) on an upper arm's bound of the root depth before it joins the thighs'. Upper arms
/// are rigid too, and where neither thigh is near perpendicular to its ray (a stand off the
/// optical axis, a crouch) the thighs' bounds are loose and the root drifts far on them: the
/// `occlusion` walk's root read 1.06 × its true depth over the stand that ends it. But an
/// arm's bound is its shoulder's, carried to the root by the shoulders' depth offset from the
/// previous pass, which misses a forward lean by up to ~10 cm (in the hop's crouches a bound
/// 4–10 % under the truth, and the thighs flipped). Sixteen seeds, MPJPE mm walk / walk2 / hop
/// / arms / occlusion at 0.2 px, then 0.5 px: without the arms 30.8 / 33.4 / 36.3 / 16.7 /
/// 57.3 and 40.9 / 47.3 / 50.1 / 32.8 / 71.3; with 0.3 m 30.1 / 33.5 / 33.6 / 16.7 / 50.0 and
/// 40.7 / 47.3 / 50.9 / 32.8 / 64.1; a relative slack instead (4 %) 29.4 / 33.7 / 34.6 / 16.7 /
/// 49.7, but at 0.5 px the hop 62.1 and walk2 57.4 (eight seeds).
pub const ARM_BOUND_SLACK_M: f64 = 0.3;

/// The upper arms' slack (m) on the root depth's bound over a stand ([`floor::standing`]) on a
/// straight leg with both thighs out of the image plane, for the last reconstruction. Standing
/// still and upright, the actor does not lean into a stride, so the shoulders' depth offset is
/// good to a few centimetres; and with the thighs' bounds loose, the root otherwise rises
/// toward the slack: the `occlusion` walk's closing stand read 1.03–1.06 × its true depth, and
/// that alone cost ~6 mm of MPJPE (the true depth there: 43.5 → 37.2 mm). Over those frames
/// the depth is also held still (a first-difference weight equal to the smoothing's). Sixteen
/// seeds, MPJPE mm walk / walk2 / hop / arms / occlusion at 0.2 px: without 30.0 / 33.4 / 34.0
/// / 16.7 / 43.5; **with 29.8 / 33.4 / 33.7 / 16.7 / 39.6** (32 seeds: occlusion 42.95 →
/// 39.0); slack 0.1 m: 29.6 / 33.4 / 33.7 / 16.7 / 39.3, 0.2: occlusion 39.9, 0.3 (the hold
/// alone): 40.5. At 0.5 px 40.6 / 47.3 / 51.4 / 32.9 / 62.0 → 40.3 / 47.3 / 51.4 / 33.1 /
/// 59.3. Through the real tracker walk 26.5 → 26.7, dropout 49.9 → 50.5, the rest unchanged
/// (with 0.1 m: walk 27.3, dropout 51.4: the front view's stand has its legs in the plane,
/// where a root a few tenths of a per cent near gives them depth). Without the straight leg,
/// the tracked `hop`'s crouch took the bound (29.2 → 30.7 mm); over every stand, thighs in the
/// plane or not, the hold cost the `arms` scene 0.9 mm; a smaller slack over the stands in
/// every pass, so that the signs see it too, measured 42.1 mm on the occlusion walk (its sign
/// 93.5 → 92.3 %: the sign solve is tuned to the root it has). The guards' thresholds matter
/// little: thighs out of the plane by 5° / 15° instead of 10°, occlusion 39.5 / 39.7 mm; a
/// straight knee under 10° / 20° instead of 15°, every figure the same.
pub const STAND_ARM_SLACK_M: f64 = 0.15;

/// A knee bent less than this (degrees) is straight: standing on it, the actor is upright, not
/// crouching (a crouch bends both knees 25–40° and leans the torso, and through the tracker
/// the `hop`'s crouch put the upper arms' bounds 2–7 % under the true depth).
pub const KNEE_STRAIGHT_DEG: f64 = 15.0;

/// A thigh this far (degrees) out of the plane perpendicular to its knee's ray bounds the root
/// depth loosely: its bound is 1 / cos of that above the truth (1.5 % at 10°).
pub const THIGH_OFF_PLANE_DEG: f64 = 10.0;

/// How a limb bounds the root depth.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum DepthBound {
    /// Exact: the parent lies within L of the child's ray, so its depth is at most
    /// `L / (|ray_p| sin φ)` (φ the angle between the two rays); root = that + the parent's
    /// offset. No assumption about the child's depth.
    Exact,
    /// The limb's midpoint is at most `F·L/l` deep (exact only for a limb near the optical axis;
    /// off-centre, a limb turned along its ray projects longer); root = that + the midpoint's
    /// offset, which reads the limb's own sign.
    Midpoint,
}

/// Which limbs bound the root depth, and how. The thighs, exactly: they are rigid, start at
/// the hips (so the offset is only the hip line's), and pass through the image plane at every
/// step of a walk and whenever the actor stands; the upper arms too, exactly, with a slack
/// ([`ARM_BOUND_SLACK_M`]). The torso segments are not rigid (hip to
/// shoulder varies by ±2–5 % in the CMU takes, and the init T-pose's torso is tilted 16° for
/// subject 01), so an envelope of their bounds was biased: hop root depth 8 % short. Measured
/// over noise seeds 1, 2, 3, 7 (depth MAE walk / hop / arms / occlusion): torso midpoint
/// bounds 8.6 / 13.5 / 8.7 / 14.7°, thighs exact 6.9 / 7.1 / 9.2 / 12.4°; thighs with the
/// midpoint bound 6.4 / 7.4 / 5.7 / 23.2° on seed 7 (the occlusion scene's three-quarter view
/// has limbs far off-centre). The torso stays as the fallback for sets without thighs
/// (upper7), with the midpoint bound, which measured better there (exact: walk 12.5° → 13.6°).
fn depth_kind(role: Role) -> Option<DepthBound> {
    match role {
        Role::Thigh { .. } | Role::UpperArm { .. } => Some(DepthBound::Exact),
        Role::Torso { .. } => Some(DepthBound::Midpoint),
        _ => None,
    }
}

/// The largest root depth limb `l` of length `len` allows in one frame (`rays` and the depth
/// offsets `rel` of that frame), if the limb's rays say anything.
fn depth_bound(
    kind: DepthBound,
    rays: &[DVec3],
    rel: &[f64],
    l: &SolverLimb,
    len: f64,
) -> Option<f64> {
    let (rp, rc) = (rays[l.parent], rays[l.child]);
    match kind {
        DepthBound::Exact => {
            // |rp × rc| / |rc| = |rp| sin φ.
            let d = rp.cross(rc).length() / rc.length();
            (d > 1e-12).then(|| len / d + rel[l.parent])
        }
        DepthBound::Midpoint => {
            // On the z = −1 plane the projected length is l / F.
            let lp = (rc - rp).truncate().length();
            let off = 0.5 * (rel[l.parent] + rel[l.child]);
            (lp > 1e-12).then(|| len / lp + off)
        }
    }
}

/// Per frame, the tightest bound any limb puts on the root depth and 1 where one did (0 and
/// the nearest frame's bound where none did): the thighs' (or the torso's) as they are, the
/// upper arms' slackened by `arm_slack(t)` m. `measured[t][m]`: marker m seen in frame t.
fn root_depth_bounds(
    kind: DepthBound,
    limbs: &[SolverLimb],
    rays: &[Vec<DVec3>],
    rel_depth: &[Vec<f64>],
    len_m: &[f64],
    measured: &[Vec<bool>],
    arm_slack: impl Fn(usize) -> f64,
) -> (Vec<f64>, Vec<f64>) {
    let n = rays.len();
    let mut y = vec![0.0; n];
    let mut w = vec![0.0; n];
    for t in 0..n {
        let (mut best, mut arm) = (f64::INFINITY, f64::INFINITY);
        for (i, l) in limbs.iter().enumerate() {
            if depth_kind(l.role) != Some(kind) || !(measured[t][l.parent] && measured[t][l.child])
            {
                continue;
            }
            if let Some(b) = depth_bound(kind, &rays[t], &rel_depth[t], l, len_m[i]) {
                if matches!(l.role, Role::UpperArm { .. }) {
                    arm = arm.min(b);
                } else {
                    best = best.min(b);
                }
            }
        }
        // An upper arm's bound counts where it is tighter than the thighs' by more than the
        // error of the shoulders' depth offset it carries; with no thigh measured it is the
        // only bound, taken as it is (slackened, the root would rest on the slack).
        best = if best.is_finite() {
            best.min(arm + arm_slack(t))
        } else {
            arm
        };
        if best.is_finite() {
            y[t] = best;
            w[t] = 1.0;
        }
    }
    // Frames without a bound take the nearest frame's value (the smoother ignores them).
    fill_missing(&mut y, &w);
    (y, w)
}

/// Whether every thigh of a reconstructed frame (`joints`, unit-depth `rays`) points more than
/// [`THIGH_OFF_PLANE_DEG`] out of the plane perpendicular to its knee's ray, so that no
/// thigh's bound on the root depth is tight there.
fn thighs_off_plane(limbs: &[SolverLimb], joints: &[DVec3], rays: &[DVec3]) -> bool {
    let limit = THIGH_OFF_PLANE_DEG.to_radians().sin();
    limbs
        .iter()
        .filter(|l| matches!(l.role, Role::Thigh { .. }))
        .all(|l| {
            let d = (joints[l.child] - joints[l.parent]).normalize_or_zero();
            d.dot(rays[l.child].normalize_or_zero()).abs() > limit
        })
}

/// Whether a reconstructed frame (`joints`) stands on a straight leg: some knee bent less than
/// [`KNEE_STRAIGHT_DEG`].
fn on_a_straight_leg(index: &BodyIndex, limbs: &[SolverLimb], joints: &[DVec3]) -> bool {
    let dir = |i: usize| joints[limbs[i].child] - joints[limbs[i].parent];
    (0..2).any(|s| match (index.thigh[s], index.shank[s]) {
        (Some(t), Some(k)) => dir(t).angle_between(dir(k)) < KNEE_STRAIGHT_DEG.to_radians(),
        _ => false,
    })
}

/// The solver's limbs, the set's (with their init lengths) then links joining its trees at
/// the init positions `init`, and the root marker.
pub(crate) fn solver_limbs(
    set: &MarkerSet,
    init: &[[f64; 2]],
    lengths: &[f64],
) -> (Vec<SolverLimb>, usize) {
    let mut limbs: Vec<SolverLimb> = set
        .limbs
        .iter()
        .zip(lengths)
        .enumerate()
        .map(|(i, (l, len))| SolverLimb {
            parent: l.parent,
            child: l.child,
            length_px: *len,
            role: body::role(&set.markers[l.parent].name, &set.markers[l.child].name),
            set_limb: Some(i),
        })
        .collect();
    let root = link_trees(set, init, &mut limbs);
    (limbs, root)
}

/// Adds links from the main tree to every other tree's root (nearest marker in the init frame)
/// and returns the main root: a marker called `hip`-something if one is a root, else the root
/// of the largest tree.
fn link_trees(set: &MarkerSet, init: &[[f64; 2]], limbs: &mut Vec<SolverLimb>) -> usize {
    let nm = set.markers.len();
    let mut parent = vec![None; nm];
    for l in limbs.iter() {
        parent[l.child] = Some(l.parent);
    }
    let root_of = |mut m: usize, parent: &[Option<usize>]| {
        let mut steps = 0;
        while let Some(p) = parent[m] {
            m = p;
            steps += 1;
            if steps > nm {
                break;
            }
        }
        m
    };
    let roots: Vec<usize> = (0..nm).filter(|&m| parent[m].is_none()).collect();
    let size = |r: usize| (0..nm).filter(|&m| root_of(m, &parent) == r).count();
    let main = roots
        .iter()
        .copied()
        .find(|&r| body::part(&set.markers[r].name).1 == "hip")
        .or_else(|| {
            roots
                .iter()
                .copied()
                .max_by_key(|&r| (size(r), usize::MAX - r))
        })
        .unwrap_or(0);
    let mut in_main: Vec<bool> = (0..nm).map(|m| root_of(m, &parent) == main).collect();
    for &r in &roots {
        if r == main {
            continue;
        }
        let d = |m: usize| (init[m][0] - init[r][0]).hypot(init[m][1] - init[r][1]);
        let Some(near) = (0..nm)
            .filter(|&m| in_main[m])
            .min_by(|&a, &b| d(a).total_cmp(&d(b)))
        else {
            continue;
        };
        limbs.push(SolverLimb {
            parent: near,
            child: r,
            length_px: d(near).max(1e-3),
            role: body::role(&set.markers[near].name, &set.markers[r].name),
            set_limb: None,
        });
        for m in 0..nm {
            if root_of(m, &parent) == r {
                in_main[m] = true;
            }
        }
    }
    main
}

/// Limb indices in an order where every limb's parent marker is placed before it.
fn bfs_order(root: usize, limbs: &[SolverLimb], nm: usize) -> Vec<usize> {
    let mut placed = vec![false; nm];
    placed[root] = true;
    let mut order = Vec::new();
    let mut done = vec![false; limbs.len()];
    loop {
        let mut progress = false;
        for (i, l) in limbs.iter().enumerate() {
            if !done[i] && placed[l.parent] {
                done[i] = true;
                placed[l.child] = true;
                order.push(i);
                progress = true;
            }
        }
        if !progress {
            break;
        }
    }
    order
}

/// The sign groups: lower body with the torso, upper body with the shoulders, merged when both
/// fit in one group; anything else in chunks of at most [`MAX_GROUP`].
fn make_groups(limbs: &[SolverLimb]) -> Vec<Vec<usize>> {
    let mut lower = Vec::new();
    let mut upper = Vec::new();
    let mut other = Vec::new();
    for (i, l) in limbs.iter().enumerate() {
        match l.role {
            Role::HipLine | Role::Torso { .. } | Role::Thigh { .. } | Role::Shank { .. } => {
                lower.push(i)
            }
            Role::ShoulderLine | Role::UpperArm { .. } | Role::Forearm { .. } => upper.push(i),
            Role::Other => other.push(i),
        }
    }
    let mut groups = Vec::new();
    if lower.len() + upper.len() <= MAX_GROUP {
        lower.extend(upper);
        groups.push(lower);
    } else {
        groups.push(lower);
        groups.push(upper);
    }
    groups.push(other);
    groups
        .into_iter()
        .filter(|g| !g.is_empty())
        .flat_map(|g| {
            g.chunks(MAX_GROUP)
                .map(<[usize]>::to_vec)
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Per frame per solver limb: `Some(bit)` when a flip forces that sign.
fn forced_bits(
    config: &SolveConfig,
    limbs: &[SolverLimb],
    n: usize,
) -> Result<Vec<Vec<Option<usize>>>, SolveError> {
    let mut f = vec![vec![None; limbs.len()]; n];
    for fs in &config.forced_signs {
        if fs.limb >= limbs.len() {
            return Err(SolveError::Input(format!(
                "forced sign for limb {} but the solver has {} limbs",
                fs.limb,
                limbs.len()
            )));
        }
        for row in f
            .iter_mut()
            .take(fs.last_frame.saturating_add(1).min(n))
            .skip(fs.first_frame)
        {
            row[fs.limb] = Some(if fs.sign >= 0 { 0 } else { 1 });
        }
    }
    Ok(f)
}

/// One group's sign Viterbi: acceleration tables from the candidates `cand`, switches allowed
/// where the candidates' angle `gap` is small, priors from the other limbs' `current` signs.
#[allow(clippy::too_many_arguments)]
fn solve_signs(
    group: &[usize],
    cand: &[Vec<[DVec3; 2]>],
    gap: &[Vec<f64>],
    current: &[Vec<usize>],
    forced: &[Vec<Option<usize>>],
    index: &BodyIndex,
    limbs: &[SolverLimb],
    active: &[bool],
    states: &[Vec<TrackState>],
    still: &[bool],
    ground: Option<&Ground<'_>>,
    margins: bool,
    size_cost: &[Vec<[f64; 2]>],
) -> signs::GroupSolution {
    let n = cand.len();
    let k = group.len();
    let s = 1usize << k;
    let mut accel: Vec<Vec<[f64; 8]>> = vec![vec![[0.0; 8]; n]; k];
    let mut may: Vec<Vec<bool>> = vec![vec![true; n]; k];
    let max_gap = 2.0 * SWITCH_MAX_DEG.to_radians();
    for (j, &i) in group.iter().enumerate() {
        if matches!(limbs[i].role, Role::Thigh { .. }) {
            add_crossing_acceleration(&mut accel[j], |t, b| cand[t][i][b], |t| gap[t][i]);
        } else {
            add_squared_acceleration(&mut accel[j], 1.0, |t, b| cand[t][i][b]);
        }
        if let Some(g) = ground {
            add_counter_swing(
                &mut accel[j],
                i,
                group,
                cand,
                current,
                index,
                limbs,
                active,
                g,
            );
        }
        let l = &limbs[i];
        if let Role::Forearm { left } = l.role
            && let Some(u) = index.upper_arm[usize::from(!left)]
        {
            add_elbow_smoothness(&mut accel[j], i, u, cand, current);
        }
        for t in 0..n.saturating_sub(1) {
            // The two solutions meet where the limb crosses the plane perpendicular to the
            // child's ray (the image plane in the orthographic limit).
            let near = |t: usize| gap[t][i] <= max_gap;
            let unsure =
                |t: usize| !(states[t][l.parent].is_measured() && states[t][l.child].is_measured());
            // A person's forced signs may change anywhere (a forced stretch that starts or
            // ends mid-swing, two of opposite signs meeting): without a switch there the group
            // had no path at all, and all its limbs came out "toward".
            let forced_edge = forced[t][i] != forced[t + 1][i];
            may[j][t] = near(t) || near(t + 1) || unsure(t) || unsure(t + 1) || forced_edge;
        }
    }
    let mut dirs: Vec<DVec3> = vec![DVec3::ZERO; limbs.len()];
    let mut unary = vec![vec![0.0; s]; n];
    let masked: Vec<bool> = active.to_vec();
    // Where the group holds none of the limbs the body frame is computed from, the frame is
    // the same for all of the group's states: computed once a frame.
    let frame_limbs = index.frame_limbs();
    let fixed_frame = frame_limbs
        .iter()
        .all(|&i| masked[i] && !group.contains(&i));
    for t in 0..n {
        for (i, d) in dirs.iter_mut().enumerate() {
            *d = cand[t][i][current[t][i]];
        }
        let frame = fixed_frame.then(|| index.frame(&dirs));
        for (st, u) in unary[t].iter_mut().enumerate() {
            let mut bad = false;
            for (j, &i) in group.iter().enumerate() {
                let bit = (st >> j) & 1;
                dirs[i] = cand[t][i][bit];
                if forced[t][i].is_some_and(|f| f != bit) {
                    bad = true;
                }
            }
            *u = if bad {
                f64::INFINITY
            } else {
                let mut c = match &frame {
                    Some(Some(fr)) => index.prior_in(&dirs, &masked, fr),
                    Some(None) => 0.0,
                    None => index.prior_masked(&dirs, &masked),
                };
                for (j, &i) in group.iter().enumerate() {
                    c += size_cost[t][i][(st >> j) & 1];
                }
                if let Some(g) = ground {
                    c += g.cost(t, &dirs, &masked);
                }
                if still[t] {
                    // The init pose is a T-pose facing the camera: every limb in the plane.
                    c += INIT_PLANE_WEIGHT * group.iter().map(|&i| dirs[i].z.powi(2)).sum::<f64>();
                }
                c
            };
        }
    }
    let gl: Vec<GroupLimb<'_>> = (0..k)
        .map(|j| GroupLimb {
            accel: &accel[j],
            may_switch: &may[j],
        })
        .collect();
    signs::solve_group_with(&gl, &unary, margins)
}

/// Weight of the elbow's bend (upper arm × forearm, unit directions: the hinge axis scaled by
/// the sine of the flexion) in the sign solve's acceleration, beside the forearm's own. An
/// elbow is a hinge: its flexion changes smoothly and its axis turns only with the humerus,
/// slowly. A forearm's mirror about the image plane bends the elbow back and forth and tilts
/// its axis as the upper arm swings, even where the forearm's direction itself moves as
/// smoothly as the truth's: the three-quarter `occlusion` walk's far forearm, whose mirror
/// switches at the same crossings, cost 1.3 % less acceleration than the truth (seed 1), and no
/// prior tells the two apart. Sixteen noise seeds at 0.2 px, MPJPE mm walk / walk2 / hop / arms
/// / occlusion: without 30.1 / 33.5 / 33.6 / 16.7 / 50.0 (occlusion depth 7.97°, sign 89.9 %,
/// p90 20.1°); 0.25: occlusion 44.8; 0.35: 44.0; **0.5: 30.0 / 33.4 / 34.0 / 16.7 / 43.5
/// (5.68°, 93.5 %, 12.3°)**; 0.75: 45.1; 1: 45.5. At 0.5 px 40.6 / 47.3 / 51.4 / 32.9 / 62.0
/// (without 40.7 / 47.3 / 50.9 / 32.8 / 64.1); through the real tracker within 0.2 mm but the
/// occlusion walk (78.3 → 79.4, its sign 84.9 → 87.3 %). The flexion angle alone did less
/// (0.5: occlusion 45.6), as did the forearm's direction relative to the swung upper arm (47.0).
pub const ELBOW_BEND_WEIGHT: f64 = 0.5;

/// Adds [`ELBOW_BEND_WEIGHT`] × the squared second difference of the elbow's bend to forearm
/// `fore`'s acceleration table, with the upper arm `upper` as `current` has it: the bend needs
/// both limbs' signs and the solve's terms are one limb's each, so the upper arm's comes from
/// the previous decision (the two are in one group, re-solved over the rounds).
fn add_elbow_smoothness(
    accel: &mut [[f64; 8]],
    fore: usize,
    upper: usize,
    cand: &[Vec<[DVec3; 2]>],
    current: &[Vec<usize>],
) {
    add_squared_acceleration(accel, ELBOW_BEND_WEIGHT, |t, b| {
        cand[t][upper][current[t][upper]].cross(cand[t][fore][b])
    });
}

/// Adds `weight` × |x(t+1) − 2 x(t) + x(t−1)|² to a limb's acceleration table for every frame
/// t with both neighbours, each entry with its own signs (`x(t, bit)`, bits indexed as
/// [`signs::GroupLimb::accel`] says).
fn add_squared_acceleration(
    accel: &mut [[f64; 8]],
    weight: f64,
    x: impl Fn(usize, usize) -> DVec3,
) {
    add_acceleration_terms(accel, weight, |t, [a, b, c]| {
        [x(t - 1, a), x(t, b), x(t + 1, c)]
    });
}

/// [`add_squared_acceleration`] of a thigh's direction (`x(t, bit)`, unit vectors), with a
/// change of sign crossing the image plane where it is nearest to it: of the two frames of
/// the change, the one whose candidates are closer together (`gap(t)`, their angle) is taken
/// at their bisector, not at either candidate. A root depth 1 % off puts a thigh's two
/// candidates ±8° apart at the plane, so a true crossing paid a kink there that a turn-back
/// short of the plane did not, and confident thighs came out mirrored. Only the thighs: for
/// the other limbs it measured worse (see BENCHMARKS.md, twelfth sitting).
fn add_crossing_acceleration(
    accel: &mut [[f64; 8]],
    x: impl Fn(usize, usize) -> DVec3,
    gap: impl Fn(usize) -> f64,
) {
    let mid = |t: usize| (x(t, 0) + x(t, 1)).normalize_or_zero();
    add_acceleration_terms(accel, 1.0, |t, [a, b, c]| {
        let prev = if a != b && gap(t - 1) <= gap(t) {
            mid(t - 1)
        } else {
            x(t - 1, a)
        };
        let here = if (a != b && gap(t) < gap(t - 1)) || (b != c && gap(t) <= gap(t + 1)) {
            mid(t)
        } else {
            x(t, b)
        };
        let next = if b != c && gap(t + 1) < gap(t) {
            mid(t + 1)
        } else {
            x(t + 1, c)
        };
        [prev, here, next]
    });
}

/// Adds `weight` × |p₊ − 2 p + p₋|² for every frame t with both neighbours and every sign
/// triple (a, b, c) of frames t − 1, t, t + 1, the three points given by `points(t, [a, b, c])`.
fn add_acceleration_terms(
    accel: &mut [[f64; 8]],
    weight: f64,
    points: impl Fn(usize, [usize; 3]) -> [DVec3; 3],
) {
    let n = accel.len();
    for t in 1..n.saturating_sub(1) {
        for (idx, cost) in accel[t].iter_mut().enumerate() {
            let [p, q, r] = points(t, [(idx >> 2) & 1, (idx >> 1) & 1, idx & 1]);
            *cost += weight * (r - 2.0 * q + p).length_squared();
        }
    }
}

/// The spine (hip centre to shoulder centre) counts as upright while its squared depth
/// fraction (sin² of its tilt out of the plane, from its foreshortening against the init pose)
/// is below this (18°): the torso is not rigid (the hip-to-shoulder distance varies ±2–5 %
/// in the CMU takes, which alone reads as 0–18°), so below it the foreshortening says nothing,
/// and above it only the excess is the lean.
pub const SPINE_UPRIGHT_Q: f64 = 0.1;

/// Lean of the spine into the hips' horizontal acceleration (radians per m/s², toward the
/// camera positive): a body speeding up or slowing down leans into it to keep its balance (the
/// whole body's line by about a/g, 0.10; the spine by about half of that). Fitted between 0 and
/// 0.10 on the CMU scenes, where the spine's lean in depth follows the hips' acceleration with a
/// correlation of 0.7–0.8 (see BENCHMARKS.md).
pub const LEAN_PER_ACCEL: f64 = 0.06;
/// Forward lean of the spine while walking (radians, ~3.4°; 3 cm on a 0.5 m spine), toward
/// where the actor faces. Needs the feet's contacts, so it is off with ground contact off.
pub const WALK_LEAN: f64 = 0.06;
/// Speed (m/s) at which the walking lean is three quarters there (a tanh): standing still has
/// none.
pub const WALK_LEAN_SPEED_M_S: f64 = 0.3;
/// Cut-off (Hz) of the low-pass on the hips' path before its speed and acceleration are taken
/// (steps shake the hips at 2 Hz; a change of pace is slower).
pub const LEAN_CUTOFF_HZ: f64 = 0.7;

/// The depth component (toward the camera positive) of the horizontal direction an actor
/// faces, from the hip line `left_hip − right_hip` (camera y taken as up, as the trunk prior
/// does): 1 facing the camera, 0 side-on, −1 facing away.
fn facing_depth(hip_line: DVec3) -> f64 {
    // forward = left × up = (−l.z, 0, l.x) for up = +y.
    let h = hip_line.x.hypot(hip_line.z);
    if h > 1e-9 { hip_line.x / h } else { 0.0 }
}

/// Per frame, the lean of the spine toward the camera that the hips' motion predicts (radians:
/// times the spine's length it is the shoulders' depth offset): into the horizontal acceleration
/// always, and forward where the feet take steps (`stepping`, from [`floor::stepping`]; a
/// jump's flight has no walking lean), toward where the actor faces (`facing`, per frame, from
/// [`facing_depth`]). Used where the spine's foreshortening is too small to say anything: near
/// the image plane it gives |lean|, never its side, and the walks' spines sway ±10° there.
///
/// The facing, not the hips' direction of travel in depth: the root's depth is the least sure
/// thing the solve has, and where it drifts (the three-quarter `occlusion` walk's root goes 7 %
/// far over its last 20 frames) the travel read as walking away and leaned the shoulders back
/// (their depth offset 43 mm behind the truth on average, four seeds; 28 mm from the facing).
fn lean_from_motion(hips: &[DVec3], facing: &[f64], stepping: &[bool], fps: f64) -> Vec<f64> {
    let n = hips.len();
    let low = |v: Vec<f64>| smooth::butterworth_filtfilt(&v, fps, LEAN_CUTOFF_HZ);
    let rate = |v: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|t| {
                let (a, b) = (t.saturating_sub(1), (t + 1).min(n.saturating_sub(1)));
                if b > a {
                    (v[b] - v[a]) * fps / (b - a) as f64
                } else {
                    0.0
                }
            })
            .collect()
    };
    let x = low(hips.iter().map(|h| h.x).collect());
    let z = low(hips.iter().map(|h| h.z).collect());
    let walking = low(stepping.iter().map(|&w| f64::from(u8::from(w))).collect());
    let facing = low(facing.to_vec());
    let (vx, vz) = (rate(&x), rate(&z));
    let az = rate(&vz);
    (0..n)
        .map(|t| {
            let speed = vx[t].hypot(vz[t]);
            let forward = facing[t].clamp(-1.0, 1.0) * (speed / WALK_LEAN_SPEED_M_S).tanh();
            LEAN_PER_ACCEL * az[t] + WALK_LEAN * walking[t].clamp(0.0, 1.0) * forward
        })
        .collect()
}

/// The markers of an upright-torso placement: the two hips (their centre) and the two
/// shoulders (left, right).
struct Torso {
    hips: Vec<usize>,
    shoulders: [usize; 2],
}

fn find_torso(set: &MarkerSet) -> Option<Torso> {
    // Both hips: their centre's depth comes from the thighs' bound. With one `hip` marker
    // (upper7) the root depth comes from the torso itself, and placing the shoulders at it
    // measured worse (upper7 MPJPE 102 → 112 mm, 128 → 133 mm).
    let hips = vec![set.find("l_hip")?, set.find("r_hip")?];
    Some(Torso {
        hips,
        shoulders: [set.find("l_shoulder")?, set.find("r_shoulder")?],
    })
}

/// The depth per frame of the shoulders' centre of `torso` (reached by torso limb `limb`): the
/// hip centre's depth, less the spine's lean when its foreshortening shows one (side from the
/// limb's chosen sign); below the lean threshold the spine takes `leaning` (radians, toward
/// the camera: [`lean_from_motion`]). `None` when the init spine has no length. A
/// hip-to-shoulder limb of fixed length put the shoulders 5–10 cm off in depth; this halved the
/// walks' shoulder error (MPJPE 57 → 51 mm, see BENCHMARKS.md).
fn shoulder_centre_depth(
    p: &[Vec<DVec3>],
    torso: &Torso,
    rays: &[Vec<DVec3>],
    signs_bits: &[Vec<usize>],
    limb: usize,
    init: usize,
    leaning: &[f64],
) -> Option<Vec<f64>> {
    let mean = |v: &[usize], f: &dyn Fn(usize) -> DVec3| {
        v.iter().map(|&m| f(m)).sum::<DVec3>() / v.len() as f64
    };
    // In-plane length (m) of the spine at the hip centre's depth `d`.
    let spine = |t: usize, d: f64| {
        let hip = mean(&torso.hips, &|m| rays[t][m]);
        let shoulders = mean(&torso.shoulders, &|m| rays[t][m]);
        ((shoulders - hip) * d).truncate().length()
    };
    let centre: Vec<f64> = (0..p.len())
        .map(|t| mean(&torso.hips, &|m| p[t][m]).z.abs())
        .collect();
    let rest = spine(init, centre[init]);
    if rest <= 0.0 {
        return None;
    }
    let mut mid = centre.clone();
    for t in 0..p.len() {
        let q = 1.0 - (spine(t, centre[t]) / rest).powi(2);
        let toward = if signs_bits[t][limb] == 0 { 1.0 } else { -1.0 };
        // The foreshortening's lean (beyond the threshold) takes over from the predicted one
        // over [Q, 2Q], so the shoulders do not jump where q crosses the threshold.
        let seen = toward * rest * (q - SPINE_UPRIGHT_Q).max(0.0).sqrt();
        let w = ((q - SPINE_UPRIGHT_Q) / SPINE_UPRIGHT_Q).clamp(0.0, 1.0);
        let lean = seen + (1.0 - w) * rest * leaning[t];
        mid[t] = centre[t] - lean;
    }
    Some(mid)
}

/// Places the two shoulders `[parent, child]` of the shoulder line (limb `limb`, length `len`)
/// symmetrically about the depth `mid` of their centre, the child nearer the camera where its
/// sign bit is 0. Hanging the line from a shoulder placed with the previous pass's twist fed
/// back: a shoulder placed nearer sees the line shorter, reads more twist, and is placed nearer
/// still (walk2's T-pose read 13° of twist where there are 2°).
#[allow(clippy::too_many_arguments)]
fn symmetric_line(
    p: &mut [Vec<DVec3>],
    [parent, child]: [usize; 2],
    mid: &[f64],
    rays: &[Vec<DVec3>],
    len: f64,
    signs_bits: &[Vec<usize>],
    limb: usize,
    config: &SolveConfig,
    fps: f64,
) {
    let n = p.len();
    // With depths mid ∓ Δ/2 along the rays: |mid·a + Δ·b|² = len², a = r_c − r_p,
    // b = (r_c + r_p)/2, a quadratic in Δ; q is its discriminant over |b|²·len², the squared
    // depth fraction that limb_solutions low-passes.
    let geom: Vec<(f64, f64, f64)> = (0..n)
        .map(|t| {
            let (rp, rc) = (rays[t][parent], rays[t][child]);
            let (a, b) = (rc - rp, 0.5 * (rc + rp));
            let (ab, bb) = (a.dot(b), b.length_squared());
            let m = mid[t];
            let disc = m * m * ab * ab - bb * (m * m * a.length_squared() - len * len);
            (ab, bb, disc / (bb * len * len))
        })
        .collect();
    let q: Vec<f64> = geom.iter().map(|g| g.2).collect();
    let q = lowpass_depth_fraction(q, config, fps);
    for t in 0..n {
        let (ab, bb, _) = geom[t];
        let root = (q[t].max(0.0) * bb * len * len).sqrt();
        let side = if signs_bits[t][limb] == 0 { -1.0 } else { 1.0 };
        let delta = (-mid[t] * ab + side * root) / bb;
        // In front of the camera, as limb_solutions keeps its near solution.
        p[t][parent] = rays[t][parent] * (mid[t] - 0.5 * delta).max(1e-6);
        p[t][child] = rays[t][child] * (mid[t] + 0.5 * delta).max(1e-6);
    }
}

/// Refines the reconstruction `joints` jointly over the take ([`refine`]) and puts the root
/// depth `z0` where it ended: the rigid limbs (the spine is not: its shoulders keep the depth
/// offset from the hips that the lean gave them), each marker's smoothness, the standing feet
/// of `feet`, and the root's depth at the init frame. A marker unseen in a frame may move off
/// the tracker's guess in the image (by pixels of the focal length `focal`).
#[allow(clippy::too_many_arguments)]
fn refine_joints(
    joints: &mut [Vec<DVec3>],
    z0: &mut [f64],
    rays: &[Vec<DVec3>],
    limbs: &[SolverLimb],
    len_m: &[f64],
    feet: &[Foot],
    measured: &[Vec<bool>],
    torso: Option<&Torso>,
    fps: f64,
    (init, root): (usize, usize),
    focal: f64,
    progress: &mut dyn FnMut(f64),
) {
    let segments: Vec<refine::Segment> = limbs
        .iter()
        .zip(len_m)
        .filter(|(l, _)| l.set_limb.is_some() && !matches!(l.role, Role::Torso { .. }))
        .map(|(l, &len)| refine::Segment {
            parent: l.parent,
            child: l.child,
            len,
        })
        .collect();
    let standing: Vec<(usize, &[bool])> = feet
        .iter()
        .map(|f| (f.marker, f.contact.as_slice()))
        .collect();
    // Depth offsets held where the limb-by-limb solve put them (a sum of depths per frame).
    let held = |coeffs: Vec<(usize, f64)>, sigma: f64| {
        let target = joints
            .iter()
            .map(|f| coeffs.iter().map(|&(m, c)| -c * f[m].z).sum())
            .collect();
        refine::Linear {
            coeffs,
            target,
            sigma,
        }
    };
    let mut linear = Vec::new();
    if let Some(tr) = torso {
        let mut coeffs: Vec<(usize, f64)> = tr.shoulders.iter().map(|&m| (m, 0.5)).collect();
        let k = 1.0 / tr.hips.len() as f64;
        coeffs.extend(tr.hips.iter().map(|&m| (m, -k)));
        linear.push(held(coeffs, refine::TORSO_OFFSET_SIGMA_M));
        if let [l, r] = tr.hips[..] {
            linear.push(held(vec![(l, 1.0), (r, -1.0)], refine::HIP_LINE_SIGMA_M));
        }
    }
    let problem = refine::Problem {
        rays,
        measured,
        segments: &segments,
        feet: &standing,
        linear: &linear,
        fps,
        anchor: Some((init, root, z0[init])),
        focal,
    };
    let mut depth = depths(joints);
    let shift = refine::refine_with_progress(&problem, &mut depth, progress);
    for (t, d) in depth.iter().enumerate() {
        for (m, &dm) in d.iter().enumerate() {
            joints[t][m] = (rays[t][m] + shift[t][m].extend(0.0)) * dm;
        }
        z0[t] = d[root];
    }
}

/// Counter-swing: in a walk each arm swings against its own leg, so an upper arm moving
/// forward while its own thigh moves forward (or both back) costs this much per unit product of
/// their forward speeds (per frame, as the sine of the swing): an arm and a thigh each swinging
/// 3°/frame the same way cost ~0.003 a frame, a kink of a few degrees.
pub const COUNTER_SWING_WEIGHT: f64 = 0.3;
/// Walking, for the counter-swing: the two thighs swing in opposite directions at least this
/// fast (product of their forward speeds, e.g. 1.3°/frame each)…
pub const STRIDE_SPEED_PRODUCT: f64 = 0.0005;
/// … and within this many seconds either side each foot stood while the other did not (a
/// two-footed jump lands both feet together, standing has no steps).
pub const STEP_WINDOW_S: f64 = 0.5;

/// Adds the counter-swing term to upper arm `i`'s acceleration table `accel` (per frame, per
/// choice of its signs at t − 1, t, t + 1), where the group does not hold the thighs and their
/// signs are decided (`current`), in the frames where the feet of `ground` show a walk.
#[allow(clippy::too_many_arguments)]
fn add_counter_swing(
    accel: &mut [[f64; 8]],
    i: usize,
    group: &[usize],
    cand: &[Vec<[DVec3; 2]>],
    current: &[Vec<usize>],
    index: &BodyIndex,
    limbs: &[SolverLimb],
    active: &[bool],
    ground: &Ground<'_>,
) {
    let Role::UpperArm { left } = limbs[i].role else {
        return;
    };
    let side = if left { 0 } else { 1 };
    let decided = |l: Option<usize>| l.filter(|&l| active[l] && !group.contains(&l));
    let (Some(own), Some(other)) = (decided(index.thigh[side]), decided(index.thigh[1 - side]))
    else {
        return;
    };
    let n = cand.len();
    let mut dirs = vec![DVec3::ZERO; limbs.len()];
    for t in 1..n.saturating_sub(1) {
        if !ground.stepping[t] {
            continue;
        }
        for (q, d) in dirs.iter_mut().enumerate() {
            *d = cand[t][q][current[t][q]];
        }
        let Some(frame) = index.frame(&dirs) else {
            continue;
        };
        let speed = |q: usize, before: usize, after: usize| {
            frame
                .forward
                .dot(cand[t + 1][q][after] - cand[t - 1][q][before])
        };
        let own_speed = speed(own, current[t - 1][own], current[t + 1][own]);
        let other_speed = speed(other, current[t - 1][other], current[t + 1][other]);
        if own_speed * other_speed > -STRIDE_SPEED_PRODUCT {
            continue;
        }
        for (idx, cost) in accel[t].iter_mut().enumerate() {
            let (before, after) = ((idx >> 2) & 1, idx & 1);
            *cost += COUNTER_SWING_WEIGHT * (speed(i, before, after) * own_speed).max(0.0);
        }
    }
}

/// The ground-contact term of the sign solve: the floor, the feet, and what places a foot for
/// a choice of limb directions (the root's estimate and the limb lengths).
struct Ground<'a> {
    floor: &'a Floor,
    feet: &'a [Foot],
    /// Per frame: the feet take steps around it ([`floor::stepping`]).
    stepping: &'a [bool],
    root: &'a [DVec3],
    len: &'a [f64],
}

impl Ground<'_> {
    /// Cost at frame `t` of the standing feet for limb directions `dirs` (terms whose chain has
    /// an undecided limb are left out, like the anatomical priors').
    fn cost(&self, t: usize, dirs: &[DVec3], active: &[bool]) -> f64 {
        let mut c = 0.0;
        for f in self.feet {
            if !f.contact[t] || !f.chain.iter().all(|&i| active[i]) {
                continue;
            }
            let p = self.root[t]
                + f.chain
                    .iter()
                    .map(|&i| dirs[i] * self.len[i])
                    .sum::<DVec3>();
            c += self.floor.cost(p);
        }
        c
    }
}

/// The feet of a set: children of a shank, with the solver limbs leading to them from `root`.
fn find_feet(limbs: &[SolverLimb], root: usize, n: usize) -> Vec<Foot> {
    let mut out = Vec::new();
    for l in limbs {
        if !matches!(l.role, Role::Shank { .. }) {
            continue;
        }
        let mut chain = Vec::new();
        let mut m = l.child;
        while m != root {
            let Some(i) = limbs.iter().position(|k| k.child == m) else {
                break;
            };
            chain.push(i);
            m = limbs[i].parent;
            if chain.len() > limbs.len() {
                break;
            }
        }
        if m == root {
            chain.reverse();
            out.push(Foot {
                marker: l.child,
                chain,
                contact: vec![false; n],
            });
        }
    }
    out
}

/// Child positions on `ray` (z = −1 scaled) at distance `len` from `parent`: (near, far,
/// clamp). When the ray passes farther than `len` from the parent the closest point on the ray
/// is returned twice and `clamp` says by what fraction the limb looks too long.
pub fn ray_sphere(parent: DVec3, ray: DVec3, len: f64) -> (DVec3, DVec3, f64) {
    let a = ray.length_squared();
    let rp = ray.dot(parent);
    // Lagrange's identity keeps the discriminant accurate when the parent is far away.
    let cross = ray.cross(parent).length_squared();
    let disc = a * len * len - cross;
    if disc >= 0.0 {
        let sq = disc.sqrt();
        let zn = ((rp - sq) / a).max(1e-6);
        let zf = (rp + sq) / a;
        (ray * zn, ray * zf, 0.0)
    } else {
        let z = (rp / a).max(1e-6);
        let dist = (cross / a).sqrt();
        let c = (dist / len - 1.0).max(0.0);
        (ray * z, ray * z, c)
    }
}

/// Cut-off (Hz) of the depth fraction's fast low-pass, used where the slow one
/// ([`SolveConfig::depth_cutoff_hz`]) strays from the samples: a thigh swinging through the
/// image plane at push-off dips to it for two or three frames, and 4 Hz filled the dip, so the
/// sign solve saw a thigh that turned back 15° short of the plane (the walk's right leg, every
/// noise seed).
pub const DEPTH_FAST_CUTOFF_HZ: f64 = 8.0;
/// How far (in the take's own noise level) the slow low-pass may stray from the depth
/// fraction's samples before the fast one takes over (fully at twice this).
pub const ADAPTIVE_STRAY: f64 = 1.5;

/// The squared depth fractions `q` of one limb over the take, low-passed as configured
/// ([`SolveConfig::depth_cutoff_hz`], adaptively: [`smooth::adaptive_lowpass`]).
fn lowpass_depth_fraction(q: Vec<f64>, config: &SolveConfig, fps: f64) -> Vec<f64> {
    match config.depth_cutoff_hz {
        Some(c) => {
            smooth::adaptive_lowpass(&q, fps, c, DEPTH_FAST_CUTOFF_HZ.max(c), ADAPTIVE_STRAY)
        }
        None => q,
    }
}

/// Both child positions of one limb over the take, with the parent at `parents[t]`: the
/// squared depth fraction `q = 1 − (d/L)²` (d = the ray's distance from the parent, so q is
/// sin² of the depth angle for a distant camera) is low-passed over time before the square
/// root, which removes the upward bias that noise gives |depth| near the image plane; the
/// low-pass is [`smooth::adaptive_lowpass`], so a quick swing through the plane keeps its dip.
fn limb_solutions(
    parents: &[DVec3],
    rays: &[Vec<DVec3>],
    child: usize,
    len: f64,
    config: &SolveConfig,
    fps: f64,
) -> Vec<(DVec3, DVec3, f64)> {
    let n = parents.len();
    let q: Vec<f64> = (0..n)
        .map(|t| {
            let r = rays[t][child];
            1.0 - r.cross(parents[t]).length_squared() / (r.length_squared() * len * len)
        })
        .collect();
    let q = lowpass_depth_fraction(q, config, fps);
    (0..n)
        .map(|t| {
            let r = rays[t][child];
            let a = r.length_squared();
            let rp = r.dot(parents[t]);
            if q[t] >= 0.0 {
                let sq = (q[t] * a * len * len).sqrt();
                let zn = ((rp - sq) / a).max(1e-6);
                let zf = (rp + sq) / a;
                (r * zn, r * zf, 0.0)
            } else {
                let z = (rp / a).max(1e-6);
                (r * z, r * z, (1.0 - q[t]).sqrt() - 1.0)
            }
        })
        .collect()
}

/// Each marker's depth (distance along −z) per frame of a reconstruction.
fn depths(joints: &[Vec<DVec3>]) -> Vec<Vec<f64>> {
    joints
        .iter()
        .map(|f| f.iter().map(|p| -p.z).collect())
        .collect()
}

fn fill_missing(y: &mut [f64], w: &[f64]) {
    let mut last = None;
    for i in 0..y.len() {
        if w[i] > 0.0 {
            last = Some(y[i]);
        } else if let Some(v) = last {
            y[i] = v;
        }
    }
    let first = w.iter().position(|v| *v > 0.0).map(|i| y[i]);
    if let Some(v) = first {
        for i in 0..y.len() {
            if w[i] > 0.0 {
                break;
            }
            y[i] = v;
        }
    }
}

fn low_confidence_runs(
    conf: &[Vec<f64>],
    reasons: &[Vec<RunReason>],
    limbs: &[SolverLimb],
    set: &MarkerSet,
) -> Vec<LowConfidenceRun> {
    let n = conf.len();
    let mut out = Vec::new();
    for (i, l) in limbs.iter().enumerate() {
        let mut t = 0;
        let mut cur: Option<LowConfidenceRun> = None;
        while t < n {
            if conf[t][i] < LOW_CONFIDENCE {
                match cur.as_mut() {
                    Some(r) if t <= r.last_frame + RUN_MERGE_GAP + 1 => {
                        r.last_frame = t;
                        r.min_confidence = r.min_confidence.min(conf[t][i]);
                    }
                    _ => {
                        if let Some(r) = cur.take() {
                            out.push(r);
                        }
                        cur = Some(LowConfidenceRun {
                            limb: i,
                            name: crate::limb_name(set, l.parent, l.child),
                            first_frame: t,
                            last_frame: t,
                            reason: reasons[t][i],
                            min_confidence: conf[t][i],
                        });
                    }
                }
            }
            t += 1;
        }
        if let Some(r) = cur {
            out.push(r);
        }
    }
    out.sort_by_key(|r| (r.first_frame, r.limb));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hips 4 m from the camera at 25 fps, moving in depth by `z(t)` (toward the camera +).
    fn hips(z: impl Fn(f64) -> f64) -> Vec<DVec3> {
        (0..150)
            .map(|i| DVec3::new(0.0, -0.2, -4.0 + z(i as f64 / 25.0)))
            .collect()
    }

    #[test]
    fn the_spine_leans_into_acceleration_and_forward_while_walking() {
        // Speeding up toward the camera at 1 m/s² (mid-take, away from the filter's ends):
        // the lean is LEAN_PER_ACCEL per m/s², toward the camera.
        let speeding = hips(|t| 0.5 * t * t);
        let still = vec![false; 150];
        let toward = vec![1.0; 150];
        let away = vec![-1.0; 150];
        let lean = lean_from_motion(&speeding, &toward, &still, 25.0);
        assert!(
            (lean[75] - LEAN_PER_ACCEL).abs() < 0.1 * LEAN_PER_ACCEL,
            "{}",
            lean[75]
        );
        // Walking away from the camera at a steady 1.2 m/s: no acceleration, and the forward
        // lean (away: negative) only where the feet take steps.
        let walking = hips(|t| -1.2 * t);
        let steps = vec![true; 150];
        let with = lean_from_motion(&walking, &away, &steps, 25.0);
        let without = lean_from_motion(&walking, &away, &still, 25.0);
        let expected = -WALK_LEAN * (1.2 / WALK_LEAN_SPEED_M_S).tanh();
        assert!(
            (with[75] - expected).abs() < 0.05 * WALK_LEAN,
            "{}",
            with[75]
        );
        assert!(without[75].abs() < 0.05 * WALK_LEAN, "{}", without[75]);
        // The same path with the actor facing the camera (walking backward, or a root whose
        // depth drifts away): the lean goes where the actor faces, not where the hips go.
        let facing = lean_from_motion(&walking, &toward, &steps, 25.0);
        assert!(
            (facing[75] + expected).abs() < 0.05 * WALK_LEAN,
            "{}",
            facing[75]
        );
        // Walking across the image (in x), side-on: the lean is in the image plane, nothing in
        // depth.
        let across: Vec<DVec3> = (0..150)
            .map(|i| DVec3::new(1.2 * i as f64 / 25.0, -0.2, -4.0))
            .collect();
        let lean = lean_from_motion(&across, &vec![0.0; 150], &steps, 25.0);
        assert!(lean[75].abs() < 0.05 * WALK_LEAN, "{}", lean[75]);
    }

    #[test]
    fn the_hip_line_says_where_the_actor_faces() {
        // Facing the camera, the actor's left hip is on the image's right (+x).
        assert!((facing_depth(DVec3::new(0.17, 0.0, 0.0)) - 1.0).abs() < 1e-12);
        assert!((facing_depth(DVec3::new(-0.17, 0.01, 0.0)) + 1.0).abs() < 1e-12);
        // Side-on (the left hip nearer the camera): no depth component.
        assert!(facing_depth(DVec3::new(0.0, 0.0, 0.17)).abs() < 1e-12);
        // A three-quarter view, 70° from facing the camera: cos 70°.
        let a = 70f64.to_radians();
        let l = DVec3::new(a.cos(), 0.0, a.sin()) * 0.17;
        assert!((facing_depth(l) - a.cos()).abs() < 1e-12);
        assert_eq!(facing_depth(DVec3::new(0.0, 0.17, 0.0)), 0.0);
    }
}
