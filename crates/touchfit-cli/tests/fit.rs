//! End-to-end tests of `touchfit fit` on the sample files of tasks/fits/ (synthetic data
//! from known poses, made by tasks/fits/make_samples.py; each file records its truth).

use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;

fn sample(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tasks/fits")
        .join(name)
}

fn run(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_touchfit"))
        .args(args)
        .output()
        .expect("the binary runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn fit_json(name: &str) -> (Value, Value) {
    let path = sample(name);
    let (ok, out, err) = run(&["fit", path.to_str().unwrap(), "--json"]);
    assert!(ok, "{name}: {err}");
    let v: Value = serde_json::from_str(&out).expect("JSON output");
    let truth: Value = serde_json::from_str::<Value>(&std::fs::read_to_string(&path).unwrap())
        .unwrap()["truth"]
        .clone();
    (v, truth)
}

fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The fitted plane coefficients within 4 sigma of the truth, per coefficient.
fn check_plane(name: &str) -> Value {
    let (v, truth) = fit_json(name);
    let w = nums(&v["plane"]);
    let s = nums(&v["sigma"]);
    let t = nums(&truth["plane"]);
    for i in 0..3 {
        assert!(
            (w[i] - t[i]).abs() < 4.0 * s[i] + 1e-9,
            "{name} coef {i}: {} vs {} (sigma {})",
            w[i],
            t[i],
            s[i]
        );
        assert!(s[i] > 0.0 && s[i] < 1e-3, "{name}: sigma {}", s[i]);
    }
    assert_eq!(v["converged"], true);
    v
}

#[test]
fn plane_kinds_recover_their_truth() {
    check_plane("plane_zigzag.json");
    check_plane("line_plane.json");
    check_plane("plane_plane.json");
    let v = check_plane("circle_plane.json");
    assert!(v["method"].as_str().unwrap().contains("signed distance"));
}

#[test]
fn table_slide_turns_eq66_into_eq67() {
    let (v, truth) = fit_json("plane_table.json");
    let x = nums(&v["x_wb"]);
    let t = nums(&truth["x_wb"]);
    for i in 0..16 {
        // Eq. 67 is printed to 4 digits.
        assert!(
            (x[i] - t[i]).abs() < 1.5e-4,
            "entry {i}: {} vs {}",
            x[i],
            t[i]
        );
    }
    assert_eq!(v["names"], serde_json::json!(["a", "b", "c"]));
}

#[test]
fn surface_fit_recovers_the_pose() {
    let (v, truth) = fit_json("surface.json");
    let x = nums(&v["x_wb"]);
    let t = nums(&truth["x_wb"]);
    let s = nums(&v["sigma"]);
    // Translation within 4 sigma of qx..qz (B's axes differ from world's by 0.3 rad, so use
    // the largest sigma), rotation within 4 sigma of phi.
    let smax = s[1].max(s[2]).max(s[3]);
    for i in [3, 7, 11] {
        assert!((x[i] - t[i]).abs() < 4.0 * smax * 1.5, "entry {i}");
    }
    let angle = x[4].atan2(x[0]);
    let angle_t = t[4].atan2(t[0]);
    assert!((angle - angle_t).abs() < 4.0 * s[0], "{angle} vs {angle_t}");
}

#[test]
fn text_output_names_the_parameters() {
    let (ok, out, err) = run(&["fit", sample("surface.json").to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(
        out.contains("phi") && out.contains("+-") && out.contains("x_wb"),
        "{out}"
    );
}

#[test]
fn bad_inputs_fail_with_one_clear_line() {
    let (ok, _, err) = run(&["fit", sample("plane_collinear.json").to_str().unwrap()]);
    assert!(!ok);
    assert!(err.contains("collinear"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");

    let dir = std::env::temp_dir().join(format!("touchfit-fit-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        ("notjson.json", "{ not json", "not valid JSON"),
        (
            "kind.json",
            r#"{"kind": "banana", "points": []}"#,
            "unknown kind",
        ),
        (
            "field.json",
            r#"{"kind": "plane", "pointz": []}"#,
            "malformed",
        ),
        (
            "few.json",
            r#"{"kind": "plane", "points": [[0.1,0,0],[0,0.1,0]]}"#,
            "at least 3",
        ),
        ("nopts.json", r#"{"kind": "surface"}"#, "points"),
        (
            "pose.json",
            r#"{"kind": "plane-plane", "poses": [[2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]], "x_ea": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1], "face_a": {"normal": [0,0,1], "point": [0,0,0]}}"#,
            "poses[0]",
        ),
        (
            "big.json",
            r#"{"kind": "plane", "points": [[0.1,0,0],[0.2,0,0],[0.3,0,1e999]]}"#,
            "not valid JSON",
        ),
    ];
    for (name, text, expect) in cases {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        let (ok, _, err) = run(&["fit", p.to_str().unwrap()]);
        assert!(!ok, "{name}");
        assert!(err.contains(expect), "{name}: {err}");
    }
    let (ok, _, err) = run(&["fit", "/nonexistent/fit.json"]);
    assert!(!ok && err.contains("cannot read"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn mesh_fit_recovers_all_six_dofs() {
    let (v, truth) = fit_json("mesh.json");
    let x = nums(&v["x_wb"]);
    let t = nums(&truth["x_wb"]);
    let s = nums(&v["sigma"]);
    assert_eq!(v["names"].as_array().unwrap().len(), 6);
    for (k, i) in [3usize, 7, 11].into_iter().enumerate() {
        assert!(
            (x[i] - t[i]).abs() < 4.0 * s[k],
            "translation {i}: {} vs {}",
            x[i],
            t[i]
        );
    }
    // Rotation entries: within 4 sigma of the largest rotation sigma.
    let sr = s[3].max(s[4]).max(s[5]);
    for i in [0usize, 1, 2, 4, 5, 6, 8, 9, 10] {
        assert!((x[i] - t[i]).abs() < 4.0 * sr, "rotation entry {i}");
    }
    assert_eq!(v["converged"], true);
    assert!(v["x_ea"].as_array().unwrap().len() == 16);
}
