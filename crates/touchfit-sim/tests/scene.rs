//! Scene building: encoder quantisation, bad input named in errors, and contact with a
//! compound part (a ball pressed into a cradle's groove seats where geometry says) and a
//! convex-hull part (behaves like the equivalent box).

mod common;

use common::*;
use nalgebra::Vector3;
use touchfit::geometry::{cradle_pieces, CradleSpec};
use touchfit::{
    control::JointController,
    math::{Joints, Pose},
    robot::Robot,
};
use touchfit_sim::{FixedPart, HeldPart, PartShape, Scene, SimError, SimRobot};

#[test]
fn encoder_readings_are_quantised_around_the_truth() {
    let q0 = Joints::from([0.3, 0.7, -0.4, 1.6, 0.5, -0.6, 0.8]);
    let mut scene = Scene::wam_free(q0);
    scene.sensor.quantum = 1e-3;
    let mut sim = SimRobot::new(&scene).unwrap();
    for _ in 0..20 {
        let s = sim.apply_torques(&Joints::zeros()).unwrap();
        let t = sim.truth();
        for i in 0..7 {
            let counts = s.q[i] / 1e-3;
            assert!((counts - counts.round()).abs() < 1e-9);
            assert!((s.q[i] - t.q[i]).abs() <= 0.5e-3 + 1e-12);
        }
    }
}

#[test]
fn bad_input_is_named() {
    let mut scene = Scene::wam_free(Joints::zeros());
    scene.q0[3] = f64::NAN;
    let e = SimRobot::new(&scene).unwrap_err();
    assert!(e.to_string().contains("q0[3]"), "{e}");

    let mut scene = Scene::wam_free(Joints::zeros());
    scene.parts.push(FixedPart {
        name: "flat".into(),
        shape: PartShape::ConvexHull {
            points: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
            ],
        },
        x_wb: Pose::identity(),
    });
    let e = SimRobot::new(&scene).unwrap_err();
    assert!(
        matches!(e, SimError::BadShape { ref part, .. } if part == "flat"),
        "{e}"
    );

    let inner = PartShape::Compound {
        pieces: vec![(Pose::identity(), PartShape::Ball { radius: 0.1 })],
    };
    let mut scene = Scene::wam_free(Joints::zeros());
    scene.parts.push(FixedPart {
        name: "nested".into(),
        shape: PartShape::Compound {
            pieces: vec![(Pose::identity(), inner)],
        },
        x_wb: Pose::identity(),
    });
    let e = SimRobot::new(&scene).unwrap_err();
    assert!(e.to_string().contains("nested"), "{e}");

    let mut scene = Scene::wam_free(Joints::zeros());
    scene.physics.substeps = 0;
    assert!(SimRobot::new(&scene)
        .unwrap_err()
        .to_string()
        .contains("substeps"));

    for bad in [0.0, -1e-3, f64::NAN] {
        let mut scene = Scene::wam_free(Joints::zeros());
        scene.physics.prediction_distance = bad;
        let e = SimRobot::new(&scene).unwrap_err().to_string();
        assert!(e.contains("physics.prediction_distance"), "{e}");
    }
    for bad in [-1e-3, f64::NAN, f64::INFINITY] {
        let mut scene = Scene::wam_free(Joints::zeros());
        scene.physics.soft_ccd_prediction = bad;
        let e = SimRobot::new(&scene).unwrap_err().to_string();
        assert!(e.contains("physics.soft_ccd_prediction"), "{e}");
    }
}

/// Presses a held part straight down at (0.4, 0) with the tool down, planned `overlap`
/// below `nominal_z` for the tool plate; returns the final true tool-plate height and the
/// number of contact points with part 0.
fn press(held: HeldPart, part: FixedPart, tool_z_start: f64, tool_z_goal: f64) -> (f64, usize) {
    let model = touchfit::model::ArmModel::wam();
    let a = Vector3::new(0.4, 0.0, tool_z_start);
    let b = Vector3::new(0.4, 0.0, tool_z_goal);
    let q0 = ik(&model, &tool_down(a), &reference_posture());
    let knots = line_knots(&model, a, b, 0.001, &q0);
    let mut scene = Scene::wam_free(q0);
    scene.held = Some(held);
    scene.parts.push(part);
    let mut sim = SimRobot::new(&scene).unwrap();
    let mut ctl = JointController::experiments(&model);
    let log = run(&mut sim, &mut ctl, &knots, 0.4, 400, None);
    let t = &log.last().unwrap().truth;
    assert!(!t.links_in_contact());
    (t.x_we.translation.z, t.held_contacts_with(0).count())
}

#[test]
fn ball_seats_in_the_cradle_groove() {
    // The task files' cradle (one builder for planner, estimators and simulator): groove
    // along the part's z, opening towards +y, its axis on the top face y = 0.
    let spec = CradleSpec {
        width: 0.1,
        height: 0.06,
        length: 0.2,
        slot_radius: 0.025,
        back_wall: 0.01,
        slabs: 8,
    };
    let top = -0.24;
    let rb = 0.02;
    let ball = HeldPart {
        name: "ball".into(),
        shape: PartShape::Ball { radius: rb },
        x_ea: Pose::translation(0.0, 0.0, 0.08),
        mass: 0.0,
    };
    // Part y up (world z), the groove along world x: columns (part x, y, z) = world (y, z, x).
    let turn = nalgebra::UnitQuaternion::from_matrix(&nalgebra::Matrix3::new(
        0.0, 0.0, 1.0, //
        1.0, 0.0, 0.0, //
        0.0, 1.0, 0.0,
    ));
    let cradle = FixedPart {
        name: "cradle".into(),
        shape: PartShape::from_pieces(&cradle_pieces(&spec, "cradle").unwrap()),
        x_wb: Pose::from_parts(nalgebra::Translation3::new(0.4, 0.0, top), turn),
    };
    // The ball rests on the two bottom slabs, whose faces run from the groove's lowest point
    // (0, -r) to the polygon vertex at dphi = (pi/2) / slabs on the circle of radius
    // r / cos(dphi / 2); a ball on two such lines, rising at theta, has its centre
    // rb / cos(theta) above their meeting point.
    let r = spec.slot_radius;
    let dphi = std::f64::consts::FRAC_PI_2 / spec.slabs as f64;
    let rv = r / (dphi / 2.0).cos();
    let theta = (r - rv * dphi.cos()).atan2(rv * dphi.sin());
    let seat_centre = top - r + rb / theta.cos();
    let start = top + 0.005 + 0.08;
    let goal = seat_centre - 0.01 + 0.08;
    let (z, n) = press(ball, cradle, start, goal);
    let centre = z - 0.08;
    println!(
        "ball centre {:.3} mm from the analytic seat, {n} contact points",
        (centre - seat_centre) * 1e3
    );
    assert!(
        (centre - seat_centre).abs() < 2e-4,
        "{} m",
        centre - seat_centre
    );
    assert!(n >= 1, "no contact with the cradle");
}

#[test]
fn a_bad_cradle_is_refused_before_the_simulator_sees_it() {
    let bad = CradleSpec {
        width: 0.04,
        height: 0.05,
        length: 0.2,
        slot_radius: 0.03,
        back_wall: 0.01,
        slabs: 6,
    };
    let e = cradle_pieces(&bad, "cradle").unwrap_err().to_string();
    assert!(e.contains("slot_radius") && e.contains("cradle"), "{e}");
}

#[test]
fn convex_hull_block_behaves_like_the_box() {
    let h = [0.1, 0.15, 0.05];
    let corners: Vec<[f64; 3]> = (0..8)
        .map(|k| {
            [
                if k & 1 == 0 { -h[0] } else { h[0] },
                if k & 2 == 0 { -h[1] } else { h[1] },
                if k & 4 == 0 { -h[2] } else { h[2] },
            ]
        })
        .collect();
    let face = -0.25;
    let at = Pose::translation(0.4, 0.0, face - 0.05);
    let start = face + 0.005 + PEG_LENGTH;
    let goal = face - 0.01 + PEG_LENGTH;
    let boxed = press(
        peg(),
        FixedPart {
            name: "box".into(),
            shape: PartShape::Cuboid { half_extents: h },
            x_wb: at,
        },
        start,
        goal,
    );
    let hull = press(
        peg(),
        FixedPart {
            name: "hull".into(),
            shape: PartShape::ConvexHull { points: corners },
            x_wb: at,
        },
        start,
        goal,
    );
    println!(
        "rest height: box {:.4} mm, hull {:.4} mm",
        (boxed.0 - PEG_LENGTH - face) * 1e3,
        (hull.0 - PEG_LENGTH - face) * 1e3
    );
    assert!((boxed.0 - PEG_LENGTH - face).abs() < 2e-4);
    assert!((hull.0 - boxed.0).abs() < 5e-5);
}
