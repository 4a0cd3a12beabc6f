//! The `touchfit` command-line tool: a thin layer over the library.
//!
//! Each subcommand lives in `cmd/<name>.rs` and returns `anyhow::Result<()>`; errors print as
//! one line on stderr with a non-zero exit code.

use clap::{CommandFactory, Parser, Subcommand};
use std::process::ExitCode;

mod args;
mod bench;
mod cmd;
mod engine;
mod plots;
#[cfg(feature = "rerun")]
mod replay;
mod task_file;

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
    /// The main job: the cradle experiments of Chapter 5, each with and without estimation.
    Demo(cmd::demo::DemoArgs),
    /// The kinematics demo: FK, IK branches, closest-IK path conversion by every search.
    KinematicsDemo(cmd::kinematics_demo::KinematicsDemoArgs),
    /// Forward kinematics: the tool-plate pose for a joint configuration.
    Fk(cmd::fk::FkArgs),
    /// Fit B's pose (plane, surface, circle edge, mesh) to logged contact data (JSON).
    Fit(cmd::fit::FitArgs),
    /// Inverse kinematics: all branches for a theta3, or the closest solution by a search.
    Ik(cmd::ik::IkArgs),
    /// Convert a Cartesian path file to a timed, singularity-free joint trajectory.
    Convert(cmd::convert::ConvertArgs),
    /// Signed minimal translational distance between two convex meshes (OBJ/STL).
    Mtd(cmd::mtd::MtdArgs),
    /// One simulated assembly of a task file, with report.json, log.csv and plots.
    Run(cmd::run::RunArgs),
    /// The 3D recording (.rrd, for the Rerun viewer) of a finished run's output folder.
    Replay(cmd::replay::ReplayArgs),
    /// Success rate against B's initial pose error, with and without estimation.
    Sweep(cmd::sweep::SweepArgs),
    /// Join the folders of a sweep's shards (`sweep --shard K/N`) into one sweep's output.
    SweepMerge(cmd::sweep_merge::SweepMergeArgs),
    /// Two sweeps of the same trials on two engines or plants, compared trial by trial.
    SweepCompare(cmd::sweep_compare::SweepCompareArgs),
    /// Speed figures measured side by side in one run (medians and ratios).
    Bench(bench::BenchArgs),
    /// The arm model: export it as URDF, or check a model file (URDF or TOML).
    Model(cmd::model::ModelArgs),
    /// Render the report figures from synthetic data (smoke test of plotting and fonts).
    #[command(hide = true)]
    PlotsSelftest(cmd::plots_selftest::PlotsSelftestArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell) on stdout.
    Completions(cmd::completions::CompletionsArgs),
}

fn main() -> ExitCode {
    // `touchfit ... | head` closes stdout early and println! then panics on the broken pipe;
    // stop quietly instead, as other command-line tools do.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map_or("", String::as_str);
        if msg.contains("Broken pipe") {
            std::process::exit(0);
        }
        default_hook(info);
    }));
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version
        Err(e) => {
            // A malformed argument: one line, like every other error.
            let text = e.to_string();
            let line: Vec<&str> = text
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
                .collect();
            eprintln!("{}", line.join("; ").replace(":; ", ": "));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Demo(a) => cmd::demo::run(&a),
        Command::KinematicsDemo(a) => cmd::kinematics_demo::run(&a),
        Command::Fk(a) => cmd::fk::run(&a),
        Command::Fit(a) => cmd::fit::run(&a),
        Command::Ik(a) => cmd::ik::run(&a),
        Command::Convert(a) => cmd::convert::run(&a),
        Command::Mtd(a) => cmd::mtd::run(&a),
        Command::Run(a) => cmd::run::run(&a),
        Command::Replay(a) => cmd::replay::run(&a),
        Command::Sweep(a) => cmd::sweep::run(&a),
        Command::SweepMerge(a) => cmd::sweep_merge::run(&a),
        Command::SweepCompare(a) => cmd::sweep_compare::run(&a),
        Command::Bench(a) => bench::run(&a),
        Command::Model(a) => cmd::model::run(&a),
        Command::PlotsSelftest(a) => cmd::plots_selftest::run(&a),
        Command::Completions(a) => cmd::completions::run(&a, &mut Cli::command()),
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
