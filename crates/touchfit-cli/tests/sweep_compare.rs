//! `touchfit sweep-compare`: two sweeps of the same seeded trials on two plants, compared
//! trial by trial (the counts add up to the trials, each disagreement is explained by a
//! re-run), and sweeps of other draws refused naming the argument.

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

fn touchfit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_touchfit"))
        .args(args)
        .output()
        .expect("the touchfit binary runs")
}

fn sweep(out: &Path, trials: &str, seed: &str, plant: &str) {
    let o = touchfit(&[
        "sweep",
        "tasks/cradle.toml",
        "--trials",
        trials,
        "--seed",
        seed,
        "--plant",
        plant,
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn two_plants_are_compared_trial_by_trial_and_other_draws_refused() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    std::env::set_current_dir(&root).unwrap();
    let base = std::env::temp_dir().join(format!("touchfit-compare-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let (a, b, c) = (
        base.join("ideal"),
        base.join("realistic"),
        base.join("seed4"),
    );
    sweep(&a, "2", "3", "ideal");
    sweep(&b, "2", "3", "realistic");
    let o = touchfit(&[
        "sweep-compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--explain",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let g: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(g["trials"], 2);
    assert_eq!(g["sides"][0], "rapier, ideal");
    assert!(g["sides"][1]
        .as_str()
        .unwrap()
        .starts_with("rapier, realistic ("));
    let d = g["disagreements"].as_array().unwrap();
    let with = d.iter().filter(|d| d["estimation"] == true).count() as u64;
    let without = d.len() as u64 - with;
    assert_eq!(g["agree_estimation"].as_u64().unwrap() + with, 2);
    assert_eq!(g["agree_nominal"].as_u64().unwrap() + without, 2);
    for x in d {
        // Every disagreement was run again and its parting named.
        assert!(
            x["diverged"]["what"]
                .as_str()
                .is_some_and(|w| !w.is_empty()),
            "{x}"
        );
    }
    // The table form says the same counts.
    let o = touchfit(&["sweep-compare", a.to_str().unwrap(), b.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("2 trials on both sides"), "{text}");
    // A sweep of other draws is no comparison.
    sweep(&c, "1", "4", "ideal");
    let o = touchfit(&["sweep-compare", a.to_str().unwrap(), c.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("--seed") && e.contains("not the same draws"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&base);
}
