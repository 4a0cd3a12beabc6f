//! Sample paths for comparing the closest-IK searches and timing the conversion, like
//! Pinocchio's sample models: fixed, documented, the same in the demo, the benches and the
//! tests.

use super::{CartesianPath, PathError};
use crate::kinematics::fk;
use crate::math::{Joints, Pose};
use crate::model::ArmModel;
use nalgebra::{Translation3, UnitQuaternion, Vector3};

/// The configuration at the middle of [`sample_slide_turn`].
pub const SAMPLE_SLIDE_TURN_MID: [f64; 7] = [0.1, 1.3, 0.9, 2.4, -1.6, 0.5, 0.0];

/// A densely sampled path through the wrist singularity: the tool plate tilted in front of
/// the robot (at FK of [`SAMPLE_SLIDE_TURN_MID`]), slid 8 cm along the horizontal diagonal
/// (0.6, 0.8, 0) in 1 mm knots (81 poses) while turning 10 degrees about its own z axis, as
/// a held part might be screwed along a slot. Knot `k` is
/// `Trans(d * s) * x_mid * Rot_z(10 deg * s / 0.08)` with `s = -0.04 + 0.001 k` (m).
///
/// Converted backwards from the grasp-posture goal ([`grasp_posture`](crate::kinematics::grasp_posture)
/// at `model.home`), the path passes theta6 = 0 about a third of the way back, where the
/// closest-IK searches part ways: the grid searches jump half a radian between neighbouring
/// knots, the refined ones follow the continuous optimum.
///
/// Errors only if the model's FK is not finite there ([`PathError::NonFiniteKnot`]).
pub fn sample_slide_turn(model: &ArmModel) -> Result<CartesianPath, PathError> {
    let x_mid = fk(model, &Joints::from(SAMPLE_SLIDE_TURN_MID));
    let dir = Vector3::new(0.6, 0.8, 0.0);
    let knots: Vec<Pose> = (0..=80)
        .map(|k| {
            let s = -0.04 + 0.001 * f64::from(k);
            let turn = UnitQuaternion::from_axis_angle(
                &Vector3::z_axis(),
                (10f64).to_radians() * s / 0.08,
            );
            Translation3::from(dir * s) * x_mid * turn
        })
        .collect();
    CartesianPath::from_knots(knots)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::rotation_angle_between;

    #[test]
    fn knots_are_1_mm_apart_turning_an_80th_of_10_degrees_about_the_tool_z() {
        let m = ArmModel::wam();
        let path = sample_slide_turn(&m).unwrap();
        let knots = path.knots();
        assert_eq!(knots.len(), 81);
        let dir = Vector3::new(0.6, 0.8, 0.0);
        for w in knots.windows(2) {
            // Independent of the construction's order of products: the step in position is
            // 1 mm along the diagonal, and the relative rotation in the tool frame is a turn
            // about z by 10 deg / 80.
            let dp = w[1].translation.vector - w[0].translation.vector;
            assert!((dp - dir * 0.001).norm() < 1e-12, "step {dp:?}");
            let rel = w[0].rotation.inverse() * w[1].rotation;
            let (axis, angle) = rel.axis_angle().unwrap();
            assert!((angle - 10f64.to_radians() / 80.0).abs() < 1e-12);
            assert!((axis.into_inner() - Vector3::z()).norm() < 1e-9);
        }
        // The middle knot is FK of the mid configuration.
        let x_mid = fk(&m, &Joints::from(SAMPLE_SLIDE_TURN_MID));
        let mid = &knots[40];
        assert!((mid.translation.vector - x_mid.translation.vector).norm() < 1e-12);
        let r = |x: &Pose| x.rotation.to_rotation_matrix().into_inner();
        assert!(rotation_angle_between(&r(mid), &r(&x_mid)) < 1e-9);
    }
}
