//! `touchfit demo`: the main job. The dissertation's table of Chapter 5 reproduced in the
//! simulator: each of the task's scenarios (for the cradle, the three experiments, Eqs. 68,
//! 71 and 74, as the true pose of B) assembled with and without estimation, scored from the
//! simulator's truth, on the ideal plant beside the task's (or on `--plant` alone), printed
//! as a table beside what the dissertation reported, and written to `OUT/demo.json` and
//! `OUT/demo.md` with every run's report, logs and plots in
//! `OUT/<plant>/<scenario>-<estimation|nominal>/` (another engine than rapier's under
//! `OUT/<engine>/<plant>/...`; `--engine both` runs rapier and MuJoCo side by side).

use crate::cmd::run::write_run_files;
use crate::task_file::TaskFile;
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;
use std::time::Instant;
use touchfit::task::LoadedTask;
use touchfit_lab::demo::{cell_dir, demo_record, plant_dir, run_demo, table_markdown};
use touchfit_lab::{engine_dir, LabError};

/// Arguments of `touchfit demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// The task file; its `[[truth.scenarios]]` are the rows of the table (default: the
    /// cradle task built into the binary, a copy of tasks/cradle.toml).
    #[arg(long)]
    pub task: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// Simulations run at once (default: all cores).
    #[arg(long, value_parser = crate::args::count_in::<1, { touchfit_lab::MAX_JOBS }>)]
    pub jobs: Option<usize>,
    /// Seed of the simulator's sensor noise (default: the task's truth.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Print demo.json's content on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Run on this plant alone: ideal, realistic, or a plant profile TOML file (default: the
    /// ideal plant beside the task's `[truth] plant`, realistic unless the task says
    /// otherwise).
    #[arg(long)]
    pub plant: Option<String>,
    /// The physics engine: rapier (default), rapier-chain (rapier with the arm's own chain
    /// dynamics stepping free space, docs/sim.md), mujoco, or both (rapier and MuJoCo) side
    /// by side (MuJoCo needs a binary built with `--features mujoco`, see docs/engines.md).
    #[arg(long, default_value = "rapier")]
    pub engine: String,
}

/// Runs the command.
pub fn run(a: &DemoArgs) -> Result<()> {
    let file = TaskFile::read(a.task.as_deref())?;
    let LoadedTask { task, truth } = file.load()?;
    let truth = truth
        .ok_or_else(|| LabError::NoTruth {
            task: task.name.clone(),
        })
        .with_context(|| file.origin.clone())?;
    touchfit_lab::require_goal(&task).with_context(|| file.origin.clone())?;
    let seed = a.seed.unwrap_or(truth.seed);
    let jobs = a.jobs.unwrap_or_else(rayon::current_num_threads).max(1);
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let t0 = Instant::now();
    if !a.json {
        eprintln!(
            "touchfit demo: task `{}`, every scenario with and without estimation, {jobs} at a time",
            task.name
        );
    }
    let pool = touchfit_lab::worker_pool(a.jobs)?;
    // `--plant`: that plant alone. Else the ideal plant (the regression baseline) beside the
    // task's plant (`[truth] plant`, realistic by default).
    let plants = match a.plant.as_deref() {
        Some(arg) => vec![touchfit_lab::PlantProfile::from_arg(arg).context("--plant")?],
        None => {
            let task_plant = touchfit_lab::PlantProfile::resolve(None, truth.plant.as_ref())
                .with_context(|| format!("{}: truth.plant", file.origin))?;
            if matches!(task_plant, touchfit_lab::PlantProfile::Ideal) {
                vec![task_plant]
            } else {
                vec![touchfit_lab::PlantProfile::Ideal, task_plant]
            }
        }
    };
    let engines = crate::engine::engines(&a.engine)?;
    let plant_rows =
        pool.install(|| run_demo(&task, &truth, seed, Some(&a.out), &plants, &engines))?;
    for p in &plant_rows {
        for r in &p.rows {
            for (o, estimation) in [(&r.estimation, true), (&r.nominal, false)] {
                let dir = cell_dir(
                    &plant_dir(&engine_dir(&a.out, &p.engine), &p.plant),
                    &r.name,
                    estimation,
                );
                write_run_files(&task, o, &dir)?;
            }
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let record = demo_record(&task, seed, &plant_rows, wall);
    let md = table_markdown(&task, &plant_rows);
    let json_path = a.out.join("demo.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&record)?)
        .with_context(|| format!("cannot write {}", json_path.display()))?;
    std::fs::write(a.out.join("demo.md"), &md)
        .with_context(|| format!("cannot write {}", a.out.join("demo.md").display()))?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&record)?);
        return Ok(());
    }
    println!("{md}");
    for (p, s) in record.plants.iter().flat_map(|p| {
        let label = if p.engine == "rapier" {
            p.plant.clone()
        } else {
            format!("{} on {}", p.plant, p.engine)
        };
        p.scenarios.iter().map(move |s| (label.clone(), s))
    }) {
        let sig: Vec<String> = s
            .estimation
            .sigma
            .iter()
            .map(|(k, v)| {
                // Keys are "<dof> (<step>)": `rz`, or the mesh fit's `b.rx` ... `b.rz`.
                let dof = k.split_whitespace().next().unwrap_or_default();
                if dof == "rz" || dof.strip_prefix("b.").is_some_and(|d| d.starts_with('r')) {
                    format!("{k} {:.4} deg", v.to_degrees())
                } else {
                    format!("{k} {:.4} mm", v * 1e3)
                }
            })
            .collect();
        println!(
            "{} ({p}): sigma of the estimates: {}",
            s.name,
            sig.join(", ")
        );
    }
    println!(
        "\n{} simulated assemblies in {wall:.1} s wall time; reports, logs and plots in {}/[<engine>/]<plant>/<scenario>-<estimation|nominal>/, the table in {}/demo.md",
        plant_rows.iter().map(|p| p.rows.len() * 2).sum::<usize>(),
        a.out.display(),
        a.out.display()
    );
    Ok(())
}
