//! Issue 17: the peg board, B uncertain in six DOFs and estimated by the mesh fit alone (no
//! feature of B assumed), under the realistic plant. The far corner of the range (3 cm, 19
//! deg turned, 4.5 deg tilted) seats with estimation, every DOF was fitted before the
//! insertion, and without estimation the peg misses the hole.

use nalgebra::Vector3;
use std::path::Path;
use touchfit::estimate::PoseDof;
use touchfit::task::{EstimatedDof, EstimatorKind, LoadedTask, Task, Truth};
use touchfit_lab::{run, PlantProfile, RunOptions, RunOutcome};

fn peg_board() -> (Task, Truth) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let l = LoadedTask::from_file(root.join("tasks/peg_board.toml")).unwrap();
    (l.task, l.truth.unwrap())
}

fn go(task: &Task, truth: &Truth, scenario: &str, estimation: bool, seed: u64) -> RunOutcome {
    let x_wb = truth
        .scenarios
        .iter()
        .find(|s| s.name == scenario)
        .unwrap()
        .x_wb;
    run(
        task,
        truth,
        &RunOptions {
            estimation,
            seed,
            x_wb_true: Some(x_wb),
            plant: PlantProfile::realistic(),
            ..RunOptions::default()
        },
    )
    .unwrap()
}

#[test]
fn the_far_corner_seats_with_the_mesh_fit_and_misses_without() {
    let (task, truth) = peg_board();
    // The demo's run: the task's own seed (sweeps measure the rest).
    let seed = truth.seed;
    let with = go(&task, &truth, "far", true, seed);
    assert!(
        with.seated,
        "with estimation: {:?} / {:?}",
        with.failure, with.execution.failure
    );
    // Every update is the mesh fit's, and the last one before the insertion fitted all six
    // DOFs of B with every sigma finite and within the task's gates.
    let u = &with.execution.updates;
    assert!(u.iter().all(|u| u.estimator == EstimatorKind::Mesh));
    let last = u.last().unwrap();
    for dof in &PoseDof::ALL[..6] {
        let s = last.sigma_of(EstimatedDof::Pose(*dof)).unwrap();
        assert!(s.is_finite() && s > 0.0, "{dof:?}: {s}");
    }
    // The realistic plant's arm differs from the model by up to 1 mm per DH length and
    // 0.1 deg per angle; the estimate is B as the model's arm sees it, so its error against
    // the truth is of that order (the seat does not suffer: the insertion goes through the
    // same arm).
    let x = with.execution.x_wb_final;
    let t = with.x_wb_true;
    let dt = (x.translation.vector - t.translation.vector).norm();
    let dr = (x.rotation * t.rotation.inverse()).angle();
    assert!(dt < 0.006, "estimate error {:.2} mm", dt * 1e3);
    assert!(
        dr.to_degrees() < 1.0,
        "estimate error {:.3} deg",
        dr.to_degrees()
    );
    // The contacts lie on B's top face and sides, not at the hole.
    for p in &last.contact_points {
        let b = t.inverse_transform_point(&(*p).into());
        let r = Vector3::new(b.x, b.y, 0.0).norm();
        assert!(r > 0.03, "a contact {:.1} mm from the hole's axis", r * 1e3);
    }
    let without = go(&task, &truth, "far", false, seed);
    assert!(!without.seated);
    assert!(!without.execution.belief.seated);
}

/// Without estimation a run judges A against B's nominal pose only, so it never believes
/// itself seated, even where B stands at that pose and the peg does seat: a peg stopped on
/// a board lowered by the hole's depth would stand where the nominal floor is.
#[test]
fn without_estimation_the_run_does_not_claim_a_seat() {
    let (task, truth) = peg_board();
    let o = go(&task, &truth, "nominal", false, truth.seed);
    assert!(o.seated, "{:?}", o.failure);
    let b = &o.execution.belief;
    assert!(!b.seated);
    let doubt = b.doubt.as_deref().unwrap_or_default();
    assert!(doubt.contains("nothing of B was estimated"), "{doubt}");
}
