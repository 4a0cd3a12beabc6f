//! Control without a force sensor (dissertation 2.3.2-2.3.4, 3.3): the saturated joint PID
//! of Eq. 17 with the gravity model (an [`crate::dynamics::ArmDynamics`], the dynamics module's
//! recursive Newton-Euler), Cartesian impedance control (Eq. 21), the end-effector force estimate (Eq. 22), stop criteria for
//! guarded and compliant moves (Eq. 32), the orientation hold of 3.3 (Eq. 107), and a joint
//! trajectory follower that runs the loop against any [`crate::robot::Robot`].
//!
//! No physics here: the simulator lives in its own crate and implements [`crate::robot::Robot`].

mod follower;
mod force;
mod impedance;
mod model_robot;
mod orientation;
mod pid;
mod reference;
mod stop;

use crate::robot::RobotError;

// Transitional: task/executor.rs (being split on another branch) still imports these two
// from here; once it imports them from `crate::dynamics`, delete this line.

pub use follower::{
    FollowOptions, FollowReport, NoWatch, Phase, TickRecord, TickWatch, TrajectoryFollower,
};
pub use force::{
    estimate_force, estimate_force_at, estimate_force_from_frames, estimate_wrench, ForceEstimate,
    SINGULAR_PIVOT_RATIO,
};
pub use impedance::{orientation_error, CartesianImpedance, ImpedanceGains};
pub use model_robot::{ModelRobot, PenaltyWall};
pub use orientation::{orientation_hold_target, OrientationHoldTarget};
pub use pid::{
    saturate, zoh_pd_spectral_radius, JointController, JointPid, PidGains, TorqueCommand,
};
pub use reference::{JointReference, SampledTrajectory};
pub use stop::{
    hold_target, position_error, StallCheck, StopCriteria, StopReason, Travel, TravelWindow,
};

/// Errors of the control layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// The Jacobian is (numerically) singular: Eq. 22 has no unique wrench.
    #[error(
        "the tool Jacobian is singular (QR pivot ratio {pivot_ratio:.2e} < {tolerance:.0e}): \
         no unique force estimate"
    )]
    SingularJacobian {
        /// Smallest over largest |R_ii| of the QR of J^T.
        pivot_ratio: f64,
        /// The threshold.
        tolerance: f64,
    },
    /// A NaN or infinite number where a finite one is needed.
    #[error("{what} is not finite")]
    NotFinite {
        /// What it was.
        what: &'static str,
    },
    /// A sampled trajectory is malformed.
    #[error("bad trajectory sample {index}: {reason}")]
    BadTrajectory {
        /// Index of the offending sample (0-based).
        index: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// The robot reported a non-finite state.
    #[error("robot state at t = {time:.3} s has a non-finite joint {joint} reading")]
    BadState {
        /// Time of the reading (s).
        time: f64,
        /// Joint number, 1-based.
        joint: usize,
    },
    /// The controller computed a non-finite torque (a NaN or infinite gravity or PID term):
    /// it is never sent to the robot.
    #[error("commanded torque of joint {joint} at t = {time:.3} s is not finite ({value})")]
    BadTorque {
        /// Time of the tick (s).
        time: f64,
        /// Joint number, 1-based.
        joint: usize,
        /// The torque (N m).
        value: f64,
    },
    /// The robot failed.
    #[error(transparent)]
    Robot(#[from] RobotError),
}

impl ControlError {
    /// Whether the error is a NaN or an infinity in the run's numbers (a commanded torque,
    /// a joint reading, the robot's time), as opposed to a singular Jacobian, a malformed
    /// trajectory or a failing robot.
    #[must_use]
    pub fn is_non_finite(&self) -> bool {
        matches!(
            self,
            ControlError::NotFinite { .. }
                | ControlError::BadState { .. }
                | ControlError::BadTorque { .. }
        )
    }
}
