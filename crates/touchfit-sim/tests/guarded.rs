//! Back-drivability (issue 8): a guarded move into a fixed block stops on contact by the
//! Eq. 32 criterion; pressing on the block, the simulator's contact force stays below what
//! the saturated joint torques can hold through J^T, and the Eq. 22 estimate from the
//! commanded PID torques agrees with it within 20 %.

mod common;

use common::acceptance;
use touchfit_sim::{Scene, SimRobot, SimWorld};

fn rapier(scene: &Scene) -> Box<dyn SimWorld> {
    Box::new(SimRobot::new(scene).unwrap())
}

#[test]
fn guarded_move_stops_on_contact() {
    acceptance::guarded_move_stops_on_contact(rapier);
}

#[test]
fn pressing_force_is_bounded_and_estimated() {
    acceptance::pressing_force_is_bounded_and_estimated(rapier);
}
