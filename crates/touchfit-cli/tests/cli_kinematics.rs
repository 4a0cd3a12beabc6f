//! End-to-end tests of `touchfit fk` and `touchfit ik`: the built binary, its JSON checked
//! against the library, and its errors (one line, non-zero exit, no panic).

use std::process::{Command, Output};
use touchfit::{
    kinematics::fk,
    math::{pose_to_row_major, Joints},
    model::ArmModel,
};

fn touchfit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_touchfit"))
        .args(args)
        .output()
        .expect("the touchfit binary runs")
}

fn json_ok(args: &[&str]) -> serde_json::Value {
    let out = touchfit(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

/// Fails with a one-line message on stderr containing `needle`, without a panic.
fn fails_with(args: &[&str], needle: &str) {
    let out = touchfit(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(err.contains(needle), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

fn vec_of(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

const Q: [f64; 7] = [0.1, 0.5, -0.2, 1.5, 0.3, 0.5, 0.0];

fn pose_arg(q: &Joints) -> String {
    pose_to_row_major(&fk(&ArmModel::wam(), q))
        .iter()
        .map(|v| format!("{v:e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn joints_arg(q: &[f64]) -> String {
    q.iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

#[test]
fn fk_json_matches_the_library() {
    let v = json_ok(&["fk", "--joints", &joints_arg(&Q), "--json"]);
    let x = fk(&ArmModel::wam(), &Joints::from(Q));
    let m = x.to_homogeneous();
    let rows = v["pose"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    for (r, row) in rows.iter().enumerate() {
        let row = vec_of(row);
        for c in 0..4 {
            assert!((row[c] - m[(r, c)]).abs() < 1e-12);
        }
    }
    let w = touchfit::kinematics::manipulability(&ArmModel::wam(), &Joints::from(Q));
    assert!((v["manipulability"].as_f64().unwrap() - w).abs() < 1e-12);
    // The zero configuration: tool plate straight up at l1 + l2 + l3 = 0.91 m.
    let v = json_ok(&["fk", "--joints", "0,0,0,0,0,0,0", "--json"]);
    assert!((vec_of(&v["pose"][2])[3] - 0.91).abs() < 1e-12);
}

#[test]
fn fk_errors_are_one_line() {
    fails_with(&["fk", "--joints", "1,2,3"], "expected 7 numbers");
    fails_with(&["fk", "--joints", "1,2,x,4,5,6,7"], "entry 3");
    fails_with(&["fk"], "--joints");
}

#[test]
fn ik_with_theta3_lists_branches_that_reproduce_the_pose() {
    let q = Joints::from(Q);
    let pose = pose_arg(&q);
    let v = json_ok(&["ik", "--pose", &pose, "--theta3", "-0.2", "--json"]);
    let sols = v["solutions"].as_array().unwrap();
    assert!(!sols.is_empty());
    let m = ArmModel::wam();
    let x = fk(&m, &q);
    let mut found = false;
    for s in sols {
        let s = Joints::from_row_slice(&vec_of(s));
        assert!((s[2] + 0.2).abs() < 1e-12);
        let xs = fk(&m, &s);
        assert!((xs.translation.vector - x.translation.vector).norm() < 1e-9);
        assert!(xs.rotation.angle_to(&x.rotation) < 1e-9);
        found |= touchfit::math::manhattan(&s, &q) < 1e-6;
    }
    assert!(found, "q is not among the branches");
}

#[test]
fn ik_search_returns_the_closest_solution_for_each_method() {
    let q = Joints::from(Q);
    let pose = pose_arg(&q);
    let reference = joints_arg(&Q);
    let mut exhaustive = f64::NAN;
    for method in [
        "exhaustive",
        "local",
        "refined",
        "local-fig6",
        "refined-fig8",
    ] {
        let v = json_ok(&[
            "ik",
            "--pose",
            &pose,
            "--reference",
            &reference,
            "--search",
            method,
            "--json",
        ]);
        let joints = Joints::from_row_slice(&vec_of(&v["joints"]));
        let d = v["manhattan"].as_f64().unwrap();
        assert!((touchfit::math::manhattan(&joints, &q) - d).abs() < 1e-12);
        assert!((v["theta3"].as_f64().unwrap() - joints[2]).abs() < 1e-15);
        let n = v["evaluations"].as_u64().unwrap();
        if method == "exhaustive" {
            assert_eq!(n, 561);
            exhaustive = d;
        } else {
            assert!(n < 561 / 20, "{method}: {n} evaluations");
            assert!(d <= exhaustive + 1e-12, "{method}: {d} > {exhaustive}");
        }
    }
    // Without --reference and --search: exhaustive from home.
    let v = json_ok(&["ik", "--pose", &pose, "--json"]);
    let joints = Joints::from_row_slice(&vec_of(&v["joints"]));
    let home = ArmModel::wam().home;
    assert!(
        (touchfit::math::manhattan(&joints, &home) - v["manhattan"].as_f64().unwrap()).abs()
            < 1e-12
    );
    assert_eq!(v["evaluations"].as_u64().unwrap(), 561);
}

#[test]
fn ik_errors_are_one_line() {
    let pose = pose_arg(&Joints::from(Q));
    let far = "1 0 0 2 0 1 0 0 0 0 1 0 0 0 0 1";
    fails_with(&["ik", "--pose", far], "no IK solution");
    fails_with(
        &["ik", "--pose", far, "--search", "local"],
        "no IK solution",
    );
    fails_with(&["ik", "--pose", far, "--theta3", "0"], "no IK solution");
    fails_with(&["ik", "--pose", "1 0 0"], "expected 16 numbers");
    fails_with(
        &["ik", "--pose", "2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1"],
        "not a rotation",
    );
    fails_with(
        &["ik", "--pose", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 1 1"],
        "bottom row",
    );
    fails_with(
        &["ik", "--pose", &pose, "--theta3", "9"],
        "outside joint 3's range",
    );
    fails_with(&["ik", "--pose", &pose, "--theta3", "abc"], "--theta3");
    fails_with(
        &["ik", "--pose", &pose, "--reference", "1,2"],
        "--reference",
    );
    fails_with(&["ik", "--pose", &pose, "--search", "foo"], "invalid value");
    fails_with(&["ik", "--pose", &pose, "--step", "0"], "--step");
    fails_with(&["ik"], "--pose");
}

#[test]
fn demo_runs_and_the_fast_searches_are_never_farther() {
    let out = touchfit(&["kinematics-demo", "--reps", "1"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    for method in [
        "exhaustive",
        "local-fig6",
        "refined-fig8",
        "local",
        "refined",
    ] {
        let row = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(method))
            .unwrap_or_else(|| panic!("no row for {method} in\n{text}"));
        let cols: Vec<&str> = row.split_whitespace().collect();
        // Evaluations over the 80 knots: 561 each for exhaustive, far fewer for the others.
        // The refined search also scans theta3 densely within 0.05 rad of the wrist
        // singularity, which this path follows for most of its length (about 110 a knot).
        let evals: usize = cols[1].parse().unwrap();
        if method == "exhaustive" {
            assert_eq!(evals, 80 * 561);
        } else if method == "refined" {
            assert!(evals * 4 <= 80 * 561, "{row}");
        } else {
            assert!(evals * 20 <= 80 * 561, "{row}");
        }
        // The fast searches are never farther than exhaustive search from the same reference.
        if method == "local" || method == "refined" {
            assert!(row.contains(" 0/80"), "{row}");
        }
    }
}
