//! Smoothing: a zero-phase Butterworth low-pass for the tracks (filtfilt), and the asymmetric
//! Whittaker smoother that turns per-frame depth bounds into a smooth depth curve.

/// A second-order Butterworth low-pass run forward and backward (zero phase, fourth order in
/// effect), with the ends padded by odd reflection so that a curve's start and end keep their
/// level and slope. `cutoff_hz` at or above Nyquist returns the input.
pub fn butterworth_filtfilt(x: &[f64], fps: f64, cutoff_hz: f64) -> Vec<f64> {
    let n = x.len();
    if n < 3 || cutoff_hz.is_nan() || cutoff_hz <= 0.0 || cutoff_hz >= 0.5 * fps {
        return x.to_vec();
    }
    // Bilinear transform with pre-warping (RBJ cookbook low-pass, Q = 1/sqrt 2).
    let w0 = 2.0 * std::f64::consts::PI * cutoff_hz / fps;
    let alpha = w0.sin() / std::f64::consts::SQRT_2;
    let cw = w0.cos();
    let a0 = 1.0 + alpha;
    let b = [
        (1.0 - cw) / 2.0 / a0,
        (1.0 - cw) / a0,
        (1.0 - cw) / 2.0 / a0,
    ];
    let a = [-2.0 * cw / a0, (1.0 - alpha) / a0];
    // Padding of three time constants of the filter (at least a few samples), capped by n.
    let pad = ((3.0 * fps / cutoff_hz).ceil() as usize).min(n - 1);
    let mut ext = Vec::with_capacity(n + 2 * pad);
    for i in (1..=pad).rev() {
        ext.push(2.0 * x[0] - x[i]);
    }
    ext.extend_from_slice(x);
    for i in 1..=pad {
        ext.push(2.0 * x[n - 1] - x[n - 1 - i]);
    }
    let run = |v: &mut Vec<f64>| {
        // Start in the steady state of the first value so there is no turn-on transient.
        let (mut x1, mut x2, mut y1, mut y2) = (v[0], v[0], v[0], v[0]);
        for s in v.iter_mut() {
            let x0 = *s;
            let y0 = b[0] * x0 + b[1] * x1 + b[2] * x2 - a[0] * y1 - a[1] * y2;
            x2 = x1;
            x1 = x0;
            y2 = y1;
            y1 = y0;
            *s = y0;
        }
    };
    run(&mut ext);
    ext.reverse();
    run(&mut ext);
    ext.reverse();
    ext[pad..pad + n].to_vec()
}

/// Whittaker smoother: minimises `Σ w (y − z)² + λ Σ (Δ²z)²` (a pentadiagonal system).
pub fn whittaker(y: &[f64], w: &[f64], lambda: f64) -> Vec<f64> {
    whittaker_rows(y, w, &vec![lambda; y.len().saturating_sub(2)])
}

/// [`whittaker`] with a weight per second difference: `Σ w (y − z)² + Σ λ_k (Δ²z_k)²`, where
/// `lambdas[k]` weighs `z[k] − 2 z[k+1] + z[k+2]` (`y.len() − 2` of them, none under three
/// samples; `w` as long as `y`). Panics on a `lambdas` of another length (a programming
/// error).
pub fn whittaker_rows(y: &[f64], w: &[f64], lambdas: &[f64]) -> Vec<f64> {
    whittaker_rows_held(y, w, lambdas, &[])
}

/// [`whittaker_rows`] that also holds the curve still where asked: `+ Σ μ_k (z[k+1] − z[k])²`
/// with `holds[k]` = μ_k (`y.len() − 1` of them, or none at all). A second difference alone
/// lets the curve drift at any constant pace; a first difference stops it. Panics on a
/// `holds` of another non-zero length.
pub fn whittaker_rows_held(y: &[f64], w: &[f64], lambdas: &[f64], holds: &[f64]) -> Vec<f64> {
    let n = y.len();
    assert_eq!(
        lambdas.len(),
        n.saturating_sub(2),
        "one weight per second difference"
    );
    assert!(
        holds.is_empty() || holds.len() == n.saturating_sub(1),
        "one hold per first difference"
    );
    // The ridge below scales with the largest weight.
    let lambda = lambdas.iter().copied().fold(0.0, f64::max);
    if n == 0 {
        return Vec::new();
    }
    if n < 3 {
        let sw: f64 = w.iter().sum();
        let m = if sw > 0.0 {
            y.iter().zip(w).map(|(a, b)| a * b).sum::<f64>() / sw
        } else {
            y.iter().sum::<f64>() / n as f64
        };
        return vec![m; n];
    }
    // Band of A = W + λ DᵀD: diagonals 0, 1, 2.
    let mut d0 = vec![0.0; n];
    let mut d1 = vec![0.0; n];
    let mut d2 = vec![0.0; n];
    for k in 0..n - 2 {
        // Row of D: [1, -2, 1] at k, k+1, k+2.
        let c = [1.0, -2.0, 1.0];
        for i in 0..3 {
            for j in i..3 {
                let v = lambdas[k] * c[i] * c[j];
                match j - i {
                    0 => d0[k + i] += v,
                    1 => d1[k + i] += v,
                    _ => d2[k + i] += v,
                }
            }
        }
    }
    for (k, &mu) in holds.iter().enumerate() {
        // Row of the first difference: [-1, 1] at k, k+1.
        d0[k] += mu;
        d0[k + 1] += mu;
        d1[k] -= mu;
    }
    // A tiny ridge keeps the system positive definite when every weight is zero.
    let ridge = 1e-9 * (1.0 + lambda);
    for i in 0..n {
        d0[i] += w[i] + ridge;
    }
    let mut rhs: Vec<f64> = y.iter().zip(w).map(|(a, b)| a * b).collect();
    // Banded LDLᵀ.
    let mut l1 = vec![0.0; n];
    let mut l2 = vec![0.0; n];
    let mut dd = vec![0.0; n];
    for i in 0..n {
        let mut di = d0[i];
        if i >= 1 {
            di -= l1[i - 1] * l1[i - 1] * dd[i - 1];
        }
        if i >= 2 {
            di -= l2[i - 2] * l2[i - 2] * dd[i - 2];
        }
        dd[i] = di;
        if i + 1 < n {
            let mut v = d1[i];
            if i >= 1 {
                v -= l1[i - 1] * l2[i - 1] * dd[i - 1];
            }
            l1[i] = v / di;
        }
        if i + 2 < n {
            l2[i] = d2[i] / di;
        }
    }
    for i in 0..n {
        if i >= 1 {
            rhs[i] -= l1[i - 1] * rhs[i - 1];
        }
        if i >= 2 {
            rhs[i] -= l2[i - 2] * rhs[i - 2];
        }
    }
    for i in 0..n {
        rhs[i] /= dd[i];
    }
    for i in (0..n).rev() {
        if i + 1 < n {
            rhs[i] -= l1[i] * rhs[i + 1];
        }
        if i + 2 < n {
            rhs[i] -= l2[i] * rhs[i + 2];
        }
    }
    rhs
}

/// The smooth curve lying just below the points `y` (weights `w`, zero = no data): asymmetric
/// least squares (Eilers), points under the curve pulling `1 / (1 - p)` times harder than
/// points above it. Used for the root depth, whose per-frame values are upper bounds.
pub fn lower_envelope(y: &[f64], w: &[f64], lambda: f64, p: f64, iterations: usize) -> Vec<f64> {
    lower_envelope_kinks(y, w, lambda, p, iterations, &[], 0.0)
}

/// [`lower_envelope`] that may bend sharply at the samples `kinks` marks: there the curvature
/// costs its absolute value rather than its square (iteratively reweighted: each second
/// difference of size `d` weighs `λ · kink / max(|d|, kink)`), so the curve can turn a corner
/// in a frame or two instead of rounding it over the smoothing period. `kinks` is per sample
/// (a row counts where its centre sample is marked, so the first and last samples do not
/// matter); empty, all false, or a `kink` that is not a positive finite number: no kinks,
/// exactly [`lower_envelope`].
pub fn lower_envelope_kinks(
    y: &[f64],
    w: &[f64],
    lambda: f64,
    p: f64,
    iterations: usize,
    kinks: &[bool],
    kink: f64,
) -> Vec<f64> {
    lower_envelope_held(y, w, (lambda, p, iterations), (kinks, kink), &[])
}

/// [`lower_envelope_kinks`] (`shape` = λ, p, iterations; `corners` = kinks, kink) that holds
/// still where `holds` asks ([`whittaker_rows_held`]: a weight per first difference, empty =
/// none): where every bound is loose, nothing else keeps the curve from rising toward them.
pub fn lower_envelope_held(
    y: &[f64],
    w: &[f64],
    shape: (f64, f64, usize),
    corners: (&[bool], f64),
    holds: &[f64],
) -> Vec<f64> {
    let (lambda, p, iterations) = shape;
    let (kinks, kink) = corners;
    let mut rows = vec![lambda; y.len().saturating_sub(2)];
    let mut z = whittaker_rows_held(y, w, &rows, holds);
    for _ in 0..iterations {
        let ww: Vec<f64> = y
            .iter()
            .zip(w)
            .zip(&z)
            .map(|((y, w), z)| if y < z { w * p } else { w * (1.0 - p) })
            .collect();
        for (k, row) in rows.iter_mut().enumerate() {
            if kinks.get(k + 1).copied().unwrap_or(false) && kink > 0.0 && kink.is_finite() {
                let d = (z[k] - 2.0 * z[k + 1] + z[k + 2]).abs();
                *row = lambda * kink / d.max(kink);
            }
        }
        z = whittaker_rows_held(y, &ww, &rows, holds);
    }
    z
}

/// Zero-phase low-pass that keeps quick features: the `slow_hz` Butterworth where it explains
/// the samples to within their noise, blending to the `fast_hz` one where its residual (RMS over
/// five samples) exceeds `stray` times the take's noise level (the residual's robust sigma:
/// 1.4826 × its median absolute value), fully at twice that. Noise alone stays on the slow
/// filter; a dip lasting a few samples, which the slow filter fills, is followed.
pub fn adaptive_lowpass(x: &[f64], fps: f64, slow_hz: f64, fast_hz: f64, stray: f64) -> Vec<f64> {
    let n = x.len();
    let slow = butterworth_filtfilt(x, fps, slow_hz);
    if n < 3 {
        return slow;
    }
    let fast = butterworth_filtfilt(x, fps, fast_hz);
    let r: Vec<f64> = x.iter().zip(&slow).map(|(a, b)| a - b).collect();
    let mut abs: Vec<f64> = r.iter().map(|v| v.abs()).collect();
    abs.sort_by(f64::total_cmp);
    let sigma = 1.4826 * abs[n / 2];
    if sigma <= 0.0 || !sigma.is_finite() || stray <= 0.0 {
        return slow;
    }
    (0..n)
        .map(|t| {
            let (lo, hi) = (t.saturating_sub(2), (t + 2).min(n - 1));
            let rms = ((lo..=hi).map(|k| r[k] * r[k]).sum::<f64>() / (hi - lo + 1) as f64).sqrt();
            let w = ((rms / sigma - stray) / stray).clamp(0.0, 1.0);
            (1.0 - w) * slow[t] + w * fast[t]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn butterworth_keeps_slow_and_removes_fast() {
        let fps = 25.0;
        let n = 200;
        let slow: Vec<f64> = (0..n)
            .map(|i| (i as f64 / fps * 0.5 * std::f64::consts::TAU).sin())
            .collect();
        let noisy: Vec<f64> = slow
            .iter()
            .enumerate()
            .map(|(i, v)| v + 0.3 * (i as f64 * 0.5 * std::f64::consts::TAU).sin())
            .collect();
        let out = butterworth_filtfilt(&noisy, fps, 4.0);
        let err = out
            .iter()
            .zip(&slow)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 0.02, "{err}");
        // A straight line passes unchanged (odd reflection keeps the slope).
        let line: Vec<f64> = (0..50).map(|i| 3.0 + 0.7 * i as f64).collect();
        let out = butterworth_filtfilt(&line, fps, 3.0);
        for (a, b) in out.iter().zip(&line) {
            assert!((a - b).abs() < 1e-5, "{a} {b}");
        }
    }

    #[test]
    fn whittaker_fits_lines_exactly_and_envelope_stays_below() {
        let y: Vec<f64> = (0..40).map(|i| 2.0 - 0.01 * i as f64).collect();
        let w = vec![1.0; 40];
        let z = whittaker(&y, &w, 100.0);
        for (a, b) in z.iter().zip(&y) {
            assert!((a - b).abs() < 1e-6);
        }
        // Bounds: the true line plus non-negative slack most of the time.
        let bounds: Vec<f64> = y
            .iter()
            .enumerate()
            .map(|(i, v)| v + if i % 5 == 0 { 0.0 } else { 0.2 })
            .collect();
        let e = lower_envelope(&bounds, &w, 100.0, 0.98, 20);
        let worst = e
            .iter()
            .zip(&y)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.05, "{worst}");
    }

    #[test]
    fn per_row_weights_and_holds_match_a_dense_solve() {
        // Σ w (y − z)² + Σ λ_k (Δ²z_k)² + Σ μ_k (Δz_k)² solved densely, against the band
        // solver; one row much lighter than the others and one hold much heavier, so a row or
        // a hold applied one frame off shows.
        let n = 12;
        let y: Vec<f64> = (0..n)
            .map(|i| (i as f64 * 0.7).sin() + 0.1 * i as f64)
            .collect();
        let w: Vec<f64> = (0..n)
            .map(|i| {
                if i % 4 == 3 {
                    0.0
                } else {
                    1.0 + 0.1 * i as f64
                }
            })
            .collect();
        let lambdas: Vec<f64> = (0..n - 2)
            .map(|k| if k == 5 { 0.05 } else { 3.0 + k as f64 })
            .collect();
        // Holds on a few first differences, one of them heavy.
        let holds: Vec<f64> = (0..n - 1)
            .map(|k| match k {
                2 => 40.0,
                7 | 8 => 0.5,
                _ => 0.0,
            })
            .collect();
        let z = whittaker_rows_held(&y, &w, &lambdas, &holds);
        let ridge = 1e-9 * (1.0 + lambdas.iter().copied().fold(0.0, f64::max));
        let mut a = vec![vec![0.0; n]; n];
        let mut b: Vec<f64> = (0..n).map(|i| w[i] * y[i]).collect();
        for i in 0..n {
            a[i][i] += w[i] + ridge;
        }
        let c = [1.0, -2.0, 1.0];
        for (k, l) in lambdas.iter().enumerate() {
            for i in 0..3 {
                for j in 0..3 {
                    a[k + i][k + j] += l * c[i] * c[j];
                }
            }
        }
        for (k, mu) in holds.iter().enumerate() {
            a[k][k] += mu;
            a[k + 1][k + 1] += mu;
            a[k][k + 1] -= mu;
            a[k + 1][k] -= mu;
        }
        // Gaussian elimination (the matrix is positive definite).
        for col in 0..n {
            for row in col + 1..n {
                let f = a[row][col] / a[col][col];
                for k in col..n {
                    a[row][k] -= f * a[col][k];
                }
                b[row] -= f * b[col];
            }
        }
        let mut x = vec![0.0; n];
        for i in (0..n).rev() {
            let s: f64 = (i + 1..n).map(|k| a[i][k] * x[k]).sum();
            x[i] = (b[i] - s) / a[i][i];
        }
        for (p, q) in z.iter().zip(&x) {
            assert!((p - q).abs() < 1e-9, "{z:?} vs {x:?}");
        }
    }

    #[test]
    fn the_envelope_turns_a_corner_where_kinks_are_allowed() {
        // A depth that stands, then moves at a constant pace (a jump's flight), then stands:
        // tight bounds except for eight frames around each corner (+5 % there). Rounded, the
        // curve is 0.19 m off at worst; with kinks allowed around the flight, 0.12 m.
        let n = 100;
        let truth: Vec<f64> = (0..n)
            .map(|t| 4.5 - 0.05 * (t.clamp(40, 55) - 40) as f64)
            .collect();
        let w = vec![1.0; n];
        let loose = |t: usize| (36..44).contains(&t) || (51..59).contains(&t);
        let bounds: Vec<f64> = (0..n)
            .map(|t| truth[t] * if loose(t) { 1.05 } else { 1.0 })
            .collect();
        let lambda = (0.8f64 * 25.0 / std::f64::consts::TAU).powi(4);
        let worst = |z: &[f64]| {
            z.iter()
                .zip(&truth)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        let smooth = lower_envelope(&bounds, &w, lambda, 0.99, 25);
        let kinks: Vec<bool> = (0..n).map(|t| (30..66).contains(&t)).collect();
        let cornered = lower_envelope_kinks(&bounds, &w, lambda, 0.99, 25, &kinks, 0.0005);
        let (a, b) = (worst(&smooth), worst(&cornered));
        assert!(b < 0.7 * a, "rounded {a:.3} m, with kinks {b:.3} m");
        // No kinks allowed: the same curve as without.
        let none = lower_envelope_kinks(&bounds, &w, lambda, 0.99, 25, &vec![false; n], 0.0005);
        assert_eq!(none, smooth);
    }

    #[test]
    fn adaptive_lowpass_keeps_a_quick_dip_and_smooths_noise_like_the_slow_filter() {
        // A squared depth fraction: 0.3 with noise, dipping to 0 for ~3 frames (a limb swinging
        // through the image plane), at 25 fps: the slow filter leaves 0.095 (18°) of the dip,
        // the adaptive one 0.025 (9°).
        let mut rng = 12345u64;
        let mut noise = || {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.02
        };
        let truth: Vec<f64> = (0..100)
            .map(|t| {
                let u = (t as f64 - 50.0) / 1.5;
                0.3 * (1.0 - (-u * u).exp())
            })
            .collect();
        let x: Vec<f64> = truth.iter().map(|v| v + noise()).collect();
        let slow = butterworth_filtfilt(&x, 25.0, 4.0);
        let adaptive = adaptive_lowpass(&x, 25.0, 4.0, 8.0, 1.5);
        assert!(
            slow[50] > 0.08,
            "the slow filter fills the dip: {}",
            slow[50]
        );
        assert!(adaptive[50] < 0.04, "the dip is kept: {}", adaptive[50]);
        // Away from the dip it is the slow filter (the noise alone never strays that far).
        let off: f64 = (0..35)
            .map(|t| (adaptive[t] - slow[t]).abs())
            .fold(0.0, f64::max);
        assert!(
            off < 1e-3,
            "noise-only stretch left the slow filter by {off}"
        );
    }
}
