//! Forward kinematics of every link frame (Eq. 14, Eqs. 75-81, composed by
//! [`super::dh::compose_dh_chain`]), the geometric Jacobian and Yoshikawa's manipulability
//! measure.

use super::dh::{compose_dh_chain, dh_chain_frames, Frame};
use crate::math::{Joints, Pose, DOF};
use crate::model::ArmModel;
use nalgebra::{Matrix6, SMatrix, Vector3};

/// The 6x7 geometric Jacobian. Rows 0-2: linear velocity of the chosen point; rows 3-5:
/// angular velocity; both in the world frame.
pub type Jacobian = SMatrix<f64, 6, DOF>;

/// Frames 1..7 of the links in the world frame, `x_w1 .. x_w7` (frame 7 is the tool plate).
#[must_use]
pub fn link_frames(model: &ArmModel, q: &Joints) -> [Frame; DOF] {
    dh_chain_frames(&model.dh, q)
}

/// Poses of link frames 1..7 in the world frame (forward kinematics of every link).
#[must_use]
pub fn fk_all(model: &ArmModel, q: &Joints) -> [Pose; DOF] {
    let f = link_frames(model, q);
    std::array::from_fn(|i| f[i].to_pose())
}

/// The tool-plate pose `x_we` (frame 7 in the world frame).
///
/// # Example
/// ```
/// use touchfit::{kinematics::fk, model::ArmModel, math::Joints};
/// let wam = ArmModel::wam();
/// // All joints at zero: the arm points straight up, l1 + l2 + l3 = 0.91 m.
/// let x_we = fk(&wam, &Joints::zeros());
/// assert!((x_we.translation.z - 0.91).abs() < 1e-12);
/// ```
#[must_use]
pub fn fk(model: &ArmModel, q: &Joints) -> Pose {
    fk_frame(model, q).to_pose()
}

/// The tool-plate frame (rotation matrix and origin), without conversion to a quaternion.
#[inline]
#[must_use]
pub fn fk_frame(model: &ArmModel, q: &Joints) -> Frame {
    compose_dh_chain(&model.dh, q, |_, _| {})
}

/// The geometric Jacobian of the tool-plate origin, in the world frame: `[v; w] = J qdot`.
#[must_use]
pub fn jacobian_world(model: &ArmModel, q: &Joints) -> Jacobian {
    let frames = link_frames(model, q);
    jacobian_from_frames(&frames, &frames[DOF - 1].p)
}

/// The geometric Jacobian of a point `p_w` rigidly attached to the tool plate (given in
/// world coordinates at configuration `q`), in the world frame.
#[must_use]
pub fn jacobian_world_at(model: &ArmModel, q: &Joints, p_w: &Vector3<f64>) -> Jacobian {
    let frames = link_frames(model, q);
    jacobian_from_frames(&frames, p_w)
}

/// Jacobian columns from precomputed link frames: joint i turns about z of frame i-1
/// (frame 0 = world).
#[must_use]
pub fn jacobian_from_frames(frames: &[Frame; DOF], p_w: &Vector3<f64>) -> Jacobian {
    let mut j = Jacobian::zeros();
    for i in 0..DOF {
        let (z, o) = if i == 0 {
            (Vector3::z(), Vector3::zeros())
        } else {
            (frames[i - 1].r.column(2).into_owned(), frames[i - 1].p)
        };
        let v = z.cross(&(p_w - o));
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
    }
    j
}

/// Yoshikawa's manipulability measure `sqrt(det(J J^T))` of the tool-plate Jacobian.
///
/// Mixed units (m and rad) as in the dissertation; zero at a singularity.
#[must_use]
pub fn manipulability(model: &ArmModel, q: &Joints) -> f64 {
    manipulability_of(&jacobian_world(model, q))
}

/// `sqrt(det(J J^T))` of a given Jacobian (clamped at 0 against rounding).
#[must_use]
pub fn manipulability_of(j: &Jacobian) -> f64 {
    let jjt: Matrix6<f64> = j * j.transpose();
    jjt.determinant().max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn arb_joints() -> impl Strategy<Value = Joints> {
        let m = ArmModel::wam();
        proptest::collection::vec(0.0..1.0f64, DOF).prop_map(move |u| {
            Joints::from_fn(|i, _| m.joint_min[i] + u[i] * (m.joint_max[i] - m.joint_min[i]))
        })
    }

    #[test]
    fn zero_pose_points_straight_up() {
        let m = ArmModel::wam();
        let x = fk(&m, &Joints::zeros());
        // Tool plate at z = l1 + l2 + l3 on the base axis; the k offsets cancel.
        assert!((x.translation.vector - Vector3::new(0.0, 0.0, 0.91)).norm() < 1e-12);
        // Eqs. 75-81 at zero: product of the fixed twists is the identity rotation.
        assert!(x.rotation.angle() < 1e-12);
    }

    #[test]
    fn elbow_bent_pose_by_hand() {
        // q4 = pi/2, others 0: the forearm points along +x of the shoulder frame.
        let m = ArmModel::wam();
        let mut q = Joints::zeros();
        q[3] = std::f64::consts::FRAC_PI_2;
        let x = fk(&m, &q);
        // Frame 3 at (k, 0, l1); the elbow's -k offset turns to point up (+k in z), and the
        // forearm plus tool plate (l2 + l3) lie along +x.
        let expect = Vector3::new(0.045 + 0.30 + 0.06, 0.0, 0.55 + 0.045);
        assert!(
            (x.translation.vector - expect).norm() < 1e-12,
            "{:?}",
            x.translation.vector
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 500, rng_seed: proptest::test_runner::RngSeed::Fixed(11), ..ProptestConfig::default() })]

        #[test]
        fn jacobian_matches_central_differences(q in arb_joints()) {
            let m = ArmModel::wam();
            let j = jacobian_world(&m, &q);
            let h = 1e-6;
            for i in 0..DOF {
                let mut qp = q; qp[i] += h;
                let mut qm = q; qm[i] -= h;
                let fp = fk_frame(&m, &qp);
                let fm = fk_frame(&m, &qm);
                let v = (fp.p - fm.p) / (2.0 * h);
                // Angular velocity from dR/dq R^T (skew-symmetric).
                let f0 = fk_frame(&m, &q);
                let dr = (fp.r - fm.r) / (2.0 * h);
                let w_skew = dr * f0.r.transpose();
                let w = Vector3::new(w_skew[(2, 1)], w_skew[(0, 2)], w_skew[(1, 0)]);
                prop_assert!((j.fixed_view::<3, 1>(0, i) - v).norm() < 1e-8);
                prop_assert!((j.fixed_view::<3, 1>(3, i) - w).norm() < 1e-8);
            }
        }

        #[test]
        fn point_jacobian_matches_differences(q in arb_joints(), off in proptest::collection::vec(-0.2..0.2f64, 3)) {
            let m = ArmModel::wam();
            let off_e = Vector3::new(off[0], off[1], off[2]);
            let f0 = fk_frame(&m, &q);
            let j = jacobian_world_at(&m, &q, &(f0.r * off_e + f0.p));
            let h = 1e-6;
            for i in 0..DOF {
                let mut qp = q; qp[i] += h;
                let mut qm = q; qm[i] -= h;
                let fp = fk_frame(&m, &qp);
                let fm = fk_frame(&m, &qm);
                let v = ((fp.r * off_e + fp.p) - (fm.r * off_e + fm.p)) / (2.0 * h);
                prop_assert!((j.fixed_view::<3, 1>(0, i) - v).norm() < 1e-8);
            }
        }

        #[test]
        fn fk_all_ends_in_fk(q in arb_joints()) {
            let m = ArmModel::wam();
            let all = fk_all(&m, &q);
            let x = fk(&m, &q);
            prop_assert!((all[6].to_homogeneous() - x.to_homogeneous()).norm() < 1e-14);
            // Joint 1-3 frames all sit at the shoulder except frame 3 (at the elbow offset).
            prop_assert!(all[0].translation.vector.norm() < 1e-15);
            prop_assert!(all[1].translation.vector.norm() < 1e-15);
        }
    }

    #[test]
    fn manipulability_vanishes_at_the_straight_arm() {
        let m = ArmModel::wam();
        // Straight up with the wrist straight: joint axes 1, 3, 5, 7 are parallel.
        assert!(manipulability(&m, &Joints::zeros()) < 1e-10);
        let q = Joints::from_row_slice(&[0.2, 0.5, -0.3, 1.5, 0.4, 0.8, -0.2]);
        let w = manipulability(&m, &q);
        assert!(w > 1e-3, "{w}");
        // Against the product of singular values (an independent route).
        let svd = jacobian_world(&m, &q).svd(false, false);
        let prod: f64 = svd.singular_values.iter().product();
        assert!((w - prod).abs() < 1e-10 * prod.max(1.0));
    }
}
