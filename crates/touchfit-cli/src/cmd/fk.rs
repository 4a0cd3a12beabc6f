//! `touchfit fk`: the tool-plate pose for a joint configuration.

use crate::args::{load_model, parse_joints};
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `touchfit fk`.
#[derive(Debug, Args)]
pub struct FkArgs {
    /// Joint angles q1..q7 in radians, comma-separated.
    #[arg(long, allow_hyphen_values = true)]
    pub joints: String,
    /// Arm model file (TOML); the WAM by default.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Print JSON: {"pose": 4x4 row-major nested array, "manipulability": m}.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command.
pub fn run(a: &FkArgs) -> Result<()> {
    let model = load_model(a.model.as_ref())?;
    let q = parse_joints(&a.joints, "--joints")?;
    if let Err(e) = model.check_limits(&q) {
        eprintln!("warning: {e}");
    }
    let x_we = touchfit::kinematics::fk(&model, &q);
    let m = touchfit::kinematics::manipulability(&model, &q);
    let h = x_we.to_homogeneous();
    let rows: Vec<[f64; 4]> = (0..4)
        .map(|r| [h[(r, 0)], h[(r, 1)], h[(r, 2)], h[(r, 3)]])
        .collect();
    if a.json {
        println!(
            "{}",
            serde_json::json!({ "pose": rows, "manipulability": m })
        );
    } else {
        println!("tool-plate pose x_we ({}):", model.name);
        for r in &rows {
            println!(
                "  [{:>10.6} {:>10.6} {:>10.6} {:>10.6}]",
                r[0], r[1], r[2], r[3]
            );
        }
        println!("manipulability sqrt(det(J J^T)) = {m:.6}");
    }
    Ok(())
}
