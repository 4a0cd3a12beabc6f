//! URDF in: a serial 7-DOF arm read with urdf-rs and converted to the standard DH table of
//! Eq. 14, with its link inertias moved into the DH link frames.
//!
//! What is read, and how (docs/urdf.md has the same with examples):
//! - The links must form one serial chain from the root link: no link with two child
//!   joints, no link the child of two joints, every link reachable from the root.
//! - Joints are `revolute`, `continuous` (with finite `<limit lower upper>`) or `fixed`;
//!   fixed joints are folded into the transforms and the inertias of the links they carry
//!   are merged into the moving link before them. Exactly 7 moving joints.
//! - The model's world frame is the root link's frame, so joint 1 must turn about the root
//!   link's z axis (after any fixed joints). DH frame 7, the tool plate `e`, is the frame of
//!   the chain's last link (the end of the fixed joints after joint 7), which must be a DH
//!   frame of joint 7: its x axis perpendicular to and crossing joint 7's axis.
//! - `<limit lower upper effort>` give the joint limits and both torque-limit sets of
//!   [`ControlDefaults`]; `<dynamics damping>` the joint damping. The PID gains, control rate
//!   and position-error threshold are not in URDF: the WAM's are used. `velocity` is not
//!   used (the model has no velocity limits). The home is q = 0 clamped into the limits.
//! - Collision and visual geometry are ignored: the simulators build their own from
//!   per-link radii.
//!
//! Any pair of consecutive joint axes has a DH row, so the only chains refused as not
//! expressible are those whose joint 1 or tool frame do not fit (tolerance [`DH_TOL`]).

use super::file::MAX_DH_LENGTH_M;
use super::{ArmModel, DhRow, ModelError};
use crate::math::{message_number, Joints, DOF};
use nalgebra::{Matrix3, Vector3};
use std::collections::{HashMap, HashSet};
use std::f64::consts::{FRAC_PI_2, PI};

/// How far (m, or rad for directions) a URDF may be from DH form and still be read. The
/// model then differs from the URDF by up to this much; tighter than any drawing.
pub const DH_TOL: f64 = 1e-9;

/// Below this (m or rad) a DH parameter computed from the URDF is rounding noise and is
/// set to 0 (or to the multiple of pi/2 it is that close to), so that a WAM read back has
/// the exact zeros and twists the analytic IK checks for.
const SNAP: f64 = 1e-12;

mod error;
pub use error::UrdfError;

/// A rigid transform as a rotation matrix and an origin (kept as matrices, not quaternions,
/// so that DH twists of pi/2 come out as exactly as the trigonometry allows).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Rt {
    pub r: Matrix3<f64>,
    pub p: Vector3<f64>,
}

impl Rt {
    pub(super) const IDENTITY: Rt = Rt {
        r: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        p: Vector3::new(0.0, 0.0, 0.0),
    };

    pub(super) fn compose(&self, other: &Rt) -> Rt {
        Rt {
            r: self.r * other.r,
            p: self.r * other.p + self.p,
        }
    }

    /// A URDF `<origin xyz rpy>`: `R = Rz(yaw) Ry(pitch) Rx(roll)` (fixed axes x, y, z).
    pub(super) fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Rt {
        let (sr, cr) = rpy[0].sin_cos();
        let (sp, cp) = rpy[1].sin_cos();
        let (sy, cy) = rpy[2].sin_cos();
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
        let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
        let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
        Rt {
            r: rz * ry * rx,
            p: Vector3::from(xyz),
        }
    }

    /// The constant part of a DH row with its angle offset, `Rz(theta_offset) Trans_z(d)
    /// Trans_x(a) Rot_x(alpha)` (Eq. 14 at q = 0).
    pub(super) fn from_dh(row: &DhRow) -> Rt {
        let (st, ct) = row.theta_offset.sin_cos();
        let (sa, ca) = row.alpha.sin_cos();
        Rt {
            r: Matrix3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca),
            p: Vector3::new(row.a * ct, row.a * st, row.d),
        }
    }
}

/// One moving joint of the chain, as found at q = 0 in the root frame.
struct MovingJoint {
    name: String,
    /// The joint's child link.
    child: String,
    /// The child link's frame at q = 0 (on the joint axis).
    x_w_child: Rt,
    /// The axis direction in the root frame (unit).
    z: Vector3<f64>,
    min: f64,
    max: f64,
    effort: f64,
    damping: f64,
}

/// The chain from the root: the moving joints, each link's pose at q = 0 and which moving
/// body it belongs to (0 = the base, k = moved by joint k), and the last link.
pub(super) struct Chain<'a> {
    root: &'a str,
    moving: Vec<MovingJoint>,
    /// (link, pose at q = 0 in the root frame, body index).
    links: Vec<(&'a urdf_rs::Link, Rt, usize)>,
    tool: (&'a str, Rt),
}

/// Widest joint range a URDF may give (rad): two turns each way.
const MAX_JOINT_RANGE_RAD: f64 = 4.0 * std::f64::consts::PI;

/// Largest `<limit effort>` (N m): the WAM's shoulder peaks near 100 N m; a thousand times
/// that is no arm this project drives.
const MAX_EFFORT_NM: f64 = 1e5;

/// Largest `<dynamics damping>` (N m s/rad): the WAM's are below 2.
const MAX_DAMPING: f64 = 1e4;

/// Parses URDF text into an arm model; `origin` names the source in errors.
pub(super) fn parse(text: &str, origin: &str) -> Result<ArmModel, ModelError> {
    let wrap = |error: UrdfError| ModelError::Urdf {
        origin: origin.to_string(),
        error,
    };
    let robot = urdf_rs::read_from_string(text).map_err(|e| {
        wrap(UrdfError::Xml {
            message: e.to_string().trim().replace('\n', " "),
        })
    })?;
    let chain = walk_chain(&robot).map_err(wrap)?;
    let (dh, frames) = dh_table(&chain).map_err(wrap)?;
    let links = link_inertias(&chain, &frames).map_err(wrap)?;
    let wam = ArmModel::wam();
    let joint_min = Joints::from_fn(|i, _| chain.moving[i].min);
    let joint_max = Joints::from_fn(|i, _| chain.moving[i].max);
    let effort = Joints::from_fn(|i, _| chain.moving[i].effort);
    let mut control = wam.control;
    control.torque_limits = effort;
    control.torque_limits_libbarrett = effort;
    let home = Joints::from_fn(|i, _| 0.0f64.clamp(joint_min[i], joint_max[i]));
    Ok(ArmModel {
        name: if robot.name.is_empty() {
            origin.to_string()
        } else {
            robot.name.clone()
        },
        dh,
        joint_min,
        joint_max,
        home,
        links,
        joint_damping: Joints::from_fn(|i, _| chain.moving[i].damping),
        control,
    })
}

/// Checks the tree is one chain from a single root and walks it, composing the joint
/// origins at q = 0.
fn walk_chain(robot: &urdf_rs::Robot) -> Result<Chain<'_>, UrdfError> {
    let mut links: HashMap<&str, &urdf_rs::Link> = HashMap::new();
    for l in &robot.links {
        if links.insert(l.name.as_str(), l).is_some() {
            return Err(UrdfError::DuplicateName {
                element: "link",
                name: l.name.clone(),
            });
        }
    }
    let mut names = HashSet::new();
    let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    let mut parents: HashMap<&str, Vec<&str>> = HashMap::new();
    for j in &robot.joints {
        if !names.insert(j.name.as_str()) {
            return Err(UrdfError::DuplicateName {
                element: "joint",
                name: j.name.clone(),
            });
        }
        for l in [&j.parent.link, &j.child.link] {
            if !links.contains_key(l.as_str()) {
                return Err(UrdfError::UnknownLink {
                    joint: j.name.clone(),
                    link: l.clone(),
                });
            }
        }
        children.entry(j.parent.link.as_str()).or_default().push(j);
        parents
            .entry(j.child.link.as_str())
            .or_default()
            .push(j.name.as_str());
    }
    // In document order, so that errors are reproducible.
    for l in &robot.links {
        if let Some(p) = parents.get(l.name.as_str()) {
            if p.len() > 1 {
                return Err(UrdfError::SeveralParents {
                    link: l.name.clone(),
                    joints: p.iter().map(|s| s.to_string()).collect(),
                });
            }
        }
    }
    let roots: Vec<&urdf_rs::Link> = robot
        .links
        .iter()
        .filter(|l| !parents.contains_key(l.name.as_str()))
        .collect();
    if roots.len() != 1 {
        return Err(UrdfError::Roots {
            links: roots.iter().map(|l| l.name.clone()).collect(),
        });
    }
    let root = roots[0];
    let mut chain = Chain {
        root: root.name.as_str(),
        moving: Vec::new(),
        links: vec![(root, Rt::IDENTITY, 0)],
        tool: (root.name.as_str(), Rt::IDENTITY),
    };
    let mut current = root;
    let mut x_w = Rt::IDENTITY;
    loop {
        let joint = match children.get(current.name.as_str()).map(Vec::as_slice) {
            None | Some([]) => break,
            Some([j]) => *j,
            Some(many) => {
                return Err(UrdfError::Branch {
                    link: current.name.clone(),
                    joints: many.iter().map(|j| j.name.clone()).collect(),
                })
            }
        };
        let (xyz, rpy) = (joint.origin.xyz.0, joint.origin.rpy.0);
        if !xyz.iter().chain(rpy.iter()).all(|v| v.is_finite()) {
            return Err(UrdfError::Xml {
                message: format!(
                    "joint `{}`: <origin xyz=\"{xyz:?}\" rpy=\"{rpy:?}\"> is not finite",
                    joint.name
                ),
            });
        }
        if let Some(v) = xyz.iter().find(|v| v.abs() > MAX_DH_LENGTH_M) {
            return Err(UrdfError::Xml {
                message: format!(
                    "joint `{}`: <origin xyz> has {v:e} m, beyond {MAX_DH_LENGTH_M} m",
                    joint.name
                ),
            });
        }
        x_w = x_w.compose(&Rt::from_xyz_rpy(xyz, rpy));
        let child = links[joint.child.link.as_str()];
        if chain.links.len() > robot.links.len() {
            // Unreachable with one parent per link and one root; a guard against loops.
            return Err(UrdfError::Roots { links: Vec::new() });
        }
        if let Some(moving) = moving_joint(joint, &x_w)? {
            chain.moving.push(moving);
        }
        chain.links.push((child, x_w, chain.moving.len()));
        chain.tool = (child.name.as_str(), x_w);
        current = child;
    }
    if let Some(l) = robot
        .links
        .iter()
        .find(|l| !chain.links.iter().any(|(c, _, _)| c.name == l.name))
    {
        return Err(UrdfError::Disconnected {
            link: l.name.clone(),
            root: root.name.clone(),
        });
    }
    if chain.moving.len() != DOF {
        return Err(UrdfError::DofCount {
            found: chain.moving.len(),
            joints: chain.moving.iter().map(|m| m.name.clone()).collect(),
        });
    }
    Ok(chain)
}

/// A moving joint's data (`None` for a fixed joint); errors for the joint types and limits
/// touchfit cannot use. `x_w_child` is the child link's pose at q = 0.
fn moving_joint(j: &urdf_rs::Joint, x_w_child: &Rt) -> Result<Option<MovingJoint>, UrdfError> {
    use urdf_rs::JointType as T;
    let unsupported = |kind: &str| UrdfError::UnsupportedJoint {
        joint: j.name.clone(),
        kind: kind.to_string(),
    };
    match j.joint_type {
        T::Fixed => return Ok(None),
        T::Revolute | T::Continuous => {}
        T::Prismatic => {
            return Err(UrdfError::Prismatic {
                joint: j.name.clone(),
            })
        }
        T::Floating => return Err(unsupported("floating")),
        T::Planar => return Err(unsupported("planar")),
        T::Spherical => return Err(unsupported("spherical")),
    }
    if j.mimic.is_some() {
        return Err(unsupported("a mimic joint"));
    }
    let axis = Vector3::from(j.axis.xyz.0);
    let n = axis.norm();
    if !(n.is_finite() && n > 1e-12) {
        return Err(UrdfError::BadAxis {
            joint: j.name.clone(),
            axis: j.axis.xyz.0,
        });
    }
    let limits = |message: String| UrdfError::Limits {
        joint: j.name.clone(),
        message,
    };
    let l = &j.limit;
    if !(l.lower.is_finite() && l.upper.is_finite() && l.lower < l.upper) {
        return Err(limits(format!(
            "needs finite <limit lower upper> with lower < upper, found [{}, {}]",
            l.lower, l.upper
        )));
    }
    if l.lower < -MAX_JOINT_RANGE_RAD || l.upper > MAX_JOINT_RANGE_RAD {
        return Err(limits(format!(
            "<limit lower upper> must lie within +-{MAX_JOINT_RANGE_RAD:.3} rad (two turns), found [{}, {}]",
            message_number(l.lower),
            message_number(l.upper)
        )));
    }
    if !(l.effort.is_finite() && l.effort > 0.0 && l.effort <= MAX_EFFORT_NM) {
        return Err(limits(format!(
            "needs a positive <limit effort> of at most {MAX_EFFORT_NM} N m (it becomes the joint's torque limit), found {}",
            message_number(l.effort)
        )));
    }
    let damping = j.dynamics.as_ref().map_or(0.0, |d| d.damping);
    if !(damping.is_finite() && (0.0..=MAX_DAMPING).contains(&damping)) {
        return Err(limits(format!(
            "<dynamics damping> must be in [0, {MAX_DAMPING}] N m s/rad, found {}",
            message_number(damping)
        )));
    }
    Ok(Some(MovingJoint {
        name: j.name.clone(),
        child: j.child.link.clone(),
        x_w_child: *x_w_child,
        z: x_w_child.r * (axis / n),
        min: l.lower,
        max: l.upper,
        effort: l.effort,
        damping,
    }))
}

/// Rounding noise to the value it stands for: 0 for a length, a multiple of pi/2 for an
/// angle.
fn snap_len(v: f64) -> f64 {
    if v.abs() < SNAP {
        0.0
    } else {
        v
    }
}

fn snap_angle(v: f64) -> f64 {
    for c in [0.0, FRAC_PI_2, -FRAC_PI_2, PI, -PI] {
        if (v - c).abs() < SNAP {
            return if c == -PI { PI } else { c };
        }
    }
    v
}

/// The DH table of the chain and the DH frames 1..7 at q = 0 in the root frame.
///
/// Frame 0 is the root frame (its z must be joint 1's axis). For k = 1..6, frame k has z
/// along joint k+1's axis, x along the common normal of axes k and k+1 and its origin where
/// that normal meets axis k+1 (for parallel axes, the normal through frame k-1's origin, so
/// d_k = 0). Of the two directions of x, the one within 90 degrees of x_{k-1} (so that
/// theta_offset is 0 where it can be, and a may be negative as the WAM's a4 is). Frame 7
/// is the tool frame, which must fit a DH row of joint 7.
fn dh_table(chain: &Chain<'_>) -> Result<([DhRow; DOF], [Rt; DOF]), UrdfError> {
    let m = &chain.moving;
    let j1 = &m[0];
    let o1 = j1.x_w_child.p;
    let off_axis = (o1.x * o1.x + o1.y * o1.y).sqrt();
    if (j1.z - Vector3::z()).norm() > DH_TOL || off_axis > DH_TOL {
        return Err(UrdfError::NotDh {
            joint: j1.name.clone(),
            message: format!(
                "it turns about {:?} through {:?} in the root link `{}`'s frame; the model's \
                 world frame is the root link's, so joint 1 must turn about its +z axis",
                j1.z.as_slice(),
                o1.as_slice(),
                chain.root
            ),
        });
    }
    let mut rows = [DhRow {
        a: 0.0,
        alpha: 0.0,
        d: 0.0,
        theta_offset: 0.0,
    }; DOF];
    let mut frames = [Rt::IDENTITY; DOF];
    let mut prev = Rt::IDENTITY;
    for k in 0..DOF {
        let target = if k + 1 < DOF {
            next_frame(&prev, &m[k + 1])
        } else {
            chain.tool.1
        };
        let row = dh_row(&prev, &target).map_err(|message| UrdfError::NotDh {
            joint: m[k].name.clone(),
            message: if k + 1 < DOF {
                message
            } else {
                format!(
                    "the tool frame (link `{}`, the chain's last) is not a DH frame of it: {message}",
                    chain.tool.0
                )
            },
        })?;
        rows[k] = row;
        prev = prev.compose(&Rt::from_dh(&row));
        frames[k] = prev;
    }
    // The composed table must end in the tool frame (it does by construction; this guards
    // the construction).
    let e = &chain.tool.1;
    let dr = (frames[DOF - 1].r - e.r).abs().max();
    let dp = (frames[DOF - 1].p - e.p).norm();
    if dr > DH_TOL || dp > DH_TOL {
        return Err(UrdfError::NotDh {
            joint: m[DOF - 1].name.clone(),
            message: format!(
                "the DH table misses the tool frame (link `{}`) by {dp:.3e} m, {dr:.3e} in rotation",
                chain.tool.0
            ),
        });
    }
    Ok((rows, frames))
}

/// DH frame k (z along the next joint's axis) from frame k-1 `prev` (z along joint k's
/// axis, through its origin) and the next joint `next`.
fn next_frame(prev: &Rt, next: &MovingJoint) -> Rt {
    let (zp, op) = (prev.r.column(2).into_owned(), prev.p);
    let xp = prev.r.column(0).into_owned();
    let (zn, on) = (next.z, next.x_w_child.p);
    let c = zp.cross(&zn);
    let s = c.norm();
    // The common normal from axis k (through op along zp) to axis k+1: its feet p, q.
    let (p, q) = if s > DH_TOL {
        let w0 = op - on;
        let b = zp.dot(&zn);
        let (dd, e) = (zp.dot(&w0), zn.dot(&w0));
        let sk = (b * e - dd) / (s * s);
        let tk = e + sk * b;
        (op + zp * sk, on + zn * tk)
    } else {
        // Parallel: the normal through frame k-1's origin.
        (op, on + zn * (op - on).dot(&zn))
    };
    let n = q - p;
    let x = if n.norm() > DH_TOL {
        n / n.norm()
    } else if s > DH_TOL {
        c / s // intersecting axes
    } else {
        xp // collinear axes
    };
    // Of x and -x, the one within 90 degrees of x_{k-1}; at exactly 90, theta_offset = +pi/2.
    let dot = x.dot(&xp);
    let x = if dot < -SNAP || (dot.abs() <= SNAP && xp.cross(&x).dot(&zp) < 0.0) {
        -x
    } else {
        x
    };
    // Re-orthogonalise against rounding: x exactly perpendicular to z.
    let x = (x - zn * x.dot(&zn)).normalize();
    Rt {
        r: Matrix3::from_columns(&[x, zn.cross(&x), zn]),
        p: q,
    }
}

/// The DH row taking frame `prev` to frame `next`, or why there is none: x_next must be
/// perpendicular to z_prev and cross the z_prev axis.
fn dh_row(prev: &Rt, next: &Rt) -> Result<DhRow, String> {
    let (xp, zp) = (prev.r.column(0), prev.r.column(2));
    let (xn, zn) = (next.r.column(0), next.r.column(2));
    let cos_xz = xn.dot(&zp);
    if cos_xz.abs() > DH_TOL {
        return Err(format!(
            "x axis {:?} is not perpendicular to the joint axis {:?} (cos = {cos_xz:.3e})",
            xn.as_slice(),
            zp.as_slice()
        ));
    }
    let dp = next.p - prev.p;
    let d = dp.dot(&zp);
    let a = dp.dot(&xn);
    let miss = (dp - zp * d - xn * a).norm();
    if miss > DH_TOL {
        return Err(format!(
            "x axis misses the joint axis by {miss:.3e} m (DH form needs them to cross)"
        ));
    }
    Ok(DhRow {
        a: snap_len(a),
        alpha: snap_angle(zp.cross(&zn).dot(&xn).atan2(zp.dot(&zn))),
        d: snap_len(d),
        theta_offset: snap_angle(xp.cross(&xn).dot(&zp).atan2(xp.dot(&xn))),
    })
}

mod inertia;
use inertia::link_inertias;

#[cfg(test)]
mod tests;
