//! The exact signed minimal translational distance between two convex meshes (dissertation
//! 2.4, 2.5, 4.3.2, Fig. 19): the Minkowski difference of the vertex sets, its convex hull
//! (the translational configuration space obstacle, Eq. 24), and the distance from the
//! origin to its boundary (Eq. 25), negative when the origin is inside.
//!
//! Cost: `O(nm log(nm))` expected for meshes of `n` and `m` vertices (2.5); this is the
//! reference the fast GJK/EPA path is checked against.

use super::error::GeometryError;
use super::hull::{quickhull, HullFailure};
use super::mesh::ConvexMesh;
use super::mesh::HULL_RELATIVE_EPS;
use crate::math::Pose;
use nalgebra::Vector3;

/// Which feature of the translational configuration space obstacle is closest to the
/// origin (Fig. 19's vertex, edge or polygon).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum MtdFeature {
    /// A vertex (vertex-vertex contact between the meshes).
    Vertex,
    /// An edge (vertex-edge contact).
    Edge,
    /// A face (vertex-face, edge-edge, edge-face or face-face contact).
    Face,
}

/// A signed minimal translational distance between meshes A and B (Sec. 2.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mtd {
    /// The signed MTD (m): the distance between the meshes when apart, zero when they
    /// touch, minus the penetration depth when they overlap.
    pub distance: f64,
    /// The shortest translation `t` of A (world frame) that makes A and B touch: towards B
    /// when apart, out of B when overlapping; `|t| = |distance|`. It is the point of the
    /// configuration space obstacle `B - A` nearest to the origin.
    pub translation: Vector3<f64>,
    /// The obstacle's feature that contains the nearest point, when known.
    pub feature: Option<MtdFeature>,
}

/// The translational configuration space obstacle `TSCO(A, B) = {y - x : x in A, y in B}`
/// (Eq. 24) of the meshes placed in the world: all pairwise vertex differences (2.5).
#[must_use]
pub fn minkowski_difference_points(
    a: &ConvexMesh,
    x_wa: &Pose,
    b: &ConvexMesh,
    x_wb: &Pose,
) -> Vec<Vector3<f64>> {
    let wa = a.world_vertices(x_wa);
    let wb = b.world_vertices(x_wb);
    let mut out = Vec::with_capacity(wa.len() * wb.len());
    for y in &wb {
        for x in &wa {
            out.push(y - x);
        }
    }
    out
}

/// Closest point of the triangle (a, b, c) to the origin, with the number of triangle
/// corners spanning the region it lies in (1 vertex, 2 edge, 3 interior).
pub(crate) fn closest_on_triangle(
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
) -> Vector3<f64> {
    // Voronoi-region walk (Ericson, Real-Time Collision Detection, 5.1.5) for p = 0.
    let ab = b - a;
    let ac = c - a;
    let ap = -a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return *a;
    }
    let bp = -b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return *b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return a + ab * v;
    }
    let cp = -c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return *c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return a + ac * w;
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return b + (c - b) * w;
    }
    let denom = va + vb + vc;
    if denom.abs() < f64::MIN_POSITIVE {
        // Degenerate (collinear) triangle: the best of its three edges.
        return [
            closest_on_segment(a, b),
            closest_on_segment(b, c),
            closest_on_segment(c, a),
        ]
        .into_iter()
        .min_by(|p, q| p.norm_squared().total_cmp(&q.norm_squared()))
        .unwrap_or(*a);
    }
    let v = vb / denom;
    let w = vc / denom;
    a + ab * v + ac * w
}

/// Closest point of the segment (a, b) to the origin.
pub(crate) fn closest_on_segment(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    let e = b - a;
    let l2 = e.norm_squared();
    if l2 == 0.0 {
        return *a;
    }
    let t = (-a.dot(&e) / l2).clamp(0.0, 1.0);
    a + e * t
}

/// Classifies the feature containing the nearest point `z` from the obstacle vertices
/// that lie on the supporting plane through `z` (within `tol`): one vertex, a collinear
/// set (edge) or more (face).
pub(crate) fn classify_support(
    points: &[Vector3<f64>],
    z: &Vector3<f64>,
    tol: f64,
) -> Option<MtdFeature> {
    let len = z.norm();
    if len <= tol {
        return None;
    }
    let u = z / len;
    let on: Vec<&Vector3<f64>> = points
        .iter()
        .filter(|p| (u.dot(p) - len).abs() <= tol)
        .collect();
    match on.len() {
        0 => None,
        1 => Some(MtdFeature::Vertex),
        _ => {
            let a = on[0];
            let far = on
                .iter()
                .max_by(|p, q| {
                    (**p - a)
                        .norm_squared()
                        .total_cmp(&(**q - a).norm_squared())
                })
                .copied()
                .unwrap_or(a);
            let e = far - a;
            let el = e.norm();
            if el <= tol {
                return Some(MtdFeature::Vertex);
            }
            let off_line = on
                .iter()
                .map(|p| (*p - a).cross(&e).norm() / el)
                .fold(0.0, f64::max);
            if off_line <= tol {
                Some(MtdFeature::Edge)
            } else {
                Some(MtdFeature::Face)
            }
        }
    }
}

/// The exact signed MTD between mesh A at `x_wa` and mesh B at `x_wb` (Fig. 19).
///
/// Builds the hull of all `n m` vertex differences (Quickhull, tolerance `1e-12` times the
/// coordinate scale), then: if the origin is inside, the depth is the distance to the
/// nearest facet plane (for an interior point the nearest boundary point is its
/// projection on the nearest facet plane); otherwise the distance is the minimum over all
/// hull triangles of the distance to the origin. Fig. 19 walks from the nearest vertex to
/// its edges and faces; we scan every facet instead, because the polygon nearest the
/// origin need not touch the nearest vertex (a large face seen from near its middle, with
/// a vertex of a neighbouring face closer than the face's own corners).
pub fn mtd_exact(
    a: &ConvexMesh,
    x_wa: &Pose,
    b: &ConvexMesh,
    x_wb: &Pose,
) -> Result<Mtd, GeometryError> {
    a.check_placement(x_wa)?;
    b.check_placement(x_wb)?;
    let pts = minkowski_difference_points(a, x_wa, b, x_wb);
    let scale = pts
        .iter()
        .map(|p| p.amax())
        .fold(0.0, f64::max)
        .max(a.size() + b.size());
    let eps = HULL_RELATIVE_EPS * scale;
    let hull = quickhull(&pts, eps, eps).map_err(|f| GeometryError::HullFailed {
        mesh: format!("{} - {}", b.name(), a.name()),
        reason: match f {
            HullFailure::Topology(s) => s,
            other => format!("{other:?}"),
        },
    })?;
    // Facet planes n . x = off with outward n; the origin's signed distance is -off.
    let mut deepest = f64::INFINITY; // min off
    let mut deepest_n = Vector3::zeros();
    for t in &hull.triangles {
        let (p0, p1, p2) = (pts[t[0]], pts[t[1]], pts[t[2]]);
        let n = (p1 - p0).cross(&(p2 - p0));
        let l = n.norm();
        if l == 0.0 {
            continue;
        }
        let n = n / l;
        // Average the three offsets: rounding is symmetric in the corners.
        let off = (n.dot(&p0) + n.dot(&p1) + n.dot(&p2)) / 3.0;
        if off < deepest {
            deepest = off;
            deepest_n = n;
        }
    }
    if deepest > 0.0 {
        // The origin is inside (every facet plane has it behind): overlap.
        let z = deepest_n * deepest;
        return Ok(Mtd {
            distance: -deepest,
            translation: z,
            feature: Some(MtdFeature::Face),
        });
    }
    let mut best = Vector3::zeros();
    let mut best_d2 = f64::INFINITY;
    for t in &hull.triangles {
        let z = closest_on_triangle(&pts[t[0]], &pts[t[1]], &pts[t[2]]);
        let d2 = z.norm_squared();
        if d2 < best_d2 {
            best_d2 = d2;
            best = z;
        }
    }
    let verts: Vec<Vector3<f64>> = {
        let mut v: Vec<usize> = hull.triangles.iter().flatten().copied().collect();
        v.sort_unstable();
        v.dedup();
        v.into_iter().map(|i| pts[i]).collect()
    };
    Ok(Mtd {
        distance: best_d2.sqrt(),
        translation: best,
        feature: classify_support(&verts, &best, 1e-9 * scale),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Translation3;

    fn cube(h: f64) -> ConvexMesh {
        ConvexMesh::cuboid("cube", &Vector3::repeat(h)).unwrap()
    }

    fn at(x: f64, y: f64, z: f64) -> Pose {
        Pose::from_parts(Translation3::new(x, y, z), Default::default())
    }

    #[test]
    fn cubes_apart_touching_and_overlapping() {
        let a = cube(0.5);
        let b = cube(0.25);
        // Face-face apart by 0.25 along x.
        let m = mtd_exact(&a, &at(0.0, 0.0, 0.0), &b, &at(1.0, 0.0, 0.0)).unwrap();
        assert_relative_eq!(m.distance, 0.25, epsilon = 1e-14);
        assert_relative_eq!(m.translation, Vector3::new(0.25, 0.0, 0.0), epsilon = 1e-14);
        assert_eq!(m.feature, Some(MtdFeature::Face));
        // Corner-corner apart: offset (1, 1, 1) leaves a gap of 0.25 on every axis.
        let m = mtd_exact(&a, &at(0.0, 0.0, 0.0), &b, &at(1.0, 1.0, 1.0)).unwrap();
        assert_relative_eq!(m.distance, 0.25 * 3f64.sqrt(), epsilon = 1e-14);
        assert_eq!(m.feature, Some(MtdFeature::Vertex));
        // Edge-edge: gap along x and y only.
        let m = mtd_exact(&a, &at(0.0, 0.0, 0.0), &b, &at(1.0, 1.0, 0.1)).unwrap();
        assert_relative_eq!(m.distance, 0.25 * 2f64.sqrt(), epsilon = 1e-14);
        assert_eq!(m.feature, Some(MtdFeature::Edge));
        // Touching.
        let m = mtd_exact(&a, &at(0.0, 0.0, 0.0), &b, &at(0.75, 0.1, 0.0)).unwrap();
        assert!(m.distance.abs() < 1e-14);
        // Overlap by 0.05 along x (the least overlapping axis).
        let m = mtd_exact(&a, &at(0.0, 0.0, 0.0), &b, &at(0.7, 0.2, -0.1)).unwrap();
        assert_relative_eq!(m.distance, -0.05, epsilon = 1e-14);
        assert_relative_eq!(
            m.translation,
            Vector3::new(-0.05, 0.0, 0.0),
            epsilon = 1e-14
        );
        // Concentric: depth = 0.75 along any axis.
        let m = mtd_exact(&a, &at(0.0, 0.0, 0.0), &b, &at(0.0, 0.0, 0.0)).unwrap();
        assert_relative_eq!(m.distance, -0.75, epsilon = 1e-14);
        // Sign convention: A translated by `translation` touches B.
        let x_wb = at(0.3, 0.9, -0.2);
        for x_wa in [at(0.0, 0.0, 0.0), at(0.1, 0.2, 0.3)] {
            let m = mtd_exact(&a, &x_wa, &b, &x_wb).unwrap();
            let moved = Translation3::from(m.translation) * x_wa;
            let again = mtd_exact(&a, &moved, &b, &x_wb).unwrap();
            assert!(again.distance.abs() < 1e-12, "{}", again.distance);
        }
    }

    #[test]
    fn vertex_over_the_middle_of_a_large_face() {
        // A wide flat slab B under a small cube A, A above the middle of B's top face,
        // with A rotated so that its lowest corner points down. The nearest obstacle point
        // is in the interior of a big face whose corners are far from the origin.
        let a = cube(0.05);
        let b = ConvexMesh::cuboid("slab", &Vector3::new(2.0, 2.0, 0.1)).unwrap();
        let rot = crate::math::pose_from_translation_axis_angle(
            &Vector3::new(0.0, 0.0, 0.5),
            &Vector3::new(0.6154797, -0.6154797, 0.0),
        );
        let m = mtd_exact(&a, &rot, &b, &Pose::identity()).unwrap();
        let lowest = a
            .world_vertices(&rot)
            .iter()
            .map(|p| p.z)
            .fold(f64::INFINITY, f64::min);
        assert_relative_eq!(m.distance, lowest - 0.1, epsilon = 1e-12);
        assert_eq!(m.feature, Some(MtdFeature::Face));
    }
}
