//! Footprint of part B seen from above, for the top view of Fig. 41: B's convex pieces moved
//! by a pose, projected to the world x-y plane, and their 2-D convex hull.

use nalgebra::{Isometry3, Point3};

/// 2-D cross product of (a - o) and (b - o): positive when o, a, b turn counter-clockwise.
pub(super) fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Convex hull of 2-D points by Andrew's monotone chain: counter-clockwise, starting at the
/// lowest-x (then lowest-y) point, without repeated or collinear vertices. Non-finite points
/// are ignored. Fewer than three distinct points, or all collinear, give the one or two
/// extreme points.
pub fn convex_hull_2d(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p: Vec<[f64; 2]> = points
        .iter()
        .copied()
        .filter(|q| q[0].is_finite() && q[1].is_finite())
        .collect();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    // Lower chain left to right, then upper chain right to left; `<= 0` drops collinear points.
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        // The last point of each chain is the first of the other.
        hull.pop();
    }
    if hull.len() < 3 {
        // All points collinear: the chains collapse to the two end points.
        return vec![p[0], p[p.len() - 1]];
    }
    hull
}

/// Footprint of part B seen from above: the vertices of B's convex pieces (in B's frame) moved
/// by the pose `x_wb`, projected to the world x-y plane, and their 2-D convex hull
/// (counter-clockwise). For the top view of Fig. 41.
pub fn footprint(pieces_vertices_b: &[Vec<[f64; 3]>], x_wb: &Isometry3<f64>) -> Vec<[f64; 2]> {
    let projected: Vec<[f64; 2]> = pieces_vertices_b
        .iter()
        .flatten()
        .map(|v| {
            let w = x_wb * Point3::new(v[0], v[1], v[2]);
            [w.x, w.y]
        })
        .collect();
    convex_hull_2d(&projected)
}
