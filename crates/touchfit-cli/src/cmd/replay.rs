//! `touchfit replay RUN_DIR --rrd FILE`: the 3D recording of a finished run, built from its
//! output folder (log.csv, truth.csv, report.json) by the code `touchfit run --rrd` uses
//! (see `crate::replay`). Both need the binary built with the `rerun` feature; without it
//! they stop with an error that says how to build one.

use crate::task_file::TaskFile;
use anyhow::{bail, Result};
use clap::Args;
use serde::Serialize;
use std::path::{Path, PathBuf};
use touchfit::task::{LoadedTask, Task, Truth};
use touchfit_lab::LabError;

/// Arguments of `touchfit replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// A run's output folder (`touchfit run --out`): report.json, log.csv, truth.csv.
    pub run_dir: PathBuf,
    /// The .rrd file to write (open it with `rerun FILE.rrd`).
    #[arg(long, value_name = "FILE")]
    pub rrd: PathBuf,
    /// The task file the run was made from (default: the built-in cradle task).
    #[arg(long)]
    pub task: Option<PathBuf>,
    /// Print what was written as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// What a recording holds, for `--json` and the summary line.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplaySummary {
    /// The .rrd file.
    pub rrd: PathBuf,
    /// Entity paths logged.
    pub entities: Vec<String>,
    /// Time points of the arm.
    pub frames: usize,
}

/// The error of a binary built without the `rerun` feature.
pub const NO_RERUN: &str = "this touchfit was built without the `rerun` feature, so it cannot \
    write .rrd recordings; build it with `cargo build --release -p touchfit-cli --features rerun` \
    (or `cargo install --path crates/touchfit-cli --features rerun`)";

/// Fails (before any work) when the binary cannot write a recording.
pub fn require_rerun() -> Result<()> {
    if cfg!(feature = "rerun") {
        Ok(())
    } else {
        bail!("{NO_RERUN}")
    }
}

/// Writes the recording of the run in `dir` (made from `task`) to `rrd`.
#[cfg(feature = "rerun")]
pub fn write_rrd(task: &Task, truth: &Truth, dir: &Path, rrd: &Path) -> Result<ReplaySummary> {
    let r = crate::replay::record_run_dir(task, truth, dir, rrd)?;
    Ok(ReplaySummary {
        rrd: r.rrd,
        entities: r.entities,
        frames: r.frames,
    })
}

/// Without the `rerun` feature: the error that says how to build a binary with it.
#[cfg(not(feature = "rerun"))]
pub fn write_rrd(_task: &Task, _truth: &Truth, _dir: &Path, _rrd: &Path) -> Result<ReplaySummary> {
    bail!("{NO_RERUN}")
}

/// Runs the command.
pub fn run(a: &ReplayArgs) -> Result<()> {
    require_rerun()?;
    let LoadedTask { task, truth } = TaskFile::read(a.task.as_deref())?.load()?;
    let truth = truth.ok_or_else(|| LabError::NoTruth {
        task: task.name.clone(),
    })?;
    let s = write_rrd(&task, &truth, &a.run_dir, &a.rrd)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&s)?);
    } else {
        println!(
            "wrote {} ({} entities, {} arm frames); view it with `rerun {}`",
            s.rrd.display(),
            s.entities.len(),
            s.frames,
            s.rrd.display()
        );
    }
    Ok(())
}
