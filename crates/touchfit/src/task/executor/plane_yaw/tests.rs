//! The plane-yaw estimate's systematic sigma on a synthetic slide (A at one orientation,
//! its rim on B's nominal side face, the plan 1 cm inside), against what rigid motions of
//! the contact points give analytically.

use super::super::stages::StepData;
use super::super::systematic::{sensitivities, DofReading};
use super::super::{EstimatedDof, ExecOptions};
use super::{estimate, samples_in_contact, solve, SolveInput};
use crate::control::{FollowReport, StopReason};
use crate::kinematics::{closest_ik, fk, SearchMethod, SearchOptions, WamIk};
use crate::math::{Joints, Pose};
use crate::robot::RobotState;
use crate::task::calibration::CalibrationParameter;
use crate::task::executor::contact::{contact_point_a, face_of};
use crate::task::{Calibration, Task};
use nalgebra::{Translation3, Vector3};
use std::path::Path;

fn cradle(calibration: Calibration) -> Task {
    let mut t =
        Task::from_file(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml"))
            .unwrap();
    t.calibration = calibration;
    t
}

/// The slide's samples (sensed, planned) by IK, and the plan's first pose of A in B.
fn slide(task: &Task) -> (Vec<(Joints, Joints)>, Pose) {
    let step = task
        .steps
        .iter()
        .find(|s| s.name == "explore_side")
        .unwrap();
    let (plane_b, _) = face_of(task, step).unwrap();
    let n = plane_b.normal.into_inner();
    // The approach's pose of A moved along the face normal until the rim touches the face.
    let approach = task.steps[0].target.unwrap();
    let p_a = contact_point_a(task, step, &approach).unwrap();
    let gap = n.dot(&((approach * p_a) - plane_b.point));
    let on_face = Translation3::from(-gap * n) * approach;
    let planned = Translation3::from(-0.01 * n) * on_face;
    let ik = WamIk::new(&task.arm).unwrap();
    let mut q_ref = task.start_joints;
    let mut joints = |x_ba: &Pose| {
        let x_we = task.x_wb_nominal * x_ba * task.x_ea.inverse();
        // The closest solution over every theta3 for the first sample, then near the last.
        let method = if q_ref == task.start_joints {
            SearchMethod::Exhaustive
        } else {
            SearchMethod::Local
        };
        let q = closest_ik(&ik, &x_we, &q_ref, method, &SearchOptions::default())
            .expect("the slide is in reach")
            .joints;
        let err = (fk(&task.arm, &q).translation.vector - x_we.translation.vector).norm();
        assert!(err < 1e-9, "IK missed by {err} m");
        q_ref = q;
        q
    };
    let d_b = step.direction.unwrap();
    let samples = (0..=40)
        .map(|k| {
            let along = Translation3::from(d_b * (0.002 * f64::from(k)));
            let q = joints(&(along * on_face));
            (q, joints(&(along * planned)))
        })
        .collect();
    (samples, planned)
}

fn report(q: Joints) -> FollowReport {
    FollowReport {
        stop: StopReason::Completed,
        stop_time: 1.0,
        hold: q,
        ticks: 41,
        max_position_error: 0.01,
        final_state: RobotState {
            time: 1.0,
            q,
            qd: Joints::zeros(),
        },
        wrist_fallbacks: 0,
    }
}

/// Runs `f` on the slide's step data.
fn with_data<T>(task: &Task, f: impl FnOnce(&StepData<'_>) -> T) -> T {
    let step = task
        .steps
        .iter()
        .find(|s| s.name == "explore_side")
        .unwrap();
    let (sensed, x_ba_start) = slide(task);
    let r = report(sensed.last().unwrap().0);
    f(&StepData {
        task,
        step,
        x_wb: &task.x_wb_nominal,
        x_ba_start: &x_ba_start,
        report: &r,
        sensed: &sensed,
    })
}

#[test]
fn a_grasp_shift_moves_the_face_not_its_yaw() {
    // A at one orientation throughout: a grasp translation moves every contact point by
    // the same R_wa e_c, so the fitted face keeps its yaw and moves one for one along its
    // normal; over the three axes, sigma = r / sqrt(3).
    let r = 0.001;
    let task = cradle(Calibration {
        grasp_translation_m: r,
        ..Calibration::default()
    });
    let u = with_data(&task, |d| estimate(d, &ExecOptions::default()).unwrap());
    let yaw = (u.x_wb.rotation * task.x_wb_nominal.rotation.inverse()).angle();
    assert!(
        yaw < 1e-9,
        "the synthetic slide lies on the nominal face: {yaw} rad"
    );
    let sys_t = u.sigma_systematic_of(EstimatedDof::NormalOffset).unwrap();
    let want = r / 3f64.sqrt();
    assert!((sys_t - want).abs() < 1e-6 * want, "{sys_t} against {want}");
    let sys_yaw = u.sigma_systematic_of(EstimatedDof::TableYaw).unwrap();
    assert!(sys_yaw < 1e-9, "{sys_yaw}");
}

#[test]
fn joint_one_turns_the_face_one_for_one() {
    // Joint 1's zero offset turns every contact point about world z through the shoulder:
    // the face's yaw follows one for one, its offset at the last contact p by n.(z x p).
    let task = cradle(Calibration {
        dh_angle_rad: 0.1f64.to_radians(),
        ..Calibration::default()
    });
    let opts = ExecOptions::default();
    with_data(&task, |d| {
        let step = d.step;
        let (plane_b, face) = face_of(&task, step).unwrap();
        let n_w = task.x_wb_nominal.rotation * plane_b.normal.into_inner();
        let p_a = contact_point_a(&task, step, d.x_ba_start).unwrap();
        let in_contact = samples_in_contact(d, &opts, &p_a, &step.direction.unwrap(), &n_w);
        assert!(
            in_contact.len() > 30,
            "{} samples in contact",
            in_contact.len()
        );
        let table_normal = Vector3::z();
        let input = SolveInput {
            d,
            in_contact: &in_contact,
            p_a: &p_a,
            face: &face,
            table_normal: &table_normal,
        };
        let nominal = solve(&input, &task.arm, &task.x_ea).unwrap();
        let readings = [
            DofReading::Rotation {
                axis_w: table_normal,
            },
            DofReading::Offset {
                face: &face,
                p_w: nominal.last,
            },
        ];
        let s = sensitivities(&task, &nominal.x_new, &readings, &|arm, x_ea| {
            solve(&input, arm, x_ea).ok().map(|s| s.x_new)
        });
        let j1 = &s
            .iter()
            .find(|(k, _, _)| *k == CalibrationParameter::DhTheta(0))
            .unwrap()
            .2;
        assert!((j1[0] - 1.0).abs() < 1e-4, "yaw per rad: {}", j1[0]);
        let want = n_w.dot(&Vector3::z().cross(&nominal.last));
        assert!(
            (j1[1] - want).abs() < 1e-4 * want.abs().max(0.05),
            "{} against {want}",
            j1[1]
        );
    });
}

#[test]
fn zero_declared_uncertainty_leaves_the_statistical_sigma_bit_for_bit() {
    let task = cradle(Calibration::default());
    let u = with_data(&task, |d| estimate(d, &ExecOptions::default()).unwrap());
    assert!(u.sigma_systematic.iter().all(|(_, s)| *s == 0.0));
    assert_eq!(u.sigma, u.sigma_statistical);
    let declared = cradle(Calibration {
        dh_length_m: 0.001,
        dh_angle_rad: 0.002,
        grasp_translation_m: 0.001,
        grasp_rotation_rad: 0.01,
    });
    let v = with_data(&declared, |d| estimate(d, &ExecOptions::default()).unwrap());
    assert_eq!(v.x_wb, u.x_wb);
    assert_eq!(v.contact_points, u.contact_points);
    assert_eq!(v.sigma_statistical, u.sigma_statistical);
    assert!(v.sigma_systematic.iter().all(|(_, s)| *s > 0.0));
}
