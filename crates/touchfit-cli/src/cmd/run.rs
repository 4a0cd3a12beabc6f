//! `touchfit run`: one simulated assembly of a task, with report, logs and plots.

use crate::plots::{self, Outline, OutlineStyle};
use crate::task_file::TaskFile;
use anyhow::{Context, Result};
use clap::Args;
use std::path::{Path, PathBuf};
use touchfit::task::{LoadedTask, Task};
use touchfit_lab::{LabError, RunOptions, RunOutcome};

/// Arguments of `touchfit run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The task file (TOML), e.g. tasks/cradle.toml (default: the built-in cradle task).
    pub task: Option<PathBuf>,
    /// Run on the nominal x_wb throughout (no estimation).
    #[arg(long)]
    pub no_estimation: bool,
    /// Seed of the simulator's sensor noise (default: the task's truth.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output folder for report.json, log.csv, truth.csv, forces.png, topview.png.
    #[arg(long, default_value = "out/run")]
    pub out: PathBuf,
    /// Put B at this scenario of the task's `[[truth.scenarios]]` instead of `[truth].x_wb`.
    #[arg(long)]
    pub scenario: Option<String>,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// The simulated plant: ideal, realistic, or a plant profile TOML file (default: the
    /// task's `[truth] plant`, else realistic).
    #[arg(long)]
    pub plant: Option<String>,
    /// The physics engine: rapier (default), rapier-chain (rapier with the arm's own chain
    /// dynamics stepping free space, docs/sim.md) or mujoco (a binary built with
    /// `--features mujoco`, see docs/engines.md).
    #[arg(long, default_value = "rapier")]
    pub engine: String,
    /// What a rejected estimate leads to: `recovering` (the task's recovery, if the step
    /// names one) or `dissertation` (the task's main sequence only; the run ends)
    #[arg(long, default_value = "recovering")]
    pub strategy: touchfit::task::Strategy,
    /// Also write a 3D recording of the run for the Rerun viewer (`rerun FILE.rrd`); needs a
    /// binary built with the `rerun` feature.
    #[arg(long, value_name = "FILE")]
    pub rrd: Option<PathBuf>,
    /// Run trial `--trial` of the sweep in this folder again, with its logs: B where that
    /// trial drew it and the simulator's seed it drew (its sweep-args.json says how; the task
    /// file, plant and engine must be the sweep's). The run is the sweep's to the last digit.
    #[arg(long, value_name = "DIR", requires = "trial", conflicts_with_all = ["scenario", "seed"])]
    pub from_sweep: Option<PathBuf>,
    /// The trial of `--from-sweep` to run (0-based, as in sweep.csv's `trial`).
    #[arg(long, requires = "from_sweep")]
    pub trial: Option<usize>,
}

/// B's true pose and the simulator's seed of trial `trial` of the sweep in `dir`, checked to
/// be a sweep of `file` on `plant` and `engine`.
fn sweep_trial(
    dir: &Path,
    trial: usize,
    file: &TaskFile,
    task: &Task,
    plant: &touchfit_lab::PlantProfile,
    engine: &str,
) -> Result<(touchfit::math::Pose, u64)> {
    let args = dir.join("sweep-args.json");
    let text = std::fs::read_to_string(&args)
        .with_context(|| format!("--from-sweep: reading {}", args.display()))?;
    let meta: touchfit_lab::sweep::SweepMeta = serde_json::from_str(&text).with_context(|| {
        format!(
            "--from-sweep: {} is not a sweep's arguments",
            args.display()
        )
    })?;
    if let Some(sha) = &meta.task_sha256 {
        let ours = file.sha256();
        if *sha != ours {
            anyhow::bail!(
                "--from-sweep: the sweep in {} ran another task file ({}, SHA-256 {}...) than {} \
                 ({}...)",
                dir.display(),
                meta.task_file.as_deref().unwrap_or("unrecorded"),
                &sha[..sha.len().min(12)],
                file.origin,
                &ours[..12]
            );
        }
    }
    if let Some(p) = &meta.plant {
        let ours = crate::cmd::sweep::plant_id(plant);
        if *p != ours {
            anyhow::bail!(
                "--from-sweep: the sweep in {} ran the plant `{p}`, this run `{ours}` (give \
                 --plant as the sweep had it)",
                dir.display()
            );
        }
    }
    let theirs = meta.engine.as_deref().unwrap_or("rapier");
    if theirs != engine {
        anyhow::bail!(
            "--from-sweep: the sweep in {} ran on {theirs}, this run on {engine} (give \
             --engine {theirs})",
            dir.display()
        );
    }
    let d = meta.draw(trial).ok_or_else(|| {
        anyhow::anyhow!(
            "--trial {trial}: the sweep in {} has trials 0 to {}",
            dir.display(),
            meta.trials.saturating_sub(1)
        )
    })?;
    Ok((
        touchfit_lab::sweep::true_pose(&task.x_wb_nominal, &d),
        d.sim_seed,
    ))
}

/// Writes a run's report.json, forces.png and topview.png into `dir` (its logs are there
/// already, written as it ran).
///
/// report.json comes last, atomically, and then the folder's `INCOMPLETE` marker goes: a
/// report.json is always the complete report of the logs beside it.
pub fn write_run_files(task: &Task, o: &RunOutcome, dir: &Path) -> Result<()> {
    write_plots(task, o, dir)?;
    touchfit_lab::files::finish_run_dir(dir, &serde_json::to_string_pretty(&o.report)?)?;
    Ok(())
}

fn write_plots(task: &Task, o: &RunOutcome, dir: &Path) -> Result<()> {
    if !o.forces.is_empty() {
        plots::forces_png(
            &dir.join("forces.png"),
            &o.forces,
            &o.spans,
            &format!("{}: estimated end-effector force (Eq. 22)", task.name),
        )?;
    }
    let pieces: Vec<Vec<[f64; 3]>> = task
        .fixed
        .pieces
        .iter()
        .map(|p| p.vertices().iter().map(|v| [v.x, v.y, v.z]).collect())
        .collect();
    let outline = |label: &str, x_wb, style| Outline {
        label: label.into(),
        polygon: plots::footprint(&pieces, x_wb),
        style,
    };
    let mut outlines = vec![
        outline("nominal", &task.x_wb_nominal, OutlineStyle::Nominal),
        outline("true", &o.x_wb_true, OutlineStyle::True),
    ];
    if o.report.estimation {
        outlines.push(outline(
            "estimated",
            &o.execution.x_wb_final,
            OutlineStyle::Estimated,
        ));
    }
    let points: Vec<[f64; 2]> = o
        .execution
        .updates
        .iter()
        .flat_map(|u| u.contact_points.iter().map(|p| [p.x, p.y]))
        .collect();
    plots::topview_png(
        &dir.join("topview.png"),
        &outlines,
        &points,
        &format!("{}: B from above", task.name),
    )
}

/// Runs the command.
pub fn run(a: &RunArgs) -> Result<()> {
    if a.rrd.is_some() {
        // Before the run: a binary without the feature says so at once.
        crate::cmd::replay::require_rerun().context("--rrd")?;
    }
    let file = TaskFile::read(a.task.as_deref())?;
    let LoadedTask { task, truth } = file.load()?;
    let truth = truth
        .ok_or_else(|| LabError::NoTruth {
            task: task.name.clone(),
        })
        .with_context(|| file.origin.clone())?;
    let plant = touchfit_lab::PlantProfile::resolve(a.plant.as_deref(), truth.plant.as_ref())
        .context("--plant")?;
    let mut seed = a.seed.unwrap_or(truth.seed);
    let x_wb_true = match &a.scenario {
        None if a.from_sweep.is_some() => {
            let dir = a.from_sweep.as_deref().expect("checked");
            let trial = a.trial.expect("clap requires --trial with --from-sweep");
            let (x_wb, sim_seed) = sweep_trial(dir, trial, &file, &task, &plant, &a.engine)?;
            seed = sim_seed;
            Some(x_wb)
        }
        None => None,
        Some(name) => match truth.scenarios.iter().find(|s| &s.name == name) {
            Some(s) => Some(s.x_wb),
            None => {
                let known: Vec<&str> = truth.scenarios.iter().map(|s| s.name.as_str()).collect();
                return Err(LabError::UnknownScenario {
                    task: task.name.clone(),
                    name: name.clone(),
                    known: if known.is_empty() {
                        "none".into()
                    } else {
                        known.join(", ")
                    },
                })
                .context("--scenario");
            }
        },
    };
    let opts = RunOptions {
        estimation: !a.no_estimation,
        seed,
        x_wb_true,
        logs: Some(a.out.clone()),
        plant,
        engine: crate::engine::engine(&a.engine)?,
        strategy: a.strategy,
    };
    let o = touchfit_lab::run(&task, &truth, &opts)?;
    write_run_files(&task, &o, &a.out)?;
    // From the files just written: the same path as `touchfit replay`.
    let replay = match &a.rrd {
        Some(rrd) => Some(crate::cmd::replay::write_rrd(&task, &truth, &a.out, rrd)?),
        None => None,
    };
    if let Some(f) = o.failure.as_ref().filter(|f| f.is_non_finite()) {
        // Not an outcome: the run's numbers stopped meaning anything. report.json says so
        // (failure_kind `non-finite`) and the exit is non-zero.
        anyhow::bail!(
            "task {}: the run ended on a non-finite number ({f}); see {}",
            task.name,
            a.out.join("report.json").display()
        );
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&o.report)?);
        return Ok(());
    }
    let r = &o.report;
    let verdict = match (&o.seat, o.seated) {
        (None, _) => "UNSCORED (the task has no [goal]: nothing to score against)",
        (Some(_), true) => "SEATED",
        (Some(_), false) => "not seated",
    };
    println!(
        "task {} (estimation {}): {verdict}",
        task.name, !a.no_estimation,
    );
    if let Some(f) = &r.failure {
        println!("  failure: {f}");
    }
    for rec in &r.recoveries {
        let what = match rec.cause_kind {
            "jammed-insertion" => "jammed",
            "unreachable" => "was out of reach",
            _ => "had its estimate rejected",
        };
        println!(
            "  recovered: `{}` {what} ({}), so the run took recovery `{}`: {}",
            rec.step, rec.cause_kind, rec.recovery, rec.cause
        );
    }
    let b = &r.belief;
    match (b.seated, b.confidence, &b.doubt) {
        (true, Some(c), _) => println!("  the run believes A seated (confidence {c:.3})"),
        (true, None, _) => println!("  the run believes A seated (nothing estimated)"),
        (false, _, Some(d)) => println!("  the run believes A not seated: {d}"),
        (false, _, None) => println!("  the run believes A not seated"),
    }
    println!(
        "  initial error {:.1} mm / {:.1} deg, final estimate error {:.2} mm / {:.2} deg, peak contact force {:.1} N",
        r.initial_error_m * 1e3,
        r.initial_error_deg,
        r.final_error_m * 1e3,
        r.final_error_deg,
        r.peak_force_n
    );
    for s in &o.execution.steps {
        println!(
            "  {:<16} {:>6.2} s {:>6} ticks  {}",
            s.name,
            s.t_end - s.t_start,
            s.samples,
            s.stop.name()
        );
    }
    println!(
        "  wrote {}/report.json, log.csv, truth.csv, forces.png, topview.png",
        a.out.display()
    );
    if let Some(s) = replay {
        println!(
            "  wrote {} ({} entities); view it with `rerun {}`",
            s.rrd.display(),
            s.entities.len(),
            s.rrd.display()
        );
    }
    Ok(())
}
