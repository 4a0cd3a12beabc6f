//! `touchfit plots-selftest --out DIR` (hidden): renders the three report figures from
//! synthetic data, a smoke test of the plotting and of the font compiled into the binary.

use crate::plots::{
    dissertation_markers, footprint, forces_png, success_png, topview_png, wilson_interval, Bin,
    ForceSample, Outline, OutlineStyle, StepSpan,
};
use anyhow::{Context, Result};
use clap::Args;
use nalgebra::{Isometry3, Vector3};
use std::path::{Path, PathBuf};

/// Arguments of `touchfit plots-selftest`.
#[derive(Debug, Args)]
pub struct PlotsSelftestArgs {
    /// Folder for forces.png, topview.png and success.png (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Print {"files": [paths written]} as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command.
pub fn run(a: &PlotsSelftestArgs) -> Result<()> {
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    forces(&a.out.join("forces.png"))?;
    topview(&a.out.join("topview.png"))?;
    success(&a.out.join("success.png"))?;
    if a.json {
        let files: Vec<String> = ["forces.png", "topview.png", "success.png"]
            .iter()
            .map(|f| a.out.join(f).display().to_string())
            .collect();
        println!("{}", serde_json::json!({ "files": files }));
    } else {
        println!(
            "wrote forces.png, topview.png, success.png to {}",
            a.out.display()
        );
    }
    Ok(())
}

/// A made-up force log: free motion, a contact that builds up, a slide with friction.
fn forces(path: &Path) -> Result<()> {
    // A made-up force log: free motion, a contact that builds up, a slide with friction.
    let steps = vec![
        StepSpan {
            name: "approach".into(),
            t0: 0.0,
            t1: 2.0,
        },
        StepSpan {
            name: "guarded move".into(),
            t0: 2.0,
            t1: 3.5,
        },
        StepSpan {
            name: "exploratory slide".into(),
            t0: 3.5,
            t1: 7.0,
        },
        StepSpan {
            name: "lift".into(),
            t0: 7.0,
            t1: 8.0,
        },
    ];
    let samples: Vec<ForceSample> = (0..=800)
        .map(|i| {
            let t = f64::from(i) * 0.01;
            let contact = if (2.8..7.0).contains(&t) {
                ((t - 2.8) * 4.0).min(1.0)
            } else {
                0.0
            };
            ForceSample {
                t,
                f: [
                    -12.0 * contact + 0.4 * (7.0 * t).sin(),
                    3.0 * contact * if t > 3.5 { 1.0 } else { 0.0 },
                    -4.0 * contact + 0.3 * (5.0 * t).cos(),
                ],
            }
        })
        .collect();
    forces_png(path, &samples, &steps, "plots-selftest: estimated force")
}

/// A 20 x 12 x 5 cm box from above, nominal and shifted / rotated, with three contacts.
fn topview(path: &Path) -> Result<()> {
    // A 20 x 12 x 5 cm box, nominal and shifted / rotated.
    let corners: Vec<[f64; 3]> = (0..8)
        .map(|k| {
            [
                if k & 1 == 0 { -0.1 } else { 0.1 },
                if k & 2 == 0 { -0.06 } else { 0.06 },
                if k & 4 == 0 { 0.0 } else { 0.05 },
            ]
        })
        .collect();
    let pieces = vec![corners];
    let pose = |x: f64, y: f64, deg: f64| {
        Isometry3::new(Vector3::new(x, y, 0.0), Vector3::z() * deg.to_radians())
    };
    let outlines = vec![
        Outline {
            label: "nominal".into(),
            polygon: footprint(&pieces, &pose(0.6, 0.0, 0.0)),
            style: OutlineStyle::Nominal,
        },
        Outline {
            label: "true".into(),
            polygon: footprint(&pieces, &pose(0.65, 0.03, 17.5)),
            style: OutlineStyle::True,
        },
        Outline {
            label: "earlier estimate".into(),
            polygon: footprint(&pieces, &pose(0.64, 0.02, 14.0)),
            style: OutlineStyle::Other,
        },
        Outline {
            label: "estimate".into(),
            polygon: footprint(&pieces, &pose(0.648, 0.031, 17.0)),
            style: OutlineStyle::Estimated,
        },
    ];
    let contacts = [[0.55, -0.03], [0.57, 0.0], [0.59, 0.03]];
    topview_png(
        path,
        &outlines,
        &contacts,
        "plots-selftest: part B from above",
    )
}

/// Synthetic success counts over offset and angle bins.
fn success(path: &Path) -> Result<()> {
    // Synthetic success counts: estimation keeps working longer than nominal.
    let z = 1.959_964;
    let bin = |lo: f64, hi: f64, n: usize, w: usize, wo: usize| Bin {
        lo,
        hi,
        n,
        success_with: w,
        success_without: wo,
        ci_with: wilson_interval(w, n, z),
        ci_without: wilson_interval(wo, n, z),
        ..Bin::default()
    };
    let bins_offset: Vec<Bin> = (0..7u32)
        .map(|i| {
            let n = 30;
            bin(
                0.01 * f64::from(i),
                0.01 * f64::from(i + 1),
                n,
                n - i as usize,
                n.saturating_sub(5 * i as usize),
            )
        })
        .collect();
    let bins_angle: Vec<Bin> = (0..6u32)
        .map(|i| {
            let n = 35;
            bin(
                5.0 * f64::from(i),
                5.0 * f64::from(i + 1),
                n,
                n - 2 * i as usize,
                n.saturating_sub(7 * i as usize),
            )
        })
        .collect();
    success_png(
        path,
        &bins_offset,
        &bins_angle,
        &dissertation_markers(),
        "plots-selftest: success rate (synthetic counts)",
    )
}
