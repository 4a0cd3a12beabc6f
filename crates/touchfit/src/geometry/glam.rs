//! The glam/glamx boundary: the only module that names parry's glam types.
//!
//! parry3d-f64 0.31 speaks glamx (`DVec3`, `DQuat`, `DPose3`); touchfit speaks nalgebra.
//! Everything here converts at the edge and exposes nalgebra types to the rest of the
//! crate: a point cloud that parry's GJK and EPA can query, and one call that runs them.

use crate::math::Pose;
use nalgebra::{Point3, Vector3};
use parry3d_f64::math::{Pose as GPose, Rot3 as GRot, Vector as GVec};
use parry3d_f64::query::epa::EPA;
use parry3d_f64::query::gjk::{self, CsoPoint, GJKResult, VoronoiSimplex};
use parry3d_f64::shape::SupportMap;

fn to_glam(v: &Vector3<f64>) -> GVec {
    GVec::new(v.x, v.y, v.z)
}

fn from_glam(v: GVec) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

fn pose_to_glam(x: &Pose) -> GPose {
    let q = x.rotation.quaternion();
    GPose::from_parts(
        to_glam(&x.translation.vector),
        GRot::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

/// A convex point cloud (a mesh's vertices in its own frame) as a parry support map.
#[derive(Debug, Clone)]
pub(crate) struct GlamCloud {
    pts: Vec<GVec>,
}

impl GlamCloud {
    /// The cloud of `points` (must be non-empty).
    pub fn new(points: &[Point3<f64>]) -> GlamCloud {
        GlamCloud {
            pts: points.iter().map(|p| to_glam(&p.coords)).collect(),
        }
    }
}

impl SupportMap for GlamCloud {
    fn local_support_point(&self, dir: GVec) -> GVec {
        // Linear scan: meshes here have at most a few thousand vertices and GJK/EPA call
        // this a few dozen times per query.
        let mut best = self.pts[0];
        let mut bd = best.dot(dir);
        for p in &self.pts[1..] {
            let d = p.dot(dir);
            if d > bd {
                bd = d;
                best = *p;
            }
        }
        best
    }
}

/// What parry's GJK (then EPA) said about two placed clouds, in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum GjkEpa {
    /// GJK found closest points: unit direction from A to B and the distance.
    Apart {
        /// Unit direction from A's closest point to B's.
        direction: Vector3<f64>,
        /// Distance reported by GJK (may be ~0 or slightly negative when touching).
        distance: f64,
    },
    /// GJK found an intersection and EPA a contact: A's outward contact normal and the
    /// penetration depth.
    Overlap {
        /// Unit normal (world), outward from A towards B.
        normal: Vector3<f64>,
        /// Depth reported by EPA (positive = penetration).
        depth: f64,
    },
    /// GJK or EPA gave no usable answer.
    Failed(&'static str),
}

/// Runs GJK on A at `x_wa` and B at `x_wb`, then EPA if GJK reports an intersection.
pub(crate) fn gjk_epa(a: &GlamCloud, x_wa: &Pose, b: &GlamCloud, x_wb: &Pose) -> GjkEpa {
    let x_ab = x_wa.inverse() * x_wb;
    let pos12 = pose_to_glam(&x_ab);
    let to_world = |v: GVec| x_wa.rotation * from_glam(v);
    let dir = pos12.translation.try_normalize().unwrap_or(GVec::X);
    let mut simplex = VoronoiSimplex::new();
    simplex.reset(CsoPoint::from_shapes(&pos12, a, b, dir));
    match gjk::closest_points(&pos12, a, b, f64::MAX, true, &mut simplex) {
        GJKResult::ClosestPoints(p1, p2, n) => {
            let d = (p2 - p1).dot(n);
            if !d.is_finite() || !n.is_finite() {
                return GjkEpa::Failed("GJK returned non-finite closest points");
            }
            GjkEpa::Apart {
                direction: to_world(n),
                distance: d,
            }
        }
        GJKResult::Intersection => {
            let mut epa = EPA::new();
            match epa.closest_points(&pos12, a, b, &simplex) {
                Some((p1, p2, n)) if n.is_finite() && p1.is_finite() && p2.is_finite() => {
                    GjkEpa::Overlap {
                        normal: to_world(n),
                        depth: -(p2 - p1).dot(n),
                    }
                }
                _ => GjkEpa::Failed("EPA found no contact"),
            }
        }
        GJKResult::NoIntersection(_) => {
            GjkEpa::Failed("GJK reported no intersection without points")
        }
        GJKResult::Proximity(_) => GjkEpa::Failed("GJK reported proximity without points"),
    }
}
