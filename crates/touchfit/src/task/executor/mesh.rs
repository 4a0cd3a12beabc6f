//! The mesh estimate (4.3.2, the dissertation's future-work estimator): the step's listed
//! DOFs of B's pose fitted to every contact pose of A that the mesh steps have gathered so
//! far, the residual of each pose the signed MTD between A there and the nearest of B's
//! convex pieces ([`PiecesDistance`]). No feature of B is assumed: a pose is a datum
//! whichever piece A touched. The step's features are used only to find the contacts in
//! the sensed data (the stop of a contact-seeking move; a slide's samples held back from
//! the planned face), as in the cradle's estimators.
//!
//! Sigma: the fit's least-squares covariance widened by the AR(1) effective sample size of
//! its residuals in time order (the samples of one touch or slide are correlated), plus the
//! task's declared calibration and grasp ranges propagated through the same fit on the same
//! joints ([`systematic_sigmas`]).

use super::contact::{contact_point_a, face_of};
use super::plane_yaw::samples_in_contact;
use super::stages::StepData;
use super::systematic::{sigma_parts, systematic_sigmas, DofReading};
use super::{EstimatedDof, EstimationFailure, ExecOptions, UpdateRecord};
use crate::control::StopReason;
use crate::estimate::{
    ar1_widening, fit_mesh, signed_distances, EstimateError, MeshDistance, MeshFitOptions,
    PiecesDistance, PoseDof,
};
use crate::kinematics::fk;
use crate::math::{Joints, Pose};
use crate::model::ArmModel;
use crate::task::EstimatorKind;
use nalgebra::Vector3;

/// Ticks at the end of a contact-seeking move whose sensed joints are contact poses (50 ms
/// at 500 Hz), taken every [`TAIL_STRIDE`]-th.
const TAIL_TICKS: usize = 25;
/// See [`TAIL_TICKS`].
const TAIL_STRIDE: usize = 5;
/// A slide's contact samples are kept at least this far apart (m, tool plate travel): the
/// fit gains nothing from the 500 Hz samples of one spot.
const SLIDE_SPACING_M: f64 = 0.002;
/// Gauss-Newton steps of each refit for the systematic sigma: it starts from the nominal
/// optimum, a model perturbation moves it by micrometres, and the first step is already
/// exact to first order.
const SYSTEMATIC_ITERATIONS: usize = 2;

/// Fits the step's DOFs of B to all mesh contacts so far (`earlier`'s and this step's).
pub(super) fn estimate(
    d: &StepData<'_>,
    opts: &ExecOptions,
    earlier: &[super::UpdateRecord],
) -> Result<UpdateRecord, EstimationFailure> {
    let (task, step) = (d.task, d.step);
    let own = step_contacts(d, opts)?;
    let mut joints: Vec<Joints> = earlier
        .iter()
        .filter(|u| u.estimator == EstimatorKind::Mesh)
        .flat_map(|u| u.contact_joints.iter().copied())
        .collect();
    joints.extend(own.iter().copied());
    let mesh_a = task
        .held
        .pieces
        .first()
        .ok_or(EstimationFailure::NoContactPoint)?;
    let distance = PiecesDistance::new(mesh_a, &task.fixed.pieces);
    let free = &step.mesh_dofs;
    let nominal = best_fit(d, &own, &joints, &distance)?;
    let x_we: Vec<Pose> = joints.iter().map(|q| fk(&task.arm, q)).collect();
    let residuals = signed_distances(&x_we, &task.x_ea, &nominal.x_wb, &|a: &Pose, b: &Pose| {
        distance.distance(a, b)
    });
    let widen = ar1_widening(&residuals);
    let sigma = nominal.estimate.sigma();
    let stat: Vec<(EstimatedDof, f64)> = free
        .iter()
        .enumerate()
        .map(|(k, &dof)| (EstimatedDof::Pose(dof), sigma[k] * widen))
        .collect();
    let readings: Vec<DofReading<'_>> = free.iter().map(|&dof| reading(dof)).collect();
    // The refits for the systematic part move the poses by the model's perturbations (a few
    // millimetres at most) from the optimum: they use only the pieces within
    // [`SYSTEMATIC_REACH_M`] of some pose there. The nearest piece alone is not enough: a
    // pose against a face that several pieces share (the sectors' outer faces) changes its
    // nearest piece under a perturbation, and the distance to the old one through its inner
    // faces is no distance to B.
    let mut near: Vec<usize> = x_we
        .iter()
        .flat_map(|x| distance.pieces_within(&(x * task.x_ea), &nominal.x_wb, SYSTEMATIC_REACH_M))
        .collect();
    near.sort_unstable();
    near.dedup();
    let near_pieces: Vec<crate::geometry::ConvexMesh> =
        near.iter().map(|&k| task.fixed.pieces[k].clone()).collect();
    let near_distance = PiecesDistance::new(mesh_a, &near_pieces);
    let sys = systematic_sigmas(task, &nominal.x_wb, &readings, &|arm, x_ea| {
        solve(
            arm,
            x_ea,
            &joints,
            &nominal.x_wb,
            free,
            &near_distance,
            Some(SYSTEMATIC_ITERATIONS),
        )
        .ok()
        .map(|f| f.x_wb)
    });
    let [sigma, sigma_statistical, sigma_systematic] = sigma_parts(&stat, &sys);
    let contact_points = own
        .iter()
        .filter_map(|q| {
            let x_wa = fk(&task.arm, q) * task.x_ea;
            distance
                .contact(&x_wa, &nominal.x_wb)
                .map(|c| c.point.coords)
        })
        .collect();
    Ok(UpdateRecord {
        step: step.name.clone(),
        estimator: EstimatorKind::Mesh,
        x_wb: nominal.x_wb,
        sigma,
        sigma_statistical,
        sigma_systematic,
        contact_points,
        contact_joints: own,
        rms_m: nominal.estimate.rms,
        stop_force_w: None,
        force_angle_rad: None,
        stop_travel_m: None,
        wall_s: 0.0,
    })
}

/// How near a piece must be to some contact pose (m) to enter the systematic refits.
const SYSTEMATIC_REACH_M: f64 = 0.01;

/// Turns about the table normal (rad) of the extra starts of [`best_fit`]: the DOF with
/// the largest stated uncertainty (20 deg), on either side.
const START_TURNS: [f64; 6] = [-0.35, -0.2, -0.1, 0.1, 0.2, 0.35];
/// A start other than the current estimate wins only with a residual below this fraction
/// of the best so far.
const START_PREFERENCE: f64 = 0.8;

/// `x` moved back onto the free DOFs: its translation and rotation relative to `x_wb` in
/// the fit's parameters (world axes, rotation through B's origin), with the components of
/// DOFs the fit does not free set to zero. A start that moved a held DOF would keep that
/// move in the result.
fn within_free(x_wb: &Pose, x: &Pose, free: &[PoseDof]) -> Pose {
    let dt = x.translation.vector - x_wb.translation.vector;
    let dr = (x.rotation * x_wb.rotation.inverse()).scaled_axis();
    let mut params = nalgebra::DVector::zeros(free.len());
    for (k, dof) in free.iter().enumerate() {
        let i = dof.index();
        params[k] = if i < 3 { dt[i] } else { dr[i - 3] };
    }
    crate::estimate::poses_from_params(x_wb, &Pose::identity(), free, &params).0
}

/// How far along the move (m) [`touching_shift`] looks for where the model touches.
const SHIFT_RANGE_M: f64 = 0.1;
/// The steps (m) of that look.
const SHIFT_STEP_M: f64 = 0.004;

/// The fit from several starts, the one with the smallest residual: the current estimate,
/// and after a contact-seeking move the estimate shifted along the move until the model
/// touches where A stopped, also turned about the table normal through that contact by
/// [`START_TURNS`]. A pose far inside the model misleads the fit from the current estimate
/// alone: the MTD of a deep overlap points out of the nearest face of the nearest piece
/// (up through the top face, say, instead of back out of the side face A touched), while
/// apart or touching it is exact; the shifted starts put the new contact at touching.
fn best_fit(
    d: &StepData<'_>,
    own: &[Joints],
    joints: &[Joints],
    distance: &PiecesDistance<'_>,
) -> Result<crate::estimate::MeshFit, EstimationFailure> {
    let task = d.task;
    let free = &d.step.mesh_dofs;
    let mut starts = vec![*d.x_wb];
    if let Some((shifted, p_w)) = touching_shift(d, own, distance) {
        starts.push(shifted);
        let turns_free = free.contains(&PoseDof::BRz);
        for turn in START_TURNS.iter().filter(|_| turns_free) {
            let about = Pose::from_parts(
                nalgebra::Translation3::from(p_w),
                nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), *turn),
            ) * Pose::translation(-p_w.x, -p_w.y, -p_w.z);
            starts.push(about * shifted);
        }
    }
    let mut best: Option<crate::estimate::MeshFit> = None;
    let mut first_error = None;
    for x0 in &starts {
        let x0 = within_free(d.x_wb, x0, free);
        let r = solve(&task.arm, &task.x_ea, joints, &x0, free, distance, None);
        match r {
            Ok(fit) => {
                // Another start must fit clearly better: where the data leave a choice,
                // the current estimate's stays.
                let better = |b: &crate::estimate::MeshFit| {
                    fit.estimate.rms < START_PREFERENCE * b.estimate.rms
                };
                if best.as_ref().is_none_or(better) {
                    best = Some(fit);
                }
            }
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    match (best, first_error) {
        (Some(b), _) => Ok(b),
        (None, Some(e)) => Err(e),
        (None, None) => Err(EstimationFailure::NoContact),
    }
}

/// After a contact-seeking move: the estimate translated along the move's direction so that
/// A at the middle of the step's contact poses just touches the model, found by bisection
/// on whether they overlap (which the MTD tells exactly even where its depth is not), and
/// A's origin there (world). `None` for other moves or when the model does not change from
/// overlapping to apart within [`SHIFT_RANGE_M`].
fn touching_shift(
    d: &StepData<'_>,
    own: &[Joints],
    distance: &PiecesDistance<'_>,
) -> Option<(Pose, Vector3<f64>)> {
    if !d.step.kind.seeks_contact() {
        return None;
    }
    let dir_w = d.x_wb.rotation * d.step.direction?;
    let q = own.get(own.len() / 2)?;
    let x_wa = fk(&d.task.arm, q) * d.task.x_ea;
    let shifted = |s: f64| nalgebra::Translation3::from(dir_w * s) * d.x_wb;
    // B moved back towards A (s < 0) overlaps it; moved on along the push, it is apart.
    // Which is true now says which way to look; the scan's steps keep every overlap it
    // evaluates shallow (a deep one's MTD may fail), and the bisection refines the step
    // where overlap turns to apart.
    let overlaps = |s: f64| {
        let dist = distance.distance(&x_wa, &shifted(s));
        dist.is_finite().then_some(dist < 0.0)
    };
    let now = overlaps(0.0)?;
    let way = if now { 1.0 } else { -1.0 };
    let mut inside = 0.0;
    let mut outside = None;
    let steps = (SHIFT_RANGE_M / SHIFT_STEP_M).ceil() as usize;
    for k in 1..=steps {
        let s = way * SHIFT_STEP_M * k as f64;
        if overlaps(s)? == now {
            inside = s;
        } else {
            outside = Some(s);
            break;
        }
    }
    let (mut lo, mut hi) = if now {
        (inside, outside?)
    } else {
        (outside?, inside)
    };
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if overlaps(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some((shifted(hi), x_wa.translation.vector))
}

/// How a DOF of B is read off an updated pose for the systematic sigma: the mesh fit's
/// parameters are world-axis translations and rotations.
fn reading(dof: PoseDof) -> DofReading<'static> {
    if dof.is_rotation() {
        DofReading::Rotation { axis_w: dof.axis() }
    } else {
        DofReading::Translation { axis_w: dof.axis() }
    }
}

/// The mesh fit of `free` from `x_wb0` to the contact `joints` through the arm model `arm`
/// and the grasp `x_ea` (the task's for the update, perturbed ones for the systematic
/// sigma), at most `iterations` Gauss-Newton steps when given.
fn solve(
    arm: &ArmModel,
    x_ea: &Pose,
    joints: &[Joints],
    x_wb0: &Pose,
    free: &[PoseDof],
    distance: &PiecesDistance<'_>,
    iterations: Option<usize>,
) -> Result<crate::estimate::MeshFit, EstimationFailure> {
    let x_we: Vec<Pose> = joints.iter().map(|q| fk(arm, q)).collect();
    let mut opts = MeshFitOptions::default();
    if let Some(n) = iterations {
        opts.gn_max_iterations = n;
    }
    fit_mesh(&x_we, x_ea, x_wb0, free, Shared(distance), &opts).map_err(EstimationFailure::Fit)
}

/// A borrowed distance for [`fit_mesh`], which takes its distance by value: the pieces'
/// MTDs are prepared once for the update and every systematic refit.
struct Shared<'a, 'm>(&'a PiecesDistance<'m>);

impl MeshDistance for Shared<'_, '_> {
    fn distance(&self, x_wa: &Pose, x_wb: &Pose) -> f64 {
        self.0.distance(x_wa, x_wb)
    }

    fn contact(&self, x_wa: &Pose, x_wb: &Pose) -> Option<crate::estimate::MeshContact> {
        self.0.contact(x_wa, x_wb)
    }

    fn has_contacts(&self) -> bool {
        self.0.has_contacts()
    }
}

/// The contact poses of this step, as sensed joints: the last [`TAIL_TICKS`] of a
/// contact-seeking move that stopped (every [`TAIL_STRIDE`]-th), or a slide's samples held
/// back from the planned face, [`SLIDE_SPACING_M`] apart.
fn step_contacts(d: &StepData<'_>, opts: &ExecOptions) -> Result<Vec<Joints>, EstimationFailure> {
    let step = d.step;
    if step.kind.seeks_contact() {
        if !matches!(
            d.report.stop,
            StopReason::PositionError { .. } | StopReason::Force { .. }
        ) {
            return Err(EstimationFailure::NoContact);
        }
        let tail = d.sensed.len().saturating_sub(TAIL_TICKS);
        let mut out: Vec<Joints> = d.sensed[tail..]
            .iter()
            .rev()
            .step_by(TAIL_STRIDE)
            .map(|(q, _)| *q)
            .collect();
        out.reverse();
        if out.is_empty() {
            out.push(d.report.final_state.q);
        }
        return Ok(out);
    }
    let p_a =
        contact_point_a(d.task, step, d.x_ba_start).ok_or(EstimationFailure::NoContactPoint)?;
    let (plane_b, _) = face_of(d.task, step).ok_or(EstimationFailure::NotAPlane)?;
    let d_b = step.direction.ok_or(EstimationFailure::NoDirection)?;
    let n_w = d.x_wb.rotation * plane_b.normal.into_inner();
    let in_contact = samples_in_contact(d, opts, &p_a, &d_b, &n_w);
    let mut out: Vec<Joints> = Vec::new();
    let mut last: Option<Vector3<f64>> = None;
    for q in in_contact {
        let at = fk(&d.task.arm, q).translation.vector;
        if last.is_none_or(|l| (at - l).norm() >= SLIDE_SPACING_M) {
            out.push(*q);
            last = Some(at);
        }
    }
    if out.is_empty() {
        return Err(EstimationFailure::Fit(EstimateError::TooFewData {
            what: "slide samples in contact",
            got: 0,
            need: 1,
        }));
    }
    Ok(out)
}

#[cfg(test)]
mod tests;
