//! How the success rate depends on the back-wall criterion of the physical seat test: the
//! share of trials seated at depth tolerances of 1, 2, 3 and 4 mm, every other criterion as
//! the task sets it (A in the groove, touching only B).

use super::TrialRow;
use crate::stats::rate;
use serde::Serialize;

/// The depth tolerances the sweep reports (m).
pub const DEPTH_TOLERANCES_M: [f64; 4] = [0.001, 0.002, 0.003, 0.004];

/// Success rates at one depth tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DepthRate {
    /// The tolerance on A's distance from the back wall (m).
    pub depth_tolerance_m: f64,
    /// Seated with estimation (fraction; `None` with no trials).
    pub estimation: Option<f64>,
    /// Seated without estimation.
    pub nominal: Option<f64>,
}

/// The rates of `rows` at each of [`DEPTH_TOLERANCES_M`].
#[must_use]
pub fn depth_rates(rows: &[TrialRow]) -> Vec<DepthRate> {
    let n = rows.len();
    DEPTH_TOLERANCES_M
        .iter()
        .map(|&d| {
            let with = rows
                .iter()
                .filter(|r| r.seat_in_groove_estimation && r.seat_depth_estimation_m.abs() <= d)
                .count();
            let without = rows
                .iter()
                .filter(|r| r.seat_in_groove_nominal && r.seat_depth_nominal_m.abs() <= d)
                .count();
            DepthRate {
                depth_tolerance_m: d,
                estimation: rate(with, n),
                nominal: rate(without, n),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(in_groove: bool, depth_m: f64) -> TrialRow {
        TrialRow {
            seat_in_groove_estimation: in_groove,
            seat_depth_estimation_m: depth_m,
            seat_in_groove_nominal: false,
            seat_depth_nominal_m: f64::NAN,
            ..TrialRow::default()
        }
    }

    #[test]
    fn the_rates_count_runs_in_the_groove_within_each_depth() {
        let rows = [
            row(true, 0.0005),
            row(true, 0.0015),
            row(true, 0.0035),
            row(false, 0.0),
            row(true, f64::NAN),
        ];
        let r = depth_rates(&rows);
        let with: Vec<f64> = r.iter().map(|x| x.estimation.unwrap()).collect();
        assert_eq!(with, [0.2, 0.4, 0.4, 0.6]);
        assert!(r.iter().all(|x| x.nominal == Some(0.0)));
        assert_eq!(
            r.iter().map(|x| x.depth_tolerance_m).collect::<Vec<_>>(),
            DEPTH_TOLERANCES_M
        );
        assert!(depth_rates(&[]).iter().all(|x| x.estimation.is_none()));
    }
}
