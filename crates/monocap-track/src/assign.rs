//! Minimum-cost assignment (the Hungarian method with potentials), used by init labelling and by
//! the tracker so that two markers can never claim one blob.

/// Cost that marks a pair as impossible; any real cost stays far below it.
pub const INFEASIBLE: f64 = 1e12;

/// Assigns each of `rows` rows to a distinct column of a `rows x cols` cost matrix (row-major,
/// `rows <= cols`) minimising the total; returns the column of each row.
///
/// O(rows² · cols); the tracker calls it with ~12 rows and a few dozen columns.
pub fn hungarian(cost: &[f64], rows: usize, cols: usize) -> Vec<usize> {
    assert!(rows <= cols && cost.len() == rows * cols);
    let n = rows;
    let m = cols;
    let mut u = vec![0.0f64; n + 1];
    let mut v = vec![0.0f64; m + 1];
    let mut p = vec![0usize; m + 1]; // p[j] = row (1-based) assigned to column j
    let mut way = vec![0usize; m + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0usize;
        let mut minv = vec![f64::INFINITY; m + 1];
        let mut used = vec![false; m + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0usize;
            for j in 1..=m {
                if !used[j] {
                    let cur = cost[(i0 - 1) * m + (j - 1)] - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=m {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut out = vec![0usize; n];
    for j in 1..=m {
        if p[j] > 0 {
            out[p[j] - 1] = j - 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_brute_force() {
        let mut seed = 3u64;
        for _ in 0..200 {
            let rows = 1 + (seed % 4) as usize;
            let cols = rows + (seed / 7 % 3) as usize;
            let cost: Vec<f64> = (0..rows * cols)
                .map(|_| {
                    seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
                    ((seed >> 33) % 100) as f64
                })
                .collect();
            let a = hungarian(&cost, rows, cols);
            let total: f64 = a.iter().enumerate().map(|(r, &c)| cost[r * cols + c]).sum();
            // Brute force over all injective maps.
            fn best(r: usize, rows: usize, cols: usize, used: &mut Vec<bool>, cost: &[f64]) -> f64 {
                if r == rows {
                    return 0.0;
                }
                let mut b = f64::INFINITY;
                for c in 0..cols {
                    if !used[c] {
                        used[c] = true;
                        b = b.min(cost[r * cols + c] + best(r + 1, rows, cols, used, cost));
                        used[c] = false;
                    }
                }
                b
            }
            let bf = best(0, rows, cols, &mut vec![false; cols], &cost);
            assert_eq!(total, bf);
            let mut s = a.clone();
            s.sort();
            s.dedup();
            assert_eq!(s.len(), rows);
        }
    }
}
