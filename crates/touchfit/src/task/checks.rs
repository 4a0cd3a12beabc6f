//! Field checks shared by the task file's validation and its truth section: each names the
//! field and the bound in its error.

use super::error::TaskError;

/// Makes the error for a field: `bad(field, message)`.
pub(super) type Bad<'a> = &'a dyn Fn(String, String) -> TaskError;

pub(super) use crate::math::message_number as num;

/// Positive, finite and at most `max` (`unit` names the unit in the message).
pub(super) fn positive_at_most(
    v: f64,
    max: f64,
    unit: &str,
    field: &str,
    bad: Bad<'_>,
) -> Result<f64, TaskError> {
    if v.is_finite() && v > 0.0 && v <= max {
        Ok(v)
    } else {
        Err(bad(
            field.to_string(),
            format!("must be in (0, {}] {unit}, found {}", num(max), num(v)),
        ))
    }
}

/// Finite and in `[lo, hi]`.
pub(super) fn within(
    v: f64,
    (lo, hi): (f64, f64),
    unit: &str,
    field: &str,
    bad: Bad<'_>,
) -> Result<f64, TaskError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(bad(
            field.to_string(),
            format!(
                "must be in [{}, {}] {unit}, found {}",
                num(lo),
                num(hi),
                num(v)
            ),
        ))
    }
}
