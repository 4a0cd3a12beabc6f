//! A pure-Rust test double of a torque-controlled arm: the arm model's own rigid-body
//! dynamics (RNEA and the mass matrix) integrated by semi-implicit Euler, with an optional
//! penalty "wall" touched by one tool point.
//!
//! **Only a test double.** It has no link geometry, no friction, no collisions other than
//! one point against one plane, and the same dynamics the gravity model uses (so gravity
//! compensation is perfect unless the plant is given another payload). It exists to test
//! the controller and the follower without the physics engine; the simulator crate is the
//! stand-in for the WAM.

use crate::dynamics::{forward_dynamics, ArmDynamics};
use crate::kinematics::{dh_chain_frames, jacobian_from_frames, Frame};
use crate::math::{Joints, DOF};
use crate::robot::{check_torques, Robot, RobotError, RobotState};
use nalgebra::Vector3;

/// A plane the tool point cannot pass without a spring-damper pushing back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PenaltyWall {
    /// A point on the plane (world, m).
    pub point_w: Vector3<f64>,
    /// Unit normal pointing out of the wall into free space (world).
    pub normal_w: Vector3<f64>,
    /// Normal stiffness (N/m).
    pub stiffness: f64,
    /// Normal damping (N s/m), acting only while in contact and only pushing.
    pub damping: f64,
    /// The tool point that touches, in the tool-plate frame (m).
    pub contact_point_e: Vector3<f64>,
}

/// The model-based test robot (see the module docs: a test double, not a simulator).
#[derive(Debug, Clone)]
pub struct ModelRobot {
    /// The plant's dynamics (may differ from the controller's gravity model).
    pub plant: ArmDynamics,
    /// Viscous joint damping (N m s/rad).
    pub joint_damping: Joints,
    /// Optional wall.
    pub wall: Option<PenaltyWall>,
    period: f64,
    substeps: usize,
    /// Periods applied so far; time = ticks * period (no float accumulation).
    ticks: u64,
    q: Joints,
    qd: Joints,
    contact_force: Vector3<f64>,
}

impl ModelRobot {
    /// A robot at rest at `q0` with `period` (s) split into `substeps` integration steps.
    #[must_use]
    pub fn new(plant: ArmDynamics, q0: Joints, period: f64, substeps: usize) -> ModelRobot {
        ModelRobot {
            plant,
            joint_damping: Joints::zeros(),
            wall: None,
            period,
            substeps: substeps.max(1),
            ticks: 0,
            q: q0,
            qd: Joints::zeros(),
            contact_force: Vector3::zeros(),
        }
    }

    fn time(&self) -> f64 {
        self.ticks as f64 * self.period
    }

    /// Ground truth for tests: the wall's force on the robot (world, N), averaged over the
    /// last period.
    #[must_use]
    pub fn contact_force(&self) -> Vector3<f64> {
        self.contact_force
    }

    /// The wall's force on the robot and the matching joint torques at (q, qd).
    fn wall_torques(&self, frames: &[Frame; DOF], qd: &Joints) -> (Vector3<f64>, Joints) {
        let Some(w) = &self.wall else {
            return (Vector3::zeros(), Joints::zeros());
        };
        let e = &frames[DOF - 1];
        let p = e.p + e.r * w.contact_point_e;
        let depth = -(p - w.point_w).dot(&w.normal_w);
        if depth <= 0.0 {
            return (Vector3::zeros(), Joints::zeros());
        }
        let j = jacobian_from_frames(frames, &p);
        let jp = j.fixed_rows::<3>(0);
        let v_n = (jp * qd).dot(&w.normal_w);
        let f_n = (w.stiffness * depth - w.damping * v_n).max(0.0);
        let f = w.normal_w * f_n;
        (f, jp.transpose() * f)
    }
}

impl Robot for ModelRobot {
    fn period(&self) -> f64 {
        self.period
    }

    fn state(&self) -> RobotState {
        RobotState {
            time: self.time(),
            q: self.q,
            qd: self.qd,
        }
    }

    fn apply_torques(&mut self, tau: &Joints) -> Result<RobotState, RobotError> {
        check_torques(tau)?;
        let h = self.period / self.substeps as f64;
        let mut f_sum = Vector3::zeros();
        for _ in 0..self.substeps {
            let frames = dh_chain_frames(&self.plant.dh, &self.q);
            let (f, tau_wall) = self.wall_torques(&frames, &self.qd);
            f_sum += f;
            let total = tau + tau_wall - self.joint_damping.component_mul(&self.qd);
            let qdd =
                forward_dynamics(&self.plant, &self.q, &self.qd, &total).ok_or_else(|| {
                    RobotError::Failure {
                        time: self.time(),
                        message: "mass matrix not positive definite".into(),
                    }
                })?;
            // Semi-implicit (symplectic) Euler: velocity first, then position with it.
            self.qd += qdd * h;
            self.q += self.qd * h;
            if self.q.iter().chain(self.qd.iter()).any(|v| !v.is_finite()) {
                return Err(RobotError::Failure {
                    time: self.time(),
                    message: "integration diverged".into(),
                });
            }
        }
        self.contact_force = f_sum / self.substeps as f64;
        self.ticks += 1;
        Ok(self.state())
    }
}
