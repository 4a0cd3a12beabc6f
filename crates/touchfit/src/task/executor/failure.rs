//! Why an execution ended early, as data: the step, the knot, the reason. Callers (the
//! sweep's failure classification, reports) match on these variants; the messages are for
//! people.

use crate::control::ControlError;
use crate::estimate::EstimateError;
use crate::kinematics::IkStructureError;
use crate::path::{PathError, SingularityReason};
use crate::task::plan::PlanError;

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
    /// An estimator could not use the step's data.
    #[error("step `{step}`: estimation: {cause}")]
    Estimation {
        /// Step name.
        step: String,
        /// What was wrong with the data.
        cause: EstimationFailure,
    },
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
    /// non-finite, estimation.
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
            | ExecFailure::Estimation { step, .. } => Some(step),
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
