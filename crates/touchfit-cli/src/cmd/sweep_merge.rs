//! `touchfit sweep-merge OUT SHARD_DIR...`: the shards of a sweep run on several machines
//! (`touchfit sweep --shard K/N`) joined into the folder an unsharded run writes: sweep.csv
//! (in trial order), sweep-args.json, sweep.json and success.png. The checks (same
//! arguments, same task file, every trial exactly once) are the lab's
//! (`touchfit_lab::sweep::merge`).

use crate::cmd::sweep::{print_record, write_record};
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;
use touchfit_lab::sweep::{merge, read_shard, summarise_rows, write_merged};

/// Arguments of `touchfit sweep-merge`.
#[derive(Debug, Args)]
pub struct SweepMergeArgs {
    /// Output folder of the merged sweep (must not hold a sweep.csv).
    pub out: PathBuf,
    /// The shards' --out folders, each with sweep-args.json, sweep.csv and sweep.json.
    #[arg(required = true, value_name = "SHARD_DIR")]
    pub shards: Vec<PathBuf>,
    /// Print the merged sweep.json's content on stdout instead of the summary table.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command.
pub fn run(a: &SweepMergeArgs) -> Result<()> {
    let shards = a
        .shards
        .iter()
        .map(|d| read_shard(d))
        .collect::<Result<Vec<_>, _>>()?;
    let merged = merge(&shards)?;
    write_merged(&a.out, &merged)?;
    let record = summarise_rows(
        &merged.meta.task,
        &merged.spec,
        merged.rows,
        merged.wall_time_s,
    );
    write_record(&a.out, &record)?;
    print_record(&a.out, &record, a.json)
}
