//! Issue 18, item 4: `touchfit run` and `touchfit sweep` killed with SIGKILL at seeded
//! random moments never leave a report.json (sweep.json) that disagrees with its log
//! (sweep.csv): the report is absent or complete. `--resume` then completes the sweep with
//! the rows of an uninterrupted one (wall time aside).
//!
//! The issue asks for 20 kills of each; the default here is 6 of each so that the test stays
//! near a minute in a debug build on a shared machine. `TOUCHFIT_KILLS=20` runs the full
//! count.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn kills() -> usize {
    std::env::var("TOUCHFIT_KILLS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(6)
}

fn cradle() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml")
}

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("touchfit-sigkill-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A seeded stream of numbers in [0, 1) (splitmix64).
struct Moments(u64);

impl Moments {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (z ^ (z >> 31)) as f64 / 2f64.powi(64)
    }
}

/// Runs `cmd` to its end, or kills it (SIGKILL) after `after`; true when it was killed.
fn run_or_kill(mut cmd: Command, after: Option<Duration>) -> bool {
    let mut child = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "{cmd:?} failed: {status}");
            return false;
        }
        if after.is_some_and(|a| t0.elapsed() >= a) {
            // Child::kill sends SIGKILL on Unix.
            child.kill().unwrap();
            child.wait().unwrap();
            return true;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn run_cmd(out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_touchfit"));
    c.args(["run", cradle().to_str().unwrap(), "--out"])
        .arg(out);
    c
}

/// The report of `dir` agrees with its log: absent (and the folder marked INCOMPLETE), or
/// its steps' samples are exactly log.csv's rows.
fn check_run_dir(dir: &Path, context: &str) {
    let report = dir.join("report.json");
    if !report.exists() {
        if dir.join("log.csv").exists() {
            assert!(
                dir.join("INCOMPLETE").exists(),
                "{context}: a log without report.json and without the INCOMPLETE marker"
            );
        }
        return;
    }
    let text = std::fs::read_to_string(&report).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("{context}: report.json is not whole JSON: {e}"));
    let samples: u64 = v["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["samples"].as_u64().unwrap())
        .sum();
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let rows = log.lines().count() as u64 - 1;
    assert_eq!(
        rows, samples,
        "{context}: report.json disagrees with log.csv"
    );
}

#[test]
fn a_run_killed_at_random_moments_leaves_no_report_that_disagrees_with_its_log() {
    let dir = scratch("run");
    let t0 = Instant::now();
    assert!(!run_or_kill(run_cmd(&dir), None));
    let full = t0.elapsed();
    check_run_dir(&dir, "uninterrupted");
    assert!(dir.join("report.json").exists() && !dir.join("INCOMPLETE").exists());
    let mut m = Moments(18);
    let mut killed = 0;
    for k in 0..kills() {
        // Into the same folder: the previous run's report.json must not survive a kill.
        let after = full.mul_f64(1.1 * m.next());
        if run_or_kill(run_cmd(&dir), Some(after)) {
            killed += 1;
        }
        check_run_dir(&dir, &format!("kill {k} after {after:?}"));
    }
    assert!(killed > 0, "no run was killed");
    let _ = std::fs::remove_dir_all(&dir);
}

fn sweep_cmd(out: &Path, resume: bool) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_touchfit"));
    c.args([
        "sweep",
        cradle().to_str().unwrap(),
        "--trials",
        "6",
        "--seed",
        "5",
        "--jobs",
        "2",
        "--out",
    ])
    .arg(out);
    if resume {
        c.arg("--resume");
    }
    c
}

/// sweep.csv's rows without the wall time (the `wall_s` column), in trial order, parsed as
/// CSV (text cells, failures and doubts, hold quoted commas). An absent file has no rows.
fn rows(dir: &Path) -> Vec<String> {
    let Ok(mut r) = csv::Reader::from_path(dir.join("sweep.csv")) else {
        return Vec::new();
    };
    let wall = r
        .headers()
        .ok()
        .and_then(|h| h.iter().position(|c| c == "wall_s"));
    let mut out: Vec<(u64, String)> = r
        .records()
        .map(|rec| {
            let rec = rec.unwrap();
            let trial = rec[0].parse::<u64>().unwrap();
            let cells: Vec<&str> = rec
                .iter()
                .enumerate()
                .filter(|(i, _)| Some(*i) != wall)
                .map(|(_, c)| c)
                .collect();
            (trial, cells.join("|"))
        })
        .collect();
    out.sort_by_key(|(t, _)| *t);
    out.into_iter().map(|(_, l)| l).collect()
}

/// sweep.json is absent, or complete and of every row in sweep.csv.
fn check_sweep_dir(dir: &Path, context: &str) {
    let Ok(text) = std::fs::read_to_string(dir.join("sweep.json")) else {
        return;
    };
    let v: serde_json::Value = serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("{context}: sweep.json is not whole JSON: {e}"));
    let csv_rows = rows(dir).len() as u64;
    assert_eq!(v["finished"].as_u64(), Some(csv_rows), "{context}");
    assert_eq!(v["finished"], v["trials"], "{context}");
}

#[test]
fn a_sweep_killed_at_random_moments_resumes_to_the_rows_of_an_uninterrupted_one() {
    let base = scratch("sweep");
    let (full, cut) = (base.join("full"), base.join("cut"));
    let t0 = Instant::now();
    assert!(!run_or_kill(sweep_cmd(&full, false), None));
    let whole = t0.elapsed();
    check_sweep_dir(&full, "uninterrupted");
    let want = rows(&full);
    assert_eq!(want.len(), 6);
    let mut m = Moments(6);
    let mut killed = 0;
    for k in 0..kills() {
        // Each attempt resumes what the killed ones left; a kill lands anywhere in what
        // remains of the sweep (its start, a trial, a row's write), before the rest would end.
        let left = 6 - rows(&cut).len();
        let after = whole.mul_f64(m.next() * left as f64 / 6.0);
        if run_or_kill(sweep_cmd(&cut, k > 0), Some(after)) {
            killed += 1;
        }
        check_sweep_dir(&cut, &format!("kill {k} after {after:?}"));
        let got = rows(&cut);
        assert!(
            got.iter().all(|r| want.contains(r)),
            "kill {k}: a row differs from the uninterrupted sweep: {:?} not among {want:?}",
            got.iter().find(|r| !want.contains(r))
        );
    }
    assert!(killed > 0, "no sweep was killed");
    assert!(!run_or_kill(sweep_cmd(&cut, true), None));
    check_sweep_dir(&cut, "resumed");
    assert_eq!(rows(&cut), want, "the resumed sweep differs");
    assert!(
        !cut.join("sweep.lock").exists(),
        "the lock outlived the sweep"
    );
    let _ = std::fs::remove_dir_all(&base);
}
