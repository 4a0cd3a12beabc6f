//! End-to-end tests of `touchfit convert` on real files.

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;
use touchfit::{
    kinematics::fk,
    math::{pose_to_row_major, Joints, Pose},
    model::ArmModel,
};

fn exe() -> Command {
    Command::new(env!("CARGO_BIN_EXE_touchfit"))
}

/// A file in the system temp dir, unique per test (name) and process.
fn temp_file(name: &str, contents: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!(
        "touchfit-convert-{}-{name}.json",
        std::process::id()
    ));
    std::fs::write(&p, contents).unwrap();
    p
}

fn run(path: &Path) -> (bool, String, String) {
    let out = exe()
        .arg("convert")
        .arg(path)
        .arg("--json")
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn slide_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/paths/slide_8cm.json")
}

fn joints_of(v: &Value) -> Joints {
    let a: Vec<f64> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    Joints::from_row_slice(&a)
}

#[test]
fn the_8cm_slide_file_converts_whole() {
    let (ok, out, err) = run(&slide_file());
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["valid_from"], 0);
    assert!(v["singularity"].is_null());
    // Eq. 30: 8 cm at 0.02 m/s is 4 s, and the joints are far below 0.5 rad/s (Eq. 31 does
    // not stretch it). The spline keeps the plate under 0.02 m/s between knots too: the end
    // segments (0.25 s each), which start and stop at rest, peak at up to 1.5x their mean,
    // and every segment keeps a 1% margin, so at most 4 * 1.0101 + 2 * 0.25 * 0.52 s.
    let d = v["duration_s"].as_f64().unwrap();
    assert!((4.0..=4.3).contains(&d), "{d}");
    let knots = v["knots"].as_array().unwrap();
    assert_eq!(knots.len(), 17);
    // FK of every joint knot reproduces the file's knot.
    let input: Value =
        serde_json::from_str(&std::fs::read_to_string(slide_file()).unwrap()).unwrap();
    let m = ArmModel::wam();
    let mut t_prev = -1.0;
    for (k, kn) in knots.iter().enumerate() {
        let t = kn["t"].as_f64().unwrap();
        assert!(t > t_prev);
        t_prev = t;
        let x = fk(&m, &joints_of(&kn["joints"]));
        let want: Vec<f64> = input["knots"][k]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert!((x.translation.vector.y - want[7]).abs() < 1e-9);
        assert!((x.translation.vector.x - want[3]).abs() < 1e-9);
    }
    // The human-readable form runs too.
    let out = exe().arg("convert").arg(slide_file()).output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8(out.stdout)
        .unwrap()
        .contains("no singularity"));
}

#[test]
fn a_flip_is_reported_with_its_segment_and_reason() {
    // The tool plate turned about world z past joint 1's limit (see the library's path
    // tests): the shoulder must flip, and the conversion keeps the tail after the flip.
    let m = ArmModel::wam();
    let goal = Joints::from([2.0, 1.0, 0.0, 1.0, 0.0, 0.5, 0.0]);
    let xg = fk(&m, &goal);
    let n = 100;
    let knots: Vec<Vec<f64>> = (0..=n)
        .map(|k| {
            let a = 1.0 * f64::from(n - k) / f64::from(n);
            let r = Pose::rotation(nalgebra::Vector3::z() * a);
            pose_to_row_major(&(r * xg)).to_vec()
        })
        .collect();
    let file = json!({
        "knots": knots, "max_linear_speed": 0.05, "max_angular_speed": 0.3,
        "max_joint_speed": 0.8, "goal_joints": goal.as_slice(),
    });
    let p = temp_file("flip", &file.to_string());
    let (ok, out, err) = run(&p);
    std::fs::remove_file(&p).ok();
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let s = v["valid_from"].as_u64().unwrap() as usize;
    assert!(s > 0 && s < n as usize);
    assert_eq!(v["singularity"]["between"], json!([s - 1, s]));
    assert_eq!(v["singularity"]["reason"], "position");
    assert_eq!(v["knots"].as_array().unwrap().len(), n as usize + 1 - s);
    // The tail ends exactly at the given goal joints.
    let last = v["knots"].as_array().unwrap().last().unwrap();
    assert_eq!(joints_of(&last["joints"]), goal);
}

#[test]
fn bad_files_give_one_line_errors_naming_the_field_or_knot() {
    let good = std::fs::read_to_string(slide_file()).unwrap();
    let v: Value = serde_json::from_str(&good).unwrap();
    let mut bad_knot = v.clone();
    bad_knot["knots"][2] = json!([1, 0, 0]);
    let mut no_speed = v.clone();
    no_speed.as_object_mut().unwrap().remove("max_joint_speed");
    let mut far_goal = v.clone();
    far_goal["goal_joints"] = json!([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mut unreachable = v.clone();
    unreachable["knots"][16][3] = json!(2.0);
    let cases = [
        ("malformed", "{\"knots\": [", "JSON"),
        ("bad-knot", &bad_knot.to_string()[..], "knot 2"),
        ("no-speed", &no_speed.to_string()[..], "max_joint_speed"),
        ("far-goal", &far_goal.to_string()[..], "goal_joints"),
        ("unreachable", &unreachable.to_string()[..], "knot 16"),
    ];
    for (name, text, want) in cases {
        let p = temp_file(name, text);
        let (ok, out, err) = run(&p);
        std::fs::remove_file(&p).ok();
        assert!(!ok, "{name}: should fail, printed {out}");
        assert!(out.is_empty(), "{name}");
        assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
        assert!(err.contains(want), "{name}: {err}");
    }
    let (ok, _, err) = run(Path::new("/nonexistent/path.json"));
    assert!(!ok && err.contains("cannot read"));
}
