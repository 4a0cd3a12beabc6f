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

/// The run's belief against the truth's verdict over a set of trials: the confusion matrix.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Confusion {
    /// Seated and believed seated.
    pub seated_believed: usize,
    /// Believed seated but not seated: the run claimed a success it did not have.
    pub false_claims: usize,
    /// Seated but not believed seated: a success the run did not recognise.
    pub missed_successes: usize,
    /// Neither seated nor believed seated: a failure the run knew of.
    pub known_failures: usize,
}

impl Confusion {
    /// Over `rows`, for the estimation runs (`estimation`) or the nominal ones.
    #[must_use]
    pub fn of<'a>(rows: impl IntoIterator<Item = &'a TrialRow>, estimation: bool) -> Confusion {
        let mut c = Confusion::default();
        for r in rows {
            let (seated, believed) = if estimation {
                (r.seated_estimation, r.believed_estimation)
            } else {
                (r.seated_nominal, r.believed_nominal)
            };
            match (seated, believed) {
                (true, true) => c.seated_believed += 1,
                (false, true) => c.false_claims += 1,
                (true, false) => c.missed_successes += 1,
                (false, false) => c.known_failures += 1,
            }
        }
        c
    }

    /// Runs believed seated.
    #[must_use]
    pub fn believed(&self) -> usize {
        self.seated_believed + self.false_claims
    }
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
    /// The estimation runs' belief against the truth.
    pub belief_with: Confusion,
    /// Estimation runs that ran a recovery after a rejected estimate.
    pub recovered_with: usize,
    /// Of those, the ones that seated.
    pub recovered_seated_with: usize,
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

/// Of `rows`, the runs with estimation that recovered after a rejected estimate, and how
/// many of those seated.
pub(super) fn recovered<'a>(rows: impl Iterator<Item = &'a TrialRow>) -> (usize, usize) {
    rows.filter(|r| !r.recovery_estimation.is_empty())
        .fold((0, 0), |(n, s), r| {
            (n + 1, s + usize::from(r.seated_estimation))
        })
}

/// Runs that ran each recovery (the `recovery_estimation` column: names joined with `;`),
/// and of them the ones that seated.
pub(super) fn recovery_counts(rows: &[TrialRow]) -> BTreeMap<String, [usize; 2]> {
    let mut m: BTreeMap<String, [usize; 2]> = BTreeMap::new();
    for r in rows {
        for k in r.recovery_estimation.split(';').filter(|k| !k.is_empty()) {
            let c = m.entry(k.to_string()).or_default();
            c[0] += 1;
            c[1] += usize::from(r.seated_estimation);
        }
    }
    m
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
                belief_with: Confusion::of(inside.iter().copied(), true),
                recovered_with: recovered(inside.iter().copied()).0,
                recovered_seated_with: recovered(inside.iter().copied()).1,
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
    fn recovered_runs_are_counted_with_those_that_seated() {
        let mut rows: Vec<TrialRow> = (0..5).map(|t| row(t, 0.01, t % 2 == 0)).collect();
        for t in [0, 1, 3] {
            rows[t].recovery_estimation = "far_side".into();
        }
        // Trials 0, 1 and 3 recovered; of them trial 0 seated.
        assert_eq!(recovered(rows.iter()), (3, 1));
        let b = bins(&rows, 1, 0.02, "m", |r| r.offset_m);
        assert_eq!((b[0].recovered_with, b[0].recovered_seated_with), (3, 1));
        // By name: trial 3 ran a second recovery after the first.
        rows[3].recovery_estimation = "far_side;back_along_groove".into();
        rows[4].recovery_estimation = "back_along_groove".into();
        let by = recovery_counts(&rows);
        assert_eq!(by.len(), 2);
        assert_eq!(by["far_side"], [3, 1]);
        // Trial 4 seated, trial 3 did not.
        assert_eq!(by["back_along_groove"], [2, 1]);
        assert_eq!(recovered(rows.iter()), (4, 2));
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
    fn the_confusion_matrix_counts_each_run_in_one_cell() {
        let r = |seated: bool, believed: bool| TrialRow {
            seated_estimation: seated,
            believed_estimation: believed,
            seated_nominal: !seated,
            believed_nominal: believed,
            ..TrialRow::default()
        };
        let rows = vec![
            r(true, true),
            r(true, true),
            r(false, true),
            r(true, false),
            r(false, false),
            r(false, false),
            r(false, false),
        ];
        let c = Confusion::of(&rows, true);
        assert_eq!(
            c,
            Confusion {
                seated_believed: 2,
                false_claims: 1,
                missed_successes: 1,
                known_failures: 3,
            }
        );
        assert_eq!(c.believed(), 3);
        let n = Confusion::of(&rows, false);
        assert_eq!((n.seated_believed, n.false_claims), (1, 2));
        assert_eq!((n.missed_successes, n.known_failures), (3, 1));
        let b = bins(&rows, 1, 1.0, "m", |r| r.offset_m);
        assert_eq!(b[0].belief_with, c);
    }

    #[test]
    fn an_empty_bin_has_no_rate_and_the_whole_interval() {
        let b = bins(&[], 2, 1.0, "deg", |r| r.angle_deg);
        assert_eq!(b[0].n, 0);
        assert_eq!(b[0].rate_with(), None);
        assert_eq!(b[0].ci_with, (0.0, 1.0));
    }
}
