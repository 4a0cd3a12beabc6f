//! One sweep trial: the task with and without estimation on one drawn pose of B.

use super::draw::{true_pose, Draw};
use crate::breakdown::classify;
use crate::engine::EngineRef;
use crate::pair::{run_pair, RunPair};
use crate::run::{RunOptions, RunOutcome};
use crate::seat::seated_at_depth;
use crate::LabError;
use serde::{Deserialize, Serialize};
use std::time::Instant;
use touchfit::math::Pose;
use touchfit::task::{EstimatedDof, EstimatorKind, Feature, Task, Truth, UpdateRecord};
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
    // What the sigmas include (columns added after the seat's; older sweeps read them as
    // NaN). `sigma_rz_deg` and `sigma_tn_m` are the totals, the root sum of squares of these
    // parts. NaN where the estimation run made no plane-yaw update.
    /// Statistical part of `sigma_rz_deg` (deg): from the fit alone, the model taken as exact.
    #[serde(default = "nan")]
    pub sigma_rz_statistical_deg: f64,
    /// Systematic part of `sigma_rz_deg` (deg): the task's declared calibration and grasp
    /// ranges propagated to the yaw.
    #[serde(default = "nan")]
    pub sigma_rz_systematic_deg: f64,
    /// Statistical part of `sigma_tn_m` (m).
    #[serde(default = "nan")]
    pub sigma_tn_statistical_m: f64,
    /// Systematic part of `sigma_tn_m` (m).
    #[serde(default = "nan")]
    pub sigma_tn_systematic_m: f64,
    /// The final estimate's rotation error about the table normal, estimate minus truth
    /// (deg, signed): the error `sigma_rz_deg` describes.
    #[serde(default = "nan")]
    pub error_rz_deg: f64,
    /// The final estimate's error of the plane-yaw face's position along its outward normal
    /// at the update's last contact point, estimate minus truth (m, signed; positive: the
    /// estimated face lies outside the true one): the error `sigma_tn_m` describes.
    #[serde(default = "nan")]
    pub error_tn_m: f64,
    // The run's own belief (columns added after the errors; older sweeps read them as false
    // and NaN), see [`Belief`](touchfit::task::Belief).
    /// With estimation: the run believes A is seated.
    #[serde(default)]
    pub believed_estimation: bool,
    /// With estimation: its confidence (NaN when it estimated nothing).
    #[serde(default = "nan")]
    pub confidence_estimation: f64,
    /// Without estimation: the run believes A is seated.
    #[serde(default)]
    pub believed_nominal: bool,
    /// With estimation: the recoveries that ran (after a rejected estimate, a jam or a pose out
    /// of reach), in order, joined with `;` (empty: none).
    #[serde(default)]
    pub recovery_estimation: String,
    // Six-DOF draws and errors (columns added after the recovery; older sweeps read them as
    // 0 and NaN).
    /// Offset in world z (m).
    #[serde(default)]
    pub dz_m: f64,
    /// B's tilt about world x (deg, the rotation vector's component).
    #[serde(default)]
    pub tilt_x_deg: f64,
    /// B's tilt about world y (deg).
    #[serde(default)]
    pub tilt_y_deg: f64,
    /// The final estimate minus the truth with estimation, B's translation along world
    /// x, y, z (m) and its rotation vector's components about world x, y, z (deg): the
    /// mesh fit's parameters.
    #[serde(default = "nan")]
    pub error_x_m: f64,
    /// See [`TrialRow::error_x_m`].
    #[serde(default = "nan")]
    pub error_y_m: f64,
    /// See [`TrialRow::error_x_m`].
    #[serde(default = "nan")]
    pub error_z_m: f64,
    /// See [`TrialRow::error_x_m`].
    #[serde(default = "nan")]
    pub error_rx_deg: f64,
    /// See [`TrialRow::error_x_m`].
    #[serde(default = "nan")]
    pub error_ry_deg: f64,
    /// See [`TrialRow::error_x_m`].
    #[serde(default = "nan")]
    pub error_rz_world_deg: f64,
    // The force signature of the estimation run's last update that stopped on a sensed force
    // (columns added after the six-DOF errors; older sweeps read them as NaN): for the cradle
    // the slide-in's stop against what it takes for the back wall.
    /// The Eq. 22 force at that stop (N; NaN if no update had one).
    #[serde(default = "nan")]
    pub last_stop_force_estimation_n: f64,
    /// Its angle to the push into the step's assumed face (deg; NaN if none, or when the
    /// step assumes no plane, as the mesh fit does).
    #[serde(default = "nan")]
    pub last_stop_angle_estimation_deg: f64,
    // The belief's reading (columns added after the force signature; older sweeps read them
    // as NaN and empty), see [`Belief`](touchfit::task::Belief).
    /// With estimation: A's sensed origin against the goal as finally estimated, along the
    /// goal frame's x axis (m; for the cradle across the groove).
    #[serde(default = "nan")]
    pub belief_error_goal_x_m: f64,
    /// The same along the goal frame's y axis (m; for the cradle the height above the seat).
    #[serde(default = "nan")]
    pub belief_error_goal_y_m: f64,
    /// The same along the goal frame's z axis (m; for the cradle past the back wall).
    #[serde(default = "nan")]
    pub belief_error_goal_z_m: f64,
    /// A's sensed axis against the goal's as estimated (deg).
    #[serde(default = "nan")]
    pub belief_axis_error_deg: f64,
    /// Why the estimation run believes A is not seated (empty when it believes it is).
    #[serde(default)]
    pub doubt_estimation: String,
    /// The estimation run's estimates set aside (`on_reject = "continue"`), as
    /// `step:check` joined by `;` (empty: none).
    #[serde(default)]
    pub set_aside_estimation: String,
    /// The estimation run's attempts: 1, plus one per retry after a believed failure
    /// (`[retry]`; older sweeps read 1).
    #[serde(default = "one")]
    pub attempts_estimation: usize,
    /// How far A's touching point still moved into the assumed face over the last 0.2 s
    /// before the estimation run's last contact-translation stop (m, sensed; for the cradle
    /// the slide-in against the back wall; NaN if none; a column added after the attempts,
    /// older sweeps read NaN).
    #[serde(default = "nan")]
    pub last_stop_travel_estimation_m: f64,
}

fn one() -> usize {
    1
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

/// The force at the stop of the run's last update that has one (N) and its angle to the
/// push into the assumed face (deg), NaN where there is none.
fn last_stop_force(o: &RunOutcome) -> (f64, f64) {
    o.execution
        .updates
        .iter()
        .rev()
        .find_map(|u| {
            u.stop_force_w.map(|f| {
                (
                    f.norm(),
                    u.force_angle_rad.map_or(f64::NAN, f64::to_degrees),
                )
            })
        })
        .unwrap_or((f64::NAN, f64::NAN))
}

/// The last plane-yaw update of a run.
fn last_plane_yaw(o: &RunOutcome) -> Option<&UpdateRecord> {
    o.execution
        .updates
        .iter()
        .rev()
        .find(|u| u.estimator == EstimatorKind::PlaneYaw)
}

/// The sigma of `dof` in the last plane-yaw update (NaN if none): the total, the
/// statistical and the systematic part.
fn plane_yaw_sigma(o: &RunOutcome, dof: EstimatedDof) -> [f64; 3] {
    let Some(u) = last_plane_yaw(o) else {
        return [f64::NAN; 3];
    };
    [
        u.sigma_of(dof),
        u.sigma_statistical_of(dof),
        u.sigma_systematic_of(dof),
    ]
    .map(|s| s.unwrap_or(f64::NAN))
}

/// Scoring (the truth is allowed here): the final estimate's signed errors in the DOFs of
/// the last plane-yaw update, `(yaw in deg, face offset in m)`, see
/// [`TrialRow::error_rz_deg`] and [`TrialRow::error_tn_m`]; NaN without such an update.
#[must_use]
pub fn plane_yaw_errors(task: &Task, o: &RunOutcome, x_wb_true: &Pose) -> (f64, f64) {
    let x_wb = &o.execution.x_wb_final;
    let yaw = (x_wb.rotation * x_wb_true.rotation.inverse())
        .scaled_axis()
        .z
        .to_degrees();
    let Some(u) = last_plane_yaw(o) else {
        return (f64::NAN, f64::NAN);
    };
    let face = task
        .step_named(&u.step)
        .and_then(|s| task.feature_b(s.feature_b.as_deref()?));
    let (Some(Feature::Plane(face)), Some(p)) = (face, u.contact_points.last()) else {
        return (yaw, f64::NAN);
    };
    let (c_e, n_e) = (x_wb * face.point, x_wb.rotation * face.normal.into_inner());
    let (c_t, n_t) = (
        x_wb_true * face.point,
        x_wb_true.rotation * face.normal.into_inner(),
    );
    // The estimated face at the contact, then its distance outside the true face.
    let q = p - n_e * n_e.dot(&(p - c_e.coords));
    (yaw, n_t.dot(&(q - c_t.coords)))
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
    run_trial_on(task, truth, d, &PlantProfile::Ideal, &EngineRef::default())
}

/// The options of a trial's run with B at `x_wb` (the draw's true pose): the draw's seed, no
/// logs, the task's recovery.
pub(crate) fn trial_options(
    d: &Draw,
    x_wb: Pose,
    plant: &PlantProfile,
    engine: &EngineRef,
    estimation: bool,
) -> RunOptions {
    RunOptions {
        estimation,
        seed: d.sim_seed,
        x_wb_true: Some(x_wb),
        logs: None,
        plant: plant.clone(),
        engine: engine.clone(),
        strategy: Default::default(),
    }
}

/// [`run_trial`] on the plant `plant`, drawn from the trial's simulator seed (both runs of
/// the trial share one plant), simulated by `engine`; the run without estimation replays the
/// beginning it shares with the run with it ([`run_pair`]).
pub fn run_trial_on(
    task: &Task,
    truth: &Truth,
    d: &Draw,
    plant: &PlantProfile,
    engine: &EngineRef,
) -> Result<TrialRow, LabError> {
    let t0 = Instant::now();
    let x_wb = true_pose(&task.x_wb_nominal, d);
    // Both runs, the second replaying the beginning they share (crate::pair).
    let RunPair {
        with_estimation: e,
        without_estimation: n,
        ..
    } = run_pair(task, truth, &trial_options(d, x_wb, plant, engine, true)).map_err(|e| {
        LabError::Trial {
            trial: d.trial,
            source: Box::new(e),
        }
    })?;
    let final_error = (e.report.final_error_m, e.report.final_error_deg);
    let breakdown = classify(e.seated, e.failure.as_ref(), &e.execution, final_error);
    let se = seat_columns(task, &e);
    let sn = seat_columns(task, &n);
    let rz = plane_yaw_sigma(&e, EstimatedDof::TableYaw).map(f64::to_degrees);
    let tn = plane_yaw_sigma(&e, EstimatedDof::NormalOffset);
    let (error_rz_deg, error_tn_m) = plane_yaw_errors(task, &e, &x_wb);
    let (last_stop_force_estimation_n, last_stop_angle_estimation_deg) = last_stop_force(&e);
    let belief = &e.execution.belief;
    let x_final = &e.execution.x_wb_final;
    let dt = x_final.translation.vector - x_wb.translation.vector;
    let dr = (x_final.rotation * x_wb.rotation.inverse())
        .scaled_axis()
        .map(f64::to_degrees);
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
        sigma_rz_deg: rz[0],
        sigma_tn_m: tn[0],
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
        sigma_rz_statistical_deg: rz[1],
        sigma_rz_systematic_deg: rz[2],
        sigma_tn_statistical_m: tn[1],
        sigma_tn_systematic_m: tn[2],
        error_rz_deg,
        error_tn_m,
        believed_estimation: e.execution.belief.seated,
        confidence_estimation: e.execution.belief.confidence.unwrap_or(f64::NAN),
        believed_nominal: n.execution.belief.seated,
        recovery_estimation: e
            .execution
            .recoveries
            .iter()
            .map(|r| r.recovery.as_str())
            .collect::<Vec<_>>()
            .join(";"),
        dz_m: d.dz,
        tilt_x_deg: d.tilt[0].to_degrees(),
        tilt_y_deg: d.tilt[1].to_degrees(),
        error_x_m: dt.x,
        error_y_m: dt.y,
        error_z_m: dt.z,
        error_rx_deg: dr.x,
        error_ry_deg: dr.y,
        error_rz_world_deg: dr.z,
        last_stop_force_estimation_n,
        last_stop_angle_estimation_deg,
        belief_error_goal_x_m: belief.position_error_goal_m.x,
        belief_error_goal_y_m: belief.position_error_goal_m.y,
        belief_error_goal_z_m: belief.position_error_goal_m.z,
        belief_axis_error_deg: belief.axis_error_rad.to_degrees(),
        doubt_estimation: belief.doubt.clone().unwrap_or_default(),
        set_aside_estimation: e
            .execution
            .set_aside
            .iter()
            .map(|s| format!("{}:{}", s.step, crate::report::cause_kind(&s.cause)))
            .collect::<Vec<_>>()
            .join(";"),
        attempts_estimation: e.execution.retries.len() + 1,
        last_stop_travel_estimation_m: e
            .execution
            .updates
            .iter()
            .rev()
            .find_map(|u| u.stop_travel_m)
            .unwrap_or(f64::NAN),
    })
}
