//! Cubic Hermite key frames: glTF's CUBICSPLINE interpolation, fitted by least squares.
//!
//! Between keys a and b (frames, span L = b − a, u = (t − a)/L) every component follows
//! `p(u) = h00·v_a + h10·L·m⁺_a + h01·v_b + h11·L·m⁻_b` with the Hermite basis h00 = 2u³ − 3u² + 1,
//! h10 = u³ − 2u² + u, h01 = −2u³ + 3u², h11 = u³ − u² (glTF 2.0 spec, appendix C "Spline
//! Interpolation"; there the tangents are per second and multiplied by the key interval in
//! seconds, which is the same product L·m here with m per frame). A rotation is that spline on
//! the quaternion's four components, normalised afterwards, as the spec tells importers to do.
//!
//! Key values are the samples themselves (hemisphere-consistent, so components are continuous);
//! glTF gives every key its own in- and out-tangent, so given the key frames each span's two
//! tangents are independent and are fitted by least squares to the samples inside the span
//! (then reweighted after Lawson toward the smallest largest error when least squares misses
//! the tolerance by a little). Spans are then independent, and the fewest keys that keep every
//! frame within the tolerance is a shortest path over the frames (dynamic programming over
//! spans up to [`MAX_SPAN_FRAMES`]). Every error is measured on the values rounded to f32, as
//! the file stores them.
//!
//! Cost (a capture needs ≤ 30 ms for 31 joints × 325 frames, linear in the take's length):
//! the basis and the normal equations depend on the span length only, so they are tabulated
//! once, and the samples' moments grow one frame at a time from each start key: every span's
//! least-squares tangents cost O(1) (the four components share the 2×2 system). The check
//! stays O(span) and exact at every frame, but without a square root or arctangent
//! ([`AngleBound`]). The search skips spans that cannot give their end fewer keys or, at equal
//! keys, a smaller summed error (branch and bound), and stops from a start key once a fit
//! misses far or several times in a row. Those limits can only cost a key, never the bound.
//! Measured (`examples/keys_speed.rs`): ~0.36 ms CPU per joint of 325 frames, ~35× less than
//! the plain search over all spans, with 0.0–0.1 points more keys on the walks.

/// Longest span (frames) tried between two keys: 40 frames is 1.6 s at 25 fps, longer than
/// any stretch of human motion a single cubic follows within a fraction of a degree, and it
/// bounds the work at O(frames × 40²) per curve (far less in practice, see above).
pub const MAX_SPAN_FRAMES: usize = 40;
/// A span with a frame beyond this many tolerances ends the search for longer spans from the
/// same key: they would only be worse. Like the next three limits it can only cost a rare
/// longer span (a key more), never the bound: every span kept is checked at every frame.
/// (8× and no limit on misses in a row: ≤ 0.04 points fewer keys on the walks, ~3× the time.)
const GIVE_UP_FACTOR: f64 = 4.0;
/// This many span lengths in a row that miss the tolerance from one key also end its search
/// (a fit that misses keeps missing as the span grows).
const MISSES_IN_A_ROW: usize = 3;
/// Spans whose least-squares fit misses the tolerance by at most this factor get Lawson's
/// reweighting toward the minimax fit, and only when the span would give its end frame fewer
/// keys (a tie only picks between paths with as many keys). Measured on the walks: the spans
/// it rescues missed by < 1.5× and 90 % were in within 4 iterations; it fails on 4 of 5
/// spans, so wider ranges and more iterations cost ~2× time for ~0.07 points fewer keys.
const LAWSON_RANGE: f64 = 1.5;
/// Lawson iterations per span (see [`LAWSON_RANGE`]).
const LAWSON_ITERATIONS: usize = 4;
/// Ridge weight pulling both tangents of a span toward its chord: it makes the 2×2 normal
/// equations solvable for spans with zero or one interior frame and is far too small to matter
/// otherwise (the Hermite basis squared sums to ~0.02 per interior frame).
const RIDGE: f64 = 1e-6;

/// One key of a cubic Hermite curve: value and the in-/out-tangents per frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HermiteKey<const N: usize> {
    /// Tangent arriving at the key (units per frame).
    pub in_tangent: [f64; N],
    /// Value at the key.
    pub value: [f64; N],
    /// Tangent leaving the key (units per frame).
    pub out_tangent: [f64; N],
}

/// The value of the span from key `ka` (frame a) to `kb` (frame b) at frame t, a ≤ t ≤ b.
pub fn eval_span<const N: usize>(
    ka: &HermiteKey<N>,
    kb: &HermiteKey<N>,
    a: usize,
    b: usize,
    t: f64,
) -> [f64; N] {
    let l = (b - a) as f64;
    let u = (t - a as f64) / l;
    let [h00, h10, h01, h11] = basis(u);
    std::array::from_fn(|c| {
        h00 * ka.value[c]
            + h10 * l * ka.out_tangent[c]
            + h01 * kb.value[c]
            + h11 * l * kb.in_tangent[c]
    })
}

/// Samples a whole curve at frame `t` (before the first key: the first value; after the last:
/// the last value, as glTF clamps).
pub fn sample<const N: usize>(frames: &[usize], keys: &[HermiteKey<N>], t: usize) -> [f64; N] {
    let i = frames.partition_point(|&f| f <= t);
    if i == 0 {
        return keys[0].value;
    }
    if i >= frames.len() || frames[i - 1] == t {
        return keys[i - 1].value;
    }
    eval_span(&keys[i - 1], &keys[i], frames[i - 1], frames[i], t as f64)
}

fn basis(u: f64) -> [f64; 4] {
    let (u2, u3) = (u * u, u * u * u);
    [
        2.0 * u3 - 3.0 * u2 + 1.0,
        u3 - 2.0 * u2 + u,
        -2.0 * u3 + 3.0 * u2,
        u3 - u2,
    ]
}

/// Rounds to the nearest f32, as the file stores it.
fn f32r<const N: usize>(v: [f64; N]) -> [f64; N] {
    v.map(|x| x as f32 as f64)
}

/// `num / den` as a tolerance ratio: infinite for NaN, and for a zero `den` (zero tolerance)
/// 0 when `num` is 0, else infinite.
fn ratio(num: f64, den: f64) -> f64 {
    if den > 0.0 {
        let r = num / den;
        if r >= 0.0 { r } else { f64::INFINITY }
    } else if num == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

/// How far an interpolated value may stray from the sample at its frame.
pub trait Bound<const N: usize> {
    /// (error / tolerance)² of value `p` at frame `t`, or a function of the error that rises
    /// with it and is ≤ 1 exactly when `p` is within the tolerance; infinite for NaN. The
    /// search minimises its sum over the frames to break ties.
    fn ratio2(&self, p: &[f64; N], t: usize) -> f64;
}

/// An error function and its tolerance: `err(p, t) ≤ tol` bounds each frame.
pub struct ErrBound<'a, const N: usize> {
    /// The error of value `p` at frame `t`.
    pub err: &'a dyn Fn([f64; N], usize) -> f64,
    /// The largest error allowed.
    pub tol: f64,
}

impl<const N: usize> Bound<N> for ErrBound<'_, N> {
    fn ratio2(&self, p: &[f64; N], t: usize) -> f64 {
        let e = (self.err)(*p, t);
        ratio(e * e, self.tol * self.tol)
    }
}

/// Quaternion samples (x, y, z, w; any length, any sign) and an angle tolerance: the spline
/// value, normalised, must be within `tol` radians of the sample's rotation at every frame.
pub struct AngleBound<'a> {
    q: &'a [[f64; 4]],
    tan2: f64,
}

impl<'a> AngleBound<'a> {
    /// Bound to the samples `q` within `tol` radians.
    pub fn new(q: &'a [[f64; 4]], tol: f64) -> Self {
        let half = 0.5 * tol.clamp(0.0, std::f64::consts::PI);
        Self {
            q,
            tan2: half.tan() * half.tan(),
        }
    }
}

impl Bound<4> for AngleBound<'_> {
    /// The angle θ between p and q has tan²(θ/2) = |vec(p̄q)|² / (p·q)², and by Lagrange's
    /// identity |vec(p̄q)|² = Σ_{i<j} (p_i q_j − p_j q_i)²: no normalisation, square root or
    /// arctangent, and no cancellation near θ = 0 (unlike 1 − (p·q)²). The ratio is
    /// tan²(θ/2) / tan²(tol/2), ≤ 1 exactly when θ ≤ tol (as `angle_between` measures it).
    #[inline]
    fn ratio2(&self, p: &[f64; 4], t: usize) -> f64 {
        let [p0, p1, p2, p3] = *p;
        let [q0, q1, q2, q3] = self.q[t];
        let d = p0 * q0 + p1 * q1 + p2 * q2 + p3 * q3;
        let c = [
            p0 * q1 - p1 * q0,
            p0 * q2 - p2 * q0,
            p0 * q3 - p3 * q0,
            p1 * q2 - p2 * q1,
            p1 * q3 - p3 * q1,
            p2 * q3 - p3 * q2,
        ];
        let s: f64 = c.iter().map(|x| x * x).sum();
        let d2 = d * d;
        if d2 == 0.0 || d2.is_nan() {
            // A zero value or a right angle to the sample (θ = 180°).
            return f64::INFINITY;
        }
        ratio(s, self.tan2 * d2)
    }
}

/// Points and a distance tolerance: the spline value must be within `tol` of the sample
/// (Euclidean) at every frame.
pub struct DistanceBound<'a, const N: usize> {
    x: &'a [[f64; N]],
    tol2: f64,
}

impl<'a, const N: usize> DistanceBound<'a, N> {
    /// Bound to the samples `x` within distance `tol`.
    pub fn new(x: &'a [[f64; N]], tol: f64) -> Self {
        let tol = tol.max(0.0);
        Self { x, tol2: tol * tol }
    }
}

impl<const N: usize> Bound<N> for DistanceBound<'_, N> {
    #[inline]
    fn ratio2(&self, p: &[f64; N], t: usize) -> f64 {
        let x = &self.x[t];
        let d2: f64 = (0..N).map(|c| (p[c] - x[c]) * (p[c] - x[c])).sum();
        ratio(d2, self.tol2)
    }
}

/// Weighted least-squares out-tangent of frame a and in-tangent of frame b = a + `span`
/// (both per frame, rounded to f32) for the samples `x` strictly inside the span, the key
/// values `va`, `vb` given; `w[k − 1]` weighs frame a + k. The same normal equations as the
/// unweighted fit ([`SpanMoments::fit`]) with the weights in, written for the per-frame
/// tangents (basis h10·L, h11·L; the ridge scaled by L² to match).
fn fit_weighted<const N: usize>(
    x: &[[f64; N]],
    tb: &Tables,
    a: usize,
    span: usize,
    (va, vb): (&[f64; N], &[f64; N]),
    w: &[f64],
) -> TangentPair<N> {
    let l = span as f64;
    let ridge = RIDGE * l * l;
    let chord: [f64; N] = std::array::from_fn(|c| vb[c] - va[c]);
    let (mut s11, mut s12, mut s22) = (ridge, 0.0, ridge);
    let mut r1 = chord.map(|d| RIDGE * l * d);
    let mut r2 = r1;
    let row = &tb.basis[span * ROW + 1..span * ROW + span];
    for ((h, xt), &wt) in row.iter().zip(&x[a + 1..a + span]).zip(w) {
        let [h00, h10, h01, h11] = *h;
        s11 += wt * h10 * h10;
        s12 += wt * h10 * h11;
        s22 += wt * h11 * h11;
        for c in 0..N {
            let r = xt[c] - h00 * va[c] - h01 * vb[c];
            r1[c] += wt * h10 * r;
            r2[c] += wt * h11 * r;
        }
    }
    let det = s11 * s22 - s12 * s12;
    let out_a = std::array::from_fn(|c| (s22 * r1[c] - s12 * r2[c]) / det);
    let in_b = std::array::from_fn(|c| (s11 * r2[c] - s12 * r1[c]) / det);
    (f32r(out_a), f32r(in_b))
}

/// What depends on the span length only, built once: the basis at every interior frame and
/// the sums of its products that make the normal equations.
struct Tables {
    /// `basis[L·(MAX_SPAN_FRAMES + 1) + k]` = [h00, h10·L, h01, h11·L] at u = k/L, the
    /// factors [`eval_span`] multiplies the key values and tangents by (same rounding).
    basis: Vec<[f64; 4]>,
    /// Per span length L, the normal equations' data-free parts.
    sums: Vec<SpanSolve>,
}

/// The unweighted normal equations of a span of length L, solved but for the data: the
/// tangents are `out = o1·r1 + o2·r2`, `in = i1·r1 + i2·r2` (per frame) with right-hand
/// sides `r1 = P10 + chord·k1`, `r2 = P11 + chord·k2`, where `P1x = Σ h1x·(x − v_a)` over the
/// interior frames.
#[derive(Clone, Copy, Default)]
struct SpanSolve {
    /// 1 / L³, the scale of the moments' polynomials.
    inv_l3: f64,
    o1: f64,
    o2: f64,
    i1: f64,
    i2: f64,
    /// RIDGE − Σ h10·h01 and RIDGE − Σ h11·h01: the chord's share of the right-hand sides.
    k1: f64,
    k2: f64,
}

const ROW: usize = MAX_SPAN_FRAMES + 1;

fn tables() -> &'static Tables {
    static TABLES: std::sync::OnceLock<Tables> = std::sync::OnceLock::new();
    TABLES.get_or_init(|| {
        let mut basis = vec![[0.0; 4]; ROW * ROW];
        let mut sums = vec![SpanSolve::default(); ROW];
        for span in 1..ROW {
            let l = span as f64;
            let (mut s11, mut s12, mut s22, mut g1, mut g2) = (RIDGE, 0.0, RIDGE, 0.0, 0.0);
            for k in 0..=span {
                let [h00, h10, h01, h11] = basis_at(k, span);
                basis[span * ROW + k] = [h00, h10 * l, h01, h11 * l];
                if k > 0 && k < span {
                    s11 += h10 * h10;
                    s12 += h10 * h11;
                    s22 += h11 * h11;
                    g1 += h10 * h01;
                    g2 += h11 * h01;
                }
            }
            // X = L·m⁺_a, Y = L·m⁻_b solve the 2×2 system; divide by L for per frame.
            let dl = (s11 * s22 - s12 * s12) * l;
            sums[span] = SpanSolve {
                inv_l3: 1.0 / (l * l * l),
                o1: s22 / dl,
                o2: -s12 / dl,
                i1: -s12 / dl,
                i2: s11 / dl,
                k1: RIDGE - g1,
                k2: RIDGE - g2,
            };
        }
        Tables { basis, sums }
    })
}

/// The basis at frame a + k of a span of length `span`, with u computed as [`eval_span`]
/// does for frame t = a + k (t − a is exact in f64).
fn basis_at(k: usize, span: usize) -> [f64; 4] {
    basis(k as f64 / span as f64)
}

/// Moments Σ k^j (x_{a+k} − v_a), j = 1..3, over a span's interior frames k = 1..L−1, grown
/// one frame at a time as the span from key a lengthens: the unweighted least-squares
/// tangents of every span from a then cost O(1) each (h10 = (k³ − 2Lk² + L²k)/L³ and
/// h11 = (k³ − Lk²)/L³ are polynomials in k, and residuals against the chord use
/// h00 = 1 − h01).
struct SpanMoments<const N: usize> {
    m1: [f64; N],
    m2: [f64; N],
    m3: [f64; N],
}

impl<const N: usize> SpanMoments<N> {
    fn new() -> Self {
        Self {
            m1: [0.0; N],
            m2: [0.0; N],
            m3: [0.0; N],
        }
    }

    /// Adds interior frame a + k with sample `x`.
    #[inline]
    fn add(&mut self, k: usize, x: &[f64; N], va: &[f64; N]) {
        let (k1, k2) = (k as f64, (k * k) as f64);
        let k3 = k2 * k1;
        for c in 0..N {
            let y = x[c] - va[c];
            self.m1[c] += k1 * y;
            self.m2[c] += k2 * y;
            self.m3[c] += k3 * y;
        }
    }

    /// Least-squares out-tangent of a and in-tangent of b = a + `span` (per frame, rounded to
    /// f32), key values `va`, `vb`.
    #[inline]
    fn fit(&self, s: &SpanSolve, span: usize, va: &[f64; N], vb: &[f64; N]) -> TangentPair<N> {
        let l = span as f64;
        let mut out_a = [0.0; N];
        let mut in_b = [0.0; N];
        for c in 0..N {
            let chord = vb[c] - va[c];
            let p10 = (self.m3[c] - 2.0 * l * self.m2[c] + l * l * self.m1[c]) * s.inv_l3;
            let p11 = (self.m3[c] - l * self.m2[c]) * s.inv_l3;
            let r1 = p10 + chord * s.k1;
            let r2 = p11 + chord * s.k2;
            out_a[c] = s.o1 * r1 + s.o2 * r2;
            in_b[c] = s.i1 * r1 + s.i2 * r2;
        }
        (f32r(out_a), f32r(in_b))
    }
}

/// A span's out-tangent of its first key and in-tangent of its last.
type TangentPair<const N: usize> = ([f64; N], [f64; N]);

/// Largest and summed ratio² over the span (a, a + span) with the given key values and
/// tangents, each frame's ratio² into `e[k − 1]`; stops early (the figures then partial) at
/// the first frame beyond `stop2` or once the sum exceeds `budget`.
#[allow(clippy::too_many_arguments)]
#[inline]
fn check_span<const N: usize, B: Bound<N>>(
    bound: &B,
    tb: &Tables,
    a: usize,
    span: usize,
    (va, vb): (&[f64; N], &[f64; N]),
    (out_a, in_b): &TangentPair<N>,
    (stop2, budget): (f64, f64),
    e: &mut [f64; MAX_SPAN_FRAMES],
) -> (f64, f64) {
    let row = &tb.basis[span * ROW..span * ROW + span];
    let (mut worst, mut sum) = (0.0f64, 0.0);
    for (k, h) in row.iter().enumerate().skip(1) {
        let p: [f64; N] =
            std::array::from_fn(|c| h[0] * va[c] + h[1] * out_a[c] + h[2] * vb[c] + h[3] * in_b[c]);
        let r = bound.ratio2(&p, a + k);
        e[k - 1] = r;
        sum += r;
        worst = worst.max(r);
        if r > stop2 || sum > budget {
            break;
        }
    }
    (worst, sum)
}

/// Fewest keys with the samples as key values such that `err(interpolated value, frame)` stays
/// within `tol` at every frame (a dynamic programme over spans); returns the key frames and
/// the keys. `x` must be continuous (hemisphere-consistent for quaternions).
pub fn reduce<const N: usize>(
    x: &[[f64; N]],
    err: &dyn Fn([f64; N], usize) -> f64,
    tol: f64,
) -> (Vec<usize>, Vec<HermiteKey<N>>) {
    reduce_within(x, &ErrBound { err, tol })
}

/// No key count yet.
const UNREACHED: u32 = u32::MAX;

/// The best way found so far to reach a frame: summed ratio² of the frames up to it, the
/// previous key, its out-tangent and this frame's in-tangent.
#[derive(Clone, Copy)]
struct Step<const N: usize> {
    sse: f64,
    prev: usize,
    out_a: [f64; N],
    in_b: [f64; N],
}

/// [`reduce`] for any [`Bound`]: the fewest keys (sample values rounded to f32) whose spline
/// stays within the bound at every frame, ties broken by the least summed ratio².
pub fn reduce_within<const N: usize, B: Bound<N>>(
    x: &[[f64; N]],
    bound: &B,
) -> (Vec<usize>, Vec<HermiteKey<N>>) {
    let n = x.len();
    if n == 0 {
        return (Vec::new(), Vec::new());
    }
    let v: Vec<[f64; N]> = x.iter().map(|p| f32r(*p)).collect();
    let tb = tables();
    let give_up2 = GIVE_UP_FACTOR * GIVE_UP_FACTOR;
    let lawson2 = LAWSON_RANGE * LAWSON_RANGE;
    // Key counts apart from the steps: the inner loop reads them for every span.
    let mut count = vec![UNREACHED; n];
    count[0] = 1;
    let mut steps = vec![
        Step {
            sse: 0.0,
            prev: 0,
            out_a: [0.0; N],
            in_b: [0.0; N],
        };
        n
    ];
    let mut e = [0.0; MAX_SPAN_FRAMES];
    for a in 0..n - 1 {
        if count[a] == UNREACHED {
            continue;
        }
        let cand = count[a] + 1;
        let sse_a = steps[a].sse;
        let va = &v[a];
        let mut moments = SpanMoments::new();
        let mut misses = 0;
        for b in a + 1..n.min(a + MAX_SPAN_FRAMES + 1) {
            let span = b - a;
            if span >= 2 {
                moments.add(span - 1, &x[b - 1], va);
            }
            // A span that cannot give b fewer keys, nor as few, cannot win: skip its check
            // (counts only fall as the search goes on).
            if cand > count[b] {
                continue;
            }
            let vb = &v[b];
            let mut tangents = moments.fit(&tb.sums[span], span, va, vb);
            let improves = cand < count[b];
            // A tie only wins with a smaller summed error: its check stops at the first frame
            // out of bounds or once the sum reaches the incumbent's.
            let limits = if improves {
                (give_up2, f64::INFINITY)
            } else if sse_a < steps[b].sse {
                (1.0, steps[b].sse - sse_a)
            } else {
                continue;
            };
            let (mut worst, mut sum) =
                check_span(bound, tb, a, span, (va, vb), &tangents, limits, &mut e);
            if worst > give_up2 {
                break;
            }
            if worst > 1.0
                && worst <= lawson2
                && improves
                && let Some((t, s)) = lawson(x, bound, tb, a, b, (va, vb), &mut e, worst)
            {
                (tangents, worst, sum) = (t, 1.0, s);
            }
            if worst > 1.0 {
                misses += 1;
                if misses >= MISSES_IN_A_ROW {
                    break;
                }
                continue;
            }
            if sum > limits.1 {
                // A tie that lost before its last frame: in bounds so far, so no miss.
                misses = 0;
                continue;
            }
            misses = 0;
            let sse = sse_a + sum;
            if cand < count[b] || sse < steps[b].sse {
                count[b] = cand;
                steps[b] = Step {
                    sse,
                    prev: a,
                    out_a: tangents.0,
                    in_b: tangents.1,
                };
            }
        }
    }
    let key = |t: usize, out_tangent: [f64; N], in_tangent: [f64; N]| HermiteKey {
        in_tangent,
        value: v[t],
        out_tangent,
    };
    // Backtrack from the last frame. A one-frame span has no interior, so every frame is
    // reached from its predecessor; the fallback is that span with chord tangents.
    let mut frames = vec![n - 1];
    let mut keys = vec![key(n - 1, [0.0; N], [0.0; N])];
    let mut b = n - 1;
    while b > 0 {
        let (a, out_a, in_b) = if count[b] != UNREACHED && steps[b].prev < b {
            (steps[b].prev, steps[b].out_a, steps[b].in_b)
        } else {
            let d: [f64; N] = std::array::from_fn(|c| v[b][c] - v[b - 1][c]);
            (b - 1, f32r(d), f32r(d))
        };
        keys.last_mut().expect("one key per frame").in_tangent = in_b;
        frames.push(a);
        keys.push(key(a, out_a, [0.0; N]));
        b = a;
    }
    frames.reverse();
    keys.reverse();
    // The first in-tangent and the last out-tangent are never used; the spec's implementation
    // note asks for zeros there (they are).
    (frames, keys)
}

/// Lawson's iteration on the span (a, b) whose least-squares fit misses by a little (`e`
/// holds its ratio² per frame, `worst` the largest): weights times the error, toward the
/// smallest largest error. Returns the tangents and summed ratio² of the first fit within the
/// bound, if one is found.
#[allow(clippy::too_many_arguments)]
fn lawson<const N: usize, B: Bound<N>>(
    x: &[[f64; N]],
    bound: &B,
    tb: &Tables,
    a: usize,
    b: usize,
    (va, vb): (&[f64; N], &[f64; N]),
    e: &mut [f64; MAX_SPAN_FRAMES],
    mut worst: f64,
) -> Option<(TangentPair<N>, f64)> {
    let span = b - a;
    let m = span - 1;
    // Lawson weighs by the error itself, not its square.
    let mut err = [0.0; MAX_SPAN_FRAMES];
    for i in 0..m {
        err[i] = e[i].sqrt();
    }
    let mut w = [1.0; MAX_SPAN_FRAMES];
    let mut e2 = [0.0; MAX_SPAN_FRAMES];
    for _ in 0..LAWSON_ITERATIONS {
        let norm: f64 = (0..m).map(|i| w[i] * err[i]).sum();
        if !(norm > 0.0 && norm.is_finite()) {
            return None;
        }
        for i in 0..m {
            w[i] *= err[i] / norm;
        }
        let t2 = fit_weighted(x, tb, a, span, (va, vb), &w[..m]);
        let (w2, s2) = check_span(
            bound,
            tb,
            a,
            span,
            (va, vb),
            &t2,
            (f64::INFINITY, f64::INFINITY),
            &mut e2,
        );
        if w2 <= 1.0 {
            return Some((t2, s2));
        }
        if w2 < worst {
            worst = w2;
            for i in 0..m {
                err[i] = e2[i].sqrt();
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cubic_needs_two_keys_and_a_kink_three() {
        // x(t) = t³ − 3t on 0..30 frames: one cubic, so the fit is exact.
        let x: Vec<[f64; 1]> = (0..30)
            .map(|t| {
                let s = t as f64 / 10.0;
                [s * s * s - 3.0 * s]
            })
            .collect();
        let err = |p: [f64; 1], t: usize| (p[0] - x[t][0]).abs();
        let (frames, keys) = reduce(&x, &err, 1e-4);
        assert_eq!(frames, vec![0, 29]);
        // Hand-computed derivative per frame at t = 0: (3·0 − 3)/10 = −0.3.
        assert!((keys[0].out_tangent[0] + 0.3).abs() < 1e-4, "{keys:?}");
        // |t − 15|: a kink needs a key on it.
        let y: Vec<[f64; 1]> = (0..31).map(|t| [(t as f64 - 15.0).abs()]).collect();
        let err = |p: [f64; 1], t: usize| (p[0] - y[t][0]).abs();
        assert_eq!(reduce(&y, &err, 1e-3).0, vec![0, 15, 30]);
    }

    #[test]
    fn angle_bound_agrees_with_angle_between() {
        use monocap_core::glam::{DQuat, DVec3};
        use monocap_core::rotation::angle_between;
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut near = 0;
        for _ in 0..20_000 {
            let tol = rng.random_range(0.0005..0.1);
            let axis = DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            let q = DQuat::from_scaled_axis(axis * 3.0);
            // Off by 0–2 tolerances about a random axis; p not normalised and of either sign.
            let off = DQuat::from_scaled_axis(
                axis.any_orthonormal_vector() * tol * rng.random_range(0.0..2.0),
            );
            let scale = rng.random_range(0.5..2.0) * if rng.random_bool(0.5) { -1.0 } else { 1.0 };
            let p = (off * q) * scale;
            let x = [q.to_array()];
            let r = AngleBound::new(&x, tol).ratio2(&p.to_array(), 0);
            let angle = angle_between(p, q);
            // Exactly on the boundary the two roundings may differ; nowhere else.
            if (angle / tol - 1.0).abs() < 1e-12 {
                near += 1;
                continue;
            }
            assert_eq!(r <= 1.0, angle <= tol, "{angle} vs {tol}: {r}");
            // The ratio is tan²(θ/2) / tan²(tol/2).
            let expect = ((0.5 * angle).tan() / (0.5 * tol).tan()).powi(2);
            assert!(
                (r - expect).abs() <= 1e-9 * expect.max(1.0),
                "{r} vs {expect}"
            );
        }
        assert!(near < 10, "{near}");
        // 180° apart, a zero value and NaN are out of every bound.
        let x = [[0.0, 0.0, 0.0, 1.0]];
        let b = AngleBound::new(&x, 1.0);
        assert_eq!(b.ratio2(&[1.0, 0.0, 0.0, 0.0], 0), f64::INFINITY);
        assert_eq!(b.ratio2(&[0.0; 4], 0), f64::INFINITY);
        assert_eq!(b.ratio2(&[f64::NAN, 0.0, 0.0, 1.0], 0), f64::INFINITY);
        // Zero tolerance: only the exact rotation (any scale) is in.
        let b = AngleBound::new(&x, 0.0);
        assert_eq!(b.ratio2(&[0.0, 0.0, 0.0, -2.0], 0), 0.0);
        assert_eq!(b.ratio2(&[1e-9, 0.0, 0.0, 1.0], 0), f64::INFINITY);
    }

    #[test]
    fn moment_fit_matches_the_direct_normal_equations() {
        // The O(1) fit from running moments against the normal equations summed frame by
        // frame (unit weights), for every span length from several start keys.
        let x: Vec<[f64; 4]> = (0..200)
            .map(|t| {
                let s = t as f64 * 0.07;
                [s.sin(), (1.3 * s).cos(), 0.2 * s, (0.5 * s).sin() * s.cos()]
            })
            .collect();
        let v: Vec<[f64; 4]> = x.iter().map(|p| f32r(*p)).collect();
        let tb = tables();
        let ones = [1.0; MAX_SPAN_FRAMES];
        for a in [0, 17, 150] {
            let mut m = SpanMoments::new();
            for b in a + 1..(a + MAX_SPAN_FRAMES + 1).min(x.len()) {
                let span = b - a;
                if span >= 2 {
                    m.add(span - 1, &x[b - 1], &v[a]);
                }
                let fast = m.fit(&tb.sums[span], span, &v[a], &v[b]);
                let direct = fit_weighted(&x, tb, a, span, (&v[a], &v[b]), &ones[..span - 1]);
                for c in 0..4 {
                    for (f, d) in [(fast.0[c], direct.0[c]), (fast.1[c], direct.1[c])] {
                        // Both are rounded to f32: equal up to an f32 step.
                        assert!(
                            (f - d).abs() <= 2e-7 * d.abs().max(1e-3),
                            "{a}..{b}: {f} vs {d}"
                        );
                    }
                }
            }
        }
    }
}
