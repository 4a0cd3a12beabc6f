//! The one interface between the executor and an arm, simulated or real.
//!
//! The executor alone talks to a [`Robot`]: it reads the sensed state and applies joint
//! torques for one control period at a time. A physics simulator implements it (the
//! `touchfit-sim` crate); a hardware driver would implement the same trait. Nothing behind
//! this trait may expose ground truth: true poses and contact forces belong to a separate
//! evaluation interface of the simulator, used only for scoring.

use crate::math::Joints;

/// What the arm's sensors report at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotState {
    /// Time since the robot was started (s).
    pub time: f64,
    /// Sensed joint positions (rad): encoder readings, with whatever quantisation and noise
    /// the device has.
    pub q: Joints,
    /// Sensed joint velocities (rad/s).
    pub qd: Joints,
}

/// A failure of the arm or its driver.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobotError {
    /// A commanded torque was NaN or infinite; nothing was applied.
    #[error("commanded torque for joint {joint} is not finite ({value})")]
    BadTorque {
        /// Joint number, 1-based.
        joint: usize,
        /// The value.
        value: f64,
    },
    /// The device (or the simulation) failed; the message says how and when.
    #[error("robot failure at t = {time:.3} s: {message}")]
    Failure {
        /// Time of the failure (s).
        time: f64,
        /// What happened.
        message: String,
    },
}

/// A torque-controlled 7-DOF arm driven one control period at a time.
pub trait Robot {
    /// The control period (s); 0.002 for the WAM's 500 Hz loop.
    fn period(&self) -> f64;

    /// The sensed state now.
    fn state(&self) -> RobotState;

    /// Applies joint torques `tau` (N m, joint 1 first) for one control period and returns
    /// the sensed state at its end.
    fn apply_torques(&mut self, tau: &Joints) -> Result<RobotState, RobotError>;
}

/// Checks a torque command for NaN or infinity, naming the joint; implementors of
/// [`Robot`] call it before applying anything.
pub fn check_torques(tau: &Joints) -> Result<(), RobotError> {
    match tau.iter().position(|t| !t.is_finite()) {
        Some(i) => Err(RobotError::BadTorque {
            joint: i + 1,
            value: tau[i],
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_torques_name_the_joint() {
        let mut t = Joints::zeros();
        assert!(check_torques(&t).is_ok());
        t[3] = f64::NAN;
        assert!(check_torques(&t)
            .unwrap_err()
            .to_string()
            .contains("joint 4"));
    }
}
