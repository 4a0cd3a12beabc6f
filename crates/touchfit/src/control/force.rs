//! The end-effector force estimate of Eq. 22 without a force sensor: the wrench that,
//! mapped through the Jacobian transpose, explains the commanded PID torques,
//! `J(q)^T F = tau_PID = tau_TOTAL - G_hat(q)`, solved by least squares with QR.

use crate::control::ControlError;
use crate::kinematics::{jacobian_from_frames, link_frames, Frame, Jacobian};
use crate::math::{Joints, DOF};
use crate::model::ArmModel;
use nalgebra::{SMatrix, Vector3, Vector6};

/// Relative pivot below which [`estimate_wrench`] calls the Jacobian singular: the
/// smallest |R_ii| of the QR factors of J^T divided by the largest. The product of the
/// |R_ii| is sqrt(det(J J^T)), the manipulability, so a tiny pivot means a tiny
/// manipulability and an ill-determined wrench.
pub const SINGULAR_PIVOT_RATIO: f64 = 1e-6;

/// An estimated wrench at a point of the tool (Eq. 22), world frame.
///
/// Sign: this is the wrench the arm *exerts on the environment*. In static contact the
/// motors' PID torques balance the contact reaction, `tau_PID + J^T F_on_robot = 0`, so
/// `F = -F_on_robot`: the contact force acting on the robot is `-force`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceEstimate {
    /// Force (N), world frame.
    pub force: Vector3<f64>,
    /// Torque about `point_w` (N m), world frame.
    pub torque: Vector3<f64>,
    /// The point the wrench is reduced to (world, m): the tool-plate origin unless given.
    pub point_w: Vector3<f64>,
    /// Least-squares residual `|tau_PID - J^T F|` (N m): the part of the torques no tool
    /// wrench explains (model error, friction, a contact on another link).
    pub residual: f64,
    /// Smallest over largest |R_ii| of the QR of J^T (see [`SINGULAR_PIVOT_RATIO`]).
    pub pivot_ratio: f64,
}

/// Solves `J^T F = tau` for the wrench `F = [force; torque]` in the least-squares sense by
/// QR of the 7x6 matrix J^T (Eq. 22). `point_w` is the point J refers to (reported only).
///
/// Errors with [`ControlError::SingularJacobian`] when the pivot ratio is below
/// [`SINGULAR_PIVOT_RATIO`], and [`ControlError::NotFinite`] on NaN input.
pub fn estimate_wrench(
    jacobian: &Jacobian,
    tau: &Joints,
    point_w: &Vector3<f64>,
) -> Result<ForceEstimate, ControlError> {
    if tau.iter().any(|t| !t.is_finite()) || jacobian.iter().any(|t| !t.is_finite()) {
        return Err(ControlError::NotFinite {
            what: "force estimate input (torques or Jacobian)",
        });
    }
    let jt: SMatrix<f64, DOF, 6> = jacobian.transpose();
    let qr = jt.qr();
    let r = qr.r();
    let (min, max) = (0..6).fold((f64::INFINITY, 0.0f64), |(lo, hi), i| {
        let d = r[(i, i)].abs();
        (lo.min(d), hi.max(d))
    });
    let pivot_ratio = if max > 0.0 { min / max } else { 0.0 };
    if pivot_ratio < SINGULAR_PIVOT_RATIO {
        return Err(ControlError::SingularJacobian {
            pivot_ratio,
            tolerance: SINGULAR_PIVOT_RATIO,
        });
    }
    // Q^T tau by the Householder reflections themselves: Q is never formed.
    let mut q_tau = *tau;
    qr.q_tr_mul(&mut q_tau);
    let qt_tau: Vector6<f64> = q_tau.fixed_rows::<6>(0).into_owned();
    let w = r
        .solve_upper_triangular(&qt_tau)
        .ok_or(ControlError::SingularJacobian {
            pivot_ratio,
            tolerance: SINGULAR_PIVOT_RATIO,
        })?;
    let residual = (tau - jt * w).norm();
    Ok(ForceEstimate {
        force: w.fixed_rows::<3>(0).into_owned(),
        torque: w.fixed_rows::<3>(3).into_owned(),
        point_w: *point_w,
        residual,
        pivot_ratio,
    })
}

/// Eq. 22 at the tool-plate origin: the wrench explaining `tau_pid` (= commanded torques
/// minus the gravity model) at configuration `q`.
///
/// # Example
/// ```
/// use touchfit::{control::estimate_force, kinematics::jacobian_world, model::ArmModel, math::Joints};
/// use nalgebra::Vector6;
/// let wam = ArmModel::wam();
/// let q = Joints::from([0.1, 0.6, -0.2, 1.6, 0.3, 0.5, 0.0]);
/// // Torques that press 5 N down (world -z) at the tool plate.
/// let tau = jacobian_world(&wam, &q).transpose() * Vector6::new(0.0, 0.0, -5.0, 0.0, 0.0, 0.0);
/// let est = estimate_force(&wam, &q, &tau).unwrap();
/// assert!((est.force.z + 5.0).abs() < 1e-9);
/// ```
pub fn estimate_force(
    model: &ArmModel,
    q: &Joints,
    tau_pid: &Joints,
) -> Result<ForceEstimate, ControlError> {
    let frames = link_frames(model, q);
    let p = frames[DOF - 1].p;
    estimate_wrench(&jacobian_from_frames(&frames, &p), tau_pid, &p)
}

/// Eq. 22 at a point rigidly attached to the tool plate, given in the tool-plate frame e
/// (for example the held part's contact feature). The torque is about that point.
pub fn estimate_force_at(
    model: &ArmModel,
    q: &Joints,
    tau_pid: &Joints,
    point_e: &Vector3<f64>,
) -> Result<ForceEstimate, ControlError> {
    estimate_force_from_frames(&link_frames(model, q), tau_pid, point_e)
}

/// [`estimate_force_at`] from the link frames `x_w1 .. x_w7` of the sensed configuration
/// ([`link_frames`]), for a caller that has them already.
pub fn estimate_force_from_frames(
    frames: &[Frame; DOF],
    tau_pid: &Joints,
    point_e: &Vector3<f64>,
) -> Result<ForceEstimate, ControlError> {
    let e = &frames[DOF - 1];
    let p = e.p + e.r * point_e;
    estimate_wrench(&jacobian_from_frames(frames, &p), tau_pid, &p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{fk_frame, jacobian_world, jacobian_world_at};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_q(m: &ArmModel, rng: &mut ChaCha8Rng) -> Joints {
        Joints::from_fn(|i, _| rng.random_range(m.joint_min[i]..m.joint_max[i]))
    }

    #[test]
    fn recovers_a_known_wrench_from_its_torques() {
        let m = ArmModel::wam();
        let mut rng = ChaCha8Rng::seed_from_u64(101);
        let mut checked = 0;
        for _ in 0..500 {
            let q = random_q(&m, &mut rng);
            let f = Vector6::from_fn(|_, _| rng.random_range(-20.0..20.0));
            let tau = jacobian_world(&m, &q).transpose() * f;
            match estimate_force(&m, &q, &tau) {
                Ok(est) => {
                    let scale = f.norm();
                    assert!((est.force - f.fixed_rows::<3>(0)).norm() < 1e-6 * scale);
                    assert!((est.torque - f.fixed_rows::<3>(3)).norm() < 1e-6 * scale);
                    assert!(est.residual < 1e-9 * scale);
                    checked += 1;
                }
                Err(ControlError::SingularJacobian { .. }) => {}
                Err(e) => panic!("{e}"),
            }
        }
        assert!(checked > 490, "{checked}");
    }

    #[test]
    fn a_force_at_an_offset_point_is_a_force_plus_its_moment_at_the_plate() {
        let m = ArmModel::wam();
        let q = Joints::from([0.3, 0.7, -0.4, 1.5, -0.6, 0.8, 0.2]);
        let off_e = Vector3::new(0.02, -0.03, 0.15);
        let e = fk_frame(&m, &q);
        let p = e.p + e.r * off_e;
        let f = Vector3::new(3.0, -4.0, 7.0);
        let mut w = Vector6::zeros();
        w.fixed_rows_mut::<3>(0).copy_from(&f);
        let tau = jacobian_world_at(&m, &q, &p).transpose() * w;
        let at_point = estimate_force_at(&m, &q, &tau, &off_e).unwrap();
        assert!((at_point.force - f).norm() < 1e-9);
        assert!(at_point.torque.norm() < 1e-9);
        assert!((at_point.point_w - p).norm() < 1e-15);
        let at_plate = estimate_force(&m, &q, &tau).unwrap();
        assert!((at_plate.force - f).norm() < 1e-9);
        // The same force seen from the plate origin carries the moment (p - o) x f.
        assert!((at_plate.torque - (p - e.p).cross(&f)).norm() < 1e-9);
    }

    #[test]
    fn residual_reports_torques_no_tool_wrench_explains() {
        let m = ArmModel::wam();
        let q = Joints::from([0.3, 0.7, -0.4, 1.5, -0.6, 0.8, 0.2]);
        let j = jacobian_world(&m, &q);
        // The null-space direction of J (7 joints, 6 task dimensions) is orthogonal to the
        // range of J^T: torques along it are pure residual.
        // The eigenvector of J^T J with the zero eigenvalue spans the null space.
        let eig = (j.transpose() * j).symmetric_eigen();
        let k = eig.eigenvalues.imin();
        let null = eig.eigenvectors.column(k).into_owned();
        assert!((j * null).norm() < 1e-10);
        let est = estimate_force(&m, &q, &(null * 2.0)).unwrap();
        assert!((est.residual - 2.0).abs() < 1e-9);
        assert!(est.force.norm() < 1e-8 && est.torque.norm() < 1e-8);
    }

    #[test]
    fn singular_jacobian_is_reported() {
        let m = ArmModel::wam();
        // Straight up: joints 1, 3, 5 and 7 share one axis, rank 4 < 6.
        let err = estimate_force(&m, &Joints::zeros(), &Joints::repeat(1.0)).unwrap_err();
        match err {
            ControlError::SingularJacobian { pivot_ratio, .. } => assert!(pivot_ratio < 1e-12),
            e => panic!("{e}"),
        }
        assert!(err.to_string().contains("singular"));
        let mut t = Joints::zeros();
        t[0] = f64::NAN;
        let q = Joints::from([0.3, 0.7, -0.4, 1.5, -0.6, 0.8, 0.2]);
        assert!(matches!(
            estimate_force(&m, &q, &t),
            Err(ControlError::NotFinite { .. })
        ));
    }
}
