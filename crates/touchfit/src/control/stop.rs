//! Stop criteria for guarded and compliant moves (dissertation 3.3, Eq. 32): a move stops
//! when the tool plate falls more than `error_max` (2 cm in the experiments) behind where
//! the plan says it should be, or, optionally, when the estimated contact force (Eq. 22)
//! exceeds a threshold. A stopped move then holds position ([`hold_target`]).

use crate::kinematics::fk_frame;
use crate::math::Joints;
use crate::model::ArmModel;
use nalgebra::Vector3;

/// Why a move ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopReason {
    /// The trajectory (and any settling time after it) ran out.
    Completed,
    /// Eq. 32: `|P_desired - P_measured| > error_max` at the tool plate.
    PositionError {
        /// The error (m).
        error: f64,
        /// The threshold (m).
        limit: f64,
    },
    /// The estimated force magnitude (Eq. 22) exceeded the threshold.
    Force {
        /// Estimated force magnitude (N).
        force: f64,
        /// The threshold (N).
        limit: f64,
    },
    /// The follower's watch ([`TickWatch`](crate::control::TickWatch)) found a fault;
    /// the watch holds what it found.
    Fault,
}

impl StopReason {
    /// Whether the move was cut short (a guarded move's "contact").
    #[must_use]
    pub fn is_guard(&self) -> bool {
        !matches!(self, StopReason::Completed)
    }

    /// The reason's short name, as in reports: `completed`, `position_error` or `force`.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            StopReason::Completed => "completed",
            StopReason::PositionError { .. } => "position_error",
            StopReason::Force { .. } => "force",
            StopReason::Fault => "fault",
        }
    }
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::Completed => write!(f, "completed"),
            StopReason::PositionError { error, limit } => write!(
                f,
                "position error {:.1} mm > {:.1} mm (Eq. 32)",
                error * 1e3,
                limit * 1e3
            ),
            StopReason::Force { force, limit } => {
                write!(f, "estimated force {force:.2} N > {limit:.2} N (Eq. 22)")
            }
            StopReason::Fault => write!(f, "a fault was detected"),
        }
    }
}

/// The stop criteria of a guarded or compliant move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopCriteria {
    /// Eq. 32's `error_max` (m): the largest tolerated distance between the desired and
    /// the sensed tool-plate origin. Infinity disables the test.
    pub position_error_max: f64,
    /// Optional threshold on the estimated force magnitude `|F|` of Eq. 22 (N).
    pub force_max: Option<f64>,
}

impl StopCriteria {
    /// The experiments' criterion: the model's `position_error_max_m` (2 cm), no force
    /// threshold.
    #[must_use]
    pub fn from_model(model: &ArmModel) -> StopCriteria {
        StopCriteria {
            position_error_max: model.control.position_error_max_m,
            force_max: None,
        }
    }

    /// The same criteria with a force threshold (N).
    #[must_use]
    pub fn with_force_max(mut self, force_max: f64) -> StopCriteria {
        self.force_max = Some(force_max);
        self
    }

    /// Checks Eq. 32 on tool-plate positions (world, m) and the optional force threshold on
    /// an estimated force (world, N; `None` when no estimate is available this tick, e.g.
    /// at a singularity). The position test comes first.
    #[must_use]
    pub fn check(
        &self,
        p_desired: &Vector3<f64>,
        p_sensed: &Vector3<f64>,
        force: Option<&Vector3<f64>>,
    ) -> Option<StopReason> {
        let error = (p_desired - p_sensed).norm();
        // A NaN error also stops: a broken reading must not keep the move going.
        if error.is_nan() || error > self.position_error_max {
            return Some(StopReason::PositionError {
                error,
                limit: self.position_error_max,
            });
        }
        match (self.force_max, force) {
            (Some(limit), Some(f)) if f.norm().is_nan() || f.norm() > limit => {
                Some(StopReason::Force {
                    force: f.norm(),
                    limit,
                })
            }
            _ => None,
        }
    }

    /// [`check`](Self::check) from joint vectors: desired and sensed tool plates by FK.
    #[must_use]
    pub fn check_joints(
        &self,
        model: &ArmModel,
        q_desired: &Joints,
        q_sensed: &Joints,
        force: Option<&Vector3<f64>>,
    ) -> Option<StopReason> {
        self.check(
            &fk_frame(model, q_desired).p,
            &fk_frame(model, q_sensed).p,
            force,
        )
    }
}

/// The tool-plate position error of Eq. 32, `|P_desired - P_measured|` (m).
#[must_use]
pub fn position_error(model: &ArmModel, q_desired: &Joints, q_sensed: &Joints) -> f64 {
    (fk_frame(model, q_desired).p - fk_frame(model, q_sensed).p).norm()
}

/// The joint target that holds a stopped move where it is: the sensed joints at the stop.
/// (Holding the last *desired* joints instead would keep pushing into whatever stopped
/// the move, with the full saturated torque.)
#[must_use]
pub fn hold_target(q_sensed_at_stop: &Joints) -> Joints {
    *q_sensed_at_stop
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn position_criterion_fires_past_the_threshold_only() {
        let m = ArmModel::wam();
        let s = StopCriteria::from_model(&m);
        assert_eq!(s.position_error_max, 0.02);
        let p = Vector3::new(0.5, 0.1, 0.3);
        assert_eq!(
            s.check(&p, &(p + Vector3::new(0.0, 0.0199, 0.0)), None),
            None
        );
        match s.check(&p, &(p + Vector3::new(0.012, 0.0, 0.0165)), None) {
            Some(StopReason::PositionError { error, limit }) => {
                assert!((error - (0.012f64.hypot(0.0165))).abs() < 1e-15);
                assert_eq!(limit, 0.02);
            }
            other => panic!("{other:?}"),
        }
        // NaN never passes.
        let nan = Vector3::new(f64::NAN, 0.0, 0.0);
        assert!(s.check(&p, &nan, None).is_some());
    }

    #[test]
    fn force_criterion_is_optional() {
        let m = ArmModel::wam();
        let p = Vector3::new(0.5, 0.1, 0.3);
        let f = Vector3::new(3.0, 4.0, 0.0); // 5 N
        assert_eq!(StopCriteria::from_model(&m).check(&p, &p, Some(&f)), None);
        let s = StopCriteria::from_model(&m).with_force_max(4.9);
        assert_eq!(
            s.check(&p, &p, Some(&f)),
            Some(StopReason::Force {
                force: 5.0,
                limit: 4.9
            })
        );
        assert_eq!(s.with_force_max(5.1).check(&p, &p, Some(&f)), None);
        // No estimate this tick: no force stop.
        assert_eq!(s.check(&p, &p, None), None);
        assert!(s
            .check(&p, &p, Some(&f))
            .unwrap()
            .to_string()
            .contains("5.00 N"));
    }

    #[test]
    fn joint_form_uses_forward_kinematics() {
        let m = ArmModel::wam();
        let s = StopCriteria::from_model(&m);
        let q = Joints::from([0.1, 0.8, 0.0, 1.5, 0.0, 0.5, 0.0]);
        let mut q2 = q;
        // Joint 1 turned by 0.1 rad swings the tool plate by about r * 0.1 with r its
        // distance from the base axis.
        q2[0] += 0.1;
        let r = fk_frame(&m, &q).p.xy().norm();
        let err = position_error(&m, &q, &q2);
        assert!((err - 2.0 * r * (0.05f64).sin()).abs() < 1e-12);
        assert_eq!(s.check_joints(&m, &q, &q2, None).is_some(), err > 0.02);
        assert_eq!(hold_target(&q2), q2);
    }
}
