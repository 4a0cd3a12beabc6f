//! Signed minimal translational distance between two convex meshes (dissertation 2.4,
//! 4.3.2): the exact Minkowski-difference construction and the fast GJK/EPA path, on a
//! cube and the hull of random points, apart and overlapping.
//!
//! Run with `cargo run --release -p touchfit --example 05_mtd`.

use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use touchfit::{
    geometry::{mtd_exact, ConvexMesh, MtdFast},
    math::Pose,
};

fn main() -> Result<(), touchfit::geometry::GeometryError> {
    // A 10 cm cube, and the convex hull of 200 random points in a 6 cm ball.
    let cube = ConvexMesh::cuboid("cube", &Vector3::repeat(0.05))?;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let pts: Vec<Point3<f64>> = (0..200)
        .map(|_| loop {
            let p = Vector3::new(
                rng.random_range(-0.06..0.06),
                rng.random_range(-0.06..0.06),
                rng.random_range(-0.06..0.06),
            );
            if p.norm() < 0.06 {
                break Point3::from(p);
            }
        })
        .collect();
    let blob = ConvexMesh::from_points("blob", &pts)?;
    println!(
        "blob: {} of 200 points are hull vertices, {} triangles",
        blob.vertices().len(),
        blob.triangles().len()
    );

    // Prepare once, query at many poses (what the pose estimators do).
    let fast = MtdFast::new(&cube, &blob);
    let x_wa = Pose::identity();
    for x in [0.2, 0.12, 0.1, 0.08] {
        let x_wb = Pose::from_parts(
            Translation3::new(x, 0.01, -0.02),
            UnitQuaternion::from_scaled_axis(Vector3::new(0.2, 0.4, -0.1)),
        );
        let e = mtd_exact(&cube, &x_wa, &blob, &x_wb)?;
        let f = fast.mtd(&x_wa, &x_wb)?;
        println!(
            "blob at x = {x:.2} m: exact {:+.9} m ({:?}), fast {:+.9} m, |diff| {:.1e}{}",
            e.distance,
            e.feature,
            f.mtd.distance,
            (e.distance - f.mtd.distance).abs(),
            if f.fallback.is_some() {
                " (fell back)"
            } else {
                ""
            }
        );
    }
    println!("fast path: {:?}", fast.report());
    Ok(())
}
