//! `touchfit sweep` end to end: a seeded sweep over the cradle task, killed midway and
//! resumed, gives the same results as one run straight through; its summary shows
//! estimation at least as successful as the nominal plan in every bin.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn cradle() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml")
}

fn sweep_cmd(out: &Path, trials: usize, resume: bool) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_touchfit"));
    c.args([
        "sweep",
        cradle().to_str().unwrap(),
        "--trials",
        &trials.to_string(),
        "--seed",
        "11",
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    if resume {
        c.arg("--resume");
    }
    c
}

/// The per-trial results of a sweep.json without the wall times.
fn results(dir: &Path) -> Vec<serde_json::Value> {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    v["trials_data"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            let mut t = t.clone();
            t.as_object_mut().unwrap().remove("wall_s");
            t
        })
        .collect()
}

fn data_rows(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("sweep.csv"))
        .map(|t| t.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

#[test]
fn killed_and_resumed_sweep_equals_an_uninterrupted_one() {
    let base = std::env::temp_dir().join(format!("touchfit-sweep-{}", std::process::id()));
    let (full, cut) = (base.join("full"), base.join("cut"));
    let _ = std::fs::remove_dir_all(&base);
    let trials = 8;

    let out = sweep_cmd(&full, trials, false).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(data_rows(&full), trials);
    assert!(full.join("success.png").exists());

    // Start the same sweep, kill it once a few trials are on disk.
    let mut child = sweep_cmd(&cut, trials, false)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while data_rows(&cut) < 3 && t0.elapsed() < Duration::from_secs(600) {
        std::thread::sleep(Duration::from_millis(50));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = data_rows(&cut);
    assert!((3..trials).contains(&before), "killed after {before} rows");
    assert!(!cut.join("sweep.json").exists());

    // Without --resume the folder is refused, and nothing is lost.
    let again = sweep_cmd(&cut, trials, false).output().unwrap();
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--resume"));
    assert_eq!(data_rows(&cut), before);

    let out = sweep_cmd(&cut, trials, true).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(data_rows(&cut), trials);
    assert_eq!(results(&cut), results(&full));
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn estimation_is_at_least_as_successful_as_nominal_in_every_bin() {
    let dir = std::env::temp_dir().join(format!("touchfit-sweep-bins-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let trials = 16;
    let out = sweep_cmd(&dir, trials, false)
        .args(["--bins", "4"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    let s = &v["summary"];
    assert_eq!(v["finished"], trials);
    assert_eq!(s["estimation_at_least_nominal_in_every_bin"], true, "{s}");
    for key in ["by_offset", "by_angle"] {
        let bins = s[key].as_array().unwrap();
        assert_eq!(bins.len(), 4);
        let n: u64 = bins.iter().map(|b| b["n"].as_u64().unwrap()).sum();
        assert_eq!(n, trials as u64, "{key}: every trial in one bin");
        for b in bins {
            let ci = b["ci_with"].as_array().unwrap();
            let (lo, hi) = (ci[0].as_f64().unwrap(), ci[1].as_f64().unwrap());
            let n = b["n"].as_u64().unwrap();
            if n > 0 {
                let p = b["success_with"].as_u64().unwrap() as f64 / n as f64;
                assert!(lo <= p && p <= hi, "{key}: {b}");
            }
        }
    }
    // Trials draw within the stated bounds, and a failed run names a cause.
    for t in v["trials_data"].as_array().unwrap() {
        assert!(t["offset_m"].as_f64().unwrap() <= 0.07 + 1e-12);
        assert!(t["angle_deg"].as_f64().unwrap().abs() <= 30.0 + 1e-9);
        if t["seated_estimation"] == false {
            assert!(!t["breakdown"].as_str().unwrap().is_empty(), "{t}");
        } else {
            // A seated run's last force-stopped update passed the validation's force gates
            // (tasks/cradle.toml: at least 1 N, within 50 deg of the push into the face).
            let force = t["last_stop_force_estimation_n"].as_f64().unwrap();
            let angle = t["last_stop_angle_estimation_deg"].as_f64().unwrap();
            assert!(force >= 1.0 && (0.0..=50.0).contains(&angle), "{t}");
        }
    }
    let png = std::fs::read(dir.join("success.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let _ = std::fs::remove_dir_all(&dir);
}
