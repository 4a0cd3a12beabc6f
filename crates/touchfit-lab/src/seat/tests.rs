//! The seat scoring on given poses: the cases (3 mm above the floor, pitched 3 deg,
//! on the rim, 5 mm short of the back wall: none seated; at rest against the wall: seated),
//! the errors against an independent construction of the pose, and the pre-release score.

use super::*;
use nalgebra::{Translation3, UnitQuaternion};
use touchfit::task::SeatTolerances;

/// The cradle's goal: A's origin 1 mm below B's top face, 11 cm along the groove, A's axis
/// along -z of B; pre-release tolerance `position_tolerance` and 2 deg, the seat test's
/// defaults.
fn cradle_goal(position_tolerance: f64) -> AssemblyGoal {
    AssemblyGoal {
        x_ba: Pose::from_parts(
            Translation3::new(0.0, -0.001, 0.11),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::PI),
        ),
        position_tolerance,
        axis_tolerance: 2f64.to_radians(),
        seat: SeatTolerances::default(),
        allow_arm_contact: false,
    }
}

fn x_wb() -> Pose {
    Pose::from_parts(
        Translation3::new(0.4, 0.05, -0.01),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
    )
}

/// A at the goal moved by `d_b` (in B's frame) and pitched by `pitch` about B's x.
fn x_wa(goal: &AssemblyGoal, d_b: Vector3<f64>, pitch: f64) -> Pose {
    let x_ba = Pose::from_parts(
        Translation3::from(goal.x_ba.translation.vector + d_b),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), pitch) * goal.x_ba.rotation,
    );
    x_wb() * x_ba
}

const ON_B: [Touch; 1] = [Touch::Part { index: 0 }];

const REST: Rest = Rest {
    at_rest: true,
    settle_s: 0.5,
    final_speeds: (0.0, 0.0),
};

fn rest(g: &AssemblyGoal, d_b: Vector3<f64>, pitch: f64, touches: &[Touch]) -> RestSeat {
    seat_at_rest(g, &x_wa(g, d_b, pitch), &x_wb(), touches, &REST)
}

#[test]
fn at_rest_against_the_wall_on_the_floor_it_is_seated() {
    let g = cradle_goal(0.004);
    let s = rest(&g, Vector3::zeros(), 0.0, &ON_B);
    assert!(s.seated, "{s:?}");
    assert!(s.lateral_m.abs() < 1e-12 && s.height_m.abs() < 1e-12 && s.depth_m.abs() < 1e-12);
    assert!(s.axis_error_deg < 1e-6);
    assert_eq!(NotSeated::of(&g, &s), None);
    // Rotation about A's own axis is free; small errors inside every tolerance still seat.
    let spun =
        x_wa(&g, Vector3::zeros(), 0.0) * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.0);
    assert!(seat_at_rest(&g, &spun, &x_wb(), &ON_B, &REST).seated);
    assert!(
        rest(
            &g,
            Vector3::new(0.0, 0.0014, -0.0029),
            0.9f64.to_radians(),
            &ON_B
        )
        .seated
    );
}

#[test]
fn three_millimetres_above_the_floor_is_not_seated() {
    let g = cradle_goal(0.004);
    let s = rest(&g, Vector3::new(0.0, 0.003, 0.0), 0.0, &ON_B);
    assert!(!s.seated);
    assert!((s.height_m - 0.003).abs() < 1e-12, "{s:?}");
    assert!(matches!(
        NotSeated::of(&g, &s),
        Some(NotSeated::Jammed { .. })
    ));
    // The pre-release criterion (4 mm) accepts the same pose: the reason for this test.
    assert!(seat(&g, &x_wa(&g, Vector3::new(0.0, 0.003, 0.0), 0.0), &x_wb()).seated);
}

#[test]
fn pitched_three_degrees_is_not_seated() {
    let g = cradle_goal(0.004);
    let s = rest(&g, Vector3::zeros(), 3f64.to_radians(), &ON_B);
    assert!(!s.seated);
    assert!(
        (s.axis_error_deg - 3.0).abs() < 1e-9,
        "{}",
        s.axis_error_deg
    );
    let j = NotSeated::of(&g, &s).unwrap();
    assert!(
        j.to_string()
            .starts_with("jammed: not in the slot (axis 3.0 deg off, "),
        "{j}"
    );
}

#[test]
fn resting_on_the_rim_is_not_seated() {
    // A lying on B's top face beside the groove: its axis one radius above the top face
    // (41.3 mm) and a radius across.
    let g = cradle_goal(0.004);
    let s = rest(&g, Vector3::new(0.043, 0.0423, 0.0), 0.0, &ON_B);
    assert!(!s.seated);
    assert_eq!(
        NotSeated::of(&g, &s).unwrap().to_string(),
        "jammed: not in the slot (axis 0.0 deg off, 42.3 mm above the seat)"
    );
}

#[test]
fn five_millimetres_short_of_the_back_wall_is_not_seated() {
    let g = cradle_goal(0.004);
    // Short of the wall is towards B's front, -z of B (A's own +z).
    let s = rest(&g, Vector3::new(0.0, 0.0, -0.005), 0.0, &ON_B);
    assert!(!s.seated);
    assert!((s.depth_m - 0.005).abs() < 1e-12, "{s:?}");
    assert_eq!(
        NotSeated::of(&g, &s).unwrap().to_string(),
        "not seated: 5.0 mm from the seat (5.0 mm short of the back wall)"
    );
    // The depth tolerance decides: seated at 6 mm, not at 4 mm.
    assert!(seated_at_depth(&g, &s, 0.006));
    assert!(!seated_at_depth(&g, &s, 0.004));
}

#[test]
fn touching_anything_but_b_is_not_seated() {
    let g = cradle_goal(0.004);
    let s = rest(
        &g,
        Vector3::zeros(),
        0.0,
        &[Touch::Part { index: 0 }, Touch::Link { link: 7 }],
    );
    assert!(!s.seated);
    assert_eq!(s.touching_other, vec![Touch::Link { link: 7 }]);
    assert_eq!(
        NotSeated::of(&g, &s).unwrap().to_string(),
        "not seated: A rests against arm link 7 as well as B"
    );
    assert!(!seated_at_depth(&g, &s, 1.0));
}

#[test]
fn the_tolerances_come_from_the_goal() {
    let mut g = cradle_goal(0.004);
    g.seat = SeatTolerances {
        axis: 4f64.to_radians(),
        height: 0.004,
        depth: 0.006,
    };
    assert!(
        rest(
            &g,
            Vector3::new(0.0, 0.003, -0.005),
            3f64.to_radians(),
            &ON_B
        )
        .seated
    );
}

#[test]
fn pose_error_in_the_table_plane() {
    let a = x_wb();
    let mut b = a;
    b.translation.vector += Vector3::new(0.03, 0.04, 0.5);
    b.rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -0.1) * b.rotation;
    let (m, deg) = pose_error(&a, &b);
    assert!((m - 0.05).abs() < 1e-12);
    assert!((deg - 0.1f64.to_degrees()).abs() < 1e-9);
}

#[test]
fn fallen_off_b_it_is_below_the_seat_and_touches_the_table() {
    let g = cradle_goal(0.004);
    let s = rest(&g, Vector3::new(0.2, -0.2078, 0.0), 0.3, &[Touch::Table]);
    assert!(!s.seated);
    assert_eq!(s.touching_other, vec![Touch::Table]);
    let t = NotSeated::of(&g, &s).unwrap().to_string();
    assert!(t.ends_with("207.8 mm below the seat)"), "{t}");
}
