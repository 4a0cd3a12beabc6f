//! A board with a blind round hole and a 45 deg chamfer at the hole's top edge, as convex
//! pieces (the peg-in-hole task's part B): a slab under the hole and, around it, one prism
//! per sector of the hole's polygon, each bounded by the polygon's chord (tangent to the
//! hole's circle, so the peg's circle fits inside), the chamfer's bevel, the two rays of the
//! sector and the board's outline.
//!
//! Frame: the board's top face is z = 0, the hole's axis is the z axis, the board spans
//! |x| <= width / 2, |y| <= depth / 2 and -thickness <= z <= 0; the hole's floor is at
//! z = -hole_depth.

use super::{ConvexMesh, GeometryError};
use nalgebra::Point3;
use std::f64::consts::TAU;

/// A board with a blind chamfered hole (m), as a task file's `shape = { kind = "board", ... }`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoardSpec {
    /// Extent along x.
    pub width: f64,
    /// Extent along y.
    pub depth: f64,
    /// Extent along z, below the top face.
    pub thickness: f64,
    /// The hole's radius (the inradius of its polygon).
    pub hole_radius: f64,
    /// How deep the hole goes below the top face.
    pub hole_depth: f64,
    /// The 45 deg chamfer's width at the top edge (0: a sharp edge).
    pub chamfer: f64,
    /// Sectors around the hole, 8 to 256.
    pub sectors: usize,
}

fn check(b: &BoardSpec, name: &str) -> Result<(), GeometryError> {
    let bad = |reason: String| GeometryError::BadShape {
        shape: name.to_string(),
        reason,
    };
    let ok = |v: f64| v.is_finite() && v > 0.0;
    if !(ok(b.width) && ok(b.depth) && ok(b.thickness) && ok(b.hole_radius) && ok(b.hole_depth)) {
        return Err(bad("board dimensions must be positive numbers".into()));
    }
    if !(b.chamfer.is_finite() && b.chamfer >= 0.0) {
        return Err(bad(format!("chamfer must be >= 0, found {}", b.chamfer)));
    }
    if b.hole_depth >= b.thickness - 1e-3 {
        return Err(bad(format!(
            "hole_depth {} leaves no floor in thickness {}",
            b.hole_depth, b.thickness
        )));
    }
    if b.chamfer >= b.hole_depth {
        return Err(bad(format!(
            "chamfer {} is not shallower than hole_depth {}",
            b.chamfer, b.hole_depth
        )));
    }
    if !(8..=256).contains(&b.sectors) {
        return Err(bad(format!(
            "sectors must be between 8 and 256, found {}",
            b.sectors
        )));
    }
    let outer = (b.hole_radius + b.chamfer) / (std::f64::consts::PI / b.sectors as f64).cos();
    if outer >= b.width.min(b.depth) / 2.0 - 1e-3 {
        return Err(bad(format!(
            "the hole (radius {} and chamfer {}) leaves no wall in {} x {}",
            b.hole_radius, b.chamfer, b.width, b.depth
        )));
    }
    Ok(())
}

/// The board's convex pieces, named `{name}/floor` and `{name}/sector{k}`.
pub fn board_pieces(b: &BoardSpec, name: &str) -> Result<Vec<ConvexMesh>, GeometryError> {
    check(b, name)?;
    let (w2, d2) = (b.width / 2.0, b.depth / 2.0);
    let (h, c, t) = (b.hole_depth, b.chamfer, b.thickness);
    let floor: Vec<Point3<f64>> = (0..8)
        .map(|i| {
            Point3::new(
                if i & 1 == 0 { -w2 } else { w2 },
                if i & 2 == 0 { -d2 } else { d2 },
                if i & 4 == 0 { -t } else { -h },
            )
        })
        .collect();
    let mut pieces = vec![ConvexMesh::from_points(format!("{name}/floor"), &floor)?];
    let n = b.sectors;
    let k_poly = 1.0 / (std::f64::consts::PI / n as f64).cos();
    let (r_wall, r_top) = (b.hole_radius * k_poly, (b.hole_radius + c) * k_poly);
    // Where a ray from the axis at angle a leaves the board's outline.
    let rim = |a: f64| {
        let (ca, sa) = (a.cos(), a.sin());
        let s = (w2 / ca.abs().max(1e-300)).min(d2 / sa.abs().max(1e-300));
        (s * ca, s * sa)
    };
    let corners = [(w2, d2), (-w2, d2), (-w2, -d2), (w2, -d2)];
    for k in 0..n {
        let (a0, a1) = (TAU * k as f64 / n as f64, TAU * (k + 1) as f64 / n as f64);
        let mut pts = Vec::with_capacity(16);
        for a in [a0, a1] {
            let (ca, sa) = (a.cos(), a.sin());
            pts.push(Point3::new(r_wall * ca, r_wall * sa, -h));
            pts.push(Point3::new(r_wall * ca, r_wall * sa, -c));
            pts.push(Point3::new(r_top * ca, r_top * sa, 0.0));
            let (x, y) = rim(a);
            pts.push(Point3::new(x, y, -h));
            pts.push(Point3::new(x, y, 0.0));
        }
        // A corner of the outline inside the sector belongs to it.
        for &(x, y) in &corners {
            let a = y.atan2(x).rem_euclid(TAU);
            if a > a0 + 1e-12 && a < a1 - 1e-12 {
                pts.push(Point3::new(x, y, -h));
                pts.push(Point3::new(x, y, 0.0));
            }
        }
        pieces.push(ConvexMesh::from_points(format!("{name}/sector{k}"), &pts)?);
    }
    Ok(pieces)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> BoardSpec {
        BoardSpec {
            width: 0.2,
            depth: 0.15,
            thickness: 0.04,
            hole_radius: 0.0081,
            hole_depth: 0.025,
            chamfer: 0.002,
            sectors: 16,
        }
    }

    fn inside(pieces: &[ConvexMesh], p: &Point3<f64>) -> bool {
        pieces.iter().any(|m| m.plane_distance(p) < -1e-9)
    }

    #[test]
    fn the_pieces_fill_the_board_and_leave_the_hole_and_its_chamfer() {
        let b = spec();
        let pieces = board_pieces(&b, "board").unwrap();
        assert_eq!(pieces.len(), 1 + b.sectors);
        // A grid over the board's box: a point is solid unless it is in the hole (within
        // the hole's circle below the chamfer, within the bevel above it).
        let steps = 41;
        for i in 0..steps {
            for j in 0..steps {
                for k in 0..steps {
                    // Off the sectors' shared faces (the rays at multiples of 22.5 deg).
                    let f = |s: usize| (s as f64 + 0.37) / steps as f64;
                    let p = Point3::new(
                        (f(i) - 0.5) * b.width,
                        (f(j) - 0.5) * b.depth,
                        -f(k) * b.thickness,
                    );
                    let rho = (p.x * p.x + p.y * p.y).sqrt();
                    let bevel = b.hole_radius + (b.chamfer + p.z).max(0.0);
                    let in_hole = p.z > -b.hole_depth && rho < bevel;
                    // The polygon's chords lie outside the circle by up to 1/cos(pi/n):
                    // points in that sliver are neither; skip them.
                    let k_poly = 1.0 / (std::f64::consts::PI / b.sectors as f64).cos();
                    let sliver = p.z > -b.hole_depth && rho >= bevel && rho < bevel * k_poly;
                    if sliver {
                        continue;
                    }
                    assert_eq!(inside(&pieces, &p), !in_hole, "{p:?} (rho {rho})");
                }
            }
        }
    }

    #[test]
    fn the_top_face_and_the_hole_floor_are_where_the_spec_puts_them() {
        let b = spec();
        let pieces = board_pieces(&b, "board").unwrap();
        let top = pieces
            .iter()
            .map(|m| m.support_point(&nalgebra::Vector3::z()).z)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(top.abs() < 1e-12, "{top}");
        let floor = &pieces[0];
        let z = floor.support_point(&nalgebra::Vector3::z()).z;
        assert!((z + b.hole_depth).abs() < 1e-12, "{z}");
        // The hole's circle (radius r, any angle) is free at every depth below the bevel.
        for a in 0..64 {
            let a = TAU * a as f64 / 64.0;
            let p = Point3::new(
                0.999 * b.hole_radius * a.cos(),
                0.999 * b.hole_radius * a.sin(),
                -0.01,
            );
            assert!(!inside(&pieces, &p), "{p:?}");
        }
    }

    #[test]
    fn impossible_boards_are_named() {
        for (edit, word) in [
            (
                BoardSpec {
                    hole_depth: 0.04,
                    ..spec()
                },
                "floor",
            ),
            (
                BoardSpec {
                    chamfer: 0.03,
                    ..spec()
                },
                "chamfer",
            ),
            (
                BoardSpec {
                    hole_radius: 0.08,
                    ..spec()
                },
                "wall",
            ),
            (
                BoardSpec {
                    sectors: 4,
                    ..spec()
                },
                "sectors",
            ),
            (
                BoardSpec {
                    width: f64::NAN,
                    ..spec()
                },
                "positive",
            ),
        ] {
            let e = board_pieces(&edit, "board").unwrap_err().to_string();
            assert!(e.contains(word) && e.contains("board"), "{e}");
        }
    }
}
