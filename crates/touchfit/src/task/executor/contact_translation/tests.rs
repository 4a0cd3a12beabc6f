//! The contact-translation estimate's systematic sigma on a synthetic stop, against what a
//! rigid motion of the contact point gives analytically.

use super::super::stages::StepData;
use super::super::systematic::{sensitivities, DofReading};
use super::super::EstimatedDof;
use super::{estimate, solve};
use crate::control::{FollowReport, StopReason};
use crate::kinematics::{fk, jacobian_world_at};
use crate::math::{Joints, Pose};
use crate::robot::RobotState;
use crate::task::calibration::CalibrationParameter;
use crate::task::executor::contact::face_of;
use crate::task::{Calibration, Step, Task};
use nalgebra::Vector3;
use std::path::Path;

fn cradle(calibration: Calibration) -> Task {
    let mut t =
        Task::from_file(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml"))
            .unwrap();
    t.calibration = calibration;
    t
}

/// The data of `step`'s stop with B at its nominal pose.
fn nominal_data<'a>(
    task: &'a Task,
    step: &'a Step,
    x_ba: &'a Pose,
    report: &'a FollowReport,
    sensed: &'a [(Joints, Joints)],
    period_s: f64,
) -> StepData<'a> {
    StepData {
        task,
        step,
        x_wb: &task.x_wb_nominal,
        x_ba_start: x_ba,
        report,
        sensed,
        period_s,
    }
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
    estimate(&nominal_data(task, step, &x_ba, &report, &sensed, 0.002)).unwrap()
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
    let d = nominal_data(&task, step, &x_ba, &report, &sensed, 0.002);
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

#[test]
fn the_stop_travel_is_the_touching_points_motion_into_the_face_over_the_last_fifth_of_a_second() {
    let task = cradle(Calibration::default());
    let step = task.steps.iter().find(|s| s.name == "touch_side").unwrap();
    let (x_ba, q, report, _) = stop_data(&task);
    // 400 ticks at 500 Hz: the first 299 swing joint 1 by a whole degree (before the
    // window, not counted), the last 101 (0.2 s: 100 periods) turn joint 2 by 1e-6 rad a
    // tick and end at the stop's joints.
    let dq = 1e-6;
    let ramp = |k: usize| {
        let mut s = q;
        s[1] -= dq * (400 - 1 - k) as f64;
        s
    };
    let sensed: Vec<(Joints, Joints)> = (0..400)
        .map(|k| {
            let mut s = ramp(k.max(299));
            if k < 299 {
                s[0] += 1f64.to_radians() * (299 - k) as f64 / 299.0;
            }
            (s, q)
        })
        .collect();
    let read = |period_s: f64| {
        let d = nominal_data(&task, step, &x_ba, &report, &sensed, period_s);
        estimate(&d).unwrap().stop_travel_m.unwrap()
    };
    // Independent truth: the touching point's Jacobian (column 2) times the last 0.2 s of
    // joint 2's motion, projected on the push into the face (against its outward normal).
    let (plane_b, _) = face_of(&task, step).unwrap();
    let n_w = task.x_wb_nominal.rotation * plane_b.normal.into_inner();
    let p_a = super::contact_point_a(&task, step, &x_ba).unwrap();
    let p_w = (fk(&task.arm, &q) * task.x_ea).transform_point(&p_a).coords;
    let v = jacobian_world_at(&task.arm, &q, &p_w)
        .fixed_view::<3, 1>(0, 1)
        .into_owned();
    let want = -n_w.dot(&(v * (100.0 * dq)));
    assert!(want.abs() > 1e-6, "a case where the motion shows: {want}");
    let got = read(0.002);
    assert!(
        (got - want).abs() < 1e-3 * want.abs(),
        "{got} against {want}"
    );
    // At 250 Hz the same 0.2 s reaches back 50 ticks: half the travel.
    let half = read(0.004);
    assert!((half - want / 2.0).abs() < 1e-3 * want.abs(), "{half}");
    // A stop held still over the window travelled nothing.
    let still: Vec<(Joints, Joints)> = vec![(q, q); 150];
    let d = nominal_data(&task, step, &x_ba, &report, &still, 0.002);
    assert_eq!(estimate(&d).unwrap().stop_travel_m, Some(0.0));
}
