//! Mesh-fit tests: synthetic contact poses from a known pose, the fit against it.

use super::*;
use crate::math::pose_from_translation_axis_angle as pose;
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Signed distance of a ball (radius 1 cm at A's origin) from B's top face z_b = 0
/// (B occupies z_b < 0): a stand-in for the MTD with a known answer.
fn ball_on_top(x_wa: &Pose, x_wb: &Pose) -> f64 {
    let c = x_wb.inverse_transform_point(&x_wa.translation.vector.into());
    c.z - 0.01
}

/// Poses over a zigzag 8 cm slide of the ball on the true top face, with end-effector
/// noise of 10 um / 1e-5 rad (what 1e-5 rad of joint noise gives at ~1 m reach).
fn slide(x_wb: &Pose, x_ea: &Pose, k: usize, seed: u64) -> Vec<Pose> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let nt = Normal::new(0.0, 10e-6).unwrap();
    let nr = Normal::new(0.0, 1e-5).unwrap();
    (0..k)
        .map(|i| {
            let s = i as f64 / (k - 1) as f64;
            let c_b = Vector3::new(-0.04 + 0.08 * s, 0.02 * (10.0 * s).sin(), 0.01);
            let x_wa = Pose::from_parts(
                Translation3::from(x_wb.transform_point(&c_b.into()).coords),
                UnitQuaternion::from_scaled_axis(Vector3::new(0.1 * s, 0.0, 0.5)),
            );
            let noise = pose(
                &Vector3::new(
                    nt.sample(&mut rng),
                    nt.sample(&mut rng),
                    nt.sample(&mut rng),
                ),
                &Vector3::new(
                    nr.sample(&mut rng),
                    nr.sample(&mut rng),
                    nr.sample(&mut rng),
                ),
            );
            noise * x_wa * x_ea.inverse()
        })
        .collect()
}

#[test]
fn params_map_to_poses() {
    let x_wb0 = pose(&Vector3::new(0.4, 0.0, -0.01), &Vector3::new(1.0, 0.0, 0.0));
    let x_ea0 = pose(&Vector3::new(0.0, 0.0, 0.1), &Vector3::zeros());
    let free = [PoseDof::BTz, PoseDof::BRz, PoseDof::ATx];
    let (b, a) = poses_from_params(
        &x_wb0,
        &x_ea0,
        &free,
        &DVector::from_vec(vec![0.01, 0.1, 0.002]),
    );
    assert!((b.translation.vector - Vector3::new(0.4, 0.0, 0.0)).norm() < 1e-15);
    let expect = UnitQuaternion::from_scaled_axis(Vector3::z() * 0.1) * x_wb0.rotation;
    assert!(b.rotation.angle_to(&expect) < 1e-15);
    assert!((a.translation.vector - Vector3::new(0.002, 0.0, 0.1)).norm() < 1e-15);
    assert_eq!(PoseDof::parse("a.ry").unwrap(), PoseDof::ARy);
    assert!(PoseDof::parse("c.tx").is_err());
}

#[test]
fn ball_on_face_recovers_height_and_tilt_within_sigma() {
    let x_wb_true = pose(
        &Vector3::new(0.45, 0.1, 0.02),
        &Vector3::new(0.01, -0.02, 0.3),
    );
    let x_ea = pose(&Vector3::new(0.0, 0.0, 0.12), &Vector3::zeros());
    // Initial estimate 3 mm low and 1 deg off in tilt.
    let x_wb0 = pose(
        &Vector3::new(0.0, 0.0, -0.003),
        &Vector3::new(0.015, 0.01, 0.0),
    ) * x_wb_true;
    let free = [PoseDof::BTz, PoseDof::BRx, PoseDof::BRy];
    for (solver, method, cost, seeds) in [
        (
            MeshSolver::DirectSearch,
            DirectSearchMethod::NelderMead,
            MeshCost::MeanAbs,
            12u64,
        ),
        (
            MeshSolver::DirectSearch,
            DirectSearchMethod::HookeJeeves,
            MeshCost::MeanSquare,
            12u64,
        ),
        // A closure has no contacts: Gauss-Newton differentiates it numerically per pose.
        (
            MeshSolver::GaussNewton,
            DirectSearchMethod::NelderMead,
            MeshCost::MeanSquare,
            12u64,
        ),
    ] {
        let opts = MeshFitOptions {
            solver,
            method,
            cost,
            ..Default::default()
        };
        let mut errs = Vec::new();
        let mut sig = DVector::zeros(3);
        for seed in 0..seeds {
            let poses = slide(&x_wb_true, &x_ea, 2000, seed);
            let fit = fit_mesh(&poses, &x_ea, &x_wb0, &free, ball_on_top, &opts).unwrap();
            assert!(fit.estimate.converged, "{method:?}");
            // Truth for these parameters: the true top face height and tilt. Compare the
            // plane of the face (normal, offset) rather than the pose (B's spin about the
            // normal and its slide along the face are not observable).
            let n_fit = fit.x_wb.rotation * Vector3::z();
            let n_true = x_wb_true.rotation * Vector3::z();
            let s = fit.estimate.sigma();
            let dz = n_true.dot(&(fit.x_wb.translation.vector - x_wb_true.translation.vector));
            let tilt = n_true.cross(&n_fit);
            let err = DVector::from_vec(vec![dz, tilt.x, tilt.y]);
            for k in 0..3 {
                assert!(
                    err[k].abs() < 4.0 * s[k],
                    "{method:?} seed {seed} {k}: {} vs {}",
                    err[k],
                    s[k]
                );
            }
            sig += s / seeds as f64;
            errs.push(err);
        }
        for k in 0..3 {
            let spread = (errs.iter().map(|e| e[k] * e[k]).sum::<f64>() / seeds as f64).sqrt();
            let ratio = sig[k] / spread;
            assert!(
                (0.5..2.0).contains(&ratio),
                "{method:?} {k}: sigma/spread {ratio}"
            );
        }
    }
}

#[test]
fn unobservable_dof_is_named() {
    let x_wb = pose(&Vector3::new(0.45, 0.1, 0.02), &Vector3::zeros());
    let x_ea = Pose::identity();
    let poses = slide(&x_wb, &x_ea, 300, 1);
    let e = fit_mesh(
        &poses,
        &x_ea,
        &x_wb,
        &[PoseDof::BTz, PoseDof::BTx],
        ball_on_top,
        &Default::default(),
    )
    .unwrap_err();
    assert!(
        matches!(e, EstimateError::Undetermined { ref dof, .. } if dof == "b.tx"),
        "{e:?}"
    );
    assert!(fit_mesh(
        &poses[..1],
        &x_ea,
        &x_wb,
        &[PoseDof::BTz],
        ball_on_top,
        &Default::default()
    )
    .is_err());
    assert!(fit_mesh(
        &poses,
        &x_ea,
        &x_wb,
        &[PoseDof::BTz, PoseDof::BTz],
        ball_on_top,
        &Default::default()
    )
    .is_err());
}

#[test]
fn bounds_rule_out_the_mirror_minimum() {
    // A distance blind to inside and outside, like MTD+ (4.3.2): the ball touches the
    // face at z_b = +0.01 (truth) and, spuriously, at z_b = -0.01 (B 2 cm higher, the
    // ball inside it).
    let x_wb = pose(&Vector3::new(0.45, 0.1, 0.02), &Vector3::zeros());
    let x_ea = Pose::identity();
    let poses = slide(&x_wb, &x_ea, 500, 2);
    let dist = |a: &Pose, b: &Pose| {
        let c = b.inverse_transform_point(&a.translation.vector.into());
        c.z.abs() - 0.01
    };
    // Start 11 mm high, just past the ridge between the two minima.
    let x_wb0 = pose(&Vector3::new(0.0, 0.0, 0.011), &Vector3::zeros()) * x_wb;
    let free = [PoseDof::BTz];
    // The direct search: Gauss-Newton with bounds only clamps its steps, which cannot walk
    // along a bound to the other minimum.
    let direct = MeshFitOptions {
        solver: MeshSolver::DirectSearch,
        ..Default::default()
    };
    let unbounded = fit_mesh(&poses, &x_ea, &x_wb0, &free, dist, &direct).unwrap();
    assert!(
        (unbounded.x_wb.translation.z - 0.04).abs() < 1e-4,
        "{}",
        unbounded.x_wb.translation.z
    );
    // The physical model: the ball rests on B, so B is not higher than where the move
    // started in contact; bound the correction of b.tz above by 0.
    let opts = MeshFitOptions {
        bounds: Some(Bounds {
            lower: DVector::from_element(1, -0.03),
            upper: DVector::from_element(1, 0.0),
        }),
        ..direct.clone()
    };
    let bounded = fit_mesh(&poses, &x_ea, &x_wb0, &free, dist, &opts).unwrap();
    assert!(
        (bounded.x_wb.translation.z - 0.02).abs() < 1e-4,
        "{}",
        bounded.x_wb.translation.z
    );
    // Initial guess outside its bounds is an error, not a silent clamp.
    let bad = MeshFitOptions {
        bounds: Some(Bounds {
            lower: DVector::from_element(1, -0.03),
            upper: DVector::from_element(1, -0.001),
        }),
        ..Default::default()
    };
    assert!(fit_mesh(&poses, &x_ea, &x_wb0, &free, dist, &bad).is_err());
}

#[test]
fn real_meshes_all_six_dofs_within_sigma() {
    // Three slides of a faceted cylinder (24 vertices) on a box, 300 poses; fast MTD.
    let sc = crate::estimate::synthetic::mesh_slides(300, 12, 10e-6, 1e-5, 9).unwrap();
    let x_wb0 = pose(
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
    let opts = MeshFitOptions {
        bounds: Some(Bounds {
            lower: DVector::from_vec(vec![-0.02, -0.02, -0.02, -0.1, -0.1, -0.1]),
            upper: DVector::from_vec(vec![0.02, 0.02, 0.02, 0.1, 0.1, 0.1]),
        }),
        coarse_poses: Some(100),
        ..Default::default()
    };
    let fit = fit_meshes(
        &sc.x_we,
        &sc.x_ea,
        &x_wb0,
        &free,
        &sc.mesh_a,
        &sc.mesh_b,
        MtdMethod::Fast,
        &opts,
    )
    .unwrap();
    assert!(fit.estimate.converged);
    let dt = sc.x_wb.translation.vector - x_wb0.translation.vector;
    let dr = (sc.x_wb.rotation * x_wb0.rotation.inverse()).scaled_axis();
    let truth = [dt.x, dt.y, dt.z, dr.x, dr.y, dr.z];
    let s = fit.estimate.sigma();
    for k in 0..6 {
        let e = fit.estimate.params[k] - truth[k];
        assert!(
            e.abs() < 4.0 * s[k],
            "{}: error {e:e}, sigma {:e}",
            free[k].name(),
            s[k]
        );
        // Micrometres and tens of microradians: the data are informative.
        assert!(
            s[k] < if k < 3 { 1e-5 } else { 1e-3 },
            "{}: sigma {:e}",
            free[k].name(),
            s[k]
        );
    }
    // Only the top face: the position in the table plane and the spin are undetermined.
    let top: Vec<Pose> = sc.x_we[..100].to_vec();
    let e = fit_meshes(
        &top,
        &sc.x_ea,
        &x_wb0,
        &free,
        &sc.mesh_a,
        &sc.mesh_b,
        MtdMethod::Fast,
        &opts,
    )
    .unwrap_err();
    assert!(matches!(e, EstimateError::Undetermined { .. }), "{e:?}");
}
