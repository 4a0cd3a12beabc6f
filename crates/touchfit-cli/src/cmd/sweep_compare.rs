//! `touchfit sweep-compare A B`: two sweeps of the same seeded trials (same task file, seed
//! and ranges), run on two engines or plants, compared trial by trial: how often the seated
//! verdicts agree, and every disagreement; with `--explain`, each disagreeing trial is run
//! again on both worlds and the first step at which the runs part is named.

use crate::cmd::sweep::plant_id;
use crate::task_file::{TaskFile, BUILTIN_NAME};
use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::PathBuf;
use touchfit::task::LoadedTask;
use touchfit_lab::sweep::{compare_verdicts, divergence, draw_of, read_shard, Agreement, ShardDir};
use touchfit_lab::{LabError, PlantProfile};

/// Arguments of `touchfit sweep-compare`.
#[derive(Debug, Args)]
pub struct SweepCompareArgs {
    /// The first sweep's --out folder (sweep-args.json, sweep.csv, sweep.json).
    pub a: PathBuf,
    /// The second sweep's --out folder.
    pub b: PathBuf,
    /// Run each disagreeing trial again on both worlds and name the step where the runs
    /// part (needs the task file the sweeps were run from, at the path they recorded, or
    /// --task).
    #[arg(long)]
    pub explain: bool,
    /// The task file both sweeps ran (default: the path sweep-args.json records); its
    /// SHA-256 must be the recorded one.
    #[arg(long)]
    pub task: Option<PathBuf>,
    /// Print the comparison as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command.
pub fn run(a: &SweepCompareArgs) -> Result<()> {
    let (sa, sb) = (read_shard(&a.a)?, read_shard(&a.b)?);
    let mut agreement = compare_verdicts(&sa, &sb)?;
    if agreement.trials == 0 {
        bail!(
            "{} and {} have no trial in common: nothing to compare",
            a.a.display(),
            a.b.display()
        );
    }
    if a.explain && !agreement.disagreements.is_empty() {
        explain(a, &sa, &sb, &mut agreement)?;
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&agreement)?);
    } else {
        print_agreement(&agreement);
    }
    Ok(())
}

/// The plant a sweep recorded, resolved again (a plant file must be given by path: the
/// record keeps its name and digest only).
fn plant_of(s: &ShardDir) -> Result<PlantProfile> {
    let recorded = s.meta.plant_or_ideal();
    let name = recorded.split(" (").next().unwrap_or(recorded);
    let plant = PlantProfile::from_arg(name).with_context(|| {
        format!(
            "{}: cannot resolve the recorded plant `{recorded}` again",
            s.dir.display()
        )
    })?;
    if plant_id(&plant) != recorded {
        bail!(
            "{}: the plant `{recorded}` is not the built-in `{name}` of this touchfit: it cannot \
             be re-run here",
            s.dir.display()
        );
    }
    Ok(plant)
}

fn explain(
    a: &SweepCompareArgs,
    sa: &ShardDir,
    sb: &ShardDir,
    agreement: &mut Agreement,
) -> Result<()> {
    let path = match (&a.task, &sa.meta.task_file) {
        (Some(p), _) => Some(p.clone()),
        (None, Some(f)) if f == BUILTIN_NAME => None,
        (None, Some(f)) => Some(PathBuf::from(f)),
        (None, None) => bail!("--explain: the sweeps recorded no task file; give it with --task"),
    };
    let file = TaskFile::read(path.as_deref())?;
    if sa
        .meta
        .task_sha256
        .as_deref()
        .is_some_and(|s| s != file.sha256())
    {
        bail!(
            "--explain: {} is not the task file the sweeps ran (its SHA-256 differs from \
             the recorded one)",
            file.origin
        );
    }
    let LoadedTask { task, truth } = file.load()?;
    let truth = truth
        .ok_or_else(|| LabError::NoTruth {
            task: task.name.clone(),
        })
        .with_context(|| file.origin.clone())?;
    let engines = [
        crate::engine::engine(sa.meta.engine_or_rapier())?,
        crate::engine::engine(sb.meta.engine_or_rapier())?,
    ];
    let plants = [plant_of(sa)?, plant_of(sb)?];
    let rows: std::collections::BTreeMap<usize, _> = sa.rows.iter().map(|r| (r.trial, r)).collect();
    for d in &mut agreement.disagreements {
        let row = rows[&d.trial];
        let div = divergence(
            &task,
            &truth,
            &draw_of(row),
            d.estimation,
            [(&engines[0], &plants[0]), (&engines[1], &plants[1])],
        )
        .with_context(|| format!("--explain: trial {}", d.trial))?;
        d.diverged = Some(div);
    }
    Ok(())
}

fn percent(k: usize, n: usize) -> f64 {
    100.0 * k as f64 / n.max(1) as f64
}

fn print_agreement(g: &Agreement) {
    println!(
        "{} trials on both sides: A = {}, B = {}",
        g.trials, g.sides[0], g.sides[1]
    );
    println!(
        "seated verdicts agree: with estimation {} of {} ({:.1} %), without {} of {} ({:.1} %)",
        g.agree_estimation,
        g.trials,
        percent(g.agree_estimation, g.trials),
        g.agree_nominal,
        g.trials,
        percent(g.agree_nominal, g.trials)
    );
    if g.disagreements.is_empty() {
        return;
    }
    println!("\n| trial | mode | B offset (mm) | B turn (deg) | A | B | parted at | how |");
    println!("|---|---|---|---|---|---|---|---|");
    let verdict = |seated: bool, failure: &str| {
        if seated {
            "seated".to_string()
        } else {
            failure.to_string()
        }
    };
    for d in &g.disagreements {
        let (at, how) = d
            .diverged
            .as_ref()
            .map_or(("-".to_string(), "-".to_string()), |v| {
                (
                    v.step.clone().unwrap_or_else(|| "release".into()),
                    v.what.clone(),
                )
            });
        println!(
            "| {} | {} | {:.1}, {:.1} | {:.1} | {} | {} | {at} | {how} |",
            d.trial,
            if d.estimation {
                "estimation"
            } else {
                "nominal"
            },
            d.dx_m * 1e3,
            d.dy_m * 1e3,
            d.angle_deg,
            verdict(d.seated[0], &d.failure[0]),
            verdict(d.seated[1], &d.failure[1]),
        );
    }
}
