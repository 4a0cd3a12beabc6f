//! Why an estimation run did not seat, classified from the typed failure: where the
//! assumption "the initial estimate brings the right features into contact" broke, and in
//! which step. The sweep counts these per bin.

use crate::run::RunFailure;
use touchfit::task::{EstimationFailure, ExecFailure, Execution, StepKind};

/// Final estimate errors below these count as a good estimate.
pub const GOOD_ESTIMATE_M: f64 = 0.002;
/// See [`GOOD_ESTIMATE_M`] (deg).
pub const GOOD_ESTIMATE_DEG: f64 = 0.5;

/// The cause of a failed estimation run.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum Breakdown {
    /// A guarded move ended without touching (the face was not where the estimate put it).
    GuardedMissedFace {
        /// Step name.
        step: String,
    },
    /// Another contact-seeking move ended without touching.
    NoContact {
        /// Step name.
        step: String,
    },
    /// The step's data gave no estimate.
    NoUsableData {
        /// Step name.
        step: String,
    },
    /// The singularity check cut a path.
    Singular {
        /// Step name.
        step: String,
    },
    /// A pose was out of the arm's reach.
    OutOfReach {
        /// Step name.
        step: String,
    },
    /// Planning or the robot failed.
    PlanOrRobot {
        /// Step name (empty before any step).
        step: String,
    },
    /// A plan would have brought an arm link too close to the table.
    TableClearance {
        /// Step name.
        step: String,
    },
    /// An arm link touched the table or B (the task does not allow it).
    ArmContact,
    /// An estimate failed a check of `[validation]` and the run ended rather than use it.
    Rejected {
        /// Step name.
        step: String,
        /// The check's name (sigma, residual, disagreement, force-direction, no-force).
        check: &'static str,
    },
    /// The monitor found a fault of the world (an encoder jump, contact lost, an obstacle, a
    /// jammed insertion) and the run ended with the arm holding.
    Fault {
        /// Step name.
        step: String,
        /// The fault's name.
        fault: &'static str,
    },
    /// A NaN or an infinity ended the run (a torque, a reading, an estimate, a pose).
    NonFinite {
        /// Step name (empty when found after the last step).
        step: String,
    },
    /// Every step ran, the estimate was good, the insertion jammed.
    EstimateGoodJammed,
    /// Every step ran, the estimate was off: another feature was touched than assumed.
    EstimateOffJammed,
}

impl std::fmt::Display for Breakdown {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Breakdown::GuardedMissedFace { step } => {
                write!(f, "guarded move `{step}` missed the face")
            }
            Breakdown::NoContact { step } => write!(f, "`{step}` ended without reaching contact"),
            Breakdown::NoUsableData { step } => write!(f, "no usable contact data from `{step}`"),
            Breakdown::Singular { step } => write!(f, "path of `{step}` went singular"),
            Breakdown::OutOfReach { step } => write!(f, "a pose of `{step}` was out of reach"),
            Breakdown::PlanOrRobot { step } => {
                write!(f, "planning or the robot failed in `{step}`")
            }
            Breakdown::TableClearance { step } => {
                write!(
                    f,
                    "the plan of `{step}` brought an arm link too close to the table"
                )
            }
            Breakdown::Rejected { step, check } => {
                write!(f, "the estimate of `{step}` was rejected ({check})")
            }
            Breakdown::ArmContact => f.write_str("an arm link touched the table or B"),
            Breakdown::Fault { step, fault } => write!(f, "fault in `{step}`: {fault}"),
            Breakdown::NonFinite { step } => write!(f, "a number went non-finite in `{step}`"),
            Breakdown::EstimateGoodJammed => f.write_str("estimate good, insertion jammed"),
            Breakdown::EstimateOffJammed => {
                f.write_str("estimate off (another feature touched), insertion jammed")
            }
        }
    }
}

/// Classifies a run: `None` when it seated. `final_error` is the final estimate's error
/// (m, deg) against the truth.
#[must_use]
pub fn classify(
    seated: bool,
    failure: Option<&RunFailure>,
    execution: &Execution,
    final_error: (f64, f64),
) -> Option<Breakdown> {
    if seated {
        return None;
    }
    let exec = match failure {
        Some(RunFailure::Exec(e)) => e,
        Some(RunFailure::NonFinite { .. }) => {
            return Some(Breakdown::NonFinite {
                step: String::new(),
            })
        }
        Some(RunFailure::ArmContact { .. }) => return Some(Breakdown::ArmContact),
        _ => {
            let (m, deg) = final_error;
            return Some(if m < GOOD_ESTIMATE_M && deg < GOOD_ESTIMATE_DEG {
                Breakdown::EstimateGoodJammed
            } else {
                Breakdown::EstimateOffJammed
            });
        }
    };
    let step = exec.step().unwrap_or("").to_string();
    Some(match exec {
        ExecFailure::Estimation {
            cause: EstimationFailure::NoContact,
            ..
        } => {
            let kind = execution
                .steps
                .iter()
                .find(|s| s.name == step)
                .map(|s| s.kind);
            if kind == Some(StepKind::Guarded) {
                Breakdown::GuardedMissedFace { step }
            } else {
                Breakdown::NoContact { step }
            }
        }
        ExecFailure::Estimation { .. } => Breakdown::NoUsableData { step },
        ExecFailure::Singular { .. } => Breakdown::Singular { step },
        ExecFailure::Unreachable { .. } => Breakdown::OutOfReach { step },
        ExecFailure::TableClearance { .. } => Breakdown::TableClearance { step },
        ExecFailure::Ik(_)
        | ExecFailure::Plan(_)
        | ExecFailure::Path { .. }
        | ExecFailure::Robot { .. } => Breakdown::PlanOrRobot { step },
        ExecFailure::NonFinite { .. } => Breakdown::NonFinite { step },
        ExecFailure::Rejected { reason, .. } => Breakdown::Rejected {
            step,
            check: reason.name(),
        },
        ExecFailure::Fault { fault, .. } => Breakdown::Fault {
            step,
            fault: fault.name(),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seat::NotSeated;
    use touchfit::control::{ControlError, StopReason};
    use touchfit::estimate::EstimateError;
    use touchfit::kinematics::IkStructureError;
    use touchfit::math::Pose;
    use touchfit::path::{PathError, SingularityReason};
    use touchfit::task::{PlanError, StepRecord};

    fn execution(kind: StepKind) -> Execution {
        Execution {
            steps: vec![StepRecord {
                name: "touch".into(),
                kind,
                t_start: 0.0,
                t_end: 1.0,
                samples: 500,
                stop: StopReason::Completed,
                max_position_error: 0.0,
                knots: 10,
            }],
            recoveries: Vec::new(),
            set_aside: Vec::new(),
            retries: Vec::new(),
            updates: Vec::new(),
            x_wb_final: Pose::identity(),
            failure: None,
            end_time: 1.0,
            belief: touchfit::task::Belief::default(),
        }
    }

    fn cause(f: ExecFailure, kind: StepKind) -> String {
        classify(
            false,
            Some(&RunFailure::Exec(f)),
            &execution(kind),
            (0.0, 0.0),
        )
        .unwrap()
        .to_string()
    }

    fn step() -> String {
        "touch".to_string()
    }

    #[test]
    fn every_exec_failure_maps_to_a_named_cause() {
        let estimation = |cause| ExecFailure::Estimation {
            step: step(),
            cause,
        };
        let g = StepKind::Guarded;
        assert_eq!(
            cause(estimation(EstimationFailure::NoContact), g),
            "guarded move `touch` missed the face"
        );
        assert_eq!(
            cause(estimation(EstimationFailure::NoContact), StepKind::Insert),
            "`touch` ended without reaching contact"
        );
        for c in [
            EstimationFailure::NoContactPoint,
            EstimationFailure::NotAPlane,
            EstimationFailure::NoDirection,
            EstimationFailure::Fit(EstimateError::Invalid("collinear points".into())),
        ] {
            assert_eq!(
                cause(estimation(c), g),
                "no usable contact data from `touch`"
            );
        }
        let singular = ExecFailure::Singular {
            step: step(),
            between: (3, 4),
            reason: SingularityReason::Orientation,
        };
        assert_eq!(cause(singular, g), "path of `touch` went singular");
        let unreachable = ExecFailure::Unreachable {
            step: step(),
            knot: 7,
        };
        assert_eq!(cause(unreachable, g), "a pose of `touch` was out of reach");
        let plan_or_robot = [
            ExecFailure::Plan(PlanError::Incomplete {
                step: step(),
                message: "no direction".into(),
            }),
            ExecFailure::Path {
                step: step(),
                source: PathError::TooFewKnots { found: 1, min: 2 },
            },
            ExecFailure::Robot {
                step: step(),
                source: ControlError::SingularJacobian {
                    pivot_ratio: 1e-12,
                    tolerance: 1e-9,
                },
            },
        ];
        for f in plan_or_robot {
            assert_eq!(cause(f, g), "planning or the robot failed in `touch`");
        }
        let ik = ExecFailure::Ik(IkStructureError {
            model: "other".into(),
            reason: "not a WAM".into(),
        });
        assert_eq!(cause(ik, g), "planning or the robot failed in ``");
    }

    #[test]
    fn completed_runs_are_classified_by_the_final_estimate() {
        let ex = execution(StepKind::Guarded);
        let jam = RunFailure::NotSeated(NotSeated::Jammed {
            axis_error_deg: 5.0,
            height_m: 0.02,
        });
        let good = classify(false, Some(&jam), &ex, (0.001, 0.1)).unwrap();
        assert_eq!(good, Breakdown::EstimateGoodJammed);
        let off = classify(false, Some(&jam), &ex, (0.01, 0.1)).unwrap();
        assert_eq!(off, Breakdown::EstimateOffJammed);
        assert_eq!(classify(true, Some(&jam), &ex, (0.01, 0.1)), None);
    }
}
