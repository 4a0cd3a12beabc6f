//! Whether the sigmas are honest: over the trials whose estimation run made a plane-yaw
//! update, the ratio of the final estimate's |error| in each of its DOFs to that DOF's sigma,
//! for the total sigma and for its statistical part alone. An honest sigma gives a median
//! ratio near 0.67 (the median of |N(0, 1)|); far above 1 the sigma leaves something out.

use super::TrialRow;
use serde::Serialize;

/// Quantiles of |error| / sigma over the trials that have both.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorOverSigma {
    /// Trials counted.
    pub n: usize,
    /// 10th percentile (NaN with no trials).
    pub p10: f64,
    /// Median.
    pub median: f64,
    /// 90th percentile.
    pub p90: f64,
}

/// [`ErrorOverSigma`] of the yaw (`rz`) and the face offset (`t_n`) of the plane-yaw
/// update, each against the total sigma and the statistical part.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SigmaConsistency {
    /// |error_rz_deg| / sigma_rz_deg.
    pub rz_total: ErrorOverSigma,
    /// |error_rz_deg| / sigma_rz_statistical_deg.
    pub rz_statistical: ErrorOverSigma,
    /// |error_tn_m| / sigma_tn_m.
    pub tn_total: ErrorOverSigma,
    /// |error_tn_m| / sigma_tn_statistical_m.
    pub tn_statistical: ErrorOverSigma,
}

/// The value at quantile `q` in [0, 1] by nearest rank (`v[round(q (n - 1))]` of the sorted
/// values; the median of an even count is the upper one, as [`crate::stats::median`]); NaN
/// for no values.
#[must_use]
pub fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let i = (q * (s.len() - 1) as f64).round() as usize;
    s[i.min(s.len() - 1)]
}

/// [`ErrorOverSigma`] of the pairs `(error, sigma)` with a finite error and a finite,
/// positive sigma.
#[must_use]
pub fn error_over_sigma(pairs: impl Iterator<Item = (f64, f64)>) -> ErrorOverSigma {
    let r: Vec<f64> = pairs
        .filter(|(e, s)| e.is_finite() && s.is_finite() && *s > 0.0)
        .map(|(e, s)| e.abs() / s)
        .collect();
    ErrorOverSigma {
        n: r.len(),
        p10: quantile(&r, 0.1),
        median: quantile(&r, 0.5),
        p90: quantile(&r, 0.9),
    }
}

/// [`SigmaConsistency`] of a sweep's rows.
#[must_use]
pub fn sigma_consistency(rows: &[TrialRow]) -> SigmaConsistency {
    let of = |f: fn(&TrialRow) -> (f64, f64)| error_over_sigma(rows.iter().map(f));
    SigmaConsistency {
        rz_total: of(|r| (r.error_rz_deg, r.sigma_rz_deg)),
        rz_statistical: of(|r| (r.error_rz_deg, r.sigma_rz_statistical_deg)),
        tn_total: of(|r| (r.error_tn_m, r.sigma_tn_m)),
        tn_statistical: of(|r| (r.error_tn_m, r.sigma_tn_statistical_m)),
    }
}

#[cfg(test)]
mod tests {
    use super::{error_over_sigma, quantile, sigma_consistency};
    use crate::sweep::TrialRow;

    #[test]
    fn quantiles_by_nearest_rank() {
        let v: Vec<f64> = (0..=10).rev().map(f64::from).collect();
        assert_eq!(quantile(&v, 0.0), 0.0);
        assert_eq!(quantile(&v, 0.1), 1.0);
        assert_eq!(quantile(&v, 0.5), 5.0);
        assert_eq!(quantile(&v, 1.0), 10.0);
        assert!(quantile(&[], 0.5).is_nan());
        // The upper median of an even count, as stats::median.
        let w = [4.0, 1.0, 3.0, 2.0];
        assert_eq!(quantile(&w, 0.5), crate::stats::median(w.to_vec()));
    }

    #[test]
    fn ratios_skip_missing_and_zero_sigmas() {
        let pairs = [
            (-2.0, 1.0),
            (3.0, 2.0),
            (f64::NAN, 1.0),
            (1.0, 0.0),
            (1.0, f64::NAN),
        ];
        let r = error_over_sigma(pairs.into_iter());
        assert_eq!(r.n, 2);
        assert_eq!(r.p10, 1.5);
        assert_eq!(r.p90, 2.0);
    }

    #[test]
    fn the_total_and_the_statistical_part_are_read_from_their_columns() {
        let row = |e: f64| TrialRow {
            error_rz_deg: e,
            sigma_rz_deg: 2.0,
            sigma_rz_statistical_deg: 0.5,
            error_tn_m: -e,
            sigma_tn_m: 4.0,
            sigma_tn_statistical_m: 1.0,
            ..TrialRow::default()
        };
        let c = sigma_consistency(&[row(1.0), row(2.0), row(3.0)]);
        assert_eq!((c.rz_total.n, c.rz_total.median), (3, 1.0));
        assert_eq!(c.rz_statistical.median, 4.0);
        assert_eq!(c.tn_total.median, 0.5);
        assert_eq!(c.tn_statistical.median, 2.0);
    }
}
