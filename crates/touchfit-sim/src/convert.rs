//! The one boundary between our nalgebra types and the glam/glamx types that rapier exposes.
//!
//! rapier3d-f64 0.36 speaks glam (`DVec3`, `DQuat`, glamx `DPose3`) and carries its own
//! nalgebra 0.35, which is not the nalgebra 0.34 the rest of touchfit uses; converting
//! component by component here keeps every other module in plain nalgebra.

use nalgebra::{Isometry3, Matrix3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::glamx::{DMat3, DQuat, DVec3};
use rapier3d_f64::math::Pose as GPose;
use touchfit::math::Pose;

/// nalgebra vector -> glam.
pub(crate) fn vec_to_g(v: &Vector3<f64>) -> DVec3 {
    DVec3::new(v.x, v.y, v.z)
}

/// glam vector -> nalgebra.
pub(crate) fn vec_from_g(v: DVec3) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// nalgebra rotation -> glam quaternion.
pub(crate) fn rot_to_g(r: &UnitQuaternion<f64>) -> DQuat {
    let q = r.quaternion();
    DQuat::from_xyzw(q.i, q.j, q.k, q.w)
}

/// glam quaternion -> nalgebra rotation (renormalised: glam does not keep it unit exactly).
pub(crate) fn rot_from_g(q: DQuat) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z))
}

/// nalgebra isometry -> glamx pose.
pub(crate) fn pose_to_g(x: &Pose) -> GPose {
    GPose::from_parts(vec_to_g(&x.translation.vector), rot_to_g(&x.rotation))
}

/// glamx pose -> nalgebra isometry.
pub(crate) fn pose_from_g(x: &GPose) -> Pose {
    Isometry3::from_parts(
        Translation3::from(vec_from_g(x.translation)),
        rot_from_g(x.rotation),
    )
}

/// nalgebra 3x3 matrix -> glam (column by column).
pub(crate) fn mat_to_g(m: &Matrix3<f64>) -> DMat3 {
    DMat3::from_cols(
        vec_to_g(&m.column(0).into_owned()),
        vec_to_g(&m.column(1).into_owned()),
        vec_to_g(&m.column(2).into_owned()),
    )
}

/// glam 3x3 matrix -> nalgebra.
pub(crate) fn mat_from_g(m: &DMat3) -> Matrix3<f64> {
    Matrix3::from_columns(&[
        vec_from_g(m.x_axis),
        vec_from_g(m.y_axis),
        vec_from_g(m.z_axis),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;
    use touchfit::math::pose_from_translation_axis_angle;

    #[test]
    fn round_trips_and_agrees_on_action() {
        let x = pose_from_translation_axis_angle(
            &Vector3::new(0.1, -0.2, 0.3),
            &Vector3::new(0.3, -0.5, 0.8),
        );
        let g = pose_to_g(&x);
        let back = pose_from_g(&g);
        assert!((back.to_homogeneous() - x.to_homogeneous()).norm() < 1e-14);
        // Same point mapped by both libraries.
        let p = Vector3::new(0.7, 0.2, -0.4);
        let a = x * nalgebra::Point3::from(p);
        let b = vec_from_g(g.transform_point(vec_to_g(&p)));
        assert!((a.coords - b).norm() < 1e-14);
        let m = x.rotation.to_rotation_matrix().into_inner();
        let gm = mat_to_g(&m);
        let c = vec_from_g(gm * vec_to_g(&p));
        assert!((m * p - c).norm() < 1e-14);
    }
}
