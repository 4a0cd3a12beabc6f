//! Rigid-body dynamics of the arm from its link inertias: recursive Newton-Euler inverse
//! dynamics `tau = M(q) qdd + C(q, qd) qd + G(q)`, the gravity model `G_hat(q)` of Eq. 17,
//! the mass matrix, energies and forward dynamics.
//!
//! Everything is computed in the world (shoulder) frame: the link frames come from forward
//! kinematics and every velocity, acceleration, force and moment is a world vector. That
//! costs a few rotations per link more than the body-frame formulation but keeps the
//! recursion short and easy to check. Joint i turns link i about the z axis of DH frame
//! i - 1 (frame 0 = world); link i's inertial data is given in DH frame i (the model file's
//! convention, [`LinkInertia`]).

use crate::kinematics::{jacobian_from_frames, Frame};
use crate::math::{Joints, Pose, DOF};
use crate::model::{ArmModel, DhRow, LinkInertia};
use nalgebra::{Matrix3, SMatrix, Vector3};

/// A 7x7 joint-space matrix (the mass matrix).
pub type JointMatrix = SMatrix<f64, DOF, DOF>;

/// Standard gravity (m/s^2).
pub const STANDARD_GRAVITY: f64 = 9.81;

/// A rigid payload held by the tool plate (the held part A), merged into link 7.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the tool-plate frame e (= DH frame 7), metres.
    pub com_e: Vector3<f64>,
    /// Inertia about its centre of mass, axes of frame e (kg m^2); zeros for a point mass.
    pub inertia_e: Matrix3<f64>,
}

impl Payload {
    /// A point mass at `com_e` in the tool-plate frame.
    #[must_use]
    pub fn point_mass(mass: f64, com_e: Vector3<f64>) -> Payload {
        Payload {
            mass,
            com_e,
            inertia_e: Matrix3::zeros(),
        }
    }
}

/// Inertia of a point mass `m` at offset `r` from a reference point (parallel-axis term).
fn point_inertia(m: f64, r: &Vector3<f64>) -> Matrix3<f64> {
    m * (Matrix3::identity() * r.norm_squared() - r * r.transpose())
}

/// Combines two bodies' inertial data (same frame) into one.
fn merge(a: &LinkInertia, b: &LinkInertia) -> LinkInertia {
    let mass = a.mass + b.mass;
    if mass <= 0.0 {
        return LinkInertia {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: a.inertia + b.inertia,
        };
    }
    let com = (a.com * a.mass + b.com * b.mass) / mass;
    // Parallel-axis theorem: each body's inertia moved from its own com to the joint com.
    let inertia = a.inertia
        + point_inertia(a.mass, &(a.com - com))
        + b.inertia
        + point_inertia(b.mass, &(b.com - com));
    LinkInertia { mass, com, inertia }
}

/// The dynamic model of the arm: DH table, link inertias (with any payload merged into
/// link 7) and the gravity vector.
///
/// This is data derived from an [`ArmModel`] and is `Copy`; a controller keeps one as its
/// gravity model `G_hat` (Eq. 17), which need not equal the plant's true dynamics.
///
/// # Example
/// ```
/// use touchfit::{ArmDynamics, ArmModel, Joints};
/// let wam = ArmModel::wam();
/// let dynamics = ArmDynamics::new(&wam);
/// // Joint 1 turns about the vertical: gravity never loads it.
/// let q = Joints::from([0.3, 1.0, -0.5, 1.2, 0.0, 0.4, 0.0]);
/// let g = dynamics.gravity_torques(&q);
/// assert!(g[0].abs() < 1e-12);
/// // The shoulder (joint 2) holds the forward-leaning arm: tens of N m.
/// assert!(g[1].abs() > 10.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmDynamics {
    /// DH rows, joint 1 first.
    pub dh: [DhRow; DOF],
    /// Link inertial data in DH frame i, link 1 first (link 7 includes the payload, if any).
    pub links: [LinkInertia; DOF],
    /// Gravitational acceleration in the world (shoulder) frame (m/s^2); default
    /// (0, 0, -9.81): the WAM stands upright on a table.
    pub gravity: Vector3<f64>,
    /// Reflected rotor inertia of each joint's motor and gearing (kg m^2), added to the
    /// diagonal of the mass matrix ("armature" in MuJoCo's terms). Zero by default: the
    /// model file has only link inertias. It does not change gravity torques.
    pub armature: Joints,
}

impl ArmDynamics {
    /// The model's dynamics with standard gravity along world -z and no payload.
    #[must_use]
    pub fn new(model: &ArmModel) -> ArmDynamics {
        ArmDynamics {
            dh: model.dh,
            links: model.links,
            gravity: Vector3::new(0.0, 0.0, -STANDARD_GRAVITY),
            armature: Joints::zeros(),
        }
    }

    /// The same dynamics under another gravity vector (world frame, m/s^2); zero turns
    /// gravity off (the gravity model then contributes nothing).
    #[must_use]
    pub fn with_gravity(mut self, gravity: Vector3<f64>) -> ArmDynamics {
        self.gravity = gravity;
        self
    }

    /// The same dynamics with reflected rotor inertias `armature` (kg m^2 per joint).
    #[must_use]
    pub fn with_armature(mut self, armature: Joints) -> ArmDynamics {
        self.armature = armature;
        self
    }

    /// The same dynamics with `payload` rigidly attached to the tool plate (added to link 7).
    #[must_use]
    pub fn with_payload(mut self, payload: &Payload) -> ArmDynamics {
        let p = LinkInertia {
            mass: payload.mass,
            com: payload.com_e,
            inertia: payload.inertia_e,
        };
        self.links[DOF - 1] = merge(&self.links[DOF - 1], &p);
        self
    }

    /// Link frames 1..7 in the world frame at `q`.
    #[must_use]
    pub fn frames(&self, q: &Joints) -> [Frame; DOF] {
        // The one DH loop of the kinematics, on this struct's own DH rows.
        crate::kinematics::dh_chain_frames(&self.dh, q)
    }

    /// Inverse dynamics by recursive Newton-Euler: the joint torques
    /// `tau = M(q) qdd + C(q, qd) qd + G(q)` that produce accelerations `qdd` at (q, qd)
    /// under this model's gravity.
    ///
    /// `G(q)` here is the torque that *holds* the arm against gravity (what the gravity
    /// compensation of Eq. 17 adds), not the gravity load itself.
    #[must_use]
    pub fn inverse_dynamics(&self, q: &Joints, qd: &Joints, qdd: &Joints) -> Joints {
        let frames = self.frames(q);
        self.rnea(&frames, qd, qdd, &self.gravity) + self.armature.component_mul(qdd)
    }

    /// RNEA on precomputed frames with an explicit gravity vector.
    fn rnea(&self, frames: &[Frame; DOF], qd: &Joints, qdd: &Joints, g: &Vector3<f64>) -> Joints {
        // Forward pass: angular velocity/acceleration of each link, linear acceleration of
        // each link's frame origin and centre of mass. Gravity enters as an upward
        // acceleration of the base (the usual trick), so every link "feels" -g.
        let mut w = Vector3::zeros();
        let mut wd = Vector3::zeros();
        let mut a_prev = -g; // acceleration of the origin of frame i-1 (a point on link i-1)
        let mut o_prev = Vector3::zeros();
        let mut z_prev = Vector3::z();
        let mut force = [Vector3::zeros(); DOF]; // m a_c of link i
        let mut moment = [Vector3::zeros(); DOF]; // I wd + w x I w of link i, about its com
        let mut com_w = [Vector3::zeros(); DOF];
        let mut axes = [Vector3::zeros(); DOF];
        let mut origins = [Vector3::zeros(); DOF];
        for i in 0..DOF {
            let f = &frames[i];
            axes[i] = z_prev;
            origins[i] = o_prev;
            let w_new = w + z_prev * qd[i];
            wd = wd + z_prev * qdd[i] + w.cross(&(z_prev * qd[i]));
            w = w_new;
            // The joint axis passes through o_{i-1}, so that point moves with link i as it
            // did with link i-1.
            let r = f.p - o_prev;
            let a_o = a_prev + wd.cross(&r) + w.cross(&w.cross(&r));
            let link = &self.links[i];
            let c = f.r * link.com;
            com_w[i] = f.p + c;
            let a_c = a_o + wd.cross(&c) + w.cross(&w.cross(&c));
            let inertia_w = f.r * link.inertia * f.r.transpose();
            force[i] = link.mass * a_c;
            moment[i] = inertia_w * wd + w.cross(&(inertia_w * w));
            a_prev = a_o;
            o_prev = f.p;
            z_prev = f.r.column(2).into_owned();
        }
        // Backward pass: the force and moment that link i-1 exerts on link i through joint
        // i, moments taken about the joint origin o_{i-1}; tau_i is its axial component.
        let mut tau = Joints::zeros();
        let mut f_next = Vector3::zeros();
        let mut n_next = Vector3::zeros(); // about o_i (origin of frame i)
        for i in (0..DOF).rev() {
            let o = origins[i];
            let f_i = force[i] + f_next;
            let n_i = moment[i]
                + n_next
                + (com_w[i] - o).cross(&force[i])
                + (frames[i].p - o).cross(&f_next);
            tau[i] = n_i.dot(&axes[i]);
            f_next = f_i;
            n_next = n_i;
        }
        tau
    }

    /// The gravity torques `G(q)` (N m) that hold the arm still at `q`: the gravity model
    /// `G_hat` of Eq. 17.
    #[must_use]
    pub fn gravity_torques(&self, q: &Joints) -> Joints {
        let frames = self.frames(q);
        let z = Joints::zeros();
        self.rnea(&frames, &z, &z, &self.gravity)
    }

    /// Coriolis and centrifugal torques `C(q, qd) qd` (no gravity).
    #[must_use]
    pub fn coriolis_torques(&self, q: &Joints, qd: &Joints) -> Joints {
        let frames = self.frames(q);
        self.rnea(&frames, qd, &Joints::zeros(), &Vector3::zeros())
    }

    /// The joint-space mass matrix `M(q)`, column j being the RNEA torques for a unit
    /// acceleration of joint j with zero velocity and no gravity.
    #[must_use]
    pub fn mass_matrix(&self, q: &Joints) -> JointMatrix {
        let frames = self.frames(q);
        let z = Joints::zeros();
        let g0 = Vector3::zeros();
        let mut m = JointMatrix::zeros();
        for j in 0..DOF {
            let mut e = Joints::zeros();
            e[j] = 1.0;
            m.set_column(j, &self.rnea(&frames, &z, &e, &g0));
            m[(j, j)] += self.armature[j];
        }
        // Symmetric in exact arithmetic; make it so to rounding for the Cholesky users.
        (m + m.transpose()) * 0.5
    }

    /// Forward dynamics: the accelerations `qdd = M^-1 (tau - C qd - G)` under joint torques
    /// `tau`. `None` if the mass matrix is not positive definite (a degenerate model).
    #[must_use]
    pub fn forward_dynamics(&self, q: &Joints, qd: &Joints, tau: &Joints) -> Option<Joints> {
        let frames = self.frames(q);
        let bias = self.rnea(&frames, qd, &Joints::zeros(), &self.gravity);
        let z = Joints::zeros();
        let g0 = Vector3::zeros();
        let mut m = JointMatrix::zeros();
        for j in 0..DOF {
            let mut e = Joints::zeros();
            e[j] = 1.0;
            m.set_column(j, &self.rnea(&frames, &z, &e, &g0));
            m[(j, j)] += self.armature[j];
        }
        let m = (m + m.transpose()) * 0.5;
        m.cholesky().map(|c| c.solve(&(tau - bias)))
    }

    /// World position of each link's centre of mass at `q`.
    #[must_use]
    pub fn com_positions(&self, q: &Joints) -> [Vector3<f64>; DOF] {
        let f = self.frames(q);
        std::array::from_fn(|i| f[i].p + f[i].r * self.links[i].com)
    }

    /// Potential energy `V(q) = -sum m_i g . p_com_i` (J), zero at the shoulder height.
    #[must_use]
    pub fn potential_energy(&self, q: &Joints) -> f64 {
        let c = self.com_positions(q);
        (0..DOF)
            .map(|i| -self.links[i].mass * self.gravity.dot(&c[i]))
            .sum()
    }

    /// Kinetic energy `sum 0.5 m v_c^2 + 0.5 w^T I w` (J), summed link by link from the
    /// Jacobian of each centre of mass (an independent route to `0.5 qd^T M qd`).
    #[must_use]
    pub fn kinetic_energy(&self, q: &Joints, qd: &Joints) -> f64 {
        let f = self.frames(q);
        let mut e = 0.0;
        for i in 0..DOF {
            let link = &self.links[i];
            let c = f[i].p + f[i].r * link.com;
            let mut j = jacobian_from_frames(&f, &c);
            // Link i moves only with joints 1..i.
            for k in (i + 1)..DOF {
                j.column_mut(k).fill(0.0);
            }
            let t = j * qd;
            let v = t.fixed_rows::<3>(0).into_owned();
            let w = t.fixed_rows::<3>(3).into_owned();
            let inertia_w = f[i].r * link.inertia * f[i].r.transpose();
            e += 0.5 * link.mass * v.norm_squared() + 0.5 * w.dot(&(inertia_w * w));
        }
        // Rotors spin with their joint (the reflected-inertia approximation).
        e + 0.5 * qd.dot(&self.armature.component_mul(qd))
    }

    /// The tool-plate pose at `q` under this model's DH table.
    #[must_use]
    pub fn tool_pose(&self, q: &Joints) -> Pose {
        self.frames(q)[DOF - 1].to_pose()
    }
}

/// The gravity torques `G(q)` (N m) of the model under standard gravity along world -z,
/// without payload: the gravity model of Eq. 17.
#[must_use]
pub fn gravity_torques(model: &ArmModel, q: &Joints) -> Joints {
    ArmDynamics::new(model).gravity_torques(q)
}

/// Inverse dynamics `tau = M(q) qdd + C(q, qd) qd + G(q)` of the model under standard
/// gravity, without payload.
#[must_use]
pub fn inverse_dynamics(model: &ArmModel, q: &Joints, qd: &Joints, qdd: &Joints) -> Joints {
    ArmDynamics::new(model).inverse_dynamics(q, qd, qdd)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::link_frames;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_q(m: &ArmModel, rng: &mut ChaCha8Rng) -> Joints {
        Joints::from_fn(|i, _| rng.random_range(m.joint_min[i]..m.joint_max[i]))
    }

    fn random_v(rng: &mut ChaCha8Rng, s: f64) -> Joints {
        Joints::from_fn(|_, _| rng.random_range(-s..s))
    }

    fn dynamics_with_payload() -> ArmDynamics {
        ArmDynamics::new(&ArmModel::wam())
            .with_armature(Joints::from([0.3, 0.3, 0.1, 0.1, 0.01, 0.01, 0.002]))
            .with_payload(&Payload {
                mass: 0.8,
                com_e: Vector3::new(0.01, -0.02, 0.09),
                inertia_e: Matrix3::from_diagonal(&Vector3::new(2e-3, 2.5e-3, 1e-3)),
            })
    }

    #[test]
    fn gravity_is_the_gradient_of_potential_energy() {
        let mut rng = ChaCha8Rng::seed_from_u64(81);
        let m = ArmModel::wam();
        for d in [ArmDynamics::new(&m), dynamics_with_payload()] {
            for _ in 0..100 {
                let q = random_q(&m, &mut rng);
                let g = d.gravity_torques(&q);
                let h = 1e-6;
                for i in 0..DOF {
                    let mut qp = q;
                    qp[i] += h;
                    let mut qm = q;
                    qm[i] -= h;
                    let fd = (d.potential_energy(&qp) - d.potential_energy(&qm)) / (2.0 * h);
                    assert!((g[i] - fd).abs() < 1e-6, "joint {i}: {} vs {fd}", g[i]);
                }
            }
        }
    }

    #[test]
    fn gravity_by_hand_for_a_horizontal_upper_arm() {
        // q2 = pi/2 turns the upper arm (links 3..7) horizontal along +x with the other
        // joints at zero. Joint 2's torque is then the total moment of links 2..7 about the
        // shoulder: sum m_i g * x_com_i (a pendulum computed by hand from the coms).
        let m = ArmModel::wam();
        let d = ArmDynamics::new(&m);
        let mut q = Joints::zeros();
        q[1] = std::f64::consts::FRAC_PI_2;
        let c = d.com_positions(&q);
        // Joint 2 turns about z of frame 1 = world +y (alpha1 = -pi/2 turns z onto +y).
        let f = d.frames(&q);
        let axis = Vector3::y();
        assert!((f[0].r.column(2) - axis).norm() < 1e-12);
        // Links 3.. lie along +x: q2 = pi/2 about +y turns the upper arm from +z to +x.
        assert!(f[2].p.x > 0.54 && f[2].p.z.abs() < 0.05, "{:?}", f[2].p);
        let mut by_hand = 0.0;
        for i in 1..DOF {
            // The weight's moment about the shoulder, projected on the joint axis, is the
            // load; the holding torque is its negative.
            let weight = Vector3::new(0.0, 0.0, -STANDARD_GRAVITY * m.links[i].mass);
            by_hand -= c[i].cross(&weight).dot(&axis);
        }
        let g = d.gravity_torques(&q);
        assert!((g[1] - by_hand).abs() < 1e-9, "{} vs {by_hand}", g[1]);
        // Weight at +x loads +y positively (x cross -z = +y), so holding is negative; about
        // 6 kg of arm at ~0.3-0.5 m gives tens of N m.
        assert!(g[1] < -20.0 && g[1] > -80.0, "{}", g[1]);
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite_and_gives_kinetic_energy() {
        let mut rng = ChaCha8Rng::seed_from_u64(82);
        let m = ArmModel::wam();
        for d in [ArmDynamics::new(&m), dynamics_with_payload()] {
            for _ in 0..200 {
                let q = random_q(&m, &mut rng);
                let qd = random_v(&mut rng, 2.0);
                let frames = d.frames(&q);
                let mut raw = JointMatrix::zeros();
                for j in 0..DOF {
                    let mut e = Joints::zeros();
                    e[j] = 1.0;
                    raw.set_column(j, &d.rnea(&frames, &Joints::zeros(), &e, &Vector3::zeros()));
                }
                assert!((raw - raw.transpose()).norm() < 1e-12 * raw.norm());
                let mm = d.mass_matrix(&q);
                assert!(mm.symmetric_eigenvalues().iter().all(|&e| e > 0.0));
                let ke_m = 0.5 * qd.dot(&(mm * qd));
                let ke = d.kinetic_energy(&q, &qd);
                assert!((ke - ke_m).abs() < 1e-10 * ke.max(1.0), "{ke} vs {ke_m}");
            }
        }
    }

    #[test]
    fn coriolis_matches_christoffel_symbols_of_the_mass_matrix() {
        // c_k = sum_ij (dM_kj/dq_i - 0.5 dM_ij/dq_k) qd_i qd_j, dM by central differences.
        let mut rng = ChaCha8Rng::seed_from_u64(83);
        let m = ArmModel::wam();
        let d = dynamics_with_payload();
        for _ in 0..30 {
            let q = random_q(&m, &mut rng);
            let qd = random_v(&mut rng, 1.5);
            let h = 1e-6;
            let dm: Vec<JointMatrix> = (0..DOF)
                .map(|i| {
                    let mut qp = q;
                    qp[i] += h;
                    let mut qm = q;
                    qm[i] -= h;
                    (d.mass_matrix(&qp) - d.mass_matrix(&qm)) / (2.0 * h)
                })
                .collect();
            let mut c = Joints::zeros();
            for k in 0..DOF {
                for i in 0..DOF {
                    for j in 0..DOF {
                        c[k] += (dm[i][(k, j)] - 0.5 * dm[k][(i, j)]) * qd[i] * qd[j];
                    }
                }
            }
            let rnea = d.coriolis_torques(&q, &qd);
            assert!((rnea - c).norm() < 1e-6, "{rnea:?} vs {c:?}");
            // Energy identity: qd^T C qd = 0.5 qd^T Mdot qd.
            let mdot: JointMatrix = (0..DOF).map(|i| dm[i] * qd[i]).sum();
            assert!((qd.dot(&rnea) - 0.5 * qd.dot(&(mdot * qd))).abs() < 1e-6);
        }
    }

    #[test]
    fn inverse_dynamics_is_the_sum_of_its_parts_and_forward_dynamics_inverts_it() {
        let mut rng = ChaCha8Rng::seed_from_u64(84);
        let m = ArmModel::wam();
        let d = dynamics_with_payload().with_gravity(Vector3::new(0.3, -1.0, -9.7));
        for _ in 0..100 {
            let q = random_q(&m, &mut rng);
            let qd = random_v(&mut rng, 2.0);
            let qdd = random_v(&mut rng, 5.0);
            let tau = d.inverse_dynamics(&q, &qd, &qdd);
            let parts =
                d.mass_matrix(&q) * qdd + d.coriolis_torques(&q, &qd) + d.gravity_torques(&q);
            assert!((tau - parts).norm() < 1e-9 * tau.norm().max(1.0));
            let back = d.forward_dynamics(&q, &qd, &tau).unwrap();
            assert!((back - qdd).norm() < 1e-7 * qdd.norm().max(1.0));
        }
    }

    #[test]
    fn payload_merge_preserves_mass_and_first_moment() {
        let d0 = ArmDynamics::new(&ArmModel::wam());
        let d1 = dynamics_with_payload();
        let l0 = d0.links[6];
        let l1 = d1.links[6];
        assert!((l1.mass - (l0.mass + 0.8)).abs() < 1e-15);
        let moment = l0.com * l0.mass + Vector3::new(0.01, -0.02, 0.09) * 0.8;
        assert!((l1.com * l1.mass - moment).norm() < 1e-15);
        // The payload's weight adds exactly its point-mass gravity torques: compare against
        // J_p^T of the payload com times its weight.
        let m = ArmModel::wam();
        let q = Joints::from([0.3, 0.8, -0.4, 1.2, 0.5, -0.7, 0.9]);
        let f = d0.frames(&q);
        let p = f[6].p + f[6].r * Vector3::new(0.01, -0.02, 0.09);
        let j = jacobian_from_frames(&link_frames(&m, &q), &p);
        let weight = Vector3::new(0.0, 0.0, -STANDARD_GRAVITY * 0.8);
        let extra = -(j.fixed_rows::<3>(0).transpose() * weight);
        let diff = d1.gravity_torques(&q) - d0.gravity_torques(&q);
        assert!((diff - extra).norm() < 1e-12, "{diff:?} vs {extra:?}");
    }

    #[test]
    fn zero_gravity_gives_zero_gravity_torques() {
        let m = ArmModel::wam();
        let d = ArmDynamics::new(&m).with_gravity(Vector3::zeros());
        assert_eq!(d.gravity_torques(&m.home), Joints::zeros());
        assert_eq!(
            gravity_torques(&m, &m.home),
            ArmDynamics::new(&m).gravity_torques(&m.home)
        );
    }
}
