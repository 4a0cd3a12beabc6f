//! Where the step's features touch, from the model: the contact point of A's feature and
//! the plane of B's feature.

use crate::estimate::FacePlane;
use crate::geometry::Plane;
use crate::math::Pose;
use crate::task::{Feature, Step, Task};
use nalgebra::Point3;

/// The point of A's feature that touches B's plane, in A's frame, with A at `x_ba`: for a
/// circle edge the extreme point of Eqs. 58-61, for a point itself, for a segment its
/// deepest end.
pub(super) fn contact_point_a(task: &Task, step: &Step, x_ba: &Pose) -> Option<Point3<f64>> {
    let fa = task.feature_a(step.feature_a.as_deref()?)?;
    let Feature::Plane(plane_b) = task.feature_b(step.feature_b.as_deref()?)? else {
        return None;
    };
    // The plane in A's frame.
    let plane_a = plane_b.transformed(&x_ba.inverse());
    match fa {
        Feature::Circle(c) => Some(c.signed_distance_to_plane(&plane_a).point),
        Feature::Segment(s) => Some(s.signed_distance_to_plane(&plane_a).point),
        Feature::Point(p) => Some(*p),
        Feature::Plane(_) => None,
    }
}

/// The step's plane of B, and the same as the estimators' face parameterisation.
pub(super) fn face_of(task: &Task, step: &Step) -> Option<(Plane, FacePlane)> {
    let Feature::Plane(p) = task.feature_b(step.feature_b.as_deref()?)? else {
        return None;
    };
    let face = FacePlane::from_point(&p.normal, &p.point.coords).ok()?;
    Some((*p, face))
}
