//! Estimation figures: plane fits per 2,000 points, the mesh cost (Fig. 18) with the fast
//! and the exact MTD side by side, and whole mesh fits of 2,000 poses over 6 DOFs.

use super::{median_ns, BenchRow};
use nalgebra::Vector3;
use std::time::Instant;
use touchfit::{
    estimate::{
        fit_meshes, fit_plane, fit_plane_orthogonal, mesh_cost, mesh_slides, DirectSearchMethod,
        MeshCost, MeshFitOptions, MeshSlides, MeshSolver, PoseDof,
    },
    geometry::{mtd_exact, MtdFast, MtdMethod},
    math::{pose_from_translation_axis_angle, Pose},
};

const S: &str = "estimate";

/// Measures the estimation figures.
pub fn run(quick: bool) -> Vec<BenchRow> {
    let mut rows = plane_rows(quick);
    // Mesh scenario: 2,000 poses, A of 200 vertices, B a box; initial error 3 mm, 1 deg.
    let count = if quick { 400 } else { 2000 };
    let sc = mesh_slides(count, 100, 10e-6, 1e-5, 1).expect("scenario");
    rows.extend(mesh_cost_rows(&sc, quick));
    rows.extend(mesh_fit_rows(&sc, quick));
    rows
}

/// Plane fits of 2,000 points, without and with the table normal.
fn plane_rows(quick: bool) -> Vec<BenchRow> {
    let mut rows = Vec::new();
    // Plane fits of 2,000 points over an 8 cm zigzag slide (deterministic points).
    let pts: Vec<Vector3<f64>> = (0..2000)
        .map(|i| {
            let s = i as f64 / 1999.0;
            Vector3::new(0.45, -0.04 + 0.08 * s, 0.05 + 0.015 * (20.0 * s).sin())
                + Vector3::new(1e-5 * (i as f64 * 0.7).sin(), 0.0, 0.0)
        })
        .collect();
    let reps = if quick { 20 } else { 500 };
    let plane_ns = median_ns(reps, || fit_plane(&pts).expect("plane"));
    rows.push(BenchRow::new(
        S,
        "plane fit, 2000 points (SVD)",
        plane_ns,
        "ns",
        format!("median of {reps}, Eqs. 35-37, with covariance"),
    ));
    let line: Vec<Vector3<f64>> = pts.iter().map(|p| Vector3::new(p.x, p.y, 0.05)).collect();
    let cons_ns = median_ns(reps, || {
        fit_plane_orthogonal(&line, &[Vector3::z()], None).expect("plane")
    });
    rows.push(BenchRow::new(
        S,
        "plane fit + table normal, 2000 points",
        cons_ns,
        "ns",
        format!("median of {reps}, Eq. 41/64"),
    ));
    rows
}

/// The mesh cost (Fig. 18) with the fast and the exact MTD side by side on 100 poses, and the
/// fast one on all of them.
fn mesh_cost_rows(sc: &MeshSlides, quick: bool) -> Vec<BenchRow> {
    let count = sc.x_we.len();
    let mut rows = Vec::new();
    let fast = MtdFast::new(&sc.mesh_a, &sc.mesh_b);
    let fast_d = |a: &Pose, b: &Pose| fast.mtd(a, b).map_or(f64::NAN, |r| r.mtd.distance);
    let exact_d = |a: &Pose, b: &Pose| {
        mtd_exact(&sc.mesh_a, a, &sc.mesh_b, b).map_or(f64::NAN, |m| m.distance)
    };
    // Side by side on the same 100 poses (the exact MTD is too slow for 2,000 per call).
    let sub: Vec<Pose> = (0..100).map(|i| sc.x_we[i * count / 100]).collect();
    let r = if quick { 3 } else { 7 };
    let fast_ns = median_ns(r, || {
        mesh_cost(&sub, &sc.x_ea, &sc.x_wb, &fast_d, MeshCost::MeanAbs)
    });
    let exact_ns = median_ns(r, || {
        mesh_cost(&sub, &sc.x_ea, &sc.x_wb, &exact_d, MeshCost::MeanAbs)
    });
    rows.push(BenchRow::new(
        S,
        "mesh cost, 100 poses, fast MTD",
        fast_ns,
        "ns",
        format!("median of {r}; 200 + 8 vertices, rayon"),
    ));
    rows.push(BenchRow::new(
        S,
        "mesh cost, 100 poses, exact MTD",
        exact_ns,
        "ns",
        format!("median of {r}; Minkowski hull per pose"),
    ));
    rows.push(BenchRow::new(
        S,
        "mesh cost exact/fast",
        exact_ns / fast_ns,
        "ratio",
        "same 100 poses, side by side",
    ));
    let full_ns = median_ns(r, || {
        mesh_cost(&sc.x_we, &sc.x_ea, &sc.x_wb, &fast_d, MeshCost::MeanAbs)
    });
    rows.push(BenchRow::new(
        S,
        &format!("mesh cost, {count} poses, fast MTD"),
        full_ns,
        "ns",
        format!(
            "median of {r}; fallbacks so far {}",
            fast.report().fallbacks
        ),
    ));
    rows
}

/// Whole mesh fits over 6 DOFs from an initial error of about 3 mm and 1 deg, by each direct
/// search (one run each) and by Gauss-Newton (median of runs; also on one thread, to show
/// what rayon's batches gain on this machine).
fn mesh_fit_rows(sc: &MeshSlides, quick: bool) -> Vec<BenchRow> {
    let count = sc.x_we.len();
    let mut rows = Vec::new();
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
    let ds = MeshSolver::DirectSearch;
    let gn = MeshSolver::GaussNewton;
    let nm = DirectSearchMethod::NelderMead;
    let mut cases = vec![
        (
            "nelder-mead on 100, gauss-newton polish on all",
            ds,
            nm,
            Some(100),
            1,
        ),
        (
            "nelder-mead on 200, gauss-newton polish on all",
            ds,
            nm,
            Some(200),
            1,
        ),
        (
            "hooke-jeeves on 200, gauss-newton polish on all",
            ds,
            DirectSearchMethod::HookeJeeves,
            Some(200),
            1,
        ),
    ];
    if !quick {
        cases.push(("nelder-mead, all poses throughout", ds, nm, None, 1));
    }
    let reps = if quick { 1 } else { 5 };
    cases.push((
        "gauss-newton on all poses (analytic Jacobian)",
        gn,
        nm,
        None,
        reps,
    ));
    cases.push((
        "gauss-newton on 200, then all (analytic Jacobian)",
        gn,
        nm,
        Some(200),
        reps,
    ));
    cases.push(("gauss-newton on all poses, 1 thread", gn, nm, None, 0));
    for (name, solver, method, coarse, runs) in cases {
        let opts = MeshFitOptions {
            solver,
            method,
            coarse_poses: coarse,
            ..Default::default()
        };
        let run = || {
            fit_meshes(
                &sc.x_we,
                &sc.x_ea,
                &x_wb0,
                &free,
                &sc.mesh_a,
                &sc.mesh_b,
                MtdMethod::Fast,
                &opts,
            )
        };
        // runs == 0: one thread, median of `reps`.
        let (ms, fit, runs) = if runs == 0 {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .expect("a one-thread pool");
            let (ms, fit) = pool.install(|| median_ms(reps, run));
            (ms, fit, reps)
        } else {
            let (ms, fit) = median_ms(runs, run);
            (ms, fit, runs)
        };
        let note = match &fit {
            Ok(f) => format!(
                "{}; {} evaluations, converged {}, error {:.2e} m / {:.2e} rad",
                if runs == 1 {
                    "1 run".to_string()
                } else {
                    format!("median of {runs}")
                },
                f.evaluations,
                f.estimate.converged,
                (f.x_wb.translation.vector - sc.x_wb.translation.vector).norm(),
                f.x_wb.rotation.angle_to(&sc.x_wb.rotation)
            ),
            Err(e) => format!("failed: {e}"),
        };
        rows.push(BenchRow::new(
            S,
            &format!("mesh fit {count} poses 6 DOF, {name}"),
            ms,
            "ms",
            note,
        ));
    }
    rows
}

/// Median wall time (ms) of `runs` calls of `f`, and the last result.
fn median_ms<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut times = Vec::with_capacity(runs.max(1));
    let mut last = None;
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        last = Some(f());
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], last.expect("at least one run"))
}
