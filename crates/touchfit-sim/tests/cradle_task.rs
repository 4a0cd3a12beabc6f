//! The cradle of `tasks/cradle.toml` in the simulator, built the way `touchfit run` builds
//! it (a compound of the task's convex pieces, B's y axis up as in Eq. 65): a peg pressed
//! into the groove rests on the groove's surface and feels its force, and a peg pushed
//! end first into the side face well below B's top (the floor piece's face, where the
//! cylinder's rim touches in `touch_side`) stops at the face.
//!
//! Regression: the pieces were built with the block's bottom at y = 0 instead of its top,
//! so the simulated B stood a block height above where the task (and the planner) put it
//! and the guarded move never touched it.

mod common;

use common::*;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use std::path::Path;
use touchfit::{control::JointController, math::Pose, task::Task};
use touchfit_sim::{FixedPart, HeldPart, PartShape, Scene, SimRobot};

/// World z of B's top face (its origin), as in the ball-in-groove check.
const TOP: f64 = -0.24;

fn task() -> Task {
    Task::from_file(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml")).unwrap()
}

/// B at (x, 0, top) with the Eq. 65 orientation (x across = world x, y up = world z, the
/// groove along world -y), as one compound of the task's pieces (the shape `scene_for` gives).
fn cradle(task: &Task, x: f64, top: f64) -> FixedPart {
    let r = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0);
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    FixedPart {
        name: task.fixed.name.clone(),
        shape: PartShape::Compound {
            pieces: task
                .fixed
                .pieces
                .iter()
                .map(|p| {
                    (
                        Pose::identity(),
                        PartShape::ConvexHull {
                            points: p.vertices().iter().map(|v| [v.x, v.y, v.z]).collect(),
                        },
                    )
                })
                .collect(),
        },
        x_wb: Pose::from_parts(Vector3::new(x, 0.0, top).into(), rot),
    }
}

/// Runs the tool (pointing down) along the straight line a -> b in `duration` and holds;
/// returns the last tick.
fn push_down(
    part: FixedPart,
    a: Vector3<f64>,
    b: Vector3<f64>,
    duration: f64,
    ticks: usize,
) -> Tick {
    let model = touchfit::model::ArmModel::wam();
    let q0 = ik(&model, &tool_down(a), &reference_posture());
    let knots = line_knots(&model, a, b, 0.001, &q0);
    let mut scene = Scene::wam_free(q0);
    scene.held = Some(peg());
    scene.parts.push(part);
    let mut sim = SimRobot::new(&scene).unwrap();
    let mut ctl = JointController::experiments(&model);
    let log = run(&mut sim, &mut ctl, &knots, duration, ticks, None);
    let last = log.last().unwrap().clone();
    assert!(!last.truth.links_in_contact());
    last
}

#[test]
fn peg_pressed_into_the_task_cradle_rests_in_the_groove() {
    let task = task();
    let r = 0.042275;
    // The peg's flat end (radius 2 cm) rests where the groove circle is 4 cm wide.
    let rest = TOP - (r * r - PEG_RADIUS * PEG_RADIUS).sqrt();
    let a = Vector3::new(0.4, 0.0, TOP + 0.005 + PEG_LENGTH);
    let b = Vector3::new(0.4, 0.0, rest - 0.01 + PEG_LENGTH);
    let t = push_down(cradle(&task, 0.4, TOP), a, b, 0.4, 400);
    let tip = t.truth.x_we.translation.z - PEG_LENGTH;
    let f = t.truth.held_force_from(0);
    println!(
        "tip {:.3} mm from the groove surface, force {f:?} N, {} contacts",
        (tip - rest) * 1e3,
        t.truth.held_contacts_with(0).count()
    );
    assert!(f.z > 1.0, "no upward contact force from the cradle: {f:?}");
    assert!(
        (tip - rest).abs() < 5e-4,
        "tip {} m from the seat",
        tip - rest
    );
}

#[test]
fn peg_pushed_end_first_into_the_side_face_below_the_top_stops_there() {
    let task = task();
    // B where the task puts it (top at world z = -0.01), its side face x_b = -0.065 at world
    // x = B_X - 0.065. The peg is held sideways under the tool plate (axis along the plate's
    // x = world +x, 3 cm below the plate) and pushed end first into the face 10 cm below
    // B's top (y_b = -0.1): the floor piece's face (y_b < -slot radius), as the cylinder's
    // rim in `touch_side`.
    const B_X: f64 = 0.5;
    const B_TOP: f64 = -0.01;
    let face_x = B_X - 0.065;
    let below = 0.03;
    let held = HeldPart {
        name: "peg".into(),
        shape: PartShape::Cylinder {
            radius: PEG_RADIUS,
            half_height: PEG_LENGTH / 2.0,
        },
        x_ea: Pose::from_parts(
            Vector3::new(PEG_LENGTH / 2.0, 0.0, below).into(),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2),
        ),
        mass: 0.0,
    };
    let z = B_TOP - 0.1 + below;
    let a = Vector3::new(face_x - PEG_LENGTH - 0.005, 0.0, z);
    let b = Vector3::new(face_x - PEG_LENGTH + 0.01, 0.0, z);
    let model = touchfit::model::ArmModel::wam();
    let q0 = ik(&model, &tool_down(a), &reference_posture());
    let knots = line_knots(&model, a, b, 0.001, &q0);
    let mut scene = Scene::wam_free(q0);
    scene.held = Some(held);
    scene.parts.push(cradle(&task, B_X, B_TOP));
    let mut sim = SimRobot::new(&scene).unwrap();
    let mut ctl = JointController::experiments(&model);
    let log = run(&mut sim, &mut ctl, &knots, 0.5, 500, None);
    let t = &log.last().unwrap().truth;
    assert!(!t.links_in_contact());
    let f = t.held_force_from(0);
    let contacts: Vec<_> = t.held_contacts_with(0).collect();
    println!("force {:?} N", f.as_slice());
    for c in &contacts {
        println!(
            "  contact at {:?}, {:.2} N",
            c.point_w.as_slice(),
            c.normal_force
        );
    }
    assert!(f.x < -1.0, "no contact force from the side face: {f:?}");
    for c in &contacts {
        assert!((c.point_w.x - face_x).abs() < 5e-4, "{c:?}");
        assert!(c.normal_w.x < -0.99, "{c:?}");
        assert!(
            c.point_w.z < B_TOP - 0.042275,
            "not on the floor piece: {c:?}"
        );
    }
}
