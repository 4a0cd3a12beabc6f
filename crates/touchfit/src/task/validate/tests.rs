//! Tests of task validation.

use super::*;
use crate::task::Reported;

const CRADLE: &str = include_str!("../../../../../tasks/cradle.toml");

fn load_all(text: &str) -> Result<LoadedTask, TaskError> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks");
    LoadedTask::from_toml_str(text, "cradle.toml", &dir)
}

fn load(text: &str) -> Result<Task, TaskError> {
    load_all(text).map(|l| l.task)
}

#[test]
fn cradle_task_loads() {
    let loaded = load_all(CRADLE).unwrap();
    assert!(loaded.truth.is_some());
    let t = loaded.task;
    assert_eq!(t.name, "cradle");
    assert!(t.steps.len() >= 6);
    assert!(t.feature_b("side_face").is_some());
    // Eq. 65: B at (0.4, 0, -0.01), B's y axis is the table normal.
    let y_b = t.x_wb_nominal.rotation * Vector3::y();
    assert!((y_b - Vector3::z()).norm() < 1e-12);
    assert!((t.x_wb_nominal.translation.vector - Vector3::new(0.4, 0.0, -0.01)).norm() < 1e-12);
}

#[test]
fn errors_name_the_place() {
    let e = load(&CRADLE.replacen("feature_b = \"side_face\"", "feature_b = \"side_fase\"", 1))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("steps[") && e.contains("feature_b") && e.contains("side_fase"),
        "{e}"
    );
    let e = load(&CRADLE.replacen("max_linear_speed = ", "max_linear_speed = -", 1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("motion.max_linear_speed"), "{e}");
    let e = load(&CRADLE.replacen("kind = \"guarded\"", "kind = \"guardd\"", 1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("guardd"), "{e}");
    let e = load(&CRADLE.replacen("[truth]", "[truth]\nbogus = 1", 1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("bogus"), "{e}");
    let e = load(
        &CRADLE
            .replacen("start_joints = [", "start_joints = [9.0, ", 1)
            .replacen(", -0.712]\n", "]\n", 1),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("arm.start_joints"), "{e}");
    // Issue 18: an eighth joint was dropped silently; every length is exact.
    let e = load(&CRADLE.replacen(", -0.712]\n", ", -0.712, 0.5]\n", 1))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("start_joints") && e.contains("invalid length 8"),
        "{e}"
    );
}

#[test]
fn numbers_in_messages_are_short() {
    assert_eq!(num(1e308), "1e308");
    assert_eq!(num(1e300), "1e300");
    assert_eq!(num(0.03), "0.03");
    assert_eq!(num(1.5e-6), "1.500000e-6");
    assert_eq!(num(f64::NAN), "NaN");
}

#[test]
fn scenarios_and_step_stop_thresholds_load_and_are_checked() {
    let loaded = load_all(CRADLE).unwrap();
    let (t, truth) = (&loaded.task, loaded.truth.as_ref().unwrap());
    let sc = &truth.scenarios;
    let names: Vec<&str> = sc.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["small", "large", "opposite"]);
    // Eq. 71's matrix, as the task's default truth.
    assert!((sc[1].x_wb.translation.vector - truth.x_wb.translation.vector).norm() < 1e-12);
    assert_eq!(
        sc[0].reported,
        Some(Reported {
            nominal: true,
            estimation: true
        })
    );
    let put_down = t.steps.iter().find(|s| s.name == "put_down").unwrap();
    assert_eq!(put_down.stop_error, Some(0.005));
    assert_eq!(put_down.stop_force, None);
    // A repeated scenario name, a bad threshold: the error names the place.
    let e = load(&CRADLE.replacen("name = \"large\"", "name = \"small\"", 1))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("truth.scenarios[1]") && e.contains("small"),
        "{e}"
    );
    let e = load(&CRADLE.replacen("stop_error = 0.005", "stop_error = -0.005", 1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("stop_error") && e.contains("steps["), "{e}");
    let e = load(&CRADLE.replacen(
        "speed_scale = 0.5\n",
        "speed_scale = 0.5\nstop_force = nan\n",
        1,
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("stop_force"), "{e}");
}

#[test]
fn the_seat_tolerances_default_to_the_issues_and_are_checked() {
    let g = load(CRADLE).unwrap().goal.unwrap();
    assert_eq!(g.seat, crate::task::SeatTolerances::default());
    assert!((g.seat.axis - 1f64.to_radians()).abs() < 1e-15);
    assert_eq!((g.seat.height, g.seat.depth), (0.0015, 0.003));
    let set = CRADLE.replacen(
        "axis_tolerance_deg = 2.0",
        "axis_tolerance_deg = 2.0\nseat_axis_tolerance_deg = 0.5\nseat_height_tolerance = 0.002\nseat_depth_tolerance = 0.004",
        1,
    );
    let g = load(&set).unwrap().goal.unwrap();
    assert!((g.seat.axis - 0.5f64.to_radians()).abs() < 1e-15);
    assert_eq!((g.seat.height, g.seat.depth), (0.002, 0.004));
    for (key, value) in [
        ("seat_axis_tolerance_deg", "0.0"),
        ("seat_axis_tolerance_deg", "181.0"),
        ("seat_height_tolerance", "-0.001"),
        ("seat_depth_tolerance", "2.0"),
        ("seat_depth_tolerance", "nan"),
    ] {
        let text = CRADLE.replacen(
            "axis_tolerance_deg = 2.0",
            &format!("axis_tolerance_deg = 2.0\n{key} = {value}"),
            1,
        );
        let e = load(&text).unwrap_err().to_string();
        assert!(e.contains(&format!("goal.{key}")), "{key} = {value}: {e}");
    }
    let e = load(&CRADLE.replacen(
        "axis_tolerance_deg = 2.0",
        "axis_tolerance_deg = 2.0\nseat_lateral_tolerance = 0.001",
        1,
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("seat_lateral_tolerance"), "{e}");
}

#[test]
fn the_keepout_defaults_to_the_wams_outline_three_centimetres_above_the_table() {
    let t = load(CRADLE).unwrap();
    assert_eq!(t.keepout.outline, crate::kinematics::LinkOutline::wam());
    assert_eq!(t.keepout.table_z, t.table.height);
    assert!((t.keepout.margin - 0.03).abs() < 1e-15);
    let arm =
        "[arm]\ntable_clearance = 0.05\nlink_radii = [0.0, 0.0, 0.06, 0.06, 0.05, 0.05, 0.05]";
    let t = load(&CRADLE.replacen("[arm]", arm, 1)).unwrap();
    assert!((t.keepout.margin - 0.05).abs() < 1e-15);
    assert_eq!(t.keepout.outline.radius[2], 0.06);
    for (key, v) in [
        ("table_clearance", "-0.01"),
        ("table_clearance", "nan"),
        ("table_clearance", "2.0"),
        ("link_radii", "[0.0, 0.0, -0.06, 0.06, 0.05, 0.05, 0.05]"),
        ("link_radii", "[0.0, 0.0, 0.06, 0.06, 0.05, 0.05]"),
    ] {
        let e = load(&CRADLE.replacen("[arm]", &format!("[arm]\n{key} = {v}"), 1))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!("arm.{key}")) || e.contains(key),
            "{key} = {v}: {e}"
        );
    }
}

#[test]
fn arm_contact_is_a_failure_unless_the_goal_allows_it() {
    let g = load(CRADLE).unwrap().goal.unwrap();
    assert!(!g.allow_arm_contact);
    let t = load(&CRADLE.replacen("[goal]", "[goal]\nallow_arm_contact = true", 1)).unwrap();
    assert!(t.goal.unwrap().allow_arm_contact);
    let e = load(&CRADLE.replacen("[goal]", "[goal]\nallow_arm_contact = 1", 1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("allow_arm_contact"), "{e}");
}

#[test]
fn the_task_file_names_its_plant() {
    use crate::task::PlantChoice;
    let truth = |text: &str| load_all(text).map(|l| l.truth.unwrap());
    assert_eq!(
        truth(CRADLE).unwrap().plant,
        Some(PlantChoice::Named("realistic".into()))
    );
    let without = CRADLE.replacen("plant = \"realistic\"\n", "", 1);
    assert_eq!(truth(&without).unwrap().plant, None);
    let ideal = CRADLE.replacen("plant = \"realistic\"", "plant = \"ideal\"", 1);
    assert_eq!(
        truth(&ideal).unwrap().plant,
        Some(PlantChoice::Named("ideal".into()))
    );
    // A file, relative to the task file's folder.
    let dir = std::env::temp_dir().join(format!("touchfit-plant-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("my_plant.toml"), "name = \"mine\"\n").unwrap();
    let file = CRADLE.replacen("plant = \"realistic\"", "plant = \"my_plant.toml\"", 1);
    let got = LoadedTask::from_toml_str(&file, "cradle.toml", &dir)
        .unwrap()
        .truth
        .unwrap()
        .plant;
    assert_eq!(got, Some(PlantChoice::File(dir.join("my_plant.toml"))));
    let _ = std::fs::remove_dir_all(&dir);
    for bad in ["\"realistc\"", "\"\"", "3"] {
        let text = CRADLE.replacen("plant = \"realistic\"", &format!("plant = {bad}"), 1);
        let e = truth(&text).unwrap_err().to_string();
        assert!(
            e.contains("truth.plant") || e.contains("plant"),
            "{bad}: {e}"
        );
    }
}

#[test]
fn the_validation_section_is_checked_and_defaults_what_it_leaves_out() {
    use crate::task::Validation;
    // The cradle states the defaults explicitly; without the section they are the same.
    let start = CRADLE.find("[validation]").unwrap();
    let end = CRADLE[start..].find("[[steps]]").unwrap() + start;
    let without = format!("{}{}", &CRADLE[..start], &CRADLE[end..]);
    assert_eq!(load(&without).unwrap().validation, Validation::default());
    assert_eq!(load(CRADLE).unwrap().validation, Validation::default());
    let t = load(&CRADLE.replacen("max_sigma_deg = 1.0", "max_sigma_deg = 2.0", 1)).unwrap();
    assert!((t.validation.max_sigma_rad - 2f64.to_radians()).abs() < 1e-15);
    for (from, to, field) in [
        (
            "max_rms_m = 0.001",
            "max_rms_m = -0.001",
            "validation.max_rms_m",
        ),
        (
            "max_sigma_m = 0.004",
            "max_sigma_m = nan",
            "validation.max_sigma_m",
        ),
        (
            "max_force_angle_deg = 50.0",
            "max_force_angle_deg = 181.0",
            "validation.max_force_angle_deg",
        ),
        (
            "min_stop_force_n = 1.0",
            "min_stop_force_n = 1e9",
            "validation.min_stop_force_n",
        ),
    ] {
        let e = load(&CRADLE.replacen(from, to, 1)).unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
    let e = load(&CRADLE.replacen("[validation]", "[validation]\nmax_sigma = 1", 1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("max_sigma"), "{e}");
}

#[test]
fn recoveries_load_and_every_reference_to_one_is_checked() {
    let t = load(CRADLE).unwrap();
    let r = t
        .recovery("far_side")
        .expect("the cradle names its recovery");
    assert_eq!(r.resume, "over_slot");
    assert!(r.steps.iter().any(|s| s.name == "explore_far"));
    assert_eq!(
        t.step_named("explore_far"),
        r.steps.iter().find(|s| s.name == "explore_far")
    );
    assert_eq!(
        t.step_named("explore_side").unwrap().on_reject.recovery(),
        Some("far_side")
    );
    // The recovery's prior stands on the table, turned about its normal.
    let crate::task::RecoveryPrior::Replace(x_wb) = r.prior else {
        panic!("far_side gives a new prior: {:?}", r.prior)
    };
    assert!((x_wb.rotation * Vector3::y() - Vector3::z()).norm() < 1e-9);
    let cases = [
        (
            CRADLE.replacen("on_reject = \"far_side\"", "on_reject = \"far_sid\"", 1),
            "steps[1].on_reject",
            "unknown recovery `far_sid`",
        ),
        (
            CRADLE.replacen("resume = \"over_slot\"", "resume = \"over_slit\"", 1),
            "recovery[0].resume",
            "not a step of the main sequence",
        ),
        (
            CRADLE.replacen("resume = \"over_slot\"", "resume = \"touch_side\"", 1),
            "recovery[0].resume",
            "does not come after",
        ),
        (
            CRADLE.replace("on_reject = \"far_side\"\n", ""),
            "recovery[0].name",
            "would never run",
        ),
        (
            CRADLE.replacen("name = \"retreat\"", "name = \"align\"", 1),
            "recovery[0].steps[0].name",
            "used twice",
        ),
        (
            CRADLE.replacen(
                "name = \"retreat\"\nkind = \"lift\"",
                "name = \"retreat\"\nkind = \"lift\"\non_reject = \"far_side\"",
                1,
            ),
            "recovery[0].steps[0]",
            "",
        ),
        (
            CRADLE.replacen("feature_b = \"far_face\"", "feature_b = \"far_fase\"", 1),
            "recovery[0].steps[4].feature_b",
            "far_fase",
        ),
        (
            CRADLE.replacen("min_lean_deg = 0.0", "min_lean_deg = 95.0", 1),
            "validation.min_lean_deg",
            "95",
        ),
    ];
    for (text, field, message) in cases {
        let e = load(&text).unwrap_err().to_string();
        assert!(e.contains(field) && e.contains(message), "{field}: {e}");
    }
}

#[test]
fn a_jam_recovery_loads_and_every_reference_to_one_is_checked() {
    use crate::task::RecoveryPrior;
    let t = load(CRADLE).unwrap();
    let put_down = t.step_named("put_down").unwrap();
    assert_eq!(put_down.on_jam.as_deref(), Some("back_along_groove"));
    let r = t
        .recovery("back_along_groove")
        .expect("the cradle's jam recovery");
    // It shifts the estimate in force 3 cm along the groove, towards its open end, keeps the
    // updates so far, and puts A down again from over_slot, a step before the jam's.
    let RecoveryPrior::Shift(shift) = r.prior else {
        panic!("{:?}", r.prior)
    };
    assert!(!r.prior.replaces());
    assert!((shift.translation.vector - Vector3::new(0.0, 0.0, -0.03)).norm() < 1e-12);
    assert!(shift.rotation.angle() < 1e-12);
    let x = t.x_wb_nominal;
    let moved = r.prior.apply(&x).translation.vector - x.translation.vector;
    assert!((moved - x.rotation * Vector3::new(0.0, 0.0, -0.03)).norm() < 1e-12);
    assert_eq!(r.resume, "over_slot");
    assert_eq!(r.jam_min_short_m, 0.03);
    assert_eq!(t.recovery("far_side").unwrap().jam_min_short_m, 0.0);
    let jam = "on_jam = \"back_along_groove\"\n";
    assert!(CRADLE.contains(jam));
    let shift_line = "shift = { translation = [0.0, 0.0, -0.03], rotation = [0.0, 0.0, 0.0] }";
    assert!(CRADLE.contains(shift_line));
    let cases = [
        (
            // Only a step the monitor judges for jams can name one.
            CRADLE.replacen(
                "name = \"over_slot\"\nkind = \"place\"",
                "name = \"over_slot\"\nkind = \"place\"\non_jam = \"back_along_groove\"",
                1,
            ),
            "steps[6].on_jam",
            "cannot jam",
        ),
        (
            CRADLE.replacen(jam, "on_jam = \"back_along\"\n", 1),
            "steps[7].on_jam",
            "unknown recovery `back_along`",
        ),
        (
            CRADLE.replacen(jam, "", 1),
            "recovery[1].name",
            "would never run",
        ),
        (
            CRADLE.replacen(
                shift_line,
                &format!("{shift_line}\nx_wb = {{ translation = [0.4, 0.0, -0.01] }}"),
                1,
            ),
            "recovery[1].shift",
            "not both",
        ),
        (
            // A shift along B's y lifts B off the table.
            CRADLE.replacen(
                shift_line,
                "shift = { translation = [0.0, 0.02, 0.0], rotation = [0.0, 0.0, 0.0] }",
                1,
            ),
            "recovery[1].shift",
            "",
        ),
        (
            CRADLE.replacen("jam_min_short_m = 0.03", "jam_min_short_m = -0.03", 1),
            "recovery[1].jam_min_short_m",
            "",
        ),
        (
            // A recovery no jam starts has no use for a jam's height.
            CRADLE.replacen(
                "resume = \"over_slot\"",
                "resume = \"over_slot\"\njam_min_short_m = 0.03",
                1,
            ),
            "recovery[0].jam_min_short_m",
            "no jam starts it",
        ),
        (
            // A recovery's steps and the retry's start none.
            CRADLE.replacen(
                "name = \"lift_off\"\nkind = \"lift\"\ndirection = [0.0, 1.0, 0.0]",
                "name = \"lift_off\"\nkind = \"insert\"\ndirection = [0.0, -1.0, 0.0]\nfeature_a = \"bottom_edge\"\n\
                 feature_b = \"slot_floor\"\novershoot = 0.01\non_jam = \"back_along_groove\"",
                1,
            ),
            "recovery[1].steps[0].on_jam",
            "cannot start another recovery",
        ),
        (
            CRADLE.replacen(
                "name = \"withdraw\"\nkind = \"lift\"\ndirection = [0.0, 0.0, -1.0]",
                "name = \"withdraw\"\nkind = \"insert\"\ndirection = [0.0, -1.0, 0.0]\nfeature_a = \"bottom_edge\"\n\
                 feature_b = \"slot_floor\"\novershoot = 0.01\non_jam = \"back_along_groove\"",
                1,
            ),
            "retry.steps[0].on_jam",
            "cannot start a recovery",
        ),
    ];
    for (text, field, message) in cases {
        let e = load(&text).unwrap_err().to_string();
        assert!(e.contains(field) && e.contains(message), "{field}: {e}");
    }
    // Without `x_wb` or `shift` a recovery keeps the estimate in force.
    let kept = load(&CRADLE.replacen(shift_line, "", 1)).unwrap();
    let r = kept.recovery("back_along_groove").unwrap();
    assert_eq!(r.prior, RecoveryPrior::Keep);
    assert_eq!(r.prior.apply(&x), x);
    // A jam's recovery may resume at the jamming step itself or after it.
    for resume in ["put_down", "slide_in"] {
        let at = "jam_min_short_m = 0.03\nresume = \"over_slot\"";
        assert!(CRADLE.contains(at));
        let text = CRADLE.replacen(
            at,
            &format!("jam_min_short_m = 0.03\nresume = \"{resume}\""),
            1,
        );
        let t = load(&text).unwrap();
        assert_eq!(t.recovery("back_along_groove").unwrap().resume, resume);
    }
}

#[test]
fn a_recovery_for_a_pose_out_of_reach_loads_and_every_reference_to_one_is_checked() {
    use crate::task::RecoveryPrior;
    let t = load(CRADLE).unwrap();
    assert_eq!(
        t.step_named("over_slot").unwrap().on_unreachable.as_deref(),
        Some("nearer_wall")
    );
    let r = t
        .recovery("nearer_wall")
        .expect("the cradle's reach recovery");
    assert_eq!(r.prior, RecoveryPrior::Keep);
    assert_eq!(r.resume, "put_down");
    assert_eq!(r.steps[0].name, "over_slot_near");
    let named = "on_unreachable = \"nearer_wall\"\n";
    assert!(CRADLE.contains(named));
    let cases = [
        (
            CRADLE.replacen(named, "on_unreachable = \"nearer\"\n", 1),
            "steps[6].on_unreachable",
            "unknown recovery `nearer`",
        ),
        (
            CRADLE.replacen(named, "", 1),
            "recovery[2].name",
            "would never run",
        ),
        (
            CRADLE.replacen(
                "name = \"over_slot_near\"\nkind = \"place\"",
                "name = \"over_slot_near\"\nkind = \"place\"\non_unreachable = \"nearer_wall\"",
                1,
            ),
            "recovery[2].steps[0].on_unreachable",
            "cannot start another recovery",
        ),
        (
            CRADLE.replacen(
                "name = \"withdraw\"\nkind = \"lift\"",
                "name = \"withdraw\"\nkind = \"lift\"\non_unreachable = \"nearer_wall\"",
                1,
            ),
            "retry.steps[0].on_unreachable",
            "cannot start a recovery",
        ),
    ];
    for (text, field, message) in cases {
        let e = load(&text).unwrap_err().to_string();
        assert!(e.contains(field) && e.contains(message), "{field}: {e}");
    }
}

#[test]
fn on_reject_continue_sets_an_estimate_aside_and_is_reserved() {
    use crate::task::OnReject;
    let t = load(CRADLE).unwrap();
    assert_eq!(
        t.step_named("put_down").unwrap().on_reject,
        OnReject::Continue
    );
    assert_eq!(t.step_named("slide_in").unwrap().on_reject, OnReject::Retry);
    assert_eq!(t.step_named("approach").unwrap().on_reject, OnReject::End);
    assert_eq!(
        t.step_named("explore_side").unwrap().on_reject,
        OnReject::Recover("far_side".into())
    );
    let cases = [
        (
            // A step that estimates nothing has nothing to set aside.
            CRADLE.replacen(
                "name = \"over_slot\"\nkind = \"place\"",
                "name = \"over_slot\"\nkind = \"place\"\non_reject = \"continue\"",
                1,
            ),
            "steps[6].on_reject",
            "estimates nothing",
        ),
        (
            // Nor in a recovery.
            CRADLE.replacen(
                "name = \"retreat\"\nkind = \"lift\"",
                "name = \"retreat\"\nkind = \"lift\"\non_reject = \"continue\"",
                1,
            ),
            "recovery[0].steps[0].on_reject",
            "estimates nothing",
        ),
        (
            // `continue` is not a recovery's name.
            CRADLE
                .replacen("name = \"far_side\"", "name = \"continue\"", 1)
                .replace("on_reject = \"far_side\"", "on_reject = \"continue\""),
            "recovery[0].name",
            "reserved",
        ),
        (
            // Nor is `retry`.
            CRADLE
                .replacen("name = \"far_side\"", "name = \"retry\"", 1)
                .replace("on_reject = \"far_side\"", "on_reject = \"retry\""),
            "recovery[0].name",
            "reserved",
        ),
    ];
    for (text, field, message) in cases {
        let e = load(&text).unwrap_err().to_string();
        assert!(e.contains(field) && e.contains(message), "{field}: {e}");
    }
}

#[test]
fn a_retry_is_checked_when_the_task_is_loaded() {
    // The cradle's own retry, then the task without it and with others.
    let t = load(CRADLE).unwrap();
    let own = t.retry.as_ref().expect("the cradle retries");
    assert_eq!((own.max_attempts, own.resume.as_str()), (3, "slide_in"));
    assert_eq!(own.steps[0].name, "withdraw");
    let retry_on_reject = "on_reject = \"retry\"\n";
    assert!(CRADLE.contains(retry_on_reject));
    let with_retry_on_reject = &CRADLE[..CRADLE.find("\n[retry]").expect("a [retry] table")];
    // A step that retries on a rejection needs a retry.
    let e = load(with_retry_on_reject).unwrap_err().to_string();
    assert!(
        e.contains("steps[8].on_reject") && e.contains("no [retry] table"),
        "{e}"
    );
    let without = with_retry_on_reject.replacen(retry_on_reject, "", 1);
    let without = without.as_str();
    assert_eq!(load(without).unwrap().retry, None);
    let retry = |max: &str, resume: &str, name: &str, extra: &str| {
        format!(
            "{without}\n[retry]\nmax_attempts = {max}\nresume = \"{resume}\"\n\n[[retry.steps]]\nname = \"{name}\"\nkind = \"lift\"\ndirection = [0.0, 0.0, -1.0]\nlength = 0.03\n{extra}"
        )
    };
    let t = load(&retry("3", "put_down", "back_away", "")).unwrap();
    let r = t.retry.as_ref().expect("a retry");
    assert_eq!((r.max_attempts, r.resume.as_str()), (3, "put_down"));
    assert_eq!(t.step_named("back_away"), r.steps.first());
    let cases = [
        (
            retry("0", "slide_in", "withdraw", ""),
            "retry.max_attempts",
            "at least 1",
        ),
        (
            retry("2", "slide_out", "withdraw", ""),
            "retry.resume",
            "not a step of the main sequence",
        ),
        (
            retry("2", "slide_in", "rise", ""),
            "retry.steps[0].name",
            "used twice",
        ),
        (
            retry("2", "slide_in", "withdraw", "on_reject = \"far_side\"\n"),
            "retry.steps[0].on_reject",
            "estimates nothing",
        ),

        (
            // A step that retries on a rejection comes after the retry's resume.
            format!(
                "{}\n[retry]\nmax_attempts = 2\nresume = \"slide_in\"\n",
                without.replacen(
                    "name = \"put_down\"\nkind = \"insert\"",
                    "name = \"put_down\"\nkind = \"insert\"\non_reject = \"retry\"",
                    1
                )
                .replacen("on_reject = \"continue\"\n", "", 1)
            ),
            "steps[7].on_reject",
            "comes before the retry's `resume`",
        ),
        (
            // A recovery's steps do not retry.
            CRADLE.replacen(
                "estimate = { estimator = \"plane-yaw\" }\n\n[[recovery.steps]]\nname = \"back_off_far\"",
                "estimate = { estimator = \"plane-yaw\" }\non_reject = \"retry\"\n\n[[recovery.steps]]\nname = \"back_off_far\"",
                1,
            ),
            "recovery[0].steps[5].on_reject",
            "cannot start a retry",
        ),
    ];
    for (text, field, message) in cases {
        let e = load(&text).unwrap_err().to_string();
        assert!(e.contains(field) && e.contains(message), "{field}: {e}");
    }
}

#[test]
fn a_lift_takes_a_target_or_a_direction_and_length() {
    let t = load(CRADLE).unwrap();
    let rise = t.step_named("rise").unwrap();
    assert_eq!(rise.target, None);
    assert_eq!(rise.direction, Some(Vector3::y()));
    assert_eq!(rise.length, Some(0.145));
    let both = CRADLE.replacen(
        "name = \"rise\"\nkind = \"lift\"",
        "name = \"rise\"\nkind = \"lift\"\ntarget = { translation = [0.0, 0.1, 0.0], rotation = [0.0, 0.0, 0.0] }",
        1,
    );
    let e = load(&both).unwrap_err().to_string();
    assert!(e.contains("not both"), "{e}");
    let neither = CRADLE.replacen("direction = [0.0, 1.0, 0.0]\nlength = 0.145\n", "", 1);
    let e = load(&neither).unwrap_err().to_string();
    assert!(
        e.contains("recovery[0].steps[1]") && e.contains("direction"),
        "{e}"
    );
}

#[test]
fn the_monitor_section_is_checked_and_defaults_what_it_leaves_out() {
    use crate::task::Monitor;
    // The cradle sets the jam only; the rest are the defaults, and without the section all
    // four are.
    let t = load(CRADLE).unwrap();
    assert_eq!(
        t.monitor,
        Monitor {
            jam_m: 0.02,
            ..Monitor::default()
        }
    );
    let without = CRADLE.replacen("[monitor]\njam_m = 0.02\n", "", 1);
    assert_eq!(load(&without).unwrap().monitor, Monitor::default());
    // The stall check's fraction may be 0 (off), and both of its settings are read.
    let off = CRADLE.replacen(
        "jam_m = 0.02",
        "jam_m = 0.02\nstall_travel_fraction = 0.0\nstall_window_s = 0.5",
        1,
    );
    let m = load(&off).unwrap().monitor;
    assert_eq!((m.stall_travel_fraction, m.stall_window_s), (0.0, 0.5));
    for (to, field) in [
        ("max_joint_speed = 0.0", "monitor.max_joint_speed"),
        (
            "contact_drop_fraction = 1.5",
            "monitor.contact_drop_fraction",
        ),
        (
            "contact_drop_travel_m = inf",
            "monitor.contact_drop_travel_m",
        ),
        ("jam_m = -0.01", "monitor.jam_m"),
        ("jam_mm = 20", "jam_mm"),
        ("stall_window_s = 0.0", "monitor.stall_window_s"),
        (
            "stall_travel_fraction = 1.2",
            "monitor.stall_travel_fraction",
        ),
        (
            "stall_travel_fraction = -0.1",
            "monitor.stall_travel_fraction",
        ),
    ] {
        let text = CRADLE.replacen("jam_m = 0.02", to, 1);
        let e = load(&text).unwrap_err().to_string();
        assert!(e.contains(field), "{to}: {e}");
    }
}

#[test]
fn a_board_with_a_hole_is_a_part_of_convex_pieces() {
    use crate::task::ShapeSpec;
    let cradle_shape = CRADLE
        .lines()
        .find(|l| l.starts_with("shape = { kind = \"cradle\""))
        .unwrap();
    // Laid on its side by the cradle's x_wb (B's y is the world's z): its depth reaches down
    // to the table 25 cm below B's origin.
    let board = "shape = { kind = \"board\", width = 0.2, depth = 0.5, thickness = 0.04, \
                 hole_radius = 0.0081, hole_depth = 0.025, chamfer = 0.002, sectors = 16 }";
    let t = load(&CRADLE.replacen(cradle_shape, board, 1)).unwrap();
    assert!(matches!(t.fixed.shape, ShapeSpec::Board(_)));
    assert_eq!(t.fixed.pieces.len(), 17);
    assert!(t
        .fixed
        .pieces
        .iter()
        .all(|p| p.name().starts_with("cradle/")));
    for (from, to, word) in [
        (
            "chamfer = 0.002",
            "chamfer = -0.002",
            "static.shape.chamfer",
        ),
        (
            "hole_radius = 0.0081",
            "hole_radius = 0.0",
            "static.shape.hole_radius",
        ),
        ("sectors = 16", "sectors = 4", "sectors"),
        ("hole_depth = 0.025", "hole_depth = 0.05", "floor"),
        ("sectors = 16", "sectors = 16, holes = 2", "holes"),
    ] {
        let text = CRADLE.replacen(cradle_shape, &board.replacen(from, to, 1), 1);
        let e = load(&text).unwrap_err().to_string();
        assert!(e.contains(word), "{to}: {e}");
    }
}

#[test]
fn a_stop_travel_limit_is_read_for_contact_translation_only() {
    let t = load(CRADLE).unwrap();
    assert_eq!(
        t.step_named("slide_in").unwrap().max_stop_travel,
        Some(0.0015)
    );
    assert_eq!(t.step_named("touch_side").unwrap().max_stop_travel, None);
    let set = "max_stop_travel = 0.0015 }";
    assert!(CRADLE.contains(set));
    let e = load(&CRADLE.replacen(set, "max_stop_travel = -0.001 }", 1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("steps[8].estimate.max_stop_travel"), "{e}");
    let plane = r#"estimate = { estimator = "plane-yaw" }"#;
    assert!(CRADLE.contains(plane));
    let e = load(&CRADLE.replacen(
        plane,
        r#"estimate = { estimator = "plane-yaw", max_stop_travel = 0.001 }"#,
        1,
    ))
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("steps[2].estimate.max_stop_travel")
            && e.contains(
                "only the contact-translation estimator reads a single stop, not plane-yaw"
            ),
        "{e}"
    );
}
