//! A sweep trial's pair of runs, the second replaying the beginning they share
//! (`touchfit_lab::run_pair`), is the two runs made one after the other: the same reports in
//! every field but the wall times, the same force samples and step spans, bit for bit; and
//! the replayed beginning ends where the first step with an estimator ends.

use serde_json::Value;
use std::path::Path;
use touchfit::task::{LoadedTask, Task, Truth};
use touchfit_lab::sweep::{draw, true_pose};
use touchfit_lab::{run, run_pair, PlantProfile, RunOptions, RunOutcome};

fn cradle() -> (Task, Truth) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml");
    let loaded = LoadedTask::from_file(&path).unwrap();
    (loaded.task, loaded.truth.unwrap())
}

/// `v` without its wall times (the run's and each estimate's).
fn strip(v: Value) -> Value {
    match v {
        Value::Object(m) => Value::Object(
            m.into_iter()
                .filter(|(k, _)| !matches!(k.as_str(), "wall_time_s" | "wall_s"))
                .map(|(k, v)| (k, strip(v)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.into_iter().map(strip).collect()),
        v => v,
    }
}

/// The report as JSON without its wall times.
fn report(o: &RunOutcome) -> Value {
    strip(serde_json::to_value(&o.report).unwrap())
}

/// The first key (a path) at which two reports differ.
fn first_difference(a: &Value, b: &Value, at: &str) -> Option<String> {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => x.keys().chain(y.keys()).find_map(|k| {
            first_difference(
                x.get(k).unwrap_or(&Value::Null),
                y.get(k).unwrap_or(&Value::Null),
                &format!("{at}.{k}"),
            )
        }),
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (p, q))| first_difference(p, q, &format!("{at}[{i}]"))),
        _ => (a != b).then(|| format!("{at}: {a} against {b}")),
    }
}

fn force_bits(o: &RunOutcome) -> Vec<u64> {
    o.forces
        .iter()
        .flat_map(|f| std::iter::once(f.t).chain(f.f))
        .map(f64::to_bits)
        .collect()
}

fn check(trial: usize, plant: PlantProfile) {
    let (task, truth) = cradle();
    let d = draw(1, trial, 0.07, 30f64.to_radians());
    let opts = RunOptions {
        estimation: true,
        seed: d.sim_seed,
        x_wb_true: Some(true_pose(&task.x_wb_nominal, &d)),
        plant,
        ..RunOptions::default()
    };
    let pair = run_pair(&task, &truth, &opts).unwrap();
    let with = run(&task, &truth, &opts).unwrap();
    let without = run(
        &task,
        &truth,
        &RunOptions {
            estimation: false,
            ..opts.clone()
        },
    )
    .unwrap();
    for (name, a, b) in [
        ("with estimation", &pair.with_estimation, &with),
        ("without estimation", &pair.without_estimation, &without),
    ] {
        let (ra, rb) = (report(a), report(b));
        assert!(
            ra == rb,
            "trial {trial}, {name}: the reports differ at {}",
            first_difference(&ra, &rb, "report").unwrap_or_default()
        );
        assert_eq!(
            force_bits(a),
            force_bits(b),
            "trial {trial}, {name}: forces"
        );
        assert_eq!(a.spans, b.spans, "trial {trial}, {name}: spans");
        assert_eq!(a.seated, b.seated);
    }
    // The shared beginning is every tick up to the end of the first step with an
    // estimator (the approach and the touch of B's side); a step's samples are its ticks
    // and the state it started from.
    let first = task
        .steps
        .iter()
        .position(|s| s.estimator.is_some())
        .unwrap();
    let ticks: usize = without.report.steps[..=first]
        .iter()
        .map(|s| s.samples - 1)
        .sum();
    assert!(ticks > 5_000, "{ticks}");
    assert_eq!(pair.shared_ticks, ticks, "trial {trial}");
}

#[test]
fn a_pair_is_the_two_runs_made_one_after_the_other() {
    check(0, PlantProfile::realistic());
    check(3, PlantProfile::Ideal);
}

#[test]
fn a_pair_with_logs_writes_each_run_to_its_own_folder() {
    let (task, truth) = cradle();
    let dir = std::env::temp_dir().join(format!("touchfit-pair-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = RunOptions {
        seed: 3,
        logs: Some(dir.clone()),
        ..RunOptions::default()
    };
    let pair = run_pair(&task, &truth, &opts).unwrap();
    // Logs need every tick's truth: nothing is replayed.
    assert_eq!(pair.shared_ticks, 0);
    assert!(pair.with_estimation.report.estimation);
    assert!(!pair.without_estimation.report.estimation);
    for (sub, run) in [
        ("estimation", &pair.with_estimation),
        ("nominal", &pair.without_estimation),
    ] {
        let log = std::fs::read_to_string(dir.join(sub).join("log.csv")).unwrap();
        let ticks: usize = run.report.steps.iter().map(|s| s.samples).sum();
        assert_eq!(
            log.lines().count(),
            ticks + 1,
            "{sub}: a row per sample and the header"
        );
        assert!(dir.join(sub).join("truth.csv").exists(), "{sub}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
