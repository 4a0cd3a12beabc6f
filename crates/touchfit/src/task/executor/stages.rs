//! The stages of one step, each a function of what the stage before it made: plan (A's path
//! in B's frame), convert (closest IK backwards from the goal, 3.2.1, with the singularity
//! check of 3.2.2), time (Eqs. 30-31, the patch of 4.4 and the spline), follow (the
//! torque-limited controller on the robot with the Eq. 32 stop).

use super::contact::contact_point_a;
use super::faults::{Fault, StepWatch};
use super::{ExecEvent, ExecFailure, StepContext};
use crate::control::{FollowOptions, FollowReport, Phase, StallCheck, StopCriteria, TickRecord};
use crate::kinematics::{closest_clear_ik, fk, Clearance, WamIk};
use crate::math::{Joints, Pose};
use crate::path::{
    convert_path, convert_path_forward, patch, time_knots, Conversion, ConvertOptions, Goal,
    JointSpline, PatchMode, PathError, SingularityReason, SpeedLimits,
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
/// ends the step. When that plan brings a link closer to the table than the task's keep-out
/// allows, the goal becomes the closest solution that clears it ([`closest_clear_ik`]) and
/// the path is converted again; a plan that still does not clear ends the step
/// ([`ExecFailure::TableClearance`]) before the arm moves.
pub(super) fn convert(
    task: &Task,
    ik: &WamIk,
    step: &Step,
    planned: &PlannedStep,
    q_now: &Joints,
) -> Result<Conversion, ExecFailure> {
    let conv = convert_near(task, ik, step, planned, q_now)?;
    let Some(low) = too_low(task, &conv, q_now) else {
        return Ok(conv);
    };
    let clear_goal = closest_clear_ik(
        &task.arm,
        ik,
        planned.path.goal(),
        q_now,
        CLEAR_GOAL_STEP,
        &task.keepout,
    );
    let Some(goal) = clear_goal else {
        return Err(clearance_failure(task, step, low));
    };
    // The grid solution is the reference of a closest-IK goal rather than the goal itself:
    // the analytic IK on a grid theta3 can be 1e-5 rad off the knot's orientation, more than
    // an exact goal may be, and the refined search from it lands on the same posture.
    let conv = convert_from(task, ik, step, planned, &Goal::Closest(goal.joints))?;
    match too_low(task, &conv, q_now) {
        None => Ok(conv),
        Some(low) => Err(clearance_failure(task, step, low)),
    }
}

/// The path of `planned` converted backwards from the goal closest to `q_now` (3.2.1), or,
/// when that conversion is singular or starts far from the arm, forwards from `q_now`.
///
/// The closest goal is found at the path's far end, so nothing ties its redundancy (theta3,
/// and the split of a turn between joints 5 and 7 near the wrist singularity) to the arm's at
/// the start: when the path crosses the wrist singularity the backwards walk can arrive on
/// another branch, and stop there (a singular segment) or start [`PATCH_FAR`] or more away in
/// joint space, which the patch of 4.4 would cover by a joint-space swing with A against B.
/// The forward conversion ([`convert_path_forward`]) keeps the arm's own branch; it is used
/// when it is complete and starts nearer than [`PATCH_FAR`]; otherwise the backwards one
/// stands, with its failure if it had one.
fn convert_near(
    task: &Task,
    ik: &WamIk,
    step: &Step,
    planned: &PlannedStep,
    q_now: &Joints,
) -> Result<Conversion, ExecFailure> {
    let first = convert_from(task, ik, step, planned, &Goal::Closest(*q_now));
    if first
        .as_ref()
        .is_ok_and(|c| patch_span(c, q_now) < PATCH_FAR)
    {
        return first;
    }
    let singular = matches!(first, Err(ExecFailure::Singular { .. }));
    if first.is_err() && !singular {
        return first; // out of reach or a bad path: no walk changes that
    }
    let forward = convert_path_forward(
        &task.arm,
        ik,
        &planned.path,
        q_now,
        &ConvertOptions::default(),
    );
    match forward {
        Ok(c) if c.is_complete() && patch_span(&c, q_now) < PATCH_FAR => Ok(c),
        _ => first,
    }
}

/// The largest joint change (rad) of the patch from `q_now` to the conversion's first knot.
fn patch_span(conv: &Conversion, q_now: &Joints) -> f64 {
    conv.joints
        .first()
        .map_or(f64::INFINITY, |q| (q - q_now).abs().max())
}

/// A patch (rad, the largest joint change from the arm's joints to a plan's first knot)
/// beyond which the executor looks for a conversion that starts nearer. Along the cradle's
/// runs the patches are under 0.13 rad (the largest, a free-space approach, 0.11); a
/// conversion that came through the wrist singularity on the other branch starts 0.5 rad or
/// more away in joints 5 and 7.
const PATCH_FAR: f64 = 0.3;

/// theta3 grid spacing (rad) of the search for a goal that clears the table.
const CLEAR_GOAL_STEP: f64 = 0.01;

/// How much lower than where it is now a link may be planned (m) when the arm already stands
/// within the keep-out's margin (a sagging elbow at the margin must not fail the next step on
/// its own first knot).
const CLEARANCE_ALLOWANCE_M: f64 = 0.005;

/// The first place of `conv` (`None` for the joint-space link from `q_now` to its first
/// knot, else the path knot) whose lowest link is below what the step may reach: the keep-out's
/// margin, or where the arm is now less [`CLEARANCE_ALLOWANCE_M`] when that is lower.
fn too_low(task: &Task, conv: &Conversion, q_now: &Joints) -> Option<(Option<usize>, Clearance)> {
    let keep = &task.keepout;
    let now = keep.lowest(&task.arm, q_now)?;
    let required = keep.margin.min(now.distance - CLEARANCE_ALLOWANCE_M);
    let low = |q: &Joints| keep.lowest(&task.arm, q).filter(|c| c.distance < required);
    // The joint-space link to the first knot (the patch of 4.4), sampled.
    if let Some(first) = conv.joints.first() {
        for k in 1..=LINK_SAMPLES {
            let s = k as f64 / LINK_SAMPLES as f64;
            if let Some(c) = low(&(q_now + (first - q_now) * s)) {
                return Some((None, c));
            }
        }
    }
    conv.joints
        .iter()
        .enumerate()
        .find_map(|(k, q)| low(q).map(|c| (Some(conv.valid_from + k), c)))
}

/// Samples of the joint-space link from the current joints to a plan's first knot.
const LINK_SAMPLES: usize = 16;

fn clearance_failure(
    task: &Task,
    step: &Step,
    (knot, c): (Option<usize>, Clearance),
) -> ExecFailure {
    ExecFailure::TableClearance {
        step: step.name.clone(),
        link: c.link,
        knot,
        distance_m: c.distance,
        margin_m: task.keepout.margin,
    }
}

/// The path of `planned` converted backwards from `goal`, with its failures named.
fn convert_from(
    task: &Task,
    ik: &WamIk,
    step: &Step,
    planned: &PlannedStep,
    goal: &Goal,
) -> Result<Conversion, ExecFailure> {
    let conv = match convert_path(
        &task.arm,
        ik,
        &planned.path,
        goal,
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
    /// The mean Eq. 22 force (world, exerted by the arm) over the last
    /// [`STOP_FORCE_TICKS`] ticks that had one; `None` when none had.
    pub(super) stop_force: Option<Vector3<f64>>,
    /// A fault the watch found during the move (the move stopped there).
    pub(super) fault: Option<Fault>,
}

/// Ticks at the end of a move whose Eq. 22 forces are averaged (50 ms at 500 Hz).
const STOP_FORCE_TICKS: usize = 25;

/// Stage follow: the stop criteria for the step, then the spline on the robot.
///
/// Eq. 32 applies to every step (for a free move it means an unplanned contact). Contact
/// steps measure the error where A touches (its feature's contact point at the start): the
/// torque-limited wrist lets the plate swing back onto its plan while the part is blocked.
/// Free moves measure it at the tool plate, as Eq. 32 does: the far end of a long part lags
/// in fast free motion without any contact.
#[allow(clippy::too_many_arguments)]
pub(super) fn follow(
    ctx: &mut StepContext<'_, '_>,
    index: usize,
    step: &Step,
    x_wb: &Pose,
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
            stall: stall_check(task, step),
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
    let mut forces: std::collections::VecDeque<Vector3<f64>> =
        std::collections::VecDeque::with_capacity(STOP_FORCE_TICKS);
    let mut tick_sink = |r: &TickRecord| {
        if collect && r.phase == Phase::Track {
            sensed.push((r.q, r.q_planned));
        }
        if let (Some(f), Phase::Track) = (&r.force, r.phase) {
            if forces.len() == STOP_FORCE_TICKS {
                forces.pop_front();
            }
            forces.push_back(f.force);
        }
        sink(ExecEvent::Tick { index, record: r });
    };
    let mut watch = StepWatch::new(
        task,
        step,
        x_wb,
        error_point_e,
        ctx.opts.contact_fraction,
        ctx.robot.period(),
        ctx.last_q,
    );
    let followed = ctx
        .follower
        .follow_watched(ctx.robot, spline, &mut watch, &mut tick_sink);
    ctx.last_q = watch.last_q;
    let report = match followed {
        Ok(r) => r,
        Err(source) => {
            let time = ctx.robot.state().time;
            return Err(ExecFailure::of_control(&step.name, source, time));
        }
    };
    let stop_force =
        (!forces.is_empty()).then(|| forces.iter().sum::<Vector3<f64>>() / forces.len() as f64);
    Ok(Followed {
        report,
        sensed,
        stop_force,
        fault: watch.found,
    })
}

/// The stall check of an insert whose `stop_error` is tighter than the task's Eq. 32
/// threshold: its descent is free until A lands, and joint friction that sticks and slips
/// can hold the point that far behind its plan while it still moves; the stop then waits
/// for the point to be blocked, up to the task's threshold. Other moves keep Eq. 32 as it
/// is: a `slide_to_stop` slides on B all along, and a lag there is B's friction or a snag,
/// which its stop must catch; a guarded touch's false stop is rejected by its estimate's
/// checks, and pushing on into a face yaws A on the torque-limited wrist.
fn stall_check(task: &Task, step: &Step) -> Option<StallCheck> {
    let hard = task.motion.position_error_max_m;
    let tight = step.stop_error.is_some_and(|e| e < hard);
    let on = task.monitor.stall_travel_fraction > 0.0;
    (on && tight && step.kind == StepKind::Insert).then_some(StallCheck {
        window_s: task.monitor.stall_window_s,
        max_travel_fraction: task.monitor.stall_travel_fraction,
        error_max: hard,
    })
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
    /// The control period (s): one entry of `sensed` per period.
    pub(super) period_s: f64,
}

#[cfg(test)]
mod tests {
    use super::stall_check;
    use crate::task::{StepKind, Task};
    use std::path::Path;

    #[test]
    fn only_an_insert_with_a_tight_stop_error_gets_the_stall_check() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml");
        let mut task = Task::from_file(path).unwrap();
        let step = |name: &str| task.steps.iter().find(|s| s.name == name).unwrap().clone();
        // The put-down: an insert stopping 5 mm past its touch, under the task's 2 cm.
        let put_down = step("put_down");
        assert_eq!(put_down.kind, StepKind::Insert);
        let s = stall_check(&task, &put_down).expect("the put-down has the check");
        assert_eq!(s.error_max, task.motion.position_error_max_m);
        assert_eq!(
            (s.window_s, s.max_travel_fraction),
            (
                task.monitor.stall_window_s,
                task.monitor.stall_travel_fraction
            )
        );
        // A slide-to-stop and a guarded touch with the same 5 mm keep Eq. 32 as it is.
        for name in ["slide_in", "touch_side"] {
            let s = step(name);
            assert_eq!(s.stop_error, Some(0.005), "{name}");
            assert!(stall_check(&task, &s).is_none(), "{name}");
        }
        // An insert without a tighter threshold has nothing to defer to.
        let mut loose = put_down.clone();
        loose.stop_error = None;
        assert!(stall_check(&task, &loose).is_none());
        // And a fraction of 0 turns the check off.
        task.monitor.stall_travel_fraction = 0.0;
        assert!(stall_check(&task, &put_down).is_none());
    }
}
