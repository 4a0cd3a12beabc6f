//! The stages of one step, each a function of what the stage before it made: plan (A's path
//! in B's frame), convert (closest IK backwards from the goal, 3.2.1, with the singularity
//! check of 3.2.2), time (Eqs. 30-31, the patch of 4.4 and the spline), follow (the
//! torque-limited controller on the robot with the Eq. 32 stop).

use super::contact::contact_point_a;
use super::{ExecEvent, ExecFailure, StepContext};
use crate::control::{FollowOptions, FollowReport, Phase, StopCriteria, TickRecord};
use crate::kinematics::{fk, WamIk};
use crate::math::{Joints, Pose};
use crate::path::{
    convert_path, patch, time_knots, Conversion, ConvertOptions, Goal, JointSpline, PatchMode,
    PathError, SingularityReason, SpeedLimits,
};
use crate::task::plan::{plan_step, PlannedStep};
use crate::task::{Step, StepKind, Task};
use nalgebra::{Point3, Vector3};

/// Stage plan: the step's path of A in B's frame from where A is now (the sensed joints
/// `q_now` through FK) and the current estimate `x_wb`.
pub(super) fn plan(
    task: &Task,
    step: &Step,
    x_wb: &Pose,
    q_now: &Joints,
) -> Result<PlannedStep, ExecFailure> {
    let x_we_now = fk(&task.arm, q_now);
    plan_step(task, step, x_wb, &x_we_now).map_err(ExecFailure::Plan)
}

/// Stage convert: the step's goal is the IK solution closest to where the arm is now (the
/// path starts there), then backwards from it (3.2.1); a singular or unreachable segment
/// ends the step.
pub(super) fn convert(
    task: &Task,
    ik: &WamIk,
    step: &Step,
    planned: &PlannedStep,
    q_now: &Joints,
) -> Result<Conversion, ExecFailure> {
    let conv = match convert_path(
        &task.arm,
        ik,
        &planned.path,
        &Goal::Closest(*q_now),
        &ConvertOptions::default(),
    ) {
        Ok(c) => c,
        Err(PathError::GoalUnreachable { knot }) => {
            return Err(ExecFailure::Unreachable {
                step: step.name.clone(),
                knot,
            });
        }
        Err(source) => {
            return Err(ExecFailure::Path {
                step: step.name.clone(),
                source,
            })
        }
    };
    match &conv.singularity {
        None => Ok(conv),
        Some(s) => Err(match s.reason {
            SingularityReason::Unreachable => ExecFailure::Unreachable {
                step: step.name.clone(),
                knot: s.between.0,
            },
            reason => ExecFailure::Singular {
                step: step.name.clone(),
                between: s.between,
                reason,
            },
        }),
    }
}

/// Stage time: the converted knots timed under the step's speed limits (Eqs. 30-31), joined
/// to the joints where the arm is now (4.4) and splined.
pub(super) fn time(
    task: &Task,
    step: &Step,
    planned: &PlannedStep,
    conv: &Conversion,
    q_now: &Joints,
    patch_mode: PatchMode,
) -> Result<JointSpline, ExecFailure> {
    let scale = step.speed_scale;
    let path_failure = |source: PathError| ExecFailure::Path {
        step: step.name.clone(),
        source,
    };
    let limits = SpeedLimits::new(
        task.motion.max_linear_speed * scale,
        task.motion.max_angular_speed * scale,
        task.motion.max_joint_speed * scale,
    )
    .map_err(path_failure)?;
    time_knots(
        &planned.path.knots()[conv.valid_from..],
        &conv.joints,
        &limits,
    )
    .and_then(|timing| patch(q_now, &timing.knots, patch_mode, &limits.joint))
    .and_then(|patched| JointSpline::fit(&patched.knots, &limits.joint))
    .map_err(path_failure)
}

/// What following a step produced: the follower's report and, when the step's data are to
/// be estimated from, the sensed joints while tracking with the planned ones.
pub(super) struct Followed {
    pub(super) report: FollowReport,
    pub(super) sensed: Vec<(Joints, Joints)>,
}

/// Stage follow: the stop criteria for the step, then the spline on the robot.
///
/// Eq. 32 applies to every step (for a free move it means an unplanned contact). Contact
/// steps measure the error where A touches (its feature's contact point at the start): the
/// torque-limited wrist lets the plate swing back onto its plan while the part is blocked.
/// Free moves measure it at the tool plate, as Eq. 32 does: the far end of a long part lags
/// in fast free motion without any contact.
pub(super) fn follow(
    ctx: &mut StepContext<'_, '_>,
    index: usize,
    step: &Step,
    planned: &PlannedStep,
    spline: &JointSpline,
    collect: bool,
    sink: &mut dyn FnMut(ExecEvent<'_>),
) -> Result<Followed, ExecFailure> {
    let task = ctx.task;
    let x_ba_start = *planned.x_ba.first().expect("a plan has knots");
    let error_point_e = if step.kind.seeks_contact() || step.kind == StepKind::Slide {
        let p_a = contact_point_a(task, step, &x_ba_start).unwrap_or_else(Point3::origin);
        (task.x_ea * p_a).coords
    } else {
        Vector3::zeros()
    };
    // A slide is planned `penetration` inside the face, so that much error is expected
    // there: Eq. 32's threshold applies to the deviation beyond it.
    let expected_error = if step.kind == StepKind::Slide {
        step.penetration
    } else {
        0.0
    };
    ctx.follower.options = FollowOptions {
        stop: StopCriteria {
            position_error_max: step.stop_error.unwrap_or(task.motion.position_error_max_m)
                + expected_error,
            force_max: step.stop_force,
        },
        error_point_e,
        ..FollowOptions::from_model(&task.arm)
    };
    ctx.follower.orientation_hold = if step.orientation_hold {
        Some(ctx.ik)
    } else {
        None
    };
    let mut sensed: Vec<(Joints, Joints)> = Vec::new();
    let mut tick_sink = |r: &TickRecord| {
        if collect && r.phase == Phase::Track {
            sensed.push((r.q, r.q_planned));
        }
        sink(ExecEvent::Tick { index, record: r });
    };
    let report = match ctx.follower.follow(ctx.robot, spline, &mut tick_sink) {
        Ok(r) => r,
        Err(source) => {
            let time = ctx.robot.state().time;
            return Err(ExecFailure::of_control(&step.name, source, time));
        }
    };
    Ok(Followed { report, sensed })
}

/// The data an estimator works on: the step, the estimate it was planned from, where A
/// started in B's frame, how the move ended and the sensed joints while tracking.
pub(super) struct StepData<'a> {
    pub(super) task: &'a Task,
    pub(super) step: &'a Step,
    pub(super) x_wb: &'a Pose,
    pub(super) x_ba_start: &'a Pose,
    pub(super) report: &'a FollowReport,
    pub(super) sensed: &'a [(Joints, Joints)],
}
