//! The `touchfit` command-line tool: a thin layer over the library.
//!
//! Each subcommand lives in `cmd/<name>.rs` and returns `anyhow::Result<()>`; errors print as
//! one line on stderr with a non-zero exit code.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod args;
mod bench;
mod cmd;

#[derive(Debug, Parser)]
#[command(
    name = "touchfit",
    version,
    about = "Robotic assembly under pose uncertainty by touch"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Forward kinematics: the tool-plate pose for a joint configuration.
    Fk(cmd::fk::FkArgs),
    /// Fit B's pose (plane, surface, circle edge, mesh) to logged contact data (JSON).
    Fit(cmd::fit::FitArgs),
    /// Signed minimal translational distance between two convex meshes (OBJ/STL).
    Mtd(cmd::mtd::MtdArgs),
    /// Speed figures measured side by side in one run (medians and ratios).
    Bench(bench::BenchArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Fk(a) => cmd::fk::run(&a),
        Command::Fit(a) => cmd::fit::run(&a),
        Command::Mtd(a) => cmd::mtd::run(&a),
        Command::Bench(a) => bench::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // One line: the chain of causes joined, no backtrace.
            eprintln!("error: {}", format!("{e:#}").replace('\n', " "));
            ExitCode::FAILURE
        }
    }
}
