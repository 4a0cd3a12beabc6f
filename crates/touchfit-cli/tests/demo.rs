//! `touchfit demo` end to end on the real simulator: the dissertation's three cradle
//! experiments (Eqs. 68, 71, 74 as the true pose of B), each with and without estimation.

use std::path::Path;
use std::process::Command;

#[test]
fn demo_seats_every_scenario_with_estimation_and_the_large_ones_fail_without() {
    let dir = std::env::temp_dir().join(format!("touchfit-demo-{}", std::process::id()));
    let task = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_touchfit"))
        .args([
            "demo",
            "--task",
            task.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--plant",
            "realistic",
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
    let on_disk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("demo.json")).unwrap()).unwrap();
    assert_eq!(on_disk, r);
    // One plant when --plant names it (without, the ideal plant runs beside the task's: the
    // library's reference test runs both, and CI checks the release binary's demo for both).
    let plants: Vec<&str> = r["plants"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["plant"].as_str().unwrap())
        .collect();
    assert_eq!(plants, ["realistic"]);
    for p in r["plants"].as_array().unwrap() {
        check_plant(&dir.join(p["plant"].as_str().unwrap()), p);
    }
    let md = std::fs::read_to_string(dir.join("demo.md")).unwrap();
    // The header and a row per scenario.
    assert_eq!(
        md.lines().filter(|l| l.starts_with("| ")).count(),
        4,
        "{md}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// One plant's part of demo.json and its run folders.
fn check_plant(dir: &Path, p: &serde_json::Value) {
    let plant = p["plant"].as_str().unwrap();
    let sc = p["scenarios"].as_array().unwrap();
    let names: Vec<&str> = sc.iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["small", "large", "opposite"]);
    for s in sc {
        let name = s["name"].as_str().unwrap();
        let e = &s["estimation"];
        assert_eq!(
            e["seated"], true,
            "{plant}: {name} with estimation: {}",
            e["failure"]
        );
        // The final estimate of x_wb: within 2 mm and 0.5 deg of the truth.
        let em = e["final_error_m"].as_f64().unwrap();
        let ed = e["final_error_deg"].as_f64().unwrap();
        assert!(em < 0.002 && ed < 0.5, "{plant}: {name}: {em} m, {ed} deg");
        // Every estimated DOF reports a finite, positive sigma.
        let sig = e["sigma"].as_object().unwrap();
        assert!(sig.keys().any(|k| k.starts_with("rz")), "{name}: {sig:?}");
        for (k, v) in sig {
            let v = v.as_f64().unwrap();
            assert!(v.is_finite() && v > 0.0, "{name}: sigma {k} = {v}");
        }
        // Each run wrote its own report, logs and plots.
        for (variant, run) in [("estimation", e), ("nominal", &s["nominal"])] {
            let d = dir.join(format!("{name}-{variant}"));
            for f in [
                "report.json",
                "log.csv",
                "truth.csv",
                "forces.png",
                "topview.png",
            ] {
                assert!(d.join(f).exists(), "{} lacks {f}", d.display());
            }
            assert!(run["initial_error_m"].as_f64().unwrap() > 0.02, "{name}");
        }
    }
    // Without estimation the two large errors do not seat, as in the dissertation.
    for s in &sc[1..] {
        assert_eq!(s["nominal"]["seated"], false, "{plant}: {}", s["name"]);
        assert!(
            s["nominal"]["failure"].is_string(),
            "{plant}: {}",
            s["name"]
        );
    }
}
