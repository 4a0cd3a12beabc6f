//! `touchfit run --from-sweep DIR --trial N`: a sweep's trial run again with its logs is the
//! sweep's run to the last digit; a folder of another task file, plant or engine, or a trial
//! past the sweep's last, is refused with the reason.

use std::path::{Path, PathBuf};
use std::process::Command;

fn touchfit() -> Command {
    Command::new(env!("CARGO_BIN_EXE_touchfit"))
}

fn cradle() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml")
}

fn ok(c: &mut Command) -> std::process::Output {
    let out = c.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn refused(c: &mut Command) -> String {
    let out = c.output().unwrap();
    assert!(!out.status.success());
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn a_sweeps_trial_runs_again_as_the_sweep_ran_it() {
    let base = std::env::temp_dir().join(format!("touchfit-from-sweep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let sweep = base.join("sweep");
    let task = cradle();
    let task = task.to_str().unwrap();
    ok(touchfit().args([
        "sweep",
        task,
        "--trials",
        "2",
        "--seed",
        "5",
        "--jobs",
        "1",
        "--out",
        sweep.to_str().unwrap(),
    ]));
    let mut csv = csv::Reader::from_path(sweep.join("sweep.csv")).unwrap();
    let header = csv.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let row = csv
        .records()
        .map(Result::unwrap)
        .find(|r| &r[col("trial")] == "1")
        .unwrap();
    for (estimation, seated, peak) in [
        (true, "seated_estimation", Some("peak_force_estimation_n")),
        (false, "seated_nominal", None),
    ] {
        let out = base.join(format!("run-{estimation}"));
        let mut c = touchfit();
        c.args([
            "run",
            task,
            "--from-sweep",
            sweep.to_str().unwrap(),
            "--trial",
            "1",
        ]);
        c.args(["--out", out.to_str().unwrap(), "--json"]);
        if !estimation {
            c.arg("--no-estimation");
        }
        let r: serde_json::Value = serde_json::from_slice(&ok(&mut c).stdout).unwrap();
        assert_eq!(
            r["success"].as_bool().unwrap().to_string(),
            &row[col(seated)]
        );
        assert_eq!(
            r["seed"].as_u64().unwrap().to_string(),
            &row[col("sim_seed")]
        );
        if let Some(peak) = peak {
            // The same run, not a similar one: the peak contact force to the last digit.
            let theirs: f64 = row[col(peak)].parse().unwrap();
            assert_eq!(r["peak_force_n"].as_f64().unwrap(), theirs);
            assert_eq!(
                r["belief"]["seated"].as_bool().unwrap().to_string(),
                &row[col("believed_estimation")]
            );
        }
        // The logs of the run are there.
        assert!(out.join("log.csv").is_file() && out.join("truth.csv").is_file());
    }
    // `touchfit run TASK --from-sweep SWEEP --trial N EXTRA... --out BASE/OUT`, refused.
    let refused_run = |task: &str, trial: &str, extra: &[&str], out: &str| {
        let mut c = touchfit();
        c.args([
            "run",
            task,
            "--from-sweep",
            sweep.to_str().unwrap(),
            "--trial",
            trial,
        ]);
        c.args(extra)
            .args(["--out", base.join(out).to_str().unwrap()]);
        refused(&mut c)
    };
    let e = refused_run(task, "2", &[], "past");
    assert!(
        e.contains("--trial 2") && e.contains("trials 0 to 1"),
        "{e}"
    );
    let e = refused_run(task, "0", &["--plant", "ideal"], "plant");
    assert!(e.contains("plant") && e.contains("ideal"), "{e}");
    let e = refused_run(task, "0", &["--engine", "mujoco"], "engine");
    assert!(e.contains("mujoco"), "{e}");
    // Another task file (the same task with a comment added) is not the sweep's.
    let other = base.join("other.toml");
    std::fs::write(
        &other,
        std::fs::read_to_string(cradle()).unwrap() + "\n# edited\n",
    )
    .unwrap();
    let e = refused_run(other.to_str().unwrap(), "0", &[], "other");
    assert!(e.contains("another task file"), "{e}");
    // --trial needs --from-sweep, and --from-sweep conflicts with --scenario.
    let e = refused(touchfit().args(["run", task, "--trial", "0"]));
    assert!(e.contains("--from-sweep"), "{e}");
    let e = refused_run(task, "0", &["--scenario", "small"], "scenario");
    assert!(e.contains("--scenario"), "{e}");
    let _ = std::fs::remove_dir_all(&base);
}
