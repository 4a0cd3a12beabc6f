//! Why an execution ended early, as data: the step, the knot, the reason. Callers (the
//! sweep's failure classification, reports) match on these variants; the messages are for
//! people.

use super::faults::Fault;
use crate::control::ControlError;
use crate::estimate::EstimateError;
use crate::kinematics::IkStructureError;
use crate::path::{PathError, SingularityReason};
use crate::task::plan::PlanError;
use crate::task::EstimatedDof;

/// Why an execution ended early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExecFailure {
    /// The analytic IK does not apply to the task's arm (before any step).
    #[error("{0}")]
    Ik(IkStructureError),
    /// The step could not be planned in B's frame.
    #[error("{0}")]
    Plan(PlanError),
    /// The step's path could not be converted, timed, patched or splined.
    #[error("step `{step}`: {source}")]
    Path {
        /// Step name.
        step: String,
        /// The path error.
        source: PathError,
    },
    /// A knot of the step's path has no IK solution within the joint limits.
    #[error("step `{step}`: unreachable (knot {knot} of the path)")]
    Unreachable {
        /// Step name.
        step: String,
        /// Path knot index.
        knot: usize,
    },
    /// The singularity check of 3.2.2 cut the step's path.
    #[error("step `{step}`: singular path between knots {between:?} ({reason})")]
    Singular {
        /// Step name.
        step: String,
        /// The segment.
        between: (usize, usize),
        /// Position or orientation.
        reason: SingularityReason,
    },
    /// The step's plan would bring an arm link closer to the table than the task's
    /// `arm.table_clearance`, with every posture the keep-out search tried.
    #[error(
        "step `{step}`: the plan brings link {link} within {distance_m:.3} m of the table \
         {} (arm.table_clearance = {margin_m} m)",
        knot.map_or("on the joint-space link from where the arm is".to_string(), |k| format!("at knot {k}"))
    )]
    TableClearance {
        /// Step name.
        step: String,
        /// The lowest link, 1..=7.
        link: usize,
        /// The path knot; `None` for the joint-space link from where the arm is to the
        /// plan's first knot (4.4).
        knot: Option<usize>,
        /// Its clearance (m; negative: below the table).
        distance_m: f64,
        /// The clearance the task asks for (m).
        margin_m: f64,
    },
    /// The robot (or the simulator) failed while following the step.
    #[error("step `{step}`: robot: {source}")]
    Robot {
        /// Step name.
        step: String,
        /// The controller's or robot's error.
        source: ControlError,
    },
    /// A NaN or an infinity in the run's numbers (a commanded torque, a joint reading, the
    /// estimate of x_wb): the run's numbers mean nothing from here on, so it ends, never as
    /// an ordinary outcome.
    #[error("step `{step}`: {quantity} at t = {time:.3} s is not finite")]
    NonFinite {
        /// Step name.
        step: String,
        /// What was not finite, e.g. `commanded torque of joint 2 (inf)`.
        quantity: String,
        /// Robot time (s).
        time: f64,
    },
    /// An estimate failed a check of `[validation]` and was not used: the run ends here
    /// rather than plan the rest from a model the data contradict.
    #[error("step `{step}`: estimate rejected: {reason}")]
    Rejected {
        /// Step name.
        step: String,
        /// The check that failed.
        reason: Rejection,
    },
    /// An estimator could not use the step's data.
    #[error("step `{step}`: estimation: {cause}")]
    Estimation {
        /// Step name.
        step: String,
        /// What was wrong with the data.
        cause: EstimationFailure,
    },
    /// The monitor found a fault of the world (`[monitor]`); the arm holds where it stopped.
    #[error("step `{step}`: {fault} (t = {time:.3} s)")]
    Fault {
        /// Step name.
        step: String,
        /// What was found.
        fault: Fault,
        /// Robot time of the stop (s).
        time: f64,
    },
}

/// Which check of `[validation]` an estimate failed, with the measured value and the limit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Rejection {
    /// A DOF's sigma exceeds `validation.max_sigma_m` or `max_sigma_deg`.
    #[error("the sigma of {dof} is {value} (limit {limit})", value = dof_value(*dof, *sigma), limit = dof_value(*dof, *limit))]
    Sigma {
        /// The DOF.
        dof: EstimatedDof,
        /// Its sigma (m or rad).
        sigma: f64,
        /// The limit (m or rad).
        limit: f64,
    },
    /// The plane fit's RMS residual exceeds `validation.max_rms_m`: the contact points do not
    /// lie on one plane (another feature was touched for part of the move).
    #[error("the plane fit's RMS residual is {:.2} mm (limit {:.2} mm): the contacts do not lie on one face", rms_m * 1e3, limit_m * 1e3)]
    Residual {
        /// RMS residual (m).
        rms_m: f64,
        /// The limit (m).
        limit_m: f64,
    },
    /// An earlier step's contact on the same feature of B lies off the face as this estimate
    /// places it (`validation.max_disagreement_m`).
    #[error("the contact of `{earlier_step}` on `{feature}` lies {:.2} mm off the face as estimated (limit {:.2} mm)", distance_m * 1e3, limit_m * 1e3)]
    Disagreement {
        /// The earlier step.
        earlier_step: String,
        /// The feature of B both steps touched.
        feature: String,
        /// Distance of the earlier contact from the estimated face (m).
        distance_m: f64,
        /// The limit (m).
        limit_m: f64,
    },
    /// The Eq. 22 force at the stop does not push into the assumed face
    /// (`validation.max_force_angle_deg`): A stopped against something else.
    #[error("the Eq. 22 force at the stop ({force_n:.1} N) is {:.1} deg off the push into `{feature}` (limit {:.1} deg): A stopped against another feature", angle_rad.to_degrees(), limit_rad.to_degrees())]
    ForceDirection {
        /// The feature of B assumed touched.
        feature: String,
        /// Magnitude of the force (N).
        force_n: f64,
        /// Angle between the force and the push into the face (rad).
        angle_rad: f64,
        /// The limit (rad).
        limit_rad: f64,
    },
    /// No Eq. 22 force near the stop (the Jacobian was singular throughout): the stop's
    /// direction cannot be checked.
    #[error("no Eq. 22 force estimate near the stop")]
    NoForce,
    /// The Eq. 22 force at the stop is below `validation.min_stop_force_n`: no contact pushed
    /// A back, so the stop says nothing about where the face is.
    #[error("the Eq. 22 force at the stop is {force_n:.2} N, below {limit_n:.1} N: no contact force was sensed")]
    WeakForce {
        /// Magnitude of the force (N).
        force_n: f64,
        /// `validation.min_stop_force_n`.
        limit_n: f64,
    },
    /// In the new estimate the held part's body leans less than `validation.min_lean_deg`
    /// away from the face its rim touched: the face is turned towards the part's side, so the
    /// side may have touched the face's edge instead of the rim.
    #[error("in this estimate A's body leans {:.1} deg away from `{feature}` (at least {:.1} deg): its side, not its rim, may have touched", lean_rad.to_degrees(), limit_rad.to_degrees())]
    Lean {
        /// The feature of B the rim was to touch.
        feature: String,
        /// How far the body leans away from the face (rad; negative: towards it).
        lean_rad: f64,
        /// The limit (rad).
        limit_rad: f64,
    },
    /// Over the last 0.2 s before the stop A's touching point still moved more than the
    /// step's `estimate.max_stop_travel` into the assumed face: the face, which would have held
    /// it, did not stop it; something else slowed A (a lip it dragged over) until the arm fell
    /// far enough behind its plan to stop.
    #[error("A still moved {:.2} mm into `{feature}` over the last {window_s} s before the stop (limit {:.2} mm): the face did not stop it", travel_m * 1e3, limit_m * 1e3, window_s = super::contact_translation::STOP_TRAVEL_WINDOW_S)]
    StopTravel {
        /// The feature of B assumed touched.
        feature: String,
        /// The travel into the face (m).
        travel_m: f64,
        /// The limit (m).
        limit_m: f64,
    },
}

impl Rejection {
    /// A short machine-readable name: sigma, residual, disagreement, force-direction,
    /// no-force, weak-force, lean, stop-travel.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Rejection::Sigma { .. } => "sigma",
            Rejection::Residual { .. } => "residual",
            Rejection::Disagreement { .. } => "disagreement",
            Rejection::ForceDirection { .. } => "force-direction",
            Rejection::NoForce => "no-force",
            Rejection::WeakForce { .. } => "weak-force",
            Rejection::Lean { .. } => "lean",
            Rejection::StopTravel { .. } => "stop-travel",
        }
    }
}

/// A DOF's value for people: mm for translations, deg for rotations.
fn dof_value(dof: EstimatedDof, v: f64) -> String {
    if dof.is_rotation() {
        format!("{:.2} deg", v.to_degrees())
    } else {
        format!("{:.2} mm", v * 1e3)
    }
}

/// Why an exploratory step's data gave no estimate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EstimationFailure {
    /// The step's features define no contact point (A's feature is a plane).
    #[error("the step's features give no contact point")]
    NoContactPoint,
    /// The step's feature of B is not a plane.
    #[error("feature_b is not a plane")]
    NotAPlane,
    /// A slide without a direction.
    #[error("a slide needs a direction")]
    NoDirection,
    /// A contact-seeking move ran to its end without a stop: it never touched.
    #[error("the move ended without reaching contact (no stop), so it says nothing about B")]
    NoContact,
    /// The fit or the update rejected the data.
    #[error("{0}")]
    Fit(EstimateError),
}

impl ExecFailure {
    /// A short machine-readable reason: unreachable, singular, clearance, plan, robot,
    /// non-finite, estimation, rejected.
    #[must_use]
    pub fn reason(&self) -> &'static str {
        match self {
            ExecFailure::Unreachable { .. } => "unreachable",
            ExecFailure::Singular { .. } => "singular",
            ExecFailure::TableClearance { .. } => "clearance",
            ExecFailure::Ik(_) | ExecFailure::Plan(_) | ExecFailure::Path { .. } => "plan",
            ExecFailure::Robot { .. } => "robot",
            ExecFailure::NonFinite { .. } => "non-finite",
            ExecFailure::Estimation { .. } => "estimation",
            ExecFailure::Rejected { .. } => "rejected",
            ExecFailure::Fault { fault, .. } => fault.name(),
        }
    }

    /// The step that failed; `None` for a failure before any step.
    #[must_use]
    pub fn step(&self) -> Option<&str> {
        match self {
            ExecFailure::Ik(_) => None,
            ExecFailure::Plan(e) => Some(e.step()),
            ExecFailure::Path { step, .. }
            | ExecFailure::Unreachable { step, .. }
            | ExecFailure::Singular { step, .. }
            | ExecFailure::TableClearance { step, .. }
            | ExecFailure::Robot { step, .. }
            | ExecFailure::NonFinite { step, .. }
            | ExecFailure::Estimation { step, .. }
            | ExecFailure::Rejected { step, .. }
            | ExecFailure::Fault { step, .. } => Some(step),
        }
    }
}

impl ExecFailure {
    /// The failure of step `step` for a controller error: a non-finite number becomes
    /// [`ExecFailure::NonFinite`] naming the quantity and the time (`time` where the error
    /// carries none), any other error [`ExecFailure::Robot`].
    #[must_use]
    pub fn of_control(step: &str, source: ControlError, time: f64) -> ExecFailure {
        let non_finite = |quantity: String, time: f64| ExecFailure::NonFinite {
            step: step.to_string(),
            quantity,
            time,
        };
        match source {
            ControlError::BadTorque { time, joint, value } => {
                non_finite(format!("commanded torque of joint {joint} ({value})"), time)
            }
            ControlError::BadState { time, joint } => {
                non_finite(format!("sensed joint {joint} (position or velocity)"), time)
            }
            ControlError::NotFinite { what } => non_finite(what.to_string(), time),
            source => ExecFailure::Robot {
                step: step.to_string(),
                source,
            },
        }
    }

    /// Whether the run ended on a NaN or an infinity.
    #[must_use]
    pub fn is_non_finite(&self) -> bool {
        matches!(self, ExecFailure::NonFinite { .. })
    }
}
