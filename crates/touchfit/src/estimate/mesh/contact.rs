//! The first-order change of a signed MTD under rigid motions of A and B: the contact
//! direction and a point on the line of contact, from which the mesh fit's residual
//! Jacobian is built analytically ([`super::MeshSolver::GaussNewton`]).
//!
//! Let `t` be the MTD's translation (the shortest translation of A that makes the meshes
//! touch) and `d` the signed distance; `n = t / d` is the unit normal from A towards B in
//! both cases (apart: `t` points at B; overlapping: `t` points out of B and `d < 0`).
//! After A is translated by `t` the meshes touch at the features of A extreme along `n`
//! and of B extreme along `-n`. Moving the material of B at the contact by `dp_b` and
//! that of A by `dp_a` changes `d` by `n . (dp_b - dp_a)` to first order (the envelope
//! theorem on `d = min_w h_{B-A}(w)`, or on the nearest points when apart). For a rotation
//! the result depends only on the line through the contact along `n`, so any point of
//! that line will do; [`contact_point`] finds one in the overlap of the two supporting
//! features seen along `n`. Where the supporting features are parallel faces (face on
//! face) the MTD is not differentiable in rotation and the overlap's centroid gives a
//! generalised gradient.

use nalgebra::{Point3, Vector2, Vector3};

use crate::geometry::{ConvexMesh, Mtd};
use crate::math::Pose;

/// A signed MTD with its first-order geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshContact {
    /// The signed distance (m): positive apart, negative overlapping.
    pub distance: f64,
    /// Unit normal (world) from A towards B: translating B along it by `e` increases the
    /// distance by `e`, translating A along it decreases it by `e`.
    pub normal: Vector3<f64>,
    /// A point (world) on the line of contact along `normal`.
    pub point: Point3<f64>,
}

/// A distance between A at `x_wa` and B at `x_wb` for the mesh fit: any
/// `Fn(&Pose, &Pose) -> f64` is one (no contact geometry, so Gauss-Newton differentiates
/// it numerically); [`MeshPairDistance`] also gives the contact for an analytic Jacobian.
pub trait MeshDistance: Sync {
    /// The signed distance (m); NaN when it cannot be computed.
    fn distance(&self, x_wa: &Pose, x_wb: &Pose) -> f64;

    /// The distance with its normal and contact point, or `None` when unknown (no
    /// geometry, touching exactly, or a failed computation).
    fn contact(&self, _x_wa: &Pose, _x_wb: &Pose) -> Option<MeshContact> {
        None
    }

    /// Whether [`MeshDistance::contact`] can ever answer.
    fn has_contacts(&self) -> bool {
        false
    }
}

impl<F> MeshDistance for F
where
    F: Fn(&Pose, &Pose) -> f64 + Sync,
{
    fn distance(&self, x_wa: &Pose, x_wb: &Pose) -> f64 {
        self(x_wa, x_wb)
    }
}

/// The signed MTD between two convex meshes by the fast method, with contacts.
#[derive(Debug)]
pub struct MeshPairDistance<'a> {
    /// Mesh A (held).
    pub mesh_a: &'a ConvexMesh,
    /// Mesh B (static).
    pub mesh_b: &'a ConvexMesh,
    /// The prepared fast MTD of the pair.
    pub fast: &'a crate::geometry::MtdFast,
}

impl MeshDistance for MeshPairDistance<'_> {
    fn distance(&self, x_wa: &Pose, x_wb: &Pose) -> f64 {
        self.fast
            .mtd(x_wa, x_wb)
            .map_or(f64::NAN, |r| r.mtd.distance)
    }

    fn contact(&self, x_wa: &Pose, x_wb: &Pose) -> Option<MeshContact> {
        let m = self.fast.mtd(x_wa, x_wb).ok()?.mtd;
        contact_of(&m, self.mesh_a, x_wa, self.mesh_b, x_wb)
    }

    fn has_contacts(&self) -> bool {
        true
    }
}

/// The contact of an MTD `m` between `a` at `x_wa` and `b` at `x_wb`: its distance, the
/// unit normal from A towards B and a point on the line of contact; `None` when touching
/// exactly (no direction) or not finite.
pub(super) fn contact_of(
    m: &Mtd,
    a: &ConvexMesh,
    x_wa: &Pose,
    b: &ConvexMesh,
    x_wb: &Pose,
) -> Option<MeshContact> {
    let len = m.translation.norm();
    if len.is_nan() || len <= 0.0 || !m.distance.is_finite() || m.distance == 0.0 {
        return None;
    }
    let normal = m.translation / m.distance;
    let normal = normal / normal.norm();
    let point = contact_point(a, x_wa, b, x_wb, &normal)?;
    Some(MeshContact {
        distance: m.distance,
        normal,
        point,
    })
}

/// Vertices of `mesh` at `x` (world) within `tol` of the largest `n . v`.
fn support_set(mesh: &ConvexMesh, x: &Pose, n: &Vector3<f64>, tol: f64) -> Vec<Point3<f64>> {
    let nl = x.rotation.inverse() * n;
    let best = mesh
        .vertices()
        .iter()
        .map(|v| nl.dot(&v.coords))
        .fold(f64::NEG_INFINITY, f64::max);
    mesh.vertices()
        .iter()
        .filter(|v| nl.dot(&v.coords) >= best - tol)
        .map(|v| x * v)
        .collect()
}

/// A point on the line of contact along `n` (unit, A towards B): the supporting vertex
/// when one side has a single one, else a point in the overlap of the two supporting
/// features projected on the plane normal to `n`. `None` only for non-finite input.
#[must_use]
pub fn contact_point(
    a: &ConvexMesh,
    x_wa: &Pose,
    b: &ConvexMesh,
    x_wb: &Pose,
    n: &Vector3<f64>,
) -> Option<Point3<f64>> {
    if !n.iter().all(|v| v.is_finite()) {
        return None;
    }
    let tol = 1e-9 * (a.size() + b.size());
    let sa = support_set(a, x_wa, n, tol);
    if sa.len() == 1 {
        return Some(sa[0]);
    }
    let sb = support_set(b, x_wb, &-n, tol);
    if sb.len() == 1 {
        return Some(sb[0]);
    }
    // Coordinates in the plane normal to n.
    let u = n.cross(&if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    });
    let u = u / u.norm();
    let v = n.cross(&u);
    let flat = |s: &[Point3<f64>]| -> Vec<Vector2<f64>> {
        s.iter()
            .map(|p| Vector2::new(u.dot(&p.coords), v.dot(&p.coords)))
            .collect()
    };
    let (ha, hb) = (hull_2d(flat(&sa)), hull_2d(flat(&sb)));
    let c = overlap_point(&ha, &hb).unwrap_or_else(|| {
        // No overlap found (rounding): the mean of both features.
        let all: Vec<Vector2<f64>> = ha.iter().chain(&hb).copied().collect();
        all.iter().sum::<Vector2<f64>>() / all.len() as f64
    });
    let h = n.dot(&sa[0].coords);
    Some(Point3::from(u * c.x + v * c.y + n * h))
}

fn cross2(o: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

/// Convex hull, counter-clockwise, collinear points dropped (Andrew's monotone chain): one
/// point, a segment (two) or a polygon.
fn hull_2d(mut p: Vec<Vector2<f64>>) -> Vec<Vector2<f64>> {
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let mut h: Vec<Vector2<f64>> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = h.len();
        let pts: Box<dyn Iterator<Item = &Vector2<f64>>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for q in pts {
            while h.len() >= start + 2 && cross2(&h[h.len() - 2], &h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(*q);
        }
        h.pop();
    }
    h
}

/// A point in both convex sets (points, segments or polygons from [`hull_2d`]): the
/// centroid of the vertices of their intersection.
fn overlap_point(a: &[Vector2<f64>], b: &[Vector2<f64>]) -> Option<Vector2<f64>> {
    let (small, big) = if a.len() <= b.len() { (a, b) } else { (b, a) };
    let clipped = match (small.len(), big.len()) {
        (0, _) => return None,
        (1, _) => return Some(small[0]),
        (2, 2) => return segments_meet(small, big),
        (2, _) => clip_segment(small[0], small[1], big)?,
        _ => clip_polygon(small.to_vec(), big),
    };
    if clipped.is_empty() {
        return None;
    }
    Some(clipped.iter().sum::<Vector2<f64>>() / clipped.len() as f64)
}

/// The part of segment `p0 p1` inside the counter-clockwise polygon `poly`.
fn clip_segment(
    p0: Vector2<f64>,
    p1: Vector2<f64>,
    poly: &[Vector2<f64>],
) -> Option<Vec<Vector2<f64>>> {
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    let d = p1 - p0;
    for i in 0..poly.len() {
        let (e0, e1) = (poly[i], poly[(i + 1) % poly.len()]);
        // Inside: cross(e1 - e0, p - e0) >= 0, linear in the segment parameter.
        let f0 = cross2(&e0, &e1, &p0);
        let fd = (e1.x - e0.x) * d.y - (e1.y - e0.y) * d.x;
        if fd == 0.0 {
            if f0 < 0.0 {
                return None;
            }
        } else if fd > 0.0 {
            lo = lo.max(-f0 / fd);
        } else {
            hi = hi.min(-f0 / fd);
        }
    }
    (lo <= hi).then(|| vec![p0 + d * lo, p0 + d * hi])
}

/// Sutherland-Hodgman: `subject` clipped by the counter-clockwise convex `clip`.
fn clip_polygon(mut subject: Vec<Vector2<f64>>, clip: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
    for i in 0..clip.len() {
        let (e0, e1) = (clip[i], clip[(i + 1) % clip.len()]);
        let input = std::mem::take(&mut subject);
        for j in 0..input.len() {
            let (p, q) = (input[j], input[(j + 1) % input.len()]);
            let (fp, fq) = (cross2(&e0, &e1, &p), cross2(&e0, &e1, &q));
            if fp >= 0.0 {
                subject.push(p);
            }
            if (fp >= 0.0) != (fq >= 0.0) {
                subject.push(p + (q - p) * (fp / (fp - fq)));
            }
        }
    }
    subject
}

/// Where two segments meet: their crossing, or the middle of their overlap when they are
/// parallel, or the nearest pair's midpoint when they miss by rounding.
fn segments_meet(s: &[Vector2<f64>], t: &[Vector2<f64>]) -> Option<Vector2<f64>> {
    let (p, r) = (s[0], s[1] - s[0]);
    let (q, w) = (t[0], t[1] - t[0]);
    let den = r.x * w.y - r.y * w.x;
    if den.abs() > 1e-12 * r.norm() * w.norm() {
        let qp = q - p;
        let a = ((qp.x * w.y - qp.y * w.x) / den).clamp(0.0, 1.0);
        let b = ((qp.x * r.y - qp.y * r.x) / den).clamp(0.0, 1.0);
        return Some((p + r * a + q + w * b) / 2.0);
    }
    // Parallel: overlap of the parameter intervals along r.
    let rr = r.norm_squared();
    if rr == 0.0 {
        return Some(p);
    }
    let (t0, t1) = ((q - p).dot(&r) / rr, (q + w - p).dot(&r) / rr);
    let (lo, hi) = (t0.min(t1).max(0.0), t0.max(t1).min(1.0));
    Some(p + r * ((lo + hi.max(lo)) / 2.0))
}
