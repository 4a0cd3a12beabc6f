//! Statistics for the success figure's error bars. Not drawing: the sweep computes its bins'
//! intervals with this, and it moves to the experiment crate with the sweep.

/// The Wilson score interval of a binomial proportion `successes / n` at normal quantile `z`
/// (1.959964 for 95 %). It stays inside [0, 1] and is sensible for 0 and n successes, unlike
/// the normal (Wald) interval. `n = 0` gives (0, 1): no information. An impossible input
/// (`successes > n`, `z` negative or not finite) gives (NaN, NaN), which `success_png` rejects.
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
