//! End-to-end tests of `touchfit model export-urdf` and `touchfit model check`, and of a
//! URDF given to `--model`: the built binary, its files read back with the library.

use std::path::PathBuf;
use std::process::{Command, Output};
use touchfit::kinematics::{fk, link_frames};
use touchfit::math::Joints;
use touchfit::model::ArmModel;

fn touchfit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_touchfit"))
        .args(args)
        .output()
        .expect("the touchfit binary runs")
}

fn ok(args: &[&str]) -> Output {
    let out = touchfit(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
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

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("touchfit-model-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The hand-written 7-DOF test arm of the library's URDF tests (not the WAM).
fn test_arm_path() -> String {
    format!(
        "{}/../touchfit/tests/data/arm7_test.urdf",
        env!("CARGO_MANIFEST_DIR")
    )
}

#[test]
fn export_urdf_writes_the_wam_that_reads_back() {
    let dir = scratch("export");
    let path = dir.join("wam.urdf");
    ok(&["model", "export-urdf", "--out", path.to_str().unwrap()]);
    let text = std::fs::read_to_string(&path).unwrap();
    // Standard output carries the same document.
    let out = ok(&["model", "export-urdf"]);
    assert_eq!(String::from_utf8(out.stdout).unwrap(), text);
    // The simulator's radii: links 1 and 2 have no shape, link 3's capsule is 5 cm.
    assert!(text.contains("<cylinder radius=\"0.05\""));
    assert!(!text.contains("link1_capsule"));
    let wam = ArmModel::wam();
    let back = ArmModel::from_urdf(&path).unwrap();
    let q = Joints::from([0.4, -1.1, 0.7, 2.0, -2.5, 0.9, -1.3]);
    let (a, b) = (link_frames(&wam, &q), link_frames(&back, &q));
    for (fa, fb) in a.iter().zip(&b) {
        assert!((fa.p - fb.p).norm() < 1e-12 && (fa.r - fb.r).norm() < 1e-12);
    }
    // `check` on it: the analytic IK applies.
    let out = ok(&["model", "check", path.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["analytic_ik"].is_null(), "{v}");
    assert!((v["total_mass"].as_f64().unwrap() - wam.total_mass()).abs() < 1e-12);
    // With velocity limits: one for all joints, or seven.
    let out = ok(&["model", "export-urdf", "--velocity-limit", "1.5"]);
    assert_eq!(
        String::from_utf8(out.stdout)
            .unwrap()
            .matches("velocity=\"1.5\"")
            .count(),
        7
    );
    fails_with(
        &["model", "export-urdf", "--velocity-limit", "1,2"],
        "--velocity-limit",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_urdf_model_works_for_fk_and_the_analytic_ik_refuses_it() {
    let arm = test_arm_path();
    let model = ArmModel::from_urdf(&arm).unwrap();
    // fk --model FILE.urdf: the library's FK of the same file.
    let q = "0.1,0.2,-0.3,0.4,0.5,-0.6,0.7";
    let out = ok(&["fk", "--model", &arm, "--joints", q, "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let x = fk(&model, &Joints::from([0.1, 0.2, -0.3, 0.4, 0.5, -0.6, 0.7]));
    let z = v["pose"][2][3].as_f64().unwrap();
    assert!(
        (z - x.translation.z).abs() < 1e-12,
        "{z} vs {}",
        x.translation.z
    );
    // check says the analytic IK does not apply and why; ik refuses in one line.
    let out = ok(&["model", "check", &arm]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("analytic IK: does not apply"), "{text}");
    assert!(text.contains("joint 2 twist"), "{text}");
    let pose = "1,0,0,0.3, 0,1,0,0, 0,0,1,0.8, 0,0,0,1";
    fails_with(
        &["ik", "--model", &arm, "--pose", pose],
        "the analytic WAM IK does not apply to arm model `arm7_test`",
    );
}

#[test]
fn a_bad_urdf_fails_in_one_line_naming_the_joint() {
    let dir = scratch("bad");
    let text = std::fs::read_to_string(test_arm_path()).unwrap().replace(
        "name=\"j3\" type=\"revolute\"",
        "name=\"j3\" type=\"prismatic\"",
    );
    let path = dir.join("prismatic.urdf");
    std::fs::write(&path, text).unwrap();
    fails_with(
        &["model", "check", path.to_str().unwrap()],
        "joint `j3` is prismatic",
    );
    fails_with(&["model", "check", "/nonexistent/arm.urdf"], "cannot read");
    std::fs::remove_dir_all(&dir).unwrap();
}
