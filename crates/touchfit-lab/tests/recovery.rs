//! Issue 13: a run whose side-face exploration is rejected because B is turned towards A's
//! side (the side, not the rim, would touch the face's edge) recovers by exploring the far
//! face, and seats; a run whose put-down lands on the back wall's top recovers by taking B
//! nearer along the groove, and seats; the dissertation's strategy, without recoveries, does
//! neither; a slide-in that snags on the groove's lip is rejected and pushed again.

use nalgebra::{UnitQuaternion, Vector3};
use std::path::Path;
use touchfit::task::{ExecFailure, LoadedTask, Strategy};
use touchfit_lab::{run, EngineRef, PlantProfile, Rapier, RunOptions, RunOutcome};

/// A run of the cradle task with estimation under `strategy`, on the realistic plant drawn
/// from `seed`, with B turned `turn_deg` about the table normal from its nominal pose and
/// shifted by `offset` (world x, y; m), as a sweep's trial places it.
fn cradle_run(turn_deg: f64, offset: [f64; 2], seed: u64, strategy: Strategy) -> RunOutcome {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let l = LoadedTask::from_file(root.join("tasks/cradle.toml")).unwrap();
    let (task, truth) = (l.task, l.truth.unwrap());
    let mut x_wb = task.x_wb_nominal;
    x_wb.rotation =
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn_deg.to_radians()) * x_wb.rotation;
    x_wb.translation.vector += Vector3::new(offset[0], offset[1], 0.0);
    run(
        &task,
        &truth,
        &RunOptions {
            estimation: true,
            seed,
            x_wb_true: Some(x_wb),
            plant: PlantProfile::realistic(),
            strategy,
            ..RunOptions::default()
        },
    )
    .unwrap()
}

#[test]
fn a_rejected_side_face_estimate_is_recovered_on_the_far_face() {
    // B turned 25 deg towards A and shifted 1 cm / -2 cm: the side face leaves the
    // cylinder's body leaning 5 deg towards it at the dissertation's approach.
    let go = |strategy| cradle_run(25.0, [0.01, -0.02], 3, strategy);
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

#[test]
fn a_put_down_jammed_on_the_back_walls_top_is_recovered_along_the_groove() {
    use touchfit::task::Fault;
    // B turned -27.1 deg and shifted 4.3 cm / 5.2 cm (trial 117 of the sweep with seed 11):
    // the side face's estimate leaves B's place along the groove 9 cm off, and over_slot puts
    // A's bottom 1 cm past the back wall's front face.
    let go = |strategy| cradle_run(-27.1307, [0.04322, 0.05152], 6290665511729908493, strategy);
    let jam = |f: &ExecFailure| match f {
        ExecFailure::Fault {
            step,
            fault: Fault::Jammed { short_m, .. },
            ..
        } if step == "put_down" => Some(*short_m),
        _ => None,
    };
    // Without recoveries the put-down stops on the wall's top, about a groove radius (41 mm)
    // short of the floor, and the run ends there believing A is not seated.
    let d = go(Strategy::Dissertation);
    let f = d.execution.failure.as_ref().expect("the put-down jams");
    let short = jam(f).unwrap_or_else(|| panic!("{f}"));
    assert!((0.035..0.05).contains(&short), "{short}");
    assert!(!d.seated && !d.execution.belief.seated);
    // Recovering: lifted off, B's estimate moved 3 cm along the groove, put down into the
    // groove, slid in: seated, and the run believes it.
    let o = go(Strategy::Recovering);
    let e = &o.execution;
    assert_eq!(e.recoveries.len(), 1, "{:?}", o.failure);
    let r = &e.recoveries[0];
    assert_eq!(
        (r.step.as_str(), r.recovery.as_str()),
        ("put_down", "back_along_groove")
    );
    assert!(jam(&r.cause).is_some(), "{}", r.cause);
    assert!(r.superseded.is_empty(), "the side face's estimate stays");
    assert!(e.updates.iter().any(|u| u.step == "explore_side"));
    let names: Vec<&str> = e.steps.iter().map(|s| s.name.as_str()).collect();
    let jammed_at = names.iter().position(|n| *n == "put_down").unwrap();
    assert_eq!(
        &names[jammed_at..jammed_at + 4],
        ["put_down", "lift_off", "over_slot", "put_down"]
    );
    assert!(o.seated, "{:?}", o.failure);
    assert!(e.belief.seated, "{:?}", e.belief);
}

#[test]
fn a_slide_in_that_creeps_on_against_the_grooves_lip_is_rejected_and_pushed_again() {
    // Seed 18's trial 245 (B 6.2 cm off and turned -20.3 deg): the slide-in stops 22 mm short
    // of the back wall with A still creeping on. Without the stop-travel check that stop was
    // taken for the back wall and the run claimed a seat it did not have. (Until the groove's
    // exact surface, seed 17's trial 130 was this case; the surface's contact changed how
    // that trial's slide-in snags.) On rapier, where the case was found, whatever the
    // default engine: with the chain's free-space steps (`rapier-chain`) A comes to the
    // groove another way, and this trial's slide-in does not snag.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let l = LoadedTask::from_file(root.join("tasks/cradle.toml")).unwrap();
    let (task, truth) = (l.task, l.truth.unwrap());
    let d = touchfit_lab::sweep::draw(18, 245, 0.07, 30f64.to_radians());
    let x_wb = touchfit_lab::sweep::true_pose(&task.x_wb_nominal, &d);
    let run_with = |task: &touchfit::task::Task| {
        run(
            task,
            &truth,
            &RunOptions {
                estimation: true,
                seed: d.sim_seed,
                x_wb_true: Some(x_wb),
                plant: PlantProfile::realistic(),
                engine: EngineRef::new(Rapier),
                ..RunOptions::default()
            },
        )
        .unwrap()
    };
    let o = run_with(&task);
    assert!(o.seated || !o.execution.belief.seated, "false claim");
    let first = o
        .execution
        .retries
        .first()
        .expect("the first stop is rejected");
    assert!(
        first
            .doubt
            .starts_with("step `slide_in`: estimate rejected: A still moved")
            && first.doubt.contains("into `back_wall` over the last 0.2 s"),
        "{}",
        first.doubt
    );
    // The same run without the check: the snag passes for the back wall.
    let mut unchecked = task.clone();
    for s in &mut unchecked.steps {
        s.max_stop_travel = None;
    }
    let u = run_with(&unchecked);
    assert!(
        u.execution.belief.seated && !u.seated,
        "without the check: believed {}, seated {}",
        u.execution.belief.seated,
        u.seated
    );
}
