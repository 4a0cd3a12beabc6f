//! A grooved part as a parry shape, and a cylinder's contact manifolds with it.

use super::surface::{stands_in, GrooveSurface};
use parry::bounding_volume::{Aabb, BoundingSphere, BoundingVolume};
use parry::mass_properties::MassProperties;
use parry::query::{
    ContactManifold, ContactManifoldsWorkspace, PersistentQueryDispatcher, PointProjection,
    PointQuery, Ray, RayCast, RayIntersection, TrackedContact,
};
use parry::shape::{
    Compound, Cylinder, FeatureId, PackedFeatureId, Shape, ShapeType, SharedShape, TypedShape,
};
use rapier3d_f64::glamx::DVec3;
use rapier3d_f64::math::Pose as GPose;
use rapier3d_f64::parry;

/// A part with a groove as a parry shape: the pieces (a compound, what every shape meets)
/// and, for a cylinder, the groove's exact surface with the pieces it meets besides it.
/// Built by [`groove_shape`]; only [`GrooveDispatcher`] knows the surface, every other
/// query sees the compound.
#[derive(Clone)]
pub(crate) struct GrooveShape {
    pub(super) pieces: Compound,
    surface: GrooveSurface,
    /// What a cylinder meets besides the surface: the pieces the surface does not replace,
    /// then the pieces around the groove.
    for_cylinder: Vec<CylinderPiece>,
    /// What a cylinder across the groove meets (no surface stands in): the part again, in
    /// fewer pieces to the side faces.
    across: Vec<CylinderPiece>,
    /// A box around the surface's band: a cylinder whose box (loosened by the prediction)
    /// misses it has no contact with the surface.
    surface_box: Aabb,
}

/// A convex piece a cylinder meets, in the part frame.
#[derive(Clone)]
struct CylinderPiece {
    pose: GPose,
    shape: SharedShape,
    aabb: Aabb,
    /// The piece's face planes, (outward normal, offset): a point p is on the outer side of
    /// one when `normal . p > offset` (none for a piece that is not a convex polyhedron).
    planes: Vec<(DVec3, f64)>,
}

impl CylinderPiece {
    fn new(pose: GPose, shape: SharedShape) -> CylinderPiece {
        let planes = shape.as_convex_polyhedron().map_or_else(Vec::new, |poly| {
            let points: Vec<DVec3> = poly.points().iter().map(|p| pose * *p).collect();
            poly.faces()
                .iter()
                .map(|f| {
                    let n = pose.rotation * f.normal;
                    let offset = points.iter().map(|p| n.dot(*p)).fold(f64::MIN, f64::max);
                    (n, offset)
                })
                .collect()
        });
        CylinderPiece {
            aabb: shape.compute_aabb(&pose),
            pose,
            shape,
            planes,
        }
    }
}

/// The shape of a grooved part from its pieces (in the part frame), its surface, the pieces
/// around the groove and the pieces a cylinder across the groove meets.
pub(crate) fn groove_shape(
    pieces: Vec<(GPose, SharedShape)>,
    surface: GrooveSurface,
    around: Vec<(GPose, SharedShape)>,
    across: Vec<(GPose, SharedShape)>,
) -> SharedShape {
    let for_cylinder = pieces
        .iter()
        .enumerate()
        .filter(|(i, _)| !surface.replaced.contains(i))
        .map(|(_, p)| p.clone())
        .chain(around)
        .map(|(x, s)| CylinderPiece::new(x, s))
        .collect();
    let across = across
        .into_iter()
        .map(|(x, s)| CylinderPiece::new(x, s))
        .collect();
    // The band's points lie within radius + band of the axis, at an angle up to the lip
    // angle from the floor.
    let reach = surface.radius + surface.band;
    let surface_box = Aabb::new(
        DVec3::new(-reach, -reach, surface.z_min),
        DVec3::new(
            reach,
            -(surface.radius - surface.band) * surface.lip_angle.cos(),
            surface.z_max,
        ),
    );
    SharedShape::new(GrooveShape {
        pieces: Compound::new(pieces),
        surface,
        for_cylinder,
        across,
        surface_box,
    })
}

/// A cylinder in a part's frame: the centre, the unit axis, radius and half height.
#[derive(Debug, Clone, Copy)]
pub(super) struct CylinderAt {
    centre: DVec3,
    axis: DVec3,
    radius: f64,
    half_height: f64,
}

impl CylinderAt {
    pub(super) fn of(cylinder: &Cylinder, x: &GPose) -> CylinderAt {
        CylinderAt {
            centre: x.translation,
            axis: x.rotation * DVec3::Y,
            radius: cylinder.radius,
            half_height: cylinder.half_height,
        }
    }

    /// The smallest value of `n . p` over the cylinder (n a unit vector).
    fn min_along(&self, n: DVec3) -> f64 {
        let na = n.dot(self.axis);
        n.dot(self.centre)
            - self.half_height * na.abs()
            - self.radius * (1.0 - na * na).max(0.0).sqrt()
    }

    /// The bounding box, exact: half extent along each axis e_i is
    /// `half_height |a_i| + radius sqrt(1 - a_i^2)`.
    pub(super) fn aabb(&self) -> Aabb {
        let a = self.axis;
        let half =
            |ai: f64| self.half_height * ai.abs() + self.radius * (1.0 - ai * ai).max(0.0).sqrt();
        let h = DVec3::new(half(a.x), half(a.y), half(a.z));
        Aabb::new(self.centre - h, self.centre + h)
    }

    /// Whether one of a convex piece's face planes has the whole cylinder more than
    /// `margin` on its outer side (then the two are farther apart than `margin`).
    fn clear_of(&self, planes: &[(DVec3, f64)], margin: f64) -> bool {
        planes
            .iter()
            .any(|(n, offset)| self.min_along(*n) - offset > margin)
    }
}

/// Marks the manifolds of the surface (their sub-shape id on the groove's side): the pair's
/// manifolds are then in the surface's layout.
const SURFACE_MARK: u32 = u32::MAX;

impl GrooveShape {
    /// The contact manifolds of a cylinder with the part, one per piece it meets and one
    /// per end of its stretch in the groove (the part's own pieces and no surface for a
    /// cylinder across the groove). `x_gc` is the cylinder's pose in the part frame;
    /// `flipped`: the pair is (cylinder, part).
    ///
    /// A piece is tested (parry's contact, as a compound's) unless its bounding box is apart
    /// from the cylinder's or one of its face planes has the whole cylinder beyond the
    /// prediction distance: the pieces around the groove keep the band clear, so a cylinder
    /// in the groove is beyond their inner faces.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn cylinder_manifolds<M, C>(
        &self,
        dispatcher: &dyn PersistentQueryDispatcher<M, C>,
        x_gc: &GPose,
        cylinder: &Cylinder,
        flipped: bool,
        prediction: f64,
        manifolds: &mut Vec<ContactManifold<M, C>>,
        workspace: &mut Option<ContactManifoldsWorkspace>,
    ) where
        M: Default + Clone + Send + Sync,
        C: Default + Copy + Send + Sync,
    {
        // Across the groove, the part's own pieces and no surface.
        let with_surface = stands_in(x_gc);
        let (pieces, curves) = if with_surface {
            (&self.for_cylinder, 2)
        } else {
            (&self.across, 0)
        };
        let n = pieces.len() + curves;
        if !in_layout(manifolds, workspace, n, with_surface, flipped) {
            // From another layout (or nothing): start afresh.
            manifolds.clear();
            *workspace = None;
            for k in 0..n {
                let mut m = ContactManifold::new();
                let (id, pos) = match pieces.get(k) {
                    Some(p) => (k as u32, Some(p.pose)),
                    None => (SURFACE_MARK, None),
                };
                if flipped {
                    m.subshape2 = id;
                    m.set_subshape_pos2(pos);
                } else {
                    m.subshape1 = id;
                    m.set_subshape_pos1(pos);
                }
                manifolds.push(m);
            }
        }
        let x_cg = x_gc.inverse();
        let at = CylinderAt::of(cylinder, x_gc);
        let aabb = at.aabb().loosened(prediction);
        for (k, piece) in pieces.iter().enumerate() {
            let m = &mut manifolds[k];
            if !aabb.intersects(&piece.aabb) || at.clear_of(&piece.planes, prediction) {
                m.clear();
                continue;
            }
            // The pair in its own order: (cylinder, piece) or (piece, cylinder).
            let (pos12, g1, g2): (GPose, &dyn Shape, &dyn Shape) = if flipped {
                (x_cg * piece.pose, cylinder, &*piece.shape)
            } else {
                (piece.pose.inverse() * *x_gc, &*piece.shape, cylinder)
            };
            let _ = dispatcher
                .contact_manifold_convex_convex(&pos12, g1, g2, None, None, prediction, m);
        }
        if !with_surface {
            return;
        }
        // The surface: one point per end curve, its solver data carried over.
        let contacts = if aabb.intersects(&self.surface_box) {
            self.surface
                .cylinder_contacts(cylinder.radius, cylinder.half_height, x_gc, prediction)
        } else {
            [None, None]
        };
        for (e, contact) in contacts.iter().enumerate() {
            let m = &mut manifolds[pieces.len() + e];
            let data = m.points.first().map(|p| p.data).unwrap_or_default();
            m.points.clear();
            let Some(c) = contact else {
                continue;
            };
            let on_cylinder = x_cg * c.on_cylinder;
            let normal_c = x_cg.rotation * (-c.normal);
            let fid = PackedFeatureId::face(e as u32);
            let mut point = if flipped {
                m.local_n1 = normal_c;
                m.local_n2 = c.normal;
                TrackedContact::new(on_cylinder, c.on_surface, fid, fid, c.dist)
            } else {
                m.local_n1 = c.normal;
                m.local_n2 = normal_c;
                TrackedContact::new(c.on_surface, on_cylinder, fid, fid, c.dist)
            };
            point.data = data;
            m.points.push(point);
        }
    }
}

/// Whether a pair's manifolds are in a cylinder's layout: `n` of them, no compound
/// workspace, the last marked on the groove's side as the surface's (`with_surface`) or as
/// the last piece's.
fn in_layout<M, C>(
    manifolds: &[ContactManifold<M, C>],
    workspace: &Option<ContactManifoldsWorkspace>,
    n: usize,
    with_surface: bool,
    flipped: bool,
) -> bool {
    let mark = if with_surface {
        SURFACE_MARK
    } else {
        n as u32 - 1
    };
    workspace.is_none()
        && manifolds.len() == n
        && manifolds
            .last()
            .is_some_and(|m| (if flipped { m.subshape2 } else { m.subshape1 }) == mark)
}

// The grooved part answers every shape query as its pieces do.
impl RayCast for GrooveShape {
    fn cast_local_ray_and_get_normal(
        &self,
        ray: &Ray,
        max_time_of_impact: f64,
        solid: bool,
    ) -> Option<RayIntersection> {
        self.pieces
            .cast_local_ray_and_get_normal(ray, max_time_of_impact, solid)
    }
}

impl PointQuery for GrooveShape {
    fn project_local_point(&self, pt: DVec3, solid: bool) -> PointProjection {
        self.pieces.project_local_point(pt, solid)
    }

    fn project_local_point_and_get_feature(&self, pt: DVec3) -> (PointProjection, FeatureId) {
        self.pieces.project_local_point_and_get_feature(pt)
    }
}

impl Shape for GrooveShape {
    fn compute_local_aabb(&self) -> Aabb {
        self.pieces.compute_local_aabb()
    }

    fn compute_local_bounding_sphere(&self) -> BoundingSphere {
        self.pieces.compute_local_bounding_sphere()
    }

    fn clone_dyn(&self) -> Box<dyn Shape> {
        Box::new(self.clone())
    }

    fn scale_dyn(&self, _scale: DVec3, _num_subdivisions: u32) -> Option<Box<dyn Shape>> {
        // A scaled groove would need its surface scaled too; the simulator never scales.
        None
    }

    fn compute_aabb(&self, position: &GPose) -> Aabb {
        self.pieces.compute_aabb(position)
    }

    fn mass_properties(&self, density: f64) -> MassProperties {
        self.pieces.mass_properties(density)
    }

    fn shape_type(&self) -> ShapeType {
        ShapeType::Custom
    }

    fn as_typed_shape(&self) -> TypedShape<'_> {
        TypedShape::Custom(self)
    }

    fn ccd_thickness(&self) -> f64 {
        self.pieces.ccd_thickness()
    }

    fn ccd_angular_thickness(&self) -> f64 {
        self.pieces.ccd_angular_thickness()
    }

    fn as_composite_shape(&self) -> Option<&(dyn parry::shape::CompositeShape + Sync)> {
        self.pieces.as_composite_shape()
    }
}
