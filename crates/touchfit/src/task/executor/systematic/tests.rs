//! The propagation against synthetic updates whose sensitivities are known exactly.

use super::{sensitivities, sigma_parts, systematic_sigmas, total, DofReading};
use crate::estimate::FacePlane;
use crate::math::Pose;
use crate::task::calibration::CalibrationParameter;
use crate::task::{Calibration, EstimatedDof, Task};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use std::path::Path;

fn cradle() -> Task {
    Task::from_file(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml")).unwrap()
}

/// An "estimate" that turns B about z by twice joint 1's zero offset and moves it along x
/// by three times the grasp's x translation (A's x is the tool plate's x in the cradle's
/// grasp, a half turn about x). The face x = 0 read at p = (0, 0.3, 0) then moves along its
/// normal by 3 per m of grasp, and by 2 (n . (z x p)) = -0.6 per rad of joint 1.
fn synthetic(task: &Task) -> impl Fn(&crate::model::ArmModel, &Pose) -> Option<Pose> + '_ {
    move |arm, x_ea| {
        let yaw = 2.0 * (arm.dh[0].theta_offset - task.arm.dh[0].theta_offset);
        let t = 3.0 * (x_ea.translation.x - task.x_ea.translation.x);
        Some(Pose::from_parts(
            Translation3::new(t, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        ))
    }
}

#[test]
fn slopes_and_sigmas_of_a_known_linear_update() {
    let mut task = cradle();
    task.calibration = Calibration {
        dh_length_m: 0.001,
        dh_angle_rad: 0.1f64.to_radians(),
        grasp_translation_m: 0.001,
        grasp_rotation_rad: 0.5f64.to_radians(),
    };
    let face = FacePlane::from_point(&Vector3::x(), &Vector3::zeros()).unwrap();
    let readings = [
        DofReading::Rotation {
            axis_w: Vector3::z(),
        },
        DofReading::Offset {
            face: &face,
            p_w: Vector3::new(0.0, 0.3, 0.0),
        },
    ];
    let solve = synthetic(&task);
    let s = sensitivities(&task, &Pose::identity(), &readings, &solve);
    assert_eq!(s.len(), 4 * 7 + 6);
    for (p, _, slopes) in &s {
        let want = match p {
            CalibrationParameter::DhTheta(0) => [2.0, -0.6],
            CalibrationParameter::GraspTranslation(0) => [0.0, 3.0],
            _ => [0.0, 0.0],
        };
        for k in 0..2 {
            // A central difference of a turn by a finite angle: sin(h)/h is 1 - h^2/6.
            assert!((slopes[k] - want[k]).abs() < 1e-5, "{p:?}: {slopes:?}");
        }
    }
    let sys = systematic_sigmas(&task, &Pose::identity(), &readings, &solve);
    // A uniform range [-r, r] has sigma r / sqrt(3).
    let want = [
        2.0 * task.calibration.dh_angle_rad / 3f64.sqrt(),
        (0.6 * task.calibration.dh_angle_rad).hypot(3.0 * 0.001) / 3f64.sqrt(),
    ];
    for k in 0..2 {
        assert!(
            (sys[k] - want[k]).abs() < 1e-5 * want[k],
            "{sys:?} against {want:?}"
        );
    }
}

#[test]
fn nothing_declared_nothing_systematic() {
    let task = cradle();
    let mut task = task;
    task.calibration = Calibration::default();
    let readings = [DofReading::Rotation {
        axis_w: Vector3::z(),
    }];
    let solve = synthetic(&task);
    assert!(sensitivities(&task, &Pose::identity(), &readings, &solve).is_empty());
    assert_eq!(
        systematic_sigmas(&task, &Pose::identity(), &readings, &solve),
        vec![0.0]
    );
    // The total of a zero systematic part is the statistical sigma, bit for bit.
    for s in [1e-7, 0.1 + 0.2, 3.3e-5, f64::MIN_POSITIVE] {
        assert_eq!(total(s, 0.0).to_bits(), s.to_bits());
    }
    assert_eq!(total(3.0, 4.0), 5.0);
    let [t, st, sy] = sigma_parts(&[(EstimatedDof::TableYaw, 3.0)], &[4.0]);
    assert_eq!(t, vec![(EstimatedDof::TableYaw, 5.0)]);
    assert_eq!(st, vec![(EstimatedDof::TableYaw, 3.0)]);
    assert_eq!(sy, vec![(EstimatedDof::TableYaw, 4.0)]);
}

#[test]
fn a_failing_side_falls_back_to_the_other() {
    let mut task = cradle();
    task.calibration = Calibration {
        grasp_translation_m: 0.001,
        ..Calibration::default()
    };
    let face = FacePlane::from_point(&Vector3::x(), &Vector3::zeros()).unwrap();
    let readings = [DofReading::Offset {
        face: &face,
        p_w: Vector3::zeros(),
    }];
    let nominal_x = task.x_ea.translation.x;
    let one_sided = |_: &crate::model::ArmModel, x_ea: &Pose| {
        let t = 3.0 * (x_ea.translation.x - nominal_x);
        (t >= 0.0).then(|| Pose::translation(t, 0.0, 0.0))
    };
    let s = sensitivities(&task, &Pose::identity(), &readings, &one_sided);
    let x = s
        .iter()
        .find(|(p, _, _)| *p == CalibrationParameter::GraspTranslation(0))
        .unwrap();
    assert!((x.2[0] - 3.0).abs() < 1e-9, "{:?}", x.2);
    let never = |_: &crate::model::ArmModel, _: &Pose| None;
    assert!(systematic_sigmas(&task, &Pose::identity(), &readings, &never)[0].is_nan());
}
