//! Geometry figures: exact (Minkowski-difference hull) against fast (GJK/EPA) signed MTD
//! for pairs of convex meshes of 50, 200 and 1,000 vertices, timed side by side.

use super::{median_ns, BenchRow};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;
use touchfit::{
    geometry::{mtd_exact, ConvexMesh, MtdFast},
    math::Pose,
};

fn unit(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let n = v.norm();
        if n > 0.1 && n < 1.0 {
            return v / n;
        }
    }
}

/// `n` points on an ellipsoid of semi-axes 5, 4 and 3 cm: all are hull vertices.
fn ellipsoid(rng: &mut ChaCha8Rng, n: usize) -> ConvexMesh {
    let ax = Vector3::new(0.05, 0.04, 0.03);
    let pts: Vec<Point3<f64>> = (0..n)
        .map(|_| Point3::from(unit(rng).component_mul(&ax)))
        .collect();
    ConvexMesh::from_points(format!("ellipsoid{n}"), &pts).expect("points on an ellipsoid")
}

/// Poses of B around A at the origin: half apart, half overlapping.
fn poses(rng: &mut ChaCha8Rng, k: usize) -> Vec<Pose> {
    (0..k)
        .map(|i| {
            let reach = if i % 2 == 0 { 0.12 } else { 0.04 };
            Pose::from_parts(
                Translation3::from(unit(rng) * reach),
                UnitQuaternion::from_scaled_axis(unit(rng) * rng.random_range(0.0..3.0)),
            )
        })
        .collect()
}

/// Measures the geometry figures.
pub fn run(quick: bool) -> Vec<BenchRow> {
    let mut rows = Vec::new();
    let mut rng = ChaCha8Rng::seed_from_u64(2014);
    let x_wa = Pose::identity();
    for &n in &[50usize, 200, 1000] {
        let a = ellipsoid(&mut rng, n);
        let b = ellipsoid(&mut rng, n);
        let fast = MtdFast::new(&a, &b);
        // The 1,000-vertex exact case builds the hull of a million points: one pose, and
        // a single repetition in --quick.
        let k = if n >= 1000 { 1 } else { 8 };
        let ps = poses(&mut rng, k);
        let fast_reps = if quick { 20 } else { 500 };
        let fast_ns = median_ns(fast_reps, || {
            for x_wb in &ps {
                std::hint::black_box(fast.mtd(&x_wa, x_wb).ok());
            }
        }) / k as f64;
        let exact_ns = if n >= 1000 && quick {
            let s = Instant::now();
            std::hint::black_box(mtd_exact(&a, &x_wa, &b, &ps[0]).ok());
            s.elapsed().as_nanos() as f64
        } else {
            let reps = match (n, quick) {
                (_, true) => 1,
                (1000, false) => 3,
                (200, false) => 5,
                _ => 20,
            };
            median_ns(reps, || {
                for x_wb in &ps {
                    std::hint::black_box(mtd_exact(&a, &x_wa, &b, x_wb).ok());
                }
            }) / k as f64
        };
        // Agreement on the same poses, for the note.
        let worst = ps
            .iter()
            .filter_map(|x_wb| {
                let e = mtd_exact(&a, &x_wa, &b, x_wb).ok()?;
                let f = fast.mtd(&x_wa, x_wb).ok()?;
                Some((e.distance - f.mtd.distance).abs())
            })
            .fold(0.0, f64::max);
        let rep = fast.report();
        rows.push(BenchRow::new(
            "geometry",
            &format!("MTD exact, {n} x {n} vertices"),
            exact_ns,
            "ns",
            format!("Minkowski hull of {} points; per pose, {k} poses", n * n),
        ));
        rows.push(BenchRow::new(
            "geometry",
            &format!("MTD fast, {n} x {n} vertices"),
            fast_ns,
            "ns",
            format!(
                "GJK/EPA + polish; per pose; fallbacks {}/{}",
                rep.fallbacks, rep.calls
            ),
        ));
        rows.push(BenchRow::new(
            "geometry",
            &format!("MTD exact/fast time ratio, {n} vertices"),
            exact_ns / fast_ns,
            "ratio",
            format!("same poses; max |exact - fast| = {worst:.1e} m"),
        ));
    }
    rows
}
