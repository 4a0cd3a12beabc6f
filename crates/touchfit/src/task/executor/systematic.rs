//! The systematic part of an estimate's sigma: the task's declared calibration ranges
//! ([`Calibration`](crate::task::Calibration)) propagated to the estimated DOFs. Each
//! parameter's sensitivity is a central difference over its declared half-width `r`: the
//! estimate recomputed on the same sensed joints (and the same samples) with the model
//! moved by `+r` and `-r`; a uniform range contributes `(dDOF/dp)^2 r^2 / 3`. The parameters
//! are independent, so the variances add. Runs once per update, after the step, never in the
//! control loop; the update itself is always the nominal model's.

use super::EstimatedDof;
use crate::estimate::FacePlane;
use crate::math::Pose;
use crate::model::ArmModel;
use crate::task::calibration::{perturbed, uniform_variance, CalibrationParameter};
use crate::task::Task;
use nalgebra::Vector3;

/// How an estimated DOF is read off an updated pose of B.
#[derive(Debug, Clone, Copy)]
pub(super) enum DofReading<'a> {
    /// The rotation about the unit world axis `axis_w` (rad).
    Rotation {
        /// The axis.
        axis_w: Vector3<f64>,
    },
    /// B's translation along the unit world axis `axis_w` (m).
    Translation {
        /// The axis.
        axis_w: Vector3<f64>,
    },
    /// The position of `face` (in B's frame) along its normal at the world point `p_w`
    /// (m): minus the signed distance of `p_w` from the face.
    Offset {
        /// B's face.
        face: &'a FacePlane,
        /// Where the offset is read (the contact the sigma refers to).
        p_w: Vector3<f64>,
    },
}

impl DofReading<'_> {
    /// The DOF at `x` relative to its value at `x_ref`.
    fn relative(&self, x: &Pose, x_ref: &Pose) -> f64 {
        match self {
            DofReading::Rotation { axis_w } => (x.rotation * x_ref.rotation.inverse())
                .scaled_axis()
                .dot(axis_w),
            DofReading::Translation { axis_w } => {
                (x.translation.vector - x_ref.translation.vector).dot(axis_w)
            }
            DofReading::Offset { face, p_w } => {
                face.signed_distance(x_ref, p_w) - face.signed_distance(x, p_w)
            }
        }
    }
}

/// The total sigma of a statistical and a systematic part: their root sum of squares
/// (exactly `stat` when `sys` is 0).
#[must_use]
pub(super) fn total(stat: f64, sys: f64) -> f64 {
    if sys == 0.0 {
        stat
    } else {
        stat.hypot(sys)
    }
}

/// The systematic sigma of each reading of the update `x_nominal`, with `solve` recomputing
/// the update for a perturbed model and grasp (`None` when the estimate fails there): the
/// root sum over the [`sensitivities`] of `(slope r)^2 / 3`. All zero when the task declares
/// no uncertainty.
pub(super) fn systematic_sigmas(
    task: &Task,
    x_nominal: &Pose,
    readings: &[DofReading<'_>],
    solve: &dyn Fn(&ArmModel, &Pose) -> Option<Pose>,
) -> Vec<f64> {
    let mut var = vec![0.0; readings.len()];
    for (_, r, slopes) in sensitivities(task, x_nominal, readings, solve) {
        for (v, slope) in var.iter_mut().zip(slopes) {
            *v += slope * slope * uniform_variance(r);
        }
    }
    var.into_iter().map(f64::sqrt).collect()
}

/// Each declared parameter with its half-width `r` and the slope of every reading with
/// respect to it (per m or per rad), by a central difference over `[-r, r]`. A parameter
/// whose perturbation fails on one side uses the other side's one-sided difference; on both
/// sides the slope is NaN (not known).
pub(super) fn sensitivities(
    task: &Task,
    x_nominal: &Pose,
    readings: &[DofReading<'_>],
    solve: &dyn Fn(&ArmModel, &Pose) -> Option<Pose>,
) -> Vec<(CalibrationParameter, f64, Vec<f64>)> {
    let mut out = Vec::new();
    for (p, r) in task.calibration.parameters() {
        let at = |delta: f64| {
            let (arm, x_ea) = perturbed(&task.arm, &task.x_ea, p, delta);
            solve(&arm, &x_ea)
        };
        let (plus, minus) = (at(r), at(-r));
        let slopes = readings
            .iter()
            .map(|reading| {
                let value = |x: &Option<Pose>| x.as_ref().map(|x| reading.relative(x, x_nominal));
                match (value(&plus), value(&minus)) {
                    (Some(a), Some(b)) => (a - b) / (2.0 * r),
                    (Some(a), None) => a / r,
                    (None, Some(b)) => -b / r,
                    (None, None) => f64::NAN,
                }
            })
            .collect();
        out.push((p, r, slopes));
    }
    out
}

/// The three sigma lists of an update (total, statistical, systematic) from the
/// statistical sigmas and the systematic ones in the same order.
pub(super) type SigmaParts = [Vec<(EstimatedDof, f64)>; 3];

/// [`SigmaParts`] of `stat` and `sys`.
pub(super) fn sigma_parts(stat: &[(EstimatedDof, f64)], sys: &[f64]) -> SigmaParts {
    let total = stat
        .iter()
        .zip(sys)
        .map(|((d, s), y)| (*d, total(*s, *y)))
        .collect();
    let sys = stat.iter().zip(sys).map(|((d, _), y)| (*d, *y)).collect();
    [total, stat.to_vec(), sys]
}

#[cfg(test)]
mod tests;
