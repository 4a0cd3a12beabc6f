//! `touchfit bench --section`: only the sections asked for run, their rows keep their names,
//! and an unknown section is refused naming the ones there are.

use std::process::{Command, Output};

fn touchfit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_touchfit"))
        .args(args)
        .output()
        .expect("the touchfit binary runs")
}

/// `touchfit bench ARGS` that must succeed, its JSON parsed.
fn bench_json(args: &[&str]) -> serde_json::Value {
    let out = touchfit(&[&["bench"], args].concat());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

#[test]
fn only_the_sections_asked_for_run() {
    let v = bench_json(&[
        "--quick",
        "--json",
        "--section",
        "path",
        "--section",
        "geometry",
    ]);
    let rows = v["rows"].as_array().expect("rows");
    let sections: std::collections::BTreeSet<&str> = rows
        .iter()
        .map(|r| r["section"].as_str().expect("a section name"))
        .collect();
    assert_eq!(
        sections.into_iter().collect::<Vec<_>>(),
        ["geometry", "path"],
        "{v}"
    );
    // Row names are stable over time (figures are compared across builds by name).
    let names: Vec<&str> = rows.iter().filter_map(|r| r["name"].as_str()).collect();
    for name in [
        "convert+time+spline, Refined search",
        "singularity check (Eqs. 26-29) alone",
        "spline fit, joint + tool-plate limits",
    ] {
        assert!(names.contains(&name), "no row {name:?} in {names:?}");
    }
    for r in rows {
        let value = r["value"].as_f64().expect("a number");
        assert!(value.is_finite() && value >= 0.0, "{r}");
    }
}

#[test]
fn an_unknown_section_is_refused_by_name() {
    let out = touchfit(&["bench", "--quick", "--section", "warp-drive"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("warp-drive") && err.contains("kinematics") && err.contains("assembly"),
        "{err}"
    );
}

#[test]
fn the_assembly_section_measures_the_ideal_and_the_realistic_plant() {
    let v = bench_json(&["--quick", "--json", "--section", "assembly"]);
    let rows = v["rows"].as_array().expect("rows");
    // The ideal plant's rows keep their first names; the realistic plant's (the sweeps'
    // default) say so.
    for name in [
        "cradle assembly wall time, with estimation",
        "cradle assembly wall time, without estimation",
        "sweep throughput (cradle, 7 cm / 30 deg)",
        "cradle assembly wall time, with estimation, realistic plant",
        "cradle assembly wall time, without estimation, realistic plant",
        "sweep throughput (cradle, 7 cm / 30 deg), realistic plant",
        "cradle run pair wall time (with and without estimation)",
        "cradle run pair wall time (with and without estimation), realistic plant",
        // The engine rapier-chain beside rapier, on both plants.
        "cradle assembly wall time, with estimation, realistic plant, chain dynamics in free space",
        "sweep throughput (cradle, 7 cm / 30 deg), realistic plant, chain dynamics in free space",
        "cradle assembly wall time, with estimation, ideal plant, chain dynamics in free space",
        "sweep throughput (cradle, 7 cm / 30 deg), ideal plant, chain dynamics in free space",
    ] {
        let row = rows
            .iter()
            .find(|r| r["name"] == name)
            .unwrap_or_else(|| panic!("no row {name:?} in {v}"));
        let value = row["value"].as_f64().expect("a number");
        assert!(value.is_finite() && value > 0.0, "{row}");
        let note = row["note"].as_str().expect("a note");
        let plant = if name.contains("realistic") {
            "realistic plant"
        } else {
            "ideal plant"
        };
        assert!(note.contains(plant), "{row}");
        if name.contains("pair") {
            // The second run replays a shared beginning of thousands of ticks.
            let shared: usize = note
                .split("the first one's ")
                .nth(1)
                .and_then(|t| t.split(' ').next())
                .and_then(|n| n.parse().ok())
                .unwrap_or_else(|| panic!("no shared ticks in {note:?}"));
            assert!(shared > 5_000, "{row}");
        }
        if name.contains("chain dynamics") {
            assert!(note.contains("rapier-chain"), "{row}");
        }
    }
}

#[test]
fn the_sim_section_measures_the_chain_beside_rapier() {
    let v = bench_json(&["--quick", "--json", "--section", "sim"]);
    let rows = v["rows"].as_array().expect("rows");
    let value = |name: &str| {
        rows.iter()
            .find(|r| r["name"] == name)
            .and_then(|r| r["value"].as_f64())
            .unwrap_or_else(|| panic!("no row {name:?} in {v}"))
    };
    for (rapier, chain) in [
        (
            "real-time factor: free space",
            "real-time factor: free space, chain dynamics",
        ),
        (
            "real-time factor: free space, realistic plant",
            "real-time factor: free space, realistic plant, chain dynamics",
        ),
        (
            "real-time factor: peg end in a 36-slab cradle groove",
            "real-time factor: peg end in a 36-slab cradle groove, chain dynamics in free space",
        ),
    ] {
        assert!(value(rapier) > 0.0 && value(chain) > 0.0);
    }
}
