//! Convex polygonal meshes (dissertation 2.5, 4.3.2): built from a point set (its convex
//! hull) or from a polyhedron read from a file (validated to be convex), and placed in the
//! world by a [`Pose`].

use super::error::GeometryError;
use super::hull::{quickhull, HullFailure};
use crate::math::Pose;
use nalgebra::{Point3, Unit, Vector3};

/// Relative tolerance (times the mesh's size) below which two vertices coincide, a vertex
/// counts as on a face plane, or the point set counts as flat. Meshes from CAD files are
/// usually written with 6-9 significant digits; 1e-9 accepts them and still rejects any
/// visible dent.
pub const MESH_RELATIVE_TOLERANCE: f64 = 1e-9;

/// Relative tolerance (times the coordinate magnitude) of the hull construction itself:
/// points closer than this to a hull face plane count as on it.
pub(crate) const HULL_RELATIVE_EPS: f64 = 1e-12;

/// A convex polyhedron in its own frame: its vertices (all extreme points of the hull) and
/// its boundary as outward-oriented triangles.
///
/// Invariants (checked at construction): at least 4 vertices, non-zero volume, every
/// vertex is a vertex of the convex hull, every triangle's plane supports the mesh.
#[derive(Debug, Clone)]
pub struct ConvexMesh {
    name: String,
    vertices: Vec<Point3<f64>>,
    triangles: Vec<[usize; 3]>,
    /// Outward unit normal and offset (`n . x = offset` on the plane) per triangle.
    planes: Vec<(Unit<Vector3<f64>>, f64)>,
    size: f64,
}

fn check_points(name: &str, points: &[Point3<f64>]) -> Result<f64, GeometryError> {
    if let Some((index, q)) = points
        .iter()
        .enumerate()
        .find(|(_, q)| !q.coords.iter().all(|v| v.is_finite()))
    {
        return Err(GeometryError::NotFinite {
            mesh: name.to_string(),
            index,
            value: [q.x, q.y, q.z],
        });
    }
    if points.len() < 4 {
        return Err(GeometryError::TooFewPoints {
            mesh: name.to_string(),
            count: points.len(),
        });
    }
    let size = bbox_diagonal(points);
    // Duplicates: sort by x and compare within a sliding window.
    let tol = MESH_RELATIVE_TOLERANCE * size;
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| points[a].x.total_cmp(&points[b].x));
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if points[j].x - points[i].x > tol {
                break;
            }
            if (points[j] - points[i]).norm() <= tol {
                let (first, second) = (i.min(j), i.max(j));
                let q = points[first];
                return Err(GeometryError::DuplicatePoints {
                    mesh: name.to_string(),
                    first,
                    second,
                    value: [q.x, q.y, q.z],
                });
            }
        }
    }
    Ok(size)
}

fn bbox_diagonal(points: &[Point3<f64>]) -> f64 {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for q in points {
        lo = lo.inf(&q.coords);
        hi = hi.sup(&q.coords);
    }
    (hi - lo).norm()
}

fn hull_error(name: &str, f: HullFailure, count: usize) -> GeometryError {
    let mesh = name.to_string();
    match f {
        HullFailure::TooFew => GeometryError::TooFewPoints { mesh, count },
        HullFailure::Collinear => GeometryError::Degenerate {
            mesh,
            shape: "collinear",
        },
        HullFailure::Coplanar => GeometryError::Degenerate {
            mesh,
            shape: "coplanar",
        },
        HullFailure::Topology(reason) => GeometryError::HullFailed { mesh, reason },
    }
}

impl ConvexMesh {
    /// The convex hull of a point set. Points inside the hull (or on its faces and edges)
    /// are dropped; NaN, fewer than 4 points, coincident points and flat (collinear or
    /// coplanar) sets are errors naming `name`.
    pub fn from_points(
        name: impl Into<String>,
        points: &[Point3<f64>],
    ) -> Result<ConvexMesh, GeometryError> {
        let name = name.into();
        let size = check_points(&name, points)?;
        let coords: Vec<Vector3<f64>> = points.iter().map(|q| q.coords).collect();
        let scale = coords
            .iter()
            .map(|c| c.amax())
            .fold(0.0, f64::max)
            .max(size);
        let hull = quickhull(
            &coords,
            HULL_RELATIVE_EPS * scale,
            MESH_RELATIVE_TOLERANCE * size,
        )
        .map_err(|f| hull_error(&name, f, points.len()))?;
        Ok(Self::from_hull(name, points, &hull.triangles, size))
    }

    /// Builds the mesh from hull triangles over `points` (re-indexed to the used points).
    fn from_hull(
        name: String,
        points: &[Point3<f64>],
        tris: &[[usize; 3]],
        size: f64,
    ) -> ConvexMesh {
        let mut map = vec![usize::MAX; points.len()];
        let mut vertices = Vec::new();
        let mut triangles = Vec::with_capacity(tris.len());
        for t in tris {
            let mut r = [0; 3];
            for k in 0..3 {
                if map[t[k]] == usize::MAX {
                    map[t[k]] = vertices.len();
                    vertices.push(points[t[k]]);
                }
                r[k] = map[t[k]];
            }
            triangles.push(r);
        }
        let planes = triangles
            .iter()
            .map(|t| {
                let (a, b, c) = (vertices[t[0]], vertices[t[1]], vertices[t[2]]);
                let n = Unit::new_normalize((b - a).cross(&(c - a)));
                (n, n.dot(&a.coords))
            })
            .collect();
        ConvexMesh {
            name,
            vertices,
            triangles,
            planes,
            size,
        }
    }

    /// A convex polyhedron given by vertices and polygonal faces (as read from a mesh
    /// file). Besides the checks of [`ConvexMesh::from_points`] it verifies convexity:
    /// every vertex must be on the boundary of the convex hull (not inside it), and every
    /// face's plane must support the mesh (all vertices on one side of it). The faces'
    /// winding does not matter; the mesh keeps the hull's outward triangles.
    pub fn from_polyhedron(
        name: impl Into<String>,
        vertices: &[Point3<f64>],
        faces: &[Vec<usize>],
    ) -> Result<ConvexMesh, GeometryError> {
        let name = name.into();
        check_faces(&name, vertices, faces)?;
        let mesh = Self::from_points(name.clone(), vertices)?;
        let tol = MESH_RELATIVE_TOLERANCE * mesh.size;
        check_vertices_on_hull(&mesh, vertices, tol)?;
        check_face_planes(&mesh, vertices, faces, tol)?;
        Ok(mesh)
    }

    /// An axis-aligned box centred on the origin with the given half extents (m).
    pub fn cuboid(
        name: impl Into<String>,
        half_extents: &Vector3<f64>,
    ) -> Result<ConvexMesh, GeometryError> {
        let h = half_extents;
        let pts: Vec<Point3<f64>> = (0..8)
            .map(|i| {
                Point3::new(
                    if i & 1 == 0 { -h.x } else { h.x },
                    if i & 2 == 0 { -h.y } else { h.y },
                    if i & 4 == 0 { -h.z } else { h.z },
                )
            })
            .collect();
        Self::from_points(name, &pts)
    }

    /// The mesh's name (the file name when read from a file).
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The vertices, in the mesh's own frame.
    #[must_use]
    pub fn vertices(&self) -> &[Point3<f64>] {
        &self.vertices
    }

    /// The boundary triangles (indices into [`ConvexMesh::vertices`]), counter-clockwise
    /// seen from outside. Coplanar faces are split into several triangles.
    #[must_use]
    pub fn triangles(&self) -> &[[usize; 3]] {
        &self.triangles
    }

    /// Outward unit normal and offset (`n . x = offset`) of each triangle's plane.
    #[must_use]
    pub fn planes(&self) -> &[(Unit<Vector3<f64>>, f64)] {
        &self.planes
    }

    /// Diagonal of the bounding box (m), the scale of the mesh's tolerances.
    #[must_use]
    pub fn size(&self) -> f64 {
        self.size
    }

    /// The vertex farthest along `dir` (the support point, in the mesh frame).
    #[must_use]
    pub fn support_point(&self, dir: &Vector3<f64>) -> Point3<f64> {
        let mut best = self.vertices[0];
        let mut bd = dir.dot(&best.coords);
        for v in &self.vertices[1..] {
            let d = dir.dot(&v.coords);
            if d > bd {
                bd = d;
                best = *v;
            }
        }
        best
    }

    /// Signed distance of `p` (mesh frame) to the boundary when `p` is inside (negative),
    /// or the largest face-plane distance when outside (a lower bound of the Euclidean
    /// distance, exact when the closest feature is a face).
    #[must_use]
    pub fn plane_distance(&self, p: &Point3<f64>) -> f64 {
        self.planes
            .iter()
            .map(|(n, off)| n.dot(&p.coords) - off)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The vertices placed in the world by `x_wm` (the mesh frame's pose).
    #[must_use]
    pub fn world_vertices(&self, x_wm: &Pose) -> Vec<Point3<f64>> {
        self.vertices.iter().map(|v| x_wm * v).collect()
    }

    /// The mesh placed by `x_wm`: a new mesh whose own frame is the world frame.
    #[must_use]
    pub fn placed(&self, x_wm: &Pose) -> ConvexMesh {
        ConvexMesh {
            name: self.name.clone(),
            vertices: self.world_vertices(x_wm),
            triangles: self.triangles.clone(),
            planes: self
                .planes
                .iter()
                .map(|(n, off)| {
                    let nw = x_wm.rotation * *n;
                    (nw, off + nw.dot(&x_wm.translation.vector))
                })
                .collect(),
            size: self.size,
        }
    }
}

/// At least one face, each with at least three corners, every index in range.
fn check_faces(
    name: &str,
    vertices: &[Point3<f64>],
    faces: &[Vec<usize>],
) -> Result<(), GeometryError> {
    if faces.is_empty() {
        return Err(GeometryError::Empty {
            mesh: name.to_string(),
            missing: "faces",
        });
    }
    for (fi, f) in faces.iter().enumerate() {
        if f.len() < 3 {
            return Err(GeometryError::BadFace {
                mesh: name.to_string(),
                face: fi,
                reason: format!("{} corners (needs at least 3)", f.len()),
            });
        }
        if let Some(&bad) = f.iter().find(|&&i| i >= vertices.len()) {
            return Err(GeometryError::BadFace {
                mesh: name.to_string(),
                face: fi,
                reason: format!(
                    "vertex index {} out of range (there are {} vertices)",
                    bad + 1,
                    vertices.len()
                ),
            });
        }
    }
    Ok(())
}

/// Every vertex on the hull boundary: some hull plane of `mesh` passes through it (within
/// `tol`).
fn check_vertices_on_hull(
    mesh: &ConvexMesh,
    vertices: &[Point3<f64>],
    tol: f64,
) -> Result<(), GeometryError> {
    for (i, v) in vertices.iter().enumerate() {
        let outermost = mesh
            .planes
            .iter()
            .map(|(n, off)| n.dot(&v.coords) - off)
            .fold(f64::NEG_INFINITY, f64::max);
        if outermost < -tol {
            return Err(GeometryError::NotConvex {
                mesh: mesh.name.clone(),
                reason: format!(
                    "vertex {} lies {:.3e} inside the convex hull of the vertices",
                    i + 1,
                    -outermost
                ),
            });
        }
    }
    Ok(())
}

/// Every face plane supports the mesh (Newell normal, either orientation): no vertices
/// farther than `tol` on both sides.
fn check_face_planes(
    mesh: &ConvexMesh,
    vertices: &[Point3<f64>],
    faces: &[Vec<usize>],
    tol: f64,
) -> Result<(), GeometryError> {
    for (fi, f) in faces.iter().enumerate() {
        let mut n = Vector3::zeros();
        let mut c = Vector3::zeros();
        for k in 0..f.len() {
            let a = vertices[f[k]].coords;
            let b = vertices[f[(k + 1) % f.len()]].coords;
            n += a.cross(&b);
            c += a;
        }
        c /= f.len() as f64;
        let len = n.norm();
        if len <= 1e-12 * mesh.size * mesh.size {
            return Err(GeometryError::BadFace {
                mesh: mesh.name.clone(),
                face: fi,
                reason: "degenerate face (zero area)".to_string(),
            });
        }
        let n = n / len;
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        let (mut ilo, mut ihi) = (0, 0);
        for (i, v) in vertices.iter().enumerate() {
            let d = n.dot(&(v.coords - c));
            if d < lo {
                lo = d;
                ilo = i;
            }
            if d > hi {
                hi = d;
                ihi = i;
            }
        }
        if lo < -tol && hi > tol {
            return Err(GeometryError::NotConvex {
                mesh: mesh.name.clone(),
                reason: format!(
                    "the plane of face {} has vertices on both sides \
                     (vertex {} at {:.3e}, vertex {} at {:.3e})",
                    fi + 1,
                    ilo + 1,
                    lo,
                    ihi + 1,
                    hi
                ),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn cube_pts() -> Vec<Point3<f64>> {
        ConvexMesh::cuboid("c", &Vector3::repeat(0.5))
            .unwrap()
            .vertices()
            .to_vec()
    }

    #[test]
    fn cube_hull_has_8_vertices_12_triangles_and_outward_planes() {
        let m = ConvexMesh::cuboid("cube", &Vector3::new(0.1, 0.2, 0.3)).unwrap();
        assert_eq!(m.vertices().len(), 8);
        assert_eq!(m.triangles().len(), 12);
        for (n, off) in m.planes() {
            // Each face plane of the box is at its half extent along an axis.
            let k = n.iamax();
            assert_relative_eq!(n[k].abs(), 1.0, epsilon = 1e-15);
            assert_relative_eq!(*off, [0.1, 0.2, 0.3][k], epsilon = 1e-15);
        }
        assert!(m.plane_distance(&Point3::origin()) < 0.0);
        assert_relative_eq!(
            m.plane_distance(&Point3::new(0.0, 0.0, 0.25)),
            -0.05,
            epsilon = 1e-15
        );
        assert_eq!(
            m.support_point(&Vector3::new(1.0, 1.0, 1.0)),
            Point3::new(0.1, 0.2, 0.3)
        );
    }

    #[test]
    fn interior_points_are_dropped_from_a_point_set() {
        let mut p = cube_pts();
        p.push(Point3::new(0.1, 0.0, 0.2));
        p.push(Point3::new(0.5, 0.0, 0.1)); // on a face
        let m = ConvexMesh::from_points("p", &p).unwrap();
        assert_eq!(m.vertices().len(), 8);
    }

    #[test]
    fn bad_point_sets_are_named_errors() {
        let e = ConvexMesh::from_points("tiny", &cube_pts()[..3]).unwrap_err();
        assert!(matches!(e, GeometryError::TooFewPoints { count: 3, .. }));
        assert!(e.to_string().contains("tiny"), "{e}");
        let mut p = cube_pts();
        p[5].y = f64::NAN;
        assert!(matches!(
            ConvexMesh::from_points("n", &p).unwrap_err(),
            GeometryError::NotFinite { index: 5, .. }
        ));
        let mut p = cube_pts();
        p.push(p[2]);
        assert!(matches!(
            ConvexMesh::from_points("d", &p).unwrap_err(),
            GeometryError::DuplicatePoints {
                first: 2,
                second: 8,
                ..
            }
        ));
        let flat: Vec<_> = (0..9)
            .map(|i| Point3::new((i % 3) as f64, (i / 3) as f64, 1.0))
            .collect();
        assert!(matches!(
            ConvexMesh::from_points("f", &flat).unwrap_err(),
            GeometryError::Degenerate {
                shape: "coplanar",
                ..
            }
        ));
        let line: Vec<_> = (0..5).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
        assert!(matches!(
            ConvexMesh::from_points("l", &line).unwrap_err(),
            GeometryError::Degenerate {
                shape: "collinear",
                ..
            }
        ));
    }

    fn cube_faces() -> (Vec<Point3<f64>>, Vec<Vec<usize>>) {
        // Corner i has bits (x, y, z).
        let v: Vec<Point3<f64>> = (0..8)
            .map(|i| Point3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
            .collect();
        let f = vec![
            vec![0, 2, 3, 1],
            vec![4, 5, 7, 6],
            vec![0, 1, 5, 4],
            vec![2, 6, 7, 3],
            vec![0, 4, 6, 2],
            vec![1, 3, 7, 5],
        ];
        (v, f)
    }

    #[test]
    fn polyhedron_convexity_checks() {
        let (v, f) = cube_faces();
        let m = ConvexMesh::from_polyhedron("cube.obj", &v, &f).unwrap();
        assert_eq!(m.vertices().len(), 8);
        // A dent: push the top face's corner 7 inwards.
        let mut dented = v.clone();
        dented[7] = Point3::new(0.9, 0.9, 0.9);
        let e = ConvexMesh::from_polyhedron("dent.obj", &dented, &f).unwrap_err();
        assert!(matches!(e, GeometryError::NotConvex { .. }), "{e}");
        assert!(e.to_string().contains("dent.obj"), "{e}");
        // A face whose plane cuts the solid (a vertex above a face of an otherwise convex
        // set): the hull of a cube plus an apex over the top face, with the cube's top
        // face still listed.
        let mut roof = v.clone();
        roof.push(Point3::new(0.5, 0.5, 1.5));
        let e = ConvexMesh::from_polyhedron("roof.obj", &roof, &f).unwrap_err();
        assert!(matches!(e, GeometryError::NotConvex { .. }), "{e}");
        // Index out of range and too-short face.
        let mut bad = f.clone();
        bad[0] = vec![0, 1, 99];
        assert!(matches!(
            ConvexMesh::from_polyhedron("b", &v, &bad).unwrap_err(),
            GeometryError::BadFace { face: 0, .. }
        ));
        bad[0] = vec![0, 1];
        assert!(ConvexMesh::from_polyhedron("b", &v, &bad).is_err());
        assert!(matches!(
            ConvexMesh::from_polyhedron("e", &v, &[]).unwrap_err(),
            GeometryError::Empty { .. }
        ));
    }

    #[test]
    fn placed_mesh_planes_follow_the_pose() {
        let m = ConvexMesh::cuboid("c", &Vector3::new(0.1, 0.2, 0.3)).unwrap();
        let x = crate::math::pose_from_translation_axis_angle(
            &Vector3::new(1.0, -2.0, 0.5),
            &Vector3::new(0.3, 0.2, -0.7),
        );
        let w = m.placed(&x);
        let p_m = Point3::new(0.05, -0.1, 0.2);
        assert_relative_eq!(
            w.plane_distance(&(x * p_m)),
            m.plane_distance(&p_m),
            epsilon = 1e-14
        );
    }
}
