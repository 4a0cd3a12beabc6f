//! Part shapes as rapier colliders: the convex pieces of a [`PartShape`] (a compound's
//! pieces placed in its part frame; rapier's y-axis cylinder turned onto z) and the contact
//! settings every collider of the scene shares.

use crate::convert::pose_to_g;
use crate::error::SimError;
use crate::groove::{groove_shape, BoxedCylinder};
use crate::scene::PartShape;
use ::nalgebra::Vector3;
use rapier3d_f64::glamx::DVec3;
use rapier3d_f64::math::Pose as GPose;
use rapier3d_f64::prelude::*;
use touchfit::math::Pose;

/// Whether every number of a pose is finite.
pub(crate) fn finite_pose(x: &Pose) -> bool {
    x.translation.vector.iter().all(|v| v.is_finite())
        && x.rotation.coords.iter().all(|v| v.is_finite())
}

/// Convex pieces of a shape in its part frame.
pub(crate) fn pieces(
    shape: &PartShape,
    part: &str,
    nested: bool,
) -> Result<Vec<(GPose, SharedShape)>, SimError> {
    let bad = |reason: String| SimError::BadShape {
        part: part.to_string(),
        reason,
    };
    let positive = |name: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(bad(format!("{name} must be positive and finite, got {v}")))
        }
    };
    Ok(match shape {
        PartShape::Cuboid { half_extents: h } => {
            for (k, v) in h.iter().enumerate() {
                positive(&format!("half_extents[{k}]"), *v)?;
            }
            vec![(GPose::IDENTITY, SharedShape::cuboid(h[0], h[1], h[2]))]
        }
        PartShape::Cylinder {
            radius,
            half_height,
        } => {
            let r = positive("radius", *radius)?;
            let hh = positive("half_height", *half_height)?;
            // rapier's cylinder axis is y; turn it onto z (Rx(+90 deg) maps y to z).
            let turn = GPose::from_rotation(rapier3d_f64::glamx::DQuat::from_rotation_x(
                std::f64::consts::FRAC_PI_2,
            ));
            vec![(turn, SharedShape::cylinder(hh, r))]
        }
        PartShape::Ball { radius } => {
            vec![(
                GPose::IDENTITY,
                SharedShape::ball(positive("radius", *radius)?),
            )]
        }
        PartShape::ConvexHull { points } => vec![(GPose::IDENTITY, hull(points, bad)?)],
        PartShape::Compound { pieces: list } | PartShape::Groove { pieces: list, .. } => {
            if nested {
                return Err(bad("a compound piece may not itself be a compound".into()));
            }
            compound(list, part, bad)?
        }
    })
}

/// A convex hull of `points` (a solid: finite, at least four points, not coplanar).
fn hull(points: &[[f64; 3]], bad: impl Fn(String) -> SimError) -> Result<SharedShape, SimError> {
    if let Some(i) = points.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
        return Err(bad(format!("hull point {i} is not finite")));
    }
    // parry builds a flat "hull" of coplanar points; a solid needs volume.
    if points.len() < 4 || !has_volume(points) {
        return Err(bad(format!(
            "the {} hull points are degenerate (fewer than 4, or all coplanar)",
            points.len()
        )));
    }
    let pts: Vec<DVec3> = points
        .iter()
        .map(|p| DVec3::new(p[0], p[1], p[2]))
        .collect();
    SharedShape::convex_hull(&pts).ok_or_else(|| {
        bad(format!(
            "the {} hull points are degenerate (fewer than 4 or coplanar)",
            points.len()
        ))
    })
}

/// The pieces of a compound, each placed by its pose in the part frame (one level deep).
fn compound(
    list: &[(Pose, PartShape)],
    part: &str,
    bad: impl Fn(String) -> SimError,
) -> Result<Vec<(GPose, SharedShape)>, SimError> {
    if list.is_empty() {
        return Err(bad("a compound needs at least one piece".into()));
    }
    let mut out = Vec::new();
    for (k, (x, s)) in list.iter().enumerate() {
        if !finite_pose(x) {
            return Err(bad(format!("pose of piece {k} is not finite")));
        }
        let gx = pose_to_g(x);
        for (px, ps) in pieces(s, &format!("{part} piece {k}"), true)? {
            out.push((gx * px, ps));
        }
    }
    Ok(out)
}

/// Whether a point set spans three dimensions: the smallest singular value of the centred
/// points is not negligible against the largest.
fn has_volume(points: &[[f64; 3]]) -> bool {
    let n = points.len() as f64;
    let c = points
        .iter()
        .fold(Vector3::zeros(), |a, p| a + Vector3::from(*p))
        / n;
    let m = ::nalgebra::DMatrix::from_fn(points.len(), 3, |i, j| points[i][j] - c[j]);
    let sv = m.singular_values();
    let (lo, hi) = (sv.min(), sv.max());
    hi > 0.0 && lo > 1e-9 * hi
}

/// A collider builder for a shape placed at `x` (in its parent body's frame), with the
/// contact settings every collider of the scene shares.
pub(crate) fn collider_for(
    shape: &PartShape,
    part: &str,
    x: &Pose,
    friction: f64,
) -> Result<ColliderBuilder, SimError> {
    let list = pieces(shape, part, false)?;
    let gx = pose_to_g(x);
    let b = if let PartShape::Groove {
        groove,
        around,
        across,
        ..
    } = shape
    {
        let bad = |reason: String| SimError::BadShape {
            part: part.to_string(),
            reason,
        };
        if let Some(reason) = groove.fault(list.len()) {
            return Err(bad(reason));
        }
        let around = compound(around, &format!("{part} (around the groove)"), bad)?;
        let across = compound(across, &format!("{part} (across the groove)"), bad)?;
        ColliderBuilder::new(groove_shape(list, groove.clone(), around, across)).position(gx)
    } else if list.len() == 1 {
        let (px, s) = list.into_iter().next().expect("one piece");
        // A cylinder with its box in closed form (crate::groove).
        let s = match s.as_cylinder() {
            Some(c) => SharedShape::new(BoxedCylinder(*c)),
            None => s,
        };
        ColliderBuilder::new(s).position(gx * px)
    } else {
        ColliderBuilder::compound(list).position(gx)
    };
    Ok(b.friction(friction)
        .friction_combine_rule(CoefficientCombineRule::Min)
        .restitution(0.0)
        .contact_skin(0.0)
        .density(0.0))
}
