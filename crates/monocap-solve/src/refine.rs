//! Joint refinement of the reconstruction: every marker's depth along its pixel's ray, and
//! where the tracker did not see a marker its place in the image too, over the whole take (in
//! overlapping windows of [`WINDOW_FRAMES`]), by Levenberg–Marquardt on limb lengths, smooth
//! depths, standing feet that stay put, depth offsets held where the limb-by-limb solve put
//! them (the spine's lean, the hip line), each marker's depth near that solve's, and the init
//! frame's root depth.
//!
//! The reconstruction before it places each child from its parent, limb by limb down the tree,
//! and the root from the thighs' depth bounds alone: each limb's error lands on everything
//! below it, and where no thigh crosses the image plane (a crouch, a stride) the root follows a
//! smooth guess. Solved together, the limbs share their errors, a foot on the floor carries the
//! depth it had when it landed into the frames it stands through, and every marker's depth is
//! smooth in time, not only each limb's depth fraction. The signs stay as decided: each
//! marker is held within about 10 cm in depth ([`DEPTH_PRIOR_SIGMA_M`]) of where it was, less
//! than the distance between a limb's two solutions wherever the sign matters (within a few
//! degrees of the image plane a limb may cross it).
//!
//! A hidden marker's pixel is the tracker's guess, often 5–10 px off over a long gap: held on
//! that ray, its limbs could only keep their lengths by pulling on their seen neighbours. Free
//! to move in the image ([`GUESS_SIGMA_PX`]), it goes where its limbs' lengths put it.
//!
//! Written by hand: the problem is a least-squares one with a band structure in time (each
//! term couples at most three consecutive frames), which a banded Cholesky solves in time and
//! memory linear in the take's length; no maintained Rust crate offers banded sparse
//! least-squares.

use monocap_core::glam::{DVec2, DVec3};

/// Spread (m) of a limb's marker-to-marker length about its init value: the solve's own
/// lengths are exact, the markers' 0.2–0.5 px noise and the skin move them by millimetres.
/// Unless stated, the figures in this module are sixteen-seed means of MPJPE on synthetic
/// tracks, walk / walk2 / hop / occlusion (mm), measured in the sixth sitting: as set, 33.3 / 46.6 / 62.4 / 60.7; with 3 mm here 34.0 / 47.4 / 62.3 / 59.3, with
/// 10 mm 35.2 / 46.9 / 62.7 / 62.5.
pub const LENGTH_SIGMA_M: f64 = 0.005;
/// Spread (m/s²) of a marker's acceleration in depth: a walk's hands and feet reach 10–20 m/s²
/// at the turns of a swing, the hips 2–3 (eighth sitting, walk / walk2 / hop / occlusion: 5:
/// 32.6 / 34.4 / 36.0 / 58.8, 7: 31.5 / 33.8 / 36.0 / 57.9, 10: 30.8 / 33.4 / 36.3 / 57.3, 14:
/// 30.6 / 33.3 / 36.6 / 57.1; as the 3-D acceleration, before, 5: 34.3 / 48.4 / 63.2 / 62.1,
/// 20: 34.0 / 46.5 / 62.4 / 60.3).
pub const ACCEL_SIGMA_M_S2: f64 = 10.0;
/// Spread (m) of a standing foot's movement from one frame to the next: an ankle marker rolls
/// a few millimetres through a stance (without the term: 35.7 / 47.5 / 64.0 / 60.3).
pub const STAND_SIGMA_M: f64 = 0.005;
/// Spread (m) of the shoulders' centre's depth offset from the hips' centre about the offset
/// the spine's lean gave it (`solve::shoulder_centre_depth`): the spine is not rigid, so its
/// length says nothing, and without this term the hips moved under shoulders that stayed
/// (35.1 / 44.2 / 61.4 / 66.9: the occlusion scene's shoulders 48 → 59 mm).
pub const TORSO_OFFSET_SIGMA_M: f64 = 0.01;
/// Spread (m) of the hip line's depth difference (left minus right hip) about the
/// limb-by-limb solve's: free, a leg with a wrong sign turned the pelvis, and everything on the
/// other side with it (free: 34.7 / 47.6 / 62.7 / 60.8).
pub const HIP_LINE_SIGMA_M: f64 = 0.01;
/// Spread (m) of each marker's depth about the limb-by-limb reconstruction: keeps the
/// refinement local, and the signs as decided (5 cm: 35.8 / 45.9 / 63.5 / 61.1, 20 cm: 33.0 /
/// 48.7 / 62.1 / 59.2; at 1 m, before the hip line was held, walk2 and the hop were 15 and 8 mm
/// worse as legs with a wrong sign dragged the rest).
pub const DEPTH_PRIOR_SIGMA_M: f64 = 0.1;
/// Spread (px) of an unseen marker's place in the image about the tracker's guess. Through
/// the tracker, MPJPE on the occlusion walk / over the 24 other views of it (`examples/views`,
/// mean / median), sixteenth sitting: held on the guessed ray, its terms at a hundredth of the
/// weight, 57.8 / 89.9 / 76.0 mm; free at 3 px 54.4 / 88.0 / 72.7, at 5 px 53.8 / 88.0 / 73.3,
/// at 8 px 54.2 / 88.5 / 73.8.
pub const GUESS_SIGMA_PX: f64 = 5.0;
/// Spread (px per frame²) of the second difference of an unseen marker's shift from its guess:
/// the shift grows from and returns to zero at the gap's ends, smoothly (at 3 px 54.0 / 87.8 /
/// 73.8 mm, unbounded 53.9 / 88.2 / 73.4; at 0.3 px, about as rigid as the guess, 56.4 on the
/// occlusion walk).
pub const SHIFT_ACCEL_SIGMA_PX: f64 = 10.0;
/// Levenberg–Marquardt iterations at most (ten: 32.9 / 46.6 / 62.4 / 60.6, for twice the
/// time).
pub const ITERATIONS: usize = 5;
/// Frames refined in one piece: a term couples at most three consecutive frames, so the
/// take is refined in overlapping windows of this many, which keeps the memory bounded.
pub const WINDOW_FRAMES: usize = 512;
/// Frames shared by consecutive windows; each keeps only the results at least half of this
/// from its cut edges.
pub const WINDOW_OVERLAP: usize = 64;

/// One rigid limb: parent and child marker and its length (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Parent marker.
    pub parent: usize,
    /// Child marker.
    pub child: usize,
    /// Length (m).
    pub len: f64,
}

/// A weighted sum of one frame's marker depths held at a target per frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Linear {
    /// (marker, coefficient) pairs.
    pub coeffs: Vec<(usize, f64)>,
    /// Target value per frame (m).
    pub target: Vec<f64>,
    /// Spread (m).
    pub sigma: f64,
}

/// Everything the refinement holds the depths to.
pub struct Problem<'a> {
    /// Rays per frame per marker, scaled to z = −1 (so a depth `d` puts the marker at
    /// `ray · d`).
    pub rays: &'a [Vec<DVec3>],
    /// Per frame per marker: measured by the tracker (else its ray is a guess, free to move).
    pub measured: &'a [Vec<bool>],
    /// The rigid limbs.
    pub segments: &'a [Segment],
    /// Standing feet: marker and, per frame, whether it stands.
    pub feet: &'a [(usize, &'a [bool])],
    /// Depth offsets held per frame (the solver's: the spine's lean, the hip line).
    pub linear: &'a [Linear],
    /// Frames per second (scales the acceleration spread).
    pub fps: f64,
    /// A depth to hold fast: the init frame, its root marker and the root's depth there (with
    /// the thighs' bound in perspective, the depth at which the measured lengths hold; else the
    /// limb-by-limb solve's, which sets the scale). It weighs only in the window that holds
    /// that frame; the others keep their scale through the depth prior.
    pub anchor: Option<(usize, usize, f64)>,
    /// Focal length (px): the rays' x and y are pixels over it, which sets how far an unseen
    /// marker's ray may move.
    pub focal: f64,
}

/// A symmetric positive-definite band matrix (the lower band, row by row) and its solver.
#[derive(Clone)]
struct Band {
    n: usize,
    bw: usize,
    a: Vec<f64>,
}

impl Band {
    fn new(n: usize, bw: usize) -> Band {
        Band {
            n,
            bw,
            a: vec![0.0; n * (bw + 1)],
        }
    }

    fn pos(&self, r: usize, c: usize) -> usize {
        debug_assert!(
            c <= r && r - c <= self.bw,
            "({r}, {c}) outside the band {}",
            self.bw
        );
        r * (self.bw + 1) + self.bw - (r - c)
    }

    /// Adds `v` at (i, j) and, by symmetry, (j, i).
    fn add(&mut self, i: usize, j: usize, v: f64) {
        let (r, c) = if i >= j { (i, j) } else { (j, i) };
        let p = self.pos(r, c);
        self.a[p] += v;
    }

    /// Solves `A x = b` in place (banded Cholesky); `false` if A is not positive definite.
    fn solve(mut self, b: &mut [f64]) -> bool {
        let (n, bw) = (self.n, self.bw);
        let w = bw + 1;
        // Row r holds columns r − bw ..= r at offsets 0 ..= bw, so the dot products of the
        // factorisation are over contiguous slices of two rows.
        for i in 0..n {
            let lo = i.saturating_sub(bw);
            for j in lo..=i {
                let (ri, rj) = (i * w, j * w);
                let dot: f64 = self.a[ri + bw - (i - lo)..ri + bw - (i - j)]
                    .iter()
                    .zip(&self.a[rj + bw - (j - lo)..rj + bw])
                    .map(|(x, y)| x * y)
                    .sum();
                let s = self.a[ri + bw - (i - j)] - dot;
                if i == j {
                    if s <= 0.0 || !s.is_finite() {
                        return false;
                    }
                    self.a[ri + bw] = s.sqrt();
                } else {
                    self.a[ri + bw - (i - j)] = s / self.a[rj + bw];
                }
            }
        }
        for i in 0..n {
            let lo = i.saturating_sub(bw);
            let ri = i * w;
            let dot: f64 = self.a[ri + bw - (i - lo)..ri + bw]
                .iter()
                .zip(&b[lo..i])
                .map(|(x, y)| x * y)
                .sum();
            b[i] = (b[i] - dot) / self.a[ri + bw];
        }
        for i in (0..n).rev() {
            let mut s = b[i];
            for k in (i + 1)..(i + 1 + bw).min(n) {
                s -= self.a[k * w + bw - (k - i)] * b[k];
            }
            b[i] = s / self.a[i * w + bw];
        }
        true
    }
}

/// The cost and, when asked, its Gauss–Newton normal equations (JᵀWJ and JᵀWr).
struct Normal {
    cost: f64,
    h: Option<Band>,
    g: Vec<f64>,
}

impl Normal {
    /// A residual `r` of weight `w` whose gradient is `jac` (variable, derivative; each
    /// variable once).
    fn term(&mut self, w: f64, r: f64, jac: &[(usize, f64)]) {
        debug_assert!(
            jac.iter()
                .enumerate()
                .all(|(a, x)| jac[..a].iter().all(|y| y.0 != x.0)),
            "a variable twice in one term: {jac:?}"
        );
        self.cost += w * r * r;
        let Some(h) = self.h.as_mut() else {
            return;
        };
        for (a, &(i, ji)) in jac.iter().enumerate() {
            self.g[i] += w * ji * r;
            for &(j, jj) in &jac[..=a] {
                h.add(i, j, w * ji * jj);
            }
        }
    }
}

/// Where a window's unknowns sit in the vector the normal equations solve for: frame by
/// frame, each marker's depth, then the image shifts of the markers unseen in that frame.
struct Layout {
    /// First variable of each frame, and one past the last.
    frame: Vec<usize>,
    /// Per frame per marker: the index of its shift's first coordinate, if it has one.
    shift: Vec<Vec<Option<usize>>>,
    /// Variables in all.
    len: usize,
    /// The band's half-width: a term couples at most three consecutive frames.
    bw: usize,
}

impl Layout {
    fn new(p: &Problem<'_>, t0: usize, n: usize, nm: usize) -> Layout {
        let mut frame = Vec::with_capacity(n + 1);
        let mut shift = Vec::with_capacity(n);
        let mut at = 0;
        for t in 0..n {
            frame.push(at);
            at += nm;
            shift.push(
                (0..nm)
                    .map(|m| {
                        (!p.measured[t0 + t][m]).then(|| {
                            at += 2;
                            at - 2
                        })
                    })
                    .collect(),
            );
        }
        frame.push(at);
        let bw = (0..n)
            .map(|t| frame[(t + 3).min(n)] - frame[t])
            .max()
            .unwrap_or(1)
            - 1;
        Layout {
            frame,
            shift,
            len: at,
            bw,
        }
    }

    fn depth(&self, t: usize, m: usize) -> usize {
        self.frame[t] + m
    }
}

/// A window's unknowns: each marker's depth along its ray and its image shift (zero for a
/// seen marker).
#[derive(Clone)]
struct State {
    depth: Vec<Vec<f64>>,
    shift: Vec<Vec<DVec2>>,
}

impl State {
    /// The marker's ray with its shift, scaled to z = −1.
    fn ray(&self, p: &Problem<'_>, t0: usize, t: usize, m: usize) -> DVec3 {
        p.rays[t0 + t][m] + self.shift[t][m].extend(0.0)
    }

    /// The marker's position and, per variable, its derivative.
    fn point(
        &self,
        p: &Problem<'_>,
        lay: &Layout,
        t0: usize,
        t: usize,
        m: usize,
    ) -> (DVec3, [(usize, DVec3); 3], usize) {
        let r = self.ray(p, t0, t, m);
        let d = self.depth[t][m];
        let mut jac = [(lay.depth(t, m), r), (0, DVec3::ZERO), (0, DVec3::ZERO)];
        let mut k = 1;
        if let Some(i) = lay.shift[t][m] {
            jac[1] = (i, DVec3::new(d, 0.0, 0.0));
            jac[2] = (i + 1, DVec3::new(0.0, d, 0.0));
            k = 3;
        }
        (r * d, jac, k)
    }
}

/// The cost of `state` (frames `t0..` of the take) against `start`, the state before
/// refinement, and with `want` its normal equations.
fn linearise(
    p: &Problem<'_>,
    t0: usize,
    lay: &Layout,
    state: &State,
    start: &State,
    want: bool,
) -> Normal {
    let depth = &state.depth;
    let n = depth.len();
    let nm = depth[0].len();
    let mut out = Normal {
        cost: 0.0,
        h: want.then(|| Band::new(lay.len, lay.bw)),
        g: if want { vec![0.0; lay.len] } else { Vec::new() },
    };
    let point = |t: usize, m: usize| state.point(p, lay, t0, t, m);
    let mut jac: Vec<(usize, f64)> = Vec::with_capacity(8);
    let w_guess = (p.focal / GUESS_SIGMA_PX).powi(2);
    for t in 0..n {
        for m in 0..nm {
            let w = 1.0 / DEPTH_PRIOR_SIGMA_M.powi(2);
            out.term(
                w,
                depth[t][m] - start.depth[t][m],
                &[(lay.depth(t, m), 1.0)],
            );
        }
        for s in p.segments {
            let (pp, jp, kp) = point(t, s.parent);
            let (pc, jc, kc) = point(t, s.child);
            let v = pc - pp;
            let l = v.length();
            if l < 1e-9 {
                continue;
            }
            let u = v / l;
            let w = 1.0 / LENGTH_SIGMA_M.powi(2);
            jac.clear();
            jac.extend(jc[..kc].iter().map(|&(i, d)| (i, u.dot(d))));
            jac.extend(jp[..kp].iter().map(|&(i, d)| (i, -u.dot(d))));
            out.term(w, l - s.len, &jac);
        }
        for lin in p.linear {
            let r = lin
                .coeffs
                .iter()
                .map(|&(m, c)| c * depth[t][m])
                .sum::<f64>()
                - lin.target[t0 + t];
            jac.clear();
            jac.extend(lin.coeffs.iter().map(|&(m, c)| (lay.depth(t, m), c)));
            out.term(1.0 / lin.sigma.powi(2), r, &jac);
        }
        // An unseen marker's shift: near the tracker's guess.
        for m in 0..nm {
            if let Some(i) = lay.shift[t][m] {
                let s = state.shift[t][m];
                out.term(w_guess, s.x, &[(i, 1.0)]);
                out.term(w_guess, s.y, &[(i + 1, 1.0)]);
            }
        }
    }
    // A marker's acceleration in depth (its rays have z = −1, so it is the second difference
    // of the depths). Only in depth: the image gives the lateral position at whatever depth,
    // and a cost on the lateral acceleration, which grows with depth, pulled the actor toward
    // the camera wherever the image motion accelerates (the `fast` scene's 1–2 m dashes were
    // solved up to 37 % near: MPJPE 102 mm, 14 mm with the depth's acceleration alone).
    let sigma_a = ACCEL_SIGMA_M_S2 / (p.fps * p.fps);
    for t in 1..n.saturating_sub(1) {
        for m in 0..nm {
            let w = 1.0 / (sigma_a * sigma_a);
            let a = depth[t - 1][m] - 2.0 * depth[t][m] + depth[t + 1][m];
            let jac = [
                (lay.depth(t - 1, m), 1.0),
                (lay.depth(t, m), -2.0),
                (lay.depth(t + 1, m), 1.0),
            ];
            out.term(w, a, &jac);
        }
    }
    // An unseen marker's shift changes smoothly, from and back to zero where it is seen.
    let w_shift = (p.focal / SHIFT_ACCEL_SIGMA_PX).powi(2);
    for t in 1..n.saturating_sub(1) {
        for m in 0..nm {
            let ks = [t - 1, t, t + 1].map(|k| lay.shift[k][m]);
            if ks.iter().all(Option::is_none) {
                continue;
            }
            for c in 0..2 {
                let sh = |k: usize| state.shift[k][m][c];
                let a = sh(t - 1) - 2.0 * sh(t) + sh(t + 1);
                jac.clear();
                for (i, coef) in ks.iter().zip([1.0, -2.0, 1.0]) {
                    if let Some(i) = i {
                        jac.push((i + c, coef));
                    }
                }
                out.term(w_shift, a, &jac);
            }
        }
    }
    // A standing foot's step.
    for &(m, stand) in p.feet {
        for t in 0..n.saturating_sub(1) {
            if !(stand[t0 + t] && stand[t0 + t + 1]) {
                continue;
            }
            let w = 1.0 / STAND_SIGMA_M.powi(2);
            let (p0, j0, k0) = point(t, m);
            let (p1, j1, k1) = point(t + 1, m);
            let d = p1 - p0;
            for c in 0..3 {
                jac.clear();
                jac.extend(j1[..k1].iter().map(|&(i, dv)| (i, dv[c])));
                jac.extend(j0[..k0].iter().map(|&(i, dv)| (i, -dv[c])));
                jac.retain(|&(_, v)| v != 0.0);
                out.term(w, d[c], &jac);
            }
        }
    }
    if let Some((ta, root, z)) = p.anchor
        && (t0..t0 + n).contains(&ta)
    {
        // Far stronger than any other term: the window's scale hangs on it.
        let w = 1e4 / LENGTH_SIGMA_M.powi(2);
        out.term(
            w,
            depth[ta - t0][root] - z,
            &[(lay.depth(ta - t0, root), 1.0)],
        );
    }
    out
}

/// Levenberg–Marquardt on the frames `t0..t0 + state.depth.len()`, in place; returns the cost.
fn refine_window(p: &Problem<'_>, t0: usize, state: &mut State) -> f64 {
    let n = state.depth.len();
    let nm = state.depth[0].len();
    let lay = Layout::new(p, t0, n, nm);
    let start = state.clone();
    let mut cur = linearise(p, t0, &lay, state, &start, true);
    let mut mu = 1e-4;
    for it in 0..ITERATIONS {
        let Some(h) = cur.h.take() else {
            break;
        };
        let mut next = None;
        // Larger damping until a step lowers the cost (or give up: already at the minimum).
        for _ in 0..8 {
            let mut damped = h.clone();
            for i in 0..h.n {
                let k = h.pos(i, i);
                damped.a[k] += mu * h.a[k];
            }
            let mut step = cur.g.clone();
            if damped.solve(&mut step) {
                let mut trial = state.clone();
                for t in 0..n {
                    for m in 0..nm {
                        let d = &mut trial.depth[t][m];
                        *d = (*d - step[lay.depth(t, m)]).max(1e-3);
                        if let Some(i) = lay.shift[t][m] {
                            trial.shift[t][m] -= DVec2::new(step[i], step[i + 1]);
                        }
                    }
                }
                let c = linearise(p, t0, &lay, &trial, &start, false).cost;
                if c < cur.cost {
                    next = Some((trial, c));
                    break;
                }
            }
            mu *= 10.0;
        }
        let Some((trial, c)) = next else {
            break;
        };
        let settled = cur.cost - c < 1e-6 * cur.cost;
        *state = trial;
        mu = (mu * 0.3).max(1e-9);
        if settled || it + 1 == ITERATIONS {
            cur.cost = c;
            break;
        }
        cur = linearise(p, t0, &lay, state, &start, true);
    }
    cur.cost
}

/// Refines `depth[t][m]` (each marker's distance along −z, every frame of the take) in place,
/// in overlapping windows of [`WINDOW_FRAMES`], and returns each marker's image shift (added
/// to its ray; zero where the marker was seen).
pub fn refine(p: &Problem<'_>, depth: &mut [Vec<f64>]) -> Vec<Vec<DVec2>> {
    refine_with_progress(p, depth, &mut |_| {})
}

/// [`refine`], telling `progress` the fraction of the take refined after each window.
pub fn refine_with_progress(
    p: &Problem<'_>,
    depth: &mut [Vec<f64>],
    progress: &mut dyn FnMut(f64),
) -> Vec<Vec<DVec2>> {
    let n = depth.len();
    let nm = depth.first().map_or(0, Vec::len);
    let mut shift = vec![vec![DVec2::ZERO; nm]; n];
    if n == 0 || nm == 0 {
        return shift;
    }
    let original = depth.to_vec();
    let mut start = 0;
    loop {
        let end = (start + WINDOW_FRAMES).min(n);
        let mut win = State {
            depth: original[start..end].to_vec(),
            shift: vec![vec![DVec2::ZERO; nm]; end - start],
        };
        refine_window(p, start, &mut win);
        let keep_from = if start == 0 {
            0
        } else {
            start + WINDOW_OVERLAP / 2
        };
        let keep_to = if end == n {
            n
        } else {
            end - WINDOW_OVERLAP / 2
        };
        for t in keep_from..keep_to {
            depth[t].clone_from(&win.depth[t - start]);
            shift[t].clone_from(&win.shift[t - start]);
        }
        progress(keep_to as f64 / n as f64);
        if end == n {
            break;
        }
        start = end - WINDOW_OVERLAP;
    }
    shift
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_solve_matches_a_dense_solve() {
        // A random band matrix made positive definite by its diagonal.
        let (n, bw) = (40, 5);
        let mut band = Band::new(n, bw);
        let mut dense = vec![vec![0.0; n]; n];
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) as f64 / (1u64 << 31) as f64) - 0.5
        };
        for i in 0..n {
            for j in i.saturating_sub(bw)..i {
                let v = rnd();
                band.add(i, j, v);
                dense[i][j] += v;
                dense[j][i] += v;
            }
            band.add(i, i, 10.0);
            dense[i][i] += 10.0;
        }
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut x = b.clone();
        assert!(band.solve(&mut x));
        for i in 0..n {
            let ax: f64 = (0..n).map(|j| dense[i][j] * x[j]).sum();
            assert!((ax - b[i]).abs() < 1e-9, "row {i}: {ax} vs {}", b[i]);
        }
    }

    #[test]
    fn a_non_positive_band_is_refused() {
        let mut band = Band::new(3, 1);
        band.add(0, 0, 1.0);
        band.add(1, 1, -1.0);
        band.add(2, 2, 1.0);
        assert!(!band.solve(&mut [1.0, 1.0, 1.0]));
    }

    /// Rays, true depths, estimated depths (per frame per marker) and the limbs.
    type Leg = (Vec<Vec<DVec3>>, Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<Segment>);

    /// A leg (hip, knee, foot) standing still, its knee 20° out of the image plane; the
    /// estimate has the knee and foot off in depth by a few centimetres, differently in every
    /// frame.
    fn leg() -> Leg {
        let n = 30;
        let hip = DVec3::new(0.1, 0.0, -4.0);
        let knee = hip + DVec3::new(0.0, -0.47 * 20f64.to_radians().cos(), 0.47 * 0.342);
        let foot = knee + DVec3::new(0.0, -0.48, 0.0);
        let pts = [hip, knee, foot];
        let rays: Vec<Vec<DVec3>> = (0..n)
            .map(|_| pts.iter().map(|p| *p / -p.z).collect())
            .collect();
        let truth: Vec<Vec<f64>> = (0..n).map(|_| pts.iter().map(|p| -p.z).collect()).collect();
        let est: Vec<Vec<f64>> = (0..n)
            .map(|t| {
                let e = 0.04 * ((t as f64) * 1.7).sin();
                vec![4.0, truth[t][1] + e, truth[t][2] - e]
            })
            .collect();
        let segs = vec![
            Segment {
                parent: 0,
                child: 1,
                len: 0.47,
            },
            Segment {
                parent: 1,
                child: 2,
                len: 0.48,
            },
        ];
        (rays, truth, est, segs)
    }

    fn max_err(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
        a.iter()
            .zip(b)
            .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
            .fold(0.0, f64::max)
    }

    /// Runs `f` on the leg's problem with rays `rays`: every marker measured, the foot standing
    /// throughout, the hip anchored at 4 m in frame 0.
    fn on_standing_leg<R>(
        rays: &[Vec<DVec3>],
        segs: &[Segment],
        f: impl FnOnce(&Problem<'_>) -> R,
    ) -> R {
        let n = rays.len();
        let measured = vec![vec![true; 3]; n];
        let stand = vec![true; n];
        let feet = [(2usize, stand.as_slice())];
        f(&Problem {
            rays,
            measured: &measured,
            segments: segs,
            feet: &feet,
            linear: &[],
            fps: 25.0,
            anchor: Some((0, 0, 4.0)),
            focal: 1000.0,
        })
    }

    #[test]
    fn lengths_smoothness_and_a_standing_foot_pull_noisy_depths_back() {
        let (rays, truth, est, segs) = leg();
        let mut d = est.clone();
        on_standing_leg(&rays, &segs, |p| refine(p, &mut d));
        let before = max_err(&est, &truth);
        let after = max_err(&d, &truth);
        assert!(before > 0.035, "{before}");
        assert!(after < 0.005, "depth error {before:.3} m → {after:.3} m");
    }

    #[test]
    fn an_unseen_marker_moves_off_a_wrong_guess_to_where_its_limbs_put_it() {
        // An arm held still at 4 m, bent in the image plane; the elbow is hidden in frames
        // 4..12 and the tracker's guess there is 8 px (at a 1000 px focal length) outside the
        // bend, 3.2 cm at the arm's depth, where neither limb can keep its length.
        let (n, focal) = (16, 1000.0);
        let shoulder = DVec3::new(0.0, 0.3, -4.0);
        let elbow = DVec3::new(0.2, 0.05, -4.0);
        let wrist = DVec3::new(0.0, -0.2, -4.0);
        let pts = [shoulder, elbow, wrist];
        let hidden = 4..12;
        let rays: Vec<Vec<DVec3>> = (0..n)
            .map(|t| {
                let mut r: Vec<DVec3> = pts.iter().map(|p| *p / -p.z).collect();
                if hidden.contains(&t) {
                    r[1].x += 8.0 / focal;
                }
                r
            })
            .collect();
        let measured: Vec<Vec<bool>> = (0..n)
            .map(|t| vec![true, !hidden.contains(&t), true])
            .collect();
        let segs = [0, 1].map(|k| Segment {
            parent: k,
            child: k + 1,
            len: (pts[k + 1] - pts[k]).length(),
        });
        let problem = Problem {
            rays: &rays,
            measured: &measured,
            segments: &segs,
            feet: &[],
            linear: &[],
            fps: 25.0,
            anchor: Some((0, 0, 4.0)),
            focal,
        };
        let mut depth = vec![vec![4.0; 3]; n];
        let shift = refine(&problem, &mut depth);
        // The arm's shape: the elbow from the shoulder (the arm as a whole may drift a few
        // centimetres in depth, where only frame 0 is anchored).
        let placed = |t: usize, m: usize| (rays[t][m] + shift[t][m].extend(0.0)) * depth[t][m];
        let before = (rays[8][1] * 4.0 - elbow).length();
        let worst = (0..n)
            .map(|t| ((placed(t, 1) - placed(t, 0)) - (elbow - shoulder)).length())
            .fold(0.0, f64::max);
        assert!(before > 0.03, "{before}");
        assert!(
            worst < 0.006,
            "elbow {before:.3} m off on the guess, {worst:.3} m refined"
        );
        for t in (0..n).filter(|t| !hidden.contains(t)) {
            assert_eq!(
                shift[t][1],
                DVec2::ZERO,
                "frame {t}: a seen marker stays on its ray"
            );
        }
    }

    #[test]
    fn windows_agree_with_one_piece() {
        // Longer than a window: refined in windows and in one piece, the depths must agree,
        // at the seams too (frames 480 and 928 are where one window's kept part meets the next).
        let (rays, truth, _, segs) = leg();
        let n = WINDOW_FRAMES + 500;
        let rays: Vec<Vec<DVec3>> = (0..n).map(|_| rays[0].clone()).collect();
        let est: Vec<Vec<f64>> = (0..n)
            .map(|t| {
                // A slow error with a step in it, so the windows have something to disagree on.
                let e = 0.03 * ((t as f64) * 0.05).sin() + if t > 700 { 0.02 } else { 0.0 };
                vec![4.0 + 0.5 * e, truth[0][1] + e, truth[0][2] + e]
            })
            .collect();
        let mut windowed = est.clone();
        let mut whole = est.clone();
        on_standing_leg(&rays, &segs, |p| {
            refine(p, &mut windowed);
            let mut one = State {
                shift: vec![vec![DVec2::ZERO; 3]; n],
                depth: whole.clone(),
            };
            refine_window(p, 0, &mut one);
            whole = one.depth;
        });
        let gap = max_err(&windowed, &whole);
        assert!(gap < 1e-3, "windows against one piece: {gap} m");
        // And it did something: the estimate was off by up to 5 cm.
        assert!(max_err(&est, &whole) > 0.02);
    }
}
