//! The table-constrained plane fit (Eq. 64) on contact points from forward kinematics of
//! noisy joint readings: the real pipeline of 4.5 (sensed joints -> FK -> x_we * x_ea * p_a).

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use touchfit::{
    estimate::{contact_points, fit_plane_orthogonal},
    kinematics::{fk, WamIk},
    math::{pose_from_translation_axis_angle, Joints, Pose},
    model::ArmModel,
};

#[test]
fn joint_noise_through_fk_gives_the_face_angle_within_sigma() {
    let m = ArmModel::wam();
    let ik = WamIk::new(&m).unwrap();
    let q_ref = Joints::from([0.0, 0.8, 0.0, 1.6, 0.0, 0.6, 0.0]);
    let x_ref = fk(&m, &q_ref);
    // Grasp: the contact vertex 15 cm beyond the tool plate.
    let x_ea = pose_from_translation_axis_angle(&Vector3::new(0.0, 0.0, 0.15), &Vector3::zeros());
    let p_a = Vector3::new(0.0, 0.0, 0.0);
    // The true face: vertical, turned -0.05 rad about world z, through the start point.
    let angle = -0.05f64;
    let along = Vector3::new(-angle.sin(), angle.cos(), 0.0);
    let start = (x_ref * x_ea).translation.vector;
    // True joint paths: IK of the tool poses that put the vertex on the face, 2,000 samples
    // over 8 cm with the orientation held.
    let mut q_prev = q_ref;
    let truth: Vec<Joints> = (0..2000)
        .map(|i| {
            let s = i as f64 / 1999.0;
            let p = start + along * (0.08 * s - 0.04);
            let x_wa = Pose::from_parts(p.into(), x_ref.rotation * x_ea.rotation);
            let x_we = x_wa * x_ea.inverse();
            let (q, _) = ik
                .solve(&x_we, q_prev[2], &q_prev)
                .closest_to(&q_prev)
                .expect("reachable");
            q_prev = q;
            q
        })
        .collect();
    let seeds = 12;
    let mut errs = Vec::new();
    let mut sig = 0.0;
    for seed in 0..seeds {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, 1e-5).unwrap();
        let x_we: Vec<Pose> = truth
            .iter()
            .map(|q| fk(&m, &q.map(|v| v + noise.sample(&mut rng))))
            .collect();
        let pts = contact_points(&x_we, &x_ea, &p_a);
        let fit = fit_plane_orthogonal(&pts, &[Vector3::z()], None).unwrap();
        let (a, s) = fit
            .angle_about(&Vector3::z(), &Vector3::new(1.0, 0.0, 0.0))
            .unwrap();
        let e = a - angle;
        assert!(e.abs() < 4.0 * s, "seed {seed}: {a} vs {angle}, sigma {s}");
        errs.push(e);
        sig += s / seeds as f64;
    }
    let spread = (errs.iter().map(|e| e * e).sum::<f64>() / seeds as f64).sqrt();
    let ratio = sig / spread;
    assert!(
        (0.5..2.0).contains(&ratio),
        "sigma/spread {ratio} (sigma {sig}, spread {spread})"
    );
}
