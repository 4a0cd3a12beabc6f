//! A cylinder whose bounding box is computed in closed form.

use super::shape::CylinderAt;
use parry::bounding_volume::{Aabb, BoundingSphere};
use parry::mass_properties::MassProperties;
use parry::query::{PointProjection, PointQuery, Ray, RayCast, RayIntersection};
use parry::shape::{Cylinder, FeatureId, Shape, ShapeType, TypedShape};
use rapier3d_f64::glamx::DVec3;
use rapier3d_f64::math::Pose as GPose;
use rapier3d_f64::parry;

/// parry's cylinder with its bounding box in closed form: rapier boxes a moving collider
/// twice a step, and parry boxes a cylinder by six support points. Every query sees the
/// cylinder itself ([`GrooveDispatcher`] hands parry the inner one).
#[derive(Debug, Clone, Copy)]
pub(crate) struct BoxedCylinder(pub(crate) Cylinder);

impl RayCast for BoxedCylinder {
    fn cast_local_ray_and_get_normal(
        &self,
        ray: &Ray,
        max_time_of_impact: f64,
        solid: bool,
    ) -> Option<RayIntersection> {
        self.0
            .cast_local_ray_and_get_normal(ray, max_time_of_impact, solid)
    }
}

impl PointQuery for BoxedCylinder {
    fn project_local_point(&self, pt: DVec3, solid: bool) -> PointProjection {
        self.0.project_local_point(pt, solid)
    }

    fn project_local_point_and_get_feature(&self, pt: DVec3) -> (PointProjection, FeatureId) {
        self.0.project_local_point_and_get_feature(pt)
    }
}

impl Shape for BoxedCylinder {
    fn compute_local_aabb(&self) -> Aabb {
        self.0.compute_local_aabb()
    }

    fn compute_local_bounding_sphere(&self) -> BoundingSphere {
        self.0.compute_local_bounding_sphere()
    }

    fn clone_dyn(&self) -> Box<dyn Shape> {
        Box::new(*self)
    }

    fn scale_dyn(&self, scale: DVec3, num_subdivisions: u32) -> Option<Box<dyn Shape>> {
        self.0.scale_dyn(scale, num_subdivisions)
    }

    fn compute_aabb(&self, position: &GPose) -> Aabb {
        CylinderAt::of(&self.0, position).aabb()
    }

    fn mass_properties(&self, density: f64) -> MassProperties {
        self.0.mass_properties(density)
    }

    fn shape_type(&self) -> ShapeType {
        ShapeType::Custom
    }

    fn as_typed_shape(&self) -> TypedShape<'_> {
        TypedShape::Custom(self)
    }

    fn ccd_thickness(&self) -> f64 {
        self.0.ccd_thickness()
    }

    fn ccd_angular_thickness(&self) -> f64 {
        self.0.ccd_angular_thickness()
    }

    fn is_convex(&self) -> bool {
        true
    }

    fn as_support_map(&self) -> Option<&dyn parry::shape::SupportMap> {
        Some(&self.0)
    }

    fn as_polygonal_feature_map(&self) -> Option<(&dyn parry::shape::PolygonalFeatureMap, f64)> {
        self.0.as_polygonal_feature_map()
    }
}
