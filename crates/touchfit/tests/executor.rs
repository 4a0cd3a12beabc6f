//! The executor (Fig. 10 outer loop) on the model-based test double: a rod's tip probes one
//! face of a box whose true pose differs from the nominal one; the guarded move and the
//! exploratory slide must recover the face (offset and yaw) from the sensed joints alone.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use std::path::Path;
use touchfit::{
    control::{ModelRobot, PenaltyWall, PidGains},
    dynamics::ArmDynamics,
    geometry::Plane,
    task::{execute, preflight, ExecEvent, ExecOptions, Feature, Task},
};

fn task() -> Task {
    Task::from_file(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/wall_task.toml"))
        .unwrap()
}

/// The model-based double of the task's arm at its start joints, with the held part as a
/// point mass and a little joint damping.
fn model_robot(t: &Task) -> ModelRobot {
    let period = 1.0 / t.arm.control.control_rate_hz;
    let plant = ArmDynamics::new(&t.arm)
        .with_armature(PidGains::from_model(&t.arm).stabilising_armature(period))
        .with_payload(&touchfit::dynamics::Payload::point_mass(
            t.held.mass,
            (t.x_ea * nalgebra::Point3::new(0.0, 0.0, 0.15)).coords,
        ));
    let mut robot = ModelRobot::new(plant, t.start_joints, period, 4);
    robot.joint_damping = touchfit::math::Joints::repeat(0.5);
    robot
}

/// The model robot with a penalty wall at the side face where the truth puts it: B turned
/// 8 deg about the table normal and shifted 1.5 cm towards the robot. Also the face in B's
/// frame and in the world.
fn robot_at_the_true_wall(t: &Task) -> (ModelRobot, Plane, Plane) {
    let x_wb_true = Translation3::new(-0.015, 0.004, 0.0)
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 8f64.to_radians())
        * t.x_wb_nominal;
    let Feature::Plane(face_b) = t.feature_b("side_face").unwrap() else {
        panic!()
    };
    let face_w = face_b.transformed(&x_wb_true);
    let Feature::Point(tip_a) = t.feature_a("tip").unwrap() else {
        panic!()
    };
    let mut robot = model_robot(t);
    robot.wall = Some(PenaltyWall {
        point_w: face_w.point.coords,
        normal_w: face_w.normal.into_inner(),
        stiffness: 2e5,
        damping: 200.0,
        contact_point_e: (t.x_ea * tip_a).coords,
    });
    (robot, *face_b, face_w)
}

#[test]
fn guarded_move_and_slide_recover_the_face() {
    let t = task();
    preflight(&t).unwrap();
    let (mut robot, face_b, face_w) = robot_at_the_true_wall(&t);
    let mut ticks = 0usize;
    let ex = execute(&t, &mut robot, &ExecOptions::default(), &mut |e| {
        if let ExecEvent::Tick { .. } = e {
            ticks += 1;
        }
    });
    assert!(ex.failure.is_none(), "{:?}", ex.failure);
    assert_eq!(ex.steps.len(), 3);
    assert_eq!(
        ex.steps[1].stop.name(),
        "position_error",
        "{:?}",
        ex.steps[1]
    );
    assert_eq!(ex.updates.len(), 2);
    assert_eq!(ticks, ex.steps.iter().map(|s| s.samples).sum::<usize>());
    // The estimated face against the true one: normal within 0.3 deg, and the true face's
    // points at the slide lie on the estimated face within 1 mm.
    let est = face_b.transformed(&ex.x_wb_final);
    let angle = est.normal.angle(&face_w.normal);
    eprintln!(
        "face normal error {:.4} deg, {} contact points, rz sigma {:?}",
        angle.to_degrees(),
        ex.updates[1].contact_points.len(),
        ex.updates[1].sigma
    );
    assert!(
        angle < 0.3f64.to_radians(),
        "normal off by {} deg",
        angle.to_degrees()
    );
    for p in &ex.updates[1].contact_points {
        assert!(est.signed_distance(&(*p).into()).abs() < 1e-3);
        // The contact points themselves lie on the true face (the wall's penalty depth).
        assert!(face_w.signed_distance(&(*p).into()).abs() < 1e-3);
    }
    assert!(
        ex.updates[1].contact_points.len() > 500,
        "{}",
        ex.updates[1].contact_points.len()
    );
    // The reported yaw sigma is small and positive.
    let (_, s_rz) = ex.updates[1]
        .sigma
        .iter()
        .find(|(n, _)| n.as_str() == "rz")
        .unwrap();
    assert!(*s_rz > 0.0 && *s_rz < 0.01, "{s_rz}");
}

#[test]
fn without_estimation_x_wb_stays_nominal() {
    let t = task();
    let period = 1.0 / t.arm.control.control_rate_hz;
    let plant = ArmDynamics::new(&t.arm)
        .with_armature(PidGains::from_model(&t.arm).stabilising_armature(period));
    let mut robot = ModelRobot::new(plant, t.start_joints, period, 4);
    let ex = execute(
        &t,
        &mut robot,
        &ExecOptions {
            estimation: false,
            ..ExecOptions::default()
        },
        &mut |_| {},
    );
    assert!(ex.updates.is_empty());
    assert_eq!(ex.x_wb_final, t.x_wb_nominal);
    // With no wall the guarded move runs to its end: nothing stops it.
    assert_eq!(ex.steps[1].stop.name(), "completed");
}

#[test]
fn an_unreachable_step_is_named_before_any_motion() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/wall_task.toml"),
    )
    .unwrap();
    let far = text.replace(
        "translation = [-0.095, 0.055, -0.04]",
        "translation = [1.5, 0.055, -0.04]",
    );
    let t = Task::from_toml_str(&far, "far.toml", Path::new(".")).unwrap();
    let e = preflight(&t).unwrap_err().to_string();
    assert!(e.contains("approach") && e.contains("unreachable"), "{e}");
}

/// The cradle task cut after its first step (the approach, a free move down beside B), with
/// `arm_extra` added to its `[arm]` section.
fn cradle_approach(arm_extra: &str) -> Task {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml"),
    )
    .unwrap();
    let first = text.find("[[steps]]").unwrap();
    let second = first + 1 + text[first + 1..].find("[[steps]]").unwrap();
    let text = text[..second].replacen("[arm]", &format!("[arm]\n{arm_extra}"), 1);
    Task::from_toml_str(&text, "cradle-approach.toml", Path::new(".")).unwrap()
}

/// Runs the task on the model-based double (no contact anywhere) and returns the lowest
/// link's clearance over the sensed joints of every tick (m), or the failure.
fn lowest_clearance(t: &Task) -> Result<f64, touchfit::task::ExecFailure> {
    let mut robot = model_robot(t);
    let mut lowest = f64::INFINITY;
    let ex = execute(t, &mut robot, &ExecOptions::default(), &mut |e| {
        if let ExecEvent::Tick { record, .. } = e {
            let c = t.keepout.lowest(&t.arm, &record.q).unwrap();
            lowest = lowest.min(c.distance);
        }
    });
    match ex.failure {
        Some(f) => Err(f),
        None => Ok(lowest),
    }
}

#[test]
fn the_approach_keeps_every_link_clear_of_the_table() {
    // Issue 12: the closest-IK goal of the cradle's approach put the elbow on the table. With
    // the keep-out (3 cm, the default) the executed approach keeps every link at least that
    // high, less a few millimetres of tracking error; with none it comes within a centimetre.
    let kept = lowest_clearance(&cradle_approach("")).unwrap();
    assert!(kept > 0.025, "lowest link {kept} m above the table");
    // From starts a few milliradians off (as a sagging arm's sensed joints are), the goal
    // that clears is found and reached as well: a grid IK solution used as an exact goal
    // missed the knot's orientation by 2e-5 rad in half the trials of a sweep.
    for (k, d) in [0.002, -0.003, 0.004, -0.001].iter().enumerate() {
        let mut shifted = cradle_approach("");
        let mut q = shifted.start_joints;
        q[1] += d;
        q[3 + k % 2] -= d;
        shifted.start_joints = q;
        let c = lowest_clearance(&shifted).unwrap_or_else(|e| panic!("start {q:?}: {e}"));
        assert!(c > 0.025, "start {q:?}: lowest link {c} m above the table");
    }
    let free = lowest_clearance(&cradle_approach("table_clearance = 0.0")).unwrap();
    assert!(
        free < 0.01,
        "without a keep-out the elbow came down to {free} m"
    );
}

#[test]
fn a_plan_no_posture_keeps_clear_fails_before_the_arm_moves() {
    let t = cradle_approach("table_clearance = 0.3");
    let e = lowest_clearance(&t).unwrap_err();
    assert_eq!(e.reason(), "clearance", "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("approach") && msg.contains("table_clearance"),
        "{msg}"
    );
}

/// The wall task with the guarded touch's estimate made to fail its force check (a floor no
/// stop reaches), `on_reject` set to `on_reject` (or left out) and `extra` appended, B as in
/// `guarded_move_and_slide_recover_the_face`.
fn rejected_touch(
    on_reject: Option<&str>,
    extra: &str,
    strategy: touchfit::task::Strategy,
) -> touchfit::task::Execution {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/wall_task.toml"),
    )
    .unwrap();
    let marked = "estimate = { estimator = \"contact-translation\" }";
    assert!(text.contains(marked));
    let text = match on_reject {
        Some(v) => text.replacen(marked, &format!("{marked}\non_reject = \"{v}\""), 1),
        None => text,
    } + extra;
    let mut t = Task::from_toml_str(&text, "wall.toml", Path::new(".")).unwrap();
    t.validation.min_stop_force_n = 1e9;
    let (mut robot, _, _) = robot_at_the_true_wall(&t);
    let opts = ExecOptions {
        strategy,
        ..ExecOptions::default()
    };
    execute(&t, &mut robot, &opts, &mut |_| {})
}

#[test]
fn a_rejected_estimate_marked_continue_is_set_aside_and_the_run_goes_on() {
    use touchfit::task::{ExecFailure, Rejection, Strategy};
    // Without `on_reject` the rejection ends the run at the touch.
    let ended = rejected_touch(None, "", Strategy::Recovering);
    let f = ended.failure.as_ref().expect("the rejection ends the run");
    assert!(
        matches!(f, ExecFailure::Rejected { step, reason: Rejection::WeakForce { .. } } if step == "touch"),
        "{f}"
    );
    assert_eq!(ended.steps.len(), 2);
    assert!(ended.set_aside.is_empty());
    // With `on_reject = "continue"` the touch's estimate is recorded as set aside, no update
    // of it is in force, and the slide runs from the nominal estimate; under either strategy.
    for strategy in Strategy::ALL {
        let ex = rejected_touch(Some("continue"), "", strategy);
        assert_eq!(ex.set_aside.len(), 1, "{strategy:?}");
        let s = &ex.set_aside[0];
        assert_eq!(s.step, "touch");
        assert!(
            matches!(
                s.cause,
                ExecFailure::Rejected {
                    reason: Rejection::WeakForce { .. },
                    ..
                }
            ),
            "{}",
            s.cause
        );
        assert!(ex.updates.iter().all(|u| u.step != "touch"));
        assert_eq!(ex.steps.len(), 3, "{strategy:?}: {:?}", ex.failure);
        assert_eq!(ex.steps[2].name, "explore");
        assert!(
            ex.updates.iter().any(|u| u.step == "explore"),
            "{:?}",
            ex.failure
        );
    }
}

/// A `[retry]` for the wall task: back the tip 2 cm off the face and touch again, three
/// attempts in all.
const WALL_RETRY: &str = r#"
[retry]
max_attempts = 3
resume = "touch"

[[retry.steps]]
name = "back"
kind = "lift"
direction = [-1.0, 0.0, 0.0]
length = 0.02
"#;

#[test]
fn a_rejected_estimate_marked_retry_backs_off_and_tries_again_up_to_the_limit() {
    use touchfit::task::{ExecFailure, Rejection, Strategy};
    // Every touch's estimate fails its force check, so each attempt is rejected.
    let ex = rejected_touch(Some("retry"), WALL_RETRY, Strategy::Recovering);
    let names: Vec<&str> = ex.steps.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        ["approach", "touch", "back", "touch", "back", "touch"],
        "{:?}",
        ex.failure
    );
    // Each retry names the rejection that started it; the third attempt's rejection, with no
    // attempt left, ends the run as a rejection does.
    assert_eq!(ex.retries.len(), 2);
    for r in &ex.retries {
        assert!(
            r.doubt.contains("touch") && r.doubt.contains("estimate rejected"),
            "{}",
            r.doubt
        );
        assert!(r.superseded.is_empty(), "a rejected touch updated nothing");
    }
    let f = ex
        .failure
        .as_ref()
        .expect("the last rejection ends the run");
    assert!(
        matches!(f, ExecFailure::Rejected { step, reason: Rejection::WeakForce { .. } } if step == "touch"),
        "{f}"
    );
    assert!(ex.updates.is_empty());
    assert!(!ex.belief.seated);
    // Each back-off moved the tip off the face, and the touch after it reached the face
    // again (it stopped on contact, not at the end of its path).
    for k in [2, 4] {
        let (back, touch) = (&ex.steps[k], &ex.steps[k + 1]);
        assert!(back.t_end > back.t_start && touch.t_start >= back.t_end);
        assert!(
            matches!(
                touch.stop,
                touchfit::control::StopReason::PositionError { .. }
            ),
            "{:?}",
            touch.stop
        );
    }
    // The dissertation's strategy makes one attempt: the first rejection ends the run.
    let one = rejected_touch(Some("retry"), WALL_RETRY, Strategy::Dissertation);
    assert!(one.retries.is_empty());
    assert_eq!(one.steps.len(), 2);
    assert!(matches!(one.failure, Some(ExecFailure::Rejected { .. })));
}

/// A free slide across the wrist singularity (tests/data/wrist_task.toml): the goal closest
/// to the start joints, converted backwards, starts 0.85 rad from them in joints 5 and 7, and
/// the patch of 4.4 would swing the held part off its line. The executor converts forwards
/// from the arm's joints instead: the commanded tool plate stays on the straight line from
/// start to end, at its start orientation, over the whole step.
#[test]
fn a_slide_across_the_wrist_singularity_keeps_the_arms_branch() {
    let t =
        Task::from_file(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/wrist_task.toml"))
            .unwrap();
    preflight(&t).unwrap();
    let mut robot = model_robot(&t);
    let start = touchfit::kinematics::fk(&t.arm, &t.start_joints);
    let mut planned = Vec::new();
    let ex = execute(&t, &mut robot, &ExecOptions::default(), &mut |e| {
        if let ExecEvent::Tick { record, .. } = e {
            planned.push(record.q_planned);
        }
    });
    assert!(ex.failure.is_none(), "{:?}", ex.failure);
    let w = touchfit::kinematics::WRIST_JOINT;
    let (first, last) = (planned[0], planned[planned.len() - 1]);
    assert!(
        first[w] > 0.5 && last[w] < 0.0,
        "theta6 {} -> {}",
        first[w],
        last[w]
    );
    let end = touchfit::kinematics::fk(&t.arm, &last);
    let line = end.translation.vector - start.translation.vector;
    assert!((line.norm() - 0.179).abs() < 1e-3, "travel {}", line.norm());
    for q in &planned {
        let x = touchfit::kinematics::fk(&t.arm, q);
        let p = x.translation.vector - start.translation.vector;
        let off_line = (p - line * (p.dot(&line) / line.norm_squared())).norm();
        assert!(off_line < 1e-3, "{off_line} m off the line at {q:?}");
        let turn = x.rotation.angle_to(&start.rotation);
        assert!(turn < 0.01, "{turn} rad off the start orientation at {q:?}");
    }
}

/// The wall task with a press into a plane 3 cm behind the side face (`inner`, which the
/// face keeps the tip from reaching: a jam) after the slide and a step back off the face;
/// the press names the recovery `along` for a jam, which lifts the tip off, shifts the
/// estimate 2 cm along the face and goes back to the step back.
const WALL_JAM: &str = r#"
[[steps]]
name = "back"
kind = "lift"
direction = [-1.0, 0.0, 0.0]
length = 0.02

[[steps]]
name = "press"
kind = "insert"
direction = [1.0, 0.0, 0.0]
feature_a = "tip"
feature_b = "inner"
overshoot = 0.01
speed_scale = 0.5
on_jam = "along"

[[recovery]]
name = "along"
description = "the face is further along than estimated"
shift = { translation = [0.0, 0.0, 0.02], rotation = [0.0, 0.0, 0.0] }
resume = "back"

[[recovery.steps]]
name = "off"
kind = "lift"
direction = [-1.0, 0.0, 0.0]
length = 0.01
"#;

#[test]
fn a_jam_naming_a_recovery_shifts_the_estimate_once_and_keeps_what_was_learned() {
    use touchfit::task::{ExecFailure, Fault, Strategy};
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/wall_task.toml"),
    )
    .unwrap();
    let features = "[static.features]\n";
    assert!(text.contains(features));
    let text = text.replacen(
        features,
        &format!(
            "{features}inner = {{ kind = \"plane\", point = [-0.035, 0.055, 0.0], normal = [-1.0, 0.0, 0.0] }}\n"
        ),
        1,
    ) + WALL_JAM;
    let t = Task::from_toml_str(&text, "wall-jam.toml", Path::new(".")).unwrap();
    let run = |t: &Task, strategy| {
        let (mut robot, _, _) = robot_at_the_true_wall(t);
        let opts = ExecOptions {
            strategy,
            ..ExecOptions::default()
        };
        execute(t, &mut robot, &opts, &mut |_| {})
    };
    let go = |strategy| run(&t, strategy);
    let jam_of = |f: &Option<ExecFailure>| match f {
        Some(ExecFailure::Fault {
            step,
            fault: Fault::Jammed {
                feature, short_m, ..
            },
            ..
        }) if step == "press" => {
            assert_eq!(feature, "inner");
            *short_m
        }
        other => panic!("expected the press to jam: {other:?}"),
    };
    // The dissertation's strategy: the jam ends the run.
    let one = go(Strategy::Dissertation);
    let names: Vec<&str> = one.steps.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["approach", "touch", "explore", "back", "press"]);
    let short = jam_of(&one.failure);
    // The face stops the tip about 3 cm short of `inner` (the estimate places both).
    assert!((0.02..0.04).contains(&short), "{short}");
    assert!(one.recoveries.is_empty());
    // Recovering: the jam starts `along` once; the second jam, with the recovery spent,
    // ends the run.
    let ex = go(Strategy::Recovering);
    let names: Vec<&str> = ex.steps.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        ["approach", "touch", "explore", "back", "press", "off", "back", "press"],
        "{:?}",
        ex.failure
    );
    jam_of(&ex.failure);
    assert_eq!(ex.recoveries.len(), 1);
    let r = &ex.recoveries[0];
    assert_eq!((r.step.as_str(), r.recovery.as_str()), ("press", "along"));
    jam_of(&Some(r.cause.clone()));
    // A shift keeps the updates of the touch and the slide, and the estimate at the end is
    // the slide's moved 2 cm along B's z.
    assert!(r.superseded.is_empty());
    let steps: Vec<&str> = ex.updates.iter().map(|u| u.step.as_str()).collect();
    assert_eq!(steps, ["touch", "explore"]);
    let slid = ex.updates[1].x_wb;
    let expected = slid * nalgebra::Translation3::new(0.0, 0.0, 0.02);
    assert!(
        (ex.x_wb_final.translation.vector - expected.translation.vector).norm() < 1e-12,
        "{:?}",
        ex.x_wb_final
    );
    assert!(ex.x_wb_final.rotation.angle_to(&slid.rotation) < 1e-12);
    // The updates and the estimate in force are the same under both strategies up to the
    // jam: the run was the same until then.
    let estimates = |e: &touchfit::task::Execution| -> Vec<_> {
        e.updates.iter().map(|u| (u.step.clone(), u.x_wb)).collect()
    };
    assert_eq!(estimates(&one), estimates(&ex));
    assert!(!ex.belief.seated);
    // A recovery for jams from 5 cm short on is no answer to one 3 cm short: the run ends.
    let shift = "resume = \"back\"";
    assert!(text.contains(shift));
    let deeper = text.replacen(shift, &format!("{shift}\njam_min_short_m = 0.05"), 1);
    let t = Task::from_toml_str(&deeper, "wall-jam.toml", Path::new(".")).unwrap();
    let ended = run(&t, Strategy::Recovering);
    assert!(ended.recoveries.is_empty());
    assert_eq!(ended.steps.len(), 5);
    assert!((jam_of(&ended.failure) - short).abs() < 1e-9);
}

#[test]
fn a_step_out_of_reach_naming_a_recovery_runs_its_steps_instead_and_goes_on() {
    use touchfit::task::{ExecFailure, RecoveryPrior, Strategy};
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/wall_task.toml"),
    )
    .unwrap()
        + r#"
[[steps]]
name = "far"
kind = "place"
# 2 m from B: beyond the WAM's reach.
target = { translation = [-2.0, 0.055, 0.0], rotation = [0.0, -2.792526803190927, 0.0] }
on_unreachable = "near"

[[steps]]
name = "back"
kind = "lift"
direction = [-1.0, 0.0, 0.0]
length = 0.01

[[recovery]]
name = "near"
description = "a pose within reach instead"
resume = "back"

[[recovery.steps]]
name = "near_place"
kind = "place"
target = { translation = [-0.12, 0.055, 0.0], rotation = [0.0, -2.792526803190927, 0.0] }
"#;
    let t = Task::from_toml_str(&text, "wall-reach.toml", Path::new(".")).unwrap();
    assert_eq!(t.recovery("near").unwrap().prior, RecoveryPrior::Keep);
    let run = |strategy| {
        let (mut robot, _, _) = robot_at_the_true_wall(&t);
        let opts = ExecOptions {
            strategy,
            ..ExecOptions::default()
        };
        execute(&t, &mut robot, &opts, &mut |_| {})
    };
    // The dissertation's strategy: the step out of reach ends the run before it moves.
    let one = run(Strategy::Dissertation);
    assert!(
        matches!(&one.failure, Some(ExecFailure::Unreachable { step, .. }) if step == "far"),
        "{:?}",
        one.failure
    );
    let names: Vec<&str> = one.steps.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["approach", "touch", "explore"]);
    // Recovering: the recovery's pose instead, then the main sequence from `back`, with the
    // estimate as it was.
    let ex = run(Strategy::Recovering);
    assert!(ex.failure.is_none(), "{:?}", ex.failure);
    let names: Vec<&str> = ex.steps.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        ["approach", "touch", "explore", "near_place", "back"]
    );
    assert_eq!(ex.recoveries.len(), 1);
    let r = &ex.recoveries[0];
    assert_eq!((r.step.as_str(), r.recovery.as_str()), ("far", "near"));
    assert!(
        matches!(r.cause, ExecFailure::Unreachable { .. }),
        "{}",
        r.cause
    );
    assert!(r.superseded.is_empty());
    assert_eq!(ex.updates.len(), 2);
    assert_eq!(ex.x_wb_final, ex.updates[1].x_wb);
}
