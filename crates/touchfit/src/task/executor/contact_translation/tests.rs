//! The contact-translation estimate's systematic sigma on a synthetic stop, against what a
//! rigid motion of the contact point gives analytically.

use super::super::stages::StepData;
use super::super::systematic::{sensitivities, DofReading};
use super::super::EstimatedDof;
use super::{estimate, solve};
use crate::control::{FollowReport, StopReason};
use crate::kinematics::fk;
use crate::math::{Joints, Pose};
use crate::robot::RobotState;
use crate::task::calibration::CalibrationParameter;
use crate::task::executor::contact::face_of;
use crate::task::{Calibration, Task};
use nalgebra::Vector3;
use std::path::Path;

fn cradle(calibration: Calibration) -> Task {
    let mut t =
        Task::from_file(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml"))
            .unwrap();
    t.calibration = calibration;
    t
}

/// A stop at the start joints, the last 30 samples scattered by a few encoder steps.
fn stop_data(task: &Task) -> (Pose, Joints, FollowReport, Vec<(Joints, Joints)>) {
    let q = task.start_joints;
    let x_ba = task.x_wb_nominal.inverse() * fk(&task.arm, &q) * task.x_ea;
    let report = FollowReport {
        stop: StopReason::PositionError {
            error: 0.005,
            limit: 0.005,
        },
        stop_time: 1.0,
        hold: q,
        ticks: 30,
        max_position_error: 0.005,
        final_state: RobotState {
            time: 1.0,
            q,
            qd: Joints::zeros(),
        },
        wrist_fallbacks: 0,
    };
    let sensed = (0..30)
        .map(|k| {
            let mut s = q;
            s[1] += 4e-5 * f64::from(k % 3) - 4e-5;
            (s, q)
        })
        .collect();
    (x_ba, q, report, sensed)
}

fn run(task: &Task) -> super::UpdateRecord {
    let step = task.steps.iter().find(|s| s.name == "touch_side").unwrap();
    let (x_ba, _, report, sensed) = stop_data(task);
    let d = StepData {
        task,
        step,
        x_wb: &task.x_wb_nominal,
        x_ba_start: &x_ba,
        report: &report,
        sensed: &sensed,
    };
    estimate(&d).unwrap()
}

#[test]
fn a_grasp_shift_moves_the_face_one_for_one_along_its_normal() {
    // Only the grasp translation uncertain: the contact point moves rigidly with A, by
    // R_wa e_c per unit along A's axis c, and the face with it along its normal. Over the
    // three axes the squared components of the unit normal sum to 1: sigma = r / sqrt(3).
    let r = 0.001;
    let task = cradle(Calibration {
        grasp_translation_m: r,
        ..Calibration::default()
    });
    let u = run(&task);
    let sys = u.sigma_systematic_of(EstimatedDof::NormalOffset).unwrap();
    let want = r / 3f64.sqrt();
    assert!((sys - want).abs() < 1e-9 * want, "{sys} against {want}");
    let stat = u.sigma_statistical_of(EstimatedDof::NormalOffset).unwrap();
    assert!(stat > 0.0);
    let total = u.sigma_of(EstimatedDof::NormalOffset).unwrap();
    assert_eq!(total, stat.hypot(sys));
}

#[test]
fn joint_one_turns_the_contact_about_the_shoulder() {
    // Joint 1's zero offset turns the whole arm about world z through the shoulder: the
    // contact point p moves by z x p per radian, the face along its normal by n.(z x p).
    let task = cradle(Calibration {
        dh_angle_rad: 0.1f64.to_radians(),
        ..Calibration::default()
    });
    let step = task.steps.iter().find(|s| s.name == "touch_side").unwrap();
    let (x_ba, q, report, sensed) = stop_data(&task);
    let d = StepData {
        task: &task,
        step,
        x_wb: &task.x_wb_nominal,
        x_ba_start: &x_ba,
        report: &report,
        sensed: &sensed,
    };
    let (plane_b, face) = face_of(&task, step).unwrap();
    let n_w = task.x_wb_nominal.rotation * plane_b.normal.into_inner();
    let p_a = super::contact_point_a(&task, step, &x_ba).unwrap();
    let (x_new, p, _) = solve(&d, &task.arm, &task.x_ea, &q, &p_a, &n_w, &face).unwrap();
    let readings = [DofReading::Offset {
        face: &face,
        p_w: p,
    }];
    let s = sensitivities(&task, &x_new, &readings, &|arm, x_ea| {
        solve(&d, arm, x_ea, &q, &p_a, &n_w, &face)
            .ok()
            .map(|s| s.0)
    });
    let j1 = s
        .iter()
        .find(|(k, _, _)| *k == CalibrationParameter::DhTheta(0))
        .unwrap();
    let want = n_w.dot(&Vector3::z().cross(&p));
    assert!(
        want.abs() > 0.05,
        "a case where the lever arm shows: {want}"
    );
    assert!(
        (j1.2[0] - want).abs() < 1e-4 * want.abs(),
        "{} against {want}",
        j1.2[0]
    );
}

#[test]
fn zero_declared_uncertainty_leaves_the_statistical_sigma_bit_for_bit() {
    let task = cradle(Calibration::default());
    let u = run(&task);
    assert_eq!(u.sigma_systematic, vec![(EstimatedDof::NormalOffset, 0.0)]);
    assert_eq!(u.sigma, u.sigma_statistical);
    // And the update itself does not depend on the declared figures.
    let declared = run(&cradle(Calibration {
        dh_length_m: 0.001,
        dh_angle_rad: 0.002,
        grasp_translation_m: 0.001,
        grasp_rotation_rad: 0.01,
    }));
    assert_eq!(declared.x_wb, u.x_wb);
    assert_eq!(declared.sigma_statistical, u.sigma_statistical);
    assert!(declared.sigma_systematic[0].1 > 0.0);
}
