//! A sweep split into shards (`touchfit sweep --shard K/N`) and joined by
//! `touchfit sweep-merge` equals the same sweep run in one piece, and a merge of an
//! incomplete or inconsistent set of shards fails naming the trials or the argument.
//!
//! 12 trials of the built-in cradle task (each trial runs the task with and without
//! estimation): once whole, once as three shards of four trials.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const TRIALS: &str = "12";

fn touchfit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_touchfit"))
        .args(args)
        .output()
        .expect("the touchfit binary runs")
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn err(out: &Output) -> String {
    assert!(
        !out.status.success(),
        "succeeded: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn sweep(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "sweep",
        "--trials",
        TRIALS,
        "--seed",
        "3",
        "--bins",
        "3",
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    touchfit(&args)
}

/// sweep.json without its wall times.
fn without_wall_times(dir: &Path) -> Value {
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("wall_time_s");
    for t in v["trials_data"].as_array_mut().unwrap() {
        t.as_object_mut().unwrap().remove("wall_s");
    }
    v
}

/// sweep.csv's rows without the wall time column, sorted by trial. The columns after
/// `wall_s` are numbers and flags, so it is found counting from the end (a failure text
/// before it may hold a quoted comma).
fn csv_rows(dir: &Path) -> Vec<String> {
    // Parsed as CSV: text cells (failures, doubts) hold quoted commas.
    let mut r = csv::Reader::from_path(dir.join("sweep.csv")).unwrap();
    let w = r
        .headers()
        .unwrap()
        .iter()
        .position(|c| c == "wall_s")
        .unwrap();
    let mut rows: Vec<(usize, String)> = r
        .records()
        .map(|rec| {
            let rec = rec.unwrap();
            let trial = rec[0].parse().unwrap();
            let cells: Vec<&str> = rec
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != w)
                .map(|(_, c)| c)
                .collect();
            (trial, cells.join("|"))
        })
        .collect();
    rows.sort();
    rows.into_iter().map(|(_, l)| l).collect()
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

#[test]
fn three_shards_merged_equal_the_whole_sweep() {
    let base = std::env::temp_dir().join(format!("touchfit-shards-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let whole = base.join("whole");
    ok(&sweep(&whole, &[]));
    let shards: Vec<PathBuf> = (0..3).map(|k| base.join(format!("shard-{k}"))).collect();
    for (k, dir) in shards.iter().enumerate() {
        let shard = format!("{k}/3");
        let v: Value = serde_json::from_str(&ok(&sweep(dir, &["--shard", &shard, "--json"])))
            .expect("--json prints sweep.json");
        assert_eq!(v["shard"]["index"], k);
        assert_eq!(v["finished"], 4);
        let trials: Vec<u64> = v["trials_data"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t["trial"].as_u64().unwrap())
            .collect();
        assert!(
            trials.iter().all(|t| t % 3 == k as u64),
            "{shard}: {trials:?}"
        );
        // The shard's folder records the shard and every argument.
        let args: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("sweep-args.json")).unwrap())
                .unwrap();
        assert_eq!(args["shard"]["count"], 3, "{args}");
        assert_eq!(args["bins"], 3, "{args}");
        assert_eq!(args["task_file"], "built-in tasks/cradle.toml", "{args}");
        assert_eq!(args["task_sha256"].as_str().unwrap().len(), 64, "{args}");
    }
    let dirs: Vec<&str> = shards.iter().map(|d| d.to_str().unwrap()).collect();
    let merged = base.join("merged");
    let mut args = vec!["sweep-merge", merged.to_str().unwrap()];
    args.extend(&dirs);
    let text = ok(&touchfit(&args));
    assert!(text.contains("12 trials: seated with estimation"), "{text}");
    assert_eq!(without_wall_times(&merged), without_wall_times(&whole));
    assert_eq!(csv_rows(&merged), csv_rows(&whole));
    let png = std::fs::read(merged.join("success.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");

    // Merging again into the same folder is refused: it holds a sweep.csv.
    let e = err(&touchfit(&args));
    assert!(e.contains("sweep.csv exists"), "{e}");

    // A shard left out: its trials are named.
    let out = base.join("merged-missing").to_str().unwrap().to_string();
    let e = err(&touchfit(&["sweep-merge", &out, dirs[0], dirs[2]]));
    assert!(
        e.contains(
            "4 of 12 trials missing: 1, 4, 7, 10 (shard 1/3: no folder of that shard given)"
        ),
        "{e}"
    );
    // A shard given twice: the trials present twice are named.
    let e = err(&touchfit(&[
        "sweep-merge",
        &out,
        dirs[0],
        dirs[1],
        dirs[2],
        dirs[2],
    ]));
    assert!(e.contains("more than once: trial 2 (in"), "{e}");

    // A shard run with another --max-angle-deg: the argument is named.
    let odd = base.join("shard-2-odd");
    copy_dir(&shards[2], &odd);
    let path = odd.join("sweep-args.json");
    let mut meta: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    meta["max_angle_deg"] = 20.0.into();
    std::fs::write(&path, meta.to_string()).unwrap();
    let e = err(&touchfit(&[
        "sweep-merge",
        &out,
        dirs[0],
        dirs[1],
        odd.to_str().unwrap(),
    ]));
    assert!(e.contains("different --max-angle-deg: 30 in"), "{e}");
    assert!(!Path::new(&out).join("sweep.csv").exists());
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn a_bad_shard_argument_is_named() {
    let dir = std::env::temp_dir().join(format!("touchfit-shard-arg-{}", std::process::id()));
    for (shard, needle) in [
        ("3/3", "0 <= K < N"),
        ("1", "not K/N"),
        ("20/40", "gets no trial"),
    ] {
        let e = err(&sweep(&dir, &["--shard", shard]));
        assert!(e.contains("--shard") && e.contains(needle), "{shard}: {e}");
    }
    assert!(!dir.join("sweep.csv").exists());
}
