//! The cradle task is built into the binary: with no task argument the commands run from
//! any folder (as after `cargo install`), and a path given on the command line still wins.

use std::path::Path;
use std::process::Command;

fn empty_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("touchfit-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn run_without_a_task_uses_the_built_in_cradle_from_any_folder() {
    let cwd = empty_dir("builtin-run");
    let out = Command::new(env!("CARGO_BIN_EXE_touchfit"))
        .current_dir(&cwd)
        .args(["run", "--out", "out", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["task"], "cradle", "{r}");
    // The default truth (Eq. 71) seats with estimation.
    assert_eq!(r["success"], true, "{r}");
    assert!(cwd.join("out/report.json").exists());
    let _ = std::fs::remove_dir_all(&cwd);
}

#[test]
fn a_task_path_given_still_wins_and_a_wrong_one_is_named() {
    let cwd = empty_dir("builtin-path");
    let cradle = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml");
    let text = std::fs::read_to_string(cradle).unwrap().replacen(
        "name = \"cradle\"",
        "name = \"cradle-copy\"",
        1,
    );
    std::fs::write(cwd.join("copy.toml"), text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_touchfit"))
        .current_dir(&cwd)
        .args(["run", "copy.toml", "--out", "out", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["task"], "cradle-copy", "{r}");

    let out = Command::new(env!("CARGO_BIN_EXE_touchfit"))
        .current_dir(&cwd)
        .args(["demo", "--task", "nope.toml"])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(e.contains("nope.toml") && e.contains("built-in"), "{e}");
    let _ = std::fs::remove_dir_all(&cwd);
}
