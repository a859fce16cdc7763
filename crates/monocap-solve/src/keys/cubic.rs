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
//! the tolerance by a little). Spans are then independent, and the fewest keys that keep every frame within the tolerance
//! is a shortest path over the frames (dynamic programming over all spans up to
//! [`MAX_SPAN_FRAMES`]). Every error is measured on the values rounded to f32, as the file
//! stores them.

/// Longest span (frames) tried between two keys: 40 frames is 1.6 s at 25 fps, longer than
/// any stretch of human motion a single cubic follows within a fraction of a degree, and it
/// bounds the work at O(frames × 40²) per curve.
pub const MAX_SPAN_FRAMES: usize = 40;
/// A span whose fitted error exceeds this many tolerances ends the search for longer spans
/// from the same key: they would only be worse (the dynamic programme stays correct either
/// way, it may just miss a rare longer span).
const GIVE_UP_FACTOR: f64 = 8.0;
/// Spans whose least-squares fit misses the tolerance by at most this factor get Lawson's
/// reweighting toward the minimax fit (further off, it rarely gets there).
const LAWSON_RANGE: f64 = 2.0;
/// Lawson iterations per span: the largest error settles within a handful.
const LAWSON_ITERATIONS: usize = 12;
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

/// Weighted least-squares out-tangent of frame a and in-tangent of frame b (both per frame,
/// rounded to f32) for the samples `x` strictly inside the span, the key values `va`, `vb`
/// given; `w[t − a − 1]` weighs frame t (all 1 when `w` is empty).
fn fit_span<const N: usize>(
    x: &[[f64; N]],
    va: [f64; N],
    vb: [f64; N],
    a: usize,
    b: usize,
    w: &[f64],
) -> ([f64; N], [f64; N]) {
    let l = (b - a) as f64;
    let chord: [f64; N] = std::array::from_fn(|c| vb[c] - va[c]);
    let (mut s11, mut s12, mut s22) = (RIDGE, 0.0, RIDGE);
    let mut r1 = chord.map(|d| RIDGE * d);
    let mut r2 = r1;
    for (t, xt) in x.iter().enumerate().take(b).skip(a + 1) {
        let wt = w.get(t - a - 1).copied().unwrap_or(1.0);
        let [h00, h10, h01, h11] = basis((t - a) as f64 / l);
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
    // X = L·m⁺_a, Y = L·m⁻_b; divide by L for per-frame tangents.
    let out_a = std::array::from_fn(|c| (s22 * r1[c] - s12 * r2[c]) / det / l);
    let in_b = std::array::from_fn(|c| (s11 * r2[c] - s12 * r1[c]) / det / l);
    (f32r(out_a), f32r(in_b))
}

/// Fewest keys with the samples as key values such that `err(interpolated value, frame)` stays
/// within `tol` at every frame (a dynamic programme over spans); returns the key frames and
/// the keys. `x` must be continuous (hemisphere-consistent for quaternions).
pub fn reduce<const N: usize>(
    x: &[[f64; N]],
    err: &dyn Fn([f64; N], usize) -> f64,
    tol: f64,
) -> (Vec<usize>, Vec<HermiteKey<N>>) {
    let raw: Vec<[f64; N]> = x.iter().map(|v| f32r(*v)).collect();
    reduce_with(x, &raw, err, tol)
}

/// The dynamic programme with key values `v` (one per frame).
fn reduce_with<const N: usize>(
    x: &[[f64; N]],
    v: &[[f64; N]],
    err: &dyn Fn([f64; N], usize) -> f64,
    tol: f64,
) -> (Vec<usize>, Vec<HermiteKey<N>>) {
    let n = x.len();
    if n == 0 {
        return (Vec::new(), Vec::new());
    }
    let key = |t: usize, out_tangent: [f64; N], in_tangent: [f64; N]| HermiteKey {
        in_tangent,
        value: v[t],
        out_tangent,
    };
    // best[b] = (keys up to and including b, summed squared error, previous key, out-tangent
    // of the previous key, in-tangent of this one).
    type Step<const N: usize> = (usize, f64, usize, [f64; N], [f64; N]);
    let mut best: Vec<Option<Step<N>>> = vec![None; n];
    best[0] = Some((1, 0.0, 0, [0.0; N], [0.0; N]));
    for a in 0..n - 1 {
        let Some((count, sse, ..)) = best[a] else {
            continue;
        };
        for b in a + 1..n.min(a + MAX_SPAN_FRAMES + 1) {
            let Some(fit) = fit_checked(x, v[a], v[b], a, b, err, tol) else {
                continue;
            };
            if fit.worst > tol * GIVE_UP_FACTOR && b > a + 1 {
                break;
            }
            if fit.worst > tol {
                continue;
            }
            let sum2: f64 = fit.errors.iter().map(|e| e * e).sum();
            let cand = (count + 1, sse + sum2, a, fit.out_a, fit.in_b);
            let better = match best[b] {
                None => true,
                Some((c, s, ..)) => (cand.0, cand.1) < (c, s),
            };
            if better {
                best[b] = Some(cand);
            }
        }
    }
    // Backtrack from the last frame. A one-frame span has no interior, so every frame is
    // reached from its predecessor; the fallback is that span with chord tangents.
    let mut frames = vec![n - 1];
    let mut keys = vec![key(n - 1, [0.0; N], [0.0; N])];
    let mut b = n - 1;
    while b > 0 {
        let (a, out_a, in_b) = match best[b] {
            Some((_, _, a, o, i)) => (a, o, i),
            None => {
                let d: [f64; N] = std::array::from_fn(|c| v[b][c] - v[b - 1][c]);
                (b - 1, f32r(d), f32r(d))
            }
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

/// A span's fitted tangents and the errors at the frames inside it.
struct SpanFit<const N: usize> {
    out_a: [f64; N],
    in_b: [f64; N],
    errors: Vec<f64>,
    worst: f64,
}

/// Fits the span (a, b) with key values `va`, `vb`: least squares, then, when that misses the
/// tolerance by a little, Lawson's iteration (weights times the error) toward the smallest
/// largest error. `None` never happens for a well-posed span; it guards a singular fit.
fn fit_checked<const N: usize>(
    x: &[[f64; N]],
    va: [f64; N],
    vb: [f64; N],
    a: usize,
    b: usize,
    err: &dyn Fn([f64; N], usize) -> f64,
    tol: f64,
) -> Option<SpanFit<N>> {
    let errors = |(out_a, in_b): ([f64; N], [f64; N])| -> Vec<f64> {
        let ka = HermiteKey {
            in_tangent: [0.0; N],
            value: va,
            out_tangent: out_a,
        };
        let kb = HermiteKey {
            in_tangent: in_b,
            value: vb,
            out_tangent: [0.0; N],
        };
        (a + 1..b)
            .map(|t| err(eval_span(&ka, &kb, a, b, t as f64), t))
            .collect()
    };
    let worst_of = |e: &[f64]| e.iter().copied().fold(0.0f64, f64::max);
    let mut tangents = fit_span(x, va, vb, a, b, &[]);
    let mut e = errors(tangents);
    let mut worst = worst_of(&e);
    if worst > tol && worst <= tol * LAWSON_RANGE {
        let mut w = vec![1.0; b - a - 1];
        for _ in 0..LAWSON_ITERATIONS {
            let norm: f64 = w.iter().zip(&e).map(|(wi, ei)| wi * ei).sum();
            if !(norm > 0.0 && norm.is_finite()) {
                break;
            }
            for (wi, ei) in w.iter_mut().zip(&e) {
                *wi *= ei / norm;
            }
            let t2 = fit_span(x, va, vb, a, b, &w);
            let e2 = errors(t2);
            let w2 = worst_of(&e2);
            if w2 < worst {
                (tangents, e, worst) = (t2, e2, w2);
            }
            if worst <= tol {
                break;
            }
        }
    }
    worst.is_finite().then_some(SpanFit {
        out_a: tangents.0,
        in_b: tangents.1,
        errors: e,
        worst,
    })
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
}
