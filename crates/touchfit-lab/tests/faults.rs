//! Issue 18, item 5: faults of the simulated world, injected through the task's truth and
//! found by the executor from its sensed data alone. Each run ends on the step where the
//! fault showed, with the fault named, the arm holding (no tick tracks a plan after it) and
//! log.csv complete up to it.

use nalgebra::{Point3, Vector3};
use std::path::{Path, PathBuf};
use touchfit::task::{ExecFailure, Fault, LoadedTask, Task, Truth, WorldFault};
use touchfit_lab::{run, PlantProfile, RunOptions, RunOutcome};

fn cradle() -> (Task, Truth) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let l = LoadedTask::from_file(root.join("tasks/cradle.toml")).unwrap();
    let truth = l.truth.unwrap();
    (l.task, truth)
}

/// The dissertation's first scenario (2.2 cm / 5 deg) under the realistic plant with
/// estimation, the world's faults `faults`, logs in a fresh folder named `name`.
fn go(name: &str, faults: Vec<WorldFault>) -> (RunOutcome, PathBuf) {
    let (task, mut truth) = cradle();
    let small = truth.scenarios.iter().find(|s| s.name == "small").unwrap();
    let x_wb = small.x_wb;
    truth.faults = faults;
    let dir = std::env::temp_dir().join(format!("touchfit-faults-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let o = run(
        &task,
        &truth,
        &RunOptions {
            estimation: true,
            seed: 11,
            x_wb_true: Some(x_wb),
            logs: Some(dir.clone()),
            plant: PlantProfile::realistic(),
            ..RunOptions::default()
        },
    )
    .unwrap();
    (o, dir)
}

/// The fault the run ended on, and its step and time.
fn fault_of(o: &RunOutcome) -> (&str, &Fault, f64) {
    match &o.execution.failure {
        Some(ExecFailure::Fault { step, fault, time }) => (step.as_str(), fault, *time),
        other => panic!("expected a fault, the run ended with {other:?}"),
    }
}

/// log.csv's rows: (time, step).
fn log_rows(dir: &Path) -> Vec<(f64, String)> {
    let mut r = csv::Reader::from_path(dir.join("log.csv")).unwrap();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            (rec[0].parse().unwrap(), rec[1].to_string())
        })
        .collect()
}

/// The log runs without a gap from the start to the fault's tick, and ends there on the
/// faulty step: nothing was lost and nothing tracked a plan after the fault.
fn assert_log_complete(dir: &Path, step: &str, time: f64, period: f64) {
    let rows = log_rows(dir);
    assert!(!rows.is_empty());
    for w in rows.windows(2) {
        // A step's last tick (its stop) and the next step's first share a time.
        let gap = w[1].0 - w[0].0;
        let ok = if w[1].1 == w[0].1 {
            gap > 0.0
        } else {
            gap >= 0.0
        };
        assert!(
            ok && gap < 1.5 * period + 1e-4,
            "log.csv jumps from {} to {}",
            w[0].0,
            w[1].0
        );
    }
    let (t_last, s_last) = rows.last().unwrap();
    assert_eq!(s_last, step, "log.csv ends on another step");
    assert!(
        (t_last - time).abs() < 1.5 * period,
        "log.csv ends at {t_last} s, the fault stopped the move at {time} s"
    );
}

fn period(task: &Task) -> f64 {
    1.0 / task.arm.control.control_rate_hz
}

#[test]
fn an_encoder_jump_stops_the_move_it_happens_in() {
    let (task, _) = cradle();
    let (o, dir) = go(
        "encoder",
        vec![WorldFault::EncoderJump {
            time: 1.0,
            joint: 4,
            offset_rad: 0.05,
        }],
    );
    let (step, fault, time) = fault_of(&o);
    assert_eq!(step, "approach");
    match fault {
        Fault::EncoderJump {
            joint, jump_rad, ..
        } => {
            assert_eq!(*joint, 4);
            assert!((jump_rad - 0.05).abs() < 0.01, "{jump_rad}");
        }
        f => panic!("{f:?}"),
    }
    assert!((time - 1.0).abs() < 0.01, "stopped at {time} s");
    assert!(!o.seated && !o.execution.belief.seated);
    assert_eq!(o.report.failure_kind, Some("encoder-jump"));
    assert_log_complete(&dir, step, time, period(&task));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn b_moving_away_mid_slide_is_contact_lost() {
    let (task, _) = cradle();
    // Where the fault-free run slides along the side face.
    let (clean, dir) = go("clean", Vec::new());
    let _ = std::fs::remove_dir_all(&dir);
    assert!(clean.seated, "{:?}", clean.failure);
    let slide = clean
        .execution
        .steps
        .iter()
        .find(|s| s.name == "explore_side")
        .unwrap();
    let mid = 0.5 * (slide.t_start + slide.t_end);
    // B pushed 3 cm away from A (along its side face's inward normal) halfway along.
    let (o, dir) = go(
        "moved",
        vec![WorldFault::BMoves {
            time: mid,
            displacement: Vector3::new(0.03, 0.0, 0.0),
        }],
    );
    let (step, fault, time) = fault_of(&o);
    assert_eq!(step, "explore_side");
    match fault {
        Fault::ContactLost {
            feature, drop_m, ..
        } => {
            assert_eq!(feature, "side_face");
            assert!(*drop_m > 0.005, "{drop_m}");
        }
        f => panic!("{f:?}"),
    }
    assert!(
        time > mid && time < mid + 0.5,
        "found at {time} s, B moved at {mid} s"
    );
    // No estimate from the slide was used.
    assert!(o.execution.updates.iter().all(|u| u.step != "explore_side"));
    assert_eq!(o.report.failure_kind, Some("contact-lost"));
    assert_log_complete(&dir, step, time, period(&task));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_obstacle_on_a_free_move_stops_it() {
    let (task, _) = cradle();
    // A plate standing on B's top between the side face and the groove, across the path
    // that carries A over the edge to the groove.
    let (o, dir) = go(
        "obstacle",
        vec![WorldFault::Obstacle {
            centre: Point3::new(-0.07, 0.1, 0.0),
            half_extents: Vector3::new(0.005, 0.05, 0.1),
        }],
    );
    let (step, fault, time) = fault_of(&o);
    assert_eq!(step, "over_slot");
    assert!(matches!(fault, Fault::Obstacle { .. }), "{fault:?}");
    assert_eq!(o.report.failure_kind, Some("obstacle"));
    assert_log_complete(&dir, step, time, period(&task));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_insertion_stopped_above_the_groove_floor_is_jammed() {
    let (task, _) = cradle();
    // A block on the groove's floor under the cylinder's body, its top 2.4 cm above it.
    let (o, dir) = go(
        "jam",
        vec![WorldFault::Obstacle {
            centre: Point3::new(0.0, -0.03, -0.08),
            half_extents: Vector3::new(0.01, 0.012, 0.03),
        }],
    );
    let (step, fault, time) = fault_of(&o);
    assert_eq!(step, "put_down");
    match fault {
        Fault::Jammed {
            feature, short_m, ..
        } => {
            assert_eq!(feature, "slot_floor");
            assert!(*short_m > 0.015 && *short_m < 0.035, "{short_m}");
        }
        f => panic!("{f:?}"),
    }
    assert_eq!(o.report.failure_kind, Some("jammed-insertion"));
    assert_log_complete(&dir, step, time, period(&task));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn faults_are_checked_when_the_task_is_loaded() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = std::fs::read_to_string(root.join("tasks/cradle.toml")).unwrap();
    for (fault, field) in [
        ("kind = \"encoder-jump\"\ntime = 1.0\njoint = 8\noffset_rad = 0.1", "truth.faults[0].joint"),
        ("kind = \"encoder-jump\"\ntime = 1.0\njoint = 2\noffset_rad = 0.0", "truth.faults[0].offset_rad"),
        ("kind = \"b-moves\"\ntime = -1.0\ndisplacement = [0.01, 0.0, 0.0]", "truth.faults[0].time"),
        ("kind = \"obstacle\"\ncentre = [0.0, 0.0, 0.0]\nhalf_extents = [0.01, 0.0, 0.01]", "truth.faults[0].half_extents"),
        ("kind = \"obstacle\"\ncentre = [0.0, 0.0, 0.0]\nhalf_extents = [0.01, 0.01, 0.01]\nmass = 1.0", "mass"),
    ] {
        let with = text.replace("\n[goal]", &format!("\n[[truth.faults]]\n{fault}\n\n[goal]"));
        let dir = std::env::temp_dir().join(format!("touchfit-faults-load-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("cradle.toml");
        std::fs::write(&p, with).unwrap();
        let err = LoadedTask::from_file(&p).unwrap_err().to_string();
        assert!(err.contains(field), "{fault}: {err}");
    }
}
