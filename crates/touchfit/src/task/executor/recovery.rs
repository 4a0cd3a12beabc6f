//! Recoveries: what a rejected estimate leads to ([`Strategy`]), and the record of a
//! recovery that ran.

use super::{ExecFailure, ExecOptions, UpdateRecord};
use crate::task::{OnReject, Recovery, Retry, Step, Task};

/// How the executor treats a rejected estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Strategy {
    /// The task's main sequence as listed, the dissertation's: no recoveries, and no check
    /// of the rim's lean (the dissertation's sequence slid with leans down to a few degrees).
    Dissertation,
    /// A rejected estimate (the lean checked too) starts the step's recovery, if it names
    /// one, and so do a jam (`on_jam`) and a pose out of reach (`on_unreachable`): each
    /// recovery at most once in a run.
    #[default]
    Recovering,
}

impl Strategy {
    /// Every strategy, for help texts and errors.
    pub const ALL: [Strategy; 2] = [Strategy::Dissertation, Strategy::Recovering];

    /// Its name in options and reports: `dissertation` or `recovering`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Strategy::Dissertation => "dissertation",
            Strategy::Recovering => "recovering",
        }
    }
}

impl std::str::FromStr for Strategy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Strategy::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| format!("unknown strategy `{s}` (known: dissertation, recovering)"))
    }
}

/// A recovery that ran: the step that failed (its estimate rejected, a jam, a pose out of
/// reach), why, and the updates the recovery set aside (those before it when it plans from
/// its own prior estimate of B; none when it shifts or keeps the estimate in force).
#[derive(Debug, Clone, PartialEq)]
pub struct RecoveryRecord {
    /// The failed step.
    pub step: String,
    /// The recovery run.
    pub recovery: String,
    /// Why the step's estimate was not used, the jam, or the pose out of reach.
    pub cause: ExecFailure,
    /// The updates made before the failure, no longer in force.
    pub superseded: Vec<UpdateRecord>,
}

/// The recovery a failed `step` starts: under [`Strategy::Recovering`], when the failure is
/// the step's estimate rejected or unusable and the step's `on_reject` names a recovery, the
/// step jammed at least the recovery's `jam_min_short_m` short and its `on_jam` names it, or
/// a pose of the step's path is out of reach and its `on_unreachable` names it; and that
/// recovery has not run yet (`done`).
pub(super) fn recovery_for<'t>(
    task: &'t Task,
    step: &Step,
    failure: &ExecFailure,
    opts: &ExecOptions,
    done: &[RecoveryRecord],
) -> Option<&'t Recovery> {
    if opts.strategy != Strategy::Recovering {
        return None;
    }
    let (name, short_m) = if estimate_failed(failure) {
        (step.on_reject.recovery()?, None)
    } else if let Some(short_m) = jam_short(failure) {
        (step.on_jam.as_deref()?, Some(short_m))
    } else if matches!(failure, ExecFailure::Unreachable { .. }) {
        (step.on_unreachable.as_deref()?, None)
    } else {
        return None;
    };
    if done.iter().any(|d| d.recovery == name) {
        return None;
    }
    let recovery = task.recovery(name)?;
    if short_m.is_some_and(|s| s < recovery.jam_min_short_m) {
        return None;
    }
    Some(recovery)
}

/// How far short of its feature the step stopped, when `failure` is a jam (what its `on_jam`
/// answers).
fn jam_short(failure: &ExecFailure) -> Option<f64> {
    match failure {
        ExecFailure::Fault {
            fault: super::Fault::Jammed { short_m, .. },
            ..
        } => Some(*short_m),
        _ => None,
    }
}

/// The task's retry, when the run may make another attempt: it estimates, under the
/// recovering strategy (without estimation it has learned nothing to retry with, and the
/// dissertation's runs made one attempt), and an attempt is left (`done` the retries made so
/// far).
pub(super) fn retry_left<'t>(
    task: &'t Task,
    opts: &ExecOptions,
    done: &[RetryRecord],
) -> Option<&'t Retry> {
    let retry = task.retry.as_ref()?;
    let may = opts.estimation
        && opts.strategy == Strategy::Recovering
        && done.len() + 1 < retry.max_attempts as usize;
    may.then_some(retry)
}

/// The task's retry, when `failure` of `step` starts one: the step says `on_reject = "retry"`,
/// its estimate alone failed and [`retry_left`] allows another attempt.
pub(super) fn retry_on_reject<'t>(
    task: &'t Task,
    step: &Step,
    failure: &ExecFailure,
    opts: &ExecOptions,
    done: &[RetryRecord],
) -> Option<&'t Retry> {
    if step.on_reject != OnReject::Retry || !estimate_failed(failure) {
        return None;
    }
    retry_left(task, opts, done)
}

/// An estimate rejected at a step with `on_reject = "continue"`: the run went on from the
/// estimate of B it had before the step.
#[derive(Debug, Clone, PartialEq)]
pub struct SetAside {
    /// The step whose estimate was set aside.
    pub step: String,
    /// Why (a rejection, or an estimate that could not be made).
    pub cause: ExecFailure,
}

/// Whether `failure` of `step` sets the step's estimate aside rather than ending the run or
/// starting a recovery: the step says `on_reject = "continue"` and its estimate alone failed
/// (rejected or not computable), under either strategy, since the run's sequence is the same.
pub(super) fn set_aside(step: &Step, failure: &ExecFailure) -> bool {
    step.on_reject == OnReject::Continue && estimate_failed(failure)
}

/// Whether `failure` is the step's estimate alone (rejected, or not computable): what a
/// step's `on_reject` answers.
fn estimate_failed(failure: &ExecFailure) -> bool {
    matches!(
        failure,
        ExecFailure::Rejected { .. } | ExecFailure::Estimation { .. }
    )
}

/// A retry that ran (`[retry]`): why the attempt before it was given up (the belief doubted
/// the seat, or a step with `on_reject = "retry"` had its estimate rejected), and the updates
/// it set aside (those made from the retry's `resume` step on).
#[derive(Debug, Clone, PartialEq)]
pub struct RetryRecord {
    /// The belief's doubt at the end of the attempt before, or the rejection that ended it.
    pub doubt: String,
    /// The updates of that attempt from `resume` on, no longer in force.
    pub superseded: Vec<UpdateRecord>,
}
