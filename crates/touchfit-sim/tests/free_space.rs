//! Free space (issue 8): with the model's gravity compensation and the libbarrett gains, a
//! joint trajectory is tracked to within 1 mm at the tool plate; with the compensation off
//! the arm sags, which proves the simulated gravity is real.

mod common;

use common::*;
use nalgebra::Vector3;
use touchfit::{control::JointController, kinematics::fk};
use touchfit_sim::{Scene, SimRobot};

fn setup() -> (Scene, Vec<touchfit::math::Joints>) {
    let model = touchfit::model::ArmModel::wam();
    // Lateral, with a rise: q6 stays near 0.5 rad, away from the wrist singularity.
    let a = Vector3::new(0.4, -0.08, -0.15);
    let b = Vector3::new(0.4, 0.08, -0.12);
    let q0 = ik(&model, &tool_down(a), &reference_posture());
    let knots = line_knots(&model, a, b, 0.002, &q0);
    let mut scene = Scene::wam_free(q0);
    scene.held = Some(peg());
    (scene, knots)
}

#[test]
fn tracks_a_trajectory_within_a_millimetre() {
    let (scene, knots) = setup();
    let model = scene.arm.clone();
    let mut sim = SimRobot::new(&scene).unwrap();
    let mut ctl = JointController::libbarrett(&model);
    // 15 cm in 1.5 s (10 cm/s), then 0.2 s of hold.
    let log = run(&mut sim, &mut ctl, &knots, 1.5, 850, None);
    let mut worst: f64 = 0.0;
    for t in &log {
        let (q_des, _) = sample(&knots, 1.5, t.truth.time);
        let e = (fk(&model, &q_des).translation.vector - t.truth.x_we.translation.vector).norm();
        worst = worst.max(e);
    }
    println!(
        "free-space tracking: worst tool-plate error {:.3} mm",
        worst * 1e3
    );
    assert!(worst < 1e-3, "worst tracking error {worst} m");
    assert!(
        log.iter().all(|t| t.truth.contacts.is_empty()),
        "free space touched something"
    );
}

#[test]
fn without_gravity_compensation_the_arm_sags() {
    let (scene, knots) = setup();
    let model = scene.arm.clone();
    let mut with = SimRobot::new(&scene).unwrap();
    let mut without = SimRobot::new(&scene).unwrap();
    let mut ctl_with = JointController::libbarrett(&model);
    let mut ctl_without = JointController::libbarrett(&model);
    ctl_without.gravity_model = None;
    // Hold the start for 0.5 s.
    let hold = &knots[..1];
    let a = run(&mut with, &mut ctl_with, hold, 0.0, 250, None);
    let b = run(&mut without, &mut ctl_without, hold, 0.0, 250, None);
    let z0 = fk(&model, &knots[0]).translation.z;
    let sag_with = z0 - a.last().unwrap().truth.x_we.translation.z;
    let sag_without = z0 - b.last().unwrap().truth.x_we.translation.z;
    println!(
        "sag after 0.5 s: {:.3} mm compensated, {:.3} mm uncompensated",
        sag_with * 1e3,
        sag_without * 1e3
    );
    assert!(sag_with.abs() < 2e-4, "compensated arm moved {sag_with} m");
    assert!(
        sag_without > 2e-3,
        "uncompensated arm sagged only {sag_without} m"
    );
}
