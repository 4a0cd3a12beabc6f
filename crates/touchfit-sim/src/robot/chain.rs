//! The arm's own dynamics for the ticks in which none of its shapes is near an obstacle
//! ([`crate::FreeSpaceDynamics::Chain`]).
//!
//! rapier's reduced-coordinate multibody costs about 15-18 us a step even with no contact
//! in reach: its mass matrix is a sum of 14 quadratic forms of heap matrices, factorised
//! twice, every step. In free space the arm is a 7-link serial chain and its step needs
//! nothing of a general engine: this module integrates the same bodies (frames, masses,
//! centres of mass and inertias read from the multibody, so a realistic plant's perturbed
//! links are the ones simulated), with the same joint damping, armature and dry friction, by
//! the same time discretisation as rapier:
//!
//! - `(M + A + dt D) v* = (M + A) qd + dt (tau - b(q, qd) - D qd)` with `M` the mass matrix,
//!   `A` the armatures, `D` the joint damping (implicit, as rapier makes it) and `b` the
//!   Coriolis, centrifugal and gravity torques (Newton-Euler);
//! - dry friction as rapier models it: an impulse per joint bounded by `bound dt` that holds
//!   the joint's velocity at zero where it can, solved to convergence by projected
//!   Gauss-Seidel on `(M + A + dt D)^-1` (rapier makes one sweep a step);
//! - `q+ = q + dt v+`, exactly rapier's update of the joint coordinates.
//!
//! rapier's semi-implicit treatment of the velocity-product terms is not reproduced: at the
//! arm's speeds (below 2.5 rad/s, 2 ms steps) they are integrated explicitly, which rapier
//! itself falls back to whenever its implicit step would add energy.

use crate::convert::{mat_from_g, pose_from_g, vec_from_g};
use ::nalgebra::{Matrix3, SMatrix, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;
use touchfit::math::{Joints, Pose, DOF};

pub(crate) type JointMatrix = SMatrix<f64, DOF, DOF>;

/// The arm's bodies and joints as the multibody holds them.
#[derive(Debug, Clone)]
pub(crate) struct Chain {
    /// The fixed root's pose (world).
    root: Pose,
    links: [ChainLink; DOF],
    gravity: Vector3<f64>,
    damping: [f64; DOF],
    armature: [f64; DOF],
    /// Each joint's index among the multibody's generalised coordinates.
    pub(crate) ids: [usize; DOF],
    /// The generalised force on joint i per unit of the torque pair the robot applies about
    /// z of body i-1 (`SimRobot::apply_joint_torques`): that z dotted with joint i's axis,
    /// 1 for the DH frames the arm is built from.
    torque_gain: [f64; DOF],
}

#[derive(Debug, Clone, Copy)]
struct ChainLink {
    /// The joint frame in the parent body's frame (rapier's `local_frame1`); the joint turns
    /// about its x axis.
    frame1: Pose,
    /// The body's frame in the joint frame (the inverse of rapier's `local_frame2`).
    frame2_inv: Pose,
    mass: f64,
    /// Centre of mass, body frame.
    com: Vector3<f64>,
    /// Inertia about the centre of mass, body frame.
    inertia: Matrix3<f64>,
}

/// The chain's kinematics at one configuration (world frame).
#[derive(Debug, Clone)]
pub(crate) struct ChainPose {
    /// Each link body's frame.
    pub(crate) bodies: [Pose; DOF],
    axes: [Vector3<f64>; DOF],
    /// A point on each joint's axis.
    points: [Vector3<f64>; DOF],
    coms: [Vector3<f64>; DOF],
    inertias: [Matrix3<f64>; DOF],
}

impl Chain {
    /// The chain of `mb` as it stands in `bodies` (root `root`, links 1..7 in order), with
    /// the world's `gravity`. `None` when the multibody is not a chain of seven one-axis
    /// revolute joints in order (then the robot keeps to rapier).
    pub(crate) fn of(
        mb: &Multibody,
        bodies: &RigidBodySet,
        root: RigidBodyHandle,
        gravity: Vector3<f64>,
    ) -> Option<Chain> {
        let mut links = [ChainLink {
            frame1: Pose::identity(),
            frame2_inv: Pose::identity(),
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        }; DOF];
        let mut damping = [0.0; DOF];
        let mut armature = [0.0; DOF];
        let mut ids = [0; DOF];
        let mut torque_gain = [0.0; DOF];
        if mb.ndofs() != DOF || mb.num_links() != DOF + 1 {
            return None;
        }
        for i in 0..DOF {
            let l = mb.link(i + 1)?;
            if l.parent_id() != Some(i) || l.joint().ndofs() != 1 {
                return None;
            }
            let data = &l.joint().data;
            if data.locked_axes != JointAxesMask::LOCKED_REVOLUTE_AXES {
                return None;
            }
            let frame1 = pose_from_g(&data.local_frame1);
            let frame2_inv = pose_from_g(&data.local_frame2).inverse();
            let mp = &bodies
                .get(l.rigid_body_handle())?
                .mass_properties()
                .local_mprops;
            links[i] = ChainLink {
                frame1,
                frame2_inv,
                mass: mp.mass(),
                com: vec_from_g(mp.local_com),
                inertia: mat_from_g(&mp.reconstruct_inertia_matrix()),
            };
            let id = l.assembly_id();
            ids[i] = id;
            damping[i] = mb.damping()[id];
            armature[i] = mb.armature()[id];
            torque_gain[i] = (frame1.rotation * Vector3::x()).dot(&Vector3::z());
        }
        Some(Chain {
            root: pose_from_g(bodies.get(root)?.position()),
            links,
            gravity,
            damping,
            armature,
            ids,
            torque_gain,
        })
    }

    /// Forward kinematics: each body's frame, joint axis and centre of mass in the world.
    pub(crate) fn pose(&self, q: &Joints) -> ChainPose {
        let mut x = self.root;
        let mut p = ChainPose {
            bodies: [Pose::identity(); DOF],
            axes: [Vector3::zeros(); DOF],
            points: [Vector3::zeros(); DOF],
            coms: [Vector3::zeros(); DOF],
            inertias: [Matrix3::zeros(); DOF],
        };
        for (i, l) in self.links.iter().enumerate() {
            let j = x * l.frame1;
            p.axes[i] = j.rotation * Vector3::x();
            p.points[i] = j.translation.vector;
            let turn = Pose::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), q[i]),
            );
            x = j * turn * l.frame2_inv;
            p.bodies[i] = x;
            p.coms[i] = (x * ::nalgebra::Point3::from(l.com)).coords;
            let r = x.rotation.to_rotation_matrix();
            p.inertias[i] = r.matrix() * l.inertia * r.matrix().transpose();
        }
        p
    }

    /// The joint-space mass matrix (without armature) at pose `p`.
    pub(crate) fn mass_matrix(&self, p: &ChainPose) -> JointMatrix {
        let mut m = JointMatrix::zeros();
        let mut jv = [Vector3::zeros(); DOF];
        let mut ia = [Vector3::zeros(); DOF];
        for i in 0..DOF {
            let mass = self.links[i].mass;
            for j in 0..=i {
                jv[j] = p.axes[j].cross(&(p.coms[i] - p.points[j]));
                ia[j] = p.inertias[i] * p.axes[j];
            }
            for j in 0..=i {
                for k in j..=i {
                    m[(j, k)] += mass * jv[j].dot(&jv[k]) + p.axes[j].dot(&ia[k]);
                }
            }
        }
        for j in 0..DOF {
            for k in 0..j {
                m[(j, k)] = m[(k, j)];
            }
        }
        m
    }

    /// Coriolis, centrifugal and gravity torques at pose `p` and joint velocities `qd`
    /// (Newton-Euler with the base accelerating at -g).
    pub(crate) fn bias(&self, p: &ChainPose, qd: &Joints) -> Joints {
        let mut w = Vector3::zeros();
        let mut wd = Vector3::zeros();
        let mut a_prev = -self.gravity;
        let mut p_prev = p.points[0];
        let mut force = [Vector3::zeros(); DOF];
        let mut moment = [Vector3::zeros(); DOF];
        for i in 0..DOF {
            // Joint i's point, a point of body i-1 and (on the axis) of body i.
            let r = p.points[i] - p_prev;
            let a_o = a_prev + wd.cross(&r) + w.cross(&w.cross(&r));
            let spin = p.axes[i] * qd[i];
            wd += w.cross(&spin);
            w += spin;
            let c = p.coms[i] - p.points[i];
            let a_c = a_o + wd.cross(&c) + w.cross(&w.cross(&c));
            force[i] = self.links[i].mass * a_c;
            moment[i] = p.inertias[i] * wd + w.cross(&(p.inertias[i] * w));
            a_prev = a_o;
            p_prev = p.points[i];
        }
        let mut tau = Joints::zeros();
        let mut f = Vector3::zeros();
        let mut n = Vector3::zeros();
        for i in (0..DOF).rev() {
            if i + 1 < DOF {
                n += (p.points[i + 1] - p.points[i]).cross(&f);
            }
            n += moment[i] + (p.coms[i] - p.points[i]).cross(&force[i]);
            f += force[i];
            tau[i] = p.axes[i].dot(&n);
        }
        tau
    }

    /// Each body's velocity as rapier keeps it: its centre of mass's linear velocity and
    /// its angular velocity (world).
    pub(crate) fn body_velocities(
        &self,
        p: &ChainPose,
        qd: &Joints,
    ) -> [(Vector3<f64>, Vector3<f64>); DOF] {
        velocities_at(p, qd, &p.coms)
    }

    /// Each body's frame origin's linear velocity and its angular velocity (world).
    pub(crate) fn origin_velocities(
        &self,
        p: &ChainPose,
        qd: &Joints,
    ) -> [(Vector3<f64>, Vector3<f64>); DOF] {
        velocities_at(
            p,
            qd,
            &std::array::from_fn(|i| p.bodies[i].translation.vector),
        )
    }

    /// The joint velocities after one step of `dt` from pose `p` (of the joints' `q`) at
    /// velocities `qd` under the joint torques
    /// `tau` (applied as `SimRobot` applies them) and dry-friction bounds `friction` (N m,
    /// per joint; 0 for none). The coordinates then advance by `dt` times these. `None`
    /// when the step's matrix is not positive definite (the robot then lets rapier step).
    pub(crate) fn step(
        &self,
        p: &ChainPose,
        qd: &Joints,
        tau: &Joints,
        friction: &[f64; DOF],
        dt: f64,
    ) -> Option<Joints> {
        let mut a = self.mass_matrix(p);
        let b = self.bias(p, qd);
        let mut f = Joints::zeros();
        for i in 0..DOF {
            a[(i, i)] += self.armature[i] + dt * self.damping[i];
            f[i] = tau[i] * self.torque_gain[i] - b[i] - self.damping[i] * qd[i];
        }
        let chol = a.cholesky()?;
        let mut v = qd + chol.solve(&f) * dt;
        if friction.iter().any(|&b| b > 0.0) {
            let w = chol.inverse();
            hold_by_friction(&w, friction, dt, &mut v);
        }
        v.iter().all(|x| x.is_finite()).then_some(v)
    }
}

/// The linear velocity of `at[i]`, a point moving with body i, and body i's angular
/// velocity, for each body (world).
fn velocities_at(
    p: &ChainPose,
    qd: &Joints,
    at: &[Vector3<f64>; DOF],
) -> [(Vector3<f64>, Vector3<f64>); DOF] {
    std::array::from_fn(|i| {
        let mut v = Vector3::zeros();
        let mut w = Vector3::zeros();
        for j in 0..=i {
            v += p.axes[j].cross(&(at[i] - p.points[j])) * qd[j];
            w += p.axes[j] * qd[j];
        }
        (v, w)
    })
}

/// Dry friction on velocities `v` through the inverse mass `w`: joint impulses `p_i`
/// within `+-bound_i dt` such that each joint whose bound suffices ends at rest and each
/// other slides against its impulse (projected Gauss-Seidel, swept until no impulse changes
/// by more than 1e-12 of the largest bound, at most 100 sweeps).
fn hold_by_friction(w: &JointMatrix, friction: &[f64; DOF], dt: f64, v: &mut Joints) {
    let mut p = [0.0; DOF];
    let largest = friction.iter().fold(0.0f64, |m, &b| m.max(b)) * dt;
    for _ in 0..100 {
        let mut change: f64 = 0.0;
        for i in 0..DOF {
            let bound = friction[i] * dt;
            if bound <= 0.0 {
                continue;
            }
            let next = (p[i] - v[i] / w[(i, i)]).clamp(-bound, bound);
            let d = next - p[i];
            if d != 0.0 {
                *v += w.column(i) * d;
                p[i] = next;
                change = change.max(d.abs());
            }
        }
        if change <= 1e-12 * largest {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Scene, SimRobot};
    use touchfit::dynamics::{inverse_dynamics, mass_matrix, ArmDynamics};
    use touchfit::robot::Robot;

    fn lcg(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    /// On the ideal plant the simulated arm is the model: the chain read from rapier's
    /// multibody has the model's link frames, mass matrix and Newton-Euler torques (the
    /// control library's RNEA, an independent implementation), at seeded random states.
    #[test]
    fn the_chain_read_from_the_multibody_is_the_model() {
        let mut next = lcg(3);
        for k in 0..20 {
            let q0 = Joints::from_fn(|_, _| 2.0 * next());
            let qd = Joints::from_fn(|_, _| 1.5 * next());
            let mut scene = Scene::wam_free(q0);
            scene.sensor.quantum = 0.0;
            // Random postures may reach into the table.
            scene.table = None;
            scene.physics.free_space = crate::FreeSpaceDynamics::Chain;
            let mut sim = SimRobot::new(&scene).unwrap();
            // rapier sets the bodies' masses in its first step; the chain, read then, takes
            // the second.
            sim.apply_torques(&Joints::zeros()).unwrap();
            sim.apply_torques(&Joints::zeros()).unwrap();
            assert_eq!(sim.steps_by_chain_and_rapier(), (1, 1));
            let truth = sim.truth();
            let q = truth.q;
            let free = sim.free.as_ref().expect("the chain steps free space");
            let chain = free.chain.as_ref().expect("read after rapier's first step");
            let p = chain.pose(&q);
            for i in 0..DOF {
                let d =
                    (p.bodies[i].to_homogeneous() - truth.link_poses[i].to_homogeneous()).norm();
                assert!(d < 1e-12, "case {k}: link {} frame off by {d}", i + 1);
            }
            let mut model = ArmDynamics::new(&scene.arm);
            // The bodies' masses and centres are the model's to rounding; rapier keeps an
            // inertia as principal moments and axes, and link 7's comes back 0.5 % off the
            // model's (4e-7 of 8e-5 kg m^2). The chain must simulate what rapier does, so the
            // model is compared with rapier's inertias.
            for i in 0..DOF {
                let (a, b) = (&chain.links[i], &mut model.links[i]);
                assert!((a.mass - b.mass).abs() < 1e-12 && (a.com - b.com).amax() < 1e-12);
                assert!((a.inertia - b.inertia).amax() < 0.01 * b.inertia.amax());
                b.inertia = a.inertia;
            }
            let m = mass_matrix(&model, &q);
            let dm = (chain.mass_matrix(&p) - m).amax();
            assert!(dm < 1e-12 * m.amax(), "case {k}: mass matrix off by {dm}");
            let b = inverse_dynamics(&model, &q, &qd, &Joints::zeros());
            let db = (chain.bias(&p, &qd) - b).amax();
            assert!(db < 1e-12 * b.amax().max(1.0), "case {k}: bias off by {db}");
        }
    }

    /// The friction solve's result satisfies the dry-friction law, checked directly on the
    /// impulses it implies (`W^-1 (v - v0)`) at 20 seeded cases: every impulse within its
    /// bound, a joint inside its bound at rest, a joint at its bound sliding against it.
    #[test]
    fn friction_solve_satisfies_the_dry_friction_law() {
        let mut next = lcg(7);
        for _ in 0..20 {
            let l = JointMatrix::from_fn(|r, c| if r >= c { next() } else { 0.0 });
            let w = l * l.transpose() + JointMatrix::identity() * 0.5;
            let v0 = Joints::from_fn(|_, _| next());
            let dt = 0.002;
            let friction: [f64; DOF] = std::array::from_fn(|_| (next() + 1.0) * 150.0);
            let mut v = v0;
            hold_by_friction(&w, &friction, dt, &mut v);
            let wi = w.try_inverse().unwrap();
            let p = wi * (v - v0);
            for i in 0..DOF {
                let bound = friction[i] * dt;
                assert!(
                    p[i].abs() <= bound * (1.0 + 1e-9),
                    "impulse {i} out of bounds"
                );
                if p[i].abs() < bound * (1.0 - 1e-6) {
                    assert!(v[i].abs() < 1e-9, "joint {i} inside its bound but moving");
                } else {
                    assert!(v[i] * p[i] <= 1e-12, "joint {i} slides with its friction");
                }
            }
        }
    }
}
