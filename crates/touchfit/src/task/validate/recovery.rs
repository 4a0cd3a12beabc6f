//! `[[recovery]]` and the steps' `on_reject`, `on_jam` and `on_unreachable`: every recovery
//! named, unique and reachable from a main step that names it, its prior given at most one
//! way, its steps valid, and its `resume` a main step (later than every step whose rejection
//! starts it).

use super::{bounds, positive_at_most, stands_on_table, steps, Bad, TaskError};
use crate::math::Pose;
use crate::task::definition::{OnReject, Part, Recovery, RecoveryPrior, Retry, Step};
use crate::task::schema::{MotionSpec, RecoverySpecFile, RetrySpecFile};
use std::collections::BTreeSet;

/// What the recoveries are checked against: the main sequence (whose `on_reject`, `on_jam`
/// and `on_unreachable` names they must match), the parts, the motion limits, the table and B's nominal
/// pose.
pub(super) struct RecoveryContext<'a> {
    pub(super) main: &'a [Step],
    pub(super) held: &'a Part,
    pub(super) fixed: &'a Part,
    pub(super) motion: &'a MotionSpec,
    pub(super) table_height: f64,
    pub(super) x_wb_nominal: &'a Pose,
}

/// The recoveries of `specs`, checked against `cx`.
pub(super) fn recoveries(
    specs: &[RecoverySpecFile],
    cx: &RecoveryContext<'_>,
    bad: Bad<'_>,
) -> Result<Vec<Recovery>, TaskError> {
    let RecoveryContext {
        main,
        held,
        fixed,
        motion,
        table_height,
        x_wb_nominal,
    } = *cx;
    // Every recovery a main step names exists (named first: it is the likelier mistake than
    // a recovery nothing names).
    for (i, s) in main.iter().enumerate() {
        rejectable(s, &format!("steps[{i}].on_reject"), bad)?;
        for (field, name) in s.named_recoveries() {
            if !specs.iter().any(|r| r.name == name) {
                let known: Vec<&str> = specs.iter().map(|r| r.name.as_str()).collect();
                return Err(bad(
                    format!("steps[{i}].{field}"),
                    format!(
                        "unknown recovery `{name}` (known: {})",
                        if known.is_empty() {
                            "none".to_string()
                        } else {
                            known.join(", ")
                        }
                    ),
                ));
            }
        }
    }
    let mut names: BTreeSet<String> = main.iter().map(|s| s.name.clone()).collect();
    let mut out: Vec<Recovery> = Vec::with_capacity(specs.len());
    for (k, r) in specs.iter().enumerate() {
        let at = |what: &str| format!("recovery[{k}].{what}");
        if r.name.trim().is_empty() {
            return Err(bad(
                at("name"),
                "a recovery needs a name (reports name it)".into(),
            ));
        }
        if OnReject::is_reserved(&r.name) {
            return Err(bad(
                at("name"),
                format!(
                    "`{}` is one of on_reject's reserved values (`{}`: go on with the \
                     estimate from before the step; `{}`: run the task's retry); name the \
                     recovery otherwise",
                    r.name,
                    OnReject::CONTINUE,
                    OnReject::RETRY
                ),
            ));
        }
        if out.iter().any(|o| o.name == r.name) {
            return Err(bad(
                at("name"),
                format!("recovery name `{}` is used twice", r.name),
            ));
        }
        let prior = match (&r.x_wb, &r.shift) {
            (Some(x), None) => {
                let x_wb = x.to_pose(&at("x_wb"), bad)?;
                stands_on_table(fixed, &x_wb, table_height, &at("x_wb"), bad)?;
                RecoveryPrior::Replace(x_wb)
            }
            (None, Some(x)) => {
                let shift = x.to_pose(&at("shift"), bad)?;
                // A correction in B's frame that lifts B off the table, or sinks it, or tilts
                // it, says B is where it cannot stand.
                stands_on_table(
                    fixed,
                    &(x_wb_nominal * shift),
                    table_height,
                    &at("shift"),
                    bad,
                )?;
                RecoveryPrior::Shift(shift)
            }
            (None, None) => RecoveryPrior::Keep,
            (Some(_), Some(_)) => {
                return Err(bad(at("shift"), "give `x_wb` or `shift`, not both".into()))
            }
        };
        let inner = |field: String, message: String| bad(format!("recovery[{k}].{field}"), message);
        let steps = steps(&r.steps, held, fixed, motion, &inner)?;
        for (i, s) in steps.iter().enumerate() {
            if !names.insert(s.name.clone()) {
                return Err(bad(
                    at(&format!("steps[{i}].name")),
                    format!(
                        "step name `{}` is used twice (names are unique across the main \
                         sequence and every recovery)",
                        s.name
                    ),
                ));
            }
            rejectable(s, &at(&format!("steps[{i}].on_reject")), bad)?;
            if let Some((field, _)) = s.named_recoveries().next() {
                return Err(bad(
                    at(&format!("steps[{i}].{field}")),
                    "a recovery's steps cannot start another recovery".into(),
                ));
            }
            if s.on_reject == OnReject::Retry {
                return Err(bad(
                    at(&format!("steps[{i}].on_reject")),
                    "a recovery's steps cannot start a retry (only main steps from the \
                     retry's `resume` on can)"
                        .into(),
                ));
            }
        }
        let resume = main_step(main, &r.resume, &at("resume"), bad)?;
        let callers: Vec<usize> = main
            .iter()
            .enumerate()
            .filter(|(_, s)| s.on_reject.recovery() == Some(r.name.as_str()))
            .map(|(i, _)| i)
            .collect();
        let named_by = |field: &str| {
            main.iter()
                .flat_map(Step::named_recoveries)
                .any(|(f, name)| f == field && name == r.name)
        };
        let jammers = named_by("on_jam");
        if callers.is_empty() && !jammers && !named_by("on_unreachable") {
            return Err(bad(
                at("name"),
                format!(
                    "no step names recovery `{}` in its on_reject, on_jam or on_unreachable, \
                     so it would never run",
                    r.name
                ),
            ));
        }
        let jam_min_short_m = match r.jam_min_short_m {
            None => 0.0,
            Some(_) if !jammers => {
                return Err(bad(
                    at("jam_min_short_m"),
                    format!(
                        "no step names recovery `{}` in its on_jam, so no jam starts it",
                        r.name
                    ),
                ))
            }
            Some(v) => positive_at_most(v, bounds::MAX_TRAVEL_M, "m", &at("jam_min_short_m"), bad)?,
        };
        // A rejected estimate must not be planned from again, so its step does not run again;
        // a jam's step may (the recovery's prior moves where it puts A down), and each
        // recovery runs once in a run, so no sequence repeats for ever.
        if let Some(&late) = callers.iter().find(|&&i| i >= resume) {
            return Err(bad(
                at("resume"),
                format!(
                    "`{}` does not come after `{}`, whose rejection starts the recovery",
                    r.resume, main[late].name
                ),
            ));
        }
        out.push(Recovery {
            name: r.name.clone(),
            description: r.description.clone(),
            prior,
            jam_min_short_m,
            resume: r.resume.clone(),
            steps,
        });
    }
    Ok(out)
}

/// A step with an `on_reject` estimates something that can be rejected.
fn rejectable(s: &Step, at: &str, bad: Bad<'_>) -> Result<(), TaskError> {
    if s.on_reject != OnReject::End && s.estimator.is_none() {
        return Err(bad(
            at.to_string(),
            format!(
                "step `{}` estimates nothing, so nothing of it can be rejected",
                s.name
            ),
        ));
    }
    Ok(())
}

/// `[retry]`: at least one attempt, `resume` a main step, and its steps valid, named apart
/// from every other step of the task, none naming a recovery.
pub(super) fn retry(
    spec: &RetrySpecFile,
    main: &[Step],
    recoveries: &[Recovery],
    held: &Part,
    fixed: &Part,
    motion: &MotionSpec,
    bad: Bad<'_>,
) -> Result<Retry, TaskError> {
    if spec.max_attempts < 1 {
        return Err(bad(
            "retry.max_attempts".into(),
            "at least 1 (the first attempt counts; 1 never retries)".into(),
        ));
    }
    let resume = main_step(main, &spec.resume, "retry.resume", bad)?;
    if let Some(i) = main[..resume]
        .iter()
        .position(|s| s.on_reject == OnReject::Retry)
    {
        return Err(bad(
            format!("steps[{i}].on_reject"),
            format!(
                "step `{}` comes before the retry's `resume` (`{}`), so a retry would not \
                 run it again",
                main[i].name, spec.resume
            ),
        ));
    }
    let inner = |field: String, message: String| bad(format!("retry.{field}"), message);
    let steps = steps(&spec.steps, held, fixed, motion, &inner)?;
    let mut names: BTreeSet<&str> = main
        .iter()
        .chain(recoveries.iter().flat_map(|r| r.steps.iter()))
        .map(|s| s.name.as_str())
        .collect();
    for (i, s) in steps.iter().enumerate() {
        if !names.insert(s.name.as_str()) {
            return Err(bad(
                format!("retry.steps[{i}].name"),
                format!(
                    "step name `{}` is used twice (names are unique across the main \
                     sequence, every recovery and the retry)",
                    s.name
                ),
            ));
        }
        rejectable(s, &format!("retry.steps[{i}].on_reject"), bad)?;
        if let Some((field, _)) = s.named_recoveries().next() {
            return Err(bad(
                format!("retry.steps[{i}].{field}"),
                "a retry's steps cannot start a recovery".into(),
            ));
        }
        if s.on_reject == OnReject::Retry {
            return Err(bad(
                format!("retry.steps[{i}].on_reject"),
                "a retry's steps cannot start another retry".into(),
            ));
        }
    }
    Ok(Retry {
        max_attempts: spec.max_attempts,
        resume: spec.resume.clone(),
        steps,
    })
}

/// The index of the main step named `name` (a `resume`), or the error at `at` listing them.
fn main_step(main: &[Step], name: &str, at: &str, bad: Bad<'_>) -> Result<usize, TaskError> {
    main.iter().position(|s| s.name == name).ok_or_else(|| {
        bad(
            at.to_string(),
            format!(
                "`{name}` is not a step of the main sequence (known: {})",
                main.iter()
                    .map(|s| s.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )
    })
}

/// Without a `[retry]`, no main step may say `on_reject = "retry"`.
pub(super) fn retry_named_without_retry(main: &[Step], bad: Bad<'_>) -> Result<(), TaskError> {
    match main.iter().position(|s| s.on_reject == OnReject::Retry) {
        Some(i) => Err(bad(
            format!("steps[{i}].on_reject"),
            format!(
                "step `{}` says `{}`, but the task has no [retry] table",
                main[i].name,
                OnReject::RETRY
            ),
        )),
        None => Ok(()),
    }
}
