//! Fit all 6 DOFs of B from three exploratory slides of a faceted cylinder (A, 200
//! vertices) on a box (B), with the average MTD of Fig. 18 as the cost (4.3.2).
//!
//! Run: `cargo run --release --example 08_fit_mesh [-- OUT_DIR]`. With OUT_DIR, also writes
//! the sample input of `touchfit fit` (mesh.json, a.obj, b.obj) there, 300 poses.

use nalgebra::Vector3;
use std::time::Instant;
use touchfit::{
    estimate::{fit_meshes, mesh_slides, MeshFitOptions, PoseDof},
    geometry::{mesh_to_obj, MtdMethod},
    math::{pose_from_translation_axis_angle, pose_to_row_major},
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out_dir = std::env::args().nth(1);
    let count = if out_dir.is_some() { 300 } else { 2000 };
    // End-effector noise 10 um and 1e-5 rad per axis (1e-5 rad of joint noise at ~1 m).
    let sc = mesh_slides(count, 100, 10e-6, 1e-5, 42)?;
    // Initial estimate: 3 mm and about 1.4 deg off.
    let x_wb0 = pose_from_translation_axis_angle(
        &Vector3::new(0.003, -0.002, 0.002),
        &Vector3::new(0.01, -0.01, 0.02),
    ) * sc.x_wb;
    let free = [
        PoseDof::BTx,
        PoseDof::BTy,
        PoseDof::BTz,
        PoseDof::BRx,
        PoseDof::BRy,
        PoseDof::BRz,
    ];
    if let Some(dir) = out_dir {
        let dir = std::path::PathBuf::from(dir);
        std::fs::write(dir.join("a.obj"), mesh_to_obj(&sc.mesh_a))?;
        std::fs::write(dir.join("b.obj"), mesh_to_obj(&sc.mesh_b))?;
        let round = |m: [f64; 16]| {
            m.iter()
                .map(|v| (v * 1e12).round() / 1e12)
                .collect::<Vec<f64>>()
        };
        let json = serde_json::json!({
            "kind": "mesh",
            "comment": "4.3.2: three slides of a faceted cylinder (A) on a box (B); written by examples/08_fit_mesh.rs",
            "mesh_a": "a.obj",
            "mesh_b": "b.obj",
            "poses": sc.x_we.iter().map(|x| round(pose_to_row_major(x))).collect::<Vec<_>>(),
            "x_ea": round(pose_to_row_major(&sc.x_ea)),
            "x_wb": round(pose_to_row_major(&x_wb0)),
            "free": free.iter().map(|d| d.name()).collect::<Vec<_>>(),
            "method": "nelder-mead",
            "mtd": "fast",
            "coarse_poses": 100,
            "bounds": {"lower": [-0.02, -0.02, -0.02, -0.1, -0.1, -0.1], "upper": [0.02, 0.02, 0.02, 0.1, 0.1, 0.1]},
            "truth": {"x_wb": round(pose_to_row_major(&sc.x_wb))},
        });
        std::fs::write(dir.join("mesh.json"), format!("{json}\n"))?;
        println!("wrote {}", dir.join("mesh.json").display());
    }
    let opts = MeshFitOptions {
        coarse_poses: Some(200),
        ..Default::default()
    };
    let t = Instant::now();
    let fit = fit_meshes(
        &sc.x_we,
        &sc.x_ea,
        &x_wb0,
        &free,
        &sc.mesh_a,
        &sc.mesh_b,
        MtdMethod::Fast,
        &opts,
    )?;
    println!(
        "{} poses, {} cost evaluations, {:.2} s, converged {}",
        count,
        fit.evaluations,
        t.elapsed().as_secs_f64(),
        fit.estimate.converged
    );
    let s = fit.estimate.sigma();
    for (i, name) in fit.estimate.names.iter().enumerate() {
        println!("  {name}: {:+.6e} +- {:.1e}", fit.estimate.params[i], s[i]);
    }
    println!(
        "error vs truth: {:.2e} m, {:.2e} rad",
        (fit.x_wb.translation.vector - sc.x_wb.translation.vector).norm(),
        fit.x_wb.rotation.angle_to(&sc.x_wb.rotation)
    );
    Ok(())
}
