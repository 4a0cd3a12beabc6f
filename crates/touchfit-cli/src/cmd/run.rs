//! `touchfit run`: one simulated assembly of a task, with report, log and plots.

use crate::assembly::{run_once, RunOptions};
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;
use touchfit::TaskSpec;

/// Arguments of `touchfit run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The task file (TOML), e.g. tasks/cradle.toml.
    pub task: PathBuf,
    /// Run on the nominal x_wb throughout (no estimation).
    #[arg(long)]
    pub no_estimation: bool,
    /// Seed of the simulator's sensor noise (default: the task's truth.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output folder for report.json, log.csv, forces.png, topview.png.
    #[arg(long, default_value = "out/run")]
    pub out: PathBuf,
    /// Put B at this scenario of the task's `[[truth.scenarios]]` instead of `[truth].x_wb`.
    #[arg(long)]
    pub scenario: Option<String>,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command.
pub fn run(a: &RunArgs) -> Result<()> {
    let task = TaskSpec::from_file(&a.task)?;
    let seed = a
        .seed
        .unwrap_or_else(|| task.truth.as_ref().map_or(0, |t| t.seed));
    let x_wb_true = match &a.scenario {
        None => None,
        Some(name) => {
            let scenarios = task.truth.as_ref().map_or(&[][..], |t| &t.scenarios[..]);
            match scenarios.iter().find(|s| &s.name == name) {
                Some(s) => Some(s.x_wb),
                None => anyhow::bail!(
                    "--scenario: task {} has no scenario `{name}` (it has: {})",
                    task.name,
                    if scenarios.is_empty() {
                        "none".to_string()
                    } else {
                        scenarios
                            .iter()
                            .map(|s| s.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    }
                ),
            }
        }
    };
    let o = run_once(
        &task,
        &RunOptions {
            estimation: !a.no_estimation,
            seed,
            x_wb_true,
            out: Some(a.out.clone()),
        },
    )?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&o.report)?);
    } else {
        let r = &o.report;
        println!(
            "task {} (estimation {}): {}",
            task.name,
            !a.no_estimation,
            if o.success { "SEATED" } else { "not seated" }
        );
        if let Some(f) = r["failure"].as_str() {
            println!("  failure: {f}");
        }
        println!(
            "  initial error {:.1} mm / {:.1} deg, final estimate error {:.2} mm / {:.2} deg, peak contact force {:.1} N",
            r["initial_error_m"].as_f64().unwrap_or(f64::NAN) * 1e3,
            r["initial_error_deg"].as_f64().unwrap_or(f64::NAN),
            r["final_error_m"].as_f64().unwrap_or(f64::NAN) * 1e3,
            r["final_error_deg"].as_f64().unwrap_or(f64::NAN),
            r["peak_force_n"].as_f64().unwrap_or(f64::NAN)
        );
        for s in o.execution.steps.iter() {
            println!(
                "  {:<16} {:>6.2} s {:>6} ticks  {}",
                s.name,
                s.t_end - s.t_start,
                s.samples,
                s.stop_reason
            );
        }
        println!(
            "  wrote {}/report.json, log.csv, truth.csv, forces.png, topview.png",
            a.out.display()
        );
    }
    Ok(())
}
