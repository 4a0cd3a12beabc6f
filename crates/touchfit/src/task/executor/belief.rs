//! What the run believes at its end, from what it sensed and estimated alone: is A seated,
//! and how sure is it. The truth's verdict (the physical seat test) is the simulator's; this
//! is the robot's own, the one a real cell would act on (Chapter 6: detecting success and
//! failure).

use super::validation::at_most;
use super::{ExecFailure, StepRecord, UpdateRecord};
use crate::control::StopReason;
use crate::kinematics::fk;
use crate::math::{Joints, Pose};
use crate::task::{EstimatedDof, EstimatorKind, Task};
use nalgebra::Vector3;
use std::collections::BTreeMap;

/// The run's own verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct Belief {
    /// The run believes A is seated: every step ran, the last contact move ended on a
    /// contact, and A's sensed pose lies within the goal's tolerances of the goal as the final
    /// estimate places it.
    pub seated: bool,
    /// The probability, under the final estimate's sigmas (each DOF Gaussian, independent),
    /// that every estimated DOF is within the goal's tolerance of the truth (translations
    /// within `goal.position_tolerance`, rotations within `goal.axis_tolerance`), times 0 when
    /// `seated` is false. `None` when the run estimated nothing: with no estimate there is no
    /// sigma to state a confidence from.
    pub confidence: Option<f64>,
    /// Why it believes A is not seated (`None` when it believes it is).
    pub doubt: Option<String>,
    /// A's sensed origin against the goal as estimated (m; NaN without a goal).
    pub position_error_m: f64,
    /// The same error along the goal frame's axes (A's frame when seated; for the cradle x
    /// across the groove, y the height, z short of or past the back wall), m.
    pub position_error_goal_m: Vector3<f64>,
    /// A's sensed axis against the goal's as estimated (rad; NaN without a goal).
    pub axis_error_rad: f64,
}

impl Default for Belief {
    /// Before a run has ended: not believed seated, nothing known.
    fn default() -> Self {
        Belief {
            seated: false,
            confidence: None,
            doubt: None,
            position_error_m: f64::NAN,
            position_error_goal_m: Vector3::repeat(f64::NAN),
            axis_error_rad: f64::NAN,
        }
    }
}

/// The belief at the end of a run that executed `steps` with `updates`, ended with
/// `failure`, holds the estimate `x_wb` and stands at the sensed joints `q`.
pub(super) fn believe(
    task: &Task,
    steps: &[StepRecord],
    updates: &[UpdateRecord],
    failure: Option<&ExecFailure>,
    x_wb: &Pose,
    q: &Joints,
) -> Belief {
    let (position_error_goal_m, axis_error_rad) = match &task.goal {
        Some(goal) => {
            let x_ba = x_wb.inverse() * fk(&task.arm, q) * task.x_ea;
            let in_goal = goal.x_ba.rotation.inverse()
                * (x_ba.translation.vector - goal.x_ba.translation.vector);
            let axis = (x_ba.rotation * Vector3::z()).angle(&(goal.x_ba.rotation * Vector3::z()));
            (in_goal, axis)
        }
        None => (Vector3::repeat(f64::NAN), f64::NAN),
    };
    let position_error_m = position_error_goal_m.norm();
    let doubt = doubt(
        task,
        steps,
        updates,
        failure,
        position_error_m,
        axis_error_rad,
    );
    let confidence = confidence(task, updates).map(|c| if doubt.is_none() { c } else { 0.0 });
    Belief {
        seated: doubt.is_none(),
        confidence,
        doubt,
        position_error_m,
        position_error_goal_m,
        axis_error_rad,
    }
}

/// The first reason to believe A is not seated.
fn doubt(
    task: &Task,
    steps: &[StepRecord],
    updates: &[UpdateRecord],
    failure: Option<&ExecFailure>,
    position_error: f64,
    axis_error: f64,
) -> Option<String> {
    let Some(goal) = &task.goal else {
        return Some("the task has no goal to be seated at".into());
    };
    if let Some(f) = failure {
        return Some(format!("the run ended early: {f}"));
    }
    let last_contact = task
        .steps
        .iter()
        .rev()
        .find(|s| s.kind.seeks_contact())
        // The latest record of it: a retry runs it again.
        .and_then(|s| steps.iter().rev().find(|r| r.name == s.name));
    if let Some(r) = last_contact {
        if r.stop == StopReason::Completed {
            return Some(format!(
                "`{}` ran to its end without a contact stop: A never reached the stop",
                r.name
            ));
        }
    }
    if !at_most(position_error, goal.position_tolerance) {
        return Some(format!(
            "A is {:.1} mm from the goal as estimated (tolerance {:.1} mm)",
            position_error * 1e3,
            goal.position_tolerance * 1e3
        ));
    }
    if !at_most(axis_error, goal.axis_tolerance) {
        return Some(format!(
            "A's axis is {:.2} deg off the goal's as estimated (tolerance {:.2} deg)",
            axis_error.to_degrees(),
            goal.axis_tolerance.to_degrees()
        ));
    }
    // A task that explores B and ran without estimating anything has judged A against B's
    // nominal pose only: a peg stopped on a board lowered by the hole's depth stands where
    // the nominal hole's floor would be.
    let explores = task.steps.iter().any(|s| s.estimator.is_some());
    if explores && updates.is_empty() {
        return Some(
            "nothing of B was estimated: A is judged against B's nominal pose only".into(),
        );
    }
    None
}

/// The product over the final estimate's DOFs of P(|N(0, sigma)| <= tolerance); a DOF
/// estimated twice on the same feature of B counts once, with its latest sigma. `None` when
/// nothing was estimated or the task has no goal.
fn confidence(task: &Task, updates: &[UpdateRecord]) -> Option<f64> {
    let goal = task.goal.as_ref()?;
    let mut latest: BTreeMap<(Option<&str>, EstimatedDof), f64> = BTreeMap::new();
    for u in updates {
        // A mesh fit assumes no feature: each fit is of B's whole pose, the latest counts.
        let feature = task
            .step_named(&u.step)
            .filter(|_| u.estimator != EstimatorKind::Mesh)
            .and_then(|s| s.feature_b.as_deref());
        for &(dof, sigma) in &u.sigma {
            latest.insert((feature, dof), sigma);
        }
    }
    if latest.is_empty() {
        return None;
    }
    Some(
        latest
            .iter()
            .map(|(&(_, dof), &sigma)| {
                let tolerance = if dof.is_rotation() {
                    goal.axis_tolerance
                } else {
                    goal.position_tolerance
                };
                within(tolerance, sigma)
            })
            .product(),
    )
}

/// P(|N(0, sigma)| <= tolerance) = erf(tolerance / (sigma sqrt 2)); 1 for a zero sigma, 0
/// for a sigma that is not a number.
fn within(tolerance: f64, sigma: f64) -> f64 {
    if sigma == 0.0 {
        return 1.0;
    }
    if !sigma.is_finite() || sigma < 0.0 {
        return 0.0;
    }
    libm::erf(tolerance / (sigma * std::f64::consts::SQRT_2))
}

#[cfg(test)]
mod tests {
    use super::within;

    #[test]
    fn the_probability_within_a_tolerance_is_the_normal_distributions() {
        // Standard normal table: P(|Z| <= 1) = 0.682689, P(|Z| <= 2) = 0.954500,
        // P(|Z| <= 3) = 0.997300.
        assert!((within(1.0, 1.0) - 0.682_689_49).abs() < 1e-7);
        assert!((within(0.004, 0.002) - 0.954_499_74).abs() < 1e-7);
        assert!((within(3e-3, 1e-3) - 0.997_300_20).abs() < 1e-7);
        // A brute force: the fraction of a fine grid of the density within the tolerance.
        let (tol, sigma) = (0.7, 0.5);
        let n = 200_000;
        let dx = 20.0 * sigma / n as f64;
        let mut inside = 0.0;
        for k in 0..n {
            let x = -10.0 * sigma + (k as f64 + 0.5) * dx;
            if x.abs() <= tol {
                inside += (-(x * x) / (2.0 * sigma * sigma)).exp() * dx;
            }
        }
        let brute = inside / (sigma * (2.0 * std::f64::consts::PI).sqrt());
        assert!((within(tol, sigma) - brute).abs() < 1e-4);
        assert_eq!(within(1.0, 0.0), 1.0);
        assert_eq!(within(1.0, f64::NAN), 0.0);
    }
}
