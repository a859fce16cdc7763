//! The depth-sign decision: for a group of limbs, a second-order Viterbi over the joint sign
//! states of the whole take that minimises angular acceleration plus anatomical prior costs,
//! with a sign change allowed only where the limb passes near the image plane. Forward and
//! backward passes give min-marginals, so every limb-frame also gets the cost of the best
//! solution that has the other sign there (the confidence).

/// Largest group solved jointly: 2^6 sign states, 2^12 pair states per frame.
pub const MAX_GROUP: usize = 6;

/// A limb of a group as the Viterbi sees it.
pub struct GroupLimb<'a> {
    /// Per frame, the acceleration-cost table indexed by `(s[t-1] << 2) | (s[t] << 1) | s[t+1]`
    /// (bit 1 = the far candidate), for frames 1..n-1; entries 0 and n-1 are unused.
    pub accel: &'a [[f64; 8]],
    /// Per frame, whether the sign may change between this frame and the next.
    pub may_switch: &'a [bool],
}

/// The decoded signs (bit per group limb per frame) and each limb-frame's margin: how much more
/// the best solution with the other sign at that frame costs.
pub struct GroupSolution {
    /// `states[t]`: bit j set = limb j takes the far candidate.
    pub states: Vec<usize>,
    /// `margin[t][j]`.
    pub margin: Vec<Vec<f64>>,
}

const INF: f64 = f64::INFINITY;

/// The subsets of `mask`, `mask` itself first and 0 last.
fn subsets(mask: usize) -> impl Iterator<Item = usize> {
    let mut next = Some(mask);
    std::iter::from_fn(move || {
        let cur = next?;
        next = if cur == 0 {
            None
        } else {
            Some((cur - 1) & mask)
        };
        Some(cur)
    })
}

/// In place, `val[x]` becomes `min over y of val[y] + Σ_j g(j, y_j, x_j)` over k-bit states:
/// the acceleration cost is a sum over limbs, so the minimum can be taken one bit at a time
/// (k · 2^k steps instead of 4^k). `arg`, when given, follows the winning `y` of each entry.
fn min_plus_transform(
    val: &mut [f64],
    mut arg: Option<&mut [u8]>,
    k: usize,
    g: impl Fn(usize, usize, usize) -> f64,
) {
    for j in 0..k {
        let bit = 1usize << j;
        let (g00, g10, g01, g11) = (g(j, 0, 0), g(j, 1, 0), g(j, 0, 1), g(j, 1, 1));
        // Blocks of `bit` entries with bit j clear, each followed by its partners: plain
        // strided loops the compiler can unroll.
        for x0 in (0..val.len())
            .step_by(2 * bit)
            .flat_map(|base| base..base + bit)
        {
            let x1 = x0 | bit;
            // Entry x0/x1 held source bit 0/1; afterwards they hold target bit 0/1.
            let (v0, v1) = (val[x0], val[x1]);
            let (to0_from0, to0_from1) = (v0 + g00, v1 + g10);
            let (to1_from0, to1_from1) = (v0 + g01, v1 + g11);
            val[x0] = to0_from0.min(to0_from1);
            val[x1] = to1_from0.min(to1_from1);
            if let Some(arg) = arg.as_deref_mut() {
                let (a0, a1) = (arg[x0], arg[x1]);
                arg[x0] = if to0_from1 < to0_from0 { a1 } else { a0 };
                arg[x1] = if to1_from1 < to1_from0 { a1 } else { a0 };
            }
        }
    }
}

/// Solves one group. `unary[t][state]` is the per-frame cost of a joint state (priors, forced
/// signs as infinity).
///
/// Only sign changes of limbs that may switch at a frame are feasible, so from a state `b` the
/// next states are `b ^ sub` for the subsets `sub` of that frame's switch mask: enumerating
/// those instead of all 2^k states makes a frame where no limb is near the image plane cost
/// 2^k instead of 2^3k (the same optimum; `tests::matches_the_exhaustive_search` checks it).
pub fn solve_group(limbs: &[GroupLimb<'_>], unary: &[Vec<f64>]) -> GroupSolution {
    solve_group_with(limbs, unary, true)
}

/// [`solve_group`], with the margins only when `margins` is set (they need the backward
/// pass, half the work); without them `GroupSolution::margin` is empty. Panics on a group of
/// more than [`MAX_GROUP`] limbs (the solver's groups never are: a programming error).
pub fn solve_group_with(
    limbs: &[GroupLimb<'_>],
    unary: &[Vec<f64>],
    margins: bool,
) -> GroupSolution {
    assert!(
        limbs.len() <= MAX_GROUP,
        "a sign group has at most MAX_GROUP ({MAX_GROUP}) limbs, got {}",
        limbs.len()
    );
    let n = unary.len();
    if n <= WINDOW_FRAMES {
        return solve_window(limbs, unary, margins);
    }
    // Long takes: overlapping windows, each pinned at its start to the two frames its
    // predecessor decided there, so the result is continuous and the memory (alpha, beta and
    // back-pointers: ~36 KB per frame for six limbs) stays bounded whatever the take's length.
    let mut states = Vec::with_capacity(n);
    let mut margin: Vec<Vec<f64>> = Vec::with_capacity(n);
    let mut start = 0;
    loop {
        let end = (start + WINDOW_FRAMES).min(n);
        let window: Vec<GroupLimb<'_>> = limbs
            .iter()
            .map(|l| GroupLimb {
                accel: &l.accel[start..end],
                may_switch: &l.may_switch[start..end],
            })
            .collect();
        let mut u: Vec<Vec<f64>> = unary[start..end].to_vec();
        // Frames start and start+1 repeat the last two frames already decided.
        let pinned = if start == 0 { 0 } else { 2 };
        for (t, row) in u.iter_mut().enumerate().take(pinned) {
            let keep = states[start + t];
            for (state, cost) in row.iter_mut().enumerate() {
                if state != keep {
                    *cost = INF;
                }
            }
        }
        let sol = solve_window(&window, &u, margins);
        let keep_to = if end == n {
            end
        } else {
            end - WINDOW_OVERLAP / 2
        };
        for t in (start + pinned)..keep_to {
            states.push(sol.states[t - start]);
            if margins {
                margin.push(sol.margin[t - start].clone());
            }
        }
        if end == n {
            break;
        }
        start = keep_to - 2;
    }
    GroupSolution { states, margin }
}

/// Longest stretch solved in one piece (≈ 20 s at 25 fps, 18 MB for a six-limb group).
pub const WINDOW_FRAMES: usize = 512;
/// Frames shared by consecutive windows: a sign decision depends on a few frames around it,
/// so a window's last 32 frames are left to the next window, which sees what follows them.
pub const WINDOW_OVERLAP: usize = 64;

/// [`solve_group`] on one window held entirely in memory.
///
/// Pair tables (`alpha`, `beta`, back-pointers) hold only the pairs a step can reach: for
/// frame t ≥ 1, states (a at t-1, b at t) with a ^ b inside `mask[t-1]`, stored at
/// `b * width + x` where x is a ^ b compressed to the bits of that mask. Most frames have no
/// limb near the image plane, so a frame costs 2^k entries instead of 4^k.
fn solve_window(limbs: &[GroupLimb<'_>], unary: &[Vec<f64>], margins: bool) -> GroupSolution {
    let k = limbs.len();
    let n = unary.len();
    if n == 0 {
        return GroupSolution {
            states: Vec::new(),
            margin: Vec::new(),
        };
    }
    if n == 1 {
        let best = argmin(&unary[0]);
        let margin = if margins {
            vec![(0..k).map(|j| bit_margin(&unary[0], best, j)).collect()]
        } else {
            Vec::new()
        };
        return GroupSolution {
            states: vec![best],
            margin,
        };
    }
    // mask[t]: the limbs whose sign may change between frame t and t + 1.
    let mask: Vec<usize> = (0..n)
        .map(|t| {
            limbs
                .iter()
                .enumerate()
                .filter(|(_, l)| l.may_switch[t])
                .fold(0, |m, (j, _)| m | (1 << j))
        })
        .collect();
    // pairs[t]: the layout of frame t's pair tables (entry 0 unused).
    let pairs: Vec<Subspace> = (0..n)
        .map(|t| Subspace::new(if t == 0 { 0 } else { mask[t - 1] }, k))
        .collect();
    let ctx = Passes {
        limbs,
        unary,
        mask: &mask,
        pairs: &pairs,
        k,
    };
    // The forward and backward passes are independent, so they run on two threads: the
    // solve is the longest stage of a capture and by then the decoder's core is idle.
    let (alpha, back, beta) = if !margins {
        let (alpha, back) = ctx.forward();
        (alpha, back, Vec::new())
    } else if n >= PARALLEL_MIN_FRAMES {
        std::thread::scope(|scope| {
            let backward = scope.spawn(|| ctx.backward());
            let (alpha, back) = ctx.forward();
            match backward.join() {
                Ok(beta) => (alpha, back, beta),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        })
    } else {
        let (alpha, back) = ctx.forward();
        (alpha, back, ctx.backward())
    };
    // No path keeps to the switch rules (unary costs that no sequence switching only where
    // allowed can meet): decoding would return an arbitrary sequence that breaks them, a
    // broken take that looks solved. The solver's own forced signs always leave a path (a
    // switch is allowed at each forced stretch's edges); for any other caller, the rules give
    // way rather than the costs.
    if alpha[n - 1].iter().all(|v| !v.is_finite())
        && mask.iter().take(n - 1).any(|&m| m != (1 << k) - 1)
    {
        let anywhere = vec![true; n];
        let free: Vec<GroupLimb<'_>> = limbs
            .iter()
            .map(|l| GroupLimb {
                accel: l.accel,
                may_switch: &anywhere,
            })
            .collect();
        return solve_window(&free, unary, margins);
    }
    // Decode.
    let w_last = pairs[n - 1].width();
    let last = argmin(&alpha[n - 1]);
    let mut states = vec![0; n];
    let (mut b, x) = (last / w_last, last % w_last);
    let mut a = b ^ pairs[n - 1].expand(x);
    states[n - 1] = b;
    states[n - 2] = a;
    for t in (2..n).rev() {
        let prev = back[t][pairs[t].index(a, b)] as usize;
        states[t - 2] = prev;
        b = a;
        a = prev;
    }
    if !margins {
        return GroupSolution {
            states,
            margin: Vec::new(),
        };
    }
    // Min-marginals per limb-frame, over the pairs a step can reach.
    let mut margin = vec![vec![0.0; k]; n];
    let s = 1usize << k;
    let mut state_best = vec![INF; s];
    for t in 0..n {
        // Frame t is the second of pair t (t ≥ 1) or the first of pair 1 (t = 0).
        let pt = t.max(1);
        let sub = &pairs[pt];
        let w = sub.width();
        // Best total per state of frame t, then per limb over the states with the other sign.
        state_best.fill(INF);
        for (i, (al, be)) in alpha[pt].iter().zip(&beta[pt]).enumerate() {
            let v = f64::from(*al) + f64::from(*be);
            let b = i / w;
            let st = if t == 0 { b ^ sub.expand(i % w) } else { b };
            if v < state_best[st] {
                state_best[st] = v;
            }
        }
        let best_total = state_best.iter().copied().fold(INF, f64::min);
        let mut best_other = [INF; MAX_GROUP];
        for (st, v) in state_best.iter().enumerate() {
            let differ = st ^ states[t];
            for (j, o) in best_other.iter_mut().enumerate().take(k) {
                if (differ >> j) & 1 == 1 {
                    *o = o.min(*v);
                }
            }
        }
        for (m, o) in margin[t].iter_mut().zip(best_other) {
            *m = (o - best_total).max(0.0);
        }
    }
    GroupSolution { states, margin }
}

/// Windows shorter than this run both passes on the calling thread (a thread costs more).
const PARALLEL_MIN_FRAMES: usize = 64;

/// The bits of `mask` in ascending order, and for every pattern over them (compressed index
/// `x`) the state bits it stands for: the passes work only on the limbs that may switch.
/// Fixed-size tables (a group has at most [`MAX_GROUP`] limbs) so making one allocates nothing.
struct Subspace {
    bits: [usize; MAX_GROUP],
    len: usize,
    expand: [u8; 1 << MAX_GROUP],
    /// `compress[state]`: the compressed index of `state`'s bits inside the subspace.
    compress: [u8; 1 << MAX_GROUP],
}

impl Subspace {
    fn new(mask: usize, k: usize) -> Self {
        let mut bits = [0; MAX_GROUP];
        let mut len = 0;
        for j in (0..k).filter(|j| mask >> j & 1 == 1) {
            bits[len] = j;
            len += 1;
        }
        let mut expand = [0u8; 1 << MAX_GROUP];
        for (x, e) in expand.iter_mut().enumerate().take(1 << len) {
            *e = bits[..len]
                .iter()
                .enumerate()
                .fold(0, |m, (i, &j)| m | (((x >> i) & 1) << j)) as u8;
        }
        let mut compress = [0u8; 1 << MAX_GROUP];
        for (state, c) in compress.iter_mut().enumerate().take(1 << k) {
            *c = bits[..len]
                .iter()
                .enumerate()
                .fold(0, |x, (i, &j)| x | (((state >> j) & 1) << i)) as u8;
        }
        Self {
            bits,
            len,
            expand,
            compress,
        }
    }

    /// Patterns over the subspace's bits.
    fn width(&self) -> usize {
        1 << self.len
    }

    /// The state bits of compressed pattern `x`.
    fn expand(&self, x: usize) -> usize {
        usize::from(self.expand[x])
    }

    /// The compressed index of the bits of `state` inside the subspace.
    fn compress(&self, state: usize) -> usize {
        usize::from(self.compress[state])
    }

    /// Where pair (a, b) sits in a pair table laid out over this subspace.
    fn index(&self, a: usize, b: usize) -> usize {
        (b << self.len) | self.compress(a ^ b)
    }
}

/// What both passes read.
struct Passes<'a, 'b> {
    limbs: &'a [GroupLimb<'b>],
    unary: &'a [Vec<f64>],
    mask: &'a [usize],
    pairs: &'a [Subspace],
    k: usize,
}

impl Passes<'_, '_> {
    /// Acceleration cost of the limbs outside `u`, which keep b's sign over the step.
    fn constant(&self, t: usize, b: usize, u: usize) -> f64 {
        let mut c = 0.0;
        for (j, l) in self.limbs.iter().enumerate() {
            if u >> j & 1 == 0 {
                let bj = (b >> j) & 1;
                c += l.accel[t][(bj << 2) | (bj << 1) | bj];
            }
        }
        c
    }

    fn empty_tables<T: Copy>(&self, fill: T) -> Vec<Vec<T>> {
        let s = 1usize << self.k;
        self.pairs
            .iter()
            .map(|p| vec![fill; s * p.width()])
            .collect()
    }

    /// Pair costs of frames 0..=t (`alpha`) and the back-pointers to decode the best path.
    ///
    /// A step from pair (a, b) to (b, c) lets a differ from b only on `mask[t-1]` and c only
    /// on `mask[t]`; every other limb keeps its sign, so its acceleration cost is a constant
    /// and the min-plus transform runs over the union of the two masks alone.
    fn forward(&self) -> (Vec<Vec<f32>>, Vec<Vec<u8>>) {
        let (k, n, unary, pairs) = (self.k, self.unary.len(), self.unary, self.pairs);
        let s = 1usize << k;
        let mut alpha = self.empty_tables(INF as f32);
        let mut back = self.empty_tables(0u8);
        for a in 0..s {
            for d in subsets(self.mask[0]) {
                let b = a ^ d;
                alpha[1][pairs[1].index(a, b)] = (unary[0][a] + unary[1][b]) as f32;
            }
        }
        let mut val = vec![INF; s];
        let mut arg = vec![0u8; s];
        for t in 1..n - 1 {
            let (p, q) = (self.mask[t - 1], self.mask[t]);
            let u = p | q;
            let sub = Subspace::new(u, k);
            let m = sub.len;
            let width = sub.width();
            let (here, next) = (&pairs[t], &pairs[t + 1]);
            for b in 0..s {
                // min over a of alpha[t][(a, b)] + accel(t, a, b, c), for every c at once.
                let rest = b & !u;
                let constant = self.constant(t, b, u);
                for (x, (v, g)) in val[..width].iter_mut().zip(arg.iter_mut()).enumerate() {
                    let a = rest | sub.expand(x);
                    *v = if (a ^ b) & !p == 0 {
                        f64::from(alpha[t][here.index(a, b)])
                    } else {
                        INF
                    };
                    *g = a as u8;
                }
                min_plus_transform(
                    &mut val[..width],
                    Some(&mut arg[..width]),
                    m,
                    |i, src, dst| {
                        let j = sub.bits[i];
                        let bj = (b >> j) & 1;
                        self.limbs[j].accel[t][(src << 2) | (bj << 1) | dst]
                    },
                );
                for dc in subsets(q) {
                    let c = b ^ dc;
                    let x = sub.compress(c);
                    if unary[t + 1][c] == INF || val[x] == INF {
                        continue;
                    }
                    let at = next.index(b, c);
                    alpha[t + 1][at] = (val[x] + constant + unary[t + 1][c]) as f32;
                    back[t + 1][at] = arg[x];
                }
            }
        }
        (alpha, back)
    }

    /// Pair costs of the frames after t (`beta`), for the min-marginals; the same restriction
    /// to the limbs that may switch as [`Passes::forward`].
    fn backward(&self) -> Vec<Vec<f32>> {
        let (k, n, unary, pairs) = (self.k, self.unary.len(), self.unary, self.pairs);
        let s = 1usize << k;
        let mut val = vec![INF; s];
        // beta[t][(a, b)]: best cost of frames t+1.. given states a at t-1, b at t.
        let mut beta = self.empty_tables(INF as f32);
        for v in beta[n - 1].iter_mut() {
            *v = 0.0;
        }
        for t in (1..n - 1).rev() {
            let (p, q) = (self.mask[t - 1], self.mask[t]);
            let u = p | q;
            let sub = Subspace::new(u, k);
            let m = sub.len;
            let width = sub.width();
            let (here, next) = (&pairs[t], &pairs[t + 1]);
            for b in 0..s {
                // min over c of beta[t+1][(b, c)] + unary[t+1][c] + accel(t, a, b, c), every a.
                let rest = b & !u;
                let constant = self.constant(t, b, u);
                for (x, v) in val[..width].iter_mut().enumerate() {
                    let c = rest | sub.expand(x);
                    *v = if (c ^ b) & !q == 0 && unary[t + 1][c] != INF {
                        let bc = f64::from(beta[t + 1][next.index(b, c)]);
                        if bc != INF { bc + unary[t + 1][c] } else { INF }
                    } else {
                        INF
                    };
                }
                min_plus_transform(&mut val[..width], None, m, |i, src, dst| {
                    let j = sub.bits[i];
                    let bj = (b >> j) & 1;
                    self.limbs[j].accel[t][(dst << 2) | (bj << 1) | src]
                });
                for da in subsets(p) {
                    let a = b ^ da;
                    beta[t][here.index(a, b)] = (val[sub.compress(a)] + constant) as f32;
                }
            }
        }
        beta
    }
}

/// The index of the first smallest value (the sign states' costs, in f64 or the tables' f32).
fn argmin<T: PartialOrd>(v: &[T]) -> usize {
    let mut best = 0;
    for (i, x) in v.iter().enumerate() {
        if *x < v[best] {
            best = i;
        }
    }
    best
}

fn bit_margin(u: &[f64], best: usize, j: usize) -> f64 {
    let want = ((best >> j) & 1) ^ 1;
    let alt = u
        .iter()
        .enumerate()
        .filter(|(i, _)| (i >> j) & 1 == want)
        .map(|(_, v)| *v)
        .fold(INF, f64::min);
    (alt - u[best]).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The original exhaustive search over all state triples (the reference). `unary[t][state]` is the per-frame cost of a joint state (priors, forced
    /// signs as infinity).
    fn solve_group_exhaustive(limbs: &[GroupLimb<'_>], unary: &[Vec<f64>]) -> GroupSolution {
        let k = limbs.len();
        let s = 1usize << k;
        let n = unary.len();
        if n == 0 {
            return GroupSolution {
                states: Vec::new(),
                margin: Vec::new(),
            };
        }
        let switch_ok = |t: usize, a: usize, b: usize| -> bool {
            let diff = a ^ b;
            (0..k).all(|j| diff & (1 << j) == 0 || limbs[j].may_switch[t])
        };
        if n == 1 {
            let best = argmin(&unary[0]);
            let margin = vec![(0..k).map(|j| bit_margin(&unary[0], best, j)).collect()];
            return GroupSolution {
                states: vec![best],
                margin,
            };
        }
        let accel = |t: usize, a: usize, b: usize, c: usize| -> f64 {
            let mut sum = 0.0;
            for (j, l) in limbs.iter().enumerate() {
                let idx = (((a >> j) & 1) << 2) | (((b >> j) & 1) << 1) | ((c >> j) & 1);
                sum += l.accel[t][idx];
            }
            sum
        };
        let ps = s * s;
        // alpha[t][(a, b)]: best cost of frames 0..=t ending in states a at t-1, b at t.
        let mut alpha = vec![vec![INF as f32; ps]; n];
        let mut back = vec![vec![0u8; ps]; n];
        for a in 0..s {
            for b in 0..s {
                if switch_ok(0, a, b) {
                    alpha[1][a * s + b] = (unary[0][a] + unary[1][b]) as f32;
                }
            }
        }
        for t in 1..n - 1 {
            for b in 0..s {
                for c in 0..s {
                    if !switch_ok(t, b, c) || unary[t + 1][c] == INF {
                        continue;
                    }
                    let mut best = INF;
                    let mut arg = 0;
                    for a in 0..s {
                        let v = f64::from(alpha[t][a * s + b]);
                        if v == INF {
                            continue;
                        }
                        let v = v + accel(t, a, b, c);
                        if v < best {
                            best = v;
                            arg = a;
                        }
                    }
                    alpha[t + 1][b * s + c] = (best + unary[t + 1][c]) as f32;
                    back[t + 1][b * s + c] = arg as u8;
                }
            }
        }
        // beta[t][(a, b)]: best cost of frames t+1.. given states a at t-1, b at t.
        let mut beta = vec![vec![INF as f32; ps]; n];
        for v in beta[n - 1].iter_mut() {
            *v = 0.0;
        }
        for t in (1..n - 1).rev() {
            for a in 0..s {
                for b in 0..s {
                    let mut best = INF;
                    for c in 0..s {
                        if !switch_ok(t, b, c) || unary[t + 1][c] == INF {
                            continue;
                        }
                        let v = f64::from(beta[t + 1][b * s + c]);
                        if v == INF {
                            continue;
                        }
                        let v = v + accel(t, a, b, c) + unary[t + 1][c];
                        best = best.min(v);
                    }
                    beta[t][a * s + b] = best as f32;
                }
            }
        }
        // Decode.
        let last = argmin(&alpha[n - 1]);
        let mut states = vec![0; n];
        let (mut a, mut b) = (last / s, last % s);
        states[n - 1] = b;
        states[n - 2] = a;
        for t in (2..n).rev() {
            let prev = back[t][a * s + b] as usize;
            states[t - 2] = prev;
            b = a;
            a = prev;
        }
        // Min-marginals per limb-frame.
        let total: Vec<f64> = (1..n)
            .map(|t| {
                alpha[t]
                    .iter()
                    .zip(&beta[t])
                    .map(|(x, y)| f64::from(*x) + f64::from(*y))
                    .fold(INF, f64::min)
            })
            .collect();
        let mut margin = vec![vec![0.0; k]; n];
        for t in 0..n {
            // Frame t is the second of pair t (t ≥ 1) or the first of pair 1 (t = 0).
            let pt = t.max(1);
            let best_total = total[pt - 1];
            for (j, m) in margin[t].iter_mut().enumerate() {
                let want = ((states[t] >> j) & 1) ^ 1;
                let mut best = INF;
                for a in 0..s {
                    for b in 0..s {
                        let st = if t == 0 { a } else { b };
                        if (st >> j) & 1 != want {
                            continue;
                        }
                        let v = f64::from(alpha[pt][a * s + b]) + f64::from(beta[pt][a * s + b]);
                        best = best.min(v);
                    }
                }
                *m = (best - best_total).max(0.0);
            }
        }
        GroupSolution { states, margin }
    }

    /// Acceleration tables of a unit limb whose true depth component is `zs[t]`: the near
    /// candidate has +|z|, the far one −|z|.
    fn plane_limb_accel(zs: &[f64]) -> Vec<[f64; 8]> {
        let n = zs.len();
        let cand = |t: usize, bit: usize| {
            let z = zs[t].abs() * if bit == 0 { 1.0 } else { -1.0 };
            [(1.0 - z * z).sqrt(), 0.0, z]
        };
        let mut accel = vec![[0.0; 8]; n];
        for t in 1..n - 1 {
            for (idx, cost) in accel[t].iter_mut().enumerate() {
                let (a, b, c) = ((idx >> 2) & 1, (idx >> 1) & 1, idx & 1);
                let (p, q, r) = (cand(t - 1, a), cand(t, b), cand(t + 1, c));
                *cost = (0..3).map(|i| (r[i] - 2.0 * q[i] + p[i]).powi(2)).sum();
            }
        }
        accel
    }

    #[test]
    fn a_group_with_no_path_under_its_switch_rules_switches_where_it_must() {
        // One limb that may never switch, but whose costs demand the far sign first and the
        // near one last: the rules give way (before, the decode followed infinite costs and
        // returned a sequence that broke both demands).
        let n = 12;
        let accel = vec![[0.0; 8]; n];
        let may = vec![false; n];
        let limbs = [GroupLimb {
            accel: &accel,
            may_switch: &may,
        }];
        let mut unary = vec![vec![0.0; 2]; n];
        unary[0][0] = INF;
        unary[n - 1][1] = INF;
        for margins in [false, true] {
            let sol = solve_group_with(&limbs, &unary, margins);
            assert_eq!(sol.states[0], 1, "margins {margins}");
            assert_eq!(sol.states[n - 1], 0, "margins {margins}");
            let switches = sol.states.windows(2).filter(|w| w[0] != w[1]).count();
            assert_eq!(switches, 1, "margins {margins}: {:?}", sol.states);
        }
    }

    #[test]
    fn long_takes_are_solved_in_windows_that_agree_with_one_piece() {
        // A limb crossing the image plane every 150 frames, over 1500 frames.
        let n = 1500;
        let zs: Vec<f64> = (0..n)
            .map(|t| 0.5 * (t as f64 * std::f64::consts::PI / 150.0).cos())
            .collect();
        let accel = plane_limb_accel(&zs);
        let may: Vec<bool> = zs.iter().map(|z| z.abs() < 0.1).collect();
        let limbs = [GroupLimb {
            accel: &accel,
            may_switch: &may,
        }];
        let mut unary = vec![vec![0.0; 2]; n];
        unary[0][1] = 1.0;
        let windowed = solve_group(&limbs, &unary);
        let whole = solve_window(&limbs, &unary, true);
        assert_eq!(windowed.states.len(), n);
        assert_eq!(windowed.states, whole.states);
        for t in 0..n {
            if zs[t].abs() > 1e-9 {
                assert_eq!(windowed.states[t], usize::from(zs[t] < 0.0), "frame {t}");
            }
        }
    }

    #[test]
    fn matches_the_exhaustive_search() {
        // A small deterministic pseudo-random generator: no test dependency needed.
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        // Cases 20.. are long enough for the two passes to run on their own threads.
        for case in 0..26 {
            let k = if case < 20 {
                1 + case % 6
            } else {
                1 + case % 4
            };
            let n = if case < 20 {
                3 + case % 7
            } else {
                60 + 3 * case
            };
            let accel: Vec<Vec<[f64; 8]>> = (0..k)
                .map(|_| (0..n).map(|_| std::array::from_fn(|_| rnd())).collect())
                .collect();
            let may: Vec<Vec<bool>> = (0..k)
                .map(|_| (0..n).map(|_| rnd() < 0.3).collect())
                .collect();
            let limbs: Vec<GroupLimb<'_>> = (0..k)
                .map(|j| GroupLimb {
                    accel: &accel[j],
                    may_switch: &may[j],
                })
                .collect();
            let unary: Vec<Vec<f64>> = (0..n)
                .map(|_| (0..1 << k).map(|_| rnd()).collect())
                .collect();
            let fast = solve_window(&limbs, &unary, true);
            let slow = solve_group_exhaustive(&limbs, &unary);
            assert_eq!(fast.states, slow.states, "case {case}");
            assert_eq!(fast.margin.len(), slow.margin.len(), "case {case}");
            let states_only = solve_window(&limbs, &unary, false);
            assert_eq!(
                states_only.states, slow.states,
                "case {case}: without margins"
            );
            assert!(states_only.margin.is_empty());
            for (a, b) in fast
                .margin
                .iter()
                .flatten()
                .zip(slow.margin.iter().flatten())
            {
                assert!((a - b).abs() < 1e-4, "case {case}: margin {a} vs {b}");
            }
        }
    }

    /// A limb whose depth goes +30° → −30° through the image plane: the acceleration cost must
    /// choose the crossing, and the hard switch rule must forbid a change away from the plane.
    #[test]
    fn crossing_is_chosen_by_acceleration() {
        let n = 21;
        // True z of the unit direction: linear from 0.5 to -0.5; x the rest.
        let zs: Vec<f64> = (0..n).map(|t| 0.5 - t as f64 / (n - 1) as f64).collect();
        let accel = plane_limb_accel(&zs);
        let may: Vec<bool> = zs.iter().map(|z| z.abs() < 0.2).collect();
        let limbs = [GroupLimb {
            accel: &accel,
            may_switch: &may,
        }];
        // Start pinned near (+) by a unary.
        let mut unary = vec![vec![0.0; 2]; n];
        unary[0][1] = 1.0;
        let sol = solve_group(&limbs, &unary);
        for t in 0..n {
            let want = if zs[t] >= 0.0 { 0 } else { 1 };
            if zs[t].abs() > 1e-9 {
                assert_eq!(sol.states[t], want, "frame {t}: {:?}", sol.states);
            }
        }
        // Far from the plane the other sign is costly; at the crossing it is nearly free.
        assert!(sol.margin[2][0] > 0.01, "{:?}", sol.margin);
    }
}
