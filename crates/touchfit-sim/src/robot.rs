//! The simulated WAM: a reduced-coordinate rapier multibody driven by explicit joint
//! torques, holding part A, among fixed parts on a table.
//!
//! Settings that matter (measured, see the project's rapier notes): contact recycling off
//! (stale contacts hovered 12 mm above a slot), contact skin 0 on every collider (skins add a
//! gap), self-contacts off for the arm (overlapping link shapes diverged), rapier's default
//! 0.1 N m s/rad joint damping replaced by the model's, and the fixed root's links placed
//! one joint at a time (`Multibody::apply_displacements` panics on a fixed root).

mod chain;
mod free;
mod release;

use crate::build::{build, Owner, ReleaseInfo};
use crate::convert::{pose_from_g, pose_to_g, vec_from_g, vec_to_g};
use crate::encoders::Encoders;
use crate::error::SimError;
use crate::plant::{JointStopHit, PlantDraw};
use crate::scene::{FreeSpaceDynamics, Scene, SceneFault, FREE_SPACE_MARGIN};
use crate::stops::StopRecorder;
use crate::truth::{ArmBody, ContactTruth, Obstacle, SimTruth};
use ::nalgebra::Vector3;
use free::FreeMotion;
use rapier3d_f64::glamx::DVec3;
use rapier3d_f64::prelude::*;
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
    encoders: Encoders,
    ticks: u64,
    sensed: RobotState,
    /// A realistic plant's running parts (friction, stops, sensing); `None` for the ideal.
    plant: Option<PlantRuntime>,
    /// What releasing the held part needs.
    release: Option<ReleaseInfo>,
    /// The held part's own body once released.
    released: Option<RigidBodyHandle>,
    /// Injected moves of fixed parts still to come: time (s), part index, displacement (m,
    /// world), earliest first.
    moves: Vec<(f64, usize, Vector3<f64>)>,
    /// Free-space steps by the arm's own chain dynamics (`None`: rapier steps every tick).
    free: Option<FreeMotion>,
}

/// What a realistic plant keeps from tick to tick.
#[derive(Clone)]
struct PlantRuntime {
    draw: PlantDraw,
    /// rapier's DOF index of each joint.
    dof_ids: [usize; DOF],
    /// The stops' recorder, when enabled.
    stops: Option<StopRecorder>,
    /// Whether the multibody's joints carry their limits (see `set_joint_constraints`).
    stops_in_physics: bool,
}

/// How near a stop (rad) a joint's limit constraint is kept in the physics.
const STOP_MARGIN_RAD: f64 = 0.05;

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
            encoders: Encoders::of_scene(scene, period),
            ticks: 0,
            sensed: RobotState {
                time: 0.0,
                q: Joints::zeros(),
                qd: Joints::zeros(),
            },
            plant: None,
            release: built.release,
            released: None,
            moves: part_moves(scene),
            free: None,
        };
        if scene.physics.free_space == FreeSpaceDynamics::Chain {
            let ph = &scene.physics;
            let margin = ph.prediction_distance + FREE_SPACE_MARGIN;
            sim.free = FreeMotion::new(&sim.world, &sim.bodies, &sim.owners, margin);
        }
        if let Some(d) = &scene.plant {
            let mb = sim.multibody();
            let dof_ids =
                std::array::from_fn(|i| mb.link(i + 1).expect("seven links").assembly_id());
            sim.plant = Some(PlantRuntime {
                draw: d.clone(),
                dof_ids,
                stops: d
                    .joint_stops
                    .then(|| StopRecorder::new(scene.arm.joint_min, scene.arm.joint_max)),
                stops_in_physics: d.joint_stops,
            });
            sim.record_stops();
        }
        sim.sensed = sim.sense();
        Ok(sim)
    }

    /// An independent copy of the world as it stands: stepped with the same torques, the
    /// copy and the original go on bit for bit alike (test `a_forked_world_goes_on_exactly_as_the_original`).
    /// Everything that carries over from one step to the next is copied: bodies, colliders,
    /// the multibody, the broad and narrow phases (with the contacts' warm-start impulses),
    /// the islands, the encoders' noise generator and the plant's running parts. rapier's
    /// pipelines hold only per-step workspaces and are made new.
    #[must_use]
    pub fn fork(&self) -> SimRobot {
        let w = &self.world;
        let world = PhysicsWorld {
            gravity: w.gravity,
            integration_parameters: w.integration_parameters,
            physics_pipeline: PhysicsPipeline::new(),
            collision_pipeline: CollisionPipeline::new(),
            islands: w.islands.clone(),
            broad_phase: w.broad_phase.clone(),
            narrow_phase: w.narrow_phase.clone(),
            bodies: w.bodies.clone(),
            colliders: w.colliders.clone(),
            impulse_joints: w.impulse_joints.clone(),
            multibody_joints: w.multibody_joints.clone(),
            soft_bodies: w.soft_bodies.clone(),
            ccd_solver: w.ccd_solver.clone(),
        };
        SimRobot {
            model: self.model.clone(),
            world,
            bodies: self.bodies,
            owners: self.owners.clone(),
            held: self.held,
            parts: self.parts.clone(),
            period: self.period,
            substeps: self.substeps,
            encoders: self.encoders.clone(),
            ticks: self.ticks,
            sensed: self.sensed,
            plant: self.plant.clone(),
            release: self.release,
            released: self.released,
            moves: self.moves.clone(),
            free: self.free.clone(),
        }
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

    /// The encoders' readings of the true joints now (see [`Encoders`]).
    fn sense(&mut self) -> RobotState {
        let (q, qd) = self.true_joints();
        self.encoders.read(self.ticks, &q, &qd)
    }

    /// Sets each joint's dry-friction bound for the next physics step from the Stribeck
    /// curve at its true velocity. rapier enforces the bound implicitly (a velocity
    /// constraint whose impulse is limited to bound * dt), so a joint under a torque below
    /// its static friction stays still; an explicit friction torque at 2 ms steps could not
    /// (on the wrist's inertia it would chatter or drift). With stops, keeps each joint's
    /// limit only where the joint is near it (below).
    fn set_joint_constraints(&mut self) {
        let Some(p) = self.plant.as_ref() else {
            return;
        };
        let (_, qd) = self.true_joints();
        let bounds: [f64; DOF] = std::array::from_fn(|i| p.draw.friction.dry_bound(i, qd[i]));
        let ids = p.dof_ids;
        let mb = multibody_mut(&mut self.world, self.bodies[1]);
        let frictions = mb.frictions_mut();
        for i in 0..DOF {
            frictions[ids[i]] = bounds[i];
        }
        if p.stops_in_physics {
            // rapier builds a limit constraint (a 7x7 solve against the multibody) for every
            // limited joint on every step, and it acts only once the joint is past its limit:
            // elsewhere its impulse is bounded to zero. The limit is therefore kept only on
            // the joints within STOP_MARGIN_RAD of a stop, which a joint cannot cross in one
            // step (2.5 rad/s at 2 ms is 0.005 rad); the motion is the same, bit for bit.
            for i in 0..DOF {
                let joint = &mut mb.link_mut(i + 1).expect("seven links").joint;
                let near = near_stop(joint);
                joint.data.limit_axes.set(JointAxesMask::ANG_X, near);
            }
        }
    }

    /// One physics step by the arm's own chain dynamics, when the arm is in free space: no
    /// released part, no joint within `STOP_MARGIN_RAD` of a stop, no arm shape near an
    /// obstacle. Returns whether it stepped; if not, rapier steps.
    fn chain_step(&mut self, tau: &Joints) -> bool {
        if self.released.is_some() {
            return false;
        }
        if self.free.as_mut().is_none_or(FreeMotion::resting) {
            return false;
        }
        if self.plant.as_ref().is_some_and(|p| p.stops_in_physics) {
            let mb = self.multibody();
            if (0..DOF).any(|i| near_stop(&mb.link(i + 1).expect("seven links").joint)) {
                return false;
            }
        }
        let (q, qd) = self.true_joints();
        let dt = self.world.integration_parameters.dt;
        let free = self.free.as_mut().expect("checked above");
        if free.chain(&self.world, &self.bodies).is_none() {
            return false;
        }
        let pose = free.pose_at(&q);
        if !free.clear(&self.world, &pose, &qd, dt) {
            return false;
        }
        let chain = free.chain.as_ref().expect("read above");
        let friction: [f64; DOF] = match self.plant.as_ref() {
            Some(p) => std::array::from_fn(|i| p.draw.friction.dry_bound(i, qd[i])),
            None => [0.0; DOF],
        };
        let Some(v) = chain.step(&pose, &qd, tau, &friction, dt) else {
            return false;
        };
        let ids = chain.ids;
        let mb = multibody_mut(&mut self.world, self.bodies[1]);
        {
            let mut vel = mb.generalized_velocity_mut();
            for i in 0..DOF {
                vel[ids[i]] = v[i];
            }
        }
        let mut q_next = Joints::zeros();
        for i in 0..DOF {
            // rapier's own coordinate update: q += v dt.
            let joint = &mut mb.link_mut(i + 1).expect("seven links").joint;
            joint.apply_displacement(&[v[i] * dt]);
            q_next[i] = joint.coords()[3];
        }
        // The bodies' poses from the chain (rapier's own forward kinematics, which also
        // builds its Jacobians, runs at the start of its next step); setting them marks the
        // bodies moved, so rapier moves their colliders then.
        let f = self.free.as_mut().expect("checked above");
        let next = f.pose_at(&q_next);
        for i in 0..DOF {
            if let Some(rb) = self.world.bodies.get_mut(self.bodies[i + 1]) {
                rb.set_position(pose_to_g(&next.bodies[i]), false);
            }
        }
        f.parked = true;
        f.chain_steps += 1;
        true
    }

    /// After steps by the chain, brings rapier's arm colliders and body velocities up to the
    /// bodies' poses and the joints' velocities (before rapier steps or reads them).
    fn unpark(&mut self) {
        if self.free.as_ref().is_some_and(|f| f.parked) {
            let (q, qd) = self.true_joints();
            let f = self.free.as_mut().expect("checked above");
            f.unpark(&mut self.world, &self.bodies, &q, &qd);
        }
    }

    /// Physics steps taken so far by the arm's own chain dynamics and by rapier
    /// ([`crate::FreeSpaceDynamics`]); `(0, 0)` when rapier steps every tick.
    #[must_use]
    pub fn steps_by_chain_and_rapier(&self) -> (u64, u64) {
        self.free
            .as_ref()
            .map_or((0, 0), |f| (f.chain_steps, f.rapier_steps))
    }

    /// Exact distances measured so far between an arm shape and an obstacle by the check
    /// that lets the chain step free space (0 when rapier steps every tick).
    #[must_use]
    pub fn free_space_distances(&self) -> u64 {
        self.free.as_ref().map_or(0, |f| f.distances)
    }

    /// Records joints arriving at their stops.
    fn record_stops(&mut self) {
        let (q, _) = self.true_joints();
        let time = self.ticks as f64 * self.period;
        if let Some(r) = self.plant.as_mut().and_then(|p| p.stops.as_mut()) {
            r.record(time, &q);
        }
    }

    /// Moves the fixed parts whose injected move is due (at the start of the tick at or
    /// after its time); their truth poses move with them.
    fn move_parts(&mut self) {
        let now = self.ticks as f64 * self.period;
        while let Some(&(t, k, d)) = self.moves.first() {
            if t > now + 0.5 * self.period {
                break;
            }
            self.moves.remove(0);
            let dg = vec_to_g(&d);
            for (ch, owner) in &self.owners {
                if matches!(owner, Owner::Obstacle(Obstacle::Part(i)) if *i == k) {
                    if let Some(c) = self.world.colliders.get_mut(*ch) {
                        let mut x = *c.position();
                        x.translation += dg;
                        c.set_position(x);
                    }
                }
            }
            if let Some((_, x_wb)) = self.parts.get_mut(k) {
                x_wb.translation.vector += d;
            }
            if let Some(f) = self.free.as_mut() {
                f.refresh_obstacles(&self.world.colliders, &self.owners);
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
        self.plant
            .as_ref()
            .and_then(|p| p.stops.as_ref())
            .map_or(&[], |s| s.hits())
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

/// Whether `joint` is within `STOP_MARGIN_RAD` of one of its stops.
fn near_stop(joint: &MultibodyJoint) -> bool {
    let q = joint.coords()[3];
    let stop = joint.data.limits[JointAxis::AngX as usize];
    q < stop.min + STOP_MARGIN_RAD || q > stop.max - STOP_MARGIN_RAD
}

/// The arm's multibody in `world`, found by its link 1 (borrowing only the world, so the
/// robot's other fields stay free).
fn multibody_mut(world: &mut PhysicsWorld, link1: RigidBodyHandle) -> &mut Multibody {
    let link = *world
        .multibody_joints
        .rigid_body_link(link1)
        .expect("link 1 is in the multibody");
    world
        .multibody_joints
        .get_multibody_mut(link.multibody)
        .expect("the arm's multibody exists")
}

/// A scene's injected part moves, earliest first.
fn part_moves(scene: &Scene) -> Vec<(f64, usize, Vector3<f64>)> {
    let mut m: Vec<_> = scene
        .faults
        .iter()
        .filter_map(|f| match *f {
            SceneFault::PartMoves {
                time,
                part,
                displacement_w,
            } => Some((time, part, Vector3::from(displacement_w))),
            SceneFault::EncoderJump { .. } => None,
        })
        .collect();
    m.sort_by(|a, b| a.0.total_cmp(&b.0));
    m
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
        self.move_parts();
        for _ in 0..self.substeps {
            if self.chain_step(tau) {
                continue;
            }
            self.unpark();
            if let Some(f) = self.free.as_mut() {
                f.rapier_steps += 1;
                f.forget_room();
            }
            self.set_joint_constraints();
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
