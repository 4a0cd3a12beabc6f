//! The contact-translation estimate (Eq. 66): one translational DOF of B along the contacted
//! plane's normal, from where a contact-seeking move stopped.

use super::contact::{contact_point_a, face_of};
use super::stages::StepData;
use super::systematic::{sigma_parts, systematic_sigmas, DofReading};
use super::{EstimatedDof, EstimationFailure, UpdateRecord};
use crate::control::StopReason;
use crate::estimate::{std_dev, translate_along_to_contact, FacePlane};
use crate::kinematics::fk;
use crate::math::{Joints, Pose};
use crate::model::ArmModel;
use crate::task::EstimatorKind;
use nalgebra::{Point3, Vector3};

/// Ticks before the stop whose spread gives the reading's sigma (50 ms at 500 Hz).
const TAIL_TICKS: usize = 25;

/// The time before the stop over which A's travel into the face is read (s): the stop
/// criteria fire well after the contact (the arm has to fall a position error behind its
/// plan at the step's slow speed), so a face that stopped A shows it still over this time.
pub(super) const STOP_TRAVEL_WINDOW_S: f64 = 0.2;

/// Moves B along the face normal so that the model touches where the move stopped.
pub(super) fn estimate(d: &StepData<'_>) -> Result<UpdateRecord, EstimationFailure> {
    let (task, step) = (d.task, d.step);
    let model = &task.arm;
    let p_a = contact_point_a(task, step, d.x_ba_start).ok_or(EstimationFailure::NoContactPoint)?;
    let (plane_b, face) = face_of(task, step).ok_or(EstimationFailure::NotAPlane)?;
    if !matches!(
        d.report.stop,
        StopReason::PositionError { .. } | StopReason::Force { .. }
    ) {
        return Err(EstimationFailure::NoContact);
    }
    let q_stop = d.report.final_state.q;
    let n_w = d.x_wb.rotation * plane_b.normal.into_inner();
    let (x_new, p, p_a_stop) = solve(d, model, &task.x_ea, &q_stop, &p_a, &n_w, &face)?;
    let contact_stop_w = |q: &Joints| (fk(model, q) * task.x_ea).transform_point(&p_a_stop).coords;
    // Spread of the contact along the normal over the last 50 ms before the stop: the
    // repeatability of the reading (encoder noise and settling).
    let tail = d.sensed.len().saturating_sub(TAIL_TICKS);
    let along: Vec<f64> = d.sensed[tail..]
        .iter()
        .map(|(q, _)| n_w.dot(&contact_stop_w(q)))
        .collect();
    let stat = [(EstimatedDof::NormalOffset, std_dev(&along))];
    // How far the touching point still moved into the face over the last 0.2 s: the face
    // stops it; something else that only slowed A (a lip it drags over) does not.
    let window = (STOP_TRAVEL_WINDOW_S / d.period_s).round() as usize;
    let stop_travel_m = d
        .sensed
        .get(d.sensed.len().saturating_sub(window + 1))
        .map(|(q, _)| n_w.dot(&(contact_stop_w(q) - contact_stop_w(&q_stop))));
    // The systematic part: the declared calibration ranges through the same reading of the
    // same stop, the offset read at the contact point.
    let readings = [DofReading::Offset {
        face: &face,
        p_w: p,
    }];
    let sys = systematic_sigmas(task, &x_new, &readings, &|arm, x_ea| {
        solve(d, arm, x_ea, &q_stop, &p_a, &n_w, &face)
            .ok()
            .map(|s| s.0)
    });
    let [sigma, sigma_statistical, sigma_systematic] = sigma_parts(&stat, &sys);
    Ok(UpdateRecord {
        step: step.name.clone(),
        estimator: EstimatorKind::ContactTranslation,
        x_wb: x_new,
        sigma,
        sigma_statistical,
        sigma_systematic,
        contact_points: vec![p],
        contact_joints: Vec::new(),
        rms_m: 0.0,
        stop_force_w: None,
        force_angle_rad: None,
        stop_travel_m,
        wall_s: 0.0,
    })
}

/// The update, the contact point (world) and A's touching point (A's frame) at the stop
/// `q_stop`, with the arm model `arm` and the grasp `x_ea` (the task's for the update;
/// perturbed ones for the systematic sigma).
fn solve(
    d: &StepData<'_>,
    arm: &ArmModel,
    x_ea: &Pose,
    q_stop: &Joints,
    p_a: &Point3<f64>,
    n_w: &Vector3<f64>,
    face: &FacePlane,
) -> Result<(Pose, Vector3<f64>, Point3<f64>), EstimationFailure> {
    // Where the features touch at the stop: the extreme point of A's feature for the sensed
    // orientation at the stop (Eqs. 58-61), not the one fixed at the start. A disk pushed
    // face-on against a wall tilts a little under the push, and its nearest rim point then
    // moves by up to r sin(tilt).
    let x_ba_stop = d.x_wb.inverse() * fk(arm, q_stop) * x_ea;
    let p_a_stop = contact_point_a(d.task, d.step, &x_ba_stop).unwrap_or(*p_a);
    let p = (fk(arm, q_stop) * x_ea).transform_point(&p_a_stop).coords;
    let x_new =
        translate_along_to_contact(d.x_wb, n_w, &p, face).map_err(EstimationFailure::Fit)?;
    Ok((x_new, p, p_a_stop))
}

#[cfg(test)]
mod tests;
