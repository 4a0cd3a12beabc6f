//! Free space (issue 8): with the model's gravity compensation and the libbarrett gains, a
//! joint trajectory is tracked to within 1 mm at the tool plate; with the compensation off
//! the arm sags, which proves the simulated gravity is real.

mod common;

use common::acceptance;
use touchfit_sim::{Scene, SimRobot, SimWorld};

fn rapier(scene: &Scene) -> Box<dyn SimWorld> {
    Box::new(SimRobot::new(scene).unwrap())
}

#[test]
fn tracks_a_trajectory_within_a_millimetre() {
    acceptance::tracks_a_trajectory_within_a_millimetre(rapier);
}

#[test]
fn without_gravity_compensation_the_arm_sags() {
    acceptance::without_gravity_compensation_the_arm_sags(rapier);
}
