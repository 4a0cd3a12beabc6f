//! A run with estimation and one without, of the same task, seed and world, as a sweep's
//! trial makes them, simulating their common beginning once.
//!
//! The two runs are the same run until the executor first has an estimate it could act on:
//! estimation changes nothing before the first step with an estimator has ended (its samples
//! are collected on the side, the motion is the plan's). In the cradle task that is the
//! approach and the touch of B's side, 30-40 % of the simulated ticks. [`run_pair`] runs
//! the estimation run with a recorder beside it: every tick's torques and sensed state, until
//! the first step after a step with an estimator starts; there it forks the world
//! ([`SimWorld::fork`]). The run without estimation then runs its executor from the start
//! as any run does, but its robot answers each of those ticks from the tape, and checks
//! that the executor asked for the very same torques, bit for bit; at the tape's end it
//! goes on in the forked world. Physics is deterministic and the fork goes on exactly as
//! the original would have (test `a_forked_world_goes_on_exactly_as_the_original`), so the
//! run is the one [`run()`](crate::run()) would have made, tick for tick, and so is its
//! outcome (test `a_pair_is_the_two_runs_made_one_after_the_other`). Torques that part
//! from the tape, which no task does, end the replay, and the run is made again from the
//! start.

use crate::run::{run, run_with, Ran, RunOptions, RunOutcome};
use crate::scored::{Scored, SoFar};
use crate::LabError;
use std::cell::Cell;
use touchfit::math::Joints;
use touchfit::robot::{Robot, RobotError, RobotState};
use touchfit::task::{ExecEvent, Task, Truth};
use touchfit_sim::SimWorld;

/// A run with estimation and the run without it.
#[derive(Debug)]
pub struct RunPair {
    /// The run with estimation.
    pub with_estimation: RunOutcome,
    /// The run without.
    pub without_estimation: RunOutcome,
    /// Control ticks the run without estimation took from the one with it instead of
    /// simulating them (0 when it was simulated from the start).
    pub shared_ticks: usize,
}

/// Runs `task` with and without estimation (`opts.estimation` is ignored), the second run
/// replaying the first one's beginning (see the module notes). With `opts.logs` = `DIR` the
/// two runs write their logs to `DIR/estimation` and `DIR/nominal` and are made one after the
/// other: truth.csv needs every tick's truth.
pub fn run_pair(task: &Task, truth: &Truth, opts: &RunOptions) -> Result<RunPair, LabError> {
    let sub = |name: &str| opts.logs.as_ref().map(|d| d.join(name));
    let with = RunOptions {
        estimation: true,
        logs: sub("estimation"),
        ..opts.clone()
    };
    let without = RunOptions {
        estimation: false,
        logs: sub("nominal"),
        ..opts.clone()
    };
    if opts.logs.is_some() {
        return Ok(RunPair {
            with_estimation: run(task, truth, &with)?,
            without_estimation: run(task, truth, &without)?,
            shared_ticks: 0,
        });
    }
    let Ran { outcome, tape, .. } = run_with(task, truth, &with, Prefix::Record)?;
    let Some(tape) = tape else {
        return Ok(RunPair {
            with_estimation: outcome,
            without_estimation: run(task, truth, &without)?,
            shared_ticks: 0,
        });
    };
    let shared = tape.ticks.len();
    // A replay that parted (or failed in any way) is not the run: make it from the start,
    // which gives its own error if the run has one.
    let (without_estimation, shared_ticks) =
        match run_with(task, truth, &without, Prefix::Replay(Box::new(tape))) {
            Ok(r) if !r.parted => (r.outcome, shared),
            _ => (run(task, truth, &without)?, 0),
        };
    Ok(RunPair {
        with_estimation: outcome,
        without_estimation,
        shared_ticks,
    })
}

/// What a run does with the beginning it shares with its pair.
pub(crate) enum Prefix {
    /// Nothing: a run on its own.
    Plain,
    /// Record it (the run with estimation).
    Record,
    /// Replay it (the run without).
    Replay(Box<Tape>),
}

/// The recorded beginning of a run: the sensed state before the first tick, each tick's
/// torques and the sensed state after it, the world forked after the last of them, and
/// what the scoring wrapper had recorded by then.
pub(crate) struct Tape {
    pub(crate) initial: RobotState,
    pub(crate) ticks: Vec<(Joints, RobotState)>,
    pub(crate) world: Box<dyn SimWorld>,
    pub(crate) so_far: SoFar,
}

/// Watches the executor's events for the end of the shared beginning: the start of the
/// first step after a step with an estimator.
#[derive(Default)]
pub(crate) struct Boundary {
    estimator_started: Cell<bool>,
    passed: Cell<bool>,
}

impl Boundary {
    /// Takes note of an event.
    pub(crate) fn see(&self, e: &ExecEvent<'_>) {
        if let ExecEvent::StepStart { step, .. } = e {
            if self.estimator_started.get() {
                self.passed.set(true);
            }
            if step.estimator.is_some() {
                self.estimator_started.set(true);
            }
        }
    }
}

/// The scored world of the run with estimation, recording the tape until the boundary.
pub(crate) struct Taping<'a, 'w> {
    scored: &'a mut Scored<'w>,
    boundary: &'a Boundary,
    /// The tape so far, until it is finished (forked) or given up (a robot error).
    recording: Option<(RobotState, Vec<(Joints, RobotState)>)>,
    done: Option<Tape>,
}

impl<'a, 'w> Taping<'a, 'w> {
    pub(crate) fn new(scored: &'a mut Scored<'w>, boundary: &'a Boundary) -> Self {
        let initial = scored.state();
        Taping {
            scored,
            boundary,
            recording: Some((initial, Vec::with_capacity(16_384))),
            done: None,
        }
    }

    /// The finished tape, if the run reached the boundary.
    pub(crate) fn finish(self) -> Option<Tape> {
        self.done
    }
}

impl Robot for Taping<'_, '_> {
    fn period(&self) -> f64 {
        self.scored.period()
    }
    fn state(&self) -> RobotState {
        self.scored.state()
    }
    fn apply_torques(&mut self, tau: &Joints) -> Result<RobotState, RobotError> {
        if self.boundary.passed.get() {
            if let Some((initial, ticks)) = self.recording.take() {
                self.done = Some(Tape {
                    initial,
                    ticks,
                    world: self.scored.sim.fork(),
                    so_far: self.scored.so_far(),
                });
            }
        }
        let r = self.scored.apply_torques(tau);
        match (&r, self.recording.as_mut()) {
            (Ok(s), Some((_, ticks))) => ticks.push((*tau, *s)),
            (Err(_), Some(_)) => self.recording = None,
            _ => {}
        }
        r
    }
}

/// The scored world of the run without estimation: the tape's ticks while the executor asks
/// for the tape's torques, then the forked world.
pub(crate) struct Replaying<'a, 'w> {
    scored: &'a mut Scored<'w>,
    initial: RobotState,
    ticks: Vec<(Joints, RobotState)>,
    next: usize,
    parted: bool,
}

impl<'a, 'w> Replaying<'a, 'w> {
    /// `scored` wraps the tape's forked world, carrying on from what the tape's run had
    /// recorded; `initial` and `ticks` are the tape's.
    pub(crate) fn new(
        scored: &'a mut Scored<'w>,
        initial: RobotState,
        ticks: Vec<(Joints, RobotState)>,
    ) -> Self {
        Replaying {
            scored,
            initial,
            ticks,
            next: 0,
            parted: false,
        }
    }

    /// Whether the executor asked for torques the tape does not have.
    pub(crate) fn parted(&self) -> bool {
        self.parted
    }
}

impl Robot for Replaying<'_, '_> {
    fn period(&self) -> f64 {
        self.scored.period()
    }
    fn state(&self) -> RobotState {
        match self.next {
            n if n >= self.ticks.len() => self.scored.state(),
            0 => self.initial,
            n => self.ticks[n - 1].1,
        }
    }
    fn apply_torques(&mut self, tau: &Joints) -> Result<RobotState, RobotError> {
        let Some((taped, state)) = self.ticks.get(self.next) else {
            return self.scored.apply_torques(tau);
        };
        if self.parted || !same_bits(taped, tau) {
            self.parted = true;
            return Err(RobotError::Failure {
                time: self.state().time,
                message: "the replayed beginning parted from its run".into(),
            });
        }
        self.next += 1;
        Ok(*state)
    }
}

/// Whether two torque vectors are the same, bit for bit.
fn same_bits(a: &Joints, b: &Joints) -> bool {
    a.iter()
        .zip(b.iter())
        .all(|(x, y)| x.to_bits() == y.to_bits())
}

#[cfg(test)]
mod tests {
    use super::*;
    use touchfit_sim::{Scene, SimRobot};

    fn world() -> Box<dyn SimWorld> {
        let q0 = Joints::from([0.0, 1.1, 0.0, 2.5, -3.1, 0.5, 0.0]);
        Box::new(SimRobot::new(&Scene::wam_free(q0)).unwrap())
    }

    fn torques(k: usize) -> Joints {
        Joints::from_fn(|i, _| 0.1 * (i + k) as f64)
    }

    #[test]
    fn a_replay_answers_from_the_tape_and_parts_at_other_torques() {
        // Record two ticks; the boundary passes before the third, which is simulated after
        // the fork.
        let mut original = Scored::new(world(), None);
        let boundary = Boundary::default();
        let mut taping = Taping::new(&mut original, &boundary);
        let initial = taping.state();
        taping.apply_torques(&torques(0)).unwrap();
        taping.apply_torques(&torques(1)).unwrap();
        boundary.passed.set(true);
        let third = taping.apply_torques(&torques(2)).unwrap();
        let tape = taping.finish().expect("the boundary was passed");
        assert_eq!(tape.ticks.len(), 2);
        assert_eq!(tape.initial, initial);
        // The fork stands after the second tick, where the original was then.
        assert_eq!(tape.world.state(), tape.ticks[1].1);

        let Tape {
            initial,
            ticks,
            world: forked,
            so_far,
        } = tape;
        let mut scored = Scored::new(forked, None);
        scored.carry_on(so_far);
        let mut r = Replaying::new(&mut scored, initial, ticks.clone());
        assert_eq!(r.state(), initial);
        assert_eq!(r.apply_torques(&torques(0)).unwrap(), ticks[0].1);
        assert_eq!(r.state(), ticks[0].1);
        assert_eq!(r.apply_torques(&torques(1)).unwrap(), ticks[1].1);
        // Past the tape: the fork, which goes on as the original did.
        assert_eq!(r.apply_torques(&torques(2)).unwrap(), third);
        assert!(!r.parted());

        // Other torques than the tape's: the replay parts, and stays parted.
        let mut scored = Scored::new(world(), None);
        let mut r = Replaying::new(&mut scored, initial, ticks.clone());
        r.apply_torques(&torques(0)).unwrap();
        let e = r.apply_torques(&torques(5)).unwrap_err();
        assert!(e.to_string().contains("parted"), "{e}");
        assert!(r.parted());
        assert!(r.apply_torques(&torques(1)).is_err());
    }

    #[test]
    fn a_robot_error_gives_up_the_tape() {
        let mut original = Scored::new(world(), None);
        let boundary = Boundary::default();
        let mut taping = Taping::new(&mut original, &boundary);
        taping.apply_torques(&torques(0)).unwrap();
        let mut bad = torques(1);
        bad[3] = f64::NAN;
        assert!(taping.apply_torques(&bad).is_err());
        boundary.passed.set(true);
        let _ = taping.apply_torques(&torques(2));
        assert!(taping.finish().is_none());
    }
}
