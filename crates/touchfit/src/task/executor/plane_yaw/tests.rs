//! The plane-yaw estimate's systematic sigma on a synthetic slide (A at one orientation,
//! its rim on B's nominal side face, the plan 1 cm inside), against what rigid motions of
//! the contact points give analytically.

use super::super::stages::StepData;
use super::super::systematic::{sensitivities, DofReading};
use super::super::validation::{check, CheckInput};
use super::super::{EstimatedDof, ExecOptions, Rejection, UpdateRecord};
use super::{estimate, samples_in_contact, solve, SolveInput};
use crate::control::{FollowReport, StopReason};
use crate::kinematics::{closest_ik, fk, SampledChains, SearchMethod, SearchOptions, WamIk};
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
    slide_with(task, &|_| 0.0)
}

/// [`slide`] with the sensed contact of sample `k` (of 0..=40, 2 mm apart) `outward(k)`
/// outside the face along its normal: contacts on another feature than the face.
fn slide_with(task: &Task, outward: &dyn Fn(u32) -> f64) -> (Vec<(Joints, Joints)>, Pose) {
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
            let out = Translation3::from(n * outward(k));
            let q = joints(&(out * along * on_face));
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
    with_slide(task, slide(task), f)
}

/// Runs `f` on the step data of the slide `(sensed, x_ba_start)`.
fn with_slide<T>(
    task: &Task,
    (sensed, x_ba_start): (Vec<(Joints, Joints)>, Pose),
    f: impl FnOnce(&StepData<'_>) -> T,
) -> T {
    let step = task
        .steps
        .iter()
        .find(|s| s.name == "explore_side")
        .unwrap();
    let r = report(sensed.last().unwrap().0);
    f(&StepData {
        task,
        step,
        x_wb: &task.x_wb_nominal,
        x_ba_start: &x_ba_start,
        report: &r,
        sensed: &sensed,
        period_s: 0.002,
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
        let chains = SampledChains::new(&task.arm.dh, in_contact.iter().copied());
        let input = SolveInput {
            d,
            chains: &chains,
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

#[test]
fn contacts_from_two_faces_are_rejected_by_name() {
    // From the slide's middle on, the contact climbs a second face turned 20 deg about the
    // table normal (the side of A riding onto the face's edge): no one plane holds both
    // halves.
    let task = cradle(Calibration::default());
    let two_faces = slide_with(&task, &|k| {
        0.002 * f64::from(k.saturating_sub(20)) * 20f64.to_radians().tan()
    });
    let step = task
        .steps
        .iter()
        .find(|s| s.name == "explore_side")
        .unwrap();
    let check = |task: &Task, u: &UpdateRecord| {
        check(
            &CheckInput {
                task,
                step,
                earlier: &[],
                x_wa_start: Pose::identity(),
                check_lean: false,
            },
            u,
        )
    };
    let u = with_slide(&task, two_faces.clone(), |d| {
        estimate(d, &ExecOptions::default()).unwrap()
    });
    assert!(u.rms_m > 1e-3, "rms {} m", u.rms_m);
    assert!(check(&task, &u).is_err());
    // With the sigma gates opened, the residual names the cause.
    let mut wide = task.clone();
    wide.validation.max_sigma_m = 1.0;
    wide.validation.max_sigma_rad = std::f64::consts::PI;
    match check(&wide, &u) {
        Err(r @ Rejection::Residual { .. }) => {
            assert_eq!(r.name(), "residual");
            assert!(r.to_string().contains("do not lie on one face"), "{r}");
        }
        other => panic!("{other:?}"),
    }
    // The one-face slide passes every check.
    let good = with_data(&task, |d| estimate(d, &ExecOptions::default()).unwrap());
    assert!(good.rms_m < 1e-5, "rms {} m", good.rms_m);
    assert_eq!(check(&task, &good), Ok(()));
}

#[test]
fn an_earlier_contact_off_the_fitted_face_is_a_disagreement() {
    let task = cradle(Calibration::default());
    let step = task
        .steps
        .iter()
        .find(|s| s.name == "explore_side")
        .unwrap();
    let u = with_data(&task, |d| estimate(d, &ExecOptions::default()).unwrap());
    let (plane_b, _) = face_of(&task, step).unwrap();
    let n_w = u.x_wb.rotation * plane_b.normal.into_inner();
    let first = u.contact_points[0];
    // The guarded touch of the same face, at the slide's first contact: on the face it agrees;
    // 5 mm outside it (a touch of another feature) it does not.
    let touch = |offset: f64| UpdateRecord {
        step: "touch_side".into(),
        contact_points: vec![first + n_w * offset],
        contact_joints: Vec::new(),
        ..u.clone()
    };
    let input = |earlier: &[UpdateRecord]| {
        let i = CheckInput {
            task: &task,
            step,
            earlier,
            x_wa_start: Pose::identity(),
            check_lean: false,
        };
        check(&i, &u)
    };
    assert_eq!(input(&[touch(0.0)]), Ok(()));
    match input(&[touch(0.005)]) {
        Err(Rejection::Disagreement {
            earlier_step,
            feature,
            distance_m,
            ..
        }) => {
            assert_eq!(
                (earlier_step.as_str(), feature.as_str()),
                ("touch_side", "side_face")
            );
            assert!((distance_m - 0.005).abs() < 1e-6, "{distance_m}");
        }
        other => panic!("{other:?}"),
    }
    // A contact on another feature of B is not compared with this face.
    let other = UpdateRecord {
        step: "slide_in".into(),
        contact_points: vec![first + n_w * 0.05],
        contact_joints: Vec::new(),
        ..u.clone()
    };
    assert_eq!(input(&[other]), Ok(()));
}
