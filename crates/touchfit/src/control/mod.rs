//! Control without a force sensor (dissertation 2.3.2-2.3.4, 3.3): the gravity model from
//! the link inertias (recursive Newton-Euler), the saturated joint PID of Eq. 17, Cartesian
//! impedance control (Eq. 21), the end-effector force estimate (Eq. 22), stop criteria for
//! guarded and compliant moves (Eq. 32), the orientation hold of 3.3 (Eq. 107), and a joint
//! trajectory follower that runs the loop against any [`crate::Robot`].
//!
//! No physics here: the simulator lives in its own crate and implements [`crate::Robot`].

mod dynamics;
mod pid;

pub use dynamics::{
    gravity_torques, inverse_dynamics, ArmDynamics, JointMatrix, Payload, STANDARD_GRAVITY,
};
pub use pid::{saturate, JointController, JointPid, PidGains, TorqueCommand};
