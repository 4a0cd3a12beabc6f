//! The joint-space PID with a saturated integral and a saturated total output (Eqs. 17-19),
//! and the torque command that adds the gravity model to it.
//!
//! # Sign convention
//! The dissertation writes the error as `Theta(t) - Theta_d` (Eq. 17) with positive
//! gains, which read literally would push the arm *away* from its target; libbarrett
//! computes `reference - feedback`. Here the error is
//!
//! ```text
//! e = q_d - q          (desired minus sensed)
//! e_dot = qd_d - qd    (desired minus sensed velocity)
//! ```
//!
//! so that with positive gains `Kp e` is a restoring torque: a joint below its target gets
//! a positive torque. The derivative term acts on the error derivative with the desired
//! velocity given analytically by the trajectory (no numerical differentiation of noisy
//! encoder readings); with a desired velocity of zero it is Eq. 17's pure damping
//! `-Kd qd`. The full law:
//!
//! ```text
//! tau = G_hat(q) + sat( Kp e + Kd e_dot + I, w ),   I = sat( I + Ki e dt, v )
//! ```
//!
//! The integral state `I` is the integral *term* (N m), clamped every tick: it never winds
//! up beyond `v`. (Eq. 17 saturates `Ki * integral(e)`; with an unbounded integral that
//! behaves the same until the error changes sign, after which the literal form would stay
//! saturated for as long as it had wound up; libbarrett clamps the accumulator as here.)

use crate::dynamics::{gravity_torques, gravity_torques_at, ArmDynamics};
use crate::kinematics::Frame;
use crate::math::{Joints, DOF};
use crate::model::{ArmModel, DhRow};

/// Saturation of Eqs. 18-19, joint by joint: each `x_i` clamped into `[-|k_i|, |k_i|]`.
///
/// NaN stays NaN (so the robot's torque check catches it) and a bound `k_i` of infinity
/// leaves the value unchanged.
///
/// # Example
/// ```
/// use touchfit::{control::saturate, math::Joints};
/// let x = Joints::from([3.0, -3.0, 0.5, 0.0, 9.0, -9.0, 1.0]);
/// let k = Joints::from([1.0, 1.0, 1.0, 1.0, -2.0, 2.0, 1.0]);
/// let s = saturate(&x, &k);
/// assert_eq!(s, Joints::from([1.0, -1.0, 0.5, 0.0, 2.0, -2.0, 1.0]));
/// ```
#[must_use]
pub fn saturate(x: &Joints, k: &Joints) -> Joints {
    Joints::from_fn(|i, _| {
        let k = k[i].abs();
        // Eq. 19 written out (clamp would panic on a NaN limit).
        if x[i] > k {
            k
        } else if x[i] < -k {
            -k
        } else {
            x[i]
        }
    })
}

/// Gains of the joint PID (diagonal matrices as vectors, joint 1 first).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    /// Proportional gains `Kp` (N m / rad).
    pub kp: Joints,
    /// Integral gains `Ki` (N m / (rad s)).
    pub ki: Joints,
    /// Derivative gains `Kd` (N m s / rad).
    pub kd: Joints,
}

impl PidGains {
    /// libbarrett's joint-position gains from the model file.
    #[must_use]
    pub fn from_model(model: &ArmModel) -> PidGains {
        PidGains {
            kp: model.control.kp,
            ki: model.control.ki,
            kd: model.control.kd,
        }
    }
}

impl PidGains {
    /// Armature (reflected rotor inertia, kg m^2) per joint that keeps a PD loop with these
    /// gains, sampled with period `period` and zero-order hold, well damped on any link
    /// inertia: `2 kd T`, so that `kd T / I <= 0.5` (spectral radius ~0.75 or less, see
    /// [`zoh_pd_spectral_radius`]).
    ///
    /// Why: on the bare link inertias of the model file, libbarrett's wrist gains are
    /// unstable at 500 Hz: joint 7 sees `M_77 = 4.0e-5 kg m^2`, `kd T / I = 2.5`, spectral
    /// radius 1.6. The real WAM's motors and cable reductions add reflected rotor inertia
    /// that the file does not carry (libbarrett does not model it); a plant model (test
    /// double or simulator) without it chatters at the wrist.
    #[must_use]
    pub fn stabilising_armature(&self, period: f64) -> Joints {
        self.kd * (2.0 * period)
    }
}

/// Spectral radius of one joint's PD loop `u = -kp q - kd qd` on a pure inertia
/// `inertia`, sampled every `period` with the torque held constant in between (zero-order
/// hold). Below 1 is stable; the closer to 0 the faster the decay per tick.
#[must_use]
pub fn zoh_pd_spectral_radius(kp: f64, kd: f64, inertia: f64, period: f64) -> f64 {
    // Exact discretisation of q'' = u / I over one period with u held:
    // q+ = q + T v + T^2 u / 2I, v+ = v + T u / I.
    let t = period;
    let a = 1.0 - kp * t * t / (2.0 * inertia);
    let b = t - kd * t * t / (2.0 * inertia);
    let c = -kp * t / inertia;
    let d = 1.0 - kd * t / inertia;
    let tr = a + d;
    let det = a * d - b * c;
    let disc = tr * tr / 4.0 - det;
    if disc >= 0.0 {
        let s = disc.sqrt();
        (tr / 2.0 + s).abs().max((tr / 2.0 - s).abs())
    } else {
        // Complex pair: |lambda|^2 = det.
        det.sqrt()
    }
}

/// A joint PID with saturated integral and output (Eqs. 17-19). Small and `Copy`: gains
/// and limits are plain data, the only state is the integral term.
///
/// # Example
/// ```
/// use touchfit::{model::ArmModel, control::JointPid, math::Joints};
/// let wam = ArmModel::wam();
/// let mut pid = JointPid::experiments(&wam);
/// let q_d = Joints::from([0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0]);
/// // Joint 2 is 0.1 rad short of its target: Kp e = 250 N m, saturated to 15 N m.
/// let tau = pid.update(0.002, &q_d, &Joints::zeros(), &Joints::zeros(), &Joints::zeros());
/// assert_eq!(tau[1], 15.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointPid {
    /// The gains.
    pub gains: PidGains,
    /// Saturation `v` of the integral term `I` (N m), Eq. 17: a bound of its own, on the
    /// integral's share of the output, not on the joint torque (every constructor here sets
    /// it to `torque_limits`, capped by it in [`JointPid::with_torque_limits`]).
    pub integral_limits: Joints,
    /// The joint torque limits: saturation `w` of the PID output (N m), Eq. 17; the gravity
    /// model is added outside. The model file's `[control] torque_limits`, the task's
    /// `[arm] torque_limits`.
    pub torque_limits: Joints,
    /// The integral term `sat(Ki * integral of e, v)` (N m).
    integral: Joints,
}

impl JointPid {
    /// A PID with the given gains and limits, integral at zero.
    #[must_use]
    pub fn new(gains: PidGains, integral_limits: Joints, torque_limits: Joints) -> JointPid {
        JointPid {
            gains,
            integral_limits,
            torque_limits,
            integral: Joints::zeros(),
        }
    }

    /// libbarrett's gains with the dissertation's experimental torque limits (10, 15, 5, 5,
    /// 1, 2, 1 N m, Chapter 5). The integral is limited to the same values: it can never
    /// contribute more than the whole output anyway.
    #[must_use]
    pub fn experiments(model: &ArmModel) -> JointPid {
        let w = model.control.torque_limits;
        JointPid::new(PidGains::from_model(model), w, w)
    }

    /// libbarrett's gains and its default torque limits (25, 20, 15, 15, 5, 5, 5 N m).
    #[must_use]
    pub fn libbarrett(model: &ArmModel) -> JointPid {
        let w = model.control.torque_limits_libbarrett;
        JointPid::new(PidGains::from_model(model), w, w)
    }

    /// The same PID with other torque limits `w` (and the integral limits capped to them).
    #[must_use]
    pub fn with_torque_limits(mut self, w: Joints) -> JointPid {
        self.torque_limits = w;
        self.integral_limits =
            Joints::from_fn(|i, _| self.integral_limits[i].abs().min(w[i].abs()));
        self
    }

    /// The current integral term (N m).
    #[must_use]
    pub fn integral(&self) -> Joints {
        self.integral
    }

    /// Clears the integral (start of a new move).
    pub fn reset(&mut self) {
        self.integral = Joints::zeros();
    }

    /// One control tick of length `dt` (s): desired position and velocity `q_d`, `qd_d`,
    /// sensed `q`, `qd`. Returns the saturated PID torque `sat(Kp e + Kd e_dot + I, w)`
    /// (without gravity compensation) and advances the integral.
    pub fn update(
        &mut self,
        dt: f64,
        q_d: &Joints,
        qd_d: &Joints,
        q: &Joints,
        qd: &Joints,
    ) -> Joints {
        let e = q_d - q;
        let e_dot = qd_d - qd;
        // Integrate first (backward Euler): the newest error counts this tick.
        let acc = self.integral + self.gains.ki.component_mul(&e) * dt;
        self.integral = saturate(&acc, &self.integral_limits);
        let raw =
            self.gains.kp.component_mul(&e) + self.gains.kd.component_mul(&e_dot) + self.integral;
        saturate(&raw, &self.torque_limits)
    }
}

/// The torques of one control tick, split into their parts (the force estimate of Eq. 22
/// needs `pid` = `total - gravity`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueCommand {
    /// Torques sent to the robot (N m): `gravity + pid`.
    pub total: Joints,
    /// The saturated PID (or impedance) part, `tau_PID` of Eq. 22 (N m).
    pub pid: Joints,
    /// The gravity model's part `G_hat(q)` (N m); zero with compensation off.
    pub gravity: Joints,
}

/// The joint controller of Eq. 17: gravity model plus saturated PID.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointController {
    /// The PID.
    pub pid: JointPid,
    /// The gravity model `G_hat`; `None` switches gravity compensation off.
    pub gravity_model: Option<ArmDynamics>,
}

impl JointController {
    /// The dissertation's experimental controller: libbarrett gains, torque limits 10, 15,
    /// 5, 5, 1, 2, 1 N m, gravity model from the arm model (no payload).
    #[must_use]
    pub fn experiments(model: &ArmModel) -> JointController {
        JointController {
            pid: JointPid::experiments(model),
            gravity_model: Some(ArmDynamics::new(model)),
        }
    }

    /// libbarrett's default controller (gains and its torque limits) with gravity model.
    #[must_use]
    pub fn libbarrett(model: &ArmModel) -> JointController {
        JointController {
            pid: JointPid::libbarrett(model),
            gravity_model: Some(ArmDynamics::new(model)),
        }
    }

    /// The gravity-model torques `G_hat(q)` (zero with compensation off).
    #[must_use]
    pub fn gravity(&self, q: &Joints) -> Joints {
        self.gravity_model
            .as_ref()
            .map_or_else(Joints::zeros, |d| gravity_torques(d, q))
    }

    /// One tick of Eq. 17: `tau = G_hat(q) + sat(Kp e + Kd e_dot + sat(I, v), w)`.
    pub fn update(
        &mut self,
        dt: f64,
        q_d: &Joints,
        qd_d: &Joints,
        q: &Joints,
        qd: &Joints,
    ) -> TorqueCommand {
        let gravity = self.gravity(q);
        self.command(dt, [q_d, qd_d, q, qd], gravity)
    }

    /// [`update`](Self::update) with the link frames at `q` already computed over the DH
    /// table `dh` (a follower's sensed frames,
    /// [`dh_chain_frames`](crate::kinematics::dh_chain_frames)): the gravity model uses
    /// them when its own table is `dh`, and computes its own otherwise. The same command.
    pub fn update_with_frames(
        &mut self,
        dt: f64,
        q_d: &Joints,
        qd_d: &Joints,
        q: &Joints,
        qd: &Joints,
        dh: &[DhRow; DOF],
        frames: &[Frame; DOF],
    ) -> TorqueCommand {
        let gravity = match &self.gravity_model {
            Some(d) if d.dh == *dh => gravity_torques_at(d, frames),
            _ => self.gravity(q),
        };
        self.command(dt, [q_d, qd_d, q, qd], gravity)
    }

    /// Eq. 17's sum with the gravity-model torques `gravity` at q; `[q_d, qd_d, q, qd]` as
    /// [`JointPid::update`] takes them.
    fn command(
        &mut self,
        dt: f64,
        [q_d, qd_d, q, qd]: [&Joints; 4],
        gravity: Joints,
    ) -> TorqueCommand {
        let pid = self.pid.update(dt, q_d, qd_d, q, qd);
        TorqueCommand {
            total: gravity + pid,
            pid,
            gravity,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::DOF;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn the_command_on_shared_frames_is_the_command() {
        // The follower's sensed frames serve the gravity model when they are its table's;
        // frames of another table are not used (a gravity model with a payload keeps the
        // arm's table, one of a perturbed arm does not).
        let m = ArmModel::wam();
        let mut other = m.clone();
        other.dh[2].a += 0.01;
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for frames_model in [&m, &other] {
            let mut a = JointController::libbarrett(&m);
            let mut b = a;
            for _ in 0..50 {
                let q = Joints::from_fn(|i, _| rng.random_range(m.joint_min[i]..m.joint_max[i]));
                let qd = Joints::from_fn(|_, _| rng.random_range(-0.5..0.5));
                let q_d = q + Joints::from_fn(|_, _| rng.random_range(-0.01..0.01));
                let frames = crate::kinematics::link_frames(frames_model, &q);
                let ca = a.update(0.002, &q_d, &Joints::zeros(), &q, &qd);
                let cb = b.update_with_frames(
                    0.002,
                    &q_d,
                    &Joints::zeros(),
                    &q,
                    &qd,
                    &frames_model.dh,
                    &frames,
                );
                assert_eq!(ca, cb);
            }
        }
    }

    #[test]
    fn bare_wrist_inertia_is_unstable_and_the_armature_fixes_it() {
        let m = ArmModel::wam();
        let g = PidGains::from_model(&m);
        let t = 1.0 / m.control.control_rate_hz;
        let bare = crate::dynamics::mass_matrix(&ArmDynamics::new(&m), &m.home)[(6, 6)];
        assert!(zoh_pd_spectral_radius(g.kp[6], g.kd[6], bare, t) > 1.0);
        let a = g.stabilising_armature(t);
        for i in 0..DOF {
            for extra in [0.0, 1e-4, 1e-2, 1.0] {
                let r = zoh_pd_spectral_radius(g.kp[i], g.kd[i], a[i] + extra, t);
                // Stable whatever link inertia comes on top; well damped on the armature
                // alone (the worst case).
                assert!(r < 1.0, "joint {i} extra {extra}: {r}");
                if extra == 0.0 {
                    assert!(r < 0.8, "joint {i}: {r}");
                }
            }
        }
        // The radius formula against iterating the one-tick map directly.
        let (kp, kd, inertia) = (g.kp[6], g.kd[6], bare);
        let (mut q, mut v) = (1.0f64, 0.0f64);
        for _ in 0..200 {
            let u = -kp * q - kd * v;
            q += t * v + t * t * u / (2.0 * inertia);
            v += t * u / inertia;
        }
        let growth = (q * q + (v * t) * (v * t)).sqrt().powf(1.0 / 200.0);
        let r = zoh_pd_spectral_radius(kp, kd, inertia, t);
        assert!((growth - r).abs() < 0.02, "{growth} vs {r}");
    }

    #[test]
    fn saturation_follows_eq_19() {
        let mut rng = ChaCha8Rng::seed_from_u64(91);
        for _ in 0..1000 {
            let x = Joints::from_fn(|_, _| rng.random_range(-20.0..20.0));
            let k = Joints::from_fn(|_, _| rng.random_range(-10.0..10.0));
            let s = saturate(&x, &k);
            for i in 0..DOF {
                let a = k[i].abs();
                let expect = if x[i] > a {
                    a
                } else if x[i] < -a {
                    -a
                } else {
                    x[i]
                };
                assert_eq!(s[i], expect);
                assert!(s[i].abs() <= a);
            }
        }
        let mut x = Joints::zeros();
        x[2] = f64::NAN;
        assert!(saturate(&x, &Joints::repeat(1.0))[2].is_nan());
        x[2] = 1e9;
        assert_eq!(saturate(&x, &Joints::repeat(f64::INFINITY))[2], 1e9);
    }

    #[test]
    fn unsaturated_output_is_the_plain_pid_and_is_restoring() {
        let m = ArmModel::wam();
        let mut pid = JointPid::new(
            PidGains::from_model(&m),
            Joints::repeat(1e9),
            Joints::repeat(1e9),
        );
        let q_d = Joints::from([0.1, -0.2, 0.05, 0.3, -0.1, 0.2, -0.3]);
        let qd_d = Joints::from([0.5, 0.0, -0.5, 0.1, 0.0, 0.0, 1.0]);
        let q = Joints::repeat(0.01);
        let qd = Joints::repeat(0.2);
        let dt = 0.002;
        let tau = pid.update(dt, &q_d, &qd_d, &q, &qd);
        for i in 0..DOF {
            let e = q_d[i] - q[i];
            let ed = qd_d[i] - qd[i];
            let expect = m.control.kp[i] * e + m.control.kd[i] * ed + m.control.ki[i] * e * dt;
            assert!((tau[i] - expect).abs() < 1e-12, "{i}");
        }
        // Restoring: with the arm displaced above the target at rest, every torque is
        // negative (pushes back down).
        pid.reset();
        let tau = pid.update(
            dt,
            &Joints::zeros(),
            &Joints::zeros(),
            &Joints::repeat(0.1),
            &Joints::zeros(),
        );
        assert!(tau.iter().all(|&t| t < 0.0));
        // Damping opposes motion at the target.
        pid.reset();
        let tau = pid.update(
            dt,
            &Joints::zeros(),
            &Joints::zeros(),
            &Joints::zeros(),
            &Joints::repeat(1.0),
        );
        assert!(tau.iter().all(|&t| t < 0.0));
    }

    #[test]
    fn integral_saturates_at_v_and_recovers_at_once() {
        let m = ArmModel::wam();
        let v = Joints::repeat(0.3);
        let mut pid = JointPid::new(PidGains::from_model(&m), v, Joints::repeat(100.0));
        let q_d = Joints::repeat(0.05);
        let z = Joints::zeros();
        // 100 s of constant error: Ki e t = 2.5 * 0.05 * 100 = 12.5 N m for joint 1,
        // far past 0.3.
        for _ in 0..50_000 {
            pid.update(0.002, &q_d, &z, &z, &z);
        }
        assert_eq!(pid.integral(), v);
        // Error reverses: the integral starts coming down on the very next tick (no wind-up).
        let before = pid.integral();
        pid.update(0.002, &z, &z, &q_d, &z);
        for i in 0..DOF {
            let expect = before[i] - m.control.ki[i] * 0.05 * 0.002;
            assert!((pid.integral()[i] - expect).abs() < 1e-15);
        }
    }

    #[test]
    fn total_output_saturates_at_w_per_joint() {
        let m = ArmModel::wam();
        let mut pid = JointPid::experiments(&m);
        let w = m.control.torque_limits;
        let z = Joints::zeros();
        let big = Joints::repeat(1.0);
        let tau = pid.update(0.002, &big, &z, &z, &z);
        assert_eq!(tau, w);
        let tau = pid.update(0.002, &(-big), &z, &z, &z);
        assert_eq!(tau, -w);
        // A small error stays linear: 1e-4 rad on joint 7 gives 8e-4 N m plus integral.
        pid.reset();
        let mut e = Joints::zeros();
        e[6] = 1e-4;
        let tau = pid.update(0.002, &e, &z, &z, &z);
        assert!((tau[6] - (8.0e-4 + 0.1 * 1e-4 * 0.002)).abs() < 1e-15);
        // libbarrett's limits.
        let mut lb = JointPid::libbarrett(&m);
        assert_eq!(
            lb.update(0.002, &big, &z, &z, &z),
            m.control.torque_limits_libbarrett
        );
        // with_torque_limits caps the integral limits too.
        let p = JointPid::libbarrett(&m).with_torque_limits(Joints::repeat(2.0));
        assert!(p.integral_limits.iter().all(|&v| v <= 2.0));
    }

    #[test]
    fn controller_adds_gravity_outside_the_saturation() {
        let m = ArmModel::wam();
        let mut c = JointController::experiments(&m);
        let q = Joints::from([0.2, 1.0, 0.3, 1.4, 0.2, 0.5, 0.1]);
        let g = gravity_torques(&ArmDynamics::new(&m), &q);
        // Joint 2's gravity load here exceeds its 15 N m PID limit: compensation must not be
        // clipped with it.
        assert!(g[1].abs() > 15.0, "{}", g[1]);
        let z = Joints::zeros();
        let cmd = c.update(0.002, &q, &z, &q, &z);
        assert!((cmd.gravity - g).norm() < 1e-12);
        assert!((cmd.total - g).norm() < 1e-12);
        assert_eq!(cmd.pid, z);
        let mut off = JointController {
            gravity_model: None,
            ..JointController::experiments(&m)
        };
        assert_eq!(off.update(0.002, &q, &z, &q, &z).total, z);
    }
}
