//! Compliant slide (issue 8): a move planned to penetrate a face by 1 cm slides along it,
//! keeping contact over 8 cm; the contact point computed from the *sensed* joints (FK, then
//! x_ea and the held part's geometry) lies on the true face within 0.5 mm throughout.

mod common;

use common::acceptance;
use touchfit_sim::{Scene, SimRobot, SimWorld};

fn rapier(scene: &Scene) -> Box<dyn SimWorld> {
    Box::new(SimRobot::new(scene).unwrap())
}

#[test]
fn slides_along_a_face_with_the_sensed_contact_point_on_it() {
    acceptance::slides_along_a_face_with_the_sensed_contact_point_on_it(rapier);
}

#[test]
fn slides_along_a_face_keeping_contact() {
    acceptance::slides_along_a_face_keeping_contact(rapier);
}
