//! Unit tests of the features and their signed distances.
use super::*;
use approx::assert_relative_eq;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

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

#[test]
fn plane_sign_convention_and_coefficients_round_trip() {
    let p = Plane::new(Point3::new(0.0, 0.0, 1.0), Vector3::new(0.0, 0.0, 2.0)).unwrap();
    assert_relative_eq!(p.signed_distance(&Point3::new(5.0, 1.0, 3.0)), 2.0);
    assert_relative_eq!(p.signed_distance(&Point3::new(5.0, 1.0, 0.5)), -0.5);
    // z = 1 with the origin on the negative side cannot be written as abc.x + 1 = 0
    // with the same orientation.
    assert!(p.coefficients().is_none());
    let q = Plane::new(Point3::new(0.0, 0.0, 1.0), -Vector3::z()).unwrap();
    let abc = q.coefficients().unwrap();
    assert_relative_eq!(abc, Vector3::new(0.0, 0.0, -1.0));
    let back = Plane::from_coefficients(&abc).unwrap();
    for x in [Point3::new(0.3, -2.0, 0.2), Point3::new(1.0, 1.0, 4.0)] {
        assert_relative_eq!(
            back.signed_distance(&x),
            q.signed_distance(&x),
            epsilon = 1e-15
        );
        // Eq. 60: (abc.x + 1) / |abc|.
        assert_relative_eq!(
            back.signed_distance(&x),
            (abc.dot(&x.coords) + 1.0) / abc.norm(),
            epsilon = 1e-15
        );
    }
}

#[test]
fn bad_parameters_are_errors() {
    assert!(Plane::new(Point3::origin(), Vector3::zeros()).is_err());
    assert!(Plane::new(Point3::new(f64::NAN, 0.0, 0.0), Vector3::z()).is_err());
    assert!(CircleEdge::new(Point3::origin(), Vector3::z(), 0.0).is_err());
    assert!(CircleEdge::new(Point3::origin(), Vector3::z(), f64::NAN).is_err());
    assert!(Cylinder::new(Point3::origin(), Vector3::z(), 1.0, -1.0).is_err());
    assert!(Face::new(vec![Point3::origin(), Point3::new(1.0, 0.0, 0.0)]).is_err());
    let collinear = vec![
        Point3::origin(),
        Point3::new(1.0, 0.0, 0.0),
        Point3::new(2.0, 0.0, 0.0),
    ];
    assert!(Face::new(collinear).is_err());
    let non_convex = vec![
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(2.0, 0.0, 0.0),
        Point3::new(1.0, 0.5, 0.0),
        Point3::new(2.0, 2.0, 0.0),
        Point3::new(0.0, 2.0, 0.0),
    ];
    assert!(Face::new(non_convex).is_err());
}

#[test]
fn face_normal_follows_the_right_hand_rule() {
    let sq = vec![
        Point3::new(0.0, 0.0, 1.0),
        Point3::new(1.0, 0.0, 1.0),
        Point3::new(1.0, 1.0, 1.0),
        Point3::new(0.0, 1.0, 1.0),
    ];
    let f = Face::new(sq).unwrap();
    assert_relative_eq!(f.plane.normal.into_inner(), Vector3::z(), epsilon = 1e-15);
    assert!(f.contains_projection(&Point3::new(0.5, 0.5, 7.0), 0.0));
    assert!(!f.contains_projection(&Point3::new(1.5, 0.5, 7.0), 0.0));
}

#[test]
fn segment_plane_takes_the_deeper_end() {
    let plane = Plane::new(Point3::origin(), Vector3::z()).unwrap();
    let s = Segment::new(Point3::new(0.0, 0.0, 0.3), Point3::new(1.0, 0.0, -0.2)).unwrap();
    let d = s.signed_distance_to_plane(&plane);
    assert_relative_eq!(d.distance, -0.2);
    assert_eq!(d.point, s.b);
    assert!(!d.parallel);
    // Brute force over the segment.
    let brute = (0..=1000)
        .map(|i| plane.signed_distance(&(s.a + (s.b - s.a) * (i as f64 / 1000.0))))
        .fold(f64::INFINITY, f64::min);
    assert_relative_eq!(d.distance, brute, epsilon = 1e-15);
    let flat = Segment::new(Point3::new(0.0, 0.0, 0.1), Point3::new(1.0, 0.0, 0.1)).unwrap();
    assert!(flat.signed_distance_to_plane(&plane).parallel);
    assert_relative_eq!(
        s.distance_to_point(&Point3::new(2.0, 0.0, -0.2)),
        1.0,
        epsilon = 1e-15
    );
}

/// Eqs. 58-61 against a brute-force sampled circle, for random circles and planes.
#[test]
fn circle_plane_matches_sampled_circle() {
    let mut rng = ChaCha8Rng::seed_from_u64(58);
    let samples = 20_000;
    for _ in 0..200 {
        let c = CircleEdge::new(
            Point3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ),
            rand_unit(&mut rng),
            rng.random_range(0.01..0.5),
        )
        .unwrap();
        let plane = Plane::new(
            Point3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ),
            rand_unit(&mut rng),
        )
        .unwrap();
        let d = c.signed_distance_to_plane(&plane);
        let (brute_d, brute_p) = (0..samples)
            .map(|i| {
                let p = c.point_at(2.0 * std::f64::consts::PI * i as f64 / samples as f64);
                (plane.signed_distance(&p), p)
            })
            .fold((f64::INFINITY, Point3::origin()), |a, b| {
                if b.0 < a.0 {
                    b
                } else {
                    a
                }
            });
        // The analytic minimum is below every sample and within the sampling error
        // (R (1 - cos(pi / samples)) ~ R * 1.2e-8) of the best one.
        assert!(d.distance <= brute_d + 1e-15);
        assert!(
            brute_d - d.distance < c.radius * 2e-8,
            "{} {}",
            brute_d,
            d.distance
        );
        assert!((d.point - brute_p).norm() < c.radius * 1e-3);
        // The point is on the rim.
        assert_relative_eq!((d.point - c.center).norm(), c.radius, epsilon = 1e-12);
        assert!(c.axis.dot(&(d.point - c.center)).abs() < 1e-12);
        // Eq. 61 = |abc| * Eq. 60 whenever the plane has the abc form.
        if let Some(abc) = plane.coefficients() {
            let dhat = circle_plane_residual(&abc, &c.center, &c.axis, c.radius);
            assert_relative_eq!(dhat, abc.norm() * d.distance, epsilon = 1e-9);
        }
    }
}

#[test]
fn circle_parallel_to_plane_is_flagged() {
    let c = CircleEdge::new(Point3::new(0.0, 0.0, 2.0), Vector3::z(), 0.5).unwrap();
    let plane = Plane::new(Point3::origin(), Vector3::z()).unwrap();
    let d = c.signed_distance_to_plane(&plane);
    assert!(d.parallel);
    assert_relative_eq!(d.distance, 2.0, epsilon = 1e-15);
}

#[test]
fn cylinder_plane_and_point() {
    let cyl = Cylinder::new(Point3::new(0.0, 0.0, 0.1), Vector3::z(), 0.2, 0.5).unwrap();
    // Tilted plane: brute force over both rims.
    let plane = Plane::new(Point3::new(0.0, 0.0, 0.3), Vector3::new(0.3, -0.2, 1.0)).unwrap();
    let d = cyl.signed_distance_to_plane(&plane);
    let brute = (0..20_000)
        .flat_map(|i| {
            let phi = 2.0 * std::f64::consts::PI * i as f64 / 20_000.0;
            [cyl.base_edge().point_at(phi), cyl.top_edge().point_at(phi)]
        })
        .map(|p| plane.signed_distance(&p))
        .fold(f64::INFINITY, f64::min);
    assert!(d.distance <= brute + 1e-15 && brute - d.distance < 1e-8);
    assert!(d.distance < 0.0);
    assert_relative_eq!(
        cyl.signed_distance_to_point(&Point3::new(0.0, 0.0, 0.2)),
        -0.1
    );
    assert_relative_eq!(
        cyl.signed_distance_to_point(&Point3::new(0.5, 0.0, 0.3)),
        0.3
    );
    assert_relative_eq!(
        cyl.signed_distance_to_point(&Point3::new(0.5, 0.0, 1.0)),
        (0.09f64 + 0.16).sqrt(),
        epsilon = 1e-15
    );
}

#[test]
fn transforms_preserve_distances() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..50 {
        let x = crate::math::pose_from_translation_axis_angle(
            &Vector3::new(rng.random(), rng.random(), rng.random()),
            &(rand_unit(&mut rng) * rng.random_range(0.0..3.0)),
        );
        let c = CircleEdge::new(Point3::new(0.1, 0.2, 0.3), rand_unit(&mut rng), 0.1).unwrap();
        let plane = Plane::new(Point3::new(0.0, 0.1, 0.0), rand_unit(&mut rng)).unwrap();
        let d0 = c.signed_distance_to_plane(&plane).distance;
        let d1 = c
            .transformed(&x)
            .signed_distance_to_plane(&plane.transformed(&x))
            .distance;
        assert_relative_eq!(d0, d1, epsilon = 1e-12);
    }
}
