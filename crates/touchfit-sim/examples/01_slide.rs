//! A compliant slide on the simulated WAM: the peg held on the tool plate is commanded 1 cm
//! into a block's top face and 12 cm along it; the saturated PID (Eqs. 17-19) lets the arm
//! yield and slide. Prints, every 0.2 s, the true contact force, the Eq. 22 estimate from
//! the commanded torques, and how far the contact point computed from the sensed joints is
//! from the true face.
//!
//! Run: `cargo run --release -p touchfit-sim --example 01_slide`

use nalgebra::{Point3, UnitQuaternion, Vector3};
use touchfit::{
    control::{estimate_force, JointController},
    kinematics::{fk, WamIk},
    math::{Joints, Pose},
    model::ArmModel,
    robot::Robot,
};
use touchfit_sim::{FixedPart, HeldPart, PartShape, Scene, SimRobot};

const FACE_Z: f64 = -0.25;
const PEG: f64 = 0.10;

fn tool_down(p: Vector3<f64>) -> Pose {
    Pose::from_parts(
        p.into(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

fn main() {
    let model = ArmModel::wam();
    let ik = WamIk::new(&model).unwrap();
    // Tool down, q6 near 0.5 rad (away from the wrist singularity), theta3 = 0.
    let reference = Joints::from([0.0, 1.1, 0.0, 2.5, -3.1, 0.5, 0.0]);
    let at = |y: f64, z_tip: f64| {
        ik.solve(
            &tool_down(Vector3::new(0.4, y, z_tip + PEG)),
            0.0,
            &reference,
        )
        .closest_to(&reference)
        .unwrap()
        .0
    };
    let (start, pressed, end) = (
        at(-0.06, FACE_Z),
        at(-0.06, FACE_Z - 0.01),
        at(0.06, FACE_Z - 0.01),
    );

    let mut scene = Scene::wam_free(start);
    scene.held = Some(HeldPart {
        name: "peg".into(),
        shape: PartShape::Cylinder {
            radius: 0.02,
            half_height: PEG / 2.0,
        },
        x_ea: Pose::translation(0.0, 0.0, PEG / 2.0),
        mass: 0.0,
    });
    scene.parts.push(FixedPart {
        name: "block".into(),
        shape: PartShape::Cuboid {
            half_extents: [0.1, 0.15, 0.05],
        },
        x_wb: Pose::translation(0.4, 0.0, FACE_Z - 0.05),
    });
    let mut sim = SimRobot::new(&scene).unwrap();
    let mut ctl = JointController::experiments(&model);
    let dt = sim.period();
    let mut state = sim.state();
    println!("  t (s)  tip y (mm)  true force z (N)  Eq.22 z (N)  contact point off face (mm)");
    for k in 0..1200 {
        let t = state.time;
        // 0.2 s down into the face, then 2 s along it (linear in joint space here; the
        // tests use straight Cartesian lines through the IK).
        let (q_d, qd_d) = if t < 0.2 {
            (
                start + (pressed - start) * (t / 0.2),
                (pressed - start) / 0.2,
            )
        } else if t < 2.2 {
            (
                pressed + (end - pressed) * ((t - 0.2) / 2.0),
                (end - pressed) / 2.0,
            )
        } else {
            (end, Joints::zeros())
        };
        let cmd = ctl.update(dt, &q_d, &qd_d, &state.q, &state.qd);
        let q_sensed = state.q;
        state = sim.apply_torques(&cmd.total).unwrap();
        if k % 100 == 99 {
            // Scoring side: ground truth.
            let truth = sim.truth();
            let f_true = -truth.held_force_from(0);
            // Estimator side: sensed joints and commanded torques only.
            let f_est = estimate_force(&model, &q_sensed, &cmd.pid).unwrap().force;
            let x_wa = fk(&model, &q_sensed) * Pose::translation(0.0, 0.0, PEG / 2.0);
            let axis = x_wa.rotation * Vector3::z();
            let down = -Vector3::z();
            let radial = down - axis * axis.dot(&down);
            let lowest = (x_wa * Point3::new(0.0, 0.0, PEG / 2.0)).coords
                + radial.try_normalize(1e-12).unwrap_or_default() * 0.02;
            println!(
                "{:7.2} {:11.2} {:17.2} {:12.2} {:28.3}",
                t,
                truth.x_we.translation.y * 1e3,
                f_true.z,
                f_est.z,
                (lowest.z - FACE_Z) * 1e3
            );
        }
    }
}
