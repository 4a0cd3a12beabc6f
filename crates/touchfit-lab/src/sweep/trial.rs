//! One sweep trial: the task with and without estimation on one drawn pose of B.

use super::draw::{true_pose, Draw};
use crate::breakdown::classify;
use crate::run::{run, RunOptions, RunOutcome};
use crate::seat::seated_at_depth;
use crate::LabError;
use serde::{Deserialize, Serialize};
use std::time::Instant;
use touchfit::task::{EstimatedDof, EstimatorKind, Task, Truth};
use touchfit_sim::PlantProfile;

/// One finished trial: a row of sweep.csv.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrialRow {
    /// Trial index.
    pub trial: usize,
    /// Simulator seed.
    pub sim_seed: u64,
    /// Offset in world x (m).
    pub dx_m: f64,
    /// Offset in world y (m).
    pub dy_m: f64,
    /// Offset distance (m).
    pub offset_m: f64,
    /// Rotation about the table normal (deg, signed).
    pub angle_deg: f64,
    /// Seated with estimation.
    pub seated_estimation: bool,
    /// Seated without estimation.
    pub seated_nominal: bool,
    /// Why not, with estimation (empty when seated).
    pub failure_estimation: String,
    /// Why not, without estimation.
    pub failure_nominal: String,
    /// Cause of the estimation run's failure (empty when seated), see
    /// [`Breakdown`](crate::Breakdown).
    pub breakdown: String,
    /// Final estimate's translation error in the table plane (m).
    pub estimate_error_m: f64,
    /// Final estimate's rotation error about the table normal (deg).
    pub estimate_error_deg: f64,
    /// Sigma of the estimated rotation about the table normal (deg; NaN if none).
    pub sigma_rz_deg: f64,
    /// Sigma of the side face's offset along its normal (m; NaN if none).
    pub sigma_tn_m: f64,
    /// Peak contact force between the parts with estimation (N).
    pub peak_force_estimation_n: f64,
    /// Wall time of both runs (s); not part of the results' identity.
    pub wall_s: f64,
    // The physical seat test (columns added after `wall_s`; sweeps written before it read
    // them as NaN and false). Errors of A at rest in the goal frame, see
    // [`RestSeat`](crate::RestSeat); NaN where the run did not get to the release.
    /// With estimation: A across the groove (m).
    #[serde(default = "nan")]
    pub seat_lateral_estimation_m: f64,
    /// With estimation: A above the seat (m).
    #[serde(default = "nan")]
    pub seat_height_estimation_m: f64,
    /// With estimation: A short of the back wall (m).
    #[serde(default = "nan")]
    pub seat_depth_estimation_m: f64,
    /// With estimation: A's axis against the groove's (deg).
    #[serde(default = "nan")]
    pub seat_axis_estimation_deg: f64,
    /// With estimation: A lies in the groove touching nothing but B (every criterion but
    /// the back wall's).
    #[serde(default)]
    pub seat_in_groove_estimation: bool,
    /// With estimation: seated by the pre-release criterion (the verdict before the
    /// physical seat test).
    #[serde(default)]
    pub seated_before_release_estimation: bool,
    /// Without estimation: A across the groove (m).
    #[serde(default = "nan")]
    pub seat_lateral_nominal_m: f64,
    /// Without estimation: A above the seat (m).
    #[serde(default = "nan")]
    pub seat_height_nominal_m: f64,
    /// Without estimation: A short of the back wall (m).
    #[serde(default = "nan")]
    pub seat_depth_nominal_m: f64,
    /// Without estimation: A's axis against the groove's (deg).
    #[serde(default = "nan")]
    pub seat_axis_nominal_deg: f64,
    /// Without estimation: in the groove touching only B.
    #[serde(default)]
    pub seat_in_groove_nominal: bool,
    /// Without estimation: seated by the pre-release criterion.
    #[serde(default)]
    pub seated_before_release_nominal: bool,
}

fn nan() -> f64 {
    f64::NAN
}

/// A run's seat columns: lateral, height, depth, axis, in the groove, seated before the
/// release.
fn seat_columns(task: &Task, o: &RunOutcome) -> (f64, f64, f64, f64, bool, bool) {
    let before = o.seat_before_release.is_some_and(|s| s.seated);
    match (&o.seat, &task.goal) {
        (Some(s), Some(g)) => (
            s.lateral_m,
            s.height_m,
            s.depth_m,
            s.axis_error_deg,
            seated_at_depth(g, s, f64::INFINITY),
            before,
        ),
        _ => (f64::NAN, f64::NAN, f64::NAN, f64::NAN, false, before),
    }
}

/// The sigma of `dof` in the last plane-yaw update (NaN if none).
fn plane_yaw_sigma(o: &RunOutcome, dof: EstimatedDof) -> f64 {
    o.execution
        .updates
        .iter()
        .rev()
        .find(|u| u.estimator == EstimatorKind::PlaneYaw)
        .and_then(|u| u.sigma_of(dof))
        .unwrap_or(f64::NAN)
}

fn failure_text(o: &RunOutcome) -> String {
    if o.seated {
        String::new()
    } else {
        o.failure
            .as_ref()
            .map(ToString::to_string)
            .unwrap_or_default()
    }
}

/// Runs one trial with and without estimation.
pub fn run_trial(task: &Task, truth: &Truth, d: &Draw) -> Result<TrialRow, LabError> {
    run_trial_on(task, truth, d, &PlantProfile::Ideal)
}

/// [`run_trial`] on the plant `plant`, drawn from the trial's simulator seed (both runs of
/// the trial share one plant).
pub fn run_trial_on(
    task: &Task,
    truth: &Truth,
    d: &Draw,
    plant: &PlantProfile,
) -> Result<TrialRow, LabError> {
    let t0 = Instant::now();
    let x_wb = true_pose(&task.x_wb_nominal, d);
    let one = |estimation: bool| {
        run(
            task,
            truth,
            &RunOptions {
                estimation,
                seed: d.sim_seed,
                x_wb_true: Some(x_wb),
                logs: None,
                plant: plant.clone(),
            },
        )
        .map_err(|e| LabError::Trial {
            trial: d.trial,
            source: Box::new(e),
        })
    };
    let e = one(true)?;
    let n = one(false)?;
    let final_error = (e.report.final_error_m, e.report.final_error_deg);
    let breakdown = classify(e.seated, e.failure.as_ref(), &e.execution, final_error);
    let se = seat_columns(task, &e);
    let sn = seat_columns(task, &n);
    Ok(TrialRow {
        trial: d.trial,
        sim_seed: d.sim_seed,
        dx_m: d.dx,
        dy_m: d.dy,
        offset_m: d.dx.hypot(d.dy),
        angle_deg: d.angle.to_degrees(),
        seated_estimation: e.seated,
        seated_nominal: n.seated,
        failure_estimation: failure_text(&e),
        failure_nominal: failure_text(&n),
        breakdown: breakdown.map(|b| b.to_string()).unwrap_or_default(),
        estimate_error_m: e.report.final_error_m,
        estimate_error_deg: e.report.final_error_deg,
        sigma_rz_deg: plane_yaw_sigma(&e, EstimatedDof::TableYaw).to_degrees(),
        sigma_tn_m: plane_yaw_sigma(&e, EstimatedDof::NormalOffset),
        peak_force_estimation_n: e.report.peak_force_n,
        wall_s: t0.elapsed().as_secs_f64(),
        seat_lateral_estimation_m: se.0,
        seat_height_estimation_m: se.1,
        seat_depth_estimation_m: se.2,
        seat_axis_estimation_deg: se.3,
        seat_in_groove_estimation: se.4,
        seated_before_release_estimation: se.5,
        seat_lateral_nominal_m: sn.0,
        seat_height_nominal_m: sn.1,
        seat_depth_nominal_m: sn.2,
        seat_axis_nominal_deg: sn.3,
        seat_in_groove_nominal: sn.4,
        seated_before_release_nominal: sn.5,
    })
}
