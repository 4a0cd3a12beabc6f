//! Gauss-Newton mesh-fit tests: the analytic Jacobian against central differences of the
//! residuals, the contact point on known contacts, and the fit against the direct search
//! on synthetic data from a known pose.

use super::contact::contact_point;
use super::*;
use crate::estimate::synthetic::mesh_slides;
use crate::math::pose_from_translation_axis_angle as pose;
use nalgebra::{Matrix3, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const ALL_B: [PoseDof; 6] = [
    PoseDof::BTx,
    PoseDof::BTy,
    PoseDof::BTz,
    PoseDof::BRx,
    PoseDof::BRy,
    PoseDof::BRz,
];

#[test]
fn analytic_jacobian_matches_central_differences_at_seeded_points() {
    // 300 poses of three slides; all 12 DOFs at seeded corrections of up to 2 mm and
    // 0.02 rad (rotation vectors away from zero, so J_l matters).
    let sc = mesh_slides(300, 12, 10e-6, 1e-5, 4).unwrap();
    let fast = MtdFast::new(&sc.mesh_a, &sc.mesh_b);
    let pair = MeshPairDistance {
        mesh_a: &sc.mesh_a,
        mesh_b: &sc.mesh_b,
        fast: &fast,
    };
    let free = PoseDof::ALL;
    let opts = MeshFitOptions::default();
    let prob = MeshProblem {
        x_we: &sc.x_we,
        x_ea0: &sc.x_ea,
        x_wb0: &sc.x_wb,
        free: &free,
        distance: &pair,
        opts: &opts,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let (mut rows, mut agree) = (0usize, 0usize);
    for _ in 0..4 {
        let p = DVector::from_fn(12, |k, _| {
            let s = if free[k].is_rotation() { 0.02 } else { 0.002 };
            rng.random_range(-s..s)
        });
        let lin = prob.linearize(&sc.x_we, &p);
        let h = 1e-7;
        let mut fd = DMatrix::zeros(sc.x_we.len(), 12);
        for k in 0..12 {
            let (mut xp, mut xm) = (p.clone(), p.clone());
            xp[k] += h;
            xm[k] -= h;
            let col = (prob.residuals(&xp) - prob.residuals(&xm)) / (2.0 * h);
            fd.set_column(k, &col);
        }
        assert!((prob.residuals(&p) - &lin.r).amax() == 0.0);
        for i in 0..sc.x_we.len() {
            rows += 1;
            let e = (lin.jac.row(i) - fd.row(i)).amax();
            agree += usize::from(e < 1e-5);
        }
    }
    // Rows can disagree only where a supporting feature changes within +-h (a tie of two
    // rim vertices): a few in a thousand at most.
    assert!(
        agree as f64 >= 0.99 * rows as f64,
        "{agree} of {rows} rows agree"
    );
}

#[test]
fn left_jacobian_matches_differences_of_exp() {
    let v = Vector3::new(0.3, -0.2, 0.5);
    let jl = gauss_newton::so3_left_jacobian(&v);
    for k in 0..3 {
        let h = 1e-6;
        let mut dv = Vector3::zeros();
        dv[k] = h;
        let rp = nalgebra::UnitQuaternion::from_scaled_axis(v + dv);
        let rm = nalgebra::UnitQuaternion::from_scaled_axis(v - dv);
        let w = (rp * rm.inverse()).scaled_axis() / (2.0 * h);
        assert!(
            (w - jl.column(k)).norm() < 1e-8,
            "{k}: {w} vs {}",
            jl.column(k)
        );
    }
    assert!(
        (gauss_newton::so3_left_jacobian(&Vector3::zeros()) - Matrix3::identity()).norm() == 0.0
    );
}

#[test]
fn contact_points_lie_on_the_contact() {
    let a = ConvexMesh::cuboid("a", &Vector3::new(0.1, 0.1, 0.1)).unwrap();
    let b = ConvexMesh::cuboid("b", &Vector3::new(0.5, 0.5, 0.1)).unwrap();
    // Face on face: A's bottom face 1 mm above B's top, offset in x; the point is in the
    // overlap of the two faces seen along z.
    let x_wb = Pose::identity();
    let x_wa = pose(&Vector3::new(0.45, 0.0, 0.201), &Vector3::zeros());
    let n = -Vector3::z();
    let p = contact_point(&a, &x_wa, &b, &x_wb, &n).unwrap();
    assert!(
        p.x > 0.35 - 1e-12 && p.x < 0.5 + 1e-12 && p.y.abs() < 0.1 + 1e-12,
        "{p}"
    );
    // Edge on edge: A turned 45 deg about x and y so that an edge points down, crossing
    // an edge of B (turned about y); the point is where the edges cross seen along z.
    let x_wa = pose(
        &Vector3::new(-0.2, 0.0, 0.5),
        &Vector3::new(std::f64::consts::FRAC_PI_4, 0.0, 0.0),
    );
    let x_wb = pose(
        &Vector3::zeros(),
        &Vector3::new(0.0, std::f64::consts::FRAC_PI_4, 0.0),
    );
    let p = contact_point(&a, &x_wa, &b, &x_wb, &n).unwrap();
    // A's lowest edge runs along x at y = 0 (x from -0.3 to -0.1); B's highest edge along
    // y at x = -0.4 / sqrt(2).
    let top_b = b
        .world_vertices(&x_wb)
        .iter()
        .map(|v| v.z)
        .fold(f64::NEG_INFINITY, f64::max);
    let edge_b: Vec<Point3<f64>> = b
        .world_vertices(&x_wb)
        .into_iter()
        .filter(|v| v.z > top_b - 1e-12)
        .collect();
    assert_eq!(edge_b.len(), 2);
    assert!(p.y.abs() < 1e-12, "{p}");
    assert!((p.x - edge_b[0].x).abs() < 1e-12, "{p} vs {}", edge_b[0]);
}

#[test]
fn gauss_newton_matches_the_direct_search_with_far_fewer_evaluations() {
    // The bench's case at 600 poses: initial error 3 mm and 1 deg.
    let sc = mesh_slides(600, 40, 10e-6, 1e-5, 5).unwrap();
    let x_wb0 = pose(
        &Vector3::new(0.003, -0.002, 0.002),
        &Vector3::new(0.01, -0.01, 0.02),
    ) * sc.x_wb;
    let fit = |solver, coarse| {
        let opts = MeshFitOptions {
            solver,
            coarse_poses: coarse,
            cost: MeshCost::MeanSquare,
            ..Default::default()
        };
        fit_meshes(
            &sc.x_we,
            &sc.x_ea,
            &x_wb0,
            &ALL_B,
            &sc.mesh_a,
            &sc.mesh_b,
            MtdMethod::Fast,
            &opts,
        )
        .unwrap()
    };
    let gn = fit(MeshSolver::GaussNewton, None);
    let gn_sub = fit(MeshSolver::GaussNewton, Some(100));
    let ds = fit(MeshSolver::DirectSearch, Some(100));
    assert!(gn.estimate.converged && gn_sub.estimate.converged && ds.estimate.converged);
    assert!(gn.evaluations <= 10, "{} evaluations", gn.evaluations);
    assert!(ds.evaluations > 10 * gn.evaluations);
    let s = gn.estimate.sigma();
    let dt = sc.x_wb.translation.vector - x_wb0.translation.vector;
    let dr = (sc.x_wb.rotation * x_wb0.rotation.inverse()).scaled_axis();
    let truth = [dt.x, dt.y, dt.z, dr.x, dr.y, dr.z];
    for k in 0..6 {
        // The same least-squares optimum (the direct search is polished by Gauss-Newton),
        // and the truth within 4 sigma.
        assert!(
            (gn.estimate.params[k] - ds.estimate.params[k]).abs() < 0.05 * s[k],
            "{k}"
        );
        assert!(
            (gn.estimate.params[k] - gn_sub.estimate.params[k]).abs() < 0.05 * s[k],
            "{k}"
        );
        assert!((gn.estimate.params[k] - truth[k]).abs() < 4.0 * s[k], "{k}");
        // The same covariance as the finite-difference Jacobian's, within 5%.
        let r = s[k] / ds.estimate.sigma()[k];
        assert!((0.95..1.05).contains(&r), "{k}: sigma ratio {r}");
    }
}

#[test]
fn gauss_newton_sigma_matches_the_spread_over_seeds() {
    // Twelve seeds of 300 poses: the reported sigma against the errors' spread.
    let free = ALL_B;
    let mut sig = [0.0; 6];
    let mut ss = [0.0; 6];
    let seeds = 12;
    for seed in 0..seeds {
        let sc = mesh_slides(300, 12, 10e-6, 1e-5, 100 + seed).unwrap();
        let x_wb0 = pose(
            &Vector3::new(0.002, 0.001, -0.002),
            &Vector3::new(-0.01, 0.01, 0.01),
        ) * sc.x_wb;
        let f = fit_meshes(
            &sc.x_we,
            &sc.x_ea,
            &x_wb0,
            &free,
            &sc.mesh_a,
            &sc.mesh_b,
            MtdMethod::Fast,
            &MeshFitOptions::default(),
        )
        .unwrap();
        assert!(f.estimate.converged);
        let dt = sc.x_wb.translation.vector - x_wb0.translation.vector;
        let dr = (sc.x_wb.rotation * x_wb0.rotation.inverse()).scaled_axis();
        let truth = [dt.x, dt.y, dt.z, dr.x, dr.y, dr.z];
        let s = f.estimate.sigma();
        for k in 0..6 {
            sig[k] += s[k] / seeds as f64;
            ss[k] += (f.estimate.params[k] - truth[k]).powi(2) / seeds as f64;
        }
    }
    for k in 0..6 {
        let ratio = sig[k] / ss[k].sqrt();
        assert!(
            (0.5..2.0).contains(&ratio),
            "{}: sigma/spread {ratio}",
            free[k].name()
        );
    }
}
