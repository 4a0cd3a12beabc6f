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
    if n.is_finite() && n > 1e-150 {
        Ok(Unit::new_unchecked(v / n))
    } else if v.iter().all(|c| c.is_finite()) && v.amax() > 0.0 {
        // Normalise before squaring: the norm of [1e308, 0, 0] overflows (and that of
        // [1e-200, 0, 0] underflows); scaled by its largest entry first it does not.
        let s = v / v.amax();
        Ok(Unit::new_unchecked(s / s.norm()))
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
mod tests;
