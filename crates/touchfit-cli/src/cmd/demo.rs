//! `touchfit demo`: the main job. The dissertation's table of Chapter 5 reproduced in the
//! simulator: each of the task's scenarios (for the cradle, the three experiments, Eqs. 68,
//! 71 and 74, as the true pose of B) assembled with and without estimation, scored from the
//! simulator's truth, printed as a table beside what the dissertation reported, and written
//! to `OUT/demo.json` and `OUT/demo.md` with every run's report, logs and plots in
//! `OUT/<scenario>-<estimation|nominal>/`.

use crate::assembly::{run_once, RunOptions};
use anyhow::{bail, Context, Result};
use clap::Args;
use rayon::prelude::*;
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;
use touchfit::{Pose, Reported, TaskSpec};

/// Arguments of `touchfit demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// The task file; its `[[truth.scenarios]]` are the rows of the table.
    #[arg(long, default_value = "tasks/cradle.toml")]
    pub task: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// Simulations run at once (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Seed of the simulator's sensor noise (default: the task's truth.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Print demo.json's content on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// One cell of the table: a scenario run with or without estimation.
#[derive(Debug, Clone)]
pub struct DemoRun {
    /// Scenario name.
    pub scenario: String,
    /// Estimation on?
    pub estimation: bool,
    /// Seated (from the simulator's truth)?
    pub seated: bool,
    /// The run's report (report.json).
    pub report: Value,
}

/// A row of the table.
#[derive(Debug, Clone)]
pub struct DemoRow {
    /// Scenario name.
    pub name: String,
    /// Where the scenario comes from.
    pub source: String,
    /// What the source reported.
    pub reported: Option<Reported>,
    /// Without estimation.
    pub nominal: DemoRun,
    /// With estimation.
    pub estimation: DemoRun,
}

/// Runs every scenario of `task` with and without estimation, `jobs` at a time. A task
/// without scenarios gives one row for its `[truth]` pose. Writes each run's output under
/// `out` when given.
pub fn run_scenarios(
    task: &TaskSpec,
    seed: u64,
    jobs: usize,
    out: Option<&Path>,
) -> Result<Vec<DemoRow>> {
    let truth = task
        .truth
        .as_ref()
        .context("the task has no [truth] section: nothing to simulate")?;
    let scenarios: Vec<(String, String, Option<Reported>, Pose)> = if truth.scenarios.is_empty() {
        vec![("truth".into(), "[truth].x_wb".into(), None, truth.x_wb)]
    } else {
        truth
            .scenarios
            .iter()
            .map(|s| (s.name.clone(), s.source.clone(), s.reported, s.x_wb))
            .collect()
    };
    let cells: Vec<(usize, bool)> = (0..scenarios.len())
        .flat_map(|i| [(i, true), (i, false)])
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .context("cannot start the worker threads")?;
    let runs: Vec<Result<DemoRun>> = pool.install(|| {
        cells
            .par_iter()
            .map(|&(i, estimation)| {
                let (name, _, _, x_wb) = &scenarios[i];
                let dir = out.map(|o| {
                    o.join(format!(
                        "{name}-{}",
                        if estimation { "estimation" } else { "nominal" }
                    ))
                });
                let o = run_once(
                    task,
                    &RunOptions {
                        estimation,
                        seed,
                        x_wb_true: Some(*x_wb),
                        out: dir,
                    },
                )
                .with_context(|| {
                    format!(
                        "scenario `{name}` {} estimation",
                        if estimation { "with" } else { "without" }
                    )
                })?;
                Ok(DemoRun {
                    scenario: name.clone(),
                    estimation,
                    seated: o.success,
                    report: o.report,
                })
            })
            .collect()
    });
    let mut runs = runs.into_iter().collect::<Result<Vec<_>>>()?;
    let mut rows = Vec::with_capacity(scenarios.len());
    for (name, source, reported, _) in scenarios {
        let take = |runs: &mut Vec<DemoRun>, est: bool| {
            let k = runs
                .iter()
                .position(|r| r.scenario == name && r.estimation == est)
                .expect("every cell ran");
            runs.remove(k)
        };
        let estimation = take(&mut runs, true);
        let nominal = take(&mut runs, false);
        rows.push(DemoRow {
            name,
            source,
            reported,
            nominal,
            estimation,
        });
    }
    Ok(rows)
}

fn num(v: &Value, k: &str) -> f64 {
    v[k].as_f64().unwrap_or(f64::NAN)
}

/// The standard deviations of the last estimate of each DOF (name -> sigma).
fn final_sigmas(report: &Value) -> serde_json::Map<String, Value> {
    let mut m = serde_json::Map::new();
    if let Some(es) = report["estimates"].as_array() {
        for e in es {
            if let Some(s) = e["sigma"].as_object() {
                for (k, v) in s {
                    m.insert(
                        format!("{k} ({})", e["step"].as_str().unwrap_or("?")),
                        v.clone(),
                    );
                }
            }
        }
    }
    m
}

fn yes(b: bool) -> &'static str {
    if b {
        "seated"
    } else {
        "not seated"
    }
}

/// The table as Markdown.
pub fn table_markdown(task: &TaskSpec, rows: &[DemoRow]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| scenario | initial error of B | without estimation | reported | with estimation | reported | final estimate error | peak force (with) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for r in rows {
        let e = &r.estimation.report;
        let reason = |run: &DemoRun| match run.report["failure"].as_str() {
            Some(f) if !run.seated => format!(" ({f})"),
            _ => String::new(),
        };
        let _ = writeln!(
            s,
            "| {} ({}) | {:.1} mm / {:.1} deg | {}{} | {} | {}{} | {} | {:.2} mm / {:.3} deg | {:.0} N |",
            r.name,
            r.source,
            num(e, "initial_error_m") * 1e3,
            num(e, "initial_error_deg"),
            yes(r.nominal.seated),
            reason(&r.nominal),
            r.reported.map_or("-", |x| yes(x.nominal)),
            yes(r.estimation.seated),
            reason(&r.estimation),
            r.reported.map_or("-", |x| yes(x.estimation)),
            num(e, "final_error_m") * 1e3,
            num(e, "final_error_deg"),
            num(e, "peak_force_n"),
        );
    }
    let agree = rows
        .iter()
        .filter_map(|r| {
            r.reported.map(|x| {
                u32::from(x.nominal == r.nominal.seated)
                    + u32::from(x.estimation == r.estimation.seated)
            })
        })
        .sum::<u32>();
    let total = rows.iter().filter(|r| r.reported.is_some()).count() * 2;
    if total > 0 {
        let _ = writeln!(
            s,
            "\n{agree} of {total} outcomes agree with the reported ones (task `{}`).",
            task.name
        );
    }
    s
}

/// demo.json's content.
pub fn summary_json(task: &TaskSpec, seed: u64, rows: &[DemoRow], wall_s: f64) -> Value {
    let runs = |r: &DemoRun| {
        json!({
            "seated": r.seated,
            "failure": r.report["failure"],
            "initial_error_m": r.report["initial_error_m"],
            "initial_error_deg": r.report["initial_error_deg"],
            "final_error_m": r.report["final_error_m"],
            "final_error_deg": r.report["final_error_deg"],
            "sigma": final_sigmas(&r.report),
            "seat": r.report["seat"],
            "peak_force_n": r.report["peak_force_n"],
            "sim_time_s": r.report["sim_time_s"],
            "wall_time_s": r.report["wall_time_s"],
        })
    };
    json!({
        "task": task.name,
        "seed": seed,
        "wall_time_s": wall_s,
        "scenarios": rows.iter().map(|r| json!({
            "name": r.name,
            "source": r.source,
            "reported": r.reported.map(|x| json!({"nominal": x.nominal, "estimation": x.estimation})),
            "nominal": runs(&r.nominal),
            "estimation": runs(&r.estimation),
        })).collect::<Vec<_>>(),
    })
}

/// Runs the command.
pub fn run(a: &DemoArgs) -> Result<()> {
    if !a.task.exists() {
        bail!(
            "task file {} not found: run from the repository root or pass --task",
            a.task.display()
        );
    }
    let task = TaskSpec::from_file(&a.task)?;
    let seed = a
        .seed
        .unwrap_or_else(|| task.truth.as_ref().map_or(0, |t| t.seed));
    let jobs = a.jobs.unwrap_or_else(rayon::current_num_threads);
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let t0 = Instant::now();
    if !a.json {
        eprintln!(
            "touchfit demo: task `{}`, every scenario with and without estimation, {jobs} at a time",
            task.name
        );
    }
    let rows = run_scenarios(&task, seed, jobs, Some(&a.out))?;
    let wall = t0.elapsed().as_secs_f64();
    let summary = summary_json(&task, seed, &rows, wall);
    let md = table_markdown(&task, &rows);
    std::fs::write(
        a.out.join("demo.json"),
        serde_json::to_string_pretty(&summary)?,
    )
    .with_context(|| format!("cannot write {}", a.out.join("demo.json").display()))?;
    std::fs::write(a.out.join("demo.md"), &md)
        .with_context(|| format!("cannot write {}", a.out.join("demo.md").display()))?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
        return Ok(());
    }
    println!("{md}");
    for r in &rows {
        let s = final_sigmas(&r.estimation.report);
        let sig: Vec<String> = s
            .iter()
            .map(|(k, v)| {
                let v = v.as_f64().unwrap_or(f64::NAN);
                if k.starts_with("rz") {
                    format!("{k} {:.4} deg", v.to_degrees())
                } else {
                    format!("{k} {:.4} mm", v * 1e3)
                }
            })
            .collect();
        println!("{}: sigma of the estimates: {}", r.name, sig.join(", "));
    }
    println!(
        "\n{} simulated assemblies in {wall:.1} s wall time; reports, logs and plots in {}/<scenario>-<estimation|nominal>/, the table in {}/demo.md",
        rows.len() * 2,
        a.out.display(),
        a.out.display()
    );
    Ok(())
}
