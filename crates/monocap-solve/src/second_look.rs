//! A second look at a solve that leaves a seen limb longer than it can be over a stretch.
//!
//! The sign solve reads the root's depth from the previous pass, so a stance first solved
//! with its legs mirrored in depth stays mirrored: the body is put too far (every limb then
//! looks less foreshortened than it is), and with it the floor the stances are fitted to. The
//! mirror shows in what the reconstruction cannot explain (`solve::unexplained`): a limb whose
//! markers are both seen comes out longer in the image than its length allows at that depth,
//! frame after frame, and the standing feet leave the floor. So where a stretch like that
//! exists, the take is solved again with each thigh's sign flipped over it, and the reading
//! that explains the picture clearly better is kept, listed for review as a
//! [`RunReason::Flipped`] run (the `flip` lines in report.json turn it back).
//!
//! Measured on the `occlusion` walk from 24 views (`examples/views`, yaws 40°–80° and −50° to
//! −70°, three stretches of the motion), through the tracker: MPJPE mean 72.2 → 66.4 mm,
//! median 69.0 → 64.5; the closing stand seen from −50° (5 s) 137.3 → 56.3 mm, from −60° 138.0
//! → 79.5 (its thighs' signs change inside the stretch, so a flip turns each frame's sign, as
//! [`crate::Solution::flip`] does). From the truth's 2-D points (4 noise seeds a view) mean 43.4
//! → 42.6 mm (the −50° stand on seed 3: 125.1 → 48.4). No other view, scene or seed changed.
//! Flipping the upper arms, forearms and shanks as well found nothing more and broke nothing,
//! for up to five times the solves; flipping the links (hip line, shoulder line) mirrored whole
//! pelvises (MPJPE 138 → 287 on the −60° view). The plain sum of clamps chose a shank flip on
//! the −50° view (no clamp, the leg straight toward the camera, 139 mm): the floor term is what
//! tells the two apart.

use crate::body::Role;
use crate::solve::{self, Core, Inputs};
use crate::{ForcedSign, LowConfidenceRun, RunReason, SolveConfig};

/// A limb looking longer than it can be by more than this fraction is unexplained (tracking
/// noise makes a limb in the image plane look 1–2 % long now and then).
pub const RUN_EXCESS: f64 = 0.04;
/// Fewest consecutive unexplained frames of one limb that make a stretch worth a second look.
pub const RUN_MIN_FRAMES: usize = 6;
/// Least sum of the squared fractions over a stretch worth a re-solve (ten frames 10 %
/// too long): over the 24 views of the `occlusion` walk the mirrored stand's stretch sums to
/// 0.48, while stretches under 0.03 (the hop's last frames, a foot's brief stretch) never led to
/// a better reading and each cost a whole solve.
pub const STRETCH_MIN_BADNESS: f64 = 0.1;
/// Most re-solves a take gets (each costs a whole solve): the worst stretches first.
pub const MAX_LOOKS: usize = 6;
/// A flipped reading is kept when what it leaves unexplained is under this fraction of the
/// first reading's.
pub const ACCEPT_RATIO: f64 = 0.7;
/// Confidence given to the limb-frames a second look flipped: under
/// [`crate::LOW_CONFIDENCE`], so they are listed for a person to check.
pub const FLIPPED_CONFIDENCE: f64 = 0.4;

/// The share of a solve's progress given to its second looks.
pub const PROGRESS_SHARE: f64 = 0.15;

/// A thigh's signs turned over frames `first..=last`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Flip {
    limb: usize,
    first: usize,
    last: usize,
}

/// `core` as solved, or the best reading with one thigh flipped over one unexplained stretch
/// when that explains the take clearly better, telling `progress` the fraction of the
/// re-solves done. Never fails: a re-solve that errs is skipped.
pub(crate) fn second_look(
    inputs: &Inputs,
    config: &SolveConfig,
    core: Core,
    progress: &mut dyn FnMut(f64),
) -> Core {
    if !config.second_look || core.excess.is_empty() {
        return core;
    }
    let mut best: Option<(Core, Flip)> = None;
    let flips = candidates(&core, config);
    let looks = flips.len() as f64;
    for (j, fix) in flips.into_iter().enumerate() {
        let mut cfg = config.clone();
        // One forced sign per frame, as `Solution::flip` does.
        cfg.forced_signs
            .extend((fix.first..=fix.last).map(|t| ForcedSign {
                limb: fix.limb,
                first_frame: t,
                last_frame: t,
                sign: -core.signs[t][fix.limb],
            }));
        let done = j as f64;
        let solved = solve::run(inputs, &cfg, &mut |f| progress((done + f) / looks));
        let Ok(other) = solved else {
            continue;
        };
        let bar = best
            .as_ref()
            .map_or(ACCEPT_RATIO * core.implausibility, |b| b.0.implausibility);
        if other.implausibility < bar {
            best = Some((other, fix));
        }
    }
    let Some((mut kept, fix)) = best else {
        return core;
    };
    let l = &kept.limbs[fix.limb];
    let name = crate::limb_name(&inputs.set, l.parent, l.child);
    for t in fix.first..=fix.last {
        let c = &mut kept.confidence[t][fix.limb];
        *c = c.min(FLIPPED_CONFIDENCE);
    }
    kept.runs.push(LowConfidenceRun {
        limb: fix.limb,
        name,
        first_frame: fix.first,
        last_frame: fix.last,
        reason: RunReason::Flipped,
        min_confidence: FLIPPED_CONFIDENCE,
    });
    kept.runs.sort_by_key(|r| (r.first_frame, r.limb));
    kept
}

/// The flips worth a re-solve: each thigh turned over each unexplained stretch (a run of at
/// least [`RUN_MIN_FRAMES`] frames where one limb looks over [`RUN_EXCESS`] too long, summing
/// to [`STRETCH_MIN_BADNESS`]) where the caller fixed no leg's or hip line's sign; worst
/// stretches first, at most [`MAX_LOOKS`].
fn candidates(core: &Core, config: &SolveConfig) -> Vec<Flip> {
    let n = core.excess.len();
    let mut stretches: Vec<(f64, usize, usize)> = Vec::new();
    for i in 0..core.limbs.len() {
        let mut t = 0;
        while t < n {
            if core.excess[t][i] <= RUN_EXCESS {
                t += 1;
                continue;
            }
            let start = t;
            let mut badness = 0.0;
            while t < n && core.excess[t][i] > RUN_EXCESS {
                badness += core.excess[t][i].powi(2);
                t += 1;
            }
            if t - start >= RUN_MIN_FRAMES && badness >= STRETCH_MIN_BADNESS {
                stretches.push((badness, start, t - 1));
            }
        }
    }
    stretches.sort_by(|a, b| b.0.total_cmp(&a.0));
    let thighs: Vec<usize> = (0..core.limbs.len())
        .filter(|&k| matches!(core.limbs[k].role, Role::Thigh { .. }))
        .collect();
    // A person's sign fix of a leg (thigh or shank) or of the hip line in a stretch means the
    // legs were looked at there; a fix of an arm or the torso says nothing about them.
    let legs: Vec<usize> = (0..core.limbs.len())
        .filter(|&k| {
            matches!(
                core.limbs[k].role,
                Role::Thigh { .. } | Role::Shank { .. } | Role::HipLine
            )
        })
        .collect();
    let mut out: Vec<Flip> = Vec::new();
    for &(_, first, last) in &stretches {
        if config
            .forced_signs
            .iter()
            .any(|f| legs.contains(&f.limb) && f.first_frame <= last && first <= f.last_frame)
        {
            continue;
        }
        for &k in &thighs {
            let flip = Flip {
                limb: k,
                first,
                last,
            };
            if !out.contains(&flip) {
                out.push(flip);
            }
        }
    }
    out.truncate(MAX_LOOKS);
    out
}
