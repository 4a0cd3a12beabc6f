//! The end of a run as on the real cell (dissertation Fig. 37): the hand lets go of A, the
//! arm withdraws, and A is left to come to rest by itself; the physical seat test then
//! scores where it lies ([`crate::seat::seat_at_rest`]).
//!
//! The withdrawal is a scripted move of the lab, not a step of the task: it is planned from
//! the sensed joints and the nominal arm model only (the executor's view of the world),
//! never from the truth. The truth is read only to decide when A is at rest and where it
//! lies.

use crate::LabError;
use nalgebra::{SMatrix, Vector3, Vector6};
use touchfit::control::{JointController, JointPid, PidGains};
use touchfit::dynamics::ArmDynamics;
use touchfit::kinematics::{fk, jacobian_world};
use touchfit::math::{Joints, Pose};
use touchfit::model::ArmModel;
use touchfit::task::Task;
use touchfit_sim::{ArmBody, ContactTruth, Obstacle, SimWorld};

/// How the hand withdraws and when A counts as at rest. Chosen before looking at any
/// outcome; the defaults' reasons are on each field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReleaseOptions {
    /// How far the tool plate backs off along its own -z, away from A (m). Default 5 cm:
    /// well clear of A's end (8 cm beyond the plate in the cradle task), short enough to
    /// stay near the arm's posture.
    pub withdraw_back_m: f64,
    /// How far it rises along the world's z at the same time (m). Default 2 cm, so that the
    /// hand does not drag along the top of B.
    pub withdraw_up_m: f64,
    /// A counts as at rest when its origin, averaged over one window of `rest_time_s`, moved
    /// at less than this speed from the window before (m/s). Default 1 mm/s.
    pub rest_speed_m_s: f64,
    /// ... and its z axis, averaged the same way, turned at less than this (rad/s). Default
    /// 0.01 rad/s (0.6 deg/s).
    pub rest_angular_speed_rad_s: f64,
    /// The window (s). Default 0.1 s (50 control periods).
    ///
    /// The seat test scores A's origin and z axis only, so rest is judged on those: a turn
    /// about A's own z axis is not motion the verdict sees. And it is judged on window means,
    /// not on one tick's velocity: a cylinder released into the cradle's groove rocks about
    /// its axis in rapier by a tenth of a millimetre at about 13 Hz and never damps out (its
    /// instantaneous speeds stay at 1-8 mm/s and 0.02-0.2 rad/s for the whole wait, measured
    /// on the cradle task's own run), while the mean pose stands still; a part that rolls,
    /// slides or tips moves its mean.
    pub rest_time_s: f64,
    /// The longest wait for rest after the withdrawal (s); A is scored where it is then.
    /// Default 2 s (the issue's).
    pub max_wait_s: f64,
}

impl Default for ReleaseOptions {
    fn default() -> Self {
        ReleaseOptions {
            withdraw_back_m: 0.05,
            withdraw_up_m: 0.02,
            rest_speed_m_s: 1e-3,
            rest_angular_speed_rad_s: 0.01,
            rest_time_s: 0.1,
            max_wait_s: 2.0,
        }
    }
}

/// What the release produced: A's pose and contacts at the end, whether it came to rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Settled {
    /// Simulated time of the release (s).
    pub released_at_s: f64,
    /// Seconds from the release until A was at rest (or the wait ended).
    pub settle_s: f64,
    /// A came to rest within the wait ([`ReleaseOptions::rest_time_s`]).
    pub at_rest: bool,
    /// Largest distance of the tool plate's sensed pose from the withdrawal's plan (m).
    pub withdraw_max_error_m: f64,
    /// A's true pose at the end (the simulator's held frame, see
    /// [`scene_for`](crate::scene_for)).
    pub x_wa_sim: Pose,
    /// What A touches at the end (sorted, each once).
    pub touches: Vec<Touch>,
    /// The simulator failed during the wait (A is then not seated).
    pub robot_error: Option<String>,
    /// A's speed (m/s, of its centre of mass) and angular speed (rad/s) at the end.
    pub final_speeds: (f64, f64),
}

/// What A touches at rest.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Touch {
    /// The fixed part of this index (0 is B).
    Part {
        /// Index in the scene's parts.
        index: usize,
    },
    /// The table.
    Table,
    /// Link 1..=7 of the arm.
    Link {
        /// Link number.
        link: usize,
    },
}

impl std::fmt::Display for Touch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Touch::Part { index: 0 } => f.write_str("B"),
            Touch::Part { index } => write!(f, "part {index}"),
            Touch::Table => f.write_str("the table"),
            Touch::Link { link } => write!(f, "arm link {link}"),
        }
    }
}

impl Touch {
    /// What the held part touches in one contact of the truth (`None`: not A's contact).
    #[must_use]
    pub fn of(c: &ContactTruth) -> Option<Touch> {
        match (c.arm, c.obstacle) {
            (ArmBody::Held, Obstacle::Part(index)) => Some(Touch::Part { index }),
            (ArmBody::Held, Obstacle::Table) => Some(Touch::Table),
            (ArmBody::Link(link), Obstacle::Held) => Some(Touch::Link { link }),
            _ => None,
        }
    }
}

/// The controller after the release: the task's gains and torque limits with the arm's own
/// gravity model (the hand is empty now).
fn empty_hand_controller(task: &Task) -> JointController {
    JointController {
        pid: JointPid::new(
            PidGains::from_model(&task.arm),
            task.torque_limits,
            task.torque_limits,
        ),
        gravity_model: Some(ArmDynamics::new(&task.arm)),
    }
}

/// The joints that put the tool plate at `target` (damped least squares from `q0` on the
/// nominal model; a few iterations suffice for a move of centimetres).
fn withdraw_joints(model: &ArmModel, q0: &Joints, target: &Pose) -> Joints {
    let mut q = *q0;
    for _ in 0..20 {
        let x = fk(model, &q);
        let dp = target.translation.vector - x.translation.vector;
        let dr = (target.rotation * x.rotation.inverse()).scaled_axis();
        let e = Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z);
        if e.norm() < 1e-9 {
            break;
        }
        let j = jacobian_world(model, &q);
        let damping = SMatrix::<f64, 6, 6>::identity() * 1e-6;
        let Some(inv) = (j * j.transpose() + damping).try_inverse() else {
            break;
        };
        q += j.transpose() * (inv * e);
    }
    q
}

/// Rest as the seat test sees it: A's origin and z axis averaged over consecutive windows.
struct RestWatch {
    window: f64,
    max_shift_m: f64,
    max_turn_rad: f64,
    dt: f64,
    /// The current window: its start, the sums of the origin and the z axis, the ticks.
    start: Option<f64>,
    sum_p: Vector3<f64>,
    sum_z: Vector3<f64>,
    n: usize,
    /// The window before's mean origin and mean z axis.
    before: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl RestWatch {
    fn new(opts: &ReleaseOptions, dt: f64) -> RestWatch {
        RestWatch {
            window: opts.rest_time_s,
            max_shift_m: opts.rest_speed_m_s * opts.rest_time_s,
            max_turn_rad: opts.rest_angular_speed_rad_s * opts.rest_time_s,
            dt,
            start: None,
            sum_p: Vector3::zeros(),
            sum_z: Vector3::zeros(),
            n: 0,
            before: None,
        }
    }

    /// A's pose at time `t`; true when the window it closes shows A at rest.
    fn tick(&mut self, t: f64, x_wa: &Pose) -> bool {
        let start = *self.start.get_or_insert(t);
        self.sum_p += x_wa.translation.vector;
        self.sum_z += x_wa.rotation * Vector3::z();
        self.n += 1;
        // A window of `window` seconds holds the ticks from start to start + window - dt.
        if t - start < self.window - 1.5 * self.dt {
            return false;
        }
        let p = self.sum_p / self.n as f64;
        let z = self.sum_z / self.n as f64;
        let still = self.before.is_some_and(|(p0, z0)| {
            (p - p0).norm() < self.max_shift_m && z0.angle(&z) < self.max_turn_rad
        });
        self.before = Some((p, z));
        self.start = None;
        self.sum_p = Vector3::zeros();
        self.sum_z = Vector3::zeros();
        self.n = 0;
        still
    }
}

/// Releases A, withdraws the hand and waits for A to come to rest (see [`ReleaseOptions`]).
pub fn release_and_settle(
    task: &Task,
    sim: &mut dyn SimWorld,
    opts: &ReleaseOptions,
) -> Result<Settled, LabError> {
    let dt = sim.period();
    let start = sim.state();
    sim.release_held()
        .map_err(|e| LabError::Release(e.to_string()))?;
    let x_we0 = fk(&task.arm, &start.q);
    let back = x_we0.rotation * Vector3::z() * (-opts.withdraw_back_m);
    let target = Pose::from_parts(
        (x_we0.translation.vector + back + Vector3::z() * opts.withdraw_up_m).into(),
        x_we0.rotation,
    );
    let q1 = withdraw_joints(&task.arm, &start.q, &target);
    // A smooth joint move (zero velocity at both ends) at the task's linear speed.
    let dist = (target.translation.vector - x_we0.translation.vector).norm();
    let duration = (dist / task.motion.max_linear_speed).max(0.2);
    let mut controller = empty_hand_controller(task);
    let mut state = start;
    let mut max_error = 0.0f64;
    let mut rest = RestWatch::new(opts, dt);
    let mut at_rest_at: Option<f64> = None;
    let mut robot_error = None;
    let end = duration + opts.max_wait_s;
    let mut t = 0.0;
    while t < end - 0.5 * dt {
        let s = (t / duration).min(1.0);
        let blend = s * s * (3.0 - 2.0 * s);
        let rate = if s < 1.0 {
            6.0 * s * (1.0 - s) / duration
        } else {
            0.0
        };
        let q_d = start.q + (q1 - start.q) * blend;
        let qd_d = (q1 - start.q) * rate;
        let cmd = controller.update(dt, &q_d, &qd_d, &state.q, &state.qd);
        state = match sim.apply_torques(&cmd.total) {
            Ok(s) => s,
            Err(e) => {
                robot_error = Some(e.to_string());
                break;
            }
        };
        t = state.time - start.time;
        let x_plan = fk(&task.arm, &q_d);
        let x_now = fk(&task.arm, &state.q);
        max_error = max_error.max((x_plan.translation.vector - x_now.translation.vector).norm());
        // Rest counts only once the hand is away.
        if t < duration {
            continue;
        }
        let Some(x_wa) = sim.truth().x_wa else {
            return Err(LabError::NoHeldPart);
        };
        if rest.tick(t, &x_wa) {
            at_rest_at = Some(t);
            break;
        }
    }
    let (v, w) = sim.released_velocity().expect("released above");
    let truth = sim.truth();
    let mut touches: Vec<Touch> = truth.held_touches().filter_map(Touch::of).collect();
    touches.sort_unstable();
    touches.dedup();
    Ok(Settled {
        released_at_s: start.time,
        settle_s: at_rest_at.unwrap_or(t),
        at_rest: at_rest_at.is_some(),
        withdraw_max_error_m: max_error,
        x_wa_sim: truth.x_wa.ok_or(LabError::NoHeldPart)?,
        touches,
        robot_error,
        final_speeds: (v.norm(), w.norm()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    /// Ticks of a 500 Hz watch over `seconds` of A's poses `at(t)`; the first time it finds
    /// rest.
    fn first_rest(at: &dyn Fn(f64) -> Pose, seconds: f64) -> Option<f64> {
        let dt = 0.002;
        let mut w = RestWatch::new(&ReleaseOptions::default(), dt);
        (0..(seconds / dt).round() as usize)
            .map(|k| k as f64 * dt)
            .find(|&t| w.tick(t, &at(t)))
    }

    /// A cylinder's pose rocking as in the groove: its origin swinging by `amp` m across at
    /// 13 Hz, spinning about its own axis (z) by amp / r, plus a drift of `v` m/s along x and
    /// a tilt of `tilt` rad/s about x.
    fn rocking(amp: f64, v: f64, tilt: f64) -> impl Fn(f64) -> Pose {
        move |t: f64| {
            let s = (2.0 * std::f64::consts::PI * 13.0 * t).sin();
            Translation3::new(amp * s + v * t, 0.0, 0.0)
                * UnitQuaternion::from_euler_angles(tilt * t, 0.0, amp * s / 0.041)
        }
    }

    #[test]
    fn a_rocking_part_whose_mean_pose_stands_is_at_rest_after_two_windows() {
        // 0.1 mm of rocking and 2.4 mrad of spin about its own axis (instantaneous speeds of
        // 8 mm/s and 0.2 rad/s: the rapier groove's): at rest when the second window closes.
        let t = first_rest(&rocking(1e-4, 0.0, 0.0), 1.0).expect("at rest");
        assert!((t - 0.198).abs() < 1e-9, "{t}");
    }

    #[test]
    fn a_part_that_drifts_or_tips_is_not_at_rest() {
        // 2 mm/s along the floor, or 0.02 rad/s of tilt, each twice the default's limit.
        assert_eq!(first_rest(&rocking(1e-4, 2e-3, 0.0), 2.0), None);
        assert_eq!(first_rest(&rocking(1e-4, 0.0, 0.02), 2.0), None);
        // Half the limits: at rest.
        assert!(first_rest(&rocking(1e-4, 5e-4, 0.0), 2.0).is_some());
        assert!(first_rest(&rocking(1e-4, 0.0, 5e-3), 2.0).is_some());
    }

    #[test]
    fn rest_needs_a_still_window_after_a_moving_one() {
        // Moving at 5 mm/s until 0.5 s, then still: rest two windows later at the earliest.
        let at = |t: f64| -> Pose {
            Translation3::new(5e-3 * t.min(0.5), 0.0, 0.0) * UnitQuaternion::identity()
        };
        let t = first_rest(&at, 2.0).expect("at rest");
        assert!(t > 0.5 && t < 0.75, "{t}");
    }
}
