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
    /// The robot (or the simulator) failed while following the step.
    #[error("step `{step}`: robot: {source}")]
    Robot {
        /// Step name.
        step: String,
        /// The controller's or robot's error.
        source: ControlError,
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
    /// A short machine-readable reason: unreachable, singular, plan, robot, estimation.
    #[must_use]
    pub fn reason(&self) -> &'static str {
        match self {
            ExecFailure::Unreachable { .. } => "unreachable",
            ExecFailure::Singular { .. } => "singular",
            ExecFailure::Ik(_) | ExecFailure::Plan(_) | ExecFailure::Path { .. } => "plan",
            ExecFailure::Robot { .. } => "robot",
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
            | ExecFailure::Robot { step, .. }
            | ExecFailure::Estimation { step, .. } => Some(step),
        }
    }
}
