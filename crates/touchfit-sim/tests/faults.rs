//! Injected faults of the world (issue 18, item 5): a fixed part that moves at a given time
//! moves in the physics (it starts to touch the held part) and in the truth; an encoder jump
//! shows in the readings only; a malformed fault is refused naming it.

mod common;

use common::{ik, peg, peg_support, reference_posture, run, tool_down};
use nalgebra::Vector3;
use touchfit::{control::JointController, math::Pose, robot::Robot};

use touchfit_sim::{ArmBody, FixedPart, Obstacle, PartShape, Scene, SceneFault, SimRobot};

/// The peg held tool down over a block whose top is 1 cm below the peg's end.
fn scene(faults: Vec<SceneFault>) -> Scene {
    let mut s = Scene::wam_free(reference_posture());
    let x_we = tool_down(Vector3::new(0.5, 0.0, 0.1));
    s.q0 = ik(&s.arm, &x_we, &reference_posture());
    s.held = Some(peg());
    let tip = peg_support(&x_we, &-Vector3::z());
    s.parts.push(FixedPart {
        name: "block".into(),
        shape: PartShape::Cuboid {
            half_extents: [0.05, 0.05, 0.05],
        },
        x_wb: Pose::translation(tip.x, tip.y, tip.z - 0.01 - 0.05),
    });
    s.faults = faults;
    s
}

fn touching(sim: &SimRobot) -> bool {
    sim.truth()
        .contacts
        .iter()
        .any(|c| c.arm == ArmBody::Held && c.obstacle == Obstacle::Part(0))
}

#[test]
fn a_part_that_moves_moves_in_the_physics_and_the_truth() {
    // At 0.2 s the block rises 2 cm, into the peg.
    let mut sim = SimRobot::new(&scene(vec![SceneFault::PartMoves {
        time: 0.2,
        part: 0,
        displacement_w: [0.0, 0.0, 0.02],
    }]))
    .unwrap();
    let mut controller = JointController::experiments(sim.model());
    let q0 = sim.state().q;
    let z0 = sim.truth().parts[0].1.translation.z;
    run(&mut sim, &mut controller, &[q0, q0], 1.0, 90, None);
    assert!(!touching(&sim), "touching before the move");
    assert!((sim.truth().parts[0].1.translation.z - z0).abs() < 1e-12);
    run(&mut sim, &mut controller, &[q0, q0], 1.0, 20, None);
    assert!(touching(&sim), "the moved block does not touch the peg");
    assert!((sim.truth().parts[0].1.translation.z - z0 - 0.02).abs() < 1e-12);
}

#[test]
fn an_encoder_jump_shows_in_the_readings_not_in_the_arm() {
    let mut sim = SimRobot::new(&scene(vec![SceneFault::EncoderJump {
        time: 0.1,
        joint: 2,
        offset_rad: 0.05,
    }]))
    .unwrap();
    let mut controller = JointController::experiments(sim.model());
    let q0 = sim.state().q;
    let off = |sim: &SimRobot| sim.state().q[1] - sim.truth().q[1];
    run(&mut sim, &mut controller, &[q0, q0], 1.0, 40, None);
    assert!(off(&sim).abs() < 1e-4, "{}", off(&sim));
    run(&mut sim, &mut controller, &[q0, q0], 1.0, 20, None);
    assert!((off(&sim) - 0.05).abs() < 1e-4, "{}", off(&sim));
}

#[test]
fn malformed_faults_are_refused_by_name() {
    for (fault, field) in [
        (
            SceneFault::EncoderJump {
                time: 0.1,
                joint: 0,
                offset_rad: 0.1,
            },
            "faults[0].joint",
        ),
        (
            SceneFault::EncoderJump {
                time: f64::NAN,
                joint: 1,
                offset_rad: 0.1,
            },
            "faults[0].time",
        ),
        (
            SceneFault::PartMoves {
                time: 0.1,
                part: 3,
                displacement_w: [0.0; 3],
            },
            "faults[0].part",
        ),
        (
            SceneFault::PartMoves {
                time: 0.1,
                part: 0,
                displacement_w: [0.0, f64::INFINITY, 0.0],
            },
            "faults[0].displacement_w[1]",
        ),
    ] {
        let e = SimRobot::new(&scene(vec![fault])).unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
}
