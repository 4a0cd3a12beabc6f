//! Issue 13: the dissertation's three scenarios and their mirror images (the same offsets,
//! the turn's sign flipped) all seat with estimation on the realistic plant.

use nalgebra::{UnitQuaternion, Vector3};
use std::path::Path;
use touchfit::task::LoadedTask;
use touchfit_lab::{run, PlantProfile, RunOptions};

#[test]
fn every_scenario_and_its_mirror_image_seats_with_estimation() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let l = LoadedTask::from_file(root.join("tasks/cradle.toml")).unwrap();
    let (task, truth) = (l.task, l.truth.unwrap());
    let nominal = task.x_wb_nominal;
    let mut cases = Vec::new();
    for s in &truth.scenarios {
        // The scenario's turn about the table normal, through B's origin.
        let turn = (s.x_wb.rotation * nominal.rotation.inverse()).scaled_axis();
        assert!(
            turn.x.abs() < 1e-3 && turn.y.abs() < 1e-3,
            "{}: {turn:?}",
            s.name
        );
        let mut mirror = s.x_wb;
        mirror.rotation =
            UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, -turn.z)) * nominal.rotation;
        cases.push((s.name.clone(), s.x_wb));
        cases.push((format!("{} mirrored", s.name), mirror));
    }
    assert_eq!(cases.len(), 6);
    let failed: Vec<String> = cases
        .iter()
        .filter_map(|(name, x_wb)| {
            let o = run(
                &task,
                &truth,
                &RunOptions {
                    estimation: true,
                    seed: truth.seed,
                    x_wb_true: Some(*x_wb),
                    plant: PlantProfile::realistic(),
                    ..RunOptions::default()
                },
            )
            .unwrap();
            // Never a false claim, whichever way it went.
            assert!(
                o.seated || !o.execution.belief.seated,
                "{name}: false claim"
            );
            (!o.seated).then(|| format!("{name}: {:?}", o.failure))
        })
        .collect();
    assert!(failed.is_empty(), "{failed:#?}");
}
