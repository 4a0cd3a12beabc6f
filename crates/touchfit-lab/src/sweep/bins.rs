//! Success rates in bins of the initial error, with Wilson intervals and failure causes.

use super::TrialRow;
use crate::stats::{rate, wilson_interval, Z95};
use serde::Serialize;
use std::collections::BTreeMap;

/// Whether `v` falls in bin `k` of `n` equal bins over [0, hi]: half-open [lo, up), the last
/// bin closed, so every value in range is in exactly one bin.
#[must_use]
pub fn in_bin(v: f64, k: usize, n: usize, hi: f64) -> bool {
    let w = hi / n as f64;
    let (lo, up) = (w * k as f64, w * (k + 1) as f64);
    v >= lo && (v < up || (k + 1 == n && v <= up))
}

/// One bin of a success curve.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Bin {
    /// Lower edge: metres for offset bins, degrees for angle bins.
    pub lo: f64,
    /// Upper edge, same unit as `lo`.
    pub hi: f64,
    /// The unit of the edges: `m` or `deg`.
    pub unit: &'static str,
    /// Number of trials in the bin.
    pub n: usize,
    /// Trials seated with estimation.
    pub success_with: usize,
    /// Trials seated without estimation.
    pub success_without: usize,
    /// 95 % Wilson interval of the success rate with estimation (fractions in [0, 1]).
    pub ci_with: (f64, f64),
    /// The same without estimation.
    pub ci_without: (f64, f64),
    /// Estimation runs that did not seat, by cause.
    pub estimation_failures: BTreeMap<String, usize>,
}

impl Bin {
    /// The success rate with estimation (`None` for an empty bin).
    #[must_use]
    pub fn rate_with(&self) -> Option<f64> {
        rate(self.success_with, self.n)
    }

    /// The success rate without estimation.
    #[must_use]
    pub fn rate_without(&self) -> Option<f64> {
        rate(self.success_without, self.n)
    }
}

/// `n` bins over `value(row)` in [0, hi] (unit `unit`), each trial in exactly one bin.
#[must_use]
pub fn bins(
    rows: &[TrialRow],
    n: usize,
    hi: f64,
    unit: &'static str,
    value: impl Fn(&TrialRow) -> f64,
) -> Vec<Bin> {
    let w = hi / n as f64;
    (0..n)
        .map(|k| {
            let inside: Vec<&TrialRow> =
                rows.iter().filter(|r| in_bin(value(r), k, n, hi)).collect();
            let sw = inside.iter().filter(|r| r.seated_estimation).count();
            let so = inside.iter().filter(|r| r.seated_nominal).count();
            let mut estimation_failures: BTreeMap<String, usize> = BTreeMap::new();
            for r in inside.iter().filter(|r| !r.breakdown.is_empty()) {
                *estimation_failures.entry(r.breakdown.clone()).or_default() += 1;
            }
            Bin {
                lo: w * k as f64,
                hi: w * (k + 1) as f64,
                unit,
                n: inside.len(),
                success_with: sw,
                success_without: so,
                ci_with: wilson_interval(sw, inside.len(), Z95),
                ci_without: wilson_interval(so, inside.len(), Z95),
                estimation_failures,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(trial: usize, offset_m: f64, seated: bool) -> TrialRow {
        TrialRow {
            trial,
            offset_m,
            seated_estimation: seated,
            breakdown: if seated {
                String::new()
            } else {
                "estimate good, insertion jammed".into()
            },
            ..TrialRow::default()
        }
    }

    #[test]
    fn a_trial_on_an_edge_is_counted_once() {
        // Edges at 0, 0.01, 0.02, 0.03 (0.03 = hi closes the last bin).
        let rows = vec![
            row(0, 0.0, true),
            row(1, 0.01, false),
            row(2, 0.02, true),
            row(3, 0.03, true),
            row(4, 0.015, true),
        ];
        let b = bins(&rows, 3, 0.03, "m", |r| r.offset_m);
        assert_eq!(b.iter().map(|b| b.n).sum::<usize>(), rows.len());
        assert_eq!(b.iter().map(|b| b.n).collect::<Vec<_>>(), [1, 2, 2]);
        assert_eq!(b[1].success_with, 1);
        assert_eq!(
            b[1].estimation_failures["estimate good, insertion jammed"],
            1
        );
        assert_eq!(b[1].rate_with(), Some(0.5));
        // Every value in range lies in exactly one bin, also for awkward widths.
        for k in 0..=700 {
            let v = 0.07 * k as f64 / 700.0;
            assert_eq!((0..7).filter(|&j| in_bin(v, j, 7, 0.07)).count(), 1, "{v}");
        }
        assert!(!(0..7).any(|j| in_bin(0.0700001, j, 7, 0.07)));
    }

    #[test]
    fn an_empty_bin_has_no_rate_and_the_whole_interval() {
        let b = bins(&[], 2, 1.0, "deg", |r| r.angle_deg);
        assert_eq!(b[0].n, 0);
        assert_eq!(b[0].rate_with(), None);
        assert_eq!(b[0].ci_with, (0.0, 1.0));
    }
}
