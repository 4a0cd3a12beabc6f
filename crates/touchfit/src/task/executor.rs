//! The executor: the outer loop of the dissertation's Fig. 10.
//!
//! For each step: plan the Cartesian path of A in B's frame from the current estimate of
//! x_wb ([`plan_step`]), convert it backwards from its goal with the singularity check
//! ([`convert_path`]), time it (Eqs. 30-31), patch it onto the joints where the arm is now
//! (4.4), and run it on the [`Robot`] with the torque-limited joint controller and the stop
//! criteria (2.3.2, Eq. 32). After an exploratory step, the contact data (sensed joints, FK,
//! the grasp x_ea and A's feature) are fitted and x_wb is updated so that the model stays in
//! contact where contact was observed (4.4); every later step is planned from the update.
//! Without estimation the same sequence runs on the nominal x_wb throughout.
//!
//! The executor sees only what a real robot gives: the sensed joints through [`Robot`].
//! Ground truth (the simulator's) is for scoring and never reaches this module.

use super::plan::{feature_plane_distance, plan_step, PlanError};
use super::spec::{EstimatorKind, Feature, Step, StepKind, TaskSpec};
use crate::control::{
    ArmDynamics, FollowOptions, JointController, JointPid, Payload, PidGains, StopCriteria,
    StopReason, TickRecord, TrajectoryFollower,
};
use crate::estimate::{
    fit_plane_orthogonal, translate_along_to_contact, update_from_plane_fit, FacePlane,
};
use crate::geometry::Plane;
use crate::kinematics::{fk, WamIk};
use crate::math::{Joints, Pose};
use crate::path::{
    convert_path, patch, time_knots, ConvertOptions, Goal, JointSpline, PatchMode, SpeedLimits,
};
use crate::robot::Robot;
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
}

impl Default for ExecOptions {
    fn default() -> Self {
        ExecOptions {
            estimation: true,
            patch: PatchMode::Straight,
            slide_settle_m: 0.005,
            contact_fraction: 0.3,
        }
    }
}

/// Why an execution ended early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExecFailure {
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
        /// position or orientation.
        reason: String,
    },
    /// The step could not be planned.
    #[error("{0}")]
    Plan(String),
    /// The robot (or the simulator) failed.
    #[error("step `{step}`: robot: {message}")]
    Robot {
        /// Step name.
        step: String,
        /// What happened.
        message: String,
    },
    /// An estimator could not use the step's data.
    #[error("step `{step}`: estimation: {message}")]
    Estimation {
        /// Step name.
        step: String,
        /// The estimator's error.
        message: String,
    },
}

impl ExecFailure {
    /// A short machine-readable reason: unreachable, singular, plan, robot, estimation.
    #[must_use]
    pub fn reason(&self) -> &'static str {
        match self {
            ExecFailure::Unreachable { .. } => "unreachable",
            ExecFailure::Singular { .. } => "singular",
            ExecFailure::Plan(_) => "plan",
            ExecFailure::Robot { .. } => "robot",
            ExecFailure::Estimation { .. } => "estimation",
        }
    }
}

/// One update of x_wb after an exploratory step.
#[derive(Debug, Clone, PartialEq)]
pub struct UpdateRecord {
    /// The step whose data were used.
    pub step: String,
    /// The estimator.
    pub estimator: EstimatorKind,
    /// x_wb after the update.
    pub x_wb: Pose,
    /// Standard deviation per updated DOF: (name, sigma). Names: `t_n` (translation along
    /// the contacted face's normal, m), `rz` (rotation about the table normal, rad).
    pub sigma: Vec<(String, f64)>,
    /// Contact points used (world, m).
    pub contact_points: Vec<Vector3<f64>>,
    /// RMS residual of the fit (m), 0 for single-contact updates.
    pub rms_m: f64,
}

/// What happened in one step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    /// Step name.
    pub name: String,
    /// Kind.
    pub kind: StepKind,
    /// Robot time at the start and end (s).
    pub t_start: f64,
    /// Robot time at the end (s).
    pub t_end: f64,
    /// Control ticks run.
    pub samples: usize,
    /// completed, position_error or force.
    pub stop_reason: String,
    /// Largest Eq. 32 error while tracking (m).
    pub max_position_error: f64,
    /// Knots of the Cartesian path.
    pub knots: usize,
}

/// The outcome of [`execute`].
#[derive(Debug, Clone, PartialEq)]
pub struct Execution {
    /// Steps run, in order (the failing one included when it got as far as moving).
    pub steps: Vec<StepRecord>,
    /// Updates of x_wb, in order.
    pub updates: Vec<UpdateRecord>,
    /// The estimate at the end.
    pub x_wb_final: Pose,
    /// Why it ended early; `None` when every step ran.
    pub failure: Option<ExecFailure>,
    /// Robot time at the end (s).
    pub end_time: f64,
}

/// What the executor reports as it goes, for logs that are written during the run.
#[derive(Debug)]
pub enum ExecEvent<'a> {
    /// A step starts.
    StepStart {
        /// Index in the task.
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
pub fn task_controller(task: &TaskSpec) -> JointController {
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

fn held_centroid(task: &TaskSpec) -> Point3<f64> {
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

/// The point of A's feature that touches B's plane, in A's frame: for a circle edge the
/// extreme point of Eqs. 58-61 (fixed in A's frame for the whole move, as 4.4 prescribes), for
/// a point itself, for a segment its deepest end.
fn contact_point_a(task: &TaskSpec, step: &Step, x_ba: &Pose) -> Option<Point3<f64>> {
    let fa = task.feature_a(step.feature_a.as_deref()?)?;
    let Feature::Plane(plane_b) = task.feature_b(step.feature_b.as_deref()?)? else {
        return None;
    };
    // The plane in A's frame.
    let plane_a = plane_b.transformed(&x_ba.inverse());
    match fa {
        Feature::Circle(c) => Some(c.signed_distance_to_plane(&plane_a).point),
        Feature::Segment(s) => Some(s.signed_distance_to_plane(&plane_a).point),
        Feature::Point(p) => Some(*p),
        Feature::Plane(_) => None,
    }
}

fn face_of(task: &TaskSpec, step: &Step) -> Option<(Plane, FacePlane)> {
    let Feature::Plane(p) = task.feature_b(step.feature_b.as_deref()?)? else {
        return None;
    };
    let face = FacePlane::from_point(&p.normal, &p.point.coords).ok()?;
    Some((*p, face))
}

/// Runs the task on `robot`, starting from the robot's current joints. `sink` receives every
/// event as it happens (write logs there). Never panics on a failing step: the failure is
/// reported in [`Execution::failure`] with what ran before it.
pub fn execute(
    task: &TaskSpec,
    robot: &mut dyn Robot,
    opts: &ExecOptions,
    sink: &mut dyn FnMut(ExecEvent<'_>),
) -> Execution {
    let mut out = Execution {
        steps: Vec::new(),
        updates: Vec::new(),
        x_wb_final: task.x_wb_nominal,
        failure: None,
        end_time: robot.state().time,
    };
    let ik = match WamIk::new(&task.arm) {
        Ok(ik) => ik,
        Err(e) => {
            out.failure = Some(ExecFailure::Plan(e.to_string()));
            return out;
        }
    };
    let controller = task_controller(task);
    let mut follower = TrajectoryFollower::new(&task.arm, controller);
    let mut x_wb = task.x_wb_nominal;
    for (index, step) in task.steps.iter().enumerate() {
        sink(ExecEvent::StepStart { index, step });
        match run_step(
            task,
            &ik,
            &mut follower,
            robot,
            opts,
            index,
            step,
            &x_wb,
            sink,
        ) {
            Ok((record, update)) => {
                sink(ExecEvent::StepEnd(&record));
                out.steps.push(record);
                if let Some(u) = update {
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
                out.failure = Some(failure);
                break;
            }
        }
    }
    out.x_wb_final = x_wb;
    out.end_time = robot.state().time;
    out
}

/// A failed step: what ran of it (if it moved) and why it failed.
type StepFailure = Box<(Option<StepRecord>, ExecFailure)>;
type StepResult = Result<(StepRecord, Option<UpdateRecord>), StepFailure>;

#[allow(clippy::too_many_arguments)]
fn run_step<'a>(
    task: &'a TaskSpec,
    ik: &'a WamIk,
    follower: &mut TrajectoryFollower<'a>,
    robot: &mut dyn Robot,
    opts: &ExecOptions,
    index: usize,
    step: &Step,
    x_wb: &Pose,
    sink: &mut dyn FnMut(ExecEvent<'_>),
) -> StepResult {
    let fail = |f: ExecFailure| -> StepResult { Err(Box::new((None, f))) };
    let model = &task.arm;
    let state = robot.state();
    let x_we_now = fk(model, &state.q);
    let planned = match plan_step(task, step, x_wb, &x_we_now) {
        Ok(p) => p,
        Err(
            e @ (PlanError::FeaturePair { .. }
            | PlanError::Incomplete { .. }
            | PlanError::Path { .. }),
        ) => {
            return fail(ExecFailure::Plan(e.to_string()));
        }
    };
    // The step's goal: the IK solution closest to where the arm is now (the path starts
    // there), then backwards from it (3.2.1).
    let conv = match convert_path(
        model,
        ik,
        &planned.path,
        &Goal::Closest(state.q),
        &ConvertOptions::default(),
    ) {
        Ok(c) => c,
        Err(crate::path::PathError::GoalUnreachable { knot }) => {
            return fail(ExecFailure::Unreachable {
                step: step.name.clone(),
                knot,
            });
        }
        Err(e) => return fail(ExecFailure::Plan(format!("step `{}`: {e}", step.name))),
    };
    if let Some(s) = &conv.singularity {
        return fail(match s.reason {
            crate::path::SingularityReason::Unreachable => ExecFailure::Unreachable {
                step: step.name.clone(),
                knot: s.between.0,
            },
            r => ExecFailure::Singular {
                step: step.name.clone(),
                between: s.between,
                reason: r.as_str().into(),
            },
        });
    }
    let scale = step.speed_scale;
    let limits = match SpeedLimits::new(
        task.motion.max_linear_speed * scale,
        task.motion.max_angular_speed * scale,
        task.motion.max_joint_speed * scale,
    ) {
        Ok(l) => l,
        Err(e) => return fail(ExecFailure::Plan(format!("step `{}`: {e}", step.name))),
    };
    let built = time_knots(
        &planned.path.knots()[conv.valid_from..],
        &conv.joints,
        &limits,
    )
    .and_then(|timing| patch(&state.q, &timing.knots, opts.patch, &limits.joint))
    .and_then(|patched| JointSpline::fit(&patched.knots, &limits.joint));
    let spline = match built {
        Ok(s) => s,
        Err(e) => return fail(ExecFailure::Plan(format!("step `{}`: {e}", step.name))),
    };

    // Stop criteria: Eq. 32 for every step (for a free move it means an unplanned contact).
    // Contact steps measure the error where A touches (its feature's contact point at the
    // start): the torque-limited wrist lets the plate swing back onto its plan while the part
    // is blocked. Free moves measure it at the tool plate, as Eq. 32 does: the far end of a
    // long part lags in fast free motion without any contact.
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
    follower.options = FollowOptions {
        stop: StopCriteria {
            position_error_max: step.stop_error.unwrap_or(task.motion.position_error_max_m)
                + expected_error,
            force_max: step.stop_force,
        },
        error_point_e,
        ..FollowOptions::from_model(model)
    };
    follower.orientation_hold = if step.orientation_hold {
        Some(ik)
    } else {
        None
    };

    // Contact data: the sensed joints while tracking, with the planned ones for progress.
    let collect = opts.estimation && step.estimator.is_some();
    let mut sensed: Vec<(Joints, Joints)> = Vec::new();
    let report = {
        let mut tick_sink = |r: &TickRecord| {
            if collect && r.phase == crate::control::Phase::Track {
                sensed.push((r.q, r.q_planned));
            }
            sink(ExecEvent::Tick { index, record: r });
        };
        follower.follow(robot, &spline, &mut tick_sink)
    };
    let report = match report {
        Ok(r) => r,
        Err(e) => {
            return fail(ExecFailure::Robot {
                step: step.name.clone(),
                message: e.to_string(),
            })
        }
    };
    let stop_reason = match report.stop {
        StopReason::Completed => "completed",
        StopReason::PositionError { .. } => "position_error",
        StopReason::Force { .. } => "force",
    };
    let record = StepRecord {
        name: step.name.clone(),
        kind: step.kind,
        t_start: state.time,
        t_end: report.stop_time,
        samples: report.ticks,
        stop_reason: stop_reason.into(),
        max_position_error: report.max_position_error,
        knots: planned.path.len(),
    };
    if !collect {
        return Ok((record, None));
    }
    let estimator = step.estimator.expect("collect implies an estimator");
    let est_fail = |m: String| -> StepResult {
        Err(Box::new((
            Some(record.clone()),
            ExecFailure::Estimation {
                step: step.name.clone(),
                message: m,
            },
        )))
    };
    let Some(p_a) = contact_point_a(task, step, &x_ba_start) else {
        return est_fail("the step's features give no contact point".into());
    };
    let Some((plane_b, face)) = face_of(task, step) else {
        return est_fail("feature_b is not a plane".into());
    };
    let contact_w = |q: &Joints| (fk(model, q) * task.x_ea).transform_point(&p_a).coords;
    let update = match estimator {
        EstimatorKind::ContactTranslation => {
            if !matches!(
                report.stop,
                StopReason::PositionError { .. } | StopReason::Force { .. }
            ) {
                return est_fail(
                    "the move ended without reaching contact (no stop), so it says nothing about B"
                        .into(),
                );
            }
            let q_stop = report.final_state.q;
            // Where the features touch at the stop: the extreme point of A's feature for the
            // sensed orientation at the stop (Eqs. 58-61), not the one fixed at the start. A
            // disk pushed face-on against a wall tilts a little under the push, and its
            // nearest rim point then moves by up to r sin(tilt).
            let x_ba_stop = x_wb.inverse() * fk(model, &q_stop) * task.x_ea;
            let p_a_stop = contact_point_a(task, step, &x_ba_stop).unwrap_or(p_a);
            let contact_stop_w =
                |q: &Joints| (fk(model, q) * task.x_ea).transform_point(&p_a_stop).coords;
            let p = contact_stop_w(&q_stop);
            let n_w = x_wb.rotation * plane_b.normal.into_inner();
            let x_new = match translate_along_to_contact(x_wb, &n_w, &p, &face) {
                Ok(x) => x,
                Err(e) => return est_fail(e.to_string()),
            };
            // Spread of the contact along the normal over the last 50 ms before the stop:
            // the repeatability of the reading (encoder noise and settling).
            let tail = sensed.len().saturating_sub(25);
            let d: Vec<f64> = sensed[tail..]
                .iter()
                .map(|(q, _)| n_w.dot(&contact_stop_w(q)))
                .collect();
            let sigma = std_dev(&d);
            UpdateRecord {
                step: step.name.clone(),
                estimator,
                x_wb: x_new,
                sigma: vec![("t_n".into(), sigma)],
                contact_points: vec![p],
                rms_m: 0.0,
            }
        }
        EstimatorKind::PlaneYaw => {
            let Some(d_b) = step.direction else {
                return est_fail("a slide needs a direction".into());
            };
            // Keep the samples in contact. Without a force sensor contact shows as the part
            // being held back from its plan: the planned path runs `penetration` inside the
            // face, and while the face blocks the part the sensed contact point stays outside
            // the planned one along the face normal (back-drivability, 3.3). Samples of the
            // press-in (by planned progress along the slide) and samples where the part
            // tracks its plan (contact lost) are left out.
            let start_b = x_ba_start.translation.vector;
            let n_w = x_wb.rotation * plane_b.normal.into_inner();
            let held_back = opts.contact_fraction * step.penetration;
            let in_contact: Vec<&Joints> = sensed
                .iter()
                .filter(|(q, q_plan)| {
                    let x_ba_plan = x_wb.inverse() * fk(model, q_plan) * task.x_ea;
                    let progress = (x_ba_plan.translation.vector - start_b).dot(&d_b);
                    progress > opts.slide_settle_m
                        && (contact_w(q) - contact_w(q_plan)).dot(&n_w) > held_back
                })
                .map(|(q, _)| q)
                .collect();
            // Each sample's contact point is the extreme point of A's feature towards the face
            // for that sample's sensed orientation (Eqs. 58-61): the part tilts and yaws a
            // little under the torque-limited wrist as it slides, and a point fixed in A's
            // frame would drift along the rim. The face's direction comes from the estimate,
            // so the fit runs twice: on the prior's normal, then on the fitted one.
            let table_normal = Vector3::z();
            let points_for = |x_wb_n: &Pose| -> Vec<Vector3<f64>> {
                in_contact
                    .iter()
                    .map(|q| {
                        let x_wa = fk(model, q) * task.x_ea;
                        let p =
                            contact_point_a(task, step, &(x_wb_n.inverse() * x_wa)).unwrap_or(p_a);
                        x_wa.transform_point(&p).coords
                    })
                    .collect()
            };
            let mut x_prior = *x_wb;
            let mut solved = None;
            for _pass in 0..2 {
                let points = points_for(&x_prior);
                let fit = match fit_plane_orthogonal(&points, &[table_normal], None) {
                    Ok(f) => f,
                    Err(e) => return est_fail(e.to_string()),
                };
                let last = *points.last().expect("the fit needs points");
                let (x_new, _angle, sigma_angle) =
                    match update_from_plane_fit(x_wb, &face, &fit, &table_normal, &last) {
                        Ok(u) => u,
                        Err(e) => return est_fail(e.to_string()),
                    };
                x_prior = x_new;
                solved = Some((points, fit, last, x_new, sigma_angle));
            }
            let (points, fit, last, x_new, sigma_angle) =
                solved.expect("the loop runs at least once");
            let residuals: Vec<f64> = points.iter().map(|p| fit.signed_distance(p)).collect();
            let rms =
                (residuals.iter().map(|r| r * r).sum::<f64>() / residuals.len() as f64).sqrt();
            // The least-squares covariance assumes independent residuals; along a slide they
            // are not (the part's small tracking wobble, friction), so the sigmas are widened
            // by the AR(1) effective sample size of the residuals in time order.
            let widen = ar1_widening(&residuals);
            UpdateRecord {
                step: step.name.clone(),
                estimator,
                x_wb: x_new,
                sigma: vec![
                    ("rz".into(), sigma_angle * widen),
                    ("t_n".into(), fit.offset_sigma_at(&last) * widen),
                ],
                contact_points: points,
                rms_m: rms,
            }
        }
    };
    Ok((record, Some(update)))
}

/// The factor `sqrt(n / n_eff)` by which serially correlated residuals widen a
/// least-squares standard deviation, with `n_eff = n (1 - rho) / (1 + rho)` for the lag-1
/// autocorrelation `rho` of the residuals (an AR(1) model; negative `rho` is taken as 0, so
/// the factor is at least 1).
#[must_use]
pub fn ar1_widening(residuals: &[f64]) -> f64 {
    let n = residuals.len();
    if n < 3 {
        return 1.0;
    }
    let m = residuals.iter().sum::<f64>() / n as f64;
    let c0: f64 = residuals.iter().map(|r| (r - m).powi(2)).sum();
    if c0 <= 0.0 {
        return 1.0;
    }
    let c1: f64 = residuals.windows(2).map(|w| (w[0] - m) * (w[1] - m)).sum();
    let rho = (c1 / c0).clamp(0.0, 0.999);
    ((1.0 + rho) / (1.0 - rho)).sqrt()
}

fn std_dev(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return 0.0;
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// Checks before any motion that every step can be planned and reached from the nominal
/// pose: each step is planned from where the previous one would end nominally, and the end
/// of every step must have an IK solution. The error names the step.
pub fn preflight(task: &TaskSpec) -> Result<(), ExecFailure> {
    let ik = WamIk::new(&task.arm).map_err(|e| ExecFailure::Plan(e.to_string()))?;
    let mut q = task.start_joints;
    let mut x_we = fk(&task.arm, &q);
    for step in &task.steps {
        let planned = plan_step(task, step, &task.x_wb_nominal, &x_we)
            .map_err(|e| ExecFailure::Plan(e.to_string()))?;
        let goal = *planned.path.goal();
        let Some(sol) = crate::kinematics::closest_ik(
            &ik,
            &goal,
            &q,
            crate::kinematics::SearchMethod::Exhaustive,
            &Default::default(),
        ) else {
            return Err(ExecFailure::Unreachable {
                step: step.name.clone(),
                knot: planned.path.len() - 1,
            });
        };
        q = sol.joints;
        // Contact-seeking steps nominally end at the model's contact, not at the overshoot.
        x_we = match planned.contact {
            Some(c) if step.kind.seeks_contact() => {
                let d_b = step.direction.expect("contact steps have a direction");
                let x_ba = nalgebra::Translation3::from(d_b * c.to_contact) * planned.x_ba[0];
                task.x_wb_nominal * x_ba * task.x_ea.inverse()
            }
            _ => goal,
        };
    }
    Ok(())
}

/// The model's signed distance between a step's features with B at `x_wb` and the tool plate
/// at `x_we` (for reports and tests).
#[must_use]
pub fn step_feature_distance(
    task: &TaskSpec,
    step: &Step,
    x_wb: &Pose,
    x_we: &Pose,
) -> Option<f64> {
    let x_ba = x_wb.inverse() * x_we * task.x_ea;
    let fa = task
        .feature_a(step.feature_a.as_deref()?)?
        .transformed(&x_ba);
    let Feature::Plane(p) = task.feature_b(step.feature_b.as_deref()?)? else {
        return None;
    };
    feature_plane_distance(&fa, p)
}

#[cfg(test)]
mod tests {
    use super::ar1_widening;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    /// Series of an AR(1) process with coefficient `rho` and unit innovations.
    fn ar1(rng: &mut rand_chacha::ChaCha8Rng, n: usize, rho: f64) -> Vec<f64> {
        let e = Normal::new(0.0, 1.0).unwrap();
        let mut x = e.sample(rng) / (1.0 - rho * rho).sqrt();
        (0..n)
            .map(|_| {
                x = rho * x + e.sample(rng);
                x
            })
            .collect()
    }

    #[test]
    fn ar1_widening_makes_the_sigma_of_a_mean_match_its_spread() {
        // The independent truth: the spread of the sample mean over many seeded series.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for rho in [0.0, 0.5, 0.9] {
            let (n, trials) = (400, 400);
            let mut means = Vec::new();
            let mut predicted = 0.0;
            for _ in 0..trials {
                let x = ar1(&mut rng, n, rho);
                let m = x.iter().sum::<f64>() / n as f64;
                let sd = (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
                predicted += sd / (n as f64).sqrt() * ar1_widening(&x) / f64::from(trials);
                means.push(m);
            }
            let mm = means.iter().sum::<f64>() / f64::from(trials);
            let spread = (means.iter().map(|v| (v - mm).powi(2)).sum::<f64>()
                / f64::from(trials - 1))
            .sqrt();
            let ratio = predicted / spread;
            assert!(
                (0.85..1.15).contains(&ratio),
                "rho {rho}: predicted {predicted}, observed {spread}"
            );
        }
    }

    #[test]
    fn ar1_widening_is_one_for_short_constant_or_anticorrelated_series() {
        assert_eq!(ar1_widening(&[1.0, 2.0]), 1.0);
        assert_eq!(ar1_widening(&[3.0; 10]), 1.0);
        let alternating: Vec<f64> = (0..50)
            .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        assert_eq!(ar1_widening(&alternating), 1.0);
    }
}
