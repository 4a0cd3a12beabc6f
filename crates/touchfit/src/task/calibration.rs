//! The user's stated calibration accuracy: how far the arm's DH table and the grasp `x_ea`
//! may differ from the model the planner and the estimators use. It is the controller's own
//! belief, declared in the task file (`[arm] calibration`, `[held] grasp_uncertainty`), never
//! read from the simulated plant. The estimators propagate it to the DOFs they estimate
//! (the systematic part of each sigma); absent keys mean a perfectly known model and no
//! systematic part.

use crate::math::{pose_from_translation_axis_angle, Pose, DOF};
use crate::model::ArmModel;
use nalgebra::Vector3;

/// Half-widths of uniform ranges `[-r, r]` about the nominal values (all zero by default).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Calibration {
    /// Every DH length `a` and `d` of the seven joints (m).
    pub dh_length_m: f64,
    /// Every DH twist `alpha` and joint zero offset `theta_offset` (rad).
    pub dh_angle_rad: f64,
    /// The grasp's translation along each axis of A's frame (m).
    pub grasp_translation_m: f64,
    /// The grasp's rotation about each axis of A's frame (rad).
    pub grasp_rotation_rad: f64,
}

/// One calibration parameter: a DH entry of a joint (index 0-6) or an axis (0-2) of the
/// grasp error, which like the plant's is `x_ea * translation * rotation` in A's frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalibrationParameter {
    /// DH length `a` of a joint.
    DhA(usize),
    /// DH offset `d` of a joint.
    DhD(usize),
    /// DH twist `alpha` of a joint.
    DhAlpha(usize),
    /// Joint zero offset.
    DhTheta(usize),
    /// Grasp translation along an axis of A.
    GraspTranslation(usize),
    /// Grasp rotation about an axis of A.
    GraspRotation(usize),
}

impl Calibration {
    /// True when nothing is uncertain (no systematic part to compute).
    #[must_use]
    pub fn is_zero(&self) -> bool {
        self.dh_length_m == 0.0
            && self.dh_angle_rad == 0.0
            && self.grasp_translation_m == 0.0
            && self.grasp_rotation_rad == 0.0
    }

    /// Every parameter with a non-zero range, with its half-width: 4 per joint, then 6 of
    /// the grasp.
    #[must_use]
    pub fn parameters(&self) -> Vec<(CalibrationParameter, f64)> {
        use CalibrationParameter::{DhA, DhAlpha, DhD, DhTheta, GraspRotation, GraspTranslation};
        let mut out = Vec::with_capacity(4 * DOF + 6);
        for j in 0..DOF {
            out.push((DhA(j), self.dh_length_m));
            out.push((DhD(j), self.dh_length_m));
            out.push((DhAlpha(j), self.dh_angle_rad));
            out.push((DhTheta(j), self.dh_angle_rad));
        }
        for c in 0..3 {
            out.push((GraspTranslation(c), self.grasp_translation_m));
            out.push((GraspRotation(c), self.grasp_rotation_rad));
        }
        out.retain(|(_, r)| *r > 0.0);
        out
    }
}

/// The model and grasp with one parameter moved by `delta` (m or rad).
#[must_use]
pub fn perturbed(
    arm: &ArmModel,
    x_ea: &Pose,
    p: CalibrationParameter,
    delta: f64,
) -> (ArmModel, Pose) {
    use CalibrationParameter::{DhA, DhAlpha, DhD, DhTheta, GraspRotation, GraspTranslation};
    let mut m = arm.clone();
    let mut x = *x_ea;
    let axis = |c: usize| Vector3::ith(c, delta);
    match p {
        DhA(j) => m.dh[j].a += delta,
        DhD(j) => m.dh[j].d += delta,
        DhAlpha(j) => m.dh[j].alpha += delta,
        DhTheta(j) => m.dh[j].theta_offset += delta,
        GraspTranslation(c) => x *= pose_from_translation_axis_angle(&axis(c), &Vector3::zeros()),
        GraspRotation(c) => x *= pose_from_translation_axis_angle(&Vector3::zeros(), &axis(c)),
    }
    (m, x)
}

/// The variance of a uniform draw in `[-r, r]`: r^2 / 3.
#[must_use]
pub fn uniform_variance(r: f64) -> f64 {
    r * r / 3.0
}
