//! Statistics for success rates and error summaries.

/// The two-sided 95 % normal quantile, for [`wilson_interval`].
pub const Z95: f64 = 1.959964;

/// Wilson score interval for a success rate (`successes` of `n`) at normal quantile `z`
/// (1.96 for 95 %); fractions in [0, 1]. An empty sample gives (0, 1), the whole range; a
/// count above `n` or a bad `z` gives NaN.
///
/// Unlike the normal approximation, the Wilson interval stays inside [0, 1] and does not
/// collapse to a point at 0 or n successes, which matters for the small per-bin samples of a
/// sweep (E. B. Wilson, J. Am. Stat. Assoc. 22, 1927).
#[must_use]
pub fn wilson_interval(successes: usize, n: usize, z: f64) -> (f64, f64) {
    if successes > n || !z.is_finite() || z < 0.0 {
        return (f64::NAN, f64::NAN);
    }
    if n == 0 {
        return (0.0, 1.0);
    }
    let nf = n as f64;
    let p = successes as f64 / nf;
    let z2 = z * z;
    let denom = 1.0 + z2 / nf;
    let centre = (p + z2 / (2.0 * nf)) / denom;
    let half = z / denom * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt();
    // At p = 0 or 1 one bound is exactly 0 or 1 in exact arithmetic; rounding can leave it a
    // hair off, so set those exactly and clamp the rest.
    let lo = if successes == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if successes == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (lo, hi)
}

/// The upper median of `v` (the element at index n/2 after sorting; NaN when empty). NaNs
/// sort last.
#[must_use]
pub fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// `successes / n` as a fraction, `None` for an empty sample.
#[must_use]
pub fn rate(successes: usize, n: usize) -> Option<f64> {
    (n > 0).then(|| successes as f64 / n as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_published_values() {
        // Known values (Newcombe, Stat. Med. 17, 1998, Table I, method 3): 81 of 263 gives
        // 0.2553-0.3662, 15 of 148 gives 0.0624-0.1605, 0 of 20 gives 0-0.1611, 1 of 29 gives
        // 0.0061-0.1718.
        let cases = [
            (81, 263, 0.2553, 0.3662),
            (15, 148, 0.0624, 0.1605),
            (0, 20, 0.0, 0.1611),
            (1, 29, 0.0061, 0.1718),
        ];
        for (s, n, lo, hi) in cases {
            let (a, b) = wilson_interval(s, n, Z95);
            assert!(
                (a - lo).abs() < 6e-5 && (b - hi).abs() < 6e-5,
                "{s}/{n}: {a} {b}"
            );
        }
    }

    #[test]
    fn wilson_edges_and_symmetry() {
        assert_eq!(wilson_interval(0, 0, Z95), (0.0, 1.0));
        assert_eq!(wilson_interval(10, 10, Z95).1, 1.0);
        assert_eq!(wilson_interval(0, 10, Z95).0, 0.0);
        assert!(wilson_interval(11, 10, Z95).0.is_nan());
        assert!(wilson_interval(1, 10, f64::NAN).0.is_nan());
        // s of n and n - s of n mirror each other about 1/2.
        let (a, b) = wilson_interval(3, 17, Z95);
        let (c, d) = wilson_interval(14, 17, Z95);
        assert!((a - (1.0 - d)).abs() < 1e-12 && (b - (1.0 - c)).abs() < 1e-12);
        // z = 0 collapses to the point estimate.
        let (lo, hi) = wilson_interval(3, 12, 0.0);
        assert!((lo - 0.25).abs() < 1e-12 && (hi - 0.25).abs() < 1e-12);
    }

    #[test]
    fn wilson_bounds_solve_the_score_equation() {
        // The Wilson bounds are the p with |p_hat - p| = z sqrt(p (1 - p) / n), and at the
        // ends the closed forms [n / (n + z^2), 1] (all successes), [0, z^2 / (n + z^2)] (none).
        for n in [1_usize, 2, 3, 7, 10, 31, 200, 499] {
            for s in 0..=n {
                for z in [0.5, Z95, 3.3] {
                    let (lo, hi) = wilson_interval(s, n, z);
                    let p_hat = s as f64 / n as f64;
                    assert!(lo <= p_hat && p_hat <= hi, "s={s} n={n} z={z}");
                    for p in [lo, hi] {
                        let lhs = (p_hat - p).powi(2);
                        let rhs = z * z * p * (1.0 - p) / n as f64;
                        assert!((lhs - rhs).abs() < 1e-12, "s={s} n={n} z={z} p={p}");
                    }
                }
            }
            let (nf, z2) = (n as f64, Z95 * Z95);
            let (lo, hi) = wilson_interval(n, n, Z95);
            assert!(hi == 1.0 && (lo - nf / (nf + z2)).abs() < 1e-12);
            let (lo, hi) = wilson_interval(0, n, Z95);
            assert!(lo == 0.0 && (hi - z2 / (nf + z2)).abs() < 1e-12);
        }
    }

    #[test]
    fn median_and_rate() {
        assert!(median(vec![]).is_nan());
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), 3.0);
        assert_eq!(rate(0, 0), None);
        assert_eq!(rate(1, 4), Some(0.25));
    }
}
