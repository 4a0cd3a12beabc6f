//! The simulator's collision shapes as triangle meshes and link primitives for the viewer:
//! the same [`PartShape`]s the simulator built its colliders from (so the replay draws what
//! collided), and the link capsules and the link-7 cylinder of the simulator's builder.

use anyhow::{Context, Result};
use nalgebra::{Point3, UnitQuaternion, Vector3};
use touchfit::geometry::ConvexMesh;
use touchfit::kinematics::dh_transform;
use touchfit::math::{Pose, DOF};
use touchfit::model::ArmModel;
use touchfit_sim::{LinkShapes, PartShape};

/// Sides of the prism drawn for a cylinder, and rings of the sphere drawn for a ball.
const ROUND: usize = 32;

/// A triangle mesh in a part's frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    /// Vertices (m).
    pub vertices: Vec<[f32; 3]>,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Appends a convex mesh placed by `x` (in the part frame).
    fn push(&mut self, m: &ConvexMesh, x: &Pose) {
        let base = self.vertices.len() as u32;
        for v in m.vertices() {
            let p = x * v;
            self.vertices.push([p.x as f32, p.y as f32, p.z as f32]);
        }
        for t in m.triangles() {
            self.triangles
                .push([base + t[0] as u32, base + t[1] as u32, base + t[2] as u32]);
        }
    }
}

/// The triangle mesh of a part shape (every piece, placed in the part frame).
pub fn part_mesh(shape: &PartShape, part: &str) -> Result<TriMesh> {
    let mut out = TriMesh::default();
    add_shape(&mut out, shape, &Pose::identity(), part)?;
    Ok(out)
}

fn add_shape(out: &mut TriMesh, shape: &PartShape, x: &Pose, part: &str) -> Result<()> {
    let mesh = |points: Vec<Point3<f64>>| {
        ConvexMesh::from_points(part, &points)
            .with_context(|| format!("part {part}: cannot mesh its shape for the replay"))
    };
    match shape {
        PartShape::Cuboid { half_extents: h } => out.push(
            &ConvexMesh::cuboid(part, &Vector3::from(*h))
                .with_context(|| format!("part {part}: cannot mesh its box"))?,
            x,
        ),
        PartShape::Cylinder {
            radius,
            half_height,
        } => {
            let mut pts = Vec::with_capacity(2 * ROUND);
            for k in 0..ROUND {
                let phi = std::f64::consts::TAU * k as f64 / ROUND as f64;
                for z in [-half_height, *half_height] {
                    pts.push(Point3::new(radius * phi.cos(), radius * phi.sin(), z));
                }
            }
            out.push(&mesh(pts)?, x);
        }
        PartShape::Ball { radius } => {
            let mut pts = vec![
                Point3::new(0.0, 0.0, *radius),
                Point3::new(0.0, 0.0, -radius),
            ];
            for i in 1..ROUND / 2 {
                let theta = std::f64::consts::PI * i as f64 / (ROUND / 2) as f64;
                for k in 0..ROUND {
                    let phi = std::f64::consts::TAU * k as f64 / ROUND as f64;
                    pts.push(Point3::new(
                        radius * theta.sin() * phi.cos(),
                        radius * theta.sin() * phi.sin(),
                        radius * theta.cos(),
                    ));
                }
            }
            out.push(&mesh(pts)?, x);
        }
        PartShape::ConvexHull { points } => {
            out.push(&mesh(points.iter().map(|p| Point3::from(*p)).collect())?, x);
        }
        PartShape::Compound { pieces } | PartShape::Groove { pieces, .. } => {
            for (k, (xp, s)) in pieces.iter().enumerate() {
                add_shape(out, s, &(x * xp), &format!("{part} piece {k}"))?;
            }
        }
    }
    Ok(())
}

/// A link's collision primitive in its DH frame, as the simulator builds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LinkPrimitive {
    /// A capsule from the frame's origin along `rotation * z` for `length` (a ball when the
    /// length is 0).
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Length of the segment between the two cap centres (m).
        length: f64,
        /// Turns z onto the segment.
        rotation: UnitQuaternion<f64>,
    },
    /// A cylinder about `centre` along `rotation * z` (link 7).
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
        /// Centre (m).
        centre: Vector3<f64>,
        /// Turns z onto the axis.
        rotation: UnitQuaternion<f64>,
    },
}

/// Link `i`'s (0-based) primitive: from the origin of DH frame i-1, seen from frame i, to
/// frame i's origin, as in the simulator's `link_collider`; `None` for a zero radius.
#[must_use]
pub fn link_primitive(model: &ArmModel, links: &LinkShapes, i: usize) -> Option<LinkPrimitive> {
    let r = links.radius[i];
    if r <= 0.0 {
        return None;
    }
    let dh = &model.dh[i];
    let c = dh_transform(dh.a, dh.alpha, dh.d, 0.0).to_pose();
    let a = c.inverse().translation.vector;
    let towards = |v: &Vector3<f64>| {
        UnitQuaternion::rotation_between(&Vector3::z(), v)
            // Antiparallel to z: any half turn about x.
            .unwrap_or_else(|| UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0))
    };
    if i == DOF - 1 {
        let len = a.norm().max(1e-3);
        let axis = if a.norm() > 1e-9 {
            a / a.norm()
        } else {
            -Vector3::z()
        };
        Some(LinkPrimitive::Cylinder {
            radius: r,
            length: len,
            centre: axis * len / 2.0,
            rotation: towards(&axis),
        })
    } else if a.norm() < 1e-6 {
        Some(LinkPrimitive::Capsule {
            radius: r,
            length: 0.0,
            rotation: UnitQuaternion::identity(),
        })
    } else {
        Some(LinkPrimitive::Capsule {
            radius: r,
            length: a.norm(),
            rotation: towards(&a),
        })
    }
}
