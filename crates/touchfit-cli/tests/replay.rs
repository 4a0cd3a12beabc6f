//! The 3D replay (feature `rerun`): a real run of the built-in cradle task with `--rrd`, the
//! .rrd read back with Rerun's own decoder, its entity paths and its time points checked
//! against the run's report; `touchfit replay` on the same folder gives the same recording.
//!
//! `cargo test -p touchfit-cli --features rerun --test replay`

use re_log_encoding::DecoderApp;
use re_sdk::log::{Chunk, LogMsg};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn touchfit() -> Command {
    Command::new(env!("CARGO_BIN_EXE_touchfit"))
}

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("touchfit-replay-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Per entity path: (rows on the `sim_time` timeline, static rows).
type Rows = BTreeMap<String, (usize, usize)>;

/// Every chunk of an .rrd, decoded with Rerun's decoder, counted by entity path.
fn read_rrd(path: &Path) -> Rows {
    let f = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut rows = Rows::new();
    let mut chunks = 0;
    for msg in DecoderApp::decode_lazy(f) {
        let msg = msg.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        if let LogMsg::ArrowMsg(_, arrow) = msg {
            let chunk = Chunk::from_arrow_msg(&arrow).unwrap();
            chunks += 1;
            let path = chunk.entity_path().to_string();
            let e = rows
                .entry(path.trim_start_matches('/').to_string())
                .or_default();
            if chunk.is_static() {
                e.1 += chunk.num_rows();
            } else {
                assert!(
                    chunk.timelines().keys().any(|t| t.as_str() == "sim_time"),
                    "{path}: a temporal chunk off the sim_time timeline"
                );
                e.0 += chunk.num_rows();
            }
        }
    }
    assert!(chunks > 0, "{}: no data in the recording", path.display());
    rows
}

fn run_ok(cmd: &mut Command) -> serde_json::Value {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn run_rrd_holds_the_scene_the_arm_the_estimates_and_the_contacts() {
    let dir = scratch("run");
    let rrd = dir.join("run.rrd");
    let report = run_ok(touchfit().args([
        "run",
        "--out",
        dir.to_str().unwrap(),
        "--rrd",
        rrd.to_str().unwrap(),
        "--json",
    ]));
    assert!(rrd.is_file(), "{} not written", rrd.display());
    let rows = read_rrd(&rrd);
    let ticks: usize = report["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["samples"].as_u64().unwrap() as usize)
        .sum();
    assert!(ticks > 100, "a real run: {ticks} ticks");
    // One arm frame per 10 ticks (50 Hz), and the last tick.
    let frames = ticks.div_ceil(10) + usize::from(!(ticks - 1).is_multiple_of(10));
    for n in 1..=7 {
        let p = format!("world/arm/link{n}");
        let (temporal, _) = rows.get(&p).copied().unwrap_or_default();
        assert_eq!(temporal, frames, "{p}: one transform per frame");
    }
    // Links 3..7 carry the simulator's collision primitives (1 and 2 have none).
    for n in 3..=7 {
        let p = format!("world/arm/link{n}");
        assert!(rows[&p].1 >= 1, "{p}: no static shape");
    }
    assert_eq!(rows["world/part_a"].0, frames);
    assert_eq!(rows["world/force"].0, frames);
    assert!(rows["world/part_a"].1 >= 1, "part A's mesh");
    assert!(rows["world/table"].1 >= 1, "the table");
    // B's true and nominal poses and meshes are static.
    for p in ["world/part_b/true", "world/part_b/nominal"] {
        assert_eq!(rows[p].0, 0, "{p} moves");
        assert!(rows[p].1 >= 2, "{p}: pose and mesh");
    }
    // The estimate: nominal at the start, then one pose per update.
    let updates = report["estimates"].as_array().unwrap();
    assert!(updates.len() >= 2, "the cradle task updates x_wb");
    assert_eq!(rows["world/part_b/estimate"].0, 1 + updates.len());
    assert_eq!(rows["world/contacts/sensed"].0, updates.len());
    // truth.csv: one row per 10 ticks.
    let truth_rows = std::fs::read_to_string(dir.join("truth.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert!(truth_rows > 10);
    assert_eq!(rows["world/contacts/true"].0, truth_rows);
    assert_eq!(
        rows["run/steps"].0,
        report["steps"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|s| s["samples"].as_u64().unwrap() > 0)
            .count()
    );

    // The same folder through `touchfit replay`: the same recording's shape.
    let again = dir.join("again.rrd");
    let summary = run_ok(touchfit().args([
        "replay",
        dir.to_str().unwrap(),
        "--rrd",
        again.to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(summary["frames"].as_u64().unwrap() as usize, frames);
    assert_eq!(read_rrd(&again), rows);
    let listed: Vec<&str> = summary["entities"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_str().unwrap())
        .collect();
    // Rerun's own entities (`__properties`, the recording's name) are not the replay's.
    for p in rows.keys().filter(|p| !p.starts_with("__")) {
        assert!(listed.contains(&p.as_str()), "{p} not in the summary");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn replay_of_a_folder_from_another_task_names_both_tasks() {
    let dir = scratch("other");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("report.json"),
        r#"{"task": "not-cradle", "x_wb_nominal": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1],
            "x_wb_true": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1], "estimates": []}"#,
    )
    .unwrap();
    std::fs::write(dir.join("log.csv"), "time,step,q1\n").unwrap();
    std::fs::write(
        dir.join("truth.csv"),
        touchfit_lab::logs::TRUTH_HEADER.join(",") + "\n",
    )
    .unwrap();
    let out = touchfit()
        .args([
            "replay",
            dir.to_str().unwrap(),
            "--rrd",
            dir.join("x.rrd").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not-cradle") && err.contains("task"), "{err}");
    assert!(!dir.join("x.rrd").exists(), "no recording for a wrong task");
    std::fs::remove_dir_all(&dir).unwrap();
}
