//! The simulated WAM: a reduced-coordinate rapier multibody driven by explicit joint
//! torques, holding part A, among fixed parts on a table.
//!
//! Settings that matter (measured, see the project's rapier notes): contact recycling off
//! (stale contacts hovered 12 mm above a slot), contact skin 0 on every collider (skins add a
//! gap), self-contacts off for the arm (overlapping link shapes diverged), rapier's default
//! 0.1 N m s/rad joint damping replaced by the model's, and the fixed root's links placed
//! one joint at a time (`Multibody::apply_displacements` panics on a fixed root).

mod release;

use crate::build::{build, Owner, ReleaseInfo};
use crate::convert::{pose_from_g, vec_from_g};
use crate::error::SimError;
use crate::plant::{j2mp_inverse, JointStopHit, PlantDraw, PlantSensing};
use crate::scene::{Scene, SensorModel};
use crate::truth::{ArmBody, ContactTruth, Obstacle, SimTruth};
use ::nalgebra::SMatrix;
use ::nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rapier3d_f64::glamx::DVec3;
use rapier3d_f64::prelude::*;
use std::collections::VecDeque;
use touchfit::{
    math::{Joints, Pose, DOF},
    model::ArmModel,
    robot::{check_torques, Robot, RobotError, RobotState},
};

/// The simulated arm and its world. Implements [`Robot`]: the executor sees only sensed
/// joints, as from the real WAM's encoders. Ground truth for scoring is [`SimRobot::truth`].
pub struct SimRobot {
    model: ArmModel,
    world: PhysicsWorld,
    /// Rigid bodies of the multibody: 0 the fixed root (the shoulder), 1..=7 links 1..7,
    /// each body's frame being the DH frame of that link.
    bodies: [RigidBodyHandle; DOF + 1],
    /// Collider owners, looked up when reading contacts.
    owners: Vec<(ColliderHandle, Owner)>,
    held: Option<(ColliderHandle, Pose)>,
    parts: Vec<(String, Pose)>,
    period: f64,
    substeps: usize,
    sensor: SensorModel,
    rng: ChaCha8Rng,
    ticks: u64,
    sensed: RobotState,
    /// A realistic plant's running parts (friction, stops, sensing); `None` for the ideal.
    plant: Option<PlantRuntime>,
    /// What releasing the held part needs.
    release: Option<ReleaseInfo>,
    /// The held part's own body once released.
    released: Option<RigidBodyHandle>,
}

/// Below this distance from a stop (rad) a joint counts as arriving at it ...
const STOP_CONTACT_RAD: f64 = 1e-5;
/// ... and it leaves the stop once farther than this, so that resting on a stop counts once.
const STOP_RELEASE_RAD: f64 = 1e-3;

/// What a realistic plant keeps from tick to tick.
struct PlantRuntime {
    draw: PlantDraw,
    /// rapier's DOF index of each joint.
    dof_ids: [usize; DOF],
    /// Joint limits of the stops, when enabled.
    stops: Option<(Joints, Joints)>,
    /// Whether each joint is at its lower (false) or upper (true) stop.
    at_stop: [Option<bool>; DOF],
    hits: Vec<JointStopHit>,
    sensing: Option<SensingState>,
}

/// The realistic sensor: motor encoders behind the transmission, a delay line and the
/// velocity filter.
struct SensingState {
    j2mp: SMatrix<f64, DOF, DOF>,
    mp2j: SMatrix<f64, DOF, DOF>,
    /// One motor count (rad of motor).
    count: f64,
    /// True joint positions, newest last; the front is what the encoders report now.
    history: VecDeque<Joints>,
    latency: usize,
    /// The previous reading and the filtered velocity.
    previous: Option<Joints>,
    velocity: Joints,
    /// Low-pass gain per tick, 1 - exp(-omega_p dt).
    gain: f64,
}

impl SensingState {
    fn new(s: &PlantSensing, period: f64) -> SensingState {
        let j2mp = SMatrix::<f64, DOF, DOF>::from_fn(|r, c| s.j2mp[r][c]);
        SensingState {
            j2mp,
            mp2j: j2mp_inverse(&s.j2mp).expect("checked when the scene was built"),
            count: std::f64::consts::TAU / f64::from(s.encoder_counts_per_motor_rev),
            history: VecDeque::with_capacity(s.latency_ticks as usize + 2),
            latency: s.latency_ticks as usize,
            previous: None,
            velocity: Joints::zeros(),
            // The exact discretisation of the first-order low-pass for a signal held over
            // the period (libbarrett's filter is first order with this corner).
            gain: 1.0 - (-s.velocity_low_pass_rad_s * period).exp(),
        }
    }
}

impl std::fmt::Debug for SimRobot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // The physics world holds no Debug; show what identifies the run.
        f.debug_struct("SimRobot")
            .field("model", &self.model.name)
            .field("period", &self.period)
            .field("substeps", &self.substeps)
            .field("time", &self.sensed.time)
            .field("parts", &self.parts.len())
            .finish_non_exhaustive()
    }
}

impl SimRobot {
    /// Builds the world of `scene`: the arm at `scene.q0` at rest, the held part, the
    /// fixed parts at their true poses and the table (the stages are in the build module).
    pub fn new(scene: &Scene) -> Result<SimRobot, SimError> {
        let built = build(scene)?;
        let s = &scene.sensor;
        let period = built.period;
        let mut sim = SimRobot {
            model: scene.arm.clone(),
            world: built.world,
            bodies: built.bodies,
            owners: built.owners,
            held: built.held,
            parts: built.parts,
            period: built.period,
            substeps: scene.physics.substeps,
            sensor: *s,
            rng: ChaCha8Rng::seed_from_u64(s.seed),
            ticks: 0,
            sensed: RobotState {
                time: 0.0,
                q: Joints::zeros(),
                qd: Joints::zeros(),
            },
            plant: None,
            release: built.release,
            released: None,
        };
        if let Some(d) = &scene.plant {
            let mb = sim.multibody();
            let dof_ids =
                std::array::from_fn(|i| mb.link(i + 1).expect("seven links").assembly_id());
            sim.plant = Some(PlantRuntime {
                draw: d.clone(),
                dof_ids,
                stops: d
                    .joint_stops
                    .then_some((scene.arm.joint_min, scene.arm.joint_max)),
                at_stop: [None; DOF],
                hits: Vec::new(),
                sensing: d.sensing.as_ref().map(|s| SensingState::new(s, period)),
            });
            sim.record_stops();
        }
        sim.sensed = sim.sense();
        Ok(sim)
    }

    /// The arm model the simulation was built from.
    #[must_use]
    pub fn model(&self) -> &ArmModel {
        &self.model
    }

    fn multibody(&self) -> &Multibody {
        let link = self
            .world
            .multibody_joints
            .rigid_body_link(self.bodies[1])
            .expect("link 1 is in the multibody");
        self.world
            .multibody_joints
            .get_multibody(link.multibody)
            .expect("the arm's multibody exists")
    }

    /// True joint positions and velocities.
    fn true_joints(&self) -> (Joints, Joints) {
        let mb = self.multibody();
        let mut q = Joints::zeros();
        let mut qd = Joints::zeros();
        for i in 0..DOF {
            let l = mb.link(i + 1).expect("seven links");
            q[i] = l.joint().coords()[3];
            qd[i] = mb.joint_velocity(l)[0];
        }
        (q, qd)
    }

    /// Encoder readings: true value plus optional Gaussian noise, rounded to the encoder
    /// resolution. Noise is drawn in a fixed order from the seeded generator.
    fn sense(&mut self) -> RobotState {
        if self.plant.as_ref().is_some_and(|p| p.sensing.is_some()) {
            return self.sense_plant();
        }
        let (q, qd) = self.true_joints();
        let s = self.sensor;
        let mut qs = q;
        let mut qds = qd;
        if s.position_noise > 0.0 {
            let n = Normal::new(0.0, s.position_noise).expect("checked non-negative");
            for v in qs.iter_mut() {
                *v += n.sample(&mut self.rng);
            }
        }
        if s.velocity_noise > 0.0 {
            let n = Normal::new(0.0, s.velocity_noise).expect("checked non-negative");
            for v in qds.iter_mut() {
                *v += n.sample(&mut self.rng);
            }
        }
        if s.quantum > 0.0 {
            for v in qs.iter_mut() {
                *v = (*v / s.quantum).round() * s.quantum;
            }
        }
        RobotState {
            time: self.ticks as f64 * self.period,
            q: qs,
            qd: qds,
        }
    }

    /// A realistic plant's encoders: the true positions of `latency` ticks ago, the scene's
    /// noise (same stream and order as the ideal plant), each motor's angle `j2mp q` rounded
    /// to whole counts and mapped back to the joints; the velocity is the difference of
    /// successive readings over the period through the first-order low-pass. The simulator's
    /// joint velocity is never read here.
    fn sense_plant(&mut self) -> RobotState {
        let (q_now, _) = self.true_joints();
        let noise = self.sensor.position_noise;
        let period = self.period;
        let time = self.ticks as f64 * period;
        let mut draws = Joints::zeros();
        if noise > 0.0 {
            let n = Normal::new(0.0, noise).expect("checked non-negative");
            for v in draws.iter_mut() {
                *v = n.sample(&mut self.rng);
            }
        }
        let s = self
            .plant
            .as_mut()
            .and_then(|p| p.sensing.as_mut())
            .expect("called with a plant sensor");
        s.history.push_back(q_now);
        while s.history.len() > s.latency + 1 {
            s.history.pop_front();
        }
        let q_lagged = *s.history.front().expect("just pushed");
        let motors = s.j2mp * (q_lagged + draws);
        let counted = motors.map(|m| (m / s.count).round() * s.count);
        let q = s.mp2j * counted;
        if let Some(prev) = s.previous {
            let raw = (q - prev) / period;
            s.velocity += (raw - s.velocity) * s.gain;
        }
        s.previous = Some(q);
        RobotState {
            time,
            q,
            qd: s.velocity,
        }
    }

    /// Sets each joint's dry-friction bound for the next physics step from the Stribeck
    /// curve at its true velocity. rapier enforces the bound implicitly (a velocity
    /// constraint whose impulse is limited to bound * dt), so a joint under a torque below
    /// its static friction stays still; an explicit friction torque at 2 ms steps could not
    /// (on the wrist's inertia it would chatter or drift).
    fn set_joint_friction(&mut self) {
        let Some(p) = self.plant.as_ref() else {
            return;
        };
        let (_, qd) = self.true_joints();
        let bounds: [f64; DOF] = std::array::from_fn(|i| p.draw.friction.dry_bound(i, qd[i]));
        let ids = p.dof_ids;
        let link = *self
            .world
            .multibody_joints
            .rigid_body_link(self.bodies[1])
            .expect("link 1 is in the multibody");
        let mb = self
            .world
            .multibody_joints
            .get_multibody_mut(link.multibody)
            .expect("the arm's multibody exists");
        let frictions = mb.frictions_mut();
        for i in 0..DOF {
            frictions[ids[i]] = bounds[i];
        }
    }

    /// Records joints arriving at their stops (with hysteresis: a joint resting on a stop
    /// counts once).
    fn record_stops(&mut self) {
        let (q, _) = self.true_joints();
        let time = self.ticks as f64 * self.period;
        let Some(p) = self.plant.as_mut() else {
            return;
        };
        let Some((min, max)) = p.stops else {
            return;
        };
        for i in 0..DOF {
            let (lo, hi) = (q[i] - min[i], max[i] - q[i]);
            match p.at_stop[i] {
                None => {
                    let upper = if hi < STOP_CONTACT_RAD {
                        Some(true)
                    } else if lo < STOP_CONTACT_RAD {
                        Some(false)
                    } else {
                        None
                    };
                    if let Some(upper) = upper {
                        p.at_stop[i] = Some(upper);
                        p.hits.push(JointStopHit {
                            joint: i + 1,
                            upper,
                            time,
                        });
                    }
                }
                Some(true) if hi > STOP_RELEASE_RAD => p.at_stop[i] = None,
                Some(false) if lo > STOP_RELEASE_RAD => p.at_stop[i] = None,
                Some(_) => {}
            }
        }
    }

    /// The plant's draw (`None` for the ideal plant). Truth: for scoring and reports.
    #[must_use]
    pub fn plant(&self) -> Option<&PlantDraw> {
        self.plant.as_ref().map(|p| &p.draw)
    }

    /// Every arrival of a joint at one of its stops so far, in order (empty without stops).
    /// Truth: for scoring and reports.
    #[must_use]
    pub fn joint_stop_hits(&self) -> &[JointStopHit] {
        self.plant.as_ref().map_or(&[], |p| &p.hits)
    }

    /// Joint torque `tau[i]` as equal and opposite body torques about joint i's world axis
    /// (z of frame i-1) on link i and link i-1: a pure generalised force on joint i (the
    /// angular Jacobian columns of upstream joints are the same for both bodies, so the
    /// pair cancels there). User torques persist in rapier, so every body is reset first.
    fn apply_joint_torques(&mut self, tau: &Joints) {
        let mut axes = [DVec3::Z; DOF];
        for i in 0..DOF {
            axes[i] = self.world.bodies[self.bodies[i]].position().rotation * DVec3::Z;
        }
        for i in 1..=DOF {
            self.world.bodies[self.bodies[i]].reset_torques(false);
        }
        for i in 0..DOF {
            let t = axes[i] * tau[i];
            self.world.bodies[self.bodies[i + 1]].add_torque(t, false);
            if i > 0 {
                self.world.bodies[self.bodies[i]].add_torque(-t, false);
            }
        }
    }

    /// Ground truth for **scoring and tests only**: true joints, link and part poses,
    /// contacts with their forces. The executor and the estimators must never read it; they
    /// see the arm through [`Robot`] alone, as they would see the real WAM.
    #[must_use]
    pub fn truth(&self) -> SimTruth {
        let (q, qd) = self.true_joints();
        let mut link_poses = [Pose::identity(); DOF];
        for i in 0..DOF {
            link_poses[i] = pose_from_g(self.world.bodies[self.bodies[i + 1]].position());
        }
        let x_we = link_poses[DOF - 1];
        let x_wa = match self.released {
            Some(b) => Some(pose_from_g(self.world.bodies[b].position())),
            None => self.held.map(|(_, x_ea)| x_we * x_ea),
        };
        let dt = self.world.integration_parameters.dt;
        let mut contacts = Vec::new();
        let owner = |h: ColliderHandle| self.owners.iter().find(|(c, _)| *c == h).map(|(_, o)| *o);
        for pair in self.world.narrow_phase.contact_pairs() {
            let (o1, o2) = match (owner(pair.collider1), owner(pair.collider2)) {
                (Some(a), Some(b)) => (a, b),
                _ => continue,
            };
            // Orient each pair arm-first; `sign` turns quantities of collider 1 into the arm's.
            // A released held part is an obstacle to the links.
            let (arm, obstacle, arm_is_1) = match (o1, o2) {
                (Owner::Arm(a), Owner::Obstacle(b)) => (a, b, true),
                (Owner::Obstacle(b), Owner::Arm(a)) => (a, b, false),
                (Owner::Arm(ArmBody::Link(l)), Owner::Arm(ArmBody::Held)) => {
                    (ArmBody::Link(l), Obstacle::Held, true)
                }
                (Owner::Arm(ArmBody::Held), Owner::Arm(ArmBody::Link(l))) => {
                    (ArmBody::Link(l), Obstacle::Held, false)
                }
                _ => continue,
            };
            for man in pair.manifolds() {
                let n1 = vec_from_g(man.data.normal);
                for sc in man.data.solver_contacts.iter() {
                    let id = sc.contact_indices()[0] as usize;
                    let Some(pt) = man.points.get(id) else {
                        continue;
                    };
                    let d = &pt.data;
                    if d.impulse <= 0.0 {
                        continue;
                    }
                    let (p1, p2) = man.data.solver_contact_world_points(sc, &self.world.bodies);
                    let point_w = (vec_from_g(p1) + vec_from_g(p2)) / 2.0;
                    // The normal impulse pushes collider 1 along -n1 (away from collider 2).
                    let f_normal_on_1 = -n1 * (d.impulse / dt);
                    // Friction: the world direction of the last solver substep, scaled to the
                    // step's total tangential impulse.
                    let warm = d.warmstart_tangent_impulse.norm();
                    let tangent_world = vec_from_g(d.warmstart_tangent_world);
                    let f_tangent_on_1 = if warm > 0.0 {
                        tangent_world * (d.tangent_impulse.norm() / warm / dt)
                    } else {
                        Vector3::zeros()
                    };
                    let f_on_1 = f_normal_on_1 + f_tangent_on_1;
                    let (force_on_arm, normal_w) = if arm_is_1 {
                        (f_on_1, -n1)
                    } else {
                        (-f_on_1, n1)
                    };
                    contacts.push(ContactTruth {
                        arm,
                        obstacle,
                        point_w,
                        normal_w,
                        normal_force: d.impulse / dt,
                        force_on_arm,
                        penetration: -sc.dist,
                    });
                }
            }
        }
        SimTruth {
            time: self.ticks as f64 * self.period,
            q,
            qd,
            link_poses,
            x_we,
            x_wa,
            parts: self.parts.clone(),
            contacts,
        }
    }
}

impl Robot for SimRobot {
    fn period(&self) -> f64 {
        self.period
    }

    fn state(&self) -> RobotState {
        self.sensed
    }

    fn apply_torques(&mut self, tau: &Joints) -> Result<RobotState, RobotError> {
        check_torques(tau)?;
        for _ in 0..self.substeps {
            self.set_joint_friction();
            // Re-aim the torques at the joints' current axes every physics step.
            self.apply_joint_torques(tau);
            self.world.step();
        }
        self.ticks += 1;
        let (q, qd) = self.true_joints();
        if let Some(i) = (0..DOF).find(|&i| !q[i].is_finite() || !qd[i].is_finite()) {
            return Err(RobotError::Failure {
                time: self.ticks as f64 * self.period,
                message: format!("the physics diverged: joint {} state is not finite", i + 1),
            });
        }
        self.record_stops();
        self.sensed = self.sense();
        Ok(self.sensed)
    }
}
