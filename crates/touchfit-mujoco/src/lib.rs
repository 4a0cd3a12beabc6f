//! touchfit-mujoco: MuJoCo 3.x as a second physics engine behind [`touchfit::robot::Robot`].
//!
//! The scene is the rapier backend's [`touchfit_sim::Scene`], written as MJCF by
//! [`mjcf::scene_mjcf`]: the same arm (DH frames, inertias, damping, armature), the same
//! collision shapes, the held part on the tool plate, B's convex pieces at their true pose and
//! the table. The sensors are the rapier backend's [`touchfit_sim::Encoders`] and joint stops
//! its [`touchfit_sim::stops::StopRecorder`], so both engines read out alike; ground truth
//! comes as the same [`touchfit_sim::SimTruth`].
//!
//! The MJCF generation is always built; the engine ([`MujocoRobot`]) needs the `engine`
//! feature and the MuJoCo library, fetched from PyPI by `scripts/setup-mujoco.sh`.
#![warn(missing_docs)]

mod error;
pub mod mjcf;
#[cfg(feature = "engine")]
mod robot;

pub use error::MujocoError;
#[cfg(feature = "engine")]
pub use robot::MujocoRobot;

/// MuJoCo as a [`touchfit_lab::Engine`]: `touchfit run|demo|sweep --engine mujoco`, or
/// `RunOptions { engine: EngineRef::new(Mujoco), .. }` in a library caller's code.
#[cfg(feature = "engine")]
#[derive(Debug, Clone, Copy, Default)]
pub struct Mujoco;

#[cfg(feature = "engine")]
impl touchfit_lab::Engine for Mujoco {
    fn name(&self) -> &'static str {
        "mujoco"
    }
    fn world(
        &self,
        scene: &touchfit_sim::Scene,
    ) -> Result<Box<dyn touchfit_sim::SimWorld>, touchfit_lab::LabError> {
        MujocoRobot::new(scene)
            .map(|r| Box::new(r) as Box<dyn touchfit_sim::SimWorld>)
            .map_err(|e| touchfit_lab::LabError::Engine {
                engine: "mujoco",
                message: e.to_string(),
            })
    }
}
