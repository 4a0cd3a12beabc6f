//! Fast (GJK/EPA, polished) against exact (Minkowski-difference hull) signed MTD on seeded
//! random convex meshes: apart, touching and overlapping, with near-degenerate face-face
//! and edge-edge contacts (issue 4).

use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use touchfit::{
    geometry::{mtd_exact, ConvexMesh, MtdFast},
    math::Pose,
};

const AGREE: f64 = 1e-9;

fn rand_unit(rng: &mut ChaCha8Rng) -> Vector3<f64> {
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

/// `n` points on a random ellipsoid (all extreme), semi-axes 2-15 cm.
fn ellipsoid(rng: &mut ChaCha8Rng, n: usize, name: &str) -> ConvexMesh {
    let ax = Vector3::new(
        rng.random_range(0.02..0.15),
        rng.random_range(0.02..0.15),
        rng.random_range(0.02..0.15),
    );
    let pts: Vec<Point3<f64>> = (0..n)
        .map(|_| Point3::from(rand_unit(rng).component_mul(&ax)))
        .collect();
    ConvexMesh::from_points(name, &pts).unwrap()
}

/// Hull of `n` random points in a box (many interior points dropped).
fn blob(rng: &mut ChaCha8Rng, n: usize, name: &str) -> ConvexMesh {
    let pts: Vec<Point3<f64>> = (0..n)
        .map(|_| {
            Point3::new(
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.05..0.05),
                rng.random_range(-0.08..0.08),
            )
        })
        .collect();
    ConvexMesh::from_points(name, &pts).unwrap()
}

fn rand_pose(rng: &mut ChaCha8Rng, reach: f64) -> Pose {
    let t = rand_unit(rng) * rng.random_range(0.0..reach);
    let r = UnitQuaternion::from_scaled_axis(rand_unit(rng) * rng.random_range(0.0..3.1));
    Pose::from_parts(Translation3::from(t), r)
}

struct Tally {
    checked: usize,
    apart: usize,
    overlap: usize,
    touching: usize,
    worst: f64,
}

fn compare(
    tally: &mut Tally,
    fast: &MtdFast,
    a: &ConvexMesh,
    x_wa: &Pose,
    b: &ConvexMesh,
    x_wb: &Pose,
    what: &str,
) {
    let e = mtd_exact(a, x_wa, b, x_wb).unwrap();
    let f = fast.mtd(x_wa, x_wb).unwrap();
    let err = (f.mtd.distance - e.distance).abs();
    if std::env::var("MTD_DEBUG").is_ok() && f.fallback.is_some() {
        println!(
            "{what}: fallback {:?} at exact {:.3e}",
            f.fallback, e.distance
        );
    }
    assert!(
        err <= AGREE,
        "{what}: fast {} vs exact {} (|diff| = {err:.3e}), fallback {:?}",
        f.mtd.distance,
        e.distance,
        f.fallback
    );
    // The translations agree too when the nearest point is unique (not exactly touching).
    if e.distance.abs() > 1e-6 {
        assert!(
            (f.mtd.translation - e.translation).norm() <= 1e-7,
            "{what}: translations {:?} vs {:?}",
            f.mtd.translation,
            e.translation
        );
    }
    tally.checked += 1;
    tally.worst = tally.worst.max(err);
    if e.distance > 1e-9 {
        tally.apart += 1;
    } else if e.distance < -1e-9 {
        tally.overlap += 1;
    } else {
        tally.touching += 1;
    }
}

#[test]
fn fast_matches_exact_on_random_pairs() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut tally = Tally {
        checked: 0,
        apart: 0,
        overlap: 0,
        touching: 0,
        worst: 0.0,
    };
    let mut calls = 0;
    let mut fallbacks = 0;
    // (vertices of A, vertices of B, pose pairs): mostly small, a few big.
    let sizes = [
        (8, 8, 12),
        (12, 30, 12),
        (50, 20, 10),
        (100, 60, 6),
        (200, 40, 4),
        (1000, 8, 3),
        (8, 1000, 3),
    ];
    for (k, &(na, nb, poses)) in sizes.iter().enumerate() {
        let a = if k % 2 == 0 {
            ellipsoid(&mut rng, na, "A")
        } else {
            blob(&mut rng, na.max(8) * 2, "A")
        };
        let b = ellipsoid(&mut rng, nb, "B");
        let fast = MtdFast::new(&a, &b);
        for _ in 0..poses {
            let x_wa = rand_pose(&mut rng, 0.3);
            let x_wb = rand_pose(&mut rng, 0.3);
            compare(&mut tally, &fast, &a, &x_wa, &b, &x_wb, "random");
            // Touching: move A by the exact MTD translation.
            let e = mtd_exact(&a, &x_wa, &b, &x_wb).unwrap();
            let touch = Translation3::from(e.translation) * x_wa;
            compare(&mut tally, &fast, &a, &touch, &b, &x_wb, "touching");
            // Slightly apart and slightly overlapping from the touching pose.
            let dir = e.translation.try_normalize(0.0).unwrap_or(Vector3::x());
            let sign = if e.distance >= 0.0 { 1.0 } else { -1.0 };
            for s in [1e-4, -1e-4, -2e-2] {
                let x = Translation3::from(-dir * sign * s) * touch;
                compare(&mut tally, &fast, &a, &x, &b, &x_wb, "near contact");
            }
        }
        let r = fast.report();
        calls += r.calls;
        fallbacks += r.fallbacks;
    }
    println!(
        "checked {} (apart {}, overlap {}, touching {}), worst |fast - exact| = {:.3e}, \
         fallbacks {fallbacks}/{calls}",
        tally.checked, tally.apart, tally.overlap, tally.touching, tally.worst
    );
    assert!(tally.apart > 20 && tally.overlap > 20 && tally.touching > 10);
    // The fast path must mostly stand on its own (a test that always falls back would
    // compare the exact method with itself).
    assert!(
        fallbacks * 10 <= calls,
        "{fallbacks} fallbacks in {calls} calls"
    );
}

fn boxes() -> (ConvexMesh, ConvexMesh) {
    (
        ConvexMesh::cuboid("A", &Vector3::new(0.05, 0.04, 0.03)).unwrap(),
        ConvexMesh::cuboid("B", &Vector3::new(0.1, 0.08, 0.02)).unwrap(),
    )
}

/// Face-face contacts with faces parallel up to tiny rotations, and edge-edge contacts
/// between crossed boxes, apart and overlapping by small amounts.
#[test]
fn fast_matches_exact_on_near_degenerate_contacts() {
    let (a, b) = boxes();
    let fast = MtdFast::new(&a, &b);
    let mut tally = Tally {
        checked: 0,
        apart: 0,
        overlap: 0,
        touching: 0,
        worst: 0.0,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(44);
    let x_wb = Pose::identity();
    // Face-face: A's bottom face (z = -0.03) over B's top face (z = 0.02).
    for &tilt in &[0.0, 1e-12, 1e-9, 1e-6, 1e-3] {
        for &gap in &[1e-3, 1e-7, 0.0, -1e-7, -1e-3] {
            let axis = rand_unit(&mut rng);
            let r = UnitQuaternion::from_scaled_axis(axis * tilt);
            let slide = Vector3::new(
                rng.random_range(-0.05..0.05),
                rng.random_range(-0.04..0.04),
                0.0,
            );
            let x_wa = Pose::from_parts(
                Translation3::from(slide + Vector3::new(0.0, 0.0, 0.05 + gap)),
                r,
            );
            compare(&mut tally, &fast, &a, &x_wa, &b, &x_wb, "face-face");
        }
    }
    // Edge-edge: A rotated 45 deg about x (an edge points down) and about z, over B
    // rotated 45 deg about y (an edge points up), crossing.
    let ra = UnitQuaternion::from_scaled_axis(Vector3::z() * 0.7)
        * UnitQuaternion::from_scaled_axis(Vector3::x() * std::f64::consts::FRAC_PI_4);
    let rb = UnitQuaternion::from_scaled_axis(Vector3::y() * std::f64::consts::FRAC_PI_4);
    let x_wb_e = Pose::from_parts(Translation3::identity(), rb);
    // Heights: A's lowest point is -(0.04 + 0.03)/sqrt(2) below its centre; B's highest is
    // (0.1 + 0.02)/sqrt(2) above its centre.
    let touch_h = (0.07 + 0.12) / 2f64.sqrt();
    for &gap in &[1e-3, 1e-8, 0.0, -1e-8, -1e-3] {
        for &skew in &[0.0, 1e-9, 1e-5] {
            let r = UnitQuaternion::from_scaled_axis(rand_unit(&mut rng) * skew) * ra;
            let x_wa = Pose::from_parts(Translation3::new(0.0, 0.0, touch_h + gap), r);
            compare(&mut tally, &fast, &a, &x_wa, &b, &x_wb_e, "edge-edge");
        }
    }
    let r = fast.report();
    println!(
        "checked {}, worst {:.3e}, fallbacks {}/{}",
        tally.checked, tally.worst, r.fallbacks, r.calls
    );
    assert!(tally.apart > 5 && tally.overlap > 5);
    assert!(r.fallbacks * 20 <= r.calls, "{r:?}");
}

#[test]
fn cubes_at_known_offsets_fast_and_exact() {
    let a = ConvexMesh::cuboid("A", &Vector3::repeat(0.5)).unwrap();
    let b = ConvexMesh::cuboid("B", &Vector3::repeat(0.5)).unwrap();
    let fast = MtdFast::new(&a, &b);
    let o = Pose::identity();
    // Unit cubes; centre offset d along x gives MTD d - 1 (apart or overlapping).
    for d in [2.0, 1.5, 1.01, 1.0, 0.99, 0.7, 0.3] {
        let x_wb = Pose::from_parts(Translation3::new(d, 0.1, -0.2), Default::default());
        let expect = d - 1.0;
        let e = mtd_exact(&a, &o, &b, &x_wb).unwrap();
        let f = fast.mtd(&o, &x_wb).unwrap();
        assert!(
            (e.distance - expect).abs() < 1e-14,
            "exact {} vs {expect}",
            e.distance
        );
        assert!(
            (f.mtd.distance - expect).abs() < 1e-12,
            "fast {} vs {expect}",
            f.mtd.distance
        );
    }
    // Corner to corner along the diagonal: distance sqrt(3) (d - 1).
    let x_wb = Pose::from_parts(Translation3::new(1.5, 1.5, 1.5), Default::default());
    let f = fast.mtd(&o, &x_wb).unwrap();
    assert!((f.mtd.distance - 0.5 * 3f64.sqrt()).abs() < 1e-12);
    // A rotated 45 deg about z: its edge reaches x = sqrt(2)/2.
    let x_wa = Pose::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_scaled_axis(Vector3::z() * std::f64::consts::FRAC_PI_4),
    );
    let x_wb = Pose::from_parts(Translation3::new(1.5, 0.0, 0.0), Default::default());
    let expect = 1.0 - 0.5 * 2f64.sqrt();
    let e = mtd_exact(&a, &x_wa, &b, &x_wb).unwrap();
    let f = fast.mtd(&x_wa, &x_wb).unwrap();
    assert!((e.distance - expect).abs() < 1e-14);
    assert!((f.mtd.distance - expect).abs() < 1e-12);
}

/// Face-face and vertex-face contacts between prisms with many-sided faces: 40-gons are
/// polished over the outline of the supporting features; 70-gons give 4,900 vertex
/// differences, more than the polishing takes, so the fast path must fall back, say so,
/// count it and still return the exact value.
#[test]
fn many_sided_faces_polish_or_fall_back_counted() {
    let prism = |name: &str, sides: usize| {
        let pts: Vec<Point3<f64>> = (0..2 * sides)
            .map(|i| {
                let phi = 2.0 * std::f64::consts::PI * (i % sides) as f64 / sides as f64;
                let z = if i < sides { 0.0 } else { 0.02 };
                Point3::new(0.05 * phi.cos(), 0.05 * phi.sin(), z)
            })
            .collect();
        ConvexMesh::from_points(name, &pts).unwrap()
    };
    let x_wb = Pose::identity();
    let flat = Pose::from_parts(Translation3::new(0.001, 0.002, 0.025), Default::default());
    let tilted = Pose::from_parts(
        Translation3::new(0.001, 0.002, 0.025),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.05, 0.02, 0.0)),
    );
    let sunk = Translation3::new(0.0, 0.0, -0.01);
    let (a, b) = (prism("A", 40), prism("B", 40));
    let fast = MtdFast::new(&a, &b);
    for (x_wa, gap) in [
        (flat, 0.005),
        (tilted, f64::NAN),
        (sunk * flat, -0.005),
        (sunk * tilted, f64::NAN),
    ] {
        let f = fast.mtd(&x_wa, &x_wb).unwrap();
        let e = mtd_exact(&a, &x_wa, &b, &x_wb).unwrap();
        assert!(f.fallback.is_none(), "{:?}", f.fallback);
        assert!(
            (f.mtd.distance - e.distance).abs() < AGREE,
            "{} {}",
            f.mtd.distance,
            e.distance
        );
        if gap.is_finite() {
            assert!((e.distance - gap).abs() < 1e-12, "{}", e.distance);
        }
    }
    assert_eq!(
        fast.report(),
        touchfit::geometry::MtdFastReport {
            calls: 4,
            fallbacks: 0
        }
    );
    let (a, b) = (prism("A", 70), prism("B", 70));
    let fast = MtdFast::new(&a, &b);
    let f = fast.mtd(&flat, &x_wb).unwrap();
    assert_eq!(
        f.fallback,
        Some(touchfit::geometry::FallbackReason::LargeFeature)
    );
    assert!((f.mtd.distance - 0.005).abs() < 1e-12, "{}", f.mtd.distance);
    assert_eq!(
        fast.report(),
        touchfit::geometry::MtdFastReport {
            calls: 1,
            fallbacks: 1
        }
    );
}

/// Longer sweep for release runs: `TOUCHFIT_MTD_STRESS=20000 cargo test --release -p
/// touchfit --test geometry_mtd stress -- --ignored --nocapture`.
#[test]
#[ignore]
fn stress_fast_vs_exact() {
    let n: usize = std::env::var("TOUCHFIT_MTD_STRESS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed);
    let mut tally = Tally {
        checked: 0,
        apart: 0,
        overlap: 0,
        touching: 0,
        worst: 0.0,
    };
    let (mut calls, mut fallbacks) = (0, 0);
    while tally.checked < n {
        let na = rng.random_range(4..120);
        let nb = rng.random_range(4..120);
        let a = if rng.random_bool(0.5) {
            ellipsoid(&mut rng, na.max(4), "A")
        } else {
            blob(&mut rng, na.max(4) * 2, "A")
        };
        let b = if rng.random_bool(0.5) {
            ellipsoid(&mut rng, nb.max(4), "B")
        } else {
            blob(&mut rng, nb.max(4) * 2, "B")
        };
        let fast = MtdFast::new(&a, &b);
        for _ in 0..10 {
            let x_wa = rand_pose(&mut rng, 0.25);
            let x_wb = rand_pose(&mut rng, 0.25);
            compare(&mut tally, &fast, &a, &x_wa, &b, &x_wb, "stress");
            let e = mtd_exact(&a, &x_wa, &b, &x_wb).unwrap();
            let touch = Translation3::from(e.translation) * x_wa;
            compare(&mut tally, &fast, &a, &touch, &b, &x_wb, "stress touching");
        }
        calls += fast.report().calls;
        fallbacks += fast.report().fallbacks;
    }
    println!(
        "stress: checked {} (apart {}, overlap {}, touching {}), worst {:.3e}, fallbacks {fallbacks}/{calls}",
        tally.checked, tally.apart, tally.overlap, tally.touching, tally.worst
    );
}
