//! Contact features in their own frames and the signed distances between the pairs the
//! estimators need (dissertation 4.2, 4.3.1).
//!
//! Every feature is a small `Copy`/`Clone` value expressed in some frame; `transformed(&x_wf)`
//! re-expresses a feature given in frame F in frame W. A [`Plane`] has an outward normal: the
//! free side is where the normal points. Signed distances to a plane are positive on the
//! free side and negative below it (penetration), and a feature's distance to a plane is
//! the signed distance of its deepest point, the one farthest along the negative normal
//! (Fig. 17).

use super::error::GeometryError;
use crate::math::Pose;
use nalgebra::{Point3, Unit, Vector3};

fn finite_point(p: &Point3<f64>, what: &'static str) -> Result<(), GeometryError> {
    if p.coords.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(GeometryError::NotFiniteParameter { what })
    }
}

fn unit_direction(
    v: &Vector3<f64>,
    what: &'static str,
) -> Result<Unit<Vector3<f64>>, GeometryError> {
    let n = v.norm();
    if n.is_finite() && n > 0.0 {
        Ok(Unit::new_unchecked(v / n))
    } else {
        Err(GeometryError::BadDirection {
            what,
            value: [v.x, v.y, v.z],
        })
    }
}

fn positive(v: f64, what: &'static str) -> Result<f64, GeometryError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(GeometryError::NotPositive { what, value: v })
    }
}

/// Signed distance of `p` from the plane through `point` with unit `normal`: positive on
/// the side the normal points to, negative behind the plane.
#[must_use]
pub fn point_plane_signed_distance(
    p: &Point3<f64>,
    point: &Point3<f64>,
    normal: &Unit<Vector3<f64>>,
) -> f64 {
    normal.dot(&(p - point))
}

/// An unbounded plane (the supporting plane of a face): a point on it and the outward unit
/// normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// A point on the plane.
    pub point: Point3<f64>,
    /// Outward unit normal (towards the free side).
    pub normal: Unit<Vector3<f64>>,
}

impl Plane {
    /// The plane through `point` with normal direction `normal` (normalised here).
    pub fn new(point: Point3<f64>, normal: Vector3<f64>) -> Result<Plane, GeometryError> {
        finite_point(&point, "plane point")?;
        Ok(Plane {
            point,
            normal: unit_direction(&normal, "plane normal")?,
        })
    }

    /// The plane `a x + b y + c z + 1 = 0` of the dissertation (Eqs. 33, 53, 60), with the
    /// normal `(a, b, c) / |(a, b, c)|`: the origin is on the free (positive) side.
    pub fn from_coefficients(abc: &Vector3<f64>) -> Result<Plane, GeometryError> {
        let normal = unit_direction(abc, "plane coefficients (a, b, c)")?;
        let n2 = abc.norm_squared();
        Ok(Plane {
            point: Point3::from(-abc / n2),
            normal,
        })
    }

    /// The coefficients `(a, b, c)` with `a x + b y + c z + 1 = 0` and the same sign
    /// convention as [`Plane::from_coefficients`]; `None` when the plane passes through the
    /// origin (that form cannot represent it).
    #[must_use]
    pub fn coefficients(&self) -> Option<Vector3<f64>> {
        // n.x - n.p0 = 0  <=>  (n / (-n.p0)) . x + 1 = 0, valid while n.p0 < 0 keeps the
        // origin on the positive side; for n.p0 > 0 the origin is behind the plane and the
        // same form with a positive right-hand side flips the normal, which we refuse.
        let d = self.normal.dot(&self.point.coords);
        if d < 0.0 && d.is_finite() {
            Some(self.normal.into_inner() / -d)
        } else {
            None
        }
    }

    /// Signed distance of `p` (positive on the normal side).
    #[must_use]
    pub fn signed_distance(&self, p: &Point3<f64>) -> f64 {
        point_plane_signed_distance(p, &self.point, &self.normal)
    }

    /// Orthogonal projection of `p` onto the plane.
    #[must_use]
    pub fn project(&self, p: &Point3<f64>) -> Point3<f64> {
        p - self.normal.into_inner() * self.signed_distance(p)
    }

    /// The plane re-expressed by `x` (given in frame F, returned in frame W for `x = x_wf`).
    #[must_use]
    pub fn transformed(&self, x: &Pose) -> Plane {
        Plane {
            point: x * self.point,
            normal: x.rotation * self.normal,
        }
    }
}

/// A vertex feature: one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vertex {
    /// The point.
    pub point: Point3<f64>,
}

impl Vertex {
    /// Signed distance to a plane (point-plane contact).
    #[must_use]
    pub fn signed_distance_to_plane(&self, plane: &Plane) -> f64 {
        plane.signed_distance(&self.point)
    }

    /// The vertex re-expressed by `x`.
    #[must_use]
    pub fn transformed(&self, x: &Pose) -> Vertex {
        Vertex {
            point: x * self.point,
        }
    }
}

/// A bounded planar face: a convex polygon and its supporting plane. The vertices go
/// counter-clockwise seen from the free side (right-hand rule gives the outward normal).
#[derive(Debug, Clone, PartialEq)]
pub struct Face {
    /// Supporting plane; its point is the polygon's centroid.
    pub plane: Plane,
    /// The corners, counter-clockwise about the normal.
    pub vertices: Vec<Point3<f64>>,
}

impl Face {
    /// A face from its corners (counter-clockwise about the outward normal). The normal is
    /// Newell's (robust for any planar polygon); the corners must lie on one plane within
    /// `1e-9` times the polygon's size and form a convex polygon.
    pub fn new(vertices: Vec<Point3<f64>>) -> Result<Face, GeometryError> {
        let bad = |reason: &str| GeometryError::BadPolygon {
            reason: reason.to_string(),
        };
        if vertices.len() < 3 {
            return Err(bad("fewer than 3 corners"));
        }
        for v in &vertices {
            finite_point(v, "face corner")?;
        }
        let n = vertices.len();
        let mut newell = Vector3::zeros();
        let mut centroid = Vector3::zeros();
        for i in 0..n {
            let a = vertices[i].coords;
            let b = vertices[(i + 1) % n].coords;
            newell += a.cross(&b);
            centroid += a;
        }
        centroid /= n as f64;
        let size = vertices
            .iter()
            .map(|v| (v.coords - centroid).norm())
            .fold(0.0, f64::max);
        if newell.norm() <= 1e-12 * size * size || size == 0.0 {
            return Err(bad("the corners are collinear or coincide"));
        }
        let normal = Unit::new_normalize(newell);
        let plane = Plane {
            point: Point3::from(centroid),
            normal,
        };
        for (i, v) in vertices.iter().enumerate() {
            let d = plane.signed_distance(v);
            if d.abs() > 1e-9 * size {
                return Err(GeometryError::BadPolygon {
                    reason: format!("corner {i} is {d:.3e} off the face plane"),
                });
            }
        }
        // Convex and counter-clockwise: every turn is to the left about the normal.
        for i in 0..n {
            let a = vertices[i];
            let b = vertices[(i + 1) % n];
            let c = vertices[(i + 2) % n];
            let turn = (b - a).cross(&(c - b)).dot(&normal);
            if turn < -1e-12 * size * size {
                return Err(GeometryError::BadPolygon {
                    reason: format!("not convex at corner {}", (i + 1) % n),
                });
            }
        }
        Ok(Face { plane, vertices })
    }

    /// Whether the projection of `p` onto the face plane falls inside the polygon (with a
    /// tolerance `tol` in metres, positive = more permissive).
    #[must_use]
    pub fn contains_projection(&self, p: &Point3<f64>, tol: f64) -> bool {
        let n = self.vertices.len();
        (0..n).all(|i| {
            let a = self.vertices[i];
            let b = self.vertices[(i + 1) % n];
            let e = b - a;
            let inward = self.plane.normal.cross(&e);
            let len = inward.norm();
            len == 0.0 || inward.dot(&(p - a)) / len >= -tol
        })
    }

    /// The face re-expressed by `x`.
    #[must_use]
    pub fn transformed(&self, x: &Pose) -> Face {
        Face {
            plane: self.plane.transformed(x),
            vertices: self.vertices.iter().map(|v| x * v).collect(),
        }
    }
}

/// A straight edge: the segment from `a` to `b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// First end.
    pub a: Point3<f64>,
    /// Second end.
    pub b: Point3<f64>,
}

/// Signed distance of a feature to a plane and the deepest point that attains it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentPlaneDistance {
    /// Signed distance (negative = penetration).
    pub distance: f64,
    /// The point of the segment farthest along the negative plane normal.
    pub point: Point3<f64>,
    /// Whether the segment is parallel to the plane (every point is equally deep; `point`
    /// is then the first end).
    pub parallel: bool,
}

impl Segment {
    /// A segment; the ends must be finite (they may coincide: a degenerate edge is a vertex).
    pub fn new(a: Point3<f64>, b: Point3<f64>) -> Result<Segment, GeometryError> {
        finite_point(&a, "segment end a")?;
        finite_point(&b, "segment end b")?;
        Ok(Segment { a, b })
    }

    /// Length of the segment.
    #[must_use]
    pub fn length(&self) -> f64 {
        (self.b - self.a).norm()
    }

    /// The closest point of the segment to `p`.
    #[must_use]
    pub fn closest_point(&self, p: &Point3<f64>) -> Point3<f64> {
        let e = self.b - self.a;
        let l2 = e.norm_squared();
        if l2 == 0.0 {
            return self.a;
        }
        let t = ((p - self.a).dot(&e) / l2).clamp(0.0, 1.0);
        self.a + e * t
    }

    /// Euclidean distance from `p` to the segment.
    #[must_use]
    pub fn distance_to_point(&self, p: &Point3<f64>) -> f64 {
        (p - self.closest_point(p)).norm()
    }

    /// Segment-plane signed distance: the deeper end decides (a segment is convex, so its
    /// minimum of a linear function is at an end).
    #[must_use]
    pub fn signed_distance_to_plane(&self, plane: &Plane) -> SegmentPlaneDistance {
        let da = plane.signed_distance(&self.a);
        let db = plane.signed_distance(&self.b);
        let scale = self.length().max(f64::MIN_POSITIVE);
        let parallel = (da - db).abs() <= 1e-12 * scale;
        if db < da {
            SegmentPlaneDistance {
                distance: db,
                point: self.b,
                parallel,
            }
        } else {
            SegmentPlaneDistance {
                distance: da,
                point: self.a,
                parallel,
            }
        }
    }

    /// The segment re-expressed by `x`.
    #[must_use]
    pub fn transformed(&self, x: &Pose) -> Segment {
        Segment {
            a: x * self.a,
            b: x * self.b,
        }
    }
}

/// A circular edge (the rim of a disk, e.g. a cylinder's base, Fig. 16): centre `q`, unit
/// axis `n` (the disk normal) and radius `R`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CircleEdge {
    /// Centre `q`.
    pub center: Point3<f64>,
    /// Unit normal `n` of the disk.
    pub axis: Unit<Vector3<f64>>,
    /// Radius `R` (> 0).
    pub radius: f64,
}

/// Result of the circle-plane signed distance (Eqs. 58-60).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CirclePlaneDistance {
    /// Signed distance `D` of the deepest circle point (Eq. 60; negative = penetration).
    pub distance: f64,
    /// The deepest point `p` (Eq. 59).
    pub point: Point3<f64>,
    /// Whether the disk is parallel to the plane (Eq. 58 gives `u = 0`): every rim point is
    /// equally deep and `point` is an arbitrary rim point.
    pub parallel: bool,
}

impl CircleEdge {
    /// A circle edge; the axis is normalised here.
    pub fn new(
        center: Point3<f64>,
        axis: Vector3<f64>,
        radius: f64,
    ) -> Result<CircleEdge, GeometryError> {
        finite_point(&center, "circle centre")?;
        Ok(CircleEdge {
            center,
            axis: unit_direction(&axis, "circle axis")?,
            radius: positive(radius, "circle radius")?,
        })
    }

    /// An orthonormal pair `(u, v)` spanning the disk plane with `u x v = n`.
    #[must_use]
    pub fn basis(&self) -> (Unit<Vector3<f64>>, Unit<Vector3<f64>>) {
        let n = self.axis.into_inner();
        // Cross with the world axis least aligned with n: never near zero.
        let pick = if n.x.abs() <= n.y.abs() && n.x.abs() <= n.z.abs() {
            Vector3::x()
        } else if n.y.abs() <= n.z.abs() {
            Vector3::y()
        } else {
            Vector3::z()
        };
        let u = Unit::new_normalize(pick.cross(&n));
        let v = Unit::new_normalize(n.cross(&u));
        (u, v)
    }

    /// The rim point at angle `phi` (rad): `q + R (cos(phi) u + sin(phi) v)` with the basis
    /// of [`CircleEdge::basis`] (the parametrisation before Eq. 53).
    #[must_use]
    pub fn point_at(&self, phi: f64) -> Point3<f64> {
        let (u, v) = self.basis();
        let (s, c) = phi.sin_cos();
        self.center + (u.into_inner() * c + v.into_inner() * s) * self.radius
    }

    /// The rim point farthest in direction `dir` (the circle's support point): project
    /// `dir` onto the disk plane and step `R` along it (Eqs. 58-59 with `dir = -(a,b,c)`).
    /// Returns the point and whether `dir` is parallel to the axis (then every rim point is
    /// extreme and an arbitrary one is returned).
    #[must_use]
    pub fn extreme_point(&self, dir: &Vector3<f64>) -> (Point3<f64>, bool) {
        let n = self.axis.into_inner();
        // Eq. 58: u = dir - n n^T dir.
        let u = dir - n * n.dot(dir);
        let len = u.norm();
        if len <= 1e-12 * dir.norm() || len == 0.0 {
            let (b, _) = self.basis();
            (self.center + b.into_inner() * self.radius, true)
        } else {
            // Eq. 59: p = q + R u / |u|.
            (self.center + u * (self.radius / len), false)
        }
    }

    /// Circle-plane signed distance (Eqs. 58-60): the signed distance to `plane` of the rim
    /// point farthest along the plane's negative normal. Negative means the rim crosses the
    /// plane (penetration) and `-distance` is the depth.
    #[must_use]
    pub fn signed_distance_to_plane(&self, plane: &Plane) -> CirclePlaneDistance {
        let (point, parallel) = self.extreme_point(&-plane.normal.into_inner());
        CirclePlaneDistance {
            // Eq. 60 with a unit normal.
            distance: plane.signed_distance(&point),
            point,
            parallel,
        }
    }

    /// The circle re-expressed by `x`.
    #[must_use]
    pub fn transformed(&self, x: &Pose) -> CircleEdge {
        CircleEdge {
            center: x * self.center,
            axis: x.rotation * self.axis,
            radius: self.radius,
        }
    }
}

/// The dissertation's simplified circle-plane residual `D^` (Eq. 61) for the plane
/// `a x + b y + c z + 1 = 0` with `abc = (a, b, c)`, circle centre `q`, unit axis `n` and
/// radius `r`:
/// `D^ = a q_x + b q_y + c q_z + 1 - r sqrt(|abc|^2 - (n . abc)^2)`.
///
/// It equals `|abc|` times the signed distance of Eq. 60 (the factor dropped in Eq. 61),
/// so its zero set is the set of touching configurations.
#[must_use]
pub fn circle_plane_residual(
    abc: &Vector3<f64>,
    q: &Point3<f64>,
    n: &Unit<Vector3<f64>>,
    r: f64,
) -> f64 {
    let t = n.dot(abc);
    // Clamp: rounding can make |abc|^2 - (n.abc)^2 slightly negative when n || abc.
    let s = (abc.norm_squared() - t * t).max(0.0).sqrt();
    abc.dot(&q.coords) + 1.0 - r * s
}

/// A solid right circular cylinder: the disk of radius `radius` about `axis` at
/// `base_center`, swept `height` along `axis`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Centre of the base disk.
    pub base_center: Point3<f64>,
    /// Unit axis from the base to the top.
    pub axis: Unit<Vector3<f64>>,
    /// Radius (> 0).
    pub radius: f64,
    /// Height (> 0).
    pub height: f64,
}

impl Cylinder {
    /// A cylinder; the axis is normalised here.
    pub fn new(
        base_center: Point3<f64>,
        axis: Vector3<f64>,
        radius: f64,
        height: f64,
    ) -> Result<Cylinder, GeometryError> {
        finite_point(&base_center, "cylinder base centre")?;
        Ok(Cylinder {
            base_center,
            axis: unit_direction(&axis, "cylinder axis")?,
            radius: positive(radius, "cylinder radius")?,
            height: positive(height, "cylinder height")?,
        })
    }

    /// The base rim.
    #[must_use]
    pub fn base_edge(&self) -> CircleEdge {
        CircleEdge {
            center: self.base_center,
            axis: self.axis,
            radius: self.radius,
        }
    }

    /// The top rim.
    #[must_use]
    pub fn top_edge(&self) -> CircleEdge {
        CircleEdge {
            center: self.base_center + self.axis.into_inner() * self.height,
            axis: self.axis,
            radius: self.radius,
        }
    }

    /// Cylinder-plane signed distance: the solid is convex, so its deepest point lies on
    /// one of the two rims (Eqs. 58-60 on each rim, the deeper wins).
    #[must_use]
    pub fn signed_distance_to_plane(&self, plane: &Plane) -> CirclePlaneDistance {
        let a = self.base_edge().signed_distance_to_plane(plane);
        let b = self.top_edge().signed_distance_to_plane(plane);
        if b.distance < a.distance {
            b
        } else {
            a
        }
    }

    /// Signed distance from a point to the solid cylinder (negative inside).
    #[must_use]
    pub fn signed_distance_to_point(&self, p: &Point3<f64>) -> f64 {
        let d = p - self.base_center;
        let h = self.axis.dot(&d);
        let radial = (d - self.axis.into_inner() * h).norm();
        // Distances outside the radial and axial slabs, combined as for a 2D box in
        // (radial, axial) coordinates.
        let dr = radial - self.radius;
        let dh = (h - self.height).max(-h);
        if dr > 0.0 || dh > 0.0 {
            (dr.max(0.0).powi(2) + dh.max(0.0).powi(2)).sqrt()
        } else {
            dr.max(dh)
        }
    }

    /// The cylinder re-expressed by `x`.
    #[must_use]
    pub fn transformed(&self, x: &Pose) -> Cylinder {
        Cylinder {
            base_center: x * self.base_center,
            axis: x.rotation * self.axis,
            radius: self.radius,
            height: self.height,
        }
    }
}

#[cfg(test)]
mod tests {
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
            let x = crate::pose_from_translation_axis_angle(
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
}
