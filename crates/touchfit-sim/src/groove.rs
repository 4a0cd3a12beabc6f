//! A groove as what it is, a concave cylinder, for the contact of a cylinder lying in it.
//!
//! A groove enters the simulator as the convex pieces the planner and the estimators use
//! (the cradle's tangent slabs, [`touchfit::geometry::cradle_pieces`]). A cylinder lying in a
//! groove 1 mm wider than itself is within rapier's contact prediction distance of many of
//! them at once (16 of the cradle's 36 slabs at 0.25 mm), and each is a manifold of its own:
//! a narrow-phase test, and a contact constraint against the arm per point. Near the part
//! but out of the groove, every slab whose bounding box meets the cylinder's is a
//! narrow-phase test too (each side's 18 slabs reach the side face).
//!
//! Against a cylinder whose axis is within 60 degrees of the groove's ([`MIN_AXIS_COS`]),
//! [`GrooveDispatcher`] therefore computes the part as:
//! - the groove's exact surface ([`GrooveSurface`]) below the lips: the point of the cylinder
//!   farthest from the groove's axis at each end of the stretch of the cylinder within the
//!   groove's length, one contact each. The distance from the axis is convex, so its largest
//!   value over that stretch is on its end curves (an end disk's rim within the groove's
//!   length, the section by the groove's end plane within the cylinder's, or where the two
//!   cross): what the slabs resolve into a manifold each, the surface gives as the one point
//!   of each end that carries the load, without faceting;
//! - the pieces the surface does not replace (each side's last slab, with the lip and the top
//!   face, and the back wall), and a few convex pieces around the groove that fill the part
//!   but keep a band ([`GrooveSurface::band`], 2 mm) clear of the surface: a floor, a block
//!   on each side and wedges in between (built by `PartShape::cradle`). A piece is tested
//!   only when its bounding box meets the cylinder's and none of its face planes has the
//!   whole cylinder beyond the prediction distance, so a cylinder in the groove tests the
//!   lips at most and one beside the part tests the block it touches.
//!
//! Every other shape (the links, a ball, a cylinder across the groove) and every other query
//! (distances, ray casts) meets the part's pieces, as before.
//!
//! Known limit: at the groove's front edge (z_min, the open end) the band is open, so a
//! cylinder's rim pressed end on against the front face within 2-3 mm of the groove's edge
//! meets nothing there until its side meets the surface. No step of the tasks touches the
//! front face; the check outside the groove keeps its end disk clear of that band.

use parry::query::{
    ClosestPoints, Contact, ContactManifold, ContactManifoldsWorkspace, DefaultQueryDispatcher,
    NonlinearRigidMotion, PersistentQueryDispatcher, QueryDispatcher, ShapeCastHit,
    ShapeCastOptions, ShapeDistance, ShapeIntersection, Unsupported,
};
use parry::shape::{Cylinder, Shape};
use rapier3d_f64::glamx::DVec3;
use rapier3d_f64::math::Pose as GPose;
use rapier3d_f64::parry;
mod boxed;
mod cradle;
mod shape;
mod surface;

pub(crate) use boxed::BoxedCylinder;
pub(crate) use cradle::cradle_groove;
pub use cradle::GROOVE_BAND;
pub(crate) use shape::groove_shape;
use shape::GrooveShape;
#[cfg(test)]
use surface::{end_curves, Curve, StretchEnd};
pub use surface::{GrooveSurface, SurfaceContact, MIN_AXIS_COS};

/// The shape every query but a cylinder's contact sees: the pieces of a grooved part.
fn pieces_of(shape: &dyn Shape) -> &dyn Shape {
    if let Some(g) = shape.as_shape::<GrooveShape>() {
        return &g.pieces;
    }
    shape
        .as_shape::<BoxedCylinder>()
        .map_or(shape, |c| &c.0 as &dyn Shape)
}

/// The cylinder of `shape` (parry's, or one with its box in closed form).
fn cylinder_of(shape: &dyn Shape) -> Option<&Cylinder> {
    shape
        .as_shape::<Cylinder>()
        .or_else(|| shape.as_shape::<BoxedCylinder>().map(|c| &c.0))
}

/// The query dispatcher of the simulator's world: parry's, with the exact contact of a
/// cylinder and a grooved part (a `PartShape::Groove` collider); every other query of a
/// grooved part is parry's on its pieces.
#[derive(Debug, Clone, Copy, Default)]
pub struct GrooveDispatcher;

impl QueryDispatcher for GrooveDispatcher {
    fn intersection_test(
        &self,
        pos12: &GPose,
        g1: &dyn Shape,
        g2: &dyn Shape,
    ) -> Result<ShapeIntersection, Unsupported> {
        DefaultQueryDispatcher.intersection_test(pos12, pieces_of(g1), pieces_of(g2))
    }

    fn distance(
        &self,
        pos12: &GPose,
        g1: &dyn Shape,
        g2: &dyn Shape,
    ) -> Result<ShapeDistance, Unsupported> {
        DefaultQueryDispatcher.distance(pos12, pieces_of(g1), pieces_of(g2))
    }

    fn contact(
        &self,
        pos12: &GPose,
        g1: &dyn Shape,
        g2: &dyn Shape,
        prediction: f64,
    ) -> Result<Option<Contact>, Unsupported> {
        DefaultQueryDispatcher.contact(pos12, pieces_of(g1), pieces_of(g2), prediction)
    }

    fn closest_points(
        &self,
        pos12: &GPose,
        g1: &dyn Shape,
        g2: &dyn Shape,
        max_dist: f64,
    ) -> Result<ClosestPoints, Unsupported> {
        DefaultQueryDispatcher.closest_points(pos12, pieces_of(g1), pieces_of(g2), max_dist)
    }

    fn cast_shapes(
        &self,
        pos12: &GPose,
        local_vel12: DVec3,
        g1: &dyn Shape,
        g2: &dyn Shape,
        options: ShapeCastOptions,
    ) -> Result<Option<ShapeCastHit>, Unsupported> {
        DefaultQueryDispatcher.cast_shapes(
            pos12,
            local_vel12,
            pieces_of(g1),
            pieces_of(g2),
            options,
        )
    }

    fn cast_shapes_nonlinear(
        &self,
        motion1: &NonlinearRigidMotion,
        g1: &dyn Shape,
        motion2: &NonlinearRigidMotion,
        g2: &dyn Shape,
        start_time: f64,
        end_time: f64,
        stop_at_penetration: bool,
    ) -> Result<Option<ShapeCastHit>, Unsupported> {
        DefaultQueryDispatcher.cast_shapes_nonlinear(
            motion1,
            pieces_of(g1),
            motion2,
            pieces_of(g2),
            start_time,
            end_time,
            stop_at_penetration,
        )
    }
}

impl<M, C> PersistentQueryDispatcher<M, C> for GrooveDispatcher
where
    M: Default + Clone + Send + Sync,
    C: Default + Copy + Send + Sync,
{
    fn contact_manifolds(
        &self,
        pos12: &GPose,
        g1: &dyn Shape,
        g2: &dyn Shape,
        prediction: f64,
        manifolds: &mut Vec<ContactManifold<M, C>>,
        workspace: &mut Option<ContactManifoldsWorkspace>,
    ) -> Result<(), Unsupported> {
        let grooved = match (g1.as_shape::<GrooveShape>(), g2.as_shape::<GrooveShape>()) {
            (Some(g), None) => Some((g, false)),
            (None, Some(g)) => Some((g, true)),
            _ => None,
        };
        let Some((groove, flipped)) = grooved else {
            return DefaultQueryDispatcher.contact_manifolds(
                pos12,
                pieces_of(g1),
                pieces_of(g2),
                prediction,
                manifolds,
                workspace,
            );
        };
        let other = if flipped { g1 } else { g2 };
        if let Some(cylinder) = cylinder_of(other) {
            let x_gc = if flipped { pos12.inverse() } else { *pos12 };
            groove.cylinder_manifolds(
                self, &x_gc, cylinder, flipped, prediction, manifolds, workspace,
            );
            return Ok(());
        }
        DefaultQueryDispatcher.contact_manifolds(
            pos12,
            pieces_of(g1),
            pieces_of(g2),
            prediction,
            manifolds,
            workspace,
        )
    }

    fn contact_manifold_convex_convex(
        &self,
        pos12: &GPose,
        g1: &dyn Shape,
        g2: &dyn Shape,
        normal_constraints1: Option<&dyn parry::query::details::NormalConstraints>,
        normal_constraints2: Option<&dyn parry::query::details::NormalConstraints>,
        prediction: f64,
        manifold: &mut ContactManifold<M, C>,
    ) -> Result<(), Unsupported> {
        DefaultQueryDispatcher.contact_manifold_convex_convex(
            pos12,
            g1,
            g2,
            normal_constraints1,
            normal_constraints2,
            prediction,
            manifold,
        )
    }
}

#[cfg(test)]
mod tests;
