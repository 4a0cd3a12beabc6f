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

use parry::bounding_volume::{Aabb, BoundingSphere, BoundingVolume};
use parry::mass_properties::MassProperties;
use parry::query::{
    ClosestPoints, Contact, ContactManifold, ContactManifoldsWorkspace, DefaultQueryDispatcher,
    NonlinearRigidMotion, PersistentQueryDispatcher, PointProjection, PointQuery, QueryDispatcher,
    Ray, RayCast, RayIntersection, ShapeCastHit, ShapeCastOptions, ShapeDistance,
    ShapeIntersection, TrackedContact, Unsupported,
};
use parry::shape::{
    Compound, Cylinder, FeatureId, PackedFeatureId, Shape, ShapeType, SharedShape, TypedShape,
};
use rapier3d_f64::glamx::{DVec2, DVec3};
use rapier3d_f64::math::Pose as GPose;
use rapier3d_f64::parry;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// The exact surface of a groove in its part's frame: the part frame's z axis is the
/// groove's axis, the groove opens towards +y (its floor is the line y = -`radius`), and it
/// runs from z = `z_min` to z = `z_max`. The surface is the part of the cylinder of
/// `radius` within `lip_angle` of the floor, seen from the axis; above that, up to the
/// lips, the pieces not in `replaced` are the groove's wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GrooveSurface {
    /// Radius of the groove (m).
    pub radius: f64,
    /// Width of the band of the wall behind the surface (m): the surface holds a cylinder's
    /// point up to this deep in the wall; the pieces around the groove keep this clear of
    /// it and meet a point deeper.
    pub band: f64,
    /// Start of the groove along the axis (m, part frame).
    pub z_min: f64,
    /// End of the groove along the axis (m, part frame).
    pub z_max: f64,
    /// Half-angle of the surface about the floor (rad, in (0, pi/2)): a point of the
    /// groove's wall at an angle from the floor (seen from the axis) up to this is the
    /// exact surface's.
    pub lip_angle: f64,
    /// The pieces of the part that the surface replaces for a cylinder (indices into the
    /// part's pieces): the facets of the groove's wall below `lip_angle` and any piece that
    /// only those facets cover (the cradle's floor, tangent to the groove's floor line).
    pub replaced: Vec<usize>,
}

impl GrooveSurface {
    /// Why the surface is not usable with `pieces` pieces (`None`: it is).
    #[must_use]
    pub fn fault(&self, pieces: usize) -> Option<String> {
        let finite = [
            self.radius,
            self.band,
            self.z_min,
            self.z_max,
            self.lip_angle,
        ]
        .iter()
        .all(|v| v.is_finite());
        if !finite {
            return Some(
                "the groove's radius, band, z_min, z_max and lip_angle must be finite".into(),
            );
        }
        if self.radius <= 0.0 || self.band <= 0.0 {
            return Some(format!(
                "groove radius {} and band {} must be positive",
                self.radius, self.band
            ));
        }
        if self.z_min >= self.z_max {
            return Some(format!(
                "groove z_min {} is not below z_max {}",
                self.z_min, self.z_max
            ));
        }
        if !(self.lip_angle > 0.0 && self.lip_angle < std::f64::consts::FRAC_PI_2) {
            return Some(format!(
                "groove lip_angle {} is not in (0, pi/2)",
                self.lip_angle
            ));
        }
        if let Some(i) = self.replaced.iter().find(|&&i| i >= pieces) {
            return Some(format!(
                "replaced piece {i} is not one of the part's {pieces} pieces"
            ));
        }
        None
    }

    /// The contacts of a cylinder (parry's: axis along its own y, `half_height` either side
    /// of its origin) at pose `x_gc` in the groove's frame with the surface, within
    /// `prediction` (m): the deepest point of each end of the cylinder's stretch within the
    /// groove's length, when it lies on the surface's sector and band. None when the
    /// cylinder's axis is more than 60 degrees off the groove's ([`MIN_AXIS_COS`]).
    #[must_use]
    pub fn cylinder_contacts(
        &self,
        radius: f64,
        half_height: f64,
        x_gc: &GPose,
        prediction: f64,
    ) -> [Option<SurfaceContact>; 2] {
        let Some(curves) = end_curves(self.z_min, self.z_max, radius, half_height, x_gc) else {
            return [None, None];
        };
        let cos_lip = self.lip_angle.cos();
        curves.map(|c| {
            c.and_then(|c| c.farthest())
                .and_then(|p| self.contact_at(p, p.x.hypot(p.y), cos_lip, prediction))
        })
    }

    /// The contact of an end curve's point `p` farthest from the axis (at `rho` from it), if
    /// it lies on the surface's sector and within `prediction` of the surface.
    fn contact_at(
        &self,
        p: DVec3,
        rho: f64,
        cos_lip: f64,
        prediction: f64,
    ) -> Option<SurfaceContact> {
        // A pose gone non-finite gets no contact.
        if !rho.is_finite() || rho < 1e-12 {
            return None;
        }
        // The direction from the axis to the point, into the wall.
        let out = DVec3::new(p.x / rho, p.y / rho, 0.0);
        if -out.y < cos_lip {
            return None;
        }
        // Deeper than the band, the point is through the wall, beside the groove or beyond
        // the part: the pieces around the groove meet it.
        let dist = self.radius - rho;
        if dist > prediction || dist < -self.band {
            return None;
        }
        Some(SurfaceContact {
            on_surface: DVec3::new(out.x * self.radius, out.y * self.radius, p.z),
            on_cylinder: p,
            normal: -out,
            dist,
        })
    }
}

/// One contact of a cylinder with a groove's surface, in the groove's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceContact {
    /// The point of the surface (on the groove's cylinder, at the contact's z).
    pub on_surface: DVec3,
    /// The point of the cylinder (its farthest from the axis on the end curve).
    pub on_cylinder: DVec3,
    /// The surface's normal out of the part, into the groove (towards the axis).
    pub normal: DVec3,
    /// Signed distance along `normal` from the surface to the cylinder's point (m; negative
    /// when the cylinder is in the wall).
    pub dist: f64,
}

/// The cylinder's axis must be within acos of this of the groove's for the surface to
/// stand in (60 degrees).
pub const MIN_AXIS_COS: f64 = 0.5;

/// Whether the surface stands in for a cylinder at `x_gc` in the groove's frame: its axis
/// (parry's cylinder's y) within 60 degrees of the groove's (z).
fn stands_in(x_gc: &GPose) -> bool {
    (x_gc.rotation * DVec3::Y).z.abs() >= MIN_AXIS_COS
}

/// A closed curve, `centre + u cos t + v sin t`: an end disk's rim (`u`, `v` the cylinder's
/// radial axes times its radius) or the cylinder's section by a plane z = const.
#[derive(Debug, Clone, Copy)]
struct Curve {
    centre: DVec3,
    u: DVec3,
    v: DVec3,
}

/// One end of the stretch of the cylinder within the groove's length: the cylinder's own end
/// disk there and the groove's end plane there. The stretch's points farthest from the axis
/// are on the rim of that disk within the groove's length or on the plane's section within
/// the cylinder's length (or where the two cross).
#[derive(Debug, Clone, Copy)]
struct StretchEnd {
    rim: Curve,
    section: Curve,
    /// The plane's z.
    plane: f64,
    /// The groove's length (z_min, z_max) and the cylinder's centre, axis and half height.
    z: (f64, f64),
    centre: DVec3,
    axis: DVec3,
    half_height: f64,
}

/// The two ends of the stretch of the cylinder whose axis lies in z_min..z_max (both `None`
/// when the stretch is empty); `None` when the axis is too steep.
fn end_curves(
    z_min: f64,
    z_max: f64,
    radius: f64,
    half_height: f64,
    x_gc: &GPose,
) -> Option<[Option<StretchEnd>; 2]> {
    let a = x_gc.rotation * DVec3::Y;
    if a.z.abs() < MIN_AXIS_COS {
        return None;
    }
    let u = x_gc.rotation * DVec3::X;
    let v = x_gc.rotation * DVec3::Z;
    let c = x_gc.translation;
    // The axis parameters (from the centre) at the groove's two end planes, in order.
    let (mut s_a, mut s_b) = ((z_min - c.z) / a.z, (z_max - c.z) / a.z);
    let (mut z_a, mut z_b) = (z_min, z_max);
    if s_a > s_b {
        std::mem::swap(&mut s_a, &mut s_b);
        std::mem::swap(&mut z_a, &mut z_b);
    }
    if s_a.max(-half_height) > s_b.min(half_height) {
        return Some([None, None]);
    }
    // A section by z = const: each radial direction slid along the axis back into the plane.
    let (su, sv) = (u - a * (u.z / a.z), v - a * (v.z / a.z));
    let end = |s_end: f64, s_plane: f64, plane: f64| StretchEnd {
        rim: Curve {
            centre: c + a * s_end,
            u: u * radius,
            v: v * radius,
        },
        section: Curve {
            centre: c + a * s_plane,
            u: su * radius,
            v: sv * radius,
        },
        plane,
        z: (z_min, z_max),
        centre: c,
        axis: a,
        half_height,
    };
    Some([
        Some(end(-half_height, s_a, z_a)),
        Some(end(half_height, s_b, z_b)),
    ])
}

impl StretchEnd {
    /// The stretch's point farthest from the axis at this end: the best of the rim's
    /// farthest point (if within the groove's length), the section's (if within the
    /// cylinder's) and the points where the rim crosses the plane.
    fn farthest(&self) -> Option<DVec3> {
        const EPS: f64 = 1e-9;
        let rho = |p: &DVec3| p.x.hypot(p.y);
        let mut best: Option<DVec3> = None;
        let mut offer = |p: DVec3| {
            if best.is_none_or(|b| rho(&p) > rho(&b)) {
                best = Some(p);
            }
        };
        // The rim, unless wholly outside the groove's length; the section, unless wholly
        // beyond the cylinder's ends.
        let rim_reach = self.rim.u.z.hypot(self.rim.v.z);
        let z = self.rim.centre.z;
        if z + rim_reach >= self.z.0 && z - rim_reach <= self.z.1 {
            let p = self.rim.farthest_from_axis();
            if (self.z.0 - EPS..=self.z.1 + EPS).contains(&p.z) {
                offer(p);
            }
        }
        let s = (self.section.centre - self.centre).dot(self.axis);
        let section_reach = self
            .section
            .u
            .dot(self.axis)
            .hypot(self.section.v.dot(self.axis));
        if (s.abs() - section_reach) <= self.half_height {
            let q = self.section.farthest_from_axis();
            if (q - self.centre).dot(self.axis).abs() <= self.half_height + EPS {
                offer(q);
            }
        }
        // The rim crosses z = plane where A cos t + B sin t = C.
        let (aa, bb) = (self.rim.u.z, self.rim.v.z);
        let cc = self.plane - self.rim.centre.z;
        let m = aa.hypot(bb);
        if m > 0.0 && cc.abs() <= m {
            let (phase, spread) = (bb.atan2(aa), (cc / m).acos());
            for t in [phase + spread, phase - spread] {
                let (s, c) = t.sin_cos();
                offer(self.rim.centre + self.rim.u * c + self.rim.v * s);
            }
        }
        best
    }
}

impl Curve {
    /// The point of the curve farthest from the z axis. The squared distance h(t) is a
    /// trigonometric quadratic with at most two maxima a turn: each of 16 samples above both
    /// its neighbours brackets one with a neighbour (by the sign of h'), which Newton's
    /// method safeguarded by bisection refines; the larger is kept.
    fn farthest_from_axis(&self) -> DVec3 {
        let pc = DVec2::new(self.centre.x, self.centre.y);
        let pu = DVec2::new(self.u.x, self.u.y);
        let pv = DVec2::new(self.v.x, self.v.y);
        // h = |pc|^2 + 2A cos t + 2B sin t + |pu|^2 cos^2 t + |pv|^2 sin^2 t + 2C sin t cos t.
        let (aa, bb, cc) = (pc.dot(pu), pc.dot(pv), pu.dot(pv));
        let d = pv.length_squared() - pu.length_squared();
        let h = |s: f64, c: f64| (pc + pu * c + pv * s).length_squared();
        // h' and h'' at t.
        let slope = |t: f64| {
            let (s, c) = t.sin_cos();
            let (s2, c2) = (2.0 * s * c, c * c - s * s);
            (
                -2.0 * aa * s + 2.0 * bb * c + d * s2 + 2.0 * cc * c2,
                -2.0 * aa * c - 2.0 * bb * s + 2.0 * d * c2 - 4.0 * cc * s2,
            )
        };
        const SAMPLES: usize = 16;
        let step = TAU / SAMPLES as f64;
        // cos and sin of the samples by rotation.
        let (sd, cd) = step.sin_cos();
        let mut hs = [0.0; SAMPLES];
        let (mut s, mut c) = (0.0, 1.0);
        for hk in &mut hs {
            *hk = h(s, c);
            (s, c) = (s * cd + c * sd, c * cd - s * sd);
        }
        let mut best = (0.0, f64::NEG_INFINITY);
        for k in 0..SAMPLES {
            let (before, after) = (hs[(k + SAMPLES - 1) % SAMPLES], hs[(k + 1) % SAMPLES]);
            if hs[k] < before || hs[k] < after {
                continue;
            }
            let t0 = step * k as f64;
            let (g0, _) = slope(t0);
            // h' > 0 at the sample: the maximum is after it.
            let (mut lo, mut hi) = if g0 > 0.0 {
                (t0, t0 + step)
            } else {
                (t0 - step, t0)
            };
            let mut t = t0;
            for _ in 0..40 {
                let (g1, g2) = slope(t);
                if g1 > 0.0 {
                    lo = t;
                } else {
                    hi = t;
                }
                let newton = t - g1 / g2;
                let next = if g2 < 0.0 && newton > lo && newton < hi {
                    newton
                } else {
                    (lo + hi) / 2.0
                };
                let done = (next - t).abs() < 1e-13;
                t = next;
                if done || hi - lo < 1e-13 {
                    break;
                }
            }
            let (s, c) = t.sin_cos();
            let ht = h(s, c);
            if ht > best.1 {
                best = (t, ht);
            }
        }
        let (s, c) = best.0.sin_cos();
        self.centre + self.u * c + self.v * s
    }
}

/// A part with a groove as a parry shape: the pieces (a compound, what every shape meets)
/// and, for a cylinder, the groove's exact surface with the pieces it meets besides it.
/// Built by [`groove_shape`]; only [`GrooveDispatcher`] knows the surface, every other
/// query sees the compound.
#[derive(Clone)]
pub(crate) struct GrooveShape {
    pieces: Compound,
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
struct CylinderAt {
    centre: DVec3,
    axis: DVec3,
    radius: f64,
    half_height: f64,
}

impl CylinderAt {
    fn of(cylinder: &Cylinder, x: &GPose) -> CylinderAt {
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
    fn aabb(&self) -> Aabb {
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
    fn cylinder_manifolds<M, C>(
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
            let _ = if flipped {
                dispatcher.contact_manifold_convex_convex(
                    &(x_cg * piece.pose),
                    cylinder,
                    &*piece.shape,
                    None,
                    None,
                    prediction,
                    m,
                )
            } else {
                dispatcher.contact_manifold_convex_convex(
                    &(piece.pose.inverse() * *x_gc),
                    &*piece.shape,
                    cylinder,
                    None,
                    None,
                    prediction,
                    m,
                )
            };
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

#[cfg(test)]
mod tests;
