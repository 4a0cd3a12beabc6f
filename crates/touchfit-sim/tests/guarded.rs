//! Back-drivability (issue 8): a guarded move into a fixed block stops on contact by the
//! Eq. 32 criterion; pressing on the block, the simulator's contact force stays below what
//! the saturated joint torques can hold through J^T, and the Eq. 22 estimate from the
//! commanded PID torques agrees with it within 20 %.

mod common;

use common::*;
use nalgebra::Vector3;
use touchfit::{control::JointController, math::Pose};
use touchfit_sim::{FixedPart, PartShape, Scene, SimRobot};

/// Top face of the block (world z).
const FACE_Z: f64 = -0.25;

fn scene_and_path(depth_into_face: f64) -> (Scene, Vec<touchfit::math::Joints>) {
    let model = touchfit::model::ArmModel::wam();
    // Peg tip 1 cm above the face, then straight down to `depth_into_face` below it.
    let a = Vector3::new(0.4, 0.0, FACE_Z + 0.01 + PEG_LENGTH);
    let b = Vector3::new(0.4, 0.0, FACE_Z - depth_into_face + PEG_LENGTH);
    let q0 = ik(&model, &tool_down(a), &reference_posture());
    let knots = line_knots(&model, a, b, 0.001, &q0);
    let mut scene = Scene::wam_free(q0);
    scene.held = Some(peg());
    scene.parts.push(FixedPart {
        name: "block".into(),
        shape: PartShape::Cuboid {
            half_extents: [0.1, 0.15, 0.05],
        },
        x_wb: Pose::translation(0.4, 0.0, FACE_Z - 0.05),
    });
    (scene, knots)
}

#[test]
fn guarded_move_stops_on_contact() {
    // Planned 4 cm past the face: Eq. 32 (2 cm) must fire once the commanded point is about
    // 2 cm inside, with the peg resting on the face.
    let (scene, knots) = scene_and_path(0.04);
    let model = scene.arm.clone();
    let mut sim = SimRobot::new(&scene).unwrap();
    let mut ctl = JointController::experiments(&model);
    let err_max = model.control.position_error_max_m;
    let log = run(&mut sim, &mut ctl, &knots, 1.0, 700, Some(err_max));
    let stop = log
        .iter()
        .position(|t| t.stopped)
        .expect("Eq. 32 never fired");
    let tip = |t: &Tick| t.truth.x_we.translation.z - PEG_LENGTH;
    let desired_depth = FACE_Z - (log[stop].p_desired.z - PEG_LENGTH);
    println!(
        "stopped at t = {:.3} s, tip {:.3} mm from the face, commanded point {:.2} mm inside",
        log[stop].time,
        (tip(&log[stop]) - FACE_Z) * 1e3,
        desired_depth * 1e3
    );
    assert!((tip(&log[stop]) - FACE_Z).abs() < 5e-4);
    assert!((desired_depth - err_max).abs() < 2e-3, "{desired_depth}");
    // Holding afterwards, the peg stays on the face.
    for t in &log[stop..] {
        assert!(
            (tip(t) - FACE_Z).abs() < 1e-3,
            "tip left the face: {}",
            tip(t)
        );
    }
    assert!(log.iter().all(|t| !t.truth.links_in_contact()));
}

#[test]
fn pressing_force_is_bounded_and_estimated() {
    // Planned 2 cm into the block and held there: the arm presses with saturated torques.
    let (scene, knots) = scene_and_path(0.02);
    let model = scene.arm.clone();
    let mut sim = SimRobot::new(&scene).unwrap();
    let mut ctl = JointController::experiments(&model);
    let torque_limits = ctl.pid.torque_limits;
    let log = run(&mut sim, &mut ctl, &knots, 0.6, 600, None);
    let mut worst_ratio: f64 = 0.0;
    let mut worst_bound_use: f64 = 0.0;
    let mut steady = 0;
    for t in &log {
        let f_true = -t.truth.held_force_from(0); // the arm's push on the block
        if f_true.norm() < 1e-9 {
            continue;
        }
        let bound = force_bound(&model, &t.q, &torque_limits);
        // In steady contact (arm at rest), the equilibrium bound must hold.
        if t.truth.qd.norm() < 1e-3 {
            worst_bound_use = worst_bound_use.max(f_true.norm() / bound);
        }
        if t.time > 0.9 {
            steady += 1;
            // The library's Eq. 22 (QR), cross-checked against an SVD solve.
            let f_est = touchfit::control::estimate_force(&model, &t.q, &t.tau_pid)
                .unwrap()
                .force;
            let w = force_estimate(&model, &t.q, &t.tau_pid);
            assert!((Vector3::new(w[0], w[1], w[2]) - f_est).norm() < 1e-6 * (1.0 + f_est.norm()));
            worst_ratio = worst_ratio.max((f_est - f_true).norm() / f_true.norm());
        }
    }
    let last = log.last().unwrap();
    let f_last = -last.truth.held_force_from(0);
    let w = force_estimate(&model, &last.q, &last.tau_pid);
    println!(
        "steady contact: true force {:.2?} N, Eq. 22 estimate {:.2?} N, bound {:.2} N; \
         worst relative error {:.1} %, worst force/bound {:.2}",
        f_last.as_slice(),
        &w.as_slice()[..3],
        force_bound(&model, &last.q, &torque_limits),
        worst_ratio * 100.0,
        worst_bound_use
    );
    assert!(steady > 100, "contact was not steady: {steady} ticks");
    assert!(f_last.z < -1.0, "the arm does not press down: {f_last:?}");
    assert!(
        worst_bound_use <= 1.0,
        "force exceeded the saturation bound: {worst_bound_use}"
    );
    assert!(
        worst_ratio < 0.2,
        "Eq. 22 estimate off by {:.1} %",
        worst_ratio * 100.0
    );
}
