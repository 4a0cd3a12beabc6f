//! The executor: the outer loop of the dissertation's Fig. 10.
//!
//! For each step, in named stages ([`stages`]): plan the Cartesian path of A in B's frame
//! from the current estimate of x_wb, convert it backwards from its goal with the
//! singularity check (3.2.1-3.2.2), time it (Eqs. 30-31), patch it onto the joints where the
//! arm is now and spline it (4.4), follow it on the [`Robot`] with the torque-limited joint
//! controller and the stop criteria (2.3.2, Eq. 32); after an exploratory step, estimate from
//! the contact data (one file per estimator) and update x_wb so that the model stays in
//! contact where contact was observed (4.4). Every later step is planned from the update.
//! Without estimation the same sequence runs on the nominal x_wb throughout.
//!
//! The executor sees only what a real robot gives: the sensed joints through [`Robot`], and
//! the [`Task`]. The simulator's truth is a separate type that [`execute`] cannot receive.

mod belief;
mod contact;
mod contact_translation;
mod failure;
mod faults;
mod mesh;
mod plane_yaw;
mod preflight;
mod records;
mod recovery;
mod stages;
mod systematic;
mod validation;

pub use belief::Belief;
pub use failure::{EstimationFailure, ExecFailure, Rejection};
pub use faults::Fault;
pub use preflight::{preflight, step_feature_distance};
pub use records::{EstimatedDof, StepRecord, UpdateRecord};
pub use recovery::{RecoveryRecord, RetryRecord, SetAside, Strategy};

use recovery::{recovery_for, retry_left, retry_on_reject, set_aside};

use crate::control::{JointController, JointPid, PidGains, TickRecord, TrajectoryFollower};
use crate::dynamics::{ArmDynamics, Payload};
use crate::kinematics::WamIk;
use crate::math::Pose;
use crate::path::PatchMode;
use crate::robot::Robot;
use crate::task::{EstimatorKind, Retry, Step, Task};
use nalgebra::{Point3, Vector3};

/// How to execute.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExecOptions {
    /// Run the exploratory steps' estimators and update x_wb (false: nominal x_wb
    /// throughout, the dissertation's comparison runs).
    pub estimation: bool,
    /// How a new plan joins the joints where the last move ended (4.4).
    pub patch: PatchMode,
    /// Samples at the start of a slide (m of planned travel along the slide) left out of
    /// the fit while the arm presses into the face.
    pub slide_settle_m: f64,
    /// A slide sample counts as in contact when the part is held back from its plan along
    /// the face normal by more than this fraction of the planned penetration.
    pub contact_fraction: f64,
    /// Whether a rejected estimate starts the step's recovery (`on_reject`), and a believed
    /// failure the task's retry (`[retry]`).
    pub strategy: Strategy,
}

impl Default for ExecOptions {
    fn default() -> Self {
        ExecOptions {
            estimation: true,
            patch: PatchMode::Straight,
            slide_settle_m: 0.005,
            contact_fraction: 0.3,
            strategy: Strategy::Recovering,
        }
    }
}

/// The outcome of [`execute`].
#[derive(Debug, Clone, PartialEq)]
pub struct Execution {
    /// Steps run, in order (the failing one included when it got as far as moving).
    pub steps: Vec<StepRecord>,
    /// Updates of x_wb in force at the end, in order (a recovery sets aside the ones before
    /// it: see [`Execution::recoveries`]).
    pub updates: Vec<UpdateRecord>,
    /// Recoveries that ran, in order (each at most once).
    pub recoveries: Vec<RecoveryRecord>,
    /// Estimates rejected at steps with `on_reject = "continue"`, in order: the run went on
    /// from the estimate it had before each.
    pub set_aside: Vec<SetAside>,
    /// Retries after a believed failure (`[retry]`; with estimation, under the recovering
    /// strategy), in order: the run made `retries.len() + 1` attempts.
    pub retries: Vec<RetryRecord>,
    /// The estimate at the end.
    pub x_wb_final: Pose,
    /// Why it ended early; `None` when every step ran.
    pub failure: Option<ExecFailure>,
    /// Robot time at the end (s).
    pub end_time: f64,
    /// What the run believes at its end, from sensed data and its estimates alone.
    pub belief: Belief,
}

/// What the executor reports as it goes, for logs that are written during the run.
#[derive(Debug)]
pub enum ExecEvent<'a> {
    /// A step starts.
    StepStart {
        /// Index in the run's sequence of steps (the task's, with a recovery's spliced in).
        index: usize,
        /// The step.
        step: &'a Step,
    },
    /// One control tick of the current step.
    Tick {
        /// Step index.
        index: usize,
        /// The record.
        record: &'a TickRecord,
    },
    /// A step ended.
    StepEnd(&'a StepRecord),
    /// x_wb was updated.
    Update(&'a UpdateRecord),
}

/// The joint controller of the experiments with the task's torque limits and a gravity model
/// that includes the held part (its mass at the centroid of its pieces).
#[must_use]
pub fn task_controller(task: &Task) -> JointController {
    let model = &task.arm;
    let pid = JointPid::new(
        PidGains::from_model(model),
        task.torque_limits,
        task.torque_limits,
    );
    let mut dynamics = ArmDynamics::new(model);
    if task.held.mass > 0.0 {
        let c_a = held_centroid(task);
        dynamics = dynamics.with_payload(&Payload::point_mass(
            task.held.mass,
            (task.x_ea * c_a).coords,
        ));
    }
    JointController {
        pid,
        gravity_model: Some(dynamics),
    }
}

fn held_centroid(task: &Task) -> Point3<f64> {
    let mut sum = Vector3::zeros();
    let mut n = 0usize;
    for p in &task.held.pieces {
        for v in p.vertices() {
            sum += v.coords;
            n += 1;
        }
    }
    Point3::from(sum / n.max(1) as f64)
}

/// What one step needs besides the step itself: the task, the IK, the follower (whose
/// controller state carries over between steps), the robot and the options.
struct StepContext<'t, 'r> {
    task: &'t Task,
    ik: &'t WamIk,
    follower: TrajectoryFollower<'t>,
    robot: &'r mut dyn Robot,
    opts: &'t ExecOptions,
    /// The last joint reading the fault watch saw (it carries over between steps).
    last_q: Option<crate::math::Joints>,
}

/// Runs the task on `robot`, starting from the robot's current joints. `sink` receives every
/// event as it happens (write logs there). Never panics on a failing step: the failure is
/// reported in [`Execution::failure`] with what ran before it.
pub fn execute(
    task: &Task,
    robot: &mut dyn Robot,
    opts: &ExecOptions,
    sink: &mut dyn FnMut(ExecEvent<'_>),
) -> Execution {
    let mut out = Execution {
        steps: Vec::new(),
        updates: Vec::new(),
        recoveries: Vec::new(),
        set_aside: Vec::new(),
        retries: Vec::new(),
        x_wb_final: task.x_wb_nominal,
        failure: None,
        end_time: robot.state().time,
        belief: Belief::default(),
    };
    let ik = match WamIk::new(&task.arm) {
        Ok(ik) => ik,
        Err(e) => {
            out.failure = Some(ExecFailure::Ik(e));
            let q = robot.state().q;
            out.belief = belief::believe(task, &[], &[], out.failure.as_ref(), &out.x_wb_final, &q);
            return out;
        }
    };
    let mut ctx = StepContext {
        task,
        ik: &ik,
        follower: TrajectoryFollower::new(&task.arm, task_controller(task)),
        robot,
        opts,
        last_q: None,
    };
    let mut x_wb = task.x_wb_nominal;
    // The run's sequence: the task's steps, with a recovery's spliced in when one starts.
    let mut sequence: Vec<&Step> = task.steps.iter().collect();
    let mut index = 0;
    // The estimate and the number of updates in force when the retry's `resume` step last
    // started: a retry goes back to them.
    let mut at_resume: Option<(Pose, usize)> = None;
    loop {
        while let Some(&step) = sequence.get(index) {
            sink(ExecEvent::StepStart { index, step });
            if task.retry.as_ref().is_some_and(|r| r.resume == step.name) {
                at_resume = Some((x_wb, out.updates.len()));
            }
            match run_step(&mut ctx, index, step, &x_wb, &out.updates, sink) {
                Ok((record, update)) => {
                    sink(ExecEvent::StepEnd(&record));
                    out.steps.push(record);
                    if let Some(u) = update {
                        // Stage: update. Every later step is planned from the new x_wb.
                        x_wb = u.x_wb;
                        sink(ExecEvent::Update(&u));
                        out.updates.push(u);
                    }
                }
                Err(failed) => {
                    let (record, failure) = *failed;
                    if let Some(r) = record {
                        sink(ExecEvent::StepEnd(&r));
                        out.steps.push(r);
                    }
                    if set_aside(step, &failure) {
                        // The step moved and its estimate alone failed: go on from the
                        // estimate before it.
                        out.set_aside.push(SetAside {
                            step: step.name.clone(),
                            cause: failure,
                        });
                        index += 1;
                        continue;
                    }
                    if let Some((retry, (x_wb_resume, kept))) =
                        retry_on_reject(task, step, &failure, opts, &out.retries).zip(at_resume)
                    {
                        // Stage: retry, on the step's own word (`on_reject = "retry"`): its
                        // stop was no reading of the feature; back off and go again.
                        sequence.truncate(index + 1);
                        start_retry(
                            task,
                            retry,
                            failure.to_string(),
                            kept,
                            &mut out,
                            &mut sequence,
                        );
                        x_wb = x_wb_resume;
                        index += 1;
                        continue;
                    }
                    let recovery = recovery_for(task, step, &failure, opts, &out.recoveries);
                    let Some(recovery) = recovery else {
                        out.failure = Some(failure);
                        break;
                    };
                    // Stage: recover. Plan from the recovery's prior (a new estimate, what came
                    // before set aside, or the one in force shifted), run its steps and then the
                    // main sequence from `resume` on.
                    let resume = main_index(task, &recovery.resume);
                    let superseded = if recovery.prior.replaces() {
                        std::mem::take(&mut out.updates)
                    } else {
                        Vec::new()
                    };
                    out.recoveries.push(RecoveryRecord {
                        step: step.name.clone(),
                        recovery: recovery.name.clone(),
                        cause: failure,
                        superseded,
                    });
                    x_wb = recovery.prior.apply(&x_wb);
                    // What the retry would go back to was set aside with the updates.
                    at_resume = None;
                    sequence.truncate(index + 1);
                    sequence.extend(recovery.steps.iter());
                    sequence.extend(task.steps[resume..].iter());
                }
            }
            index += 1;
        }
        // Stage: retry. Every step ran and the run believes A is not seated: set aside what was
        // estimated from `resume` on, back off and run the sequence from `resume` again.
        let Some(retry) = retry_left(task, opts, &out.retries) else {
            break;
        };
        let Some((x_wb_resume, kept)) = at_resume else {
            break;
        };
        if out.failure.is_some() {
            break;
        }
        let q = ctx.robot.state().q;
        let belief = belief::believe(task, &out.steps, &out.updates, None, &x_wb, &q);
        let Some(doubt) = belief.doubt else {
            break;
        };
        start_retry(task, retry, doubt, kept, &mut out, &mut sequence);
        x_wb = x_wb_resume;
    }
    out.x_wb_final = x_wb;
    let end = ctx.robot.state();
    out.end_time = end.time;
    out.belief = belief::believe(
        task,
        &out.steps,
        &out.updates,
        out.failure.as_ref(),
        &x_wb,
        &end.q,
    );
    out
}

/// Starts a retry for `cause`: records it with the updates from the `kept`-th on (those made
/// from the retry's `resume` step on), which it sets aside, and appends the retry's steps and
/// the main sequence from `resume` to `sequence`.
fn start_retry<'t>(
    task: &'t Task,
    retry: &'t Retry,
    cause: String,
    kept: usize,
    out: &mut Execution,
    sequence: &mut Vec<&'t Step>,
) {
    out.retries.push(RetryRecord {
        doubt: cause,
        superseded: out.updates.split_off(kept.min(out.updates.len())),
    });
    sequence.extend(retry.steps.iter());
    sequence.extend(task.steps[main_index(task, &retry.resume)..].iter());
}

/// The index in the main sequence of the step named `name` (a recovery's or the retry's
/// `resume`, which the loader checks is a main step).
fn main_index(task: &Task, name: &str) -> usize {
    task.steps
        .iter()
        .position(|s| s.name == name)
        .expect("the loader checks that `resume` is a main step")
}

fn pose_is_finite(x: &Pose) -> bool {
    x.translation.vector.iter().all(|v| v.is_finite())
        && x.rotation.coords.iter().all(|v| v.is_finite())
}

/// A failed step: what ran of it (if it moved) and why it failed.
type StepFailure = Box<(Option<StepRecord>, ExecFailure)>;
type StepResult = Result<(StepRecord, Option<UpdateRecord>), StepFailure>;

/// One step through the stages: plan, convert, time, follow, and (for an exploratory step
/// with estimation on) estimate.
fn run_step(
    ctx: &mut StepContext<'_, '_>,
    index: usize,
    step: &Step,
    x_wb: &Pose,
    earlier: &[UpdateRecord],
    sink: &mut dyn FnMut(ExecEvent<'_>),
) -> StepResult {
    let before = |f: ExecFailure| -> StepFailure { Box::new((None, f)) };
    let start = ctx.robot.state();
    let planned = stages::plan(ctx.task, step, x_wb, &start.q).map_err(before)?;
    let conv = stages::convert(ctx.task, ctx.ik, step, &planned, &start.q).map_err(before)?;
    let spline =
        stages::time(ctx.task, step, &planned, &conv, &start.q, ctx.opts.patch).map_err(before)?;
    let collect = ctx.opts.estimation && step.estimator.is_some();
    let followed =
        stages::follow(ctx, index, step, x_wb, &planned, &spline, collect, sink).map_err(before)?;
    let record = StepRecord {
        name: step.name.clone(),
        kind: step.kind,
        t_start: start.time,
        t_end: followed.report.stop_time,
        samples: followed.report.ticks,
        stop: followed.report.stop,
        max_position_error: followed.report.max_position_error,
        knots: planned.path.len(),
    };
    // Stage: faults. The watch's during the move, or what the move's end shows.
    let fault = followed
        .fault
        .or_else(|| faults::at_end(ctx.task, step, x_wb, !earlier.is_empty(), &followed.report));
    if let Some(fault) = fault {
        let failure = ExecFailure::Fault {
            step: step.name.clone(),
            fault,
            time: followed.report.stop_time,
        };
        return Err(Box::new((Some(record), failure)));
    }
    let Some(estimator) = step.estimator.filter(|_| collect) else {
        return Ok((record, None));
    };
    let x_ba_start = *planned.x_ba.first().expect("a plan has knots");
    let data = stages::StepData {
        task: ctx.task,
        step,
        x_wb,
        x_ba_start: &x_ba_start,
        report: &followed.report,
        sensed: &followed.sensed,
        period_s: ctx.robot.period(),
    };
    let t_fit = std::time::Instant::now();
    let estimated = match estimator {
        EstimatorKind::ContactTranslation => contact_translation::estimate(&data),
        EstimatorKind::PlaneYaw => plane_yaw::estimate(&data, ctx.opts),
        EstimatorKind::Mesh => mesh::estimate(&data, ctx.opts, earlier),
    };
    match estimated {
        Ok(update) if !pose_is_finite(&update.x_wb) => {
            let failure = ExecFailure::NonFinite {
                step: step.name.clone(),
                quantity: "the updated estimate of x_wb".into(),
                time: followed.report.stop_time,
            };
            Err(Box::new((Some(record), failure)))
        }
        Ok(mut update) => {
            update.wall_s = t_fit.elapsed().as_secs_f64();
            update.stop_force_w = followed.stop_force;
            update.force_angle_rad = followed
                .stop_force
                .and_then(|f| validation::force_angle(ctx.task, step, &update.x_wb, &f));
            let input = validation::CheckInput {
                task: ctx.task,
                step,
                earlier,
                x_wa_start: x_wb * x_ba_start,
                check_lean: ctx.opts.strategy == Strategy::Recovering,
            };
            match validation::check(&input, &update) {
                Ok(()) => Ok((record, Some(update))),
                Err(reason) => {
                    let failure = ExecFailure::Rejected {
                        step: step.name.clone(),
                        reason,
                    };
                    Err(Box::new((Some(record), failure)))
                }
            }
        }
        Err(cause) => {
            let failure = ExecFailure::Estimation {
                step: step.name.clone(),
                cause,
            };
            Err(Box::new((Some(record), failure)))
        }
    }
}
