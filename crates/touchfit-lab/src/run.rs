//! One scored run: the task's scene in the simulator, the executor on it, the logs written as
//! the run goes, and the outcome scored from the simulator's truth.
//!
//! The executor receives the [`Task`] and a [`Robot`](touchfit::robot::Robot) only; the
//! [`Truth`] goes to the scene and to scoring.

use crate::engine::EngineRef;
use crate::logs::{LogWriter, TruthWriter};
use crate::pair::{Boundary, Prefix, Replaying, Tape, Taping};
use crate::release::{release_and_settle, ReleaseOptions, Settled};
use crate::report::{
    row_major, BeliefReport, EstimateReport, RecoveryReport, RetryReport, RunReport,
    SetAsideReport, StepReport, REPORT_SCHEMA_VERSION,
};
use crate::scene::scene_for;
use crate::scored::{FirstContacts, Scored};
use crate::seat::{pose_error, seat, seat_at_rest, NotSeated, Rest, RestSeat, Seat};
use crate::LabError;
use std::path::PathBuf;
use std::time::Instant;
use touchfit::math::Pose;
use touchfit::task::{
    execute, preflight, ExecEvent, ExecFailure, ExecOptions, Execution, Strategy, Task, Truth,
};
use touchfit_sim::{JointStopHit, PlantDraw, PlantProfile, SimWorld};

/// Options of one run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Estimation on or off.
    pub estimation: bool,
    /// Seed of the simulator's sensor noise.
    pub seed: u64,
    /// The true pose of B (default: the truth's `x_wb`).
    pub x_wb_true: Option<Pose>,
    /// Write log.csv and truth.csv here as the run goes.
    pub logs: Option<PathBuf>,
    /// The simulated plant (default: the ideal plant); a realistic one is drawn from the
    /// run's seed (see [`plant_seed`](crate::scene::plant_seed)).
    pub plant: PlantProfile,
    /// The physics engine (default: rapier).
    pub engine: EngineRef,
    /// What a rejected estimate leads to (default: the task's recovery, if it names one).
    pub strategy: Strategy,
}

/// Why a run did not seat, as data.
#[derive(Debug, Clone, PartialEq)]
pub enum RunFailure {
    /// The executor ended early.
    Exec(ExecFailure),
    /// Every step ran but A is not at the goal.
    NotSeated(NotSeated),
    /// The task has no goal: the run cannot be scored.
    Unscored,
    /// Every step ran but the simulator's pose of A came out non-finite: nothing can be
    /// scored from it.
    NonFinite {
        /// What was not finite.
        quantity: &'static str,
        /// Simulated time (s).
        time: f64,
    },
    /// The simulator failed after the release, before A came to rest.
    Release(String),
    /// An arm link touched the table or B during the assembly, which the task does not
    /// allow (`goal.allow_arm_contact`): on a real cell that is a collision, whatever
    /// became of A.
    ArmContact {
        /// What the link touched: `the table` or the static part's name.
        with: String,
        /// The first such contact (s).
        time: f64,
    },
}

impl RunFailure {
    /// The class: the executor's reason, `jammed`, `short` or `unscored`.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            RunFailure::Exec(f) => f.reason(),
            RunFailure::NotSeated(NotSeated::Jammed { .. }) => "jammed",
            RunFailure::NotSeated(NotSeated::Short { .. }) => "short",
            RunFailure::NotSeated(NotSeated::Touching { .. }) => "touching",
            RunFailure::Unscored => "unscored",
            RunFailure::NonFinite { .. } => "non-finite",
            RunFailure::Release(_) => "release",
            RunFailure::ArmContact { .. } => "arm-contact",
        }
    }

    /// Whether the run ended on a NaN or an infinity: its numbers mean nothing and
    /// `touchfit run` exits non-zero.
    #[must_use]
    pub fn is_non_finite(&self) -> bool {
        match self {
            RunFailure::Exec(e) => e.is_non_finite(),
            RunFailure::NonFinite { .. } => true,
            RunFailure::NotSeated(_)
            | RunFailure::Unscored
            | RunFailure::Release(_)
            | RunFailure::ArmContact { .. } => false,
        }
    }
}

impl std::fmt::Display for RunFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunFailure::Exec(e) => write!(f, "{}: {e}", e.reason()),
            RunFailure::NotSeated(n) => write!(f, "{n}"),
            RunFailure::Unscored => f.write_str("no goal in the task: cannot score"),
            RunFailure::NonFinite { quantity, time } => {
                write!(f, "non-finite: {quantity} at t = {time:.3} s is not finite")
            }
            RunFailure::Release(e) => write!(f, "release: {e}"),
            RunFailure::ArmContact { with, time } => {
                write!(
                    f,
                    "arm contact: an arm link touched {with} at t = {time:.3} s"
                )
            }
        }
    }
}

/// The estimated end-effector force (Eq. 22) at one tick, for the force plot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceSample {
    /// Time (s).
    pub t: f64,
    /// Force in the world frame (N); NaN where the estimate was unavailable.
    pub f: [f64; 3],
}

/// A step's time span, for the plots.
#[derive(Debug, Clone, PartialEq)]
pub struct StepSpan {
    /// Step name.
    pub name: String,
    /// Start (s).
    pub t0: f64,
    /// End (s).
    pub t1: f64,
}

/// What one run produced.
#[derive(Debug)]
pub struct RunOutcome {
    /// report.json's content.
    pub report: RunReport,
    /// The execution.
    pub execution: Execution,
    /// Seated?
    pub seated: bool,
    /// Why not (`failure` may be set with `seated` when a step failed after A seated).
    pub failure: Option<RunFailure>,
    /// The physical seat test after the release, when the task has a goal (and the
    /// simulator ran to the end of the last step).
    pub seat: Option<RestSeat>,
    /// The pose scored while the hand still held A at the end of the last step.
    pub seat_before_release: Option<Seat>,
    /// The true pose of B the run used.
    pub x_wb_true: Pose,
    /// The force estimate at every tick.
    pub forces: Vec<ForceSample>,
    /// Each step's span (steps that ran no tick are left out).
    pub spans: Vec<StepSpan>,
}

/// Refuses a task without `[goal]` ([`LabError::NoGoal`]): the demo and the sweep count
/// seated runs, and a run with nothing to score against is not a failed one.
pub fn require_goal(task: &Task) -> Result<(), LabError> {
    match task.goal {
        Some(_) => Ok(()),
        None => Err(LabError::NoGoal {
            task: task.name.clone(),
        }),
    }
}

/// Runs `task` once in the simulator with B at the truth's pose (or `opts.x_wb_true`) and
/// scores it from the truth.
pub fn run(task: &Task, truth: &Truth, opts: &RunOptions) -> Result<RunOutcome, LabError> {
    run_with(task, truth, opts, Prefix::Plain).map(|r| r.outcome)
}

/// A run and what it did with the beginning it shares with its pair (see [`crate::pair`]).
pub(crate) struct Ran {
    pub(crate) outcome: RunOutcome,
    /// The recorded beginning (with [`Prefix::Record`], when the run got past it).
    pub(crate) tape: Option<Tape>,
    /// With [`Prefix::Replay`]: the executor asked for torques the tape does not have, and
    /// the outcome is not to be used.
    pub(crate) parted: bool,
}

/// [`run()`], recording or replaying the beginning a pair of runs shares.
pub(crate) fn run_with(
    task: &Task,
    truth: &Truth,
    opts: &RunOptions,
    prefix: Prefix,
) -> Result<Ran, LabError> {
    // A replay's task is the recording run's, checked there (the pair's first run).
    if !matches!(prefix, Prefix::Replay(_)) {
        preflight(task).map_err(|failure| LabError::preflight(&task.name, failure))?;
    }
    let x_wb_true = opts.x_wb_true.unwrap_or(truth.x_wb);
    let (scene, x_aac) = scene_for(task, truth, &x_wb_true, opts.seed, &opts.plant);
    let record = matches!(prefix, Prefix::Record);
    let (sim, replay) = match prefix {
        Prefix::Replay(tape) => {
            let Tape {
                initial,
                ticks,
                world,
                so_far,
            } = *tape;
            (world, Some((initial, ticks, so_far)))
        }
        Prefix::Plain | Prefix::Record => (opts.engine.world(&scene)?, None),
    };
    let (mut truth_w, log) = open_logs(opts.logs.as_ref(), &task.name)?;
    let mut robot = Scored::new(sim, truth_w.as_mut().map(|w| (w, x_aac, x_wb_true)));
    let mut rec = Recorder {
        log,
        forces: Vec::new(),
        spans: Vec::new(),
    };
    let wall = Instant::now();
    let exec_opts = ExecOptions {
        estimation: opts.estimation,
        strategy: opts.strategy,
        ..ExecOptions::default()
    };
    let boundary = Boundary::default();
    let mut sink = |e: ExecEvent<'_>| {
        boundary.see(&e);
        rec.event(e);
    };
    let (execution, tape, parted) = match replay {
        Some((initial, ticks, so_far)) => {
            robot.carry_on(so_far);
            let mut r = Replaying::new(&mut robot, initial, ticks);
            let execution = execute(task, &mut r, &exec_opts, &mut sink);
            let parted = r.parted();
            (execution, None, parted)
        }
        None if record => {
            let mut r = Taping::new(&mut robot, &boundary);
            let execution = execute(task, &mut r, &exec_opts, &mut sink);
            (execution, r.finish(), false)
        }
        None => (
            execute(task, &mut robot, &exec_opts, &mut sink),
            None,
            false,
        ),
    };
    let measured = Measured {
        wall_s: wall.elapsed().as_secs_f64(),
        peak_force: robot.peak_force,
        first_contacts: robot.first_contacts(),
        plant: robot.sim.plant().cloned(),
        stop_hits: robot.sim.joint_stop_hits().to_vec(),
    };
    let t = robot.sim.truth();
    let settled = settle(task, &execution, robot.sim.as_mut())?;
    drop(robot);
    let Recorder {
        log,
        forces,
        mut spans,
    } = rec;
    if let Some(w) = log {
        w.finish()?;
    }
    if let Some(w) = truth_w {
        w.finish()?;
    }
    let x_wa_true = t
        .x_wa
        .map(|x| x * x_aac.inverse())
        .ok_or(LabError::NoHeldPart)?;
    let pose_finite = x_wa_true.to_homogeneous().iter().all(|v| v.is_finite());
    // Where B stands at the end (an injected fault may have moved it): the seat is judged
    // against that.
    let x_wb_end = t.parts.first().map_or(x_wb_true, |p| p.1);
    let seat_before_release = task
        .goal
        .as_ref()
        .filter(|_| pose_finite)
        .map(|g| seat(g, &x_wa_true, &x_wb_end));
    let seat = match (&task.goal, &settled) {
        (Some(g), Some(s)) if pose_finite => Some(seat_at_rest(
            g,
            &(s.x_wa_sim * x_aac.inverse()),
            &x_wb_end,
            &s.touches,
            &Rest {
                at_rest: s.at_rest,
                settle_s: s.settle_s,
                final_speeds: s.final_speeds,
            },
        )),
        _ => None,
    };
    let release_error = settled.as_ref().and_then(|s| s.robot_error.clone());
    let arm_contact = arm_contact(task, &measured.first_contacts);
    let seated =
        seat.as_ref().is_some_and(|s| s.seated) && release_error.is_none() && arm_contact.is_none();
    let failure = match (&execution.failure, &task.goal, &seat, release_error) {
        (Some(f), _, _, _) => Some(RunFailure::Exec(f.clone())),
        _ if !pose_finite => Some(RunFailure::NonFinite {
            quantity: "the simulator's pose of A",
            time: t.time,
        }),
        (None, Some(_), _, Some(e)) => Some(RunFailure::Release(e)),
        (None, Some(_), _, None) if arm_contact.is_some() => arm_contact,
        (None, Some(g), Some(s), None) => NotSeated::of(g, s).map(RunFailure::NotSeated),
        _ => Some(RunFailure::Unscored),
    };
    let seats = Seats {
        seated,
        seat: seat.clone(),
        before_release: seat_before_release,
    };
    let report = report(
        task, opts, &execution, &failure, seats, &x_wb_true, &measured,
    );
    spans.retain(|s| s.t0.is_finite() && s.t1 > s.t0);
    Ok(Ran {
        outcome: RunOutcome {
            report,
            execution,
            seated,
            failure,
            seat,
            seat_before_release,
            x_wb_true,
            forces,
            spans,
        },
        tape,
        parted,
    })
}

/// The first contact of an arm link with the table or B, as a failure, unless the task's
/// goal allows it (or the task has no goal: nothing is scored then).
fn arm_contact(task: &Task, first: &FirstContacts) -> Option<RunFailure> {
    let goal = task.goal.as_ref()?;
    if goal.allow_arm_contact {
        return None;
    }
    let table = first
        .arm_link_with_table
        .map(|t| ("the table".to_string(), t));
    let part = first
        .arm_link_with_static_part
        .map(|t| (format!("the static part `{}`", task.fixed.name), t));
    let (with, time) = match (table, part) {
        (Some(a), Some(b)) => {
            if a.1 <= b.1 {
                a
            } else {
                b
            }
        }
        (a, b) => a.or(b)?,
    };
    Some(RunFailure::ArmContact { with, time })
}

/// The release and the wait for A to come to rest (see [`crate::release`]), when the task
/// has a goal and the simulator ran to the end of the execution.
fn settle(
    task: &Task,
    execution: &Execution,
    sim: &mut dyn SimWorld,
) -> Result<Option<Settled>, LabError> {
    if task.goal.is_none() || matches!(execution.failure, Some(ExecFailure::Robot { .. })) {
        return Ok(None);
    }
    release_and_settle(task, sim, &ReleaseOptions::default()).map(Some)
}

/// The verdict and both seat scores, for the report.
struct Seats {
    seated: bool,
    seat: Option<RestSeat>,
    before_release: Option<Seat>,
}

/// log.csv and truth.csv in `dir` (created), or no logs.
/// An earlier run's report.json there is removed and the `INCOMPLETE` marker written (see
/// [`files`](crate::files)).
fn open_logs(
    dir: Option<&PathBuf>,
    task: &str,
) -> Result<(Option<TruthWriter>, Option<LogWriter>), LabError> {
    let Some(dir) = dir else {
        return Ok((None, None));
    };
    crate::files::start_run_dir(dir, task)?;
    Ok((
        Some(TruthWriter::create(&dir.join("truth.csv"))?),
        Some(LogWriter::create(&dir.join("log.csv"))?),
    ))
}

/// What a run collects from the executor's events: the force samples, the steps' spans and
/// log.csv's rows.
struct Recorder {
    log: Option<LogWriter>,
    forces: Vec<ForceSample>,
    spans: Vec<StepSpan>,
}

impl Recorder {
    fn event(&mut self, e: ExecEvent<'_>) {
        match e {
            ExecEvent::StepStart { step, .. } => self.spans.push(StepSpan {
                name: step.name.clone(),
                t0: f64::NAN,
                t1: f64::NAN,
            }),
            ExecEvent::Tick { record, .. } => {
                let f = record
                    .force
                    .as_ref()
                    .map_or([f64::NAN; 3], |f| [f.force.x, f.force.y, f.force.z]);
                if let Some(s) = self.spans.last_mut() {
                    if s.t0.is_nan() {
                        s.t0 = record.time;
                    }
                    s.t1 = record.time;
                }
                self.forces.push(ForceSample { t: record.time, f });
                if let (Some(w), Some(span)) = (self.log.as_mut(), self.spans.last()) {
                    w.tick(&span.name, record);
                }
            }
            // A step's rows reach the disk when it ends, so an interrupted run keeps them.
            ExecEvent::StepEnd(_) => {
                if let Some(w) = self.log.as_mut() {
                    w.flush();
                }
            }
            ExecEvent::Update(_) => {}
        }
    }
}

/// What the simulator's side measured over the run.
struct Measured {
    wall_s: f64,
    peak_force: f64,
    first_contacts: FirstContacts,
    plant: Option<PlantDraw>,
    stop_hits: Vec<JointStopHit>,
}

/// report.json's content.
fn report(
    task: &Task,
    opts: &RunOptions,
    execution: &Execution,
    failure: &Option<RunFailure>,
    seats: Seats,
    x_wb_true: &Pose,
    measured: &Measured,
) -> RunReport {
    let (e0_m, e0_deg) = pose_error(&task.x_wb_nominal, x_wb_true);
    let (e1_m, e1_deg) = pose_error(&execution.x_wb_final, x_wb_true);
    RunReport {
        schema_version: REPORT_SCHEMA_VERSION,
        task: task.name.clone(),
        success: seats.seated,
        belief: BeliefReport::of(&execution.belief),
        failure: failure.as_ref().map(ToString::to_string),
        failure_kind: failure.as_ref().map(RunFailure::kind),
        estimation: opts.estimation,
        seed: opts.seed,
        x_wb_nominal: row_major(&task.x_wb_nominal),
        x_wb_true: row_major(x_wb_true),
        x_wb_final: row_major(&execution.x_wb_final),
        estimates: execution.updates.iter().map(EstimateReport::of).collect(),
        strategy: opts.strategy.name(),
        recoveries: execution
            .recoveries
            .iter()
            .map(RecoveryReport::of)
            .collect(),
        set_aside: execution.set_aside.iter().map(SetAsideReport::of).collect(),
        attempts: execution.retries.len() + 1,
        retries: execution.retries.iter().map(RetryReport::of).collect(),
        initial_error_m: e0_m,
        initial_error_deg: e0_deg,
        final_error_m: e1_m,
        final_error_deg: e1_deg,
        seat: seats.seat,
        seat_before_release: seats.before_release,
        peak_force_n: measured.peak_force,
        first_contact_s: measured.first_contacts,
        steps: execution.steps.iter().map(StepReport::of).collect(),
        sim_time_s: execution.end_time,
        wall_time_s: measured.wall_s,
        plant: opts.plant.name().to_string(),
        engine: opts.engine.name().to_string(),
        plant_draw: measured.plant.clone(),
        joint_stop_hits: measured.stop_hits.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cradle(goal_extra: &str) -> Task {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks");
        let text = std::fs::read_to_string(root.join("cradle.toml")).unwrap();
        let text = text.replacen("[goal]", &format!("[goal]\n{goal_extra}"), 1);
        touchfit::task::LoadedTask::from_toml_str(&text, "cradle.toml", &root)
            .unwrap()
            .task
    }

    #[test]
    fn an_arm_contact_fails_the_run_unless_the_goal_allows_it() {
        let t = cradle("");
        assert_eq!(arm_contact(&t, &FirstContacts::default()), None);
        let first = FirstContacts {
            held_part_with_static_part: Some(1.0),
            arm_link_with_table: Some(8.66),
            arm_link_with_static_part: Some(9.5),
            ..FirstContacts::default()
        };
        let f = arm_contact(&t, &first).unwrap();
        assert_eq!(f.kind(), "arm-contact");
        assert_eq!(
            f.to_string(),
            "arm contact: an arm link touched the table at t = 8.660 s"
        );
        // The earlier of the two contacts is named.
        let part_first = FirstContacts {
            arm_link_with_static_part: Some(2.0),
            ..first
        };
        assert!(arm_contact(&t, &part_first)
            .unwrap()
            .to_string()
            .contains("the static part `cradle` at t = 2.000 s"));
        // The held part touching B or the table is no arm contact.
        let held_only = FirstContacts {
            held_part_with_static_part: Some(1.0),
            held_part_with_table: Some(2.0),
            ..FirstContacts::default()
        };
        assert_eq!(arm_contact(&t, &held_only), None);
        assert_eq!(
            arm_contact(&cradle("allow_arm_contact = true"), &first),
            None
        );
    }
}
