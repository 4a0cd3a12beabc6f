//! Fit the face of B that a vertex of A slid along (dissertation 4.5, Eq. 64) and update
//! B's pose so that the model stays in contact (Eq. 66 -> Eq. 67).
//!
//! Synthetic data: 2,000 contact points over an 8 cm slide along the true face, 20 um
//! noise. Run: `cargo run --example 07_fit_plane`.

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use touchfit::{
    estimate::{fit_plane_orthogonal, update_from_plane_fit, FacePlane},
    math::pose_from_row_major,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The current estimate of B after the guarded move (Eq. 66): B's y axis is the table
    // normal, its x axis the normal of the face we slide along (ERRATA, Chapter 5).
    let x_wb = pose_from_row_major(
        &[
            1.0, 0.0, 0.0, 0.4084, 0.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -0.01, 0.0, 0.0, 0.0, 1.0,
        ],
        1e-9,
    )?;
    let face = FacePlane::from_point(&Vector3::x(), &Vector3::new(0.1004, 0.0, 0.0))?;

    // The real face is turned by -4.95 deg about the table normal.
    let truth = -0.0864_f64;
    let n = Vector3::new(truth.cos(), truth.sin(), 0.0);
    let along = Vector3::new(-truth.sin(), truth.cos(), 0.0);
    let p_last = Vector3::new(0.50884, 0.11667, 0.02);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let noise = Normal::new(0.0, 20e-6)?;
    let points: Vec<Vector3<f64>> = (0..2000)
        .map(|i| {
            let s = i as f64 / 1999.0;
            p_last - along * (0.08 * (1.0 - s))
                + Vector3::new(
                    noise.sample(&mut rng),
                    noise.sample(&mut rng),
                    noise.sample(&mut rng),
                )
        })
        .collect();

    // Eq. 64: the plane through the points, orthogonal to the table normal.
    let fit = fit_plane_orthogonal(&points, &[Vector3::z()], None)?;
    let normal = fit.normal_toward(&n);
    println!(
        "plane w = {:.6?}, normal {:.6?} (truth {:.6?})",
        fit.w.as_slice(),
        normal.as_slice(),
        n.as_slice()
    );
    println!(
        "rms algebraic residual {:.2e}, largest sigma of (a, b, c) = {:.2e}",
        fit.estimate.rms,
        fit.estimate.sigma().max()
    );

    // 4.4: rotate B about the table normal through the last contact point, then translate
    // so that the contact point lies on the face again.
    let (x_new, angle, sigma) = update_from_plane_fit(&x_wb, &face, &fit, &Vector3::z(), &p_last)?;
    println!(
        "rotation about the table normal: {:.4} deg +- {:.4} deg (truth {:.4} deg)",
        angle.to_degrees(),
        sigma.to_degrees(),
        truth.to_degrees()
    );
    println!(
        "updated x_wb (compare Eq. 67):\n{:.4}",
        x_new.to_homogeneous()
    );
    Ok(())
}
