//! MuJoCo as the lab's engine: the cradle task's three scenarios scored through the same
//! run, release and seat test as on rapier. With estimation every scenario seats; without it
//! the two large ones do not (the dissertation's Chapter 5 outcomes). Needs `--features
//! engine` (and scripts/setup-mujoco.sh).
#![cfg(feature = "engine")]

use std::path::Path;
use touchfit::task::LoadedTask;
use touchfit_lab::demo::run_scenarios_with;
use touchfit_lab::{EngineRef, PlantProfile};
use touchfit_mujoco::Mujoco;

#[test]
fn the_cradle_scenarios_seat_with_estimation_on_mujoco() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let loaded = LoadedTask::from_file(root.join("tasks/cradle.toml")).unwrap();
    let (task, truth) = (loaded.task, loaded.truth.unwrap());
    let rows = run_scenarios_with(
        &task,
        &truth,
        truth.seed,
        None,
        &PlantProfile::realistic(),
        &EngineRef::new(Mujoco),
    )
    .unwrap();
    assert_eq!(rows.len(), 3);
    for r in &rows {
        assert_eq!(r.estimation.report.engine, "mujoco");
        assert!(
            r.estimation.seated,
            "{} with estimation: {:?}",
            r.name, r.estimation.failure
        );
        // The physical seat test ran on MuJoCo: A came to rest by itself in the groove.
        let seat = r.estimation.seat.as_ref().expect("a seat test");
        assert!(seat.at_rest, "{}: {seat:?}", r.name);
        assert!(r.estimation.report.final_error_m < 3e-3, "{}", r.name);
        if r.name != "small" {
            assert!(!r.nominal.seated, "{} without estimation seated", r.name);
        }
    }
}

/// Issue 18's faults on MuJoCo: an encoder jump (the engines share the sensors) and an
/// obstacle (one more fixed part) are found as on rapier; a moving B, which the backend
/// does not simulate, is refused by name.
#[test]
fn faults_on_mujoco_are_found_or_refused_by_name() {
    use nalgebra::{Point3, Vector3};
    use touchfit::task::{ExecFailure, WorldFault};
    use touchfit_lab::{run, RunOptions};
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let loaded = LoadedTask::from_file(root.join("tasks/cradle.toml")).unwrap();
    let (task, truth) = (loaded.task, loaded.truth.unwrap());
    let small = truth
        .scenarios
        .iter()
        .find(|s| s.name == "small")
        .unwrap()
        .x_wb;
    let go = |faults: Vec<WorldFault>| {
        let mut t = truth.clone();
        t.faults = faults;
        run(
            &task,
            &t,
            &RunOptions {
                estimation: true,
                seed: 11,
                x_wb_true: Some(small),
                plant: PlantProfile::realistic(),
                engine: EngineRef::new(Mujoco),
                ..RunOptions::default()
            },
        )
    };
    let kind = |faults| match go(faults).unwrap().execution.failure {
        Some(ExecFailure::Fault { fault, .. }) => fault.name(),
        other => panic!("{other:?}"),
    };
    assert_eq!(
        kind(vec![WorldFault::EncoderJump {
            time: 1.0,
            joint: 4,
            offset_rad: 0.05
        }]),
        "encoder-jump"
    );
    assert_eq!(
        kind(vec![WorldFault::Obstacle {
            centre: Point3::new(-0.07, 0.1, 0.0),
            half_extents: Vector3::new(0.005, 0.05, 0.1),
        }]),
        "obstacle"
    );
    let e = go(vec![WorldFault::BMoves {
        time: 1.0,
        displacement: Vector3::new(0.03, 0.0, 0.0),
    }])
    .unwrap_err()
    .to_string();
    assert!(e.contains("MuJoCo") && e.contains("faults[0]"), "{e}");
}
