//! Every estimate checked before it is used (`[validation]`): its sigmas against what the
//! goal needs, a plane fit's residual against one face's scatter, earlier contacts on the
//! same feature against the face as now estimated, and a contact stop's Eq. 22 force against
//! the push into the assumed face. A failed check names itself ([`Rejection`]); the
//! executor then ends the run instead of planning from a model its own data contradict.

use super::contact::face_of;
use super::{Rejection, UpdateRecord};
use crate::math::Pose;
use crate::task::{EstimatorKind, Feature, Step, Task};
use nalgebra::{Point3, Vector3};

/// What a check needs besides the update: the task, the step, the updates before it (that
/// are still in force), A's world pose where the step started and whether to check the lean.
pub(super) struct CheckInput<'a> {
    pub(super) task: &'a Task,
    pub(super) step: &'a Step,
    pub(super) earlier: &'a [UpdateRecord],
    pub(super) x_wa_start: Pose,
    pub(super) check_lean: bool,
}

/// How far the held part's body leans away from the step's face of B as `x_wb` places it,
/// with A at `x_wa` (rad; negative: towards the face); `None` unless A's feature is a
/// circle (a rim) and B's a plane. The body lies on the side of the circle where the held
/// part's centroid is.
pub(super) fn lean(task: &Task, step: &Step, x_wb: &Pose, x_wa: &Pose) -> Option<f64> {
    let Some(Feature::Circle(rim)) = task.feature_a(step.feature_a.as_deref()?) else {
        return None;
    };
    let (plane_b, _) = face_of(task, step)?;
    let axis = rim.axis.into_inner();
    let to_body = super::held_centroid(task) - rim.center;
    let body_a = if to_body.dot(&axis) >= 0.0 {
        axis
    } else {
        -axis
    };
    let body_w = x_wa.rotation * body_a;
    let out_w = x_wb.rotation * plane_b.normal.into_inner();
    Some(body_w.dot(&out_w).clamp(-1.0, 1.0).asin())
}

/// The angle between `force` (exerted by the arm, world) and the push into the step's
/// feature of B as `x_wb` places it (rad); `None` when the feature is not a plane. A zero
/// force is pi: it pushes nowhere.
pub(super) fn force_angle(
    task: &Task,
    step: &Step,
    x_wb: &Pose,
    force: &Vector3<f64>,
) -> Option<f64> {
    let (plane_b, _) = face_of(task, step)?;
    let inward = -(x_wb.rotation * plane_b.normal.into_inner());
    let n = force.norm();
    Some(if n > 0.0 {
        (force.dot(&inward) / n).clamp(-1.0, 1.0).acos()
    } else {
        std::f64::consts::PI
    })
}

/// `v <= limit`, false when `v` is NaN: a value that is not a number passes no check.
pub(super) fn at_most(v: f64, limit: f64) -> bool {
    v <= limit
}

/// Checks `u` in order: sigmas, residual, agreement with earlier contacts, the lean (when
/// asked), the stop's force.
pub(super) fn check(i: &CheckInput<'_>, u: &UpdateRecord) -> Result<(), Rejection> {
    let v = &i.task.validation;
    for &(dof, sigma) in &u.sigma {
        let limit = if dof.is_rotation() {
            v.max_sigma_rad
        } else {
            v.max_sigma_m
        };
        // NaN fails too: a sigma that is not a number vouches for nothing.
        if !at_most(sigma, limit) {
            return Err(Rejection::Sigma { dof, sigma, limit });
        }
    }
    let fits_many = matches!(u.estimator, EstimatorKind::PlaneYaw | EstimatorKind::Mesh);
    if fits_many && !at_most(u.rms_m, v.max_rms_m) {
        return Err(Rejection::Residual {
            rms_m: u.rms_m,
            limit_m: v.max_rms_m,
        });
    }
    if u.estimator == EstimatorKind::Mesh {
        // The mesh fit assumes no feature of B: its residual is every contact's, the
        // agreement of earlier contacts is in it, and a stop's force has no assumed face
        // to point into; it must still show a contact.
        if i.step.kind.seeks_contact() {
            weak_force(i, u)?;
        }
        return Ok(());
    }
    agreement(i, &u.x_wb)?;
    // The lean concerns a face explored with the rim (a guarded touch, a slide): a body
    // leaning towards the face touches its edge instead. An insertion lays A into or onto
    // B by design, its body along the feature (a cylinder put down lies on the groove's
    // floor with a lean of about zero), so its lean is not checked.
    if i.check_lean && !i.step.kind.is_insertion() {
        if let Some(lean_rad) = lean(i.task, i.step, &u.x_wb, &i.x_wa_start) {
            let limit = v.min_lean;
            if !at_most(limit, lean_rad) {
                return Err(Rejection::Lean {
                    feature: i.step.feature_b.clone().unwrap_or_default(),
                    lean_rad,
                    limit_rad: limit,
                });
            }
        }
    }
    if u.estimator == EstimatorKind::ContactTranslation {
        force_direction(i, u)?;
        stop_travel(i, u)?;
    }
    Ok(())
}

/// The touching point stood (nearly) still on the assumed face over the last 0.2 s before
/// the stop: it moved at most the step's `estimate.max_stop_travel` into it.
fn stop_travel(i: &CheckInput<'_>, u: &UpdateRecord) -> Result<(), Rejection> {
    let (Some(travel_m), Some(limit_m)) = (u.stop_travel_m, i.step.max_stop_travel) else {
        return Ok(());
    };
    if at_most(travel_m, limit_m) {
        Ok(())
    } else {
        Err(Rejection::StopTravel {
            feature: i.step.feature_b.clone().unwrap_or_default(),
            travel_m,
            limit_m,
        })
    }
}

/// Every earlier update's contacts on this step's feature of B lie on that face as `x_wb`
/// places it, within `max_disagreement_m`.
fn agreement(i: &CheckInput<'_>, x_wb: &Pose) -> Result<(), Rejection> {
    let Some(feature) = i.step.feature_b.as_deref() else {
        return Ok(());
    };
    let Some((plane_b, _)) = face_of(i.task, i.step) else {
        return Ok(());
    };
    let plane_w = plane_b.transformed(x_wb);
    let limit = i.task.validation.max_disagreement_m;
    for earlier in i.earlier {
        let same_face = i
            .task
            .step_named(&earlier.step)
            .is_some_and(|s| s.feature_b.as_deref() == Some(feature));
        if !same_face {
            continue;
        }
        for p in &earlier.contact_points {
            let distance = plane_w.signed_distance(&Point3::from(*p)).abs();
            if !at_most(distance, limit) {
                return Err(Rejection::Disagreement {
                    earlier_step: earlier.step.clone(),
                    feature: feature.to_string(),
                    distance_m: distance,
                    limit_m: limit,
                });
            }
        }
    }
    Ok(())
}

/// The stop's Eq. 22 force, when it is at least `min_stop_force_n` (a contact's).
fn weak_force(i: &CheckInput<'_>, u: &UpdateRecord) -> Result<Vector3<f64>, Rejection> {
    let force = u.stop_force_w.ok_or(Rejection::NoForce)?;
    let limit_n = i.task.validation.min_stop_force_n;
    let force_n = force.norm();
    if at_most(limit_n, force_n) {
        Ok(force)
    } else {
        Err(Rejection::WeakForce { force_n, limit_n })
    }
}

/// The force at the stop is a contact force (at least `min_stop_force_n`) and pushes into
/// the assumed face: within `max_force_angle` of the face's inward normal as `x_wb` places it.
fn force_direction(i: &CheckInput<'_>, u: &UpdateRecord) -> Result<(), Rejection> {
    let force = weak_force(i, u)?;
    let Some(angle) = force_angle(i.task, i.step, &u.x_wb, &force) else {
        return Ok(());
    };
    let feature = i.step.feature_b.clone().unwrap_or_default();
    let v = &i.task.validation;
    let force_n = force.norm();
    let limit = v.max_force_angle;
    if angle <= limit {
        Ok(())
    } else {
        Err(Rejection::ForceDirection {
            feature,
            force_n,
            angle_rad: angle,
            limit_rad: limit,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::EstimatedDof;
    use std::path::Path;

    fn cradle() -> Task {
        Task::from_file(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml"))
            .unwrap()
    }

    fn touch_update(task: &Task) -> UpdateRecord {
        UpdateRecord {
            step: "touch_side".into(),
            estimator: EstimatorKind::ContactTranslation,
            x_wb: task.x_wb_nominal,
            sigma: vec![(EstimatedDof::NormalOffset, 0.0015)],
            sigma_statistical: vec![(EstimatedDof::NormalOffset, 1e-5)],
            sigma_systematic: vec![(EstimatedDof::NormalOffset, 0.0015)],
            contact_points: vec![Vector3::new(0.335, 0.055, -0.01)],
            contact_joints: Vec::new(),
            rms_m: 0.0,
            stop_force_w: None,
            force_angle_rad: None,
            stop_travel_m: None,
            wall_s: 0.0,
        }
    }

    /// A check of the step's first update (no earlier ones), A starting at `x_wa_start`.
    fn first<'a>(
        task: &'a Task,
        step: &'a Step,
        x_wa_start: Pose,
        check_lean: bool,
    ) -> CheckInput<'a> {
        CheckInput {
            task,
            step,
            earlier: &[],
            x_wa_start,
            check_lean,
        }
    }

    #[test]
    fn a_stop_pushed_back_from_the_side_is_another_feature() {
        let task = cradle();
        let step = task.steps.iter().find(|s| s.name == "touch_side").unwrap();
        // The side face's outward normal is B's -x, world -x at the nominal pose: the arm
        // pushes along world +x into it.
        let run = |f: Option<Vector3<f64>>| {
            let i = first(&task, step, Pose::identity(), false);
            let u = UpdateRecord {
                stop_force_w: f,
                ..touch_update(&task)
            };
            check(&i, &u)
        };
        assert_eq!(run(Some(Vector3::new(20.0, 0.0, 0.0))), Ok(()));
        let off = |n: f64, deg: f64| {
            Vector3::new(n * deg.to_radians().cos(), n * deg.to_radians().sin(), 0.0)
        };
        // Up to the default 50 deg off the push the stop is the face's.
        assert_eq!(run(Some(off(3.5, 49.9))), Ok(()));
        assert!(run(Some(off(3.5, 50.1))).is_err());
        // Below 1 N no contact force was sensed at all.
        assert_eq!(run(Some(off(1.01, 10.0))), Ok(()));
        match run(Some(off(0.6, 10.0))) {
            Err(r @ Rejection::WeakForce { .. }) => assert_eq!(r.name(), "weak-force"),
            other => panic!("{other:?}"),
        }
        // 75 deg off the push at 20 N: another feature stopped A.
        let side = off(20.0, 75.0);
        match run(Some(side)) {
            Err(Rejection::ForceDirection {
                feature, angle_rad, ..
            }) => {
                assert_eq!(feature, "side_face");
                assert!((angle_rad.to_degrees() - 75.0).abs() < 1e-9);
            }
            other => panic!("{other:?}"),
        }
        // Pulling away from the face is no contact with it at all.
        assert!(run(Some(Vector3::new(-20.0, 0.0, 0.0))).is_err());
        assert_eq!(run(None), Err(Rejection::NoForce));
    }

    #[test]
    fn a_sigma_over_its_gate_or_not_a_number_is_rejected() {
        let task = cradle();
        let step = task.steps.iter().find(|s| s.name == "touch_side").unwrap();
        let i = first(&task, step, Pose::identity(), false);
        for (sigma, ok) in [(0.0039, true), (0.0041, false), (f64::NAN, false)] {
            let u = UpdateRecord {
                sigma: vec![(EstimatedDof::NormalOffset, sigma)],
                stop_force_w: Some(Vector3::new(20.0, 0.0, 0.0)),
                ..touch_update(&task)
            };
            match check(&i, &u) {
                Ok(()) => assert!(ok, "{sigma}"),
                Err(r) => {
                    assert!(!ok, "{sigma}: {r}");
                    assert_eq!(r.name(), "sigma");
                }
            }
        }
    }

    #[test]
    fn a_slide_in_that_crept_on_into_the_back_wall_is_rejected_where_the_step_asks() {
        let task = cradle();
        let slide = task.step_named("slide_in").unwrap();
        let limit = slide
            .max_stop_travel
            .expect("the cradle's slide-in sets it");
        // The back wall's outward normal is B's -z, world -z at the nominal pose: the arm
        // pushes along world +z into it.
        let x_wa_start = task.x_wb_nominal * task.step_named("over_slot").unwrap().target.unwrap();
        let at = |step: &Step, travel: Option<f64>| {
            let u = UpdateRecord {
                step: step.name.clone(),
                stop_force_w: Some(task.x_wb_nominal.rotation * Vector3::new(0.0, 0.0, 8.0)),
                stop_travel_m: travel,
                contact_points: Vec::new(),
                ..touch_update(&task)
            };
            check(&first(&task, step, x_wa_start, true), &u)
        };
        assert_eq!(at(slide, Some(0.0)), Ok(()));
        assert_eq!(at(slide, Some(limit - 1e-6)), Ok(()));
        // Pulled back by the compliance as the push built up: no creep into the wall.
        assert_eq!(at(slide, Some(-0.002)), Ok(()));
        assert_eq!(at(slide, None), Ok(()));
        match at(slide, Some(0.002)) {
            Err(r @ Rejection::StopTravel { .. }) => {
                assert_eq!(r.name(), "stop-travel");
                assert_eq!(
                    r,
                    Rejection::StopTravel {
                        feature: "back_wall".into(),
                        travel_m: 0.002,
                        limit_m: limit
                    }
                );
                assert!(r.to_string().contains("2.00 mm"), "{r}");
            }
            other => panic!("{other:?}"),
        }
        assert!(at(slide, Some(f64::NAN)).is_err());
        // The guarded touch, pushed sideways against the rim, does not ask: its wrist yields.
        let touch = task.step_named("touch_side").unwrap();
        assert_eq!(touch.max_stop_travel, None);
        let u = UpdateRecord {
            stop_force_w: Some(Vector3::new(20.0, 0.0, 0.0)),
            stop_travel_m: Some(0.004),
            ..touch_update(&task)
        };
        let i = first(&task, touch, Pose::identity(), false);
        assert_eq!(check(&i, &u), Ok(()));
    }

    #[test]
    fn the_rims_lean_follows_the_faces_turn() {
        use nalgebra::UnitQuaternion;
        let task = cradle();
        let explore = task.step_named("explore_side").unwrap();
        let far = task.step_named("explore_far").unwrap();
        // The approach holds A 70 deg from the side face's normal: the body leans 20 deg
        // away from the face (analytic: 90 - 70).
        let x_wa = task.x_wb_nominal * task.steps[0].target.unwrap();
        let lean_at = |step: &Step, turn_deg: f64| {
            let mut x_wb = task.x_wb_nominal;
            x_wb.rotation =
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn_deg.to_radians())
                    * x_wb.rotation;
            lean(&task, step, &x_wb, &x_wa).unwrap().to_degrees()
        };
        assert!((lean_at(explore, 0.0) - 20.0).abs() < 1e-9);
        // B turned towards A about the table normal takes the lean away degree for degree;
        // past 20 deg the body leans towards the face. The far face's lean grows instead.
        for turn in [-25.0, -10.0, 5.0, 20.0, 25.0] {
            assert!(
                (lean_at(explore, turn) - (20.0 - turn)).abs() < 1e-9,
                "{turn}"
            );
            assert!((lean_at(far, turn) - (turn - 20.0)).abs() < 1e-9, "{turn}");
        }
        // Not a rim on a plane: no lean.
        let over = task.step_named("over_slot").unwrap();
        assert_eq!(lean(&task, over, &task.x_wb_nominal, &x_wa), None);
    }

    #[test]
    fn a_face_turned_towards_the_side_is_rejected_only_when_the_lean_is_checked() {
        use nalgebra::UnitQuaternion;
        let task = cradle();
        let step = task.step_named("explore_side").unwrap();
        let x_wa_start = task.x_wb_nominal * task.steps[0].target.unwrap();
        let mut u = touch_update(&task);
        u.step = step.name.clone();
        u.estimator = EstimatorKind::PlaneYaw;
        u.contact_points.clear();
        u.sigma = vec![(EstimatedDof::TableYaw, 0.001)];
        u.x_wb.rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 25f64.to_radians())
            * u.x_wb.rotation;
        let at = |check_lean| check(&first(&task, step, x_wa_start, check_lean), &u);
        assert_eq!(at(false), Ok(()));
        match at(true) {
            Err(r @ Rejection::Lean { lean_rad, .. }) => {
                assert!((lean_rad.to_degrees() + 5.0).abs() < 1e-9);
                assert_eq!(r.name(), "lean");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_mesh_update_is_gated_by_sigma_residual_and_force_but_assumes_no_face() {
        use crate::estimate::PoseDof;
        let task = Task::from_file(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/peg_board.toml"),
        )
        .unwrap();
        let step = task.step_named("touch_top").unwrap();
        assert!(step.kind.seeks_contact());
        let mesh_update =
            |sigma_z: f64, sigma_rx: f64, rms_m: f64, f: Option<Vector3<f64>>| UpdateRecord {
                step: step.name.clone(),
                estimator: EstimatorKind::Mesh,
                x_wb: task.x_wb_nominal,
                sigma: vec![
                    (EstimatedDof::Pose(PoseDof::BTz), sigma_z),
                    (EstimatedDof::Pose(PoseDof::BRx), sigma_rx),
                ],
                sigma_statistical: Vec::new(),
                sigma_systematic: Vec::new(),
                contact_points: vec![Vector3::new(0.45, 0.0, -0.12)],
                contact_joints: Vec::new(),
                rms_m,
                stop_force_w: f,
                force_angle_rad: None,
                stop_travel_m: None,
                wall_s: 0.0,
            };
        // An earlier update whose contacts lie 5 cm off the top face as this estimate places
        // it: the agreement check is the plane fits', not the mesh fit's (its residual has
        // every contact in it).
        let earlier = UpdateRecord {
            step: "touch_top_b".into(),
            contact_points: vec![Vector3::new(0.45, 0.0, -0.07)],
            ..mesh_update(0.001, 0.001, 1e-4, Some(Vector3::new(0.0, 0.0, -10.0)))
        };
        let i = CheckInput {
            task: &task,
            step,
            earlier: std::slice::from_ref(&earlier),
            x_wa_start: Pose::identity(),
            check_lean: true,
        };
        let down = Some(Vector3::new(0.0, 0.0, -10.0));
        let run = |u: UpdateRecord| check(&i, &u);
        assert_eq!(run(mesh_update(0.001, 0.001, 1e-4, down)), Ok(()));
        // Any direction of a contact force will do: no face is assumed, even one pulling up.
        let up = Some(Vector3::new(3.0, 0.0, 8.0));
        assert_eq!(run(mesh_update(0.001, 0.001, 1e-4, up)), Ok(()));
        // Translations against 4 mm, rotations against 1 deg; NaN passes neither.
        let one_deg = 1f64.to_radians();
        assert_eq!(run(mesh_update(0.0039, 0.99 * one_deg, 1e-4, down)), Ok(()));
        for (sz, srx, dof) in [
            (0.0041, 0.001, PoseDof::BTz),
            (f64::NAN, 0.001, PoseDof::BTz),
            (0.001, 1.01 * one_deg, PoseDof::BRx),
            (0.001, f64::NAN, PoseDof::BRx),
        ] {
            match run(mesh_update(sz, srx, 1e-4, down)) {
                Err(Rejection::Sigma { dof: d, .. }) => assert_eq!(d, EstimatedDof::Pose(dof)),
                other => panic!("{sz} {srx}: {other:?}"),
            }
        }
        // The fit's RMS residual against 1 mm.
        match run(mesh_update(0.001, 0.001, 0.0011, down)) {
            Err(r @ Rejection::Residual { .. }) => assert_eq!(r.name(), "residual"),
            other => panic!("{other:?}"),
        }
        assert_eq!(
            run(mesh_update(0.001, 0.001, f64::NAN, down)).map_err(|r| r.name()),
            Err("residual")
        );
        // A contact-seeking step must still show a contact at its stop.
        assert_eq!(
            run(mesh_update(0.001, 0.001, 1e-4, None)),
            Err(Rejection::NoForce)
        );
        match run(mesh_update(
            0.001,
            0.001,
            1e-4,
            Some(Vector3::new(0.0, 0.0, -0.5)),
        )) {
            Err(r @ Rejection::WeakForce { .. }) => assert_eq!(r.name(), "weak-force"),
            other => panic!("{other:?}"),
        }
    }
}
