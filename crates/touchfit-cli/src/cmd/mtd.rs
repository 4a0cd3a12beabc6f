//! `touchfit mtd`: the signed minimal translational distance between two convex meshes.

use crate::args::parse_numbers;
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use nalgebra::Vector3;
use std::path::PathBuf;
use touchfit::{
    geometry::{mtd, read_mesh, MtdMethod},
    math::{pose_from_translation_axis_angle, Pose},
};

/// Which MTD algorithm to run.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum MethodArg {
    /// Minkowski-difference hull (reference; slow for big meshes).
    Exact,
    /// GJK/EPA, polished, with exact fallback.
    Fast,
}

/// Arguments of `touchfit mtd`.
#[derive(Debug, Args)]
pub struct MtdArgs {
    /// Mesh A (.obj or .stl).
    pub a: PathBuf,
    /// Mesh B (.obj or .stl).
    pub b: PathBuf,
    /// Pose of A in the world: "x,y,z,rx,ry,rz" (m; rotation as an axis-angle vector, rad).
    #[arg(long, allow_hyphen_values = true)]
    pub pose_a: Option<String>,
    /// Pose of B in the world, as --pose-a.
    #[arg(long, allow_hyphen_values = true)]
    pub pose_b: Option<String>,
    /// Algorithm.
    #[arg(long, value_enum, default_value = "fast")]
    pub method: MethodArg,
    /// Print JSON: {"mtd": d, "method": "...", "fallback": bool, "translation": [x, y, z]}.
    #[arg(long)]
    pub json: bool,
}

fn parse_pose(text: Option<&String>, what: &str) -> Result<Pose> {
    match text {
        None => Ok(Pose::identity()),
        Some(t) => {
            let v = parse_numbers(t, 6, what)?;
            Ok(pose_from_translation_axis_angle(
                &Vector3::new(v[0], v[1], v[2]),
                &Vector3::new(v[3], v[4], v[5]),
            ))
        }
    }
}

/// Runs the command.
pub fn run(a: &MtdArgs) -> Result<()> {
    let x_wa = parse_pose(a.pose_a.as_ref(), "--pose-a")?;
    let x_wb = parse_pose(a.pose_b.as_ref(), "--pose-b")?;
    let mesh_a = read_mesh(&a.a)?;
    let mesh_b = read_mesh(&a.b)?;
    let method = match a.method {
        MethodArg::Exact => MtdMethod::Exact,
        MethodArg::Fast => MtdMethod::Fast,
    };
    let r = mtd(&mesh_a, &x_wa, &mesh_b, &x_wb, method)
        .with_context(|| format!("MTD of {} and {}", a.a.display(), a.b.display()))?;
    let t = r.mtd.translation;
    if a.json {
        println!(
            "{}",
            serde_json::json!({
                "mtd": r.mtd.distance,
                "method": method,
                "fallback": r.fallback.is_some(),
                "translation": [t.x, t.y, t.z],
            })
        );
    } else {
        let state = if r.mtd.distance > 0.0 {
            "apart"
        } else if r.mtd.distance < 0.0 {
            "overlapping"
        } else {
            "touching"
        };
        println!(
            "mtd = {:.12} m ({state}; method {}{})",
            r.mtd.distance,
            match method {
                MtdMethod::Exact => "exact",
                MtdMethod::Fast => "fast",
            },
            match r.fallback {
                Some(f) => format!(", fell back to exact: {f:?}"),
                None => String::new(),
            }
        );
        println!(
            "translation of A to touch B: [{:.12}, {:.12}, {:.12}] m",
            t.x, t.y, t.z
        );
    }
    Ok(())
}
