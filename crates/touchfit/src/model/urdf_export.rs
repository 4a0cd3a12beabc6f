//! URDF out: an [`ArmModel`] written as a URDF document, with the simulator's link
//! collision shapes.
//!
//! Frames: URDF link `link{k}` is DH frame k-1 turned by q_k about its z axis (URDF puts a
//! link's frame on its joint's axis; a standard DH frame sits on the next joint's axis), so
//! joint k's `<origin>` is the constant part of DH row k-1, `Rz(theta_offset) Trans_z(d)
//! Trans_x(a) Rot_x(alpha)` = xyz `(a cos theta_offset, a sin theta_offset, d)`, rpy
//! `(alpha, 0, theta_offset)`, and its axis is z. DH frame k is `link{k+1}` at q_{k+1} = 0;
//! DH frame 7, the tool plate `e`, is the link `tool_plate` on a fixed joint. The base link
//! `base` is the model's world frame (the WAM's shoulder).
//!
//! Collision: the simulator gives link k a capsule from the origin of DH frame k-1 to that
//! of frame k (a ball where they coincide) and link 7 a cylinder ending flush with the tool
//! plate (touchfit-sim `build.rs`, `link_collider`). URDF has no capsule, so a capsule is
//! written as a cylinder between the two origins plus a sphere at each end, the same solid.
//! The same shapes are written as `<visual>` so that a viewer shows the arm.

use super::urdf::Rt;
use super::ArmModel;
use crate::math::{Joints, DOF};
use nalgebra::Vector3;
use std::fmt::Write;

/// What the URDF needs that the arm model does not hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UrdfExportOptions {
    /// Collision radius of each link (m), link 1 first; 0 writes no collision shape for that
    /// link. The simulator's are `touchfit_sim::LinkShapes::default().radius`.
    pub link_radii: [f64; DOF],
    /// Joint speed limits (rad/s) for `<limit velocity>`. The model has none: with `None`
    /// the file is URDF 1.2, where an omitted velocity means no limit (URDF 1.0 readers
    /// need the attribute, so give one for them).
    pub velocity_limits: Option<Joints>,
}

/// A number as Rust's shortest round-trip representation, so that a file read back gives
/// the same `f64`.
fn num(v: f64) -> String {
    format!("{v:?}")
}

fn vec3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

/// Escapes the five XML special characters of an attribute value.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

/// `<origin>` from a translation and roll, pitch, yaw.
fn origin(xyz: &Vector3<f64>, rpy: [f64; 3]) -> String {
    format!(
        "<origin xyz=\"{}\" rpy=\"{} {} {}\"/>",
        vec3(xyz),
        num(rpy[0]),
        num(rpy[1]),
        num(rpy[2])
    )
}

/// One shape as both a collision and a visual element.
fn shape(out: &mut String, name: &str, origin_xml: &str, geometry: &str) {
    for element in ["collision", "visual"] {
        let _ = writeln!(
            out,
            "    <{element} name=\"{name}\">\n      {origin_xml}\n      <geometry>{geometry}</geometry>\n    </{element}>"
        );
    }
}

/// A cylinder of radius `r` from `a` to `b` (link coordinates), its axis z along `b - a`.
fn cylinder(out: &mut String, name: &str, a: &Vector3<f64>, b: &Vector3<f64>, r: f64) {
    let v = b - a;
    let len = v.norm();
    let u = v / len;
    // R = Rz(yaw) Ry(pitch) turns z onto u.
    let rpy = [0.0, u.z.clamp(-1.0, 1.0).acos(), u.y.atan2(u.x)];
    let centre = (a + b) / 2.0;
    shape(
        out,
        name,
        &origin(&centre, rpy),
        &format!("<cylinder radius=\"{}\" length=\"{}\"/>", num(r), num(len)),
    );
}

fn sphere(out: &mut String, name: &str, c: &Vector3<f64>, r: f64) {
    shape(
        out,
        name,
        &origin(c, [0.0; 3]),
        &format!("<sphere radius=\"{}\"/>", num(r)),
    );
}

/// Link k's (0-based `i`) collision shapes in its URDF frame, where the origin of DH frame
/// i-1 is 0 and that of frame i is `x.p` (`x` being DH row i's constant part).
fn link_shapes(out: &mut String, i: usize, x: &Rt, r: f64) {
    let name = format!("link{}", i + 1);
    let zero = Vector3::zeros();
    if i == DOF - 1 {
        // As the simulator: a cylinder from frame 7's origin towards frame 6's, at least
        // 1 mm long, along -z of frame 7 if the two coincide.
        let a = x.r.transpose() * (-x.p); // frame 6's origin in frame 7
        let axis = if a.norm() > 1e-9 {
            a / a.norm()
        } else {
            -Vector3::z()
        };
        let len = a.norm().max(1e-3);
        let end = x.r * (axis * len) + x.p;
        cylinder(out, &format!("{name}_cylinder"), &x.p, &end, r);
    } else if x.p.norm() < 1e-6 {
        sphere(out, &format!("{name}_ball"), &x.p, r);
    } else {
        cylinder(out, &format!("{name}_capsule_cylinder"), &zero, &x.p, r);
        sphere(out, &format!("{name}_capsule_start"), &zero, r);
        sphere(out, &format!("{name}_capsule_end"), &x.p, r);
    }
}

fn joints_text(q: &Joints) -> String {
    q.iter().map(|v| num(*v)).collect::<Vec<_>>().join(" ")
}

/// The URDF document of `model`.
pub(super) fn write(model: &ArmModel, opts: &UrdfExportOptions) -> String {
    let mut out = String::new();
    let rows: Vec<Rt> = model.dh.iter().map(Rt::from_dh).collect();
    let version = if opts.velocity_limits.is_some() {
        ""
    } else {
        " version=\"1.2\""
    };
    let _ = write!(
        out,
        "<?xml version=\"1.0\"?>\n\
         <!-- Written by touchfit from the arm model `{name}`.\n\
         \x20    Frames: link k is DH frame k-1 turned by q_k; DH frame k is link k+1 at q_k+1 = 0;\n\
         \x20    DH frame 7 (the tool plate) is `tool_plate`. Collision and visual shapes are the\n\
         \x20    simulator's: a capsule per link written as a cylinder and two spheres, radii (m)\n\
         \x20    {radii}. <limit effort> is the arm's torque limit; the experiments' PID\n\
         \x20    saturation is {sat} N m. Home (rad): {home}. -->\n\
         <robot name=\"{attr}\"{version}>\n  <link name=\"base\"/>\n",
        // A comment may not hold "--".
        name = model.name.replace("--", "- -"),
        attr = escape(&model.name),
        radii = opts.link_radii.map(num).join(" "),
        sat = joints_text(&model.control.torque_limits),
        home = joints_text(&model.home),
    );
    for i in 0..DOF {
        let (parent, o) = if i == 0 {
            ("base".to_string(), origin(&Vector3::zeros(), [0.0; 3]))
        } else {
            let row = &model.dh[i - 1];
            (
                format!("link{i}"),
                origin(&rows[i - 1].p, [row.alpha, 0.0, row.theta_offset]),
            )
        };
        let velocity = opts
            .velocity_limits
            .map(|v| format!(" velocity=\"{}\"", num(v[i])))
            .unwrap_or_default();
        let _ = write!(
            out,
            "  <joint name=\"joint{k}\" type=\"revolute\">\n    {o}\n    <parent link=\"{parent}\"/>\n    \
             <child link=\"link{k}\"/>\n    <axis xyz=\"0 0 1\"/>\n    \
             <limit lower=\"{lo}\" upper=\"{hi}\" effort=\"{effort}\"{velocity}/>\n    \
             <dynamics damping=\"{damping}\" friction=\"0.0\"/>\n  </joint>\n",
            k = i + 1,
            lo = num(model.joint_min[i]),
            hi = num(model.joint_max[i]),
            effort = num(model.control.torque_limits_libbarrett[i]),
            damping = num(model.joint_damping[i]),
        );
        // Link i's inertial data are given in DH frame i, which is `rows[i]` in this link.
        let l = &model.links[i];
        let row = &model.dh[i];
        let com = rows[i].r * l.com + rows[i].p;
        let t = &l.inertia;
        let _ = write!(
            out,
            "  <link name=\"link{k}\">\n    <inertial>\n      {o}\n      <mass value=\"{m}\"/>\n      \
             <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>\n    </inertial>\n",
            num(t[(0, 0)]),
            num(t[(0, 1)]),
            num(t[(0, 2)]),
            num(t[(1, 1)]),
            num(t[(1, 2)]),
            num(t[(2, 2)]),
            k = i + 1,
            o = origin(&com, [row.alpha, 0.0, row.theta_offset]),
            m = num(l.mass),
        );
        let r = opts.link_radii[i];
        if r.is_finite() && r > 0.0 {
            link_shapes(&mut out, i, &rows[i], r);
        }
        out.push_str("  </link>\n");
    }
    let row = &model.dh[DOF - 1];
    let _ = write!(
        out,
        "  <joint name=\"tool_plate_joint\" type=\"fixed\">\n    {}\n    <parent link=\"link7\"/>\n    \
         <child link=\"tool_plate\"/>\n  </joint>\n  <link name=\"tool_plate\"/>\n</robot>\n",
        origin(&rows[DOF - 1].p, [row.alpha, 0.0, row.theta_offset]),
    );
    out
}
