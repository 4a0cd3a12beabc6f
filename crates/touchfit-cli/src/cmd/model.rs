//! `touchfit model`: the arm model written as URDF, and a summary of a model file (URDF or
//! TOML) with whether the analytic IK applies to it.

use crate::args::{load_model, parse_numbers};
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use std::path::PathBuf;
use touchfit::kinematics::WamIk;
use touchfit::math::{Joints, DOF};
use touchfit::model::{ArmModel, UrdfExportOptions};

/// Arguments of `touchfit model`.
#[derive(Debug, Args)]
pub struct ModelArgs {
    #[command(subcommand)]
    pub command: ModelCommand,
}

/// The `touchfit model` subcommands.
#[derive(Debug, Subcommand)]
pub enum ModelCommand {
    /// Write the arm model as URDF, with the simulator's link collision shapes.
    ExportUrdf(ExportUrdfArgs),
    /// Load a model file (`.urdf`, or TOML) and print its DH table, limits and masses.
    Check(CheckArgs),
}

/// Arguments of `touchfit model export-urdf`.
#[derive(Debug, Args)]
pub struct ExportUrdfArgs {
    /// Arm model file (TOML or `.urdf`); the WAM by default.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Output file; standard output by default.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Joint speed limits (rad/s) for `<limit velocity>`: one number for every joint or 7.
    /// The model has none; without this the file is URDF 1.2, where no velocity means no
    /// limit.
    #[arg(long)]
    pub velocity_limit: Option<String>,
    /// Print JSON instead: {"model", "out" (the file written, or null), "bytes", "urdf"
    /// (the document, when no --out is given)}.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `touchfit model check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The model file: URDF if it ends in `.urdf`, TOML otherwise.
    pub path: PathBuf,
    /// Print JSON: {"name", "dh": [[a, alpha, d, theta_offset]...], "joint_min",
    /// "joint_max", "masses", "total_mass", "analytic_ik": null or the reason it does not
    /// apply}.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command.
pub fn run(a: &ModelArgs) -> Result<()> {
    match &a.command {
        ModelCommand::ExportUrdf(e) => export_urdf(e),
        ModelCommand::Check(c) => check(c),
    }
}

/// The collision radii of the simulator's links (touchfit-sim's defaults, which every
/// scene the lab builds uses).
fn sim_link_radii() -> [f64; DOF] {
    touchfit_sim::LinkShapes::default().radius
}

fn export_urdf(a: &ExportUrdfArgs) -> Result<()> {
    let model = load_model(a.model.as_ref())?;
    let velocity_limits = match &a.velocity_limit {
        None => None,
        Some(text) => {
            let n = if text.split([',', ' ']).filter(|s| !s.is_empty()).count() == 1 {
                1
            } else {
                DOF
            };
            let v = parse_numbers(text, n, "--velocity-limit")?;
            let q = if n == 1 {
                Joints::from_element(v[0])
            } else {
                Joints::from_row_slice(&v)
            };
            if q.iter().any(|v| *v <= 0.0) {
                anyhow::bail!("--velocity-limit: every limit must be positive");
            }
            Some(q)
        }
    };
    let text = model.to_urdf(&UrdfExportOptions {
        link_radii: sim_link_radii(),
        velocity_limits,
    });
    if let Some(p) = &a.out {
        std::fs::write(p, &text).with_context(|| format!("cannot write {}", p.display()))?;
    }
    if a.json {
        let v = serde_json::json!({
            "model": model.name,
            "out": a.out.as_ref().map(|p| p.display().to_string()),
            "bytes": text.len(),
            "urdf": if a.out.is_none() { Some(&text) } else { None },
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else if let Some(p) = &a.out {
        eprintln!("wrote {} ({})", p.display(), model.name);
    } else {
        print!("{text}");
    }
    Ok(())
}

fn check(a: &CheckArgs) -> Result<()> {
    let model = ArmModel::from_file(&a.path)?;
    let ik = WamIk::new(&model).err().map(|e| e.to_string());
    let masses: Vec<f64> = model.links.iter().map(|l| l.mass).collect();
    if a.json {
        let dh: Vec<[f64; 4]> = model
            .dh
            .iter()
            .map(|r| [r.a, r.alpha, r.d, r.theta_offset])
            .collect();
        println!(
            "{}",
            serde_json::json!({
                "name": model.name,
                "dh": dh,
                "joint_min": model.joint_min.as_slice(),
                "joint_max": model.joint_max.as_slice(),
                "masses": masses,
                "total_mass": model.total_mass(),
                "analytic_ik": ik,
            })
        );
        return Ok(());
    }
    println!("{} ({})", model.name, a.path.display());
    println!(
        "  joint  {:>10} {:>10} {:>10} {:>10}  {:>8} {:>8}  {:>8}",
        "a (m)", "alpha", "d (m)", "offset", "min", "max", "mass kg"
    );
    for (i, r) in model.dh.iter().enumerate() {
        println!(
            "  {:>5}  {:>10.6} {:>10.6} {:>10.6} {:>10.6}  {:>8.4} {:>8.4}  {:>8.4}",
            i + 1,
            r.a,
            r.alpha,
            r.d,
            r.theta_offset,
            model.joint_min[i],
            model.joint_max[i],
            masses[i]
        );
    }
    println!("  total mass {:.4} kg", model.total_mass());
    match ik {
        None => println!("  analytic IK: applies (the WAM's structure)"),
        Some(reason) => println!(
            "  analytic IK: does not apply ({reason}); `ik`, `convert`, `run` and the \
             executor refuse this model"
        ),
    }
    Ok(())
}
