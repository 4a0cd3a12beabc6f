//! The algorithms over an [`ArmDynamics`] model: recursive Newton-Euler ([`rnea`]) and what
//! is built from it (inverse dynamics, the gravity model of Eq. 17, Coriolis torques, the
//! mass matrix, forward dynamics), and the energies that check them.
//!
//! Everything is computed in the world (shoulder) frame: the link frames come from the DH
//! chain ([`dh_chain_frames`]) and every velocity, acceleration, force and moment is a world
//! vector.

use super::{ArmDynamics, JointMatrix};
use crate::kinematics::{dh_chain_frames, jacobian_from_frames, Frame};
use crate::math::{Joints, DOF};
use nalgebra::Vector3;

/// Recursive Newton-Euler on the link frames `frames` (at some q, from
/// [`dh_chain_frames`] over `model.dh`) with the explicit gravity vector `gravity`: the joint
/// torques `M(q) qdd + C(q, qd) qd + G(q)` of the links alone, *without* the armature term
/// (which [`inverse_dynamics`] and [`mass_matrix`] add).
///
/// Gravity enters as an upward acceleration `-gravity` of the base (the usual trick), so
/// `G(q)` is the torque that holds the arm.
#[must_use]
pub fn rnea(
    model: &ArmDynamics,
    frames: &[Frame; DOF],
    qd: &Joints,
    qdd: &Joints,
    gravity: &Vector3<f64>,
) -> Joints {
    // Forward pass: angular velocity/acceleration of each link, linear acceleration of
    // each link's frame origin and centre of mass; every link "feels" -g.
    let mut w = Vector3::zeros();
    let mut wd = Vector3::zeros();
    let mut a_prev = -gravity; // acceleration of the origin of frame i-1 (a point on link i-1)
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
        let link = &model.links[i];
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
        let n_i =
            moment[i] + n_next + (com_w[i] - o).cross(&force[i]) + (frames[i].p - o).cross(&f_next);
        tau[i] = n_i.dot(&axes[i]);
        f_next = f_i;
        n_next = n_i;
    }
    tau
}

/// Inverse dynamics by recursive Newton-Euler: the joint torques
/// `tau = M(q) qdd + C(q, qd) qd + G(q)` that produce accelerations `qdd` at (q, qd)
/// under the model's gravity, armature included.
///
/// `G(q)` here is the torque that *holds* the arm against gravity (what the gravity
/// compensation of Eq. 17 adds), not the gravity load itself.
#[must_use]
pub fn inverse_dynamics(model: &ArmDynamics, q: &Joints, qd: &Joints, qdd: &Joints) -> Joints {
    let frames = dh_chain_frames(&model.dh, q);
    rnea(model, &frames, qd, qdd, &model.gravity) + model.armature.component_mul(qdd)
}

/// The gravity torques `G(q)` (N m) that hold the arm still at `q`: the gravity model
/// `G_hat` of Eq. 17.
#[must_use]
pub fn gravity_torques(model: &ArmDynamics, q: &Joints) -> Joints {
    gravity_torques_at(model, &dh_chain_frames(&model.dh, q))
}

/// [`gravity_torques`] on the link frames `frames` (at some q, from [`dh_chain_frames`]
/// over `model.dh`). With the arm at rest, RNEA's recursion reduces to statics: joint i
/// holds the moment about its axis of the weight of links i..7,
/// `tau_i = z_{i-1} . ((S_i - M_i o_{i-1}) x (-g))`, where `M_i` is their mass and `S_i` their
/// first moment (the sum of mass times centre of mass). No inertia is rotated and no
/// acceleration propagated: the control loop calls this every tick.
#[must_use]
pub fn gravity_torques_at(model: &ArmDynamics, frames: &[Frame; DOF]) -> Joints {
    let mut tau = Joints::zeros();
    let mut mass = 0.0;
    let mut first_moment = Vector3::zeros();
    let up = -model.gravity;
    for i in (0..DOF).rev() {
        let f = &frames[i];
        let link = &model.links[i];
        mass += link.mass;
        first_moment += (f.p + f.r * link.com) * link.mass;
        let (o, z) = match i {
            0 => (Vector3::zeros(), Vector3::z()),
            _ => (frames[i - 1].p, frames[i - 1].r.column(2).into_owned()),
        };
        tau[i] = z.dot(&(first_moment - o * mass).cross(&up));
    }
    tau
}

/// Coriolis and centrifugal torques `C(q, qd) qd` (no gravity).
#[must_use]
pub fn coriolis_torques(model: &ArmDynamics, q: &Joints, qd: &Joints) -> Joints {
    let frames = dh_chain_frames(&model.dh, q);
    rnea(model, &frames, qd, &Joints::zeros(), &Vector3::zeros())
}

/// The joint-space mass matrix `M(q)`, column j being the RNEA torques for a unit
/// acceleration of joint j with zero velocity and no gravity, plus the armature on the
/// diagonal.
#[must_use]
pub fn mass_matrix(model: &ArmDynamics, q: &Joints) -> JointMatrix {
    mass_matrix_at(model, &dh_chain_frames(&model.dh, q))
}

/// [`mass_matrix`] on precomputed link frames.
fn mass_matrix_at(model: &ArmDynamics, frames: &[Frame; DOF]) -> JointMatrix {
    let z = Joints::zeros();
    let g0 = Vector3::zeros();
    let mut m = JointMatrix::zeros();
    for j in 0..DOF {
        let mut e = Joints::zeros();
        e[j] = 1.0;
        m.set_column(j, &rnea(model, frames, &z, &e, &g0));
        m[(j, j)] += model.armature[j];
    }
    // Symmetric in exact arithmetic; make it so to rounding for the Cholesky users.
    (m + m.transpose()) * 0.5
}

/// Forward dynamics: the accelerations `qdd = M^-1 (tau - C qd - G)` under joint torques
/// `tau`. `None` if the mass matrix is not positive definite (a degenerate model).
#[must_use]
pub fn forward_dynamics(
    model: &ArmDynamics,
    q: &Joints,
    qd: &Joints,
    tau: &Joints,
) -> Option<Joints> {
    let frames = dh_chain_frames(&model.dh, q);
    let bias = rnea(model, &frames, qd, &Joints::zeros(), &model.gravity);
    let m = mass_matrix_at(model, &frames);
    m.cholesky().map(|c| c.solve(&(tau - bias)))
}

/// World position of each link's centre of mass at `q`.
#[must_use]
pub fn com_positions(model: &ArmDynamics, q: &Joints) -> [Vector3<f64>; DOF] {
    let f = dh_chain_frames(&model.dh, q);
    std::array::from_fn(|i| f[i].p + f[i].r * model.links[i].com)
}

/// Potential energy `V(q) = -sum m_i g . p_com_i` (J), zero at the shoulder height.
#[must_use]
pub fn potential_energy(model: &ArmDynamics, q: &Joints) -> f64 {
    let c = com_positions(model, q);
    (0..DOF)
        .map(|i| -model.links[i].mass * model.gravity.dot(&c[i]))
        .sum()
}

/// Kinetic energy `sum 0.5 m v_c^2 + 0.5 w^T I w` (J), summed link by link from the
/// Jacobian of each centre of mass (an independent route to `0.5 qd^T M qd`).
#[must_use]
pub fn kinetic_energy(model: &ArmDynamics, q: &Joints, qd: &Joints) -> f64 {
    let f = dh_chain_frames(&model.dh, q);
    let mut e = 0.0;
    for i in 0..DOF {
        let link = &model.links[i];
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
    e + 0.5 * qd.dot(&model.armature.component_mul(qd))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{Payload, STANDARD_GRAVITY};
    use crate::kinematics::link_frames;
    use crate::model::ArmModel;
    use nalgebra::Matrix3;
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
                let g = gravity_torques(&d, &q);
                let h = 1e-6;
                for i in 0..DOF {
                    let mut qp = q;
                    qp[i] += h;
                    let mut qm = q;
                    qm[i] -= h;
                    let fd = (potential_energy(&d, &qp) - potential_energy(&d, &qm)) / (2.0 * h);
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
        let c = com_positions(&d, &q);
        // Joint 2 turns about z of frame 1 = world +y (alpha1 = -pi/2 turns z onto +y).
        let f = dh_chain_frames(&d.dh, &q);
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
        let g = gravity_torques(&d, &q);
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
                let frames = dh_chain_frames(&d.dh, &q);
                let mut raw = JointMatrix::zeros();
                for j in 0..DOF {
                    let mut e = Joints::zeros();
                    e[j] = 1.0;
                    raw.set_column(
                        j,
                        &rnea(&d, &frames, &Joints::zeros(), &e, &Vector3::zeros()),
                    );
                }
                assert!((raw - raw.transpose()).norm() < 1e-12 * raw.norm());
                let mm = mass_matrix(&d, &q);
                assert!(mm.symmetric_eigenvalues().iter().all(|&e| e > 0.0));
                let ke_m = 0.5 * qd.dot(&(mm * qd));
                let ke = kinetic_energy(&d, &q, &qd);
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
                    (mass_matrix(&d, &qp) - mass_matrix(&d, &qm)) / (2.0 * h)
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
            let rnea = coriolis_torques(&d, &q, &qd);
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
            let tau = inverse_dynamics(&d, &q, &qd, &qdd);
            let parts =
                mass_matrix(&d, &q) * qdd + coriolis_torques(&d, &q, &qd) + gravity_torques(&d, &q);
            assert!((tau - parts).norm() < 1e-9 * tau.norm().max(1.0));
            let back = forward_dynamics(&d, &q, &qd, &tau).unwrap();
            assert!((back - qdd).norm() < 1e-7 * qdd.norm().max(1.0));
        }
    }

    #[test]
    fn payload_adds_its_point_mass_gravity_torques() {
        let d0 = ArmDynamics::new(&ArmModel::wam());
        let d1 = dynamics_with_payload();
        // The payload's weight adds exactly its point-mass gravity torques: compare against
        // J_p^T of the payload com times its weight.
        let m = ArmModel::wam();
        let q = Joints::from([0.3, 0.8, -0.4, 1.2, 0.5, -0.7, 0.9]);
        let f = dh_chain_frames(&d0.dh, &q);
        let p = f[6].p + f[6].r * Vector3::new(0.01, -0.02, 0.09);
        let j = jacobian_from_frames(&link_frames(&m, &q), &p);
        let weight = Vector3::new(0.0, 0.0, -STANDARD_GRAVITY * 0.8);
        let extra = -(j.fixed_rows::<3>(0).transpose() * weight);
        let diff = gravity_torques(&d1, &q) - gravity_torques(&d0, &q);
        assert!((diff - extra).norm() < 1e-12, "{diff:?} vs {extra:?}");
    }

    #[test]
    fn rnea_runs_on_the_frames_of_the_one_dh_loop() {
        // The dynamics' frames are the kinematics' link frames, bit for bit (one DH loop).
        let m = ArmModel::wam();
        let d = ArmDynamics::new(&m);
        let q = Joints::from([0.3, 0.8, -0.4, 1.2, 0.5, -0.7, 0.9]);
        assert_eq!(dh_chain_frames(&d.dh, &q), link_frames(&m, &q));
        let qd = Joints::from([0.1, -0.2, 0.3, 0.0, 0.5, -0.1, 0.2]);
        let qdd = Joints::from([1.0, 0.5, -0.5, 0.2, 0.0, 0.3, -1.0]);
        let by_parts = rnea(&d, &link_frames(&m, &q), &qd, &qdd, &d.gravity);
        assert_eq!(inverse_dynamics(&d, &q, &qd, &qdd), by_parts);
    }

    #[test]
    fn the_static_gravity_pass_is_rnea_at_rest() {
        // The gravity model of the control loop against the full recursion with zero
        // velocity and acceleration, with and without a payload, at random configurations.
        let mut rng = ChaCha8Rng::seed_from_u64(77);
        let m = ArmModel::wam();
        for d in [ArmDynamics::new(&m), dynamics_with_payload()] {
            for _ in 0..200 {
                let q = random_q(&m, &mut rng);
                let frames = dh_chain_frames(&d.dh, &q);
                let z = Joints::zeros();
                let full = rnea(&d, &frames, &z, &z, &d.gravity);
                let fast = gravity_torques_at(&d, &frames);
                assert!(
                    (full - fast).amax() <= 1e-12 * full.amax().max(1.0),
                    "{full} {fast}"
                );
            }
        }
    }

    #[test]
    fn zero_gravity_gives_zero_gravity_torques() {
        let m = ArmModel::wam();
        let d = ArmDynamics::new(&m).with_gravity(Vector3::zeros());
        assert_eq!(gravity_torques(&d, &m.home), Joints::zeros());
    }
}
