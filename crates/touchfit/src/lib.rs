//! touchfit: robotic assembly under pose uncertainty by touch.
//!
//! A 7-DOF arm (the Barrett WAM) holds part A; part B is clamped where it is known only
//! roughly. touchfit plans the assembly as compliant moves in the task frame, converts them
//! to singularity-free joint trajectories, executes them with a torque-limited joint
//! controller and no force sensor, fits B's pose to where contact really happened by least
//! squares, updates its model and replans. It follows A. Sarić, *An approach to reducing
//! parameter uncertainty for robotic surface assembly tasks* (PhD dissertation, UNC
//! Charlotte, 2014); equations and figures are cited by their numbers there.
//!
//! Frames follow the monogram notation: `x_wb` is the pose of frame B in frame W, so
//! `x_wa = x_we * x_ea`. SI units and radians throughout.
//!
//! The modules follow the data flow: [`model`] (the arm) and [`math`] beneath
//! [`kinematics`] and [`geometry`], then [`dynamics`], [`path`], [`control`] and
//! [`estimate`], with [`task`] (task files, planning, the executor) on top; [`robot`] is the
//! trait a simulator or a real arm implements. [`prelude`] holds the few names most programs
//! need; everything else is imported from its module.
//!
//! # Example
//! ```
//! use touchfit::prelude::*;
//! let wam = ArmModel::wam();
//! let ik = WamIk::new(&wam).unwrap();
//! let q = Joints::from([0.1, 0.5, -0.2, 1.5, 0.3, 0.5, 0.0]);
//! let x_we = fk(&wam, &q);
//! let sol = closest_ik(&ik, &x_we, &q, SearchMethod::Exhaustive, &SearchOptions::default())
//!     .expect("the pose is reachable");
//! // The 0.01 rad grid over theta3 lands within half a step of q3 = -0.2.
//! assert!(sol.manhattan < 0.05);
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod control;
pub mod dynamics;
pub mod estimate;
pub mod geometry;
pub mod kinematics;
pub mod math;
pub mod model;
pub mod path;
pub mod robot;
pub mod task;

pub mod prelude;
