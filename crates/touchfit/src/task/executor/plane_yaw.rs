//! The plane-yaw estimate (Eqs. 64, 67): a point-to-plane fit of a slide's contact points
//! with the table normal as an orthogonality constraint, then B turned about the table
//! normal with the contact-preserving translation.

use super::contact::{contact_point_a, face_of};
use super::stages::StepData;
use super::systematic::{sigma_parts, systematic_sigmas, DofReading};
use super::{EstimatedDof, EstimationFailure, ExecOptions, UpdateRecord};
use crate::estimate::{
    ar1_widening, fit_plane_orthogonal, update_from_plane_fit, FacePlane, PlaneFit,
};
use crate::kinematics::{fk, SampledChains};
use crate::math::{Joints, Pose};
use crate::model::ArmModel;
use crate::task::EstimatorKind;
use nalgebra::{Point3, Vector3};

/// Fits the face and turns B to it.
pub(super) fn estimate(
    d: &StepData<'_>,
    opts: &ExecOptions,
) -> Result<UpdateRecord, EstimationFailure> {
    let (task, step) = (d.task, d.step);
    let p_a = contact_point_a(task, step, d.x_ba_start).ok_or(EstimationFailure::NoContactPoint)?;
    let (plane_b, face) = face_of(task, step).ok_or(EstimationFailure::NotAPlane)?;
    let d_b = step.direction.ok_or(EstimationFailure::NoDirection)?;
    let n_w = d.x_wb.rotation * plane_b.normal.into_inner();
    let in_contact = samples_in_contact(d, opts, &p_a, &d_b, &n_w);
    let table_normal = Vector3::z();
    // The samples' chains on the task's arm, kept for the perturbed arms of the systematic
    // sigma (each differs in one DH row, or only in the grasp).
    let chains = SampledChains::new(&task.arm.dh, in_contact.iter().copied());
    let input = SolveInput {
        d,
        chains: &chains,
        p_a: &p_a,
        face: &face,
        table_normal: &table_normal,
    };
    let nominal = solve(&input, &task.arm, &task.x_ea)?;
    let Solved {
        points,
        fit,
        last,
        x_new,
        sigma_angle,
    } = nominal;
    let residuals: Vec<f64> = points.iter().map(|p| fit.signed_distance(p)).collect();
    let rms = (residuals.iter().map(|r| r * r).sum::<f64>() / residuals.len() as f64).sqrt();
    // The least-squares covariance assumes independent residuals; along a slide they are not
    // (the part's small tracking wobble, friction), so the sigmas are widened by the AR(1)
    // effective sample size of the residuals in time order.
    let widen = ar1_widening(&residuals);
    let stat = [
        (EstimatedDof::TableYaw, sigma_angle * widen),
        (
            EstimatedDof::NormalOffset,
            fit.offset_sigma_at(&last) * widen,
        ),
    ];
    // The systematic part: the declared calibration ranges through the same fit on the
    // same samples; the offset is read at the last contact point, where the update keeps
    // the face in contact and where the statistical offset sigma is evaluated.
    let readings = [
        DofReading::Rotation {
            axis_w: table_normal,
        },
        DofReading::Offset {
            face: &face,
            p_w: last,
        },
    ];
    let sys = systematic_sigmas(task, &x_new, &readings, &|arm, x_ea| {
        solve(&input, arm, x_ea).ok().map(|s| s.x_new)
    });
    let [sigma, sigma_statistical, sigma_systematic] = sigma_parts(&stat, &sys);
    Ok(UpdateRecord {
        step: step.name.clone(),
        estimator: EstimatorKind::PlaneYaw,
        x_wb: x_new,
        sigma,
        sigma_statistical,
        sigma_systematic,
        contact_points: points,
        contact_joints: Vec::new(),
        rms_m: rms,
        stop_force_w: None,
        force_angle_rad: None,
        stop_travel_m: None,
        wall_s: 0.0,
    })
}

/// What the fit needs besides the model: the step's data, the chains of the samples in
/// contact, the contact point fixed at the start (the fallback), the face and the table
/// normal.
struct SolveInput<'a> {
    d: &'a StepData<'a>,
    chains: &'a SampledChains,
    p_a: &'a Point3<f64>,
    face: &'a FacePlane,
    table_normal: &'a Vector3<f64>,
}

/// The fit's outcome.
struct Solved {
    points: Vec<Vector3<f64>>,
    fit: PlaneFit,
    last: Vector3<f64>,
    x_new: Pose,
    sigma_angle: f64,
}

/// The contact points of the samples and the fit through them, with the arm model `arm`
/// and the grasp `x_ea` (the task's for the update; perturbed ones for the systematic
/// sigma).
fn solve(i: &SolveInput<'_>, arm: &ArmModel, x_ea: &Pose) -> Result<Solved, EstimationFailure> {
    let (task, step, d) = (i.d.task, i.d.step, i.d);
    // Each sample's contact point is the extreme point of A's feature towards the face for
    // that sample's sensed orientation (Eqs. 58-61): the part tilts and yaws a little under
    // the torque-limited wrist as it slides, and a point fixed in A's frame would drift
    // along the rim. The face's direction comes from the estimate, so the fit runs twice:
    // on the prior's normal, then on the fitted one (A's poses, the same for both, are
    // computed once).
    let x_was: Vec<Pose> = i
        .chains
        .tool_frames(&arm.dh)
        .iter()
        .map(|x_we| x_we.to_pose() * x_ea)
        .collect();
    let points_for = |x_wb_n: &Pose| -> Vec<Vector3<f64>> {
        let x_bw = x_wb_n.inverse();
        x_was
            .iter()
            .map(|x_wa| {
                let p = contact_point_a(task, step, &(x_bw * x_wa)).unwrap_or(*i.p_a);
                x_wa.transform_point(&p).coords
            })
            .collect()
    };
    let mut x_prior = *d.x_wb;
    let mut solved = None;
    for _pass in 0..2 {
        let points = points_for(&x_prior);
        let fit = fit_plane_orthogonal(&points, &[*i.table_normal], None)
            .map_err(EstimationFailure::Fit)?;
        let last = *points.last().expect("the fit needs points");
        let (x_new, _angle, sigma_angle) =
            update_from_plane_fit(d.x_wb, i.face, &fit, i.table_normal, &last)
                .map_err(EstimationFailure::Fit)?;
        x_prior = x_new;
        solved = Some(Solved {
            points,
            fit,
            last,
            x_new,
            sigma_angle,
        });
    }
    Ok(solved.expect("the loop runs at least once"))
}

/// The sensed samples in contact with the face. Without a force sensor contact shows as the
/// part being held back from its plan: the planned path runs `penetration` inside the face,
/// and while the face blocks the part the sensed contact point stays outside the planned one
/// along the face normal (back-drivability, 3.3). Samples of the press-in (by planned
/// progress along the slide) and samples where the part tracks its plan (contact lost) are
/// left out.
pub(super) fn samples_in_contact<'a>(
    d: &StepData<'a>,
    opts: &ExecOptions,
    p_a: &Point3<f64>,
    d_b: &Vector3<f64>,
    n_w: &Vector3<f64>,
) -> Vec<&'a Joints> {
    let task = d.task;
    let contact_w = |x_we: &Pose| (x_we * task.x_ea).transform_point(p_a).coords;
    let start_b = d.x_ba_start.translation.vector;
    let held_back = opts.contact_fraction * d.step.penetration;
    let x_bw = d.x_wb.inverse();
    d.sensed
        .iter()
        .filter(|(q, q_plan)| {
            // The plan's forward kinematics once, for the progress and the contact point.
            let x_we_plan = fk(&task.arm, q_plan);
            let x_ba_plan = x_bw * x_we_plan * task.x_ea;
            let progress = (x_ba_plan.translation.vector - start_b).dot(d_b);
            progress > opts.slide_settle_m
                && (contact_w(&fk(&task.arm, q)) - contact_w(&x_we_plan)).dot(n_w) > held_back
        })
        .map(|(q, _)| q)
        .collect()
}

#[cfg(test)]
mod tests;
