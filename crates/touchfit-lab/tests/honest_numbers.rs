//! Issue 18, item 3: a NaN or an infinity in a run is a named failure, never an ordinary
//! "not seated"; a task without a goal is unscored, and the demo and the sweep refuse it.

use std::path::{Path, PathBuf};
use touchfit::task::{ExecFailure, LoadedTask, Task, Truth};
use touchfit_lab::demo::run_scenarios;
use touchfit_lab::sweep::{draw, run_trials};
use touchfit_lab::{run, LabError, RunFailure, RunOptions};

fn cradle() -> (Task, Truth) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let l = LoadedTask::from_file(root.join("tasks/cradle.toml")).unwrap();
    (l.task, l.truth.unwrap())
}

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("touchfit-honest-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn a_1e308_kg_held_part_ends_the_run_on_a_named_non_finite_torque() {
    // The task file's validation refuses such a mass; a library caller can still build the
    // task, and the run must not turn the infinite gravity torque into an outcome.
    let (mut task, truth) = cradle();
    task.held.mass = 1e308;
    let dir = scratch("mass");
    let opts = RunOptions {
        estimation: true,
        seed: truth.seed,
        logs: Some(dir.clone()),
        ..RunOptions::default()
    };
    let o = run(&task, &truth, &opts).unwrap();
    assert!(!o.seated);
    let failure = o.failure.clone().expect("a failure");
    assert!(failure.is_non_finite(), "{failure}");
    match &failure {
        RunFailure::Exec(ExecFailure::NonFinite {
            step,
            quantity,
            time,
        }) => {
            assert_eq!(step, &task.steps[0].name);
            assert!(quantity.contains("commanded torque of joint"), "{quantity}");
            assert!(time.is_finite());
        }
        other => panic!("not a named non-finite failure: {other:?}"),
    }
    assert_eq!(o.report.failure_kind, Some("non-finite"));
    let text = failure.to_string();
    assert!(
        text.contains("not finite") && text.contains(&task.steps[0].name),
        "{text}"
    );
    // The log is complete up to the fault: its last row is the tick whose torque the
    // controller computed as NaN or infinite (and never sent).
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let last = log.lines().last().unwrap();
    assert!(log.lines().count() >= 2, "{log}");
    assert!(
        last.contains("NaN") || last.contains("inf"),
        "the faulting tick is not logged: {last}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_ordinary_cradle_run_is_not_non_finite() {
    // The check that fires above must not fire on a normal run (it cannot pass vacuously).
    let (task, truth) = cradle();
    let o = run(
        &task,
        &truth,
        &RunOptions {
            estimation: false,
            seed: truth.seed,
            ..RunOptions::default()
        },
    )
    .unwrap();
    assert!(o.failure.as_ref().is_none_or(|f| !f.is_non_finite()));
    assert!(o.seat.is_some());
}

#[test]
fn a_task_without_a_goal_is_unscored_and_the_demo_and_sweep_refuse_it() {
    let (mut task, truth) = cradle();
    task.goal = None;
    let o = run(
        &task,
        &truth,
        &RunOptions {
            estimation: false,
            seed: truth.seed,
            ..RunOptions::default()
        },
    )
    .unwrap();
    assert!(o.seat.is_none());
    assert_eq!(o.failure, Some(RunFailure::Unscored));
    assert_eq!(o.report.failure_kind, Some("unscored"));
    let e = run_scenarios(&task, &truth, 1, None).unwrap_err();
    assert!(matches!(e, LabError::NoGoal { .. }), "{e}");
    let draws = [draw(1, 0, 0.01, 0.1)];
    let e = run_trials(&task, &truth, &draws, &|_| Ok(())).unwrap_err();
    assert!(matches!(e, LabError::NoGoal { .. }), "{e}");
    assert!(e.to_string().contains("[goal]"), "{e}");
}

#[test]
fn the_demo_never_counts_an_unscored_run_as_agreeing() {
    let (task, mut truth) = cradle();
    truth.scenarios.truncate(1);
    assert!(truth.scenarios[0].reported.is_some());
    let mut rows = run_scenarios(&task, &truth, truth.seed, None).unwrap();
    let (agree, total) = touchfit_lab::demo::agreement(&rows);
    assert_eq!(total, 2);
    // A cell that agrees with the dissertation while it is scored...
    let reported = rows[0].reported.unwrap();
    assert!(agree >= 1, "{agree} of {total}");
    let cell = if reported.nominal == rows[0].nominal.seated {
        &mut rows[0].nominal
    } else {
        &mut rows[0].estimation
    };
    // ...counts no longer once it is unscored (what a run without a goal gives).
    cell.seat = None;
    cell.failure = Some(RunFailure::Unscored);
    let (unscored, _) = touchfit_lab::demo::agreement(&rows);
    assert_eq!(unscored, agree - 1, "an unscored 'not seated' was counted");
}
