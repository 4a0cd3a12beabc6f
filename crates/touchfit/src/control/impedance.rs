//! Cartesian impedance control (Eq. 21 and its footnote): a spring and damper at the tool
//! plate, position and orientation apart, mapped to joint torques through the Jacobian
//! transpose, plus the gravity model.
//!
//! ```text
//! tau = G_hat(q) - J_p^T (K_p (p - p_d) + D_p (v - v_d)) - J_phi^T (K_phi phi + D_phi (w - w_d))
//! ```
//!
//! with `phi` the rotation vector of `R R_d^T` (world frame; the rotation that takes the
//! desired orientation to the sensed one, "a rotation vector scaled by the correction
//! angle"), `v`, `w` the tool plate's linear and angular velocity `J qd`. Eq. 21 damps the
//! measured velocity; a desired twist may be given (zero reproduces Eq. 21).

use crate::control::pid::{saturate, TorqueCommand};
use crate::dynamics::{gravity_torques, ArmDynamics};
use crate::kinematics::{jacobian_from_frames, link_frames};
use crate::math::{Joints, Pose, DOF};
use crate::model::ArmModel;
use nalgebra::{Matrix3, Rotation3, Vector3};

/// The orientation error of Eq. 21's footnote: the rotation vector (axis times angle, rad,
/// world frame) of `r * r_d^T`, the rotation taking the desired orientation `r_d` to `r`.
/// Its angle is in [0, pi].
#[must_use]
pub fn orientation_error(r: &Matrix3<f64>, r_d: &Matrix3<f64>) -> Vector3<f64> {
    let m = r * r_d.transpose();
    // Re-orthonormalise: sensed rotations carry rounding.
    Rotation3::from_matrix(&m).scaled_axis()
}

/// Diagonal gains of the Cartesian impedance (world axes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpedanceGains {
    /// Translational stiffness `K_Sp` (N/m).
    pub position_stiffness: Vector3<f64>,
    /// Translational damping `K_Dp` (N s/m).
    pub position_damping: Vector3<f64>,
    /// Rotational stiffness `K_Sphi` (N m/rad).
    pub orientation_stiffness: Vector3<f64>,
    /// Rotational damping `K_Dphi` (N m s/rad).
    pub orientation_damping: Vector3<f64>,
}

impl Default for ImpedanceGains {
    /// A moderate tool-plate impedance: 1500 N/m and 30 N s/m in translation, 20 N m/rad
    /// and 0.5 N m s/rad in rotation. Our choice, not the dissertation's (it gives no
    /// figures): 1 cm of error asks 15 N, of the order of the contact forces the
    /// experiments' torque limits allow, and the rotational figures keep the wrist (whose
    /// joints saturate at 1-2 N m in the experiments) in its linear range for errors up to
    /// a few degrees.
    fn default() -> Self {
        ImpedanceGains {
            position_stiffness: Vector3::repeat(1500.0),
            position_damping: Vector3::repeat(30.0),
            orientation_stiffness: Vector3::repeat(20.0),
            orientation_damping: Vector3::repeat(0.5),
        }
    }
}

/// A Cartesian impedance controller (Eq. 21). Stateless apart from its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CartesianImpedance {
    /// Stiffness and damping, position and orientation apart.
    pub gains: ImpedanceGains,
    /// Optional per-joint saturation of the impedance torques (the gravity model is added
    /// outside it, as in Eq. 17).
    pub torque_limits: Option<Joints>,
    /// The gravity model; `None` switches compensation off.
    pub gravity_model: Option<ArmDynamics>,
}

impl CartesianImpedance {
    /// Default gains, no saturation, gravity model from the arm model.
    #[must_use]
    pub fn new(model: &ArmModel) -> CartesianImpedance {
        CartesianImpedance {
            gains: ImpedanceGains::default(),
            torque_limits: None,
            gravity_model: Some(ArmDynamics::new(model)),
        }
    }

    /// The joint torques of Eq. 21 at sensed (q, qd) towards the desired tool-plate pose
    /// `x_d` moving with desired twist (`v_d`, `w_d`) (world frame; zero for Eq. 21 as
    /// printed). `pid` in the result is the impedance part (saturated if a limit is set).
    #[must_use]
    pub fn torques(
        &self,
        model: &ArmModel,
        q: &Joints,
        qd: &Joints,
        x_d: &Pose,
        v_d: &Vector3<f64>,
        w_d: &Vector3<f64>,
    ) -> TorqueCommand {
        let frames = link_frames(model, q);
        let e = &frames[DOF - 1];
        let j = jacobian_from_frames(&frames, &e.p);
        let twist = j * qd;
        let v = twist.fixed_rows::<3>(0).into_owned();
        let w = twist.fixed_rows::<3>(3).into_owned();
        let g = &self.gains;
        let r_d = x_d.rotation.to_rotation_matrix().into_inner();
        let f = g
            .position_stiffness
            .component_mul(&(e.p - x_d.translation.vector))
            + g.position_damping.component_mul(&(v - v_d));
        let m = g
            .orientation_stiffness
            .component_mul(&orientation_error(&e.r, &r_d))
            + g.orientation_damping.component_mul(&(w - w_d));
        let jp = j.fixed_rows::<3>(0);
        let jw = j.fixed_rows::<3>(3);
        let raw = -(jp.transpose() * f) - jw.transpose() * m;
        let pid = match &self.torque_limits {
            Some(l) => saturate(&raw, l),
            None => raw,
        };
        let gravity = self
            .gravity_model
            .as_ref()
            .map_or_else(Joints::zeros, |d| gravity_torques(d, q));
        TorqueCommand {
            total: gravity + pid,
            pid,
            gravity,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::force::estimate_force;
    use crate::kinematics::fk_frame;
    use crate::math::rotation_about_axis;
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_q(m: &ArmModel, rng: &mut ChaCha8Rng) -> Joints {
        Joints::from_fn(|i, _| rng.random_range(m.joint_min[i]..m.joint_max[i]))
    }

    fn pose_of(r: &Matrix3<f64>, p: &Vector3<f64>) -> Pose {
        Isometry3::from_parts(Translation3::from(*p), UnitQuaternion::from_matrix(r))
    }

    #[test]
    fn orientation_error_is_axis_times_angle() {
        let r_d = rotation_about_axis(&Vector3::new(0.2, -1.0, 0.4), 0.9).into_inner();
        let axis = Vector3::new(1.0, 2.0, -0.5).normalize();
        let r = rotation_about_axis(&axis, 0.3).into_inner() * r_d;
        let e = orientation_error(&r, &r_d);
        assert!((e - axis * 0.3).norm() < 1e-12);
        assert!(orientation_error(&r_d, &r_d).norm() < 1e-12);
    }

    #[test]
    fn impedance_torques_are_minus_the_gradient_of_the_spring_energy() {
        // Isotropic rotational stiffness k: U = 0.5 (p - p_d)^T K (p - p_d) + 0.5 k theta^2,
        // and tau = -dU/dq exactly (d theta = phi_hat . w dt). Checked by central
        // differences of U over q, at rest and without gravity.
        let m = ArmModel::wam();
        let mut rng = ChaCha8Rng::seed_from_u64(111);
        let mut c = CartesianImpedance::new(&m);
        c.gravity_model = None;
        c.gains.position_stiffness = Vector3::new(1000.0, 2000.0, 1500.0);
        c.gains.orientation_stiffness = Vector3::repeat(30.0);
        let z3 = Vector3::zeros();
        for _ in 0..50 {
            let q = random_q(&m, &mut rng);
            let q_d = q + Joints::from_fn(|_, _| rng.random_range(-0.1..0.1));
            let f_d = fk_frame(&m, &q_d);
            let x_d = pose_of(&f_d.r, &f_d.p);
            let energy = |q: &Joints| {
                let f = fk_frame(&m, q);
                let dp = f.p - f_d.p;
                let th = orientation_error(&f.r, &f_d.r).norm();
                0.5 * dp.dot(&c.gains.position_stiffness.component_mul(&dp)) + 0.5 * 30.0 * th * th
            };
            let tau = c.torques(&m, &q, &Joints::zeros(), &x_d, &z3, &z3);
            let h = 1e-6;
            for i in 0..DOF {
                let mut qp = q;
                qp[i] += h;
                let mut qm = q;
                qm[i] -= h;
                let grad = (energy(&qp) - energy(&qm)) / (2.0 * h);
                assert!(
                    (tau.total[i] + grad).abs() < 1e-5,
                    "{i}: {} vs {}",
                    tau.total[i],
                    -grad
                );
            }
        }
    }

    #[test]
    fn a_displaced_tool_feels_minus_k_delta_and_eq_22_reads_it_back() {
        let m = ArmModel::wam();
        let mut c = CartesianImpedance::new(&m);
        c.gravity_model = None;
        let q = Joints::from([0.3, 0.7, -0.4, 1.5, -0.6, 0.8, 0.2]);
        let f = fk_frame(&m, &q);
        // The target is 1 cm away along +x: the tool is pulled towards it with 15 N.
        let x_d = pose_of(&f.r, &(f.p + Vector3::new(0.01, 0.0, 0.0)));
        let z3 = Vector3::zeros();
        let cmd = c.torques(&m, &q, &Joints::zeros(), &x_d, &z3, &z3);
        let est = estimate_force(&m, &q, &cmd.pid).unwrap();
        assert!(
            (est.force - Vector3::new(15.0, 0.0, 0.0)).norm() < 1e-9,
            "{:?}",
            est.force
        );
        assert!(est.torque.norm() < 1e-9);
        // Damping opposes the tool's velocity.
        let qd = Joints::from([0.0, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let x_here = pose_of(&f.r, &f.p);
        let cmd = c.torques(&m, &q, &qd, &x_here, &z3, &z3);
        assert!(qd.dot(&cmd.pid) < 0.0);
        // Saturation applies per joint, gravity outside it.
        c.torque_limits = Some(Joints::repeat(0.05));
        c.gravity_model = Some(ArmDynamics::new(&m));
        let cmd = c.torques(&m, &q, &Joints::zeros(), &x_d, &z3, &z3);
        assert!(cmd.pid.iter().all(|t| t.abs() <= 0.05));
        assert!((cmd.total - cmd.pid - gravity_torques(&ArmDynamics::new(&m), &q)).norm() < 1e-12);
    }
}
