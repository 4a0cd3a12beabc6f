//! 3D convex hull by Quickhull (Barber, Dobkin and Huhdanpaa 1996; the algorithm the
//! dissertation names in 2.5), with conflict lists and a distance tolerance.
//!
//! Points within `eps` of a face plane count as on it and are dropped, so the hull is
//! exact up to `eps` in the sense that every input point lies at most `eps` outside every
//! face plane. Our own implementation, independent of parry, so that the exact MTD (built
//! on it) is an independent check of parry's GJK/EPA.

use nalgebra::Vector3;
use std::collections::HashMap;

/// Why a hull could not be built.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum HullFailure {
    /// Fewer than 4 points.
    TooFew,
    /// All points within the tolerance of a line.
    Collinear,
    /// All points within the tolerance of a plane.
    Coplanar,
    /// The horizon was not a simple loop (only for numerically hopeless input).
    Topology(String),
}

/// A convex hull: triangles with outward (counter-clockwise) orientation, indexing the
/// input points.
#[derive(Debug, Clone)]
pub(crate) struct Hull {
    pub triangles: Vec<[usize; 3]>,
}

#[cfg(test)]
impl Hull {
    /// Sorted distinct input indices used by the triangles.
    pub fn vertex_indices(&self) -> Vec<usize> {
        let mut v: Vec<usize> = self.triangles.iter().flatten().copied().collect();
        v.sort_unstable();
        v.dedup();
        v
    }
}

struct HFace {
    v: [usize; 3],
    n: Vector3<f64>,
    off: f64,
    /// Neighbour across edge k = (v[k], v[k+1]).
    nbr: [usize; 3],
    outside: Vec<usize>,
    alive: bool,
}

fn make_face(p: &[Vector3<f64>], v: [usize; 3]) -> HFace {
    let a = p[v[0]];
    let n = (p[v[1]] - a).cross(&(p[v[2]] - a));
    let len = n.norm();
    let n = if len > 0.0 { n / len } else { n };
    HFace {
        v,
        n,
        off: n.dot(&a),
        nbr: [usize::MAX; 3],
        outside: Vec::new(),
        alive: true,
    }
}

fn dist(f: &HFace, q: &Vector3<f64>) -> f64 {
    f.n.dot(q) - f.off
}

/// Convex hull of `p`. `eps` is the coplanarity tolerance of the construction; `flat_tol`
/// (>= eps) is the thickness below which the input counts as collinear/coplanar.
pub(crate) fn quickhull(p: &[Vector3<f64>], eps: f64, flat_tol: f64) -> Result<Hull, HullFailure> {
    if p.len() < 4 {
        return Err(HullFailure::TooFew);
    }
    let [i0, i1, i2, i3] = initial_simplex(p, flat_tol)?;
    let mut faces: Vec<HFace> = vec![
        make_face(p, [i0, i1, i2]),
        make_face(p, [i0, i3, i1]),
        make_face(p, [i1, i3, i2]),
        make_face(p, [i2, i3, i0]),
    ];
    link_all(&mut faces)?;

    // Conflict lists.
    for (i, q) in p.iter().enumerate() {
        if i == i0 || i == i1 || i == i2 || i == i3 {
            continue;
        }
        assign(&mut faces, &[0, 1, 2, 3], i, q, eps);
    }

    let mut stack: Vec<usize> = (0..4).collect();
    let mut visible: Vec<usize> = Vec::new();
    let mut horizon: Vec<(usize, usize, usize)> = Vec::new(); // (a, b, face beyond)
    while let Some(fi) = stack.pop() {
        if !faces[fi].alive || faces[fi].outside.is_empty() {
            continue;
        }
        let eye = farthest_conflict(&faces[fi], p);
        visible_region(&faces, fi, &p[eye], eps, &mut visible, &mut horizon);
        let first = faces.len();
        add_cone(&mut faces, p, &horizon, eye)?;
        // Retire the visible faces and hand their conflict points to the new ones.
        let new_ids: Vec<usize> = (first..faces.len()).collect();
        for &f in &visible {
            faces[f].alive = false;
            let pts = std::mem::take(&mut faces[f].outside);
            for i in pts {
                if i != eye {
                    assign(&mut faces, &new_ids, i, &p[i], eps);
                }
            }
        }
        stack.extend(new_ids);
    }
    Ok(Hull {
        triangles: faces.iter().filter(|f| f.alive).map(|f| f.v).collect(),
    })
}

/// The initial simplex, oriented so that its first face looks away from the fourth point:
/// the farthest pair among the axis extremes, then the point farthest from their line,
/// then the one farthest from their plane.
fn initial_simplex(p: &[Vector3<f64>], flat_tol: f64) -> Result<[usize; 4], HullFailure> {
    let mut ext = [0usize; 6];
    for (i, q) in p.iter().enumerate() {
        for k in 0..3 {
            if q[k] < p[ext[2 * k]][k] {
                ext[2 * k] = i;
            }
            if q[k] > p[ext[2 * k + 1]][k] {
                ext[2 * k + 1] = i;
            }
        }
    }
    let (mut i0, mut i1, mut best) = (0, 0, -1.0);
    for a in 0..6 {
        for b in a + 1..6 {
            let d = (p[ext[a]] - p[ext[b]]).norm_squared();
            if d > best {
                best = d;
                i0 = ext[a];
                i1 = ext[b];
            }
        }
    }
    if best.sqrt() <= flat_tol {
        return Err(HullFailure::Collinear);
    }
    let dir = (p[i1] - p[i0]).normalize();
    let (mut i2, mut best) = (0, -1.0);
    for (i, q) in p.iter().enumerate() {
        let w = q - p[i0];
        let d = (w - dir * dir.dot(&w)).norm_squared();
        if d > best {
            best = d;
            i2 = i;
        }
    }
    if best.sqrt() <= flat_tol {
        return Err(HullFailure::Collinear);
    }
    let n = (p[i1] - p[i0]).cross(&(p[i2] - p[i0])).normalize();
    let (mut i3, mut best) = (0, -1.0);
    for (i, q) in p.iter().enumerate() {
        let d = n.dot(&(q - p[i0])).abs();
        if d > best {
            best = d;
            i3 = i;
        }
    }
    if best <= flat_tol {
        return Err(HullFailure::Coplanar);
    }
    if n.dot(&(p[i3] - p[i0])) > 0.0 {
        Ok([i0, i2, i1, i3])
    } else {
        Ok([i0, i1, i2, i3])
    }
}

/// The conflict point of `f` farthest above it (the first of equals).
fn farthest_conflict(f: &HFace, p: &[Vector3<f64>]) -> usize {
    let (mut eye, mut best) = (usize::MAX, f64::NEG_INFINITY);
    for &i in &f.outside {
        let d = dist(f, &p[i]);
        if d > best {
            best = d;
            eye = i;
        }
    }
    eye
}

/// The faces visible from `e` (more than `eps` below it), by search from `fi`, and the
/// horizon edges `(a, b, face beyond)` in visit order.
fn visible_region(
    faces: &[HFace],
    fi: usize,
    e: &Vector3<f64>,
    eps: f64,
    visible: &mut Vec<usize>,
    horizon: &mut Vec<(usize, usize, usize)>,
) {
    visible.clear();
    horizon.clear();
    let mut mark: HashMap<usize, bool> = HashMap::new();
    mark.insert(fi, true);
    visible.push(fi);
    let mut k = 0;
    while k < visible.len() {
        let f = visible[k];
        k += 1;
        for j in 0..3 {
            let g = faces[f].nbr[j];
            let vis = match mark.get(&g) {
                Some(&v) => v,
                None => {
                    let v = dist(&faces[g], e) > eps;
                    mark.insert(g, v);
                    if v {
                        visible.push(g);
                    }
                    v
                }
            };
            if !vis {
                horizon.push((faces[f].v[j], faces[f].v[(j + 1) % 3], g));
            }
        }
    }
}

/// New faces `(a, b, eye)` over the horizon, appended to `faces` and linked to the faces
/// beyond the horizon and to each other.
fn add_cone(
    faces: &mut Vec<HFace>,
    p: &[Vector3<f64>],
    horizon: &[(usize, usize, usize)],
    eye: usize,
) -> Result<(), HullFailure> {
    let first = faces.len();
    let mut by_start: HashMap<usize, usize> = HashMap::with_capacity(horizon.len());
    let mut by_end: HashMap<usize, usize> = HashMap::with_capacity(horizon.len());
    for &(a, b, g) in horizon {
        let ni = faces.len();
        let mut f = make_face(p, [a, b, eye]);
        f.nbr[0] = g;
        // The face beyond points back at us across edge (b, a).
        let gj = (0..3)
            .find(|&j| faces[g].v[j] == b && faces[g].v[(j + 1) % 3] == a)
            .ok_or_else(|| HullFailure::Topology("horizon edge without its twin".into()))?;
        faces[g].nbr[gj] = ni;
        if by_start.insert(a, ni).is_some() || by_end.insert(b, ni).is_some() {
            return Err(HullFailure::Topology(
                "the horizon is not a simple loop".into(),
            ));
        }
        faces.push(f);
    }
    for ni in first..faces.len() {
        let [a, b, _] = faces[ni].v;
        let next = *by_start
            .get(&b)
            .ok_or_else(|| HullFailure::Topology("open horizon".into()))?;
        let prev = *by_end
            .get(&a)
            .ok_or_else(|| HullFailure::Topology("open horizon".into()))?;
        faces[ni].nbr[1] = next;
        faces[ni].nbr[2] = prev;
    }
    Ok(())
}

fn assign(faces: &mut [HFace], candidates: &[usize], i: usize, q: &Vector3<f64>, eps: f64) {
    let mut best = eps;
    let mut which = usize::MAX;
    for &f in candidates {
        let d = dist(&faces[f], q);
        if d > best {
            best = d;
            which = f;
        }
    }
    if which != usize::MAX {
        faces[which].outside.push(i);
    }
}

fn link_all(faces: &mut [HFace]) -> Result<(), HullFailure> {
    let mut edges: HashMap<(usize, usize), usize> = HashMap::new();
    for (fi, f) in faces.iter().enumerate() {
        for j in 0..3 {
            edges.insert((f.v[j], f.v[(j + 1) % 3]), fi);
        }
    }
    for fi in 0..faces.len() {
        for j in 0..3 {
            let (a, b) = (faces[fi].v[j], faces[fi].v[(j + 1) % 3]);
            faces[fi].nbr[j] = *edges
                .get(&(b, a))
                .ok_or_else(|| HullFailure::Topology("initial simplex".into()))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn check_hull(p: &[Vector3<f64>], h: &Hull, eps: f64) {
        // Closed 2-manifold: every directed edge has its twin exactly once.
        let mut edges = HashMap::new();
        for t in &h.triangles {
            for j in 0..3 {
                assert!(edges.insert((t[j], t[(j + 1) % 3]), ()).is_none());
            }
        }
        for &(a, b) in edges.keys() {
            assert!(edges.contains_key(&(b, a)));
        }
        // Euler: V - E + F = 2.
        let v = h.vertex_indices().len() as i64;
        assert_eq!(v - (edges.len() / 2) as i64 + h.triangles.len() as i64, 2);
        // Every point below every face plane (within eps, plus rounding).
        for t in &h.triangles {
            let f = make_face(p, *t);
            for q in p {
                assert!(dist(&f, q) <= 2.0 * eps, "{}", dist(&f, q));
            }
        }
    }

    #[test]
    fn random_clouds_give_valid_hulls() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for n in [4usize, 5, 10, 50, 300] {
            for _ in 0..5 {
                let p: Vec<Vector3<f64>> = (0..n)
                    .map(|_| {
                        Vector3::new(
                            rng.random_range(-1.0..1.0),
                            rng.random_range(-1.0..1.0),
                            rng.random_range(-1.0..1.0),
                        )
                    })
                    .collect();
                let h = quickhull(&p, 1e-12, 1e-9).unwrap();
                check_hull(&p, &h, 1e-12);
            }
        }
    }

    #[test]
    fn lattice_with_coplanar_and_collinear_points() {
        // A 4x4x4 grid: most points are on faces or edges of the hull, or inside it.
        let mut p = Vec::new();
        for i in 0..4 {
            for j in 0..4 {
                for k in 0..4 {
                    p.push(Vector3::new(i as f64, j as f64, k as f64) * 0.1);
                }
            }
        }
        let h = quickhull(&p, 1e-13, 1e-9).unwrap();
        check_hull(&p, &h, 1e-13);
        // Only the 8 corners are vertices.
        assert_eq!(h.vertex_indices().len(), 8);
    }

    #[test]
    fn degenerate_inputs_are_classified() {
        let line: Vec<_> = (0..5).map(|i| Vector3::new(i as f64, 0.0, 0.0)).collect();
        assert_eq!(
            quickhull(&line, 1e-12, 1e-9).unwrap_err(),
            HullFailure::Collinear
        );
        let flat: Vec<_> = (0..9)
            .map(|i| Vector3::new((i % 3) as f64, (i / 3) as f64, 0.0))
            .collect();
        assert_eq!(
            quickhull(&flat, 1e-12, 1e-9).unwrap_err(),
            HullFailure::Coplanar
        );
        assert_eq!(
            quickhull(&flat[..3], 1e-12, 1e-9).unwrap_err(),
            HullFailure::TooFew
        );
    }
}
