//! `touchfit run` end to end on the real simulator: the report, log and plots are written
//! with the fields the report format promises; malformed task files fail before any motion.

use std::path::Path;
use std::process::Command;

fn touchfit() -> Command {
    Command::new(env!("CARGO_BIN_EXE_touchfit"))
}

fn cradle() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml")
}

#[test]
fn run_writes_report_log_and_plots() {
    let dir = std::env::temp_dir().join(format!("touchfit-run-{}", std::process::id()));
    let out = touchfit()
        .args([
            "run",
            cradle().to_str().unwrap(),
            "--no-estimation",
            "--out",
            dir.to_str().unwrap(),
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "success",
        "failure",
        "estimation",
        "x_wb_nominal",
        "x_wb_true",
        "x_wb_final",
        "estimates",
        "initial_error_m",
        "initial_error_deg",
        "final_error_m",
        "final_error_deg",
        "peak_force_n",
        "steps",
        "sim_time_s",
        "wall_time_s",
        "belief",
    ] {
        assert!(r.get(key).is_some(), "report lacks {key}");
    }
    assert_eq!(r["estimation"], false);
    // The nominal plan misses the seat and the run knows it, with no confidence to state
    // (it estimated nothing).
    assert_eq!(r["success"], false);
    assert_eq!(r["belief"]["seated"], false);
    assert!(r["belief"]["confidence"].is_null());
    assert!(r["belief"]["doubt"].as_str().is_some());
    // Without estimation the final estimate is the nominal pose.
    assert_eq!(r["x_wb_final"], r["x_wb_nominal"]);
    assert_eq!(r["x_wb_true"].as_array().unwrap().len(), 16);
    // The dissertation's second experiment: 6.2 cm / 26.4 deg from nominal (Eq. 71).
    assert!((r["initial_error_m"].as_f64().unwrap() - 0.062).abs() < 1e-3);
    assert!((r["initial_error_deg"].as_f64().unwrap() - 26.4).abs() < 0.1);
    let report_file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(report_file, r);
    // The log has one row per control tick that the steps report.
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let rows = log.lines().count() - 1;
    let ticks: u64 = r["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["samples"].as_u64().unwrap())
        .sum();
    assert_eq!(rows as u64, ticks);
    assert!(log.lines().next().unwrap().starts_with("time,step,q1"));
    for png in ["forces.png", "topview.png"] {
        let bytes = std::fs::read(dir.join(png)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{png}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn malformed_task_fails_before_motion_naming_the_place() {
    let text = std::fs::read_to_string(cradle()).unwrap().replacen(
        "feature_b = \"side_face\"",
        "feature_b = \"no_such_face\"",
        1,
    );
    let dir = std::env::temp_dir().join(format!("touchfit-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let out = touchfit()
        .args([
            "run",
            path.to_str().unwrap(),
            "--out",
            dir.join("o").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("feature_b") && err.contains("no_such_face"),
        "{err}"
    );
    assert!(!dir.join("o").join("log.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn scenario_picks_the_true_pose_and_an_unknown_one_is_named() {
    let dir = std::env::temp_dir().join(format!("touchfit-scn-{}", std::process::id()));
    let out = touchfit()
        .args([
            "run",
            cradle().to_str().unwrap(),
            "--scenario",
            "small",
            "--no-estimation",
            "--out",
            dir.to_str().unwrap(),
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // Eq. 68: 2.2 cm / 5 deg from nominal.
    assert!((r["initial_error_m"].as_f64().unwrap() - 0.022).abs() < 1e-3);
    assert!((r["initial_error_deg"].as_f64().unwrap() - 4.95).abs() < 0.1);
    // truth.csv: the ground truth at 50 Hz with its documented columns.
    let truth = std::fs::read_to_string(dir.join("truth.csv")).unwrap();
    let header = truth.lines().next().unwrap();
    assert!(
        header.starts_with("time,ax_b,ay_b,az_b,axis_x_b"),
        "{header}"
    );
    let sim_time = r["sim_time_s"].as_f64().unwrap();
    let rows = truth.lines().count() - 1;
    assert!(
        (rows as f64 - sim_time * 50.0).abs() <= 2.0,
        "{rows} rows for {sim_time} s"
    );
    let bad = touchfit()
        .args(["run", cradle().to_str().unwrap(), "--scenario", "nope"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("nope") && err.contains("small, large, opposite"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Without the `rerun` feature, `--rrd` and `replay` stop before any work and say how to
/// build a binary that can write recordings.
#[cfg(not(feature = "rerun"))]
#[test]
fn rrd_without_the_rerun_feature_says_how_to_build_it() {
    let dir = std::env::temp_dir().join(format!("touchfit-run-norrd-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let rrd = dir.join("x.rrd");
    for args in [
        vec![
            "run",
            "--out",
            dir.to_str().unwrap(),
            "--rrd",
            rrd.to_str().unwrap(),
        ],
        vec![
            "replay",
            dir.to_str().unwrap(),
            "--rrd",
            rrd.to_str().unwrap(),
        ],
    ] {
        let out = touchfit().args(&args).output().unwrap();
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("without the `rerun` feature") && err.contains("--features rerun"),
            "{args:?}: {err}"
        );
        assert!(!dir.exists(), "{args:?}: ran although it cannot record");
    }
}

/// The cradle task with B turned 25 deg towards A (1 cm / -2 cm off): the side face's
/// estimate is rejected and the far face's recovery runs.
fn turned_task(dir: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(cradle()).unwrap();
    let truth = "x_wb = { matrix = [0.8959, 0.0, -0.4443, 0.344,  -0.4443, 0.0, -0.8959, 0.0265,  0.0, 1.0, 0.0, -0.01,  0.0, 0.0, 0.0, 1.0] }\nfriction";
    assert!(text.contains(truth));
    let turned = text.replacen(
        truth,
        "x_wb = { matrix = [0.906308, 0.0, 0.422618, 0.41,  0.422618, 0.0, -0.906308, -0.02,  0.0, 1.0, 0.0, -0.01,  0.0, 0.0, 0.0, 1.0] }\nfriction",
        1,
    );
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join("turned.toml");
    std::fs::write(&path, turned).unwrap();
    path
}

#[test]
fn a_rejected_estimate_runs_the_recovery_unless_the_dissertations_strategy_is_asked_for() {
    let dir = std::env::temp_dir().join(format!("touchfit-run-recovery-{}", std::process::id()));
    let task = turned_task(&dir);
    let go = |strategy: &str| {
        let out_dir = dir.join(strategy);
        let out = touchfit()
            .args(["run", task.to_str().unwrap(), "--strategy", strategy])
            .args(["--out", out_dir.to_str().unwrap(), "--json"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let log = std::fs::read_to_string(out_dir.join("log.csv")).unwrap();
        (r, log)
    };
    let (r, log) = go("recovering");
    assert_eq!(r["strategy"], "recovering");
    let recoveries = r["recoveries"].as_array().unwrap();
    assert_eq!(recoveries.len(), 1, "{r}");
    assert_eq!(recoveries[0]["recovery"], "far_side");
    assert!(recoveries[0]["cause_kind"].as_str().is_some());
    // The log names the recovery's steps as they ran.
    assert!(log.contains("retreat") && log.contains("touch_far"));
    assert!(
        !recoveries[0]["superseded"].as_array().unwrap().is_empty()
            || recoveries[0]["step"] == "touch_side"
    );
    let (d, log) = go("dissertation");
    assert_eq!(d["strategy"], "dissertation");
    assert!(d["recoveries"].as_array().unwrap().is_empty());
    assert!(!log.contains("touch_far"));
    // Without --json the summary names the recovery.
    let text = touchfit()
        .args(["run", task.to_str().unwrap()])
        .args(["--out", dir.join("text").to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("recovered:") && text.contains("far_side"),
        "{text}"
    );
    let bad = touchfit()
        .args(["run", task.to_str().unwrap(), "--strategy", "hopeful"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("hopeful") && err.contains("dissertation"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
