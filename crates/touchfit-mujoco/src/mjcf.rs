//! A [`Scene`] as an MJCF model: the same arm, parts, table and contact settings the rapier
//! backend builds, in MuJoCo's XML.
//!
//! - The arm is a chain of bodies `link1`..`link7`, body i's frame being DH frame i at q = 0
//!   (`Rz(theta_offset) C_i` in frame i-1, `C_i` the link's fixed DH transform). Joint i turns
//!   about z of frame i-1: in body i's frame that is the axis `C_i^-1 z` through the origin of
//!   frame i-1, so MuJoCo's hinge angle is the DH joint angle q (see [`body_of_link`]).
//! - Each link carries the model's mass, centre of mass and inertia; link 7 also carries the
//!   held part's mass as a point at A's origin (a realistic plant's offset centre of mass),
//!   combined exactly by the parallel-axis theorem, as the rapier backend adds it.
//! - Joint damping and armature from the model and the scene, a realistic plant's viscous
//!   friction on top and its static friction as MuJoCo's `frictionloss` (the engine backend
//!   follows the Stribeck curve tick by tick), joint limits when the plant enforces stops.
//! - Collision shapes as in the rapier backend: a capsule from the origin of frame i-1 to frame
//!   i per link (a ball where they coincide; link 7 a cylinder ending flush with the tool
//!   plate), the held part's shape on link 7 at `x_ea`, B's convex pieces as meshes (MuJoCo
//!   collides a mesh as its convex hull) at their true pose, the 10 cm table slab. A part's
//!   cylinder is a prism of [`CYLINDER_SIDES`] sides (see [`prism`]).
//! - Contacts only between the arm's side (links, A) and the obstacles' side (B, table), by
//!   contype/conaffinity bits, as the rapier backend turns self-contacts off.
//!
//! After A's release ([`released_mjcf`]) the same world has A as a free body (MuJoCo's
//! `freejoint`) with the mass properties every engine gives it
//! ([`touchfit_sim::ReleasedBody`]), colliding with the links, B and the table, and link 7
//! without A's mass.
//!
//! Mesh vertices are written in the body frame they belong to (the world for B, link 7 for A)
//! and the mesh geoms carry no pose, so MuJoCo's re-centring of meshes on their inertial frame
//! cannot move them.

use crate::error::MujocoError;
use nalgebra::{Matrix3, Point3, UnitQuaternion, Vector3};
use std::fmt::Write as _;
use touchfit::kinematics::dh_transform;
use touchfit::math::{Pose, DOF};
use touchfit_sim::{ArmBody, Obstacle, PartShape, ReleasedBody, Scene};

/// An MJCF document and what each of its collision geoms is.
#[derive(Debug, Clone, PartialEq)]
pub struct Mjcf {
    /// The XML text.
    pub xml: String,
    /// Every collision geom's name and owner, in document order.
    pub geoms: Vec<(String, GeomOwner)>,
    /// The control period (s).
    pub period: f64,
}

/// Which side of a contact a geom belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeomOwner {
    /// A link or the held part.
    Arm(ArmBody),
    /// A fixed part or the table.
    Obstacle(Obstacle),
    /// The held part after its release: the arm's side against the obstacles, an obstacle
    /// ([`Obstacle::Held`]) against the links.
    Released,
}

/// The solver's options. Friction on the elliptic cone with `impratio` 10 (friction 10 times
/// harder than the normal direction), MuJoCo's advice against slip: its friction is a soft
/// constraint, and on the default pyramidal cone at impratio 1 a part well inside its friction
/// cone creeps (a cube on a 15 deg slope at friction 0.3: 2.3 mm/s; here 0.008 mm/s; rapier's
/// friction, a hard Coulomb bound: none; test
/// `a_part_on_a_slope_stays_or_slides_as_coulombs_law_says_in_both_engines`).
const SOLVER: &str = r#"integrator="Euler" cone="elliptic" impratio="10""#;

/// Sides of the prism a part's cylinder is written as. MuJoCo collides a cylinder with a mesh
/// by its general convex routine, a mesh with a mesh by its polytope one: the cradle task's
/// cylinder let go on the groove's top edge, its bottom 0.5 mm from the back wall, was kicked
/// 7-11 mm along the groove as a MuJoCo cylinder (rapier's moves 0.1 mm), at most 0.4 mm as
/// the prism (test `a_cylinder_let_go_on_the_groove_edge_falls_in_without_leaving_the_back_wall`).
/// At 96 sides the prism is within 0.011 mm of a 41 mm cylinder (see [`prism`]).
pub const CYLINDER_SIDES: usize = 96;

/// The vertices of a prism of [`CYLINDER_SIDES`] sides standing in for a cylinder of `radius`
/// and `half_height` along z: its vertices `radius * 2 / (1 + cos(pi / n))` from the axis, so
/// that the vertices lie outside the cylinder and the middles of the flats inside by the same
/// `radius (1 - cos(pi / n)) / (1 + cos(pi / n))`.
#[must_use]
pub fn prism(radius: f64, half_height: f64) -> Vec<Point3<f64>> {
    let n = CYLINDER_SIDES;
    let c = (std::f64::consts::PI / n as f64).cos();
    let r = radius * 2.0 / (1.0 + c);
    [-half_height, half_height]
        .iter()
        .flat_map(|&z| {
            (0..n).map(move |i| {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                Point3::new(r * t.cos(), r * t.sin(), z)
            })
        })
        .collect()
}

/// Contact softness of every geom: MuJoCo's time constant may not be below two physics steps
/// (it is clamped there), so it is set to exactly that, critically damped; the impedance
/// rises from 0.95 to 0.99 over the first 0.5 mm of penetration.
const SOLIMP: &str = "0.95 0.99 0.0005 0.5 2";

/// Impedance of the joints' dry friction (see [`joint_xml`]).
const FRICTION_SOLIMP: &str = "0.9999 0.9999 0.001 0.5 2";

/// The physics step (s).
fn period_step(scene: &Scene) -> f64 {
    1.0 / scene.arm.control.control_rate_hz / scene.physics.substeps as f64
}

/// Collision bits: arm geoms collide with obstacle geoms only.
const ARM_BITS: &str = r#"contype="1" conaffinity="0""#;
const OBSTACLE_BITS: &str = r#"contype="0" conaffinity="1""#;
/// The released part collides with both sides.
const RELEASED_BITS: &str = r#"contype="1" conaffinity="1""#;

/// Where the held part is in the document.
#[derive(Clone, Copy)]
enum HeldAs<'a> {
    /// On link 7 at `x_ea`, its mass in link 7's.
    OnLink7,
    /// A free body at this world pose, with these mass properties.
    Free(&'a Pose, &'a ReleasedBody),
}

/// Builds the MJCF of `scene`'s physical world (under a plant draw, the drawn arm and grasp:
/// [`Scene::physical`]).
pub fn scene_mjcf(scene: &Scene) -> Result<Mjcf, MujocoError> {
    document(scene, HeldAs::OnLink7)
}

/// The MJCF of `scene`'s physical world after the release of the held part: A a free body
/// named `released` (joint `released`) at the world pose `x_wa`, with the mass properties
/// `body` in A's frame; link 7 without A's mass.
pub fn released_mjcf(scene: &Scene, x_wa: &Pose, body: &ReleasedBody) -> Result<Mjcf, MujocoError> {
    document(scene, HeldAs::Free(x_wa, body))
}

fn document(scene: &Scene, held: HeldAs<'_>) -> Result<Mjcf, MujocoError> {
    let scene = scene.physical();
    check(&scene)?;
    let period = 1.0 / scene.arm.control.control_rate_hz;
    let dt = period_step(&scene);
    let mut w = Writer::default();
    let _ = writeln!(w.xml, r#"<mujoco model="touchfit">"#);
    let _ = writeln!(
        w.xml,
        r#"  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>"#
    );
    let _ = writeln!(
        w.xml,
        r#"  <option timestep="{}" gravity="0 0 {}" {SOLVER}/>"#,
        num(dt),
        num(-scene.physics.gravity)
    );
    let _ = writeln!(
        w.xml,
        r#"  <default><geom condim="3" friction="{} 0 0" solref="{} 1" solimp="{SOLIMP}" margin="0"/></default>"#,
        num(scene.friction),
        num(2.0 * dt)
    );
    let body = arm_xml(&scene, &mut w, held)?;
    let mut world = world_geoms(&scene, &mut w)?;
    if let (HeldAs::Free(x_wa, b), Some(h)) = (held, &scene.held) {
        released_body(&mut w, &mut world, x_wa, b, &h.shape)?;
    }
    let _ = writeln!(w.xml, "  <asset>\n{}  </asset>", w.assets);
    let _ = writeln!(w.xml, "  <worldbody>\n{world}{body}  </worldbody>");
    let _ = writeln!(w.xml, "</mujoco>");
    Ok(Mjcf {
        xml: w.xml,
        geoms: w.geoms,
        period,
    })
}

/// The document being written: the XML so far, the mesh assets and the geom owners.
#[derive(Default)]
struct Writer {
    xml: String,
    assets: String,
    geoms: Vec<(String, GeomOwner)>,
}

impl Writer {
    /// A geom element named `name` for `owner` (attributes after the name).
    fn geom(&mut self, out: &mut String, indent: usize, name: &str, owner: GeomOwner, attrs: &str) {
        let bits = match owner {
            GeomOwner::Arm(_) => ARM_BITS,
            GeomOwner::Obstacle(_) => OBSTACLE_BITS,
            GeomOwner::Released => RELEASED_BITS,
        };
        let _ = writeln!(out, r#"{:indent$}<geom name="{name}" {attrs} {bits}/>"#, "");
        self.geoms.push((name.to_string(), owner));
    }

    /// A mesh asset of `points` (already in the body frame) and its geom.
    fn mesh(
        &mut self,
        out: &mut String,
        indent: usize,
        name: &str,
        owner: GeomOwner,
        points: &[Point3<f64>],
    ) {
        let mut v = String::new();
        for p in points {
            let _ = write!(v, "{} {} {} ", num(p.x), num(p.y), num(p.z));
        }
        let _ = writeln!(
            self.assets,
            r#"    <mesh name="{name}" vertex="{}"/>"#,
            v.trim_end()
        );
        self.geom(
            out,
            indent,
            name,
            owner,
            &format!(r#"type="mesh" mesh="{name}""#),
        );
    }

    /// The geoms of `shape` placed at `x` in the enclosing body's frame.
    fn shape(
        &mut self,
        out: &mut String,
        indent: usize,
        name: &str,
        owner: GeomOwner,
        shape: &PartShape,
        x: &Pose,
    ) -> Result<(), MujocoError> {
        let bad = |reason: String| MujocoError::BadShape {
            part: name.to_string(),
            reason,
        };
        match shape {
            PartShape::Cuboid { half_extents: h } => {
                positive(h, &bad)?;
                let a = format!(
                    r#"type="box" size="{} {} {}" {}"#,
                    num(h[0]),
                    num(h[1]),
                    num(h[2]),
                    pose_attrs(x)
                );
                self.geom(out, indent, name, owner, &a);
            }
            PartShape::Cylinder {
                radius,
                half_height,
            } => {
                positive(&[*radius, *half_height], &bad)?;
                let pts: Vec<Point3<f64>> =
                    prism(*radius, *half_height).iter().map(|p| x * p).collect();
                self.mesh(out, indent, name, owner, &pts);
            }
            PartShape::Ball { radius } => {
                positive(&[*radius], &bad)?;
                let a = format!(r#"type="sphere" size="{}" {}"#, num(*radius), pose_attrs(x));
                self.geom(out, indent, name, owner, &a);
            }
            PartShape::ConvexHull { points } => {
                if points.len() < 4 {
                    return Err(bad(format!(
                        "a hull needs at least 4 points, got {}",
                        points.len()
                    )));
                }
                if let Some(i) = points.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
                    return Err(bad(format!("hull point {i} is not finite")));
                }
                let pts: Vec<Point3<f64>> = points.iter().map(|p| x * Point3::from(*p)).collect();
                self.mesh(out, indent, name, owner, &pts);
            }
            // MuJoCo meets a groove's pieces.
            PartShape::Compound { pieces } | PartShape::Groove { pieces, .. } => {
                for (k, (xp, piece)) in pieces.iter().enumerate() {
                    if matches!(piece, PartShape::Compound { .. } | PartShape::Groove { .. }) {
                        return Err(bad("a compound piece may not itself be a compound".into()));
                    }
                    self.shape(out, indent, &format!("{name}_{k}"), owner, piece, &(x * xp))?;
                }
            }
        }
        Ok(())
    }
}

fn positive(v: &[f64], bad: &impl Fn(String) -> MujocoError) -> Result<(), MujocoError> {
    match v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
        Some(x) => Err(bad(format!("a size must be positive and finite, got {x}"))),
        None => Ok(()),
    }
}

/// The numbers the document needs, finite.
fn check(scene: &Scene) -> Result<(), MujocoError> {
    let bad = |name: &str, value: f64| MujocoError::BadSetting {
        name: name.to_string(),
        value,
    };
    let rate = scene.arm.control.control_rate_hz;
    if !(rate.is_finite() && rate > 0.0) {
        return Err(bad("arm.control.control_rate_hz", rate));
    }
    // The fixed parts are static geoms of the world body: moving one mid-run would take a
    // mocap body, which the backend does not build.
    if let Some(k) = scene
        .faults
        .iter()
        .position(|f| matches!(f, touchfit_sim::SceneFault::PartMoves { .. }))
    {
        return Err(MujocoError::Unsupported(format!(
            "faults[{k}] (a fixed part that moves during the run)"
        )));
    }
    if scene.physics.substeps == 0 {
        return Err(bad("physics.substeps", 0.0));
    }
    for (name, v) in [
        ("physics.gravity", scene.physics.gravity),
        ("friction", scene.friction),
    ] {
        if !v.is_finite() || v < 0.0 {
            return Err(bad(name, v));
        }
    }
    for i in 0..DOF {
        let l = &scene.arm.links[i];
        if !(l.mass.is_finite() && l.mass > 0.0) {
            return Err(bad(&format!("arm.links[{i}].mass"), l.mass));
        }
        if !scene.q0[i].is_finite() {
            return Err(bad(&format!("q0[{i}]"), scene.q0[i]));
        }
    }
    Ok(())
}

/// Body i's pose in body i-1 at q = 0, and joint i's axis and anchor in body i's frame.
#[must_use]
pub fn body_of_link(scene: &Scene, i: usize) -> (Pose, Vector3<f64>, Vector3<f64>) {
    let dh = &scene.arm.dh[i];
    let c = dh_transform(dh.a, dh.alpha, dh.d, 0.0).to_pose();
    let body = Pose::from_parts(
        nalgebra::Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), dh.theta_offset),
    ) * c;
    let c_inv = c.inverse();
    let axis = c_inv.rotation * Vector3::z();
    let anchor = c_inv.translation.vector;
    (body, axis, anchor)
}

/// The arm's nested bodies, link 1 outermost.
fn arm_xml(scene: &Scene, w: &mut Writer, held: HeldAs<'_>) -> Result<String, MujocoError> {
    let mut out = String::new();
    for i in 0..DOF {
        let ind = 4 + 2 * i;
        let (body, axis, anchor) = body_of_link(scene, i);
        let _ = writeln!(
            out,
            r#"{:ind$}<body name="link{}" {}>"#,
            "",
            i + 1,
            pose_attrs(&body)
        );
        let (mass, com, inertia) = match held {
            HeldAs::OnLink7 => link_inertial(scene, i),
            HeldAs::Free(..) => bare_inertial(scene, i),
        };
        let _ = writeln!(
            out,
            r#"{:ind$}  <inertial pos="{}" mass="{}" fullinertia="{} {} {} {} {} {}"/>"#,
            "",
            vec3(&com),
            num(mass),
            num(inertia[(0, 0)]),
            num(inertia[(1, 1)]),
            num(inertia[(2, 2)]),
            num(inertia[(0, 1)]),
            num(inertia[(0, 2)]),
            num(inertia[(1, 2)])
        );
        let _ = writeln!(
            out,
            r#"{:ind$}  {}"#,
            "",
            joint_xml(scene, i, &axis, &anchor)
        );
        link_geom(scene, i, w, &mut out, ind + 2);
        if i == DOF - 1 && matches!(held, HeldAs::OnLink7) {
            if let Some(h) = &scene.held {
                w.shape(
                    &mut out,
                    ind + 2,
                    "held",
                    GeomOwner::Arm(ArmBody::Held),
                    &h.shape,
                    &h.x_ea,
                )?;
            }
        }
    }
    for i in (0..DOF).rev() {
        let _ = writeln!(out, "{:ind$}</body>", "", ind = 4 + 2 * i);
    }
    Ok(out)
}

/// Joint i: a hinge with the model's damping (plus a plant's viscous friction), the scene's
/// armature, a plant's static friction as frictionloss, and its limits when the plant has stops.
fn joint_xml(scene: &Scene, i: usize, axis: &Vector3<f64>, anchor: &Vector3<f64>) -> String {
    let mut damping = scene.arm.joint_damping[i];
    let mut extra = String::new();
    if let Some(d) = &scene.plant {
        damping += d.friction.viscous_nms[i];
        // MuJoCo's dry friction is a soft constraint: with impedance d a torque below the
        // friction bound still leaves (1 - d) of the joint's free acceleration, a creep that
        // its reference damping balances (0.16 rad/s on the wrist at the default 0.9).
        // Impedance 0.9999 and the shortest time constant make the joint stick.
        let _ = write!(
            extra,
            r#" frictionloss="{}" solreffriction="{} 1" solimpfriction="{FRICTION_SOLIMP}""#,
            num(d.friction.static_nm[i]),
            num(2.0 * period_step(scene))
        );
        if d.joint_stops {
            let _ = write!(
                extra,
                r#" range="{} {}""#,
                num(scene.arm.joint_min[i]),
                num(scene.arm.joint_max[i])
            );
        }
    }
    format!(
        r#"<joint name="joint{}" type="hinge" axis="{}" pos="{}" damping="{}" armature="{}"{extra}/>"#,
        i + 1,
        vec3(axis),
        vec3(anchor),
        num(damping),
        num(scene.armature[i])
    )
}

/// Link i's mass, centre of mass and inertia about it (link frame); link 7 with the held
/// part's point mass.
#[must_use]
pub fn link_inertial(scene: &Scene, i: usize) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let l = &scene.arm.links[i];
    let (m1, c1, i1) = (l.mass, l.com, l.inertia);
    let held = scene.held.as_ref().filter(|h| i == DOF - 1 && h.mass > 0.0);
    let Some(h) = held else {
        return (m1, c1, i1);
    };
    let at = match &scene.plant {
        Some(d) => (h.x_ea * Point3::from(Vector3::from(d.held_com_offset_m))).coords,
        None => h.x_ea.translation.vector,
    };
    let m = m1 + h.mass;
    let c = (c1 * m1 + at * h.mass) / m;
    let shift = |d: Vector3<f64>, mass: f64| {
        (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * mass
    };
    (m, c, i1 + shift(c1 - c, m1) + shift(at - c, h.mass))
}

/// Link i's own mass, centre of mass and inertia (nothing held).
fn bare_inertial(scene: &Scene, i: usize) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let l = &scene.arm.links[i];
    (l.mass, l.com, l.inertia)
}

/// The released part: a free body at `x_wa` with `b`'s mass properties and A's geoms.
fn released_body(
    w: &mut Writer,
    out: &mut String,
    x_wa: &Pose,
    b: &ReleasedBody,
    shape: &PartShape,
) -> Result<(), MujocoError> {
    let i = &b.inertia_a;
    let _ = writeln!(out, r#"    <body name="released" {}>"#, pose_attrs(x_wa));
    let _ = writeln!(out, r#"      <freejoint name="released"/>"#);
    let _ = writeln!(
        out,
        r#"      <inertial pos="{}" mass="{}" fullinertia="{} {} {} {} {} {}"/>"#,
        vec3(&b.com_a),
        num(b.mass),
        num(i[(0, 0)]),
        num(i[(1, 1)]),
        num(i[(2, 2)]),
        num(i[(0, 1)]),
        num(i[(0, 2)]),
        num(i[(1, 2)])
    );
    w.shape(
        out,
        6,
        "held",
        GeomOwner::Released,
        shape,
        &Pose::identity(),
    )?;
    let _ = writeln!(out, "    </body>");
    Ok(())
}

/// Link i's collider, as the rapier backend builds it (none for a zero radius).
fn link_geom(scene: &Scene, i: usize, w: &mut Writer, out: &mut String, ind: usize) {
    let r = scene.links.radius[i];
    if r <= 0.0 {
        return;
    }
    let dh = &scene.arm.dh[i];
    let c = dh_transform(dh.a, dh.alpha, dh.d, 0.0).to_pose();
    let a = c.inverse().translation.vector;
    let owner = GeomOwner::Arm(ArmBody::Link(i + 1));
    let name = format!("link{}", i + 1);
    let attrs = if i == DOF - 1 {
        // A cylinder ending flush with the tool plate, along the link towards frame i-1.
        let len = a.norm().max(1e-3);
        let axis = if a.norm() > 1e-9 {
            a / a.norm()
        } else {
            -Vector3::z()
        };
        format!(
            r#"type="cylinder" size="{}" fromto="0 0 0 {}""#,
            num(r),
            vec3(&(axis * len))
        )
    } else if a.norm() < 1e-6 {
        format!(r#"type="sphere" size="{}""#, num(r))
    } else {
        format!(
            r#"type="capsule" size="{}" fromto="{} 0 0 0""#,
            num(r),
            vec3(&a)
        )
    };
    w.geom(out, ind, &name, owner, &attrs);
}

/// The fixed parts at their true poses and the table.
fn world_geoms(scene: &Scene, w: &mut Writer) -> Result<String, MujocoError> {
    let mut out = String::new();
    for (k, p) in scene.parts.iter().enumerate() {
        let owner = GeomOwner::Obstacle(Obstacle::Part(k));
        w.shape(&mut out, 4, &format!("part{k}"), owner, &p.shape, &p.x_wb)?;
    }
    if let Some(t) = &scene.table {
        let h = t.height_below_shoulder;
        let attrs = format!(
            r#"type="box" size="{0} {0} 0.05" pos="0 0 {1}""#,
            num(t.half_size),
            num(-h - 0.05)
        );
        w.geom(
            &mut out,
            4,
            "table",
            GeomOwner::Obstacle(Obstacle::Table),
            &attrs,
        );
    }
    Ok(out)
}

/// `pos` and `quat` (w x y z) attributes of a pose.
fn pose_attrs(x: &Pose) -> String {
    let q = x.rotation.quaternion();
    format!(
        r#"pos="{}" quat="{} {} {} {}""#,
        vec3(&x.translation.vector),
        num(q.w),
        num(q.i),
        num(q.j),
        num(q.k)
    )
}

fn vec3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

/// A number as MJCF text that reads back to the same f64 (Rust's shortest round trip).
fn num(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
    } else {
        format!("{v:e}")
    }
}
