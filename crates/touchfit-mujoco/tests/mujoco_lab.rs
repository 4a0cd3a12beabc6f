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
