//! Sweeps: success rate against the initial error of B, with and without estimation (beyond
//! the dissertation's three trials, Fig. 41). Draws ([`draw`]), one trial ([`run_trial`]),
//! bins with Wilson intervals ([`bins`]), the summary (sweep.json) and sweep.csv with resume
//! ([`SweepOutput`]); a sweep split across machines ([`Shard`]) and its parts merged ([`merge`]).

mod agree;
mod bins;
mod depth;
mod draw;
mod merge;
mod output;
mod shard;
mod trial;
mod uncertainty;

pub use agree::{
    compare_verdicts, divergence, draw_of, first_difference, side_label, Agreement, Disagreement,
    Divergence, ESTIMATE_TOLERANCE_DEG, ESTIMATE_TOLERANCE_M, STEP_TIME_TOLERANCE_S,
};
pub use bins::{bins, in_bin, Bin, Confusion};
pub use depth::{depth_rates, DepthRate, DEPTH_TOLERANCES_M};
pub use draw::{draw, draw_in, true_pose, Draw, DrawRange, DRAW_DESCRIPTION};
pub use merge::{merge, read_shard, write_merged, MergeError, Merged, ShardDir};
pub use output::{read_rows, SweepMeta, SweepOutput};
pub use shard::Shard;
pub use trial::{plane_yaw_errors, run_trial, run_trial_on, TrialRow};
pub use uncertainty::{
    error_over_sigma, quantile, sigma_consistency, ErrorOverSigma, SigmaConsistency,
};

use crate::engine::EngineRef;
use crate::stats::{median, rate, wilson_interval, Z95};
use crate::LabError;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use touchfit::task::{Task, Truth};
use touchfit_sim::PlantProfile;

/// The version of sweep.json's layout.
pub const SWEEP_SCHEMA_VERSION: u32 = 8;

/// Most trials one sweep (or the whole of a sharded sweep) may ask for: its draws are made
/// before the first trial runs, so an unbounded count would allocate without end.
pub const MAX_TRIALS: usize = 1_000_000;

/// Most bins per axis of a sweep's summary.
pub const MAX_BINS: usize = 1000;

/// What a sweep draws and how it is summarised.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    /// Number of trials (each runs with and without estimation).
    pub trials: usize,
    /// Largest offset of B from its nominal position in the table plane (m).
    pub max_offset_m: f64,
    /// Largest rotation of B about the table normal (deg), drawn in [-A, A].
    pub max_angle_deg: f64,
    /// Largest change of B's height (m), drawn in [-H, H] (0: B stays at its height).
    pub max_height_m: f64,
    /// Largest tilt of B's table normal (deg; 0: B stays level).
    pub max_tilt_deg: f64,
    /// Seed of the draws.
    pub seed: u64,
    /// Number of bins over offset and over angle.
    pub bins: usize,
    /// Run only this shard's trials (`None`: all of them).
    pub shard: Option<Shard>,
}

impl SweepSpec {
    /// Checks the ranges, naming the argument.
    pub fn check(&self) -> Result<(), LabError> {
        let bad =
            |argument: &'static str, message: String| Err(LabError::Argument { argument, message });
        if !(1..=MAX_TRIALS).contains(&self.trials) {
            return bad(
                "--trials",
                format!("must be in [1, {MAX_TRIALS}], found {}", self.trials),
            );
        }
        if !(self.max_offset_m.is_finite() && self.max_offset_m > 0.0) {
            return bad(
                "--max-offset-m",
                format!(
                    "must be a positive number of metres, found {}",
                    self.max_offset_m
                ),
            );
        }
        if !(self.max_angle_deg.is_finite()
            && self.max_angle_deg > 0.0
            && self.max_angle_deg <= 180.0)
        {
            return bad(
                "--max-angle-deg",
                format!("must be in (0, 180], found {}", self.max_angle_deg),
            );
        }
        if !(self.max_height_m.is_finite() && (0.0..=1.0).contains(&self.max_height_m)) {
            return bad(
                "--max-height-m",
                format!("must be in [0, 1] m, found {}", self.max_height_m),
            );
        }
        if !(self.max_tilt_deg.is_finite() && (0.0..=90.0).contains(&self.max_tilt_deg)) {
            return bad(
                "--max-tilt-deg",
                format!("must be in [0, 90] deg, found {}", self.max_tilt_deg),
            );
        }
        if !(1..=MAX_BINS).contains(&self.bins) {
            return bad(
                "--bins",
                format!("must be in [1, {MAX_BINS}], found {}", self.bins),
            );
        }
        if let Some(sh) = self.shard {
            if sh.index >= self.trials {
                return bad(
                    "--shard",
                    format!(
                        "{sh}: shard {} gets no trial of {} (use at most {} shards)",
                        sh.index, self.trials, self.trials
                    ),
                );
            }
        }
        Ok(())
    }

    /// Whether this sweep (or its shard) runs trial `trial`.
    #[must_use]
    pub fn runs(&self, trial: usize) -> bool {
        trial < self.trials && self.shard.is_none_or(|s| s.holds(trial))
    }

    /// The draws of the trials (of this shard, if sharded) not yet finished.
    #[must_use]
    pub fn draws_except(&self, finished: &std::collections::HashSet<usize>) -> Vec<Draw> {
        (0..self.trials)
            .filter(|&i| self.runs(i) && !finished.contains(&i))
            .map(|i| draw_in(self.seed, i, &self.range()))
            .collect()
    }

    /// The ranges of the draws.
    #[must_use]
    pub fn range(&self) -> DrawRange {
        DrawRange::of_degrees(
            self.max_offset_m,
            self.max_angle_deg,
            self.max_height_m,
            self.max_tilt_deg,
        )
    }
}

/// Runs `draws` on the current rayon pool, calling `done` with each row as it finishes
/// (from the worker threads; write sweep.csv there). Returns the rows in trial order.
pub fn run_trials(
    task: &Task,
    truth: &Truth,
    draws: &[Draw],
    done: &(dyn Fn(&TrialRow) -> Result<(), LabError> + Sync),
) -> Result<Vec<TrialRow>, LabError> {
    run_trials_on(
        task,
        truth,
        draws,
        &PlantProfile::Ideal,
        &EngineRef::default(),
        done,
    )
}

/// [`run_trials`] on the plant `plant` (each trial draws it from its simulator seed),
/// simulated by `engine`.
pub fn run_trials_on(
    task: &Task,
    truth: &Truth,
    draws: &[Draw],
    plant: &PlantProfile,
    engine: &EngineRef,
    done: &(dyn Fn(&TrialRow) -> Result<(), LabError> + Sync),
) -> Result<Vec<TrialRow>, LabError> {
    crate::run::require_goal(task)?;
    let rows: Vec<Result<TrialRow, LabError>> = draws
        .par_iter()
        .map(|d| {
            let row = run_trial_on(task, truth, d, plant, engine)?;
            done(&row)?;
            Ok(row)
        })
        .collect();
    let mut rows = rows.into_iter().collect::<Result<Vec<_>, _>>()?;
    rows.sort_by_key(|r| r.trial);
    Ok(rows)
}

/// sweep.json.
#[derive(Debug, Clone, Serialize)]
pub struct SweepRecord {
    /// [`SWEEP_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Task name.
    pub task: String,
    /// Trials asked for (in the whole sweep, also in a shard's sweep.json).
    pub trials: usize,
    /// The shard this record covers; absent for a whole sweep (also a merged one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    /// Trials finished.
    pub finished: usize,
    /// Seed of the draws.
    pub seed: u64,
    /// Largest offset (m).
    pub max_offset_m: f64,
    /// Largest rotation (deg).
    pub max_angle_deg: f64,
    /// Largest height change (m); left out when 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub max_height_m: f64,
    /// Largest tilt (deg); left out when 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub max_tilt_deg: f64,
    /// How the poses are drawn.
    pub draw: &'static str,
    /// Rates, intervals, causes, bins.
    pub summary: SweepSummary,
    /// Wall time (s); not part of the results' identity.
    pub wall_time_s: f64,
    /// Every trial, in trial order.
    pub trials_data: Vec<TrialRow>,
}

/// The summary in sweep.json.
#[derive(Debug, Clone, Serialize)]
pub struct SweepSummary {
    /// Seated with estimation (fraction; `None` with no trials).
    pub success_estimation: Option<f64>,
    /// Its 95 % Wilson interval.
    pub ci95_estimation: (f64, f64),
    /// Seated without estimation.
    pub success_nominal: Option<f64>,
    /// Its 95 % Wilson interval.
    pub ci95_nominal: (f64, f64),
    /// The success rates at back-wall tolerances of 1, 2, 3 and 4 mm (the physical seat
    /// test's other criteria unchanged).
    pub success_by_depth_tolerance: Vec<DepthRate>,
    /// Estimation runs that did not seat, by cause.
    pub estimation_failures: BTreeMap<String, usize>,
    /// The estimation runs' own belief against the truth's verdict (since schema version 4).
    pub belief_estimation: Confusion,
    /// The same for the runs without estimation.
    pub belief_nominal: Confusion,
    /// The first offset bin (from small errors up) where estimation seats under 90 %.
    pub estimation_below_90_percent_from_offset_m: Option<f64>,
    /// The first angle bin where estimation seats under 90 %.
    pub estimation_below_90_percent_from_angle_deg: Option<f64>,
    /// Estimation seats at least as often as the nominal plan in every bin.
    pub estimation_at_least_nominal_in_every_bin: bool,
    /// Median over seated estimation runs of |rotation error| / its sigma (the total).
    pub median_rotation_error_over_sigma: f64,
    /// |error| / sigma of the plane-yaw update's DOFs over every trial with the update,
    /// for the total sigma and its statistical part (since schema version 3, when the
    /// sigmas became totals).
    pub sigma_consistency: SigmaConsistency,
    /// Bins over the offset (m).
    pub by_offset: Vec<Bin>,
    /// Bins over |angle| (deg).
    pub by_angle: Vec<Bin>,
    /// Bins over the signed angle in [-max, max] (deg), twice as many: the two sides of the
    /// range differ (since schema version 5).
    pub by_signed_angle: Vec<Bin>,
    /// Estimation runs that ran a recovery, after a rejected estimate, a jam or a pose out of
    /// reach (since schema version 5).
    pub recovered_estimation: usize,
    /// Of those, the ones that seated.
    pub recovered_seated_estimation: usize,
    /// Estimation runs that ran each recovery, by name, and of them the ones that seated (a
    /// run that ran two counts under both; since schema version 7).
    pub recoveries_by_name_estimation: BTreeMap<String, [usize; 2]>,
    /// Estimates set aside by estimation runs (`on_reject = "continue"`), counted by
    /// `step:check` (since schema version 6).
    pub set_aside_estimation: BTreeMap<String, usize>,
    /// Estimation runs that retried after a believed failure (`[retry]`; since schema
    /// version 6).
    pub retried_estimation: usize,
    /// Of those, the ones that seated.
    pub retried_seated_estimation: usize,
}

/// How often each `step:check` of the rows' `set_aside_estimation` occurs.
fn set_aside_counts(rows: &[TrialRow]) -> BTreeMap<String, usize> {
    let mut m = BTreeMap::new();
    for r in rows {
        for k in r.set_aside_estimation.split(';').filter(|k| !k.is_empty()) {
            *m.entry(k.to_string()).or_default() += 1;
        }
    }
    m
}

/// Bins over the signed angle: `2 * spec.bins` bins over [-max, max] (deg).
#[must_use]
pub fn signed_angle_bins(spec: &SweepSpec, rows: &[TrialRow]) -> Vec<Bin> {
    let a = spec.max_angle_deg;
    let mut out = bins(rows, 2 * spec.bins, 2.0 * a, "deg", |r| r.angle_deg + a);
    for b in &mut out {
        b.lo -= a;
        b.hi -= a;
    }
    out
}

/// The offset bins and the |angle| bins of `rows`.
#[must_use]
pub fn sweep_bins(spec: &SweepSpec, rows: &[TrialRow]) -> (Vec<Bin>, Vec<Bin>) {
    (
        bins(rows, spec.bins, spec.max_offset_m, "m", |r| r.offset_m),
        bins(rows, spec.bins, spec.max_angle_deg, "deg", |r| {
            r.angle_deg.abs()
        }),
    )
}

/// sweep.json's content from the finished rows (in trial order).
#[must_use]
pub fn summarise(task: &Task, spec: &SweepSpec, rows: Vec<TrialRow>, wall_s: f64) -> SweepRecord {
    summarise_rows(&task.name, spec, rows, wall_s)
}

/// [`summarise`] by the task's name alone (what a merge of shards knows of the task).
#[must_use]
pub fn summarise_rows(
    task_name: &str,
    spec: &SweepSpec,
    rows: Vec<TrialRow>,
    wall_s: f64,
) -> SweepRecord {
    let n = rows.len();
    let with = rows.iter().filter(|r| r.seated_estimation).count();
    let without = rows.iter().filter(|r| r.seated_nominal).count();
    let mut reasons: BTreeMap<String, usize> = BTreeMap::new();
    for r in rows.iter().filter(|r| !r.breakdown.is_empty()) {
        *reasons.entry(r.breakdown.clone()).or_default() += 1;
    }
    let (bo, ba) = sweep_bins(spec, &rows);
    let recovered_runs = bins::recovered(rows.iter());
    // Where estimation stops helping: the first bin (from small errors up) whose success rate
    // with estimation falls below 90 %.
    let first_below = |bs: &[Bin]| {
        bs.iter()
            .find(|b| b.n > 0 && (b.success_with as f64) < 0.9 * b.n as f64)
            .map(|b| b.lo)
    };
    let consistent: Vec<f64> = rows
        .iter()
        .filter(|r| r.seated_estimation && r.sigma_rz_deg > 0.0)
        .map(|r| (r.estimate_error_deg / r.sigma_rz_deg).abs())
        .collect();
    SweepRecord {
        schema_version: SWEEP_SCHEMA_VERSION,
        task: task_name.to_string(),
        trials: spec.trials,
        shard: spec.shard,
        finished: n,
        seed: spec.seed,
        max_offset_m: spec.max_offset_m,
        max_angle_deg: spec.max_angle_deg,
        max_height_m: spec.max_height_m,
        max_tilt_deg: spec.max_tilt_deg,
        draw: DRAW_DESCRIPTION,
        summary: SweepSummary {
            success_estimation: rate(with, n),
            ci95_estimation: wilson_interval(with, n, Z95),
            success_nominal: rate(without, n),
            ci95_nominal: wilson_interval(without, n, Z95),
            success_by_depth_tolerance: depth_rates(&rows),
            estimation_failures: reasons,
            belief_estimation: Confusion::of(&rows, true),
            belief_nominal: Confusion::of(&rows, false),
            estimation_below_90_percent_from_offset_m: first_below(&bo),
            estimation_below_90_percent_from_angle_deg: first_below(&ba),
            estimation_at_least_nominal_in_every_bin: bo
                .iter()
                .chain(ba.iter())
                .all(|b| b.success_with >= b.success_without),
            median_rotation_error_over_sigma: median(consistent),
            sigma_consistency: sigma_consistency(&rows),
            by_offset: bo,
            by_angle: ba,
            by_signed_angle: signed_angle_bins(spec, &rows),
            recovered_estimation: recovered_runs.0,
            recovered_seated_estimation: recovered_runs.1,
            set_aside_estimation: set_aside_counts(&rows),
            recoveries_by_name_estimation: bins::recovery_counts(&rows),
            retried_estimation: rows.iter().filter(|r| r.attempts_estimation > 1).count(),
            retried_seated_estimation: rows
                .iter()
                .filter(|r| r.attempts_estimation > 1 && r.seated_estimation)
                .count(),
        },
        wall_time_s: wall_s,
        trials_data: rows,
    }
}

#[allow(clippy::trivially_copy_pass_by_ref)]
pub(crate) fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> SweepSpec {
        SweepSpec {
            trials: 10,
            max_offset_m: 0.07,
            max_angle_deg: 30.0,
            max_height_m: 0.0,
            max_tilt_deg: 0.0,
            seed: 1,
            bins: 7,
            shard: None,
        }
    }

    #[test]
    fn a_spec_outside_its_bounds_is_refused_naming_the_argument() {
        assert!(spec().check().is_ok());
        let cases: [(SweepSpec, &str); 6] = [
            (
                SweepSpec {
                    trials: 0,
                    ..spec()
                },
                "--trials",
            ),
            (
                SweepSpec {
                    trials: MAX_TRIALS + 1,
                    ..spec()
                },
                "--trials",
            ),
            (SweepSpec { bins: 0, ..spec() }, "--bins"),
            (
                SweepSpec {
                    bins: MAX_BINS + 1,
                    ..spec()
                },
                "--bins",
            ),
            (
                SweepSpec {
                    max_offset_m: f64::NAN,
                    ..spec()
                },
                "--max-offset-m",
            ),
            (
                SweepSpec {
                    max_angle_deg: 181.0,
                    ..spec()
                },
                "--max-angle-deg",
            ),
        ];
        for (s, argument) in cases {
            let e = s.check().unwrap_err().to_string();
            assert!(e.contains(argument), "{argument}: {e}");
        }
        assert!(SweepSpec {
            trials: MAX_TRIALS,
            bins: MAX_BINS,
            ..spec()
        }
        .check()
        .is_ok());
    }
}
