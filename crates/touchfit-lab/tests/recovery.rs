//! Issue 13: a run whose side-face exploration is rejected because B is turned towards A's
//! side (the side, not the rim, would touch the face's edge) recovers by exploring the far
//! face, and seats; the dissertation's strategy, without recoveries, does not.

use nalgebra::{UnitQuaternion, Vector3};
use std::path::Path;
use touchfit::task::{ExecFailure, LoadedTask, Strategy};
use touchfit_lab::{run, PlantProfile, RunOptions};

#[test]
fn a_rejected_side_face_estimate_is_recovered_on_the_far_face() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let l = LoadedTask::from_file(root.join("tasks/cradle.toml")).unwrap();
    let (task, truth) = (l.task, l.truth.unwrap());
    // B turned 25 deg towards A and shifted 1 cm / -2 cm: the side face leaves the
    // cylinder's body leaning 5 deg towards it at the dissertation's approach.
    let mut x_wb = task.x_wb_nominal;
    x_wb.rotation =
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 25f64.to_radians()) * x_wb.rotation;
    x_wb.translation.vector += Vector3::new(0.01, -0.02, 0.0);
    let go = |strategy| {
        run(
            &task,
            &truth,
            &RunOptions {
                estimation: true,
                seed: 3,
                x_wb_true: Some(x_wb),
                plant: PlantProfile::realistic(),
                strategy,
                ..RunOptions::default()
            },
        )
        .unwrap()
    };
    let o = go(Strategy::Recovering);
    let e = &o.execution;
    assert_eq!(e.recoveries.len(), 1, "{:?}", o.failure);
    let r = &e.recoveries[0];
    assert_eq!(r.recovery, "far_side");
    assert!(
        matches!(r.cause, ExecFailure::Rejected { .. }),
        "{:?}",
        r.cause
    );
    // The updates in force come from the far face; the side face's are set aside.
    assert!(e.updates.iter().any(|u| u.step == "explore_far"));
    assert!(e.updates.iter().all(|u| u.step != "explore_side"));
    assert!(e.steps.iter().any(|s| s.name == "slide_in"));
    assert!(o.seated, "{:?}", o.failure);
    assert!(e.belief.seated, "{:?}", e.belief);
    let d = go(Strategy::Dissertation);
    assert!(d.execution.recoveries.is_empty());
    assert!(!d.seated || d.execution.belief.seated);
    assert!(!d.execution.belief.seated || d.seated, "false claim");
}
