//! Convex polygonal meshes (dissertation 2.5, 4.3.2): built from a point set (its convex
//! hull) or from a polyhedron read from a file (validated to be convex), and placed in the
//! world by a [`Pose`].

use super::error::GeometryError;
use super::hull::{quickhull, HullFailure};
use crate::math::Pose;
use nalgebra::{Point3, Unit, Vector3};
use std::collections::HashMap;

/// Relative tolerance (times the mesh's size) below which two vertices coincide, a vertex
/// counts as on a face plane, or the point set counts as flat. Meshes from CAD files are
/// usually written with 6-9 significant digits; 1e-9 accepts them and still rejects any
/// visible dent.
pub const MESH_RELATIVE_TOLERANCE: f64 = 1e-9;

/// Largest vertex coordinate of a mesh (m). Distances between meshes are computed from
/// squared lengths and products of coordinates; beyond about 1e154 those overflow to
/// infinity (an MTD at 1e155 m once came out as 0, touching). 1e100 m leaves room for the
/// placements on top and is far beyond any physical part.
pub const MAX_MESH_COORDINATE: f64 = 1e100;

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
    if !size.is_finite() {
        // The coordinates are finite but their spread overflows (beyond 1e308 m).
        return Err(GeometryError::OutOfRange {
            mesh: name.to_string(),
            what: "the bounding box diagonal",
            value: size,
            max: MAX_MESH_COORDINATE,
        });
    }
    if let Some(q) = points
        .iter()
        .find(|q| q.coords.amax() > MAX_MESH_COORDINATE)
    {
        return Err(GeometryError::OutOfRange {
            mesh: name.to_string(),
            what: "a vertex coordinate",
            value: q.coords.amax(),
            max: MAX_MESH_COORDINATE,
        });
    }
    duplicates(name, points, MESH_RELATIVE_TOLERANCE * size)?;
    Ok(size)
}

/// Two points within `tol` of each other: a hash grid of cell size `tol` (or the whole
/// spread when `tol` is 0), each point compared with the points in its own and the 26
/// neighbouring cells, O(V) expected. (Sorting by x alone, as before, was O(V^2) for a
/// mesh with many vertices in one plane x = const, such as the rings of a cylinder.)
fn duplicates(name: &str, points: &[Point3<f64>], tol: f64) -> Result<(), GeometryError> {
    let cell = if tol > 0.0 { tol } else { f64::MIN_POSITIVE };
    let key = |q: &Point3<f64>| -> [i64; 3] {
        // `as` saturates: far cells merge at the extremes, which only costs comparisons.
        [
            (q.x / cell).floor() as i64,
            (q.y / cell).floor() as i64,
            (q.z / cell).floor() as i64,
        ]
    };
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::with_capacity(points.len());
    for (j, q) in points.iter().enumerate() {
        let k = key(q);
        for dx in -1i64..=1 {
            for dy in -1i64..=1 {
                for dz in -1i64..=1 {
                    let nk = [
                        k[0].saturating_add(dx),
                        k[1].saturating_add(dy),
                        k[2].saturating_add(dz),
                    ];
                    let Some(bucket) = grid.get(&nk) else {
                        continue;
                    };
                    if let Some(&i) = bucket.iter().find(|&&i| (points[i] - q).norm() <= tol) {
                        let p = points[i];
                        return Err(GeometryError::DuplicatePoints {
                            mesh: name.to_string(),
                            first: i,
                            second: j,
                            value: [p.x, p.y, p.z],
                        });
                    }
                }
            }
        }
        grid.entry(k).or_default().push(j);
    }
    Ok(())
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
    /// A placement whose coordinates can be squared without overflow: the translation finite
    /// and within [`MAX_MESH_COORDINATE`] (the mesh's own vertices are within it by
    /// construction), so that no product in the MTD exceeds about 1e201. Beyond about 1e154 m
    /// squared lengths overflow to infinity and an MTD at 1e155 m came out as 0 (touching).
    pub(crate) fn check_placement(&self, x: &Pose) -> Result<(), GeometryError> {
        let t = x.translation.vector;
        let worst = t.amax();
        if worst.is_nan()
            || worst > MAX_MESH_COORDINATE
            || !x.rotation.coords.iter().all(|c| c.is_finite())
        {
            return Err(GeometryError::OutOfRange {
                mesh: self.name().to_string(),
                what: "the placement's translation",
                value: worst,
                max: MAX_MESH_COORDINATE,
            });
        }
        Ok(())
    }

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
    /// file). Besides the checks of [`ConvexMesh::from_points`] it verifies that the faces
    /// form a closed surface (every edge shared by exactly two faces, every vertex on a
    /// face) and that it is convex: every face is planar and its plane supports the convex
    /// hull of the vertices (no vertex beyond it). A vertex on a supporting face plane is on
    /// the hull's boundary, so no vertex lies inside. The faces' winding does not matter;
    /// the mesh keeps the hull's outward triangles.
    ///
    /// Cost: the hull, then per face a walk on the hull's vertex graph from one of the
    /// face's corners, which for a convex mesh stops at once: O(V log V) in all, where
    /// comparing every vertex with every face plane took minutes for 179k vertices.
    pub fn from_polyhedron(
        name: impl Into<String>,
        vertices: &[Point3<f64>],
        faces: &[Vec<usize>],
    ) -> Result<ConvexMesh, GeometryError> {
        let name = name.into();
        check_faces(&name, vertices, faces)?;
        // Points first: a repeated vertex (a file that gives each face its own copies) is
        // named as such rather than as the open edges it causes.
        let mesh = Self::from_points(name.clone(), vertices)?;
        check_closed(&name, vertices.len(), faces)?;
        let tol = MESH_RELATIVE_TOLERANCE * mesh.size;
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

/// The faces form a closed surface: every edge (unordered pair of consecutive corners)
/// belongs to exactly two faces, and every vertex to at least one. An open surface (a
/// missing face) would otherwise be accepted, its hull closing the hole silently.
fn check_closed(name: &str, n_vertices: usize, faces: &[Vec<usize>]) -> Result<(), GeometryError> {
    let mut edges: HashMap<(usize, usize), (u32, usize)> = HashMap::new();
    let mut used = vec![false; n_vertices];
    for (fi, f) in faces.iter().enumerate() {
        for k in 0..f.len() {
            let (a, b) = (f[k], f[(k + 1) % f.len()]);
            used[a] = true;
            if a == b {
                return Err(GeometryError::BadFace {
                    mesh: name.to_string(),
                    face: fi,
                    reason: format!("vertex {} repeats on consecutive corners", a + 1),
                });
            }
            let e = edges.entry((a.min(b), a.max(b))).or_insert((0, fi));
            e.0 += 1;
        }
    }
    if let Some(v) = used.iter().position(|u| !u) {
        return Err(GeometryError::NotClosed {
            mesh: name.to_string(),
            reason: format!("vertex {} belongs to no face", v + 1),
        });
    }
    // Report the first bad edge in file order, so that the message is reproducible.
    if let Some(((a, b), (count, face))) = edges
        .iter()
        .filter(|(_, (c, _))| *c != 2)
        .min_by_key(|(e, (_, f))| (*f, **e))
    {
        return Err(GeometryError::NotClosed {
            mesh: name.to_string(),
            reason: format!(
                "the edge between vertices {} and {} (face {}) belongs to {count} face(s), \
                 a closed surface needs 2",
                a + 1,
                b + 1,
                face + 1
            ),
        });
    }
    Ok(())
}

/// Every face is planar and its plane (Newell normal, turned away from the interior)
/// supports the hull: the hull's highest vertex along the normal is no more than `tol`
/// above the plane. The highest vertex is found by walking uphill on the hull's vertex
/// graph from a corner of the face: on a convex polytope a vertex with no higher
/// neighbour is the highest of all, and for a supporting face the walk ends where it
/// starts.
fn check_face_planes(
    mesh: &ConvexMesh,
    vertices: &[Point3<f64>],
    faces: &[Vec<usize>],
    tol: f64,
) -> Result<(), GeometryError> {
    let hv = &mesh.vertices;
    // Hull vertex of each input vertex (the hull keeps copies of the extreme points).
    let index: HashMap<[u64; 3], usize> = hv
        .iter()
        .enumerate()
        .map(|(i, p)| ([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()], i))
        .collect();
    let hull_of = |i: usize| {
        let p = vertices[i];
        index
            .get(&[p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
            .copied()
    };
    let mut neighbours: Vec<Vec<usize>> = vec![Vec::new(); hv.len()];
    for t in &mesh.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if !neighbours[a].contains(&b) {
                neighbours[a].push(b);
                neighbours[b].push(a);
            }
        }
    }
    let interior = hv.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / hv.len() as f64;
    let size = mesh.size;
    let mut last_top = 0;
    for (fi, f) in faces.iter().enumerate() {
        let mut n = Vector3::zeros();
        let mut c = Vector3::zeros();
        for k in 0..f.len() {
            // Relative to the first corner: no cancellation for meshes far from the origin.
            let a = vertices[f[k]] - vertices[f[0]];
            let b = vertices[f[(k + 1) % f.len()]] - vertices[f[0]];
            n += a.cross(&b);
            c += vertices[f[k]].coords;
        }
        c /= f.len() as f64;
        // Normalise before comparing areas: squaring `size` overflows for huge meshes.
        let len = n.norm();
        if !len.is_finite() || len / size <= 1e-12 * size {
            return Err(GeometryError::BadFace {
                mesh: mesh.name.clone(),
                face: fi,
                reason: "degenerate face (zero area)".to_string(),
            });
        }
        let mut n = n / len;
        if n.dot(&(c - interior)) < 0.0 {
            n = -n;
        }
        let off = n.dot(&c);
        if let Some((k, d)) = f
            .iter()
            .map(|&i| n.dot(&vertices[i].coords) - off)
            .enumerate()
            .find(|(_, d)| d.abs() > tol)
        {
            return Err(GeometryError::NotConvex {
                mesh: mesh.name.clone(),
                reason: format!(
                    "face {} is not planar (its corner vertex {} is {:.3e} off its plane)",
                    fi + 1,
                    f[k] + 1,
                    d
                ),
            });
        }
        let mut top = f.iter().find_map(|&i| hull_of(i)).unwrap_or(last_top);
        let mut height = n.dot(&hv[top].coords);
        loop {
            let up = neighbours[top]
                .iter()
                .map(|&j| (j, n.dot(&hv[j].coords)))
                .filter(|&(_, h)| h > height)
                .max_by(|a, b| a.1.total_cmp(&b.1));
            match up {
                Some((j, h)) => {
                    top = j;
                    height = h;
                }
                None => break,
            }
        }
        last_top = top;
        if height - off > tol {
            let p = hv[top];
            return Err(GeometryError::NotConvex {
                mesh: mesh.name.clone(),
                reason: format!(
                    "the plane of face {} does not support the mesh: vertex {} ({:?}) is {:.3e} \
                     beyond it",
                    fi + 1,
                    vertices.iter().position(|v| *v == p).map_or(0, |i| i + 1),
                    [p.x, p.y, p.z],
                    height - off
                ),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
