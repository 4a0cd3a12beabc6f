//! report.json: one scored run, as a serde struct with a schema version.

use crate::scored::FirstContacts;
use crate::seat::{RestSeat, Seat};
use serde::Serialize;
use std::collections::BTreeMap;
use touchfit::math::{pose_to_row_major, Pose};
use touchfit::task::{
    Belief, EstimatedDof, ExecFailure, Execution, RecoveryRecord, RetryRecord, SetAside,
    StepRecord, UpdateRecord,
};
use touchfit_sim::{JointStopHit, PlantDraw};

/// The version of report.json's layout; raised whenever a field changes meaning or goes.
pub const REPORT_SCHEMA_VERSION: u32 = 7;

/// report.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunReport {
    /// [`REPORT_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Task name.
    pub task: String,
    /// Seated, by the simulator's truth.
    pub success: bool,
    /// What the run itself believes, from sensed data and its estimates alone, beside
    /// `success`, the truth's verdict (since schema version 4).
    pub belief: BeliefReport,
    /// Why not, for people (`None` when seated).
    pub failure: Option<String>,
    /// The failure's class: unreachable, singular, plan, robot, estimation (the executor's),
    /// jammed, short or touching (the seat test's), release (the simulator after the
    /// release).
    pub failure_kind: Option<&'static str>,
    /// Estimation on?
    pub estimation: bool,
    /// Seed of the simulator's sensor noise.
    pub seed: u64,
    /// B's nominal pose, row-major 4x4.
    pub x_wb_nominal: Vec<f64>,
    /// B's true pose.
    pub x_wb_true: Vec<f64>,
    /// The final estimate of B's pose.
    pub x_wb_final: Vec<f64>,
    /// Every update of x_wb in force at the end, in order.
    pub estimates: Vec<EstimateReport>,
    /// What a rejected estimate led to: `recovering` or `dissertation` (since schema
    /// version 5).
    pub strategy: &'static str,
    /// The recoveries that ran, with the updates each set aside (since schema version 5).
    pub recoveries: Vec<RecoveryReport>,
    /// Estimates rejected at steps with `on_reject = "continue"`: the run went on from the
    /// estimate before each (since schema version 6).
    pub set_aside: Vec<SetAsideReport>,
    /// Attempts made: 1, plus one per retry after a believed failure (since schema version
    /// 6).
    pub attempts: usize,
    /// The retries (`[retry]`), each with the doubt that started it and the updates it set
    /// aside (since schema version 6).
    pub retries: Vec<RetryReport>,
    /// Nominal against true: translation in the table plane (m).
    pub initial_error_m: f64,
    /// Nominal against true: rotation about the table normal (deg).
    pub initial_error_deg: f64,
    /// Final estimate against true (m).
    pub final_error_m: f64,
    /// Final estimate against true (deg).
    pub final_error_deg: f64,
    /// The physical seat test: how A lies at rest after the release, in B's true frame.
    pub seat: Option<RestSeat>,
    /// Where A was against the goal while still held, at the end of the last step.
    pub seat_before_release: Option<Seat>,
    /// Largest contact force between the parts (N).
    pub peak_force_n: f64,
    /// First contact of each kind (s).
    pub first_contact_s: FirstContacts,
    /// Each step run.
    pub steps: Vec<StepReport>,
    /// Simulated time at the end (s).
    pub sim_time_s: f64,
    /// Wall time of the run (s); not part of the result's identity.
    pub wall_time_s: f64,
    /// The plant profile's name (`ideal`, `realistic` or a plant file's `name`).
    pub plant: String,
    /// The physics engine that simulated the run (`rapier`, `mujoco`).
    pub engine: String,
    /// The plant's drawn values (absent for the ideal plant).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plant_draw: Option<PlantDraw>,
    /// Each arrival of a joint at a stop (always empty without stops).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub joint_stop_hits: Vec<JointStopHit>,
}

/// The run's own verdict in report.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BeliefReport {
    /// The run believes A is seated.
    pub seated: bool,
    /// The probability under the final estimate's sigmas that every estimated DOF is within
    /// the goal's tolerance (0 when not believed seated; null when nothing was estimated).
    pub confidence: Option<f64>,
    /// Why it believes A is not seated (null when it believes it is).
    pub doubt: Option<String>,
    /// A's sensed origin against the goal as estimated, at the end (m).
    pub position_error_m: f64,
    /// The same along the goal frame's axes (m): for the cradle across the groove, the
    /// height, short of the back wall.
    pub position_error_goal_m: [f64; 3],
    /// A's sensed axis against the goal's as estimated, at the end (deg).
    pub axis_error_deg: f64,
}

impl BeliefReport {
    /// From the executor's belief.
    #[must_use]
    pub fn of(b: &Belief) -> BeliefReport {
        BeliefReport {
            seated: b.seated,
            confidence: b.confidence,
            doubt: b.doubt.clone(),
            position_error_m: b.position_error_m,
            position_error_goal_m: b.position_error_goal_m.into(),
            axis_error_deg: b.axis_error_rad.to_degrees(),
        }
    }
}

/// One update in report.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimateReport {
    /// The step whose data were used.
    pub step: String,
    /// The estimator, as named in task files.
    pub estimator: String,
    /// x_wb after the update, row-major.
    pub x_wb: Vec<f64>,
    /// Standard deviation per estimated DOF: `t_n` (m), `rz` (rad). The total: the root
    /// sum of squares of `sigma_statistical` and `sigma_systematic` (since schema version 3;
    /// before, the statistical part alone).
    pub sigma: BTreeMap<String, f64>,
    /// The statistical part (from the data alone, the model taken as exact).
    pub sigma_statistical: BTreeMap<String, f64>,
    /// The systematic part: the task's declared calibration and grasp ranges propagated to
    /// the DOF (0 when the task declares none).
    pub sigma_systematic: BTreeMap<String, f64>,
    /// Contact points used.
    pub points: usize,
    /// The contact points used, in the world frame (m): where the executor located the
    /// contacts from sensed joints alone (for the 3D replay and the top view).
    pub contact_points_w: Vec<[f64; 3]>,
    /// RMS residual of the fit (m).
    pub rms_m: f64,
    /// The mean Eq. 22 force over the step's last 50 ms (world, N, exerted by the arm).
    pub stop_force_n: Option<[f64; 3]>,
    /// Its angle from the push into the step's feature of B as estimated (deg).
    pub force_angle_deg: Option<f64>,
    /// How far A's touching point still moved into the assumed face over the last 0.2 s
    /// before the stop (m, sensed); `None` for estimators that read no single stop (since
    /// schema version 7).
    pub stop_travel_m: Option<f64>,
    /// Wall time of the estimate (s); not part of the results' identity.
    pub wall_s: f64,
}

/// One recovery in report.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecoveryReport {
    /// The step whose estimate was rejected, that jammed, or that was out of reach.
    pub step: String,
    /// The recovery run.
    pub recovery: String,
    /// Why the step's estimate was not used, the jam, or the pose out of reach, for people.
    pub cause: String,
    /// The check that rejected it (sigma, lean, ...), `estimation` when the estimator found
    /// nothing usable, `jammed-insertion` or `unreachable`.
    pub cause_kind: &'static str,
    /// The updates made before the failure, set aside (none when the recovery shifts or keeps
    /// the estimate in force).
    pub superseded: Vec<EstimateReport>,
}

impl RecoveryReport {
    /// From the executor's record.
    #[must_use]
    pub fn of(r: &RecoveryRecord) -> RecoveryReport {
        RecoveryReport {
            step: r.step.clone(),
            recovery: r.recovery.clone(),
            cause: r.cause.to_string(),
            cause_kind: cause_kind(&r.cause),
            superseded: r.superseded.iter().map(EstimateReport::of).collect(),
        }
    }
}

/// One retry in report.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RetryReport {
    /// Why the attempt before believed A was not seated.
    pub doubt: String,
    /// That attempt's updates from the retry's `resume` step on, set aside.
    pub superseded: Vec<EstimateReport>,
}

impl RetryReport {
    /// From the executor's record.
    #[must_use]
    pub fn of(r: &RetryRecord) -> RetryReport {
        RetryReport {
            doubt: r.doubt.clone(),
            superseded: r.superseded.iter().map(EstimateReport::of).collect(),
        }
    }
}

/// An estimate set aside in report.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SetAsideReport {
    /// The step whose estimate was set aside.
    pub step: String,
    /// Why, for people.
    pub cause: String,
    /// The check that rejected it, or `estimation` when the estimator found nothing usable.
    pub cause_kind: &'static str,
}

impl SetAsideReport {
    /// From the executor's record.
    #[must_use]
    pub fn of(s: &SetAside) -> SetAsideReport {
        SetAsideReport {
            step: s.step.clone(),
            cause: s.cause.to_string(),
            cause_kind: cause_kind(&s.cause),
        }
    }
}

/// The check that rejected an estimate, or the failure's class when there was none.
pub(crate) fn cause_kind(f: &ExecFailure) -> &'static str {
    match f {
        ExecFailure::Rejected { reason, .. } => reason.name(),
        other => other.reason(),
    }
}

/// One step in report.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepReport {
    /// Step name.
    pub name: String,
    /// Kind, as named in task files.
    pub kind: String,
    /// Duration (s).
    pub duration_s: f64,
    /// Control ticks.
    pub samples: usize,
    /// completed, position_error or force.
    pub stop_reason: &'static str,
    /// Knots of the Cartesian path.
    pub knots: usize,
    /// Largest Eq. 32 error while tracking (m).
    pub max_position_error_m: f64,
}

/// A pose as 16 numbers, row-major.
#[must_use]
pub fn row_major(x: &Pose) -> Vec<f64> {
    pose_to_row_major(x).to_vec()
}

/// A name as serde writes it (the task file's spelling of a kind).
fn serde_name<T: Serialize>(v: &T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

impl EstimateReport {
    /// From the executor's record.
    #[must_use]
    pub fn of(u: &UpdateRecord) -> EstimateReport {
        EstimateReport {
            step: u.step.clone(),
            estimator: serde_name(&u.estimator),
            x_wb: row_major(&u.x_wb),
            sigma: by_dof(&u.sigma),
            sigma_statistical: by_dof(&u.sigma_statistical),
            sigma_systematic: by_dof(&u.sigma_systematic),
            points: u.contact_points.len(),
            contact_points_w: u.contact_points.iter().map(|p| [p.x, p.y, p.z]).collect(),
            rms_m: u.rms_m,
            stop_force_n: u.stop_force_w.map(Into::into),
            force_angle_deg: u.force_angle_rad.map(f64::to_degrees),
            stop_travel_m: u.stop_travel_m,
            wall_s: u.wall_s,
        }
    }
}

/// Sigmas keyed by the DOF's short name.
fn by_dof(list: &[(EstimatedDof, f64)]) -> BTreeMap<String, f64> {
    list.iter()
        .map(|(d, s)| (d.as_str().to_string(), *s))
        .collect()
}

impl StepReport {
    /// From the executor's record.
    #[must_use]
    pub fn of(s: &StepRecord) -> StepReport {
        StepReport {
            name: s.name.clone(),
            kind: serde_name(&s.kind),
            duration_s: s.t_end - s.t_start,
            samples: s.samples,
            stop_reason: s.stop.name(),
            knots: s.knots,
            max_position_error_m: s.max_position_error,
        }
    }
}

/// The total sigmas of every update, keyed `dof (step)` (demo.json's `sigma`).
#[must_use]
pub fn sigmas_by_step(execution: &Execution) -> BTreeMap<String, f64> {
    let mut m = BTreeMap::new();
    for u in &execution.updates {
        for (d, s) in &u.sigma {
            m.insert(format!("{} ({})", d.as_str(), u.step), *s);
        }
    }
    m
}
