//! Same seed, same log, bit for bit (issue 8); a different seed changes the noisy readings;
//! a forked world goes on as the original.

mod common;

use common::*;
use nalgebra::Vector3;
use touchfit::{control::JointController, math::Pose};
use touchfit_sim::{FixedPart, PartShape, Scene, SimRobot};

fn log_bits(seed: u64) -> Vec<u64> {
    let model = touchfit::model::ArmModel::wam();
    let face = -0.25;
    let a = Vector3::new(0.4, -0.02, face + 0.002 + PEG_LENGTH);
    let b = Vector3::new(0.4, 0.02, face - 0.01 + PEG_LENGTH);
    let q0 = ik(&model, &tool_down(a), &reference_posture());
    let knots = line_knots(&model, a, b, 0.001, &q0);
    let mut scene = Scene::wam_free(q0);
    scene.held = Some(peg());
    scene.sensor.position_noise = 1e-4;
    scene.sensor.velocity_noise = 1e-3;
    scene.sensor.seed = seed;
    scene.physics.substeps = 2;
    scene.parts.push(FixedPart {
        name: "block".into(),
        shape: PartShape::Cuboid {
            half_extents: [0.1, 0.15, 0.05],
        },
        x_wb: Pose::translation(0.4, 0.0, face - 0.05),
    });
    let mut sim = SimRobot::new(&scene).unwrap();
    let mut ctl = JointController::experiments(&model);
    let log = run(&mut sim, &mut ctl, &knots, 0.3, 200, None);
    assert!(
        log.iter().any(|t| !t.truth.contacts.is_empty()),
        "no contact in the run"
    );
    log.iter()
        .flat_map(|t| {
            t.q.iter()
                .chain(t.tau.iter())
                .chain(t.truth.x_we.translation.vector.iter())
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn same_seed_same_log_bit_for_bit() {
    let a = log_bits(7);
    let b = log_bits(7);
    assert_eq!(a, b);
    let c = log_bits(8);
    assert_ne!(a, c, "the seed does not reach the sensor noise");
}

#[test]
fn a_forked_world_goes_on_exactly_as_the_original() {
    acceptance::a_forked_world_goes_on_exactly_as_the_original(|s| {
        Box::new(SimRobot::new(s).unwrap())
    });
}
