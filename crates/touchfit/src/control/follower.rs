//! The joint trajectory follower: runs the control loop of Fig. 9 tick by tick against a
//! [`Robot`], with the stop criteria of Eq. 32, the optional force threshold (Eq. 22), the
//! optional orientation hold of 3.3, and a per-tick log streamed to a sink as the run goes.
//!
//! One tick, at sensed state (t, q, qd):
//! 1. sample the reference at the move's time `t - t0`: planned joints and velocities;
//! 2. (orientation hold) replace the wrist target by Eq. 107 on the sensed joints 1-4;
//! 3. controller (Eq. 17): `tau = G_hat(q) + sat(PID)`;
//! 4. force estimate (Eq. 22) from `tau_PID` if asked for;
//! 5. stop test (Eq. 32 on the planned vs sensed tool plate; force threshold);
//! 6. apply `tau` for one period (or, on a stop, switch to holding the sensed joints).

use crate::control::force::{estimate_force_from_frames, ForceEstimate};
use crate::control::orientation::orientation_hold_target;
use crate::control::pid::{JointController, TorqueCommand};
use crate::control::reference::JointReference;
use crate::control::stop::{hold_target, StopCriteria, StopReason, TravelWindow};
use crate::control::ControlError;
use crate::kinematics::{fk_frame, link_frames, Frame, WamIk};
use crate::math::{Joints, DOF};
use crate::model::ArmModel;
use crate::robot::{Robot, RobotState};
use nalgebra::Vector3;

/// A check on every tracking tick besides the stop criteria: a fault detector. When it
/// fires the move stops on that tick ([`StopReason::Fault`]) and the arm holds where it is
/// sensed, as after a guard stop; the watch keeps what it found.
pub trait TickWatch {
    /// Whether the move must stop at this tick (`record.stop` is still `None`).
    fn fault(&mut self, record: &TickRecord) -> bool;
}

/// The watch that never fires.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoWatch;

impl TickWatch for NoWatch {
    fn fault(&mut self, _: &TickRecord) -> bool {
        false
    }
}

/// What the follower does besides tracking.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FollowOptions {
    /// Stop criteria (Eq. 32 and an optional force threshold).
    pub stop: StopCriteria,
    /// Time (s) to keep tracking the final point after the reference ends, so the arm
    /// settles before the move counts as completed. Default 0.2 s.
    pub settle_time: f64,
    /// Time (s) to hold the sensed joints after a guard stop (logged as
    /// [`Phase::Hold`]). Default 0: return at once, and the caller commands the hold
    /// ([`FollowReport::hold`]) from the next tick on (the robot keeps nothing applied
    /// beyond the period it was given).
    pub hold_time: f64,
    /// Compute the Eq. 22 force estimate every tick (needed for a force threshold; also
    /// logged). Default true.
    pub estimate_force: bool,
    /// Point of the estimate in the tool-plate frame (m); the plate origin by default.
    pub force_point_e: Vector3<f64>,
    /// Clear the PID integral at the start of the move. Default true.
    pub reset_integral: bool,
    /// The point (tool-plate frame, m) whose planned and sensed positions give Eq. 32's
    /// error; the plate origin by default. With a long held part the torque-limited wrist
    /// can yield and swing the plate back onto its plan while the part's tip stays blocked,
    /// so a contact move measures the error where the part touches.
    pub error_point_e: Vector3<f64>,
}

impl FollowOptions {
    /// The experiments' options: 2 cm position-error stop, no force threshold, 0.2 s
    /// settling, force estimate at the tool plate.
    #[must_use]
    pub fn from_model(model: &ArmModel) -> FollowOptions {
        FollowOptions {
            stop: StopCriteria::from_model(model),
            settle_time: 0.2,
            hold_time: 0.0,
            estimate_force: true,
            force_point_e: Vector3::zeros(),
            reset_integral: true,
            error_point_e: Vector3::zeros(),
        }
    }
}

/// Which part of the move a tick belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Following the reference (including the settling time).
    Track,
    /// Holding the sensed joints after a stop.
    Hold,
}

/// One tick of the log: what was sensed, commanded and decided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickRecord {
    /// Robot time of the sensed state (s).
    pub time: f64,
    /// Tick number in this move, from 0.
    pub tick: usize,
    /// Track or hold.
    pub phase: Phase,
    /// The planned joints at this time (the reference; the hold target while holding).
    pub q_planned: Joints,
    /// The joint target given to the PID (the planned joints, wrist replaced under
    /// orientation hold).
    pub q_target: Joints,
    /// Sensed joints (rad).
    pub q: Joints,
    /// Sensed joint velocities (rad/s).
    pub qd: Joints,
    /// The commanded torques and their parts (all zero on the tick that stops, where
    /// nothing is applied: the hold takes over).
    pub torque: TorqueCommand,
    /// Eq. 32 error between the planned and the sensed tool plate (m).
    pub position_error: f64,
    /// Eq. 22 estimate from this tick's `tau_PID`; `None` if not asked for or singular.
    pub force: Option<ForceEstimate>,
    /// Set on the tick a stop criterion fired (and on the last tick of a completed move).
    pub stop: Option<StopReason>,
    /// Under orientation hold: whether Eq. 107 gave the wrist (false = planned fallback).
    pub wrist_from_ik: Option<bool>,
}

impl TickRecord {
    /// Column names for [`csv_row`](Self::csv_row).
    #[must_use]
    pub fn csv_header() -> String {
        let mut h = vec!["time".to_string(), "tick".into(), "phase".into()];
        for name in ["q_planned", "q", "qd", "tau", "tau_pid"] {
            for j in 1..=7 {
                h.push(format!("{name}{j}"));
            }
        }
        for c in ["position_error", "fx", "fy", "fz", "mx", "my", "mz", "stop"] {
            h.push(c.into());
        }
        h.join(",")
    }

    /// The record as one CSV line (no newline); empty fields where there is no estimate.
    #[must_use]
    pub fn csv_row(&self) -> String {
        let mut r = vec![
            format!("{:.6}", self.time),
            self.tick.to_string(),
            match self.phase {
                Phase::Track => "track".into(),
                Phase::Hold => "hold".into(),
            },
        ];
        for v in [
            &self.q_planned,
            &self.q,
            &self.qd,
            &self.torque.total,
            &self.torque.pid,
        ] {
            r.extend(v.iter().map(|x| format!("{x:.9}")));
        }
        r.push(format!("{:.9}", self.position_error));
        match &self.force {
            Some(f) => {
                r.extend(f.force.iter().map(|x| format!("{x:.6}")));
                r.extend(f.torque.iter().map(|x| format!("{x:.6}")));
            }
            None => r.extend(std::iter::repeat_n(String::new(), 6)),
        }
        r.push(match &self.stop {
            None => String::new(),
            Some(StopReason::Completed) => "completed".into(),
            Some(StopReason::PositionError { .. }) => "position_error".into(),
            Some(StopReason::Force { .. }) => "force".into(),
            Some(StopReason::Fault) => "fault".into(),
        });
        r.join(",")
    }
}

/// The outcome of a move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FollowReport {
    /// Why it ended.
    pub stop: StopReason,
    /// Robot time at which it ended (the stop, or the end of settling), s.
    pub stop_time: f64,
    /// The joints held after the move: the sensed joints at a guard stop
    /// ([`hold_target`]), else the reference's final point.
    pub hold: Joints,
    /// Ticks run (tracking and holding).
    pub ticks: usize,
    /// Largest Eq. 32 error seen while tracking (m).
    pub max_position_error: f64,
    /// The last sensed state.
    pub final_state: RobotState,
    /// Ticks on which the orientation hold fell back to the planned wrist.
    pub wrist_fallbacks: usize,
}

/// Where one tracking tick stands in its move.
struct Tick {
    /// The control period (s).
    dt: f64,
    /// Time into the move (s).
    t: f64,
    /// Whether the reference and the settle time have run out.
    completed: bool,
    /// The tick's index in the move.
    index: usize,
}

/// Runs joint trajectories on a [`Robot`] with the controller of Eq. 17 and the stop
/// criteria of 3.3. Owns the controller (its integral carries over between moves unless
/// reset); borrows the model and, for the orientation hold, the IK solver.
#[derive(Debug, Clone)]
pub struct TrajectoryFollower<'a> {
    /// The arm model (FK for Eq. 32, Jacobians for Eq. 22).
    pub model: &'a ArmModel,
    /// The joint controller.
    pub controller: JointController,
    /// Options.
    pub options: FollowOptions,
    /// When set, joints 5-7 hold the planned tool orientation (3.3, Eq. 107).
    pub orientation_hold: Option<&'a WamIk>,
}

impl<'a> TrajectoryFollower<'a> {
    /// A follower with the given controller and the experiments' options.
    #[must_use]
    pub fn new(model: &'a ArmModel, controller: JointController) -> TrajectoryFollower<'a> {
        TrajectoryFollower {
            model,
            controller,
            options: FollowOptions::from_model(model),
            orientation_hold: None,
        }
    }

    /// Runs `reference` from the robot's current time, calling `sink` with every tick's
    /// record as it happens (write it to a file there to stream the log). Returns the
    /// outcome; robot failures and non-finite sensor readings end the move with an error.
    pub fn follow(
        &mut self,
        robot: &mut dyn Robot,
        reference: &dyn JointReference,
        sink: &mut dyn FnMut(&TickRecord),
    ) -> Result<FollowReport, ControlError> {
        self.follow_watched(robot, reference, &mut NoWatch, sink)
    }

    /// [`follow`](Self::follow) with `watch` asked on every tracking tick whether the move
    /// must stop for a fault.
    pub fn follow_watched(
        &mut self,
        robot: &mut dyn Robot,
        reference: &dyn JointReference,
        watch: &mut dyn TickWatch,
        sink: &mut dyn FnMut(&TickRecord),
    ) -> Result<FollowReport, ControlError> {
        let dt = robot.period();
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ControlError::NotFinite {
                what: "robot control period",
            });
        }
        if self.options.reset_integral {
            self.controller.pid.reset();
        }
        let mut state = robot.state();
        let t0 = state.time;
        let end = reference.duration() + self.options.settle_time.max(0.0);
        let mut ticks = 0usize;
        let mut max_err = 0.0f64;
        let mut fallbacks = 0usize;
        // Half a period of slack so that float accumulation of robot time does not add or
        // drop the last tick.
        let eps = 0.5 * dt;
        let mut window = self
            .options
            .stop
            .stall
            .map(|s| TravelWindow::new(s.window_s, dt));
        loop {
            check_state(&state)?;
            let t = state.time - t0;
            let tick = Tick {
                dt,
                t,
                completed: t >= end - eps,
                index: ticks,
            };
            let (record, cmd) = self.track_tick(&tick, reference, &state, window.as_mut(), watch);
            if record.wrist_from_ik == Some(false) {
                fallbacks += 1;
            }
            max_err = max_err.max(record.position_error);
            let stop = record.stop;
            sink(&record);
            ticks += 1;
            match stop {
                Some(StopReason::Completed) => {
                    return Ok(FollowReport {
                        stop: StopReason::Completed,
                        stop_time: state.time,
                        hold: reference.sample(reference.duration()).0,
                        ticks,
                        max_position_error: max_err,
                        final_state: state,
                        wrist_fallbacks: fallbacks,
                    });
                }
                Some(reason) => {
                    let stop_time = state.time;
                    let hold = hold_target(&state.q);
                    state = self.hold(robot, &hold, stop_time, &mut ticks, sink)?;
                    return Ok(FollowReport {
                        stop: reason,
                        stop_time,
                        hold,
                        ticks,
                        max_position_error: max_err,
                        final_state: state,
                        wrist_fallbacks: fallbacks,
                    });
                }
                None => {
                    check_torque(state.time, &cmd.total)?;
                    state = robot.apply_torques(&cmd.total)?;
                }
            }
        }
    }

    /// Eq. 17 at the sensed `state`, its gravity model on the sensed frames `sensed`.
    fn command(
        &mut self,
        dt: f64,
        q_d: &Joints,
        qd_d: &Joints,
        state: &RobotState,
        sensed: &[Frame; DOF],
    ) -> TorqueCommand {
        let (q, qd, dh) = (&state.q, &state.qd, &self.model.dh);
        self.controller
            .update_with_frames(dt, q_d, qd_d, q, qd, dh, sensed)
    }

    /// One tracking tick (`tick`): the target (with the orientation hold of Eq. 107), the
    /// Eq. 32 error, the controller, the Eq. 22 force estimate and the stop criteria (with
    /// the travel over the stall check's `window`, when the criteria have one).
    /// Returns the tick's record (its torque zeroed if the move stops here) and the command.
    fn track_tick(
        &mut self,
        tick: &Tick,
        reference: &dyn JointReference,
        state: &RobotState,
        window: Option<&mut TravelWindow>,
        watch: &mut dyn TickWatch,
    ) -> (TickRecord, TorqueCommand) {
        let Tick {
            dt,
            t,
            completed,
            index,
        } = *tick;
        let (q_planned, qd_planned) = reference.sample(t);
        let mut wrist_from_ik = None;
        // Each configuration's forward kinematics once: the planned tool plate serves the
        // orientation hold and the Eq. 32 error, the sensed links the error and Eq. 22.
        let f_planned = fk_frame(self.model, &q_planned);
        let q_target = match self.orientation_hold {
            Some(ik) => {
                let h = orientation_hold_target(ik, &q_planned, &state.q, &f_planned.r);
                wrist_from_ik = Some(h.from_ik);
                h.q
            }
            None => q_planned,
        };
        let sensed = link_frames(self.model, &state.q);
        let at = |f: &Frame| f.r * self.options.error_point_e + f.p;
        let p_planned = at(&f_planned);
        let p_sensed = at(&sensed[DOF - 1]);
        let position_error = (p_planned - p_sensed).norm();
        let cmd = self.command(dt, &q_target, &qd_planned, state, &sensed);
        let force = if self.options.estimate_force {
            estimate_force_from_frames(&sensed, &cmd.pid, &self.options.force_point_e).ok()
        } else {
            None
        };
        let travel = window.map(|w| w.push(p_planned, p_sensed));
        let guard = self.options.stop.check_travel(
            &p_planned,
            &p_sensed,
            force.as_ref().map(|f| &f.force),
            travel.as_ref(),
        );
        let mut record = TickRecord {
            time: state.time,
            tick: index,
            phase: Phase::Track,
            q_planned,
            q_target,
            q: state.q,
            qd: state.qd,
            torque: cmd,
            position_error,
            force,
            stop: None,
            wrist_from_ik,
        };
        let stop = guard
            .or_else(|| watch.fault(&record).then_some(StopReason::Fault))
            .or(completed.then_some(StopReason::Completed));
        if stop.is_some() {
            record.torque = TorqueCommand {
                total: Joints::zeros(),
                pid: Joints::zeros(),
                gravity: Joints::zeros(),
            };
        }
        record.stop = stop;
        (record, cmd)
    }

    /// Holds `hold` for the configured hold time after a stop at `stop_time`. The integral
    /// is cleared first: it had wound up pushing into whatever stopped the move.
    fn hold(
        &mut self,
        robot: &mut dyn Robot,
        hold: &Joints,
        stop_time: f64,
        ticks: &mut usize,
        sink: &mut dyn FnMut(&TickRecord),
    ) -> Result<RobotState, ControlError> {
        self.controller.pid.reset();
        let dt = robot.period();
        let mut state = robot.state();
        let z = Joints::zeros();
        let error_point = self.options.error_point_e;
        let at = |f: &Frame| f.r * error_point + f.p;
        let p_hold = at(&fk_frame(self.model, hold));
        while state.time - stop_time < self.options.hold_time - 0.5 * dt {
            let sensed = link_frames(self.model, &state.q);
            let cmd = self.command(dt, hold, &z, &state, &sensed);
            let force = if self.options.estimate_force {
                estimate_force_from_frames(&sensed, &cmd.pid, &self.options.force_point_e).ok()
            } else {
                None
            };
            let record = TickRecord {
                time: state.time,
                tick: *ticks,
                phase: Phase::Hold,
                q_planned: *hold,
                q_target: *hold,
                q: state.q,
                qd: state.qd,
                torque: cmd,
                position_error: (p_hold - at(&sensed[DOF - 1])).norm(),
                force,
                stop: None,
                wrist_from_ik: None,
            };
            sink(&record);
            *ticks += 1;
            check_torque(state.time, &cmd.total)?;
            state = robot.apply_torques(&cmd.total)?;
            check_state(&state)?;
        }
        Ok(state)
    }

    /// [`follow`](Self::follow) collecting the log in memory.
    pub fn follow_collect(
        &mut self,
        robot: &mut dyn Robot,
        reference: &dyn JointReference,
    ) -> Result<(FollowReport, Vec<TickRecord>), ControlError> {
        let mut log = Vec::new();
        let report = self.follow(robot, reference, &mut |r| log.push(*r))?;
        Ok((report, log))
    }
}

/// A NaN or infinite torque is never sent: it ends the move naming the joint and the time.
fn check_torque(time: f64, tau: &Joints) -> Result<(), ControlError> {
    match tau.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(ControlError::BadTorque {
            time,
            joint: i + 1,
            value: tau[i],
        }),
        None => Ok(()),
    }
}

fn check_state(state: &RobotState) -> Result<(), ControlError> {
    if !state.time.is_finite() {
        return Err(ControlError::NotFinite { what: "robot time" });
    }
    for i in 0..7 {
        if !state.q[i].is_finite() || !state.qd[i].is_finite() {
            return Err(ControlError::BadState {
                time: state.time,
                joint: i + 1,
            });
        }
    }
    Ok(())
}
