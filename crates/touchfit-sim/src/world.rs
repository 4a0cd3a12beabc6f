//! What the lab needs of a simulated world beyond the executor's [`Robot`]: the truth for
//! scoring, the plant's draw, the joint stops' record and the release of A for the physical
//! seat test. The rapier backend ([`SimRobot`]) implements it here; a second engine (the
//! touchfit-mujoco crate) implements it the same way, so a scored run does not depend on
//! which engine stands in for the world.

use crate::build::released_mass;
use crate::error::SimError;
use crate::plant::{JointStopHit, PlantDraw};
use crate::scene::Scene;
use crate::truth::SimTruth;
use crate::SimRobot;
use nalgebra::{Matrix3, Vector3};
use touchfit::robot::Robot;

/// An engine's error, as text the run's report can carry.
pub type WorldError = Box<dyn std::error::Error + Send + Sync>;

/// A simulated world: the [`Robot`] the executor drives plus the truth only the lab sees.
pub trait SimWorld: Robot {
    /// The engine's name for reports (`rapier`, `mujoco`).
    fn engine(&self) -> &'static str;
    /// Ground truth now (**scoring and tests only**).
    fn truth(&self) -> SimTruth;
    /// The plant's draw (`None` for the ideal plant). Truth: for scoring and reports.
    fn plant(&self) -> Option<&PlantDraw>;
    /// Every arrival of a joint at one of its stops so far (empty without stops).
    fn joint_stop_hits(&self) -> &[JointStopHit];
    /// Lets go of the held part: from now on it is a free rigid body with its own mass and
    /// inertia ([`ReleasedBody`]), moving on with the velocity the tool plate gave it.
    fn release_held(&mut self) -> Result<(), WorldError>;
    /// The released part's linear velocity at its centre of mass (m/s) and its angular
    /// velocity (rad/s), in the world; `None` before a release.
    fn released_velocity(&self) -> Option<(Vector3<f64>, Vector3<f64>)>;
    /// An independent copy of the world as it stands, which stepped with the same torques
    /// goes on bit for bit as this one would. A sweep's trial uses it to run its second run
    /// (without estimation) on from the point where it parts from the first, instead of
    /// simulating their common beginning twice (`touchfit_lab::run_pair`).
    fn fork(&self) -> Box<dyn SimWorld>;
}

impl SimWorld for SimRobot {
    fn engine(&self) -> &'static str {
        "rapier"
    }
    fn truth(&self) -> SimTruth {
        SimRobot::truth(self)
    }
    fn plant(&self) -> Option<&PlantDraw> {
        SimRobot::plant(self)
    }
    fn joint_stop_hits(&self) -> &[JointStopHit] {
        SimRobot::joint_stop_hits(self)
    }
    fn release_held(&mut self) -> Result<(), WorldError> {
        SimRobot::release_held(self).map_err(Into::into)
    }
    fn released_velocity(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        SimRobot::released_velocity(self)
    }
    fn fork(&self) -> Box<dyn SimWorld> {
        Box::new(SimRobot::fork(self))
    }
}

/// The held part as a free body after its release, in A's frame: what every engine gives
/// the released part, so that they agree on it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReleasedBody {
    /// Mass (kg): the physical (under a plant, the drawn) mass of the part.
    pub mass: f64,
    /// Centre of mass in A's frame (m): the shape's centroid plus a plant's offset.
    pub com_a: Vector3<f64>,
    /// Inertia about the centre of mass in A's axes (kg m²): the shape's at uniform density,
    /// scaled to the mass.
    pub inertia_a: Matrix3<f64>,
}

impl ReleasedBody {
    /// The released body of `scene`'s held part (under a plant draw, the physical part):
    /// `None` without a held part; an error for a shape the simulator refuses or a mass that
    /// is not positive (a free body needs one).
    pub fn of(scene: &Scene) -> Result<Option<ReleasedBody>, SimError> {
        released_mass(&scene.physical())
    }
}
