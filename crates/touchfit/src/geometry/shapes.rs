//! Part shapes as convex pieces: the prisms and boxes of task files and the cradle of
//! dissertation 4.5. One builder per shape, shared by the planner, the estimators, the plots
//! and the simulator, so that every consumer sees the same geometry.

use super::error::GeometryError;
use super::mesh::ConvexMesh;
use nalgebra::{Point3, Vector3};
use serde::Deserialize;

/// Sides of the polygonal prism that stands in for a cylinder in mesh-based estimators and
/// plots (the simulator uses the exact cylinder).
pub const CYLINDER_PRISM_SIDES: usize = 48;

/// A solid cylinder along +z from z = 0 to z = `length`, as a [`CYLINDER_PRISM_SIDES`]-gon
/// prism whose vertices lie on the cylinder.
pub fn cylinder_prism(name: &str, radius: f64, length: f64) -> Result<ConvexMesh, GeometryError> {
    positive("cylinder radius", radius)?;
    positive("cylinder length", length)?;
    let n = CYLINDER_PRISM_SIDES;
    let mut pts = Vec::with_capacity(2 * n);
    for k in 0..n {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        for z in [0.0, length] {
            pts.push(Point3::new(radius * a.cos(), radius * a.sin(), z));
        }
    }
    ConvexMesh::from_points(name, &pts)
}

/// A box with the given half extents centred at `centre`.
pub fn cuboid(
    name: &str,
    half_extents: &[f64; 3],
    centre: &[f64; 3],
) -> Result<ConvexMesh, GeometryError> {
    for h in half_extents {
        positive("cuboid half extent", *h)?;
    }
    let c = Vector3::from(*centre);
    let mut pts = Vec::with_capacity(8);
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                pts.push(Point3::from(
                    c + Vector3::new(
                        sx * half_extents[0],
                        sy * half_extents[1],
                        sz * half_extents[2],
                    ),
                ));
            }
        }
    }
    ConvexMesh::from_points(name, &pts)
}

fn positive(what: &'static str, value: f64) -> Result<(), GeometryError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(GeometryError::NotPositive { what, value })
    }
}

/// Dimensions of the cradle (see [`cradle_pieces`]).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CradleSpec {
    /// Extent across, along x (m).
    pub width: f64,
    /// Height above the table, along y (m).
    pub height: f64,
    /// Extent along the groove, z (m).
    pub length: f64,
    /// Groove radius (m): the held cylinder's radius plus the clearance.
    pub slot_radius: f64,
    /// Thickness of the back wall that closes the groove at +z (m).
    pub back_wall: f64,
    /// Number of tangent slabs per side of the groove.
    #[serde(default = "default_slabs")]
    pub slabs: usize,
}

fn default_slabs() -> usize {
    18
}

/// The cradle's dimensions: positive, with room for the side walls, the floor and the groove.
fn check_cradle(c: &CradleSpec, name: &str) -> Result<(), GeometryError> {
    let bad = |reason: String| GeometryError::BadShape {
        shape: name.to_string(),
        reason,
    };
    let ok = |v: f64| v.is_finite() && v > 0.0;
    if !(ok(c.width) && ok(c.height) && ok(c.length) && ok(c.slot_radius) && ok(c.back_wall)) {
        return Err(bad("cradle dimensions must be positive numbers".into()));
    }
    if c.slot_radius >= c.width / 2.0 - 1e-3 {
        return Err(bad(format!(
            "slot_radius {} leaves no side walls in width {}",
            c.slot_radius, c.width
        )));
    }
    if c.slot_radius >= c.height - 1e-3 {
        return Err(bad(format!(
            "slot_radius {} leaves no floor in height {}",
            c.slot_radius, c.height
        )));
    }
    if c.back_wall >= c.length - 1e-3 {
        return Err(bad(format!(
            "back_wall {} leaves no groove in length {}",
            c.back_wall, c.length
        )));
    }
    if !(2..=256).contains(&c.slabs) {
        return Err(bad(format!(
            "slabs must be between 2 and 256, found {}",
            c.slabs
        )));
    }
    Ok(())
}

/// The cradle as convex pieces (in its own frame, see [`ShapeSpec::Cradle`](crate::task::ShapeSpec::Cradle)): a base slab
/// under the groove, `slabs` tangent slabs on each side whose inner faces are tangent to the
/// groove circle (so the groove is circumscribed, never narrower than `slot_radius`), and
/// the back wall.
pub fn cradle_pieces(c: &CradleSpec, name: &str) -> Result<Vec<ConvexMesh>, GeometryError> {
    check_cradle(c, name)?;
    // Built with the bottom at y = 0, then shifted down by the height so that the top face
    // is y = 0 (the frame origin).
    let (w2, h, l2) = (c.width / 2.0, c.height, c.length / 2.0);
    let r = c.slot_radius;
    let z0 = -l2;
    let z1 = l2 - c.back_wall;
    let prism =
        |poly: &[(f64, f64)], za: f64, zb: f64, label: &str| -> Result<ConvexMesh, GeometryError> {
            let mut pts = Vec::with_capacity(poly.len() * 2);
            for &(x, y) in poly {
                pts.push(Point3::new(x, y - h, za));
                pts.push(Point3::new(x, y - h, zb));
            }
            ConvexMesh::from_points(format!("{name}/{label}"), &pts)
        };
    let mut pieces = Vec::new();
    // Floor under the groove, full length.
    let floor = h - r;
    pieces.push(prism(
        &[(-w2, 0.0), (w2, 0.0), (w2, floor), (-w2, floor)],
        -l2,
        l2,
        "floor",
    )?);
    // Tangent slabs: the groove axis is at (0, h); the polygon vertices lie on the circle of
    // radius r / cos(dphi / 2), so every chord is tangent to the circle of radius r.
    let n = c.slabs;
    let dphi = std::f64::consts::FRAC_PI_2 / n as f64;
    let rv = r / (dphi / 2.0).cos();
    for side in [-1.0f64, 1.0] {
        for k in 0..n {
            // phi from the bottom of the groove (0) to the lip (pi/2).
            let pa = dphi * k as f64;
            let pb = dphi * (k + 1) as f64;
            // The bottom and lip vertices lie exactly on the circle's extreme lines so that the
            // pieces meet the floor (y = h - r) and the top (y = h) flush.
            let pt = |phi: f64, rr: f64| (side * rr * phi.sin(), h - rr * phi.cos());
            let (ax, ay) = if k == 0 { (0.0, floor) } else { pt(pa, rv) };
            let (bx, by) = if k + 1 == n {
                (side * r, h)
            } else {
                pt(pb, rv)
            };
            let outer = side * w2;
            let poly = [
                (ax, ay.max(floor)),
                (bx, by.min(h)),
                (outer, by.min(h)),
                (outer, ay.max(floor)),
            ];
            pieces.push(prism(
                &poly,
                z0,
                z1,
                &format!("slab{}{}", if side < 0.0 { "L" } else { "R" }, k),
            )?);
        }
    }
    // Back wall closing the groove at +z, from the floor to the top.
    pieces.push(prism(
        &[(-w2, floor), (w2, floor), (w2, h), (-w2, h)],
        z1,
        l2,
        "back_wall",
    )?);
    Ok(pieces)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cradle_pieces_leave_the_groove_clear() {
        let c = CradleSpec {
            width: 0.13,
            height: 0.11,
            length: 0.26,
            slot_radius: 0.042,
            back_wall: 0.02,
            slabs: 18,
        };
        let pieces = cradle_pieces(&c, "cradle").unwrap();
        assert_eq!(pieces.len(), 2 + 2 * 18);
        // No vertex of any piece lies strictly inside the groove's circle (in the groove's z range).
        for p in &pieces[..pieces.len() - 1] {
            for v in p.vertices() {
                let d = ((v.x).powi(2) + (v.y).powi(2)).sqrt();
                assert!(
                    d >= c.slot_radius - 1e-9 || v.y > -1e-12,
                    "{} at {v:?} d {d}",
                    p.name()
                );
            }
        }
        // The groove's centre line is free: points on the axis are outside every groove piece.
        for p in &pieces[..pieces.len() - 1] {
            for z in [-0.12, 0.0, 0.1] {
                assert!(p.plane_distance(&Point3::new(0.0, -0.5 * c.slot_radius, z)) > 0.0);
            }
        }
        // The block's outline: x in [-w/2, w/2], y in [-height, 0] (top face at the origin),
        // z in [-l/2, l/2]; the floor piece fills the block below the groove.
        let (mut lo, mut hi) = (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        );
        for p in &pieces {
            for v in p.vertices() {
                lo = lo.inf(&v.coords);
                hi = hi.sup(&v.coords);
            }
        }
        let (w2, l2) = (c.width / 2.0, c.length / 2.0);
        assert!(
            (lo - Vector3::new(-w2, -c.height, -l2)).norm() < 1e-12,
            "{lo:?}"
        );
        assert!((hi - Vector3::new(w2, 0.0, l2)).norm() < 1e-12, "{hi:?}");
        let floor = &pieces[0];
        for v in floor.vertices() {
            assert!(
                v.y >= -c.height - 1e-12 && v.y <= -c.slot_radius + 1e-12,
                "{v:?}"
            );
        }
        assert!(floor.plane_distance(&Point3::new(0.0, -c.slot_radius - 0.01, 0.0)) < 0.0);
        // A point in a side wall, just below the top, is inside some piece.
        let wall = Point3::new(0.5 * (c.slot_radius + w2), -0.002, 0.0);
        assert!(pieces.iter().any(|p| p.plane_distance(&wall) < 0.0));
        // Bad dimensions are errors.
        assert!(cradle_pieces(
            &CradleSpec {
                slot_radius: 0.07,
                ..c
            },
            "x"
        )
        .is_err());
    }
}
