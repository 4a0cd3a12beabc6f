//! Machine-readable output: every command (but `completions`, whose output is a script)
//! takes `--json`; `touchfit completions SHELL` prints a completion script.

use std::process::{Command, Output};

fn touchfit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_touchfit"))
        .args(args)
        .output()
        .expect("the touchfit binary runs")
}

fn stdout_of(args: &[&str]) -> String {
    let out = touchfit(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The subcommands listed under "Commands:" in `help` output.
fn commands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

/// Every leaf command below `path`, with its `--help` text.
fn leaves(path: Vec<String>, out: &mut Vec<(Vec<String>, String)>) {
    let mut args: Vec<&str> = path.iter().map(String::as_str).collect();
    args.push("--help");
    let help = stdout_of(&args);
    let subs = commands(&help);
    if subs.is_empty() {
        out.push((path, help));
        return;
    }
    for s in subs {
        let mut p = path.clone();
        p.push(s);
        leaves(p, out);
    }
}

#[test]
fn every_command_but_completions_takes_json() {
    let mut all = Vec::new();
    leaves(Vec::new(), &mut all);
    let names: Vec<String> = all.iter().map(|(p, _)| p.join(" ")).collect();
    for expected in [
        "demo",
        "sweep",
        "sweep-merge",
        "kinematics-demo",
        "completions",
    ] {
        assert!(
            names.iter().any(|n| n == expected),
            "{expected} not in {names:?}"
        );
    }
    for (path, help) in &all {
        if path.first().map(String::as_str) == Some("completions") {
            continue;
        }
        assert!(
            help.contains("--json"),
            "touchfit {} has no --json",
            path.join(" ")
        );
    }
}

#[test]
fn kinematics_demo_json_holds_the_three_sections() {
    let v: serde_json::Value =
        serde_json::from_str(&stdout_of(&["kinematics-demo", "--reps", "1", "--json"])).unwrap();
    let fk = v["fk"].as_array().unwrap();
    assert_eq!(fk.len(), 4);
    // Zero configuration: straight up at l1 + l2 + l3 = 0.91 m.
    assert_eq!(fk[0]["name"], "zero");
    assert!(
        (fk[0]["position_m"][2].as_f64().unwrap() - 0.91).abs() < 1e-9,
        "{}",
        fk[0]
    );
    let branches = v["ik"]["branches"].as_array().unwrap();
    assert_eq!(branches.iter().filter(|b| b["is_input"] == true).count(), 1);
    for b in branches {
        assert!(b["pose_error"].as_f64().unwrap() < 1e-9, "{b}");
    }
    let searches = v["path"]["searches"].as_array().unwrap();
    let names: Vec<&str> = searches
        .iter()
        .map(|s| s["search"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "exhaustive",
            "local-fig6",
            "refined-fig8",
            "local",
            "refined"
        ]
    );
    let knots = v["path"]["knots"].as_u64().unwrap();
    assert_eq!(
        searches[0]["ik_evaluations"].as_u64().unwrap(),
        (knots - 1) * 561
    );
}

#[test]
fn completions_print_a_script_that_knows_the_commands() {
    let bash = stdout_of(&["completions", "bash"]);
    assert!(
        bash.contains("_touchfit()"),
        "{}",
        &bash[..bash.len().min(400)]
    );
    assert!(bash.contains("complete -F _touchfit"), "no complete line");
    for word in ["sweep-merge", "--shard", "kinematics-demo", "--json"] {
        assert!(bash.contains(word), "bash completion lacks {word}");
    }
    assert!(stdout_of(&["completions", "zsh"]).starts_with("#compdef touchfit"));
    assert!(stdout_of(&["completions", "fish"]).contains("complete -c touchfit"));
    let out = touchfit(&["completions", "tcsh"]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && e.contains("tcsh") && e.contains("bash"),
        "{e}"
    );
}
