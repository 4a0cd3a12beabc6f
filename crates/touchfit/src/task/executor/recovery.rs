//! Recoveries: what a rejected estimate leads to ([`Strategy`]), and the record of a
//! recovery that ran.

use super::{ExecFailure, ExecOptions, UpdateRecord};
use crate::task::{Recovery, Step, Task};

/// How the executor treats a rejected estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Strategy {
    /// The task's main sequence as listed, the dissertation's: no recoveries, and no check
    /// of the rim's lean (the dissertation's sequence slid with leans down to a few degrees).
    Dissertation,
    /// A rejected estimate (the lean checked too) starts the step's recovery, if it names
    /// one: at most one recovery per run.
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

/// A recovery that ran: the step whose estimate was rejected, why, and the updates the
/// recovery set aside (it plans from its own prior estimate of B).
#[derive(Debug, Clone, PartialEq)]
pub struct RecoveryRecord {
    /// The rejected step.
    pub step: String,
    /// The recovery run.
    pub recovery: String,
    /// Why the step's estimate was not used.
    pub cause: ExecFailure,
    /// The updates made before the rejection, no longer in force.
    pub superseded: Vec<UpdateRecord>,
}

/// The recovery a failed `step` starts: under [`Strategy::Recovering`], when the failure is
/// the step's estimate rejected or unusable, the step names a recovery and none ran yet.
pub(super) fn recovery_for<'t>(
    task: &'t Task,
    step: &Step,
    failure: &ExecFailure,
    opts: &ExecOptions,
    done: &[RecoveryRecord],
) -> Option<&'t Recovery> {
    let rejected = matches!(
        failure,
        ExecFailure::Rejected { .. } | ExecFailure::Estimation { .. }
    );
    if opts.strategy != Strategy::Recovering || !rejected || !done.is_empty() {
        return None;
    }
    task.recovery(step.on_reject.as_deref()?)
}
