//! The rapier backend's acceptance checks, the same code, on MuJoCo: free-space tracking
//! within 1 mm, the sag without gravity compensation, the guarded stop by Eq. 32, the pressing
//! force bounded by the saturated torques and estimated by Eq. 22 within 20 %, the 8 cm
//! compliant slide with the sensed contact point (and the peg) within 0.5 mm of the true face,
//! and a forked world going on as the original. rapier's stricter slide (a contact on every
//! tick, the scene's friction ratio) MuJoCo does not pass: see the test. The checks are
//! touchfit-sim's (tests/common/acceptance.rs), given MuJoCo's world instead of rapier's.
//! Needs `--features engine` (and scripts/setup-mujoco.sh).
#![cfg(feature = "engine")]

#[path = "../../touchfit-sim/tests/common/mod.rs"]
mod common;

use common::acceptance;
use touchfit_mujoco::MujocoRobot;
use touchfit_sim::{Scene, SimWorld};

fn mujoco(scene: &Scene) -> Box<dyn SimWorld> {
    Box::new(MujocoRobot::new(scene).unwrap())
}

#[test]
fn tracks_a_trajectory_within_a_millimetre() {
    acceptance::tracks_a_trajectory_within_a_millimetre(mujoco);
}

#[test]
fn without_gravity_compensation_the_arm_sags() {
    acceptance::without_gravity_compensation_the_arm_sags(mujoco);
}

#[test]
fn guarded_move_stops_on_contact() {
    acceptance::guarded_move_stops_on_contact(mujoco);
}

#[test]
fn a_forked_world_goes_on_exactly_as_the_original() {
    acceptance::a_forked_world_goes_on_exactly_as_the_original(mujoco);
}

#[test]
fn pressing_force_is_bounded_and_estimated() {
    acceptance::pressing_force_is_bounded_and_estimated(mujoco);
}

#[test]
fn slides_along_a_face_with_the_sensed_contact_point_on_it() {
    acceptance::slides_along_a_face_with_the_sensed_contact_point_on_it(mujoco);
}

// The stricter slide fails on MuJoCo (measured): the sensed contact point stays within 0.03 mm of the face, but
// the peg's rim hops along the face, its contact reported in only part of the ticks (the
// longest unbroken stretch covers 1.2 mm of the 8 cm slide; rapier keeps it over all of it),
// and the friction ratio over the ticks that slide is 0.26 against the scene's 0.3 (0.21 on
// MuJoCo's pyramidal cone). The hop goes with friction (none without it) and survives 0.2 ms
// physics steps and a PID without derivative gains: docs/engines.md. Run it with `--ignored`.
#[test]
#[ignore = "MuJoCo's rim contact in the slide is intermittent (docs/engines.md)"]
fn slides_along_a_face_keeping_contact() {
    acceptance::slides_along_a_face_keeping_contact(mujoco);
}
