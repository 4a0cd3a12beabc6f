//! Stop criteria for guarded and compliant moves (dissertation 3.3, Eq. 32): a move stops
//! when the tool plate falls more than `error_max` (2 cm in the experiments) behind where
//! the plan says it should be, or, optionally, when the estimated contact force (Eq. 22)
//! exceeds a threshold. A stopped move then holds position ([`hold_target`]).
//!
//! A move with a tight threshold can also ask that the point be *blocked* before Eq. 32
//! counts ([`StallCheck`]): joint friction that sticks and slips lets a free arm fall a few
//! millimetres behind its plan while it still moves at the planned speed, and a contact
//! stops the touching point dead.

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
    /// Optional: an error over `position_error_max` stops the move only while the point is
    /// blocked (or once the error passes the check's own hard limit).
    pub stall: Option<StallCheck>,
}

/// When an error over the threshold is a lag, not a contact: the point still covered at
/// least `max_travel_fraction` of the planned travel over the last `window_s` (both taken
/// along the planned travel). A contact that blocks the move stops the point, so its
/// travel over the window falls towards zero; a point held back by the joints' stiction
/// sticks and slips and, over a window longer than a stick, keeps pace with the plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StallCheck {
    /// The window (s) over which travel is compared.
    pub window_s: f64,
    /// The fraction of the planned travel under which the point counts as blocked.
    pub max_travel_fraction: f64,
    /// The error (m) past which the move stops whether or not the point moves.
    pub error_max: f64,
}

/// Travel of the planned and the sensed point over a [`StallCheck`]'s window (m), each the
/// point's position now minus its position at the window's start (or at the move's start,
/// in a move younger than the window).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Travel {
    /// Of the planned point.
    pub planned: Vector3<f64>,
    /// Of the sensed point.
    pub sensed: Vector3<f64>,
}

/// The planned and the sensed point of a move's last ticks, for a [`StallCheck`]'s travel.
#[derive(Debug, Clone)]
pub struct TravelWindow {
    points: std::collections::VecDeque<(Vector3<f64>, Vector3<f64>)>,
    ticks: usize,
}

impl TravelWindow {
    /// An empty window of `window_s` at a control period of `dt` (s): at least one tick.
    #[must_use]
    pub fn new(window_s: f64, dt: f64) -> TravelWindow {
        let ticks = (window_s / dt).round().max(1.0);
        let ticks = if ticks.is_finite() { ticks as usize } else { 1 };
        TravelWindow {
            points: std::collections::VecDeque::with_capacity(ticks + 1),
            ticks,
        }
    }

    /// Adds this tick's planned and sensed point and returns their travel since the window's
    /// start: `ticks` ticks ago, or the first tick added when fewer have been.
    pub fn push(&mut self, planned: Vector3<f64>, sensed: Vector3<f64>) -> Travel {
        if self.points.len() > self.ticks {
            self.points.pop_front();
        }
        self.points.push_back((planned, sensed));
        let (p0, s0) = self.points[0];
        Travel {
            planned: planned - p0,
            sensed: sensed - s0,
        }
    }
}

impl StallCheck {
    /// Whether the point still moves with its plan: its travel along the planned travel is
    /// at least `max_travel_fraction` of the planned travel (never when the plan stands
    /// still or a reading is not finite).
    #[must_use]
    pub fn moving(&self, travel: &Travel) -> bool {
        let planned = travel.planned.norm_squared();
        let along = travel.sensed.dot(&travel.planned);
        planned > 0.0 && along.is_finite() && along >= self.max_travel_fraction * planned
    }
}

impl StopCriteria {
    /// The experiments' criterion: the model's `position_error_max_m` (2 cm), no force
    /// threshold.
    #[must_use]
    pub fn from_model(model: &ArmModel) -> StopCriteria {
        StopCriteria {
            position_error_max: model.control.position_error_max_m,
            force_max: None,
            stall: None,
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
    /// at a singularity). The position test comes first. Without a travel the stall check
    /// (if any) takes the point for blocked.
    #[must_use]
    pub fn check(
        &self,
        p_desired: &Vector3<f64>,
        p_sensed: &Vector3<f64>,
        force: Option<&Vector3<f64>>,
    ) -> Option<StopReason> {
        self.check_travel(p_desired, p_sensed, force, None)
    }

    /// [`check`](Self::check) with the points' travel over the stall check's window: an
    /// error over `position_error_max` but within the stall check's `error_max` does not
    /// stop a point that still moves with its plan ([`StallCheck::moving`]).
    #[must_use]
    pub fn check_travel(
        &self,
        p_desired: &Vector3<f64>,
        p_sensed: &Vector3<f64>,
        force: Option<&Vector3<f64>>,
        travel: Option<&Travel>,
    ) -> Option<StopReason> {
        let error = (p_desired - p_sensed).norm();
        let lagging = |s: &StallCheck| error <= s.error_max && travel.is_some_and(|t| s.moving(t));
        // A NaN error also stops: a broken reading must not keep the move going.
        if error.is_nan()
            || (error > self.position_error_max && !self.stall.as_ref().is_some_and(lagging))
        {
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

    /// A stall check as an insert has it: 5 mm threshold, 2 cm hard limit.
    fn lagging_insert() -> StopCriteria {
        StopCriteria {
            position_error_max: 0.005,
            force_max: None,
            stall: Some(StallCheck {
                window_s: 0.3,
                max_travel_fraction: 0.6,
                error_max: 0.02,
            }),
        }
    }

    #[test]
    fn a_point_that_keeps_pace_is_moving_and_a_blocked_one_is_not() {
        let s = lagging_insert().stall.unwrap();
        let planned = Vector3::new(0.0, -0.0045, 0.0);
        let t = |sensed: Vector3<f64>| s.moving(&Travel { planned, sensed });
        // Along the plan: from 0.6 of it on (overshooting a stick too) it moves.
        assert!(t(planned * 0.601) && t(planned * 1.3));
        assert!(!t(planned * 0.599) && !t(Vector3::zeros()) && !t(-planned));
        // Only the part along the plan counts: sideways travel is no progress.
        assert!(!t(Vector3::new(0.0045, 0.0, 0.0)));
        assert!(t(planned * 0.7 + Vector3::new(0.0, 0.0, 0.003)));
        // A plan that stands still, or a broken reading, is never "moving".
        assert!(!s.moving(&Travel {
            planned: Vector3::zeros(),
            sensed: Vector3::zeros()
        }));
        assert!(!t(Vector3::new(f64::NAN, 0.0, 0.0)));
    }

    #[test]
    fn a_lag_over_the_threshold_stops_only_when_blocked_or_past_the_hard_limit() {
        let c = lagging_insert();
        let p = Vector3::new(0.5, 0.1, 0.3);
        let lag = |e: f64| p + Vector3::new(0.0, e, 0.0);
        let moving = Travel {
            planned: Vector3::new(0.0, -0.0045, 0.0),
            sensed: Vector3::new(0.0, -0.0040, 0.0),
        };
        let blocked = Travel {
            sensed: Vector3::new(0.0, -0.0010, 0.0),
            ..moving
        };
        assert_eq!(c.check_travel(&p, &lag(0.006), None, Some(&moving)), None);
        assert!(matches!(
            c.check_travel(&p, &lag(0.006), None, Some(&blocked)),
            Some(StopReason::PositionError { limit, .. }) if limit == 0.005
        ));
        // Past the hard limit a moving point stops too, and so does any error without a
        // travel, or a NaN.
        assert!(c
            .check_travel(&p, &lag(0.021), None, Some(&moving))
            .is_some());
        assert!(c.check(&p, &lag(0.006), None).is_some());
        let nan = Vector3::new(f64::NAN, 0.0, 0.0);
        assert!(c.check_travel(&p, &nan, None, Some(&moving)).is_some());
        // Under the threshold nothing stops, and without a stall check Eq. 32 is as before.
        assert_eq!(c.check_travel(&p, &lag(0.004), None, Some(&blocked)), None);
        let plain = StopCriteria { stall: None, ..c };
        assert!(plain
            .check_travel(&p, &lag(0.006), None, Some(&moving))
            .is_some());
    }

    #[test]
    fn the_travel_window_spans_its_ticks_or_the_move_so_far() {
        // 0.01 s at 2 ms: 5 ticks back.
        let mut w = TravelWindow::new(0.01, 0.002);
        let at = |k: usize| Vector3::new(k as f64 * 1e-3, 0.0, 0.0);
        let sensed = |k: usize| at(k) * 0.5;
        for k in 0..12 {
            let tr = w.push(at(k), sensed(k));
            let back = k.min(5);
            assert!((tr.planned - (at(k) - at(k - back))).norm() < 1e-15, "{k}");
            assert!((tr.sensed - (sensed(k) - sensed(k - back))).norm() < 1e-15);
        }
        // At least one tick, whatever the window.
        let mut w = TravelWindow::new(0.0, 0.002);
        w.push(at(0), at(0));
        assert_eq!(w.push(at(1), at(1)).planned, at(1));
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
