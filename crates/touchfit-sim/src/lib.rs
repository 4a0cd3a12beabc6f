//! touchfit-sim: a physics stand-in for the Barrett WAM and the parts it assembles.
//!
//! The arm is a reduced-coordinate multibody (rapier3d-f64) built from the
//! [`touchfit::model::ArmModel`]: DH frames (Eq. 14), link masses, centres of mass and inertias,
//! the model's joint damping. It is driven by explicit joint torques each 2 ms control tick
//! and reports encoder readings through [`touchfit::robot::Robot`], exactly what the executor would
//! get from the real arm. Its back-drivability is real rigid-body dynamics: a saturated PID
//! (Eqs. 17-19) pushing a held part into a face yields, and the part slides.
//!
//! Ground truth (true poses, contact points and forces) is kept apart in [`SimTruth`], from
//! [`SimRobot::truth`], for scoring only.
//!
//! # Example
//! ```
//! use touchfit::{math::Joints, robot::Robot};
//! use touchfit_sim::{Scene, SimRobot};
//! let q0 = Joints::from([0.0, 0.6, 0.0, 1.8, 0.0, 0.7, 0.0]);
//! let mut sim = SimRobot::new(&Scene::wam_free(q0)).unwrap();
//! assert_eq!(sim.period(), 0.002);
//! let s = sim.apply_torques(&Joints::zeros()).unwrap();
//! // Unsupported, the arm starts to fall.
//! assert!(sim.truth().qd.norm() > 0.0 && s.time == 0.002);
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod build;
mod collider;
mod convert;
pub mod encoders;
mod error;
pub mod groove;
pub mod plant;
mod robot;
mod scene;
pub mod stops;
mod truth;
mod world;

pub use encoders::Encoders;
pub use error::SimError;
pub use groove::{GrooveDispatcher, GrooveSurface, GROOVE_BAND};
pub use plant::{JointStopHit, PlantDraw, PlantError, PlantProfile, PlantRanges};
pub use robot::SimRobot;
pub use scene::{
    default_armature, FixedPart, FreeSpaceDynamics, HeldPart, LinkShapes, PartShape,
    PhysicsSettings, Scene, SceneFault, SensorModel, Table, FREE_SPACE_MARGIN,
};
pub use truth::{ArmBody, ContactTruth, Obstacle, SimTruth};
pub use world::{ReleasedBody, SimWorld, WorldError};
