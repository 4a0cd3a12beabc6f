//! Poses, rotations and the small set of identities the rest of touchfit builds on
//! (dissertation 2.1).
//!
//! A pose is an [`Isometry3<f64>`]: `x_wb` is the pose of frame B measured in frame W, so
//! `x_wa = x_we * x_ea` (the dissertation's `^W T_B` is `x_wb`). Joint configurations of the
//! 7-DOF arm are [`Joints`].

use nalgebra::{
    Isometry3, Matrix3, Matrix4, Rotation3, SVector, Translation3, Unit, UnitQuaternion, Vector3,
};

/// A rigid pose, `x_ab`: frame B measured in frame A.
pub type Pose = Isometry3<f64>;

/// Number of joints of the arms touchfit models.
pub const DOF: usize = 7;

/// A joint configuration (radians), joint 1 first.
pub type Joints = SVector<f64, DOF>;

/// A number for a message: plain when of ordinary size, in exponent form otherwise
/// (`1e308` rather than its 309 digits).
#[must_use]
pub fn message_number(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:.6e}").replace(".000000e", "e")
    } else {
        format!("{v}")
    }
}

/// Rotation by `angle` (rad) about the unit `axis`, Rodrigues' formula (Eqs. 1-6).
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// let r = touchfit::math::rotation_about_axis(&Vector3::z(), std::f64::consts::FRAC_PI_2);
/// let v = r * Vector3::x();
/// assert!((v - Vector3::y()).norm() < 1e-15);
/// ```
#[must_use]
pub fn rotation_about_axis(axis: &Vector3<f64>, angle: f64) -> Rotation3<f64> {
    let n = axis.norm();
    if n == 0.0 || !n.is_finite() {
        return Rotation3::identity();
    }
    let u = axis / n;
    // Eq. 6: R = cos(a) I + sin(a) [u]x + (1 - cos(a)) u u^T.
    let (s, c) = angle.sin_cos();
    let ux = u.cross_matrix();
    let m = Matrix3::identity() * c + ux * s + u * u.transpose() * (1.0 - c);
    Rotation3::from_matrix_unchecked(m)
}

/// Cosine of the angle between two rotations by the trace, `(tr(R_a R_b^T) - 1) / 2`
/// (Eqs. 7-9, Eq. 28), clamped into [-1, 1] because rounding pushes it out (ERRATA).
#[must_use]
pub fn rotation_cos_angle(r_a: &Matrix3<f64>, r_b: &Matrix3<f64>) -> f64 {
    // tr(A B^T) = sum_ij A_ij B_ij: no matrix product needed.
    let tr = r_a.component_mul(r_b).sum();
    ((tr - 1.0) * 0.5).clamp(-1.0, 1.0)
}

/// Angle (rad, in [0, pi]) between two rotations, by the trace (Eqs. 7-9), clamped.
///
/// # Example
/// ```
/// use nalgebra::{UnitQuaternion, Vector3};
/// let a = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.3);
/// let b = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -0.2);
/// let phi = touchfit::math::rotation_angle_between(
///     a.to_rotation_matrix().matrix(),
///     b.to_rotation_matrix().matrix(),
/// );
/// assert!((phi - 0.5).abs() < 1e-12);
/// ```
#[must_use]
pub fn rotation_angle_between(r_a: &Matrix3<f64>, r_b: &Matrix3<f64>) -> f64 {
    rotation_cos_angle(r_a, r_b).acos()
}

/// Inverse of a homogeneous transform (Eq. 12): `[R^T, -R^T p]`.
#[must_use]
pub fn inverse_pose(x: &Pose) -> Pose {
    x.inverse()
}

/// Pose from a 4x4 homogeneous matrix given as 16 numbers, row-major.
///
/// The rotation block is re-orthonormalised (by the polar decomposition through the
/// nearest quaternion) when it is within `tolerance` (Frobenius norm of `R^T R - I`) of a
/// rotation; otherwise the function reports the problem. The bottom row must be 0 0 0 1.
pub fn pose_from_row_major(m: &[f64], tolerance: f64) -> Result<Pose, PoseError> {
    if m.len() != 16 {
        return Err(PoseError::Length { found: m.len() });
    }
    if let Some(i) = m.iter().position(|v| !v.is_finite()) {
        return Err(PoseError::NotFinite { index: i });
    }
    let mat = Matrix4::from_row_slice(m);
    let bottom = [mat[(3, 0)], mat[(3, 1)], mat[(3, 2)], mat[(3, 3)]];
    if bottom[0].abs() > tolerance
        || bottom[1].abs() > tolerance
        || bottom[2].abs() > tolerance
        || (bottom[3] - 1.0).abs() > tolerance
    {
        return Err(PoseError::BottomRow { row: bottom });
    }
    let r: Matrix3<f64> = mat.fixed_view::<3, 3>(0, 0).into_owned();
    let orth = (r.transpose() * r - Matrix3::identity()).norm();
    if orth > tolerance || r.determinant() < 0.0 {
        return Err(PoseError::NotRotation { deviation: orth });
    }
    let q = UnitQuaternion::from_matrix_eps(&r, 1e-15, 100, UnitQuaternion::identity());
    let t = Translation3::new(mat[(0, 3)], mat[(1, 3)], mat[(2, 3)]);
    Ok(Isometry3::from_parts(t, q))
}

/// The 16 numbers of a pose's homogeneous matrix, row-major.
#[must_use]
pub fn pose_to_row_major(x: &Pose) -> [f64; 16] {
    let m = x.to_homogeneous();
    let mut out = [0.0; 16];
    for r in 0..4 {
        for c in 0..4 {
            out[r * 4 + c] = m[(r, c)];
        }
    }
    out
}

/// Pose from a translation and an axis-angle (rotation) vector, radians.
#[must_use]
pub fn pose_from_translation_axis_angle(t: &Vector3<f64>, rotvec: &Vector3<f64>) -> Pose {
    Isometry3::from_parts(
        Translation3::from(*t),
        UnitQuaternion::from_scaled_axis(*rotvec),
    )
}

/// Rotation about a unit axis as a unit quaternion (convenience over [`rotation_about_axis`]).
#[must_use]
pub fn quaternion_about_axis(axis: &Unit<Vector3<f64>>, angle: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(axis, angle)
}

/// Manhattan (L1) distance between two joint configurations, the search criterion of
/// the closest-IK searches (Fig. 3, Fig. 6).
#[inline]
#[must_use]
pub fn manhattan(a: &Joints, b: &Joints) -> f64 {
    let mut s = 0.0;
    for i in 0..DOF {
        s += (a[i] - b[i]).abs();
    }
    s
}

/// Wrap an angle into (-pi, pi].
#[inline]
#[must_use]
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut x = a % TAU;
    if x > PI {
        x -= TAU;
    } else if x <= -PI {
        x += TAU;
    }
    x
}

/// Problems with a pose given as numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoseError {
    /// Not 16 numbers.
    #[error("a pose needs 16 numbers (4x4 row-major), found {found}")]
    Length {
        /// How many numbers were given.
        found: usize,
    },
    /// A NaN or infinity.
    #[error("pose entry {index} (row-major) is not a finite number")]
    NotFinite {
        /// Row-major index of the bad entry.
        index: usize,
    },
    /// The bottom row is not 0 0 0 1.
    #[error("the pose's bottom row must be 0 0 0 1, found {row:?}")]
    BottomRow {
        /// The row found.
        row: [f64; 4],
    },
    /// The 3x3 block is not a proper rotation.
    #[error("the pose's 3x3 block is not a rotation (|R^T R - I| = {deviation:.3e}, or det < 0)")]
    NotRotation {
        /// Frobenius norm of R^T R - I.
        deviation: f64,
    },
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn arb_axis() -> impl Strategy<Value = Vector3<f64>> {
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
            .prop_filter("non-zero", |(x, y, z)| x * x + y * y + z * z > 1e-3)
            .prop_map(|(x, y, z)| Vector3::new(x, y, z))
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 2000, rng_seed: proptest::test_runner::RngSeed::Fixed(7), ..ProptestConfig::default() })]

        #[test]
        fn rodrigues_matches_nalgebra(axis in arb_axis(), angle in -PI..PI) {
            let r = rotation_about_axis(&axis, angle);
            let q = UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), angle);
            prop_assert!((r.matrix() - q.to_rotation_matrix().matrix()).norm() < 1e-14);
            // Orthonormal with unit determinant.
            prop_assert!((r.matrix().transpose() * r.matrix() - Matrix3::identity()).norm() < 1e-14);
            prop_assert!((r.matrix().determinant() - 1.0).abs() < 1e-14);
            // The axis is fixed by the rotation.
            prop_assert!((r * axis - axis).norm() < 1e-14);
        }

        #[test]
        fn trace_angle_recovers_relative_angle(axis in arb_axis(), a in -PI..PI, b in 0.0..PI) {
            let ra = rotation_about_axis(&axis, a);
            let rb = rotation_about_axis(&axis, a + b);
            let phi = rotation_angle_between(ra.matrix(), rb.matrix());
            prop_assert!((phi - b).abs() < 1e-7, "phi {} b {}", phi, b);
            // Symmetric.
            let phi2 = rotation_angle_between(rb.matrix(), ra.matrix());
            prop_assert!((phi - phi2).abs() < 1e-12);
        }

        #[test]
        fn inverse_composes_to_identity(axis in arb_axis(), a in -PI..PI, x in -1.0..1.0f64, y in -1.0..1.0f64, z in -1.0..1.0f64) {
            let p = pose_from_translation_axis_angle(&Vector3::new(x, y, z), &(axis.normalize() * a));
            let id = p * inverse_pose(&p);
            prop_assert!(id.translation.vector.norm() < 1e-14);
            prop_assert!(id.rotation.angle() < 1e-7);
            // Eq. 12 by hand: [R^T, -R^T p].
            let r = p.rotation.to_rotation_matrix();
            let inv = inverse_pose(&p);
            let expect = -(r.matrix().transpose() * p.translation.vector);
            prop_assert!((inv.translation.vector - expect).norm() < 1e-14);
        }

        #[test]
        fn row_major_round_trip(axis in arb_axis(), a in -PI..PI, x in -1.0..1.0f64) {
            let p = pose_from_translation_axis_angle(&Vector3::new(x, -x, 0.5), &(axis.normalize() * a));
            let m = pose_to_row_major(&p);
            let q = pose_from_row_major(&m, 1e-9).unwrap();
            prop_assert!((p.to_homogeneous() - q.to_homogeneous()).norm() < 1e-14);
        }

        #[test]
        fn wrap_is_in_range_and_equivalent(a in -50.0..50.0f64) {
            let w = wrap_angle(a);
            prop_assert!(w > -PI && w <= PI);
            prop_assert!((w.sin() - a.sin()).abs() < 1e-12 && (w.cos() - a.cos()).abs() < 1e-12);
        }
    }

    #[test]
    fn trace_angle_is_clamped_for_identical_rotations() {
        // A rotation with rounding noise can give (tr - 1)/2 slightly above 1; acos would NaN.
        let r = rotation_about_axis(&Vector3::new(0.3, -0.2, 0.9), 1.234);
        let m = r.matrix() * (1.0 + 1e-15);
        let phi = rotation_angle_between(&m, &m);
        assert!(phi.is_finite());
        assert!(phi < 1e-6);
        assert_relative_eq!(
            rotation_angle_between(&Matrix3::identity(), &(-Matrix3::identity())),
            PI
        );
    }

    #[test]
    fn bad_row_major_poses_are_errors() {
        assert_eq!(
            pose_from_row_major(&[0.0; 15], 1e-9),
            Err(PoseError::Length { found: 15 })
        );
        let mut m = pose_to_row_major(&Pose::identity());
        m[5] = f64::NAN;
        assert_eq!(
            pose_from_row_major(&m, 1e-9),
            Err(PoseError::NotFinite { index: 5 })
        );
        let mut m = pose_to_row_major(&Pose::identity());
        m[0] = 2.0;
        assert!(matches!(
            pose_from_row_major(&m, 1e-9),
            Err(PoseError::NotRotation { .. })
        ));
        let mut m = pose_to_row_major(&Pose::identity());
        m[15] = 2.0;
        assert!(matches!(
            pose_from_row_major(&m, 1e-9),
            Err(PoseError::BottomRow { .. })
        ));
        // A reflection is not a rotation.
        let mut m = pose_to_row_major(&Pose::identity());
        m[0] = -1.0;
        assert!(matches!(
            pose_from_row_major(&m, 1e-9),
            Err(PoseError::NotRotation { .. })
        ));
    }
}
