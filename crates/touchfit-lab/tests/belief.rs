//! Issue 13, item 3: the run's own belief, from sensed data and its estimates alone, beside
//! the truth's verdict.

use nalgebra::{Translation3, Vector3};
use std::path::Path;
use touchfit::task::{LoadedTask, Task, Truth};
use touchfit_lab::{run, RunOptions};

fn cradle() -> (Task, Truth) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let l = LoadedTask::from_file(root.join("tasks/cradle.toml")).unwrap();
    (l.task, l.truth.unwrap())
}

fn scenario(truth: &Truth, name: &str) -> touchfit::math::Pose {
    truth
        .scenarios
        .iter()
        .find(|s| s.name == name)
        .unwrap()
        .x_wb
}

#[test]
fn a_seated_run_believes_it_and_a_nominal_miss_does_not() {
    let (task, truth) = cradle();
    let large = scenario(&truth, "large");
    let one = |estimation: bool| {
        run(
            &task,
            &truth,
            &RunOptions {
                estimation,
                seed: truth.seed,
                x_wb_true: Some(large),
                ..RunOptions::default()
            },
        )
        .unwrap()
    };
    let with = one(true);
    assert!(with.seated, "{:?}", with.failure);
    let b = &with.execution.belief;
    assert!(b.seated, "{:?}", b.doubt);
    let c = b.confidence.expect("the run estimated");
    assert!(c > 0.5 && c <= 1.0, "confidence {c}");
    assert!(b.position_error_m <= task.goal.unwrap().position_tolerance);
    assert_eq!(with.report.belief.seated, with.report.success);
    // The put-down read the groove floor's height and no later update moved it, so A's
    // height is judged against the floor as the same arm sensed it: within 2.5 mm (1.4 mm
    // measured on the realistic plant; 3.2 mm against the nominal height, before the
    // put-down estimated it, the arm's kinematic and grasp errors).
    let put_down = with
        .execution
        .updates
        .iter()
        .find(|u| u.step == "put_down")
        .expect("the put-down's height is in force");
    let height = |x: &touchfit::math::Pose| x.translation.vector.z;
    assert!((height(&put_down.x_wb) - height(&with.execution.x_wb_final)).abs() < 1e-12);
    assert!(with.execution.set_aside.is_empty());
    assert!(
        b.position_error_goal_m.y.abs() < 2.5e-3,
        "height against the floor as measured: {} m",
        b.position_error_goal_m.y
    );
    // Without estimation the cylinder never reaches the nominal seat: the run knows, from
    // where A stands against the goal as it (nominally) believes B to be.
    let without = one(false);
    assert!(!without.seated);
    let b = &without.execution.belief;
    assert!(!b.seated);
    assert_eq!(b.confidence, None, "nothing was estimated");
    assert!(b.doubt.is_some());
}

#[test]
fn a_run_that_cannot_reach_b_ends_named_and_believes_it_failed() {
    // B 25 cm further along world x than the nominal: the guarded touch of its side face runs
    // out without contact, the recovery's touch of the far face as well (the dissertation's
    // strategy ends at the first).
    let (task, truth) = cradle();
    let far = Translation3::from(Vector3::new(0.25, 0.0, 0.0)) * task.x_wb_nominal;
    let o = run(
        &task,
        &truth,
        &RunOptions {
            estimation: true,
            seed: truth.seed,
            x_wb_true: Some(far),
            ..RunOptions::default()
        },
    )
    .unwrap();
    assert!(!o.seated);
    let failure = o.execution.failure.as_ref().expect("a named failure");
    assert_eq!(failure.step(), Some("touch_far"), "{failure}");
    let recovery = &o.execution.recoveries[0];
    assert_eq!(recovery.step, "touch_side");
    assert_eq!(recovery.cause.step(), Some("touch_side"));
    let b = &o.execution.belief;
    assert!(!b.seated);
    assert_eq!(b.confidence, None, "the run estimated nothing");
    let doubt = b.doubt.as_deref().unwrap();
    assert!(doubt.starts_with("the run ended early"), "{doubt}");
    assert!(doubt.contains("touch_far"), "{doubt}");
    assert!(!o.report.belief.seated);
}

#[test]
fn a_run_that_believes_it_failed_retries_up_to_the_task_limit() {
    // The cradle with a retry (withdraw 3 cm along the groove, slide in again) and a goal
    // tolerance no held cylinder meets (0.1 mm): every attempt doubts its seat, so the run
    // makes all three attempts the task allows, each retry setting the slide-in's update
    // aside, and the final estimate is the last slide-in's.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = std::fs::read_to_string(root.join("tasks/cradle.toml")).unwrap();
    let tight = "position_tolerance = 0.004";
    assert!(text.contains(tight));
    // The cradle's own retry written out (three attempts), so that the test does not hang on
    // the task file's choice.
    let text = text[..text.find("\n[retry]").expect("the cradle retries")].replacen(
        tight,
        "position_tolerance = 0.0001",
        1,
    ) + r#"
[retry]
max_attempts = 3
resume = "slide_in"

[[retry.steps]]
name = "withdraw"
kind = "lift"
direction = [0.0, 0.0, -1.0]
length = 0.03
"#;
    let l = LoadedTask::from_toml_str(&text, "retry.toml", &root.join("tasks")).unwrap();
    let (task, truth) = (l.task, l.truth.unwrap());
    let small = scenario(&truth, "small");
    let o = run(
        &task,
        &truth,
        &RunOptions {
            estimation: true,
            seed: truth.seed,
            x_wb_true: Some(small),
            ..RunOptions::default()
        },
    )
    .unwrap();
    let ex = &o.execution;
    assert!(ex.failure.is_none(), "{:?}", ex.failure);
    assert_eq!(ex.retries.len(), 2);
    for r in &ex.retries {
        assert!(
            r.doubt.contains("from the goal as estimated"),
            "{}",
            r.doubt
        );
        let steps: Vec<&str> = r.superseded.iter().map(|u| u.step.as_str()).collect();
        assert_eq!(steps, ["slide_in"]);
    }
    let count = |name: &str| ex.steps.iter().filter(|s| s.name == name).count();
    assert_eq!((count("slide_in"), count("withdraw")), (3, 2));
    // What came before the slide-in stays in force; one slide-in update, the last.
    let in_force: Vec<&str> = ex.updates.iter().map(|u| u.step.as_str()).collect();
    assert_eq!(in_force.iter().filter(|s| **s == "slide_in").count(), 1);
    assert!(in_force.contains(&"explore_side") && in_force.contains(&"put_down"));
    assert_eq!(ex.updates.last().unwrap().x_wb, ex.x_wb_final);
    assert!(!ex.belief.seated);
    assert_eq!(o.report.attempts, 3);
    assert_eq!(o.report.retries.len(), 2);
    // Without estimation there is nothing learned to retry with, and the dissertation's
    // strategy makes one attempt: neither retries.
    for (estimation, strategy) in [
        (false, touchfit::task::Strategy::Recovering),
        (true, touchfit::task::Strategy::Dissertation),
    ] {
        let o = run(
            &task,
            &truth,
            &RunOptions {
                estimation,
                seed: truth.seed,
                x_wb_true: Some(small),
                strategy,
                ..RunOptions::default()
            },
        )
        .unwrap();
        assert!(o.execution.retries.is_empty(), "{estimation} {strategy:?}");
        assert_eq!(o.report.attempts, 1);
    }
}
