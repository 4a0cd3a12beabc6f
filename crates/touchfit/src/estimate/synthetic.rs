//! Synthetic contact data from a known pose, for tests, examples and `touchfit bench`.
//!
//! The mesh scenario: B is a box on the table, A a faceted cylinder held by the gripper.
//! Three exploratory moves, each an 8 cm slide with the rim of A's tilted, turning
//! cylinder on one face of B (top, +x side, +y side), together determine all 6 DOFs of B
//! (the top face fixes height and tilt, the two sides the position in the table plane and
//! the rotation about the table normal). Every pose puts a vertex of A exactly on the face
//! (support point of A against the face normal, the contact well inside the face); then
//! end-effector noise is applied.

use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::geometry::{ConvexMesh, GeometryError};
use crate::math::Pose;

/// A convex faceted cylinder about its own z axis, centred on the origin: `segments`
/// vertices on each rim (2 * segments vertices).
pub fn cylinder_mesh(
    name: &str,
    radius: f64,
    half_length: f64,
    segments: usize,
) -> Result<ConvexMesh, GeometryError> {
    let mut pts = Vec::with_capacity(2 * segments);
    for z in [-half_length, half_length] {
        for k in 0..segments {
            let a = std::f64::consts::TAU * k as f64 / segments as f64;
            pts.push(Point3::new(radius * a.cos(), radius * a.sin(), z));
        }
    }
    ConvexMesh::from_points(name, &pts)
}

/// The synthetic exploratory moves of the mesh scenario.
#[derive(Debug, Clone)]
pub struct MeshSlides {
    /// Held part A (faceted cylinder, 2 cm radius, 10 cm long).
    pub mesh_a: ConvexMesh,
    /// Static part B (box 20 x 12 x 8 cm).
    pub mesh_b: ConvexMesh,
    /// The grasp: A's centre 12 cm along the tool-plate z axis.
    pub x_ea: Pose,
    /// The true pose of B.
    pub x_wb: Pose,
    /// Sampled (noisy) end-effector poses, the three slides one after the other.
    pub x_we: Vec<Pose>,
}

/// Makes `count` poses (split over the three slides) with end-effector noise of `noise_m`
/// (m, per axis) and `noise_rad` (rad, per axis), from `seed`. `segments` sets A's mesh
/// (2 * segments vertices; 100 gives the ~200-vertex meshes of the benchmarks).
pub fn mesh_slides(
    count: usize,
    segments: usize,
    noise_m: f64,
    noise_rad: f64,
    seed: u64,
) -> Result<MeshSlides, GeometryError> {
    let half = Vector3::new(0.1, 0.06, 0.04);
    let mesh_b = ConvexMesh::cuboid("B", &half)?;
    let mesh_a = cylinder_mesh("A", 0.02, 0.05, segments.max(3))?;
    let x_ea = Pose::from_parts(
        Translation3::new(0.0, 0.0, 0.12),
        UnitQuaternion::identity(),
    );
    let x_wb = Pose::from_parts(
        Translation3::new(0.5, 0.05, 0.04),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.2),
    );
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let nt = Normal::new(0.0, noise_m.max(0.0)).expect("finite sigma");
    let nr = Normal::new(0.0, noise_rad.max(0.0)).expect("finite sigma");
    // (face normal, two tangents, face offset) in B's frame.
    let faces = [
        (Vector3::z(), Vector3::x(), Vector3::y(), half.z),
        (Vector3::x(), Vector3::y(), Vector3::z(), half.x),
        (Vector3::y(), Vector3::x(), Vector3::z(), half.y),
    ];
    let mut x_we = Vec::with_capacity(count);
    for i in 0..count {
        let slide = (i * 3) / count.max(1);
        let start = slide * count / 3;
        let len = ((slide + 1) * count / 3 - start).max(2);
        let s = (i - start) as f64 / (len - 1) as f64;
        let (n, t1, t2, off) = faces[slide.min(2)];
        // The contact point: 8 cm along t1, a +-1 cm wave along t2 (inside every face).
        let side = if slide == 0 { 0.015 } else { 0.01 };
        let c_b = n * off + t1 * (0.08 * s - 0.04) + t2 * (side * (9.0 * s).sin());
        // A's axis tilted 20 deg from the face normal (the rim touches), turning about it.
        let tilt = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(t2), 0.35);
        let spin = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(n), 0.6 * s);
        let r_ba = spin
            * tilt
            * UnitQuaternion::rotation_between(&Vector3::z(), &n)
                .unwrap_or_else(UnitQuaternion::identity);
        // The vertex of A farthest along -n touches the face at c_b.
        let dir_a = r_ba.inverse() * (-n);
        let s_a = mesh_a.support_point(&dir_a);
        let t_ba = c_b - r_ba * s_a.coords;
        let x_ba = Pose::from_parts(Translation3::from(t_ba), r_ba);
        let x_wa = x_wb * x_ba;
        let noise = Pose::from_parts(
            Translation3::new(
                nt.sample(&mut rng),
                nt.sample(&mut rng),
                nt.sample(&mut rng),
            ),
            UnitQuaternion::from_scaled_axis(Vector3::new(
                nr.sample(&mut rng),
                nr.sample(&mut rng),
                nr.sample(&mut rng),
            )),
        );
        x_we.push(noise * x_wa * x_ea.inverse());
    }
    Ok(MeshSlides {
        mesh_a,
        mesh_b,
        x_ea,
        x_wb,
        x_we,
    })
}
