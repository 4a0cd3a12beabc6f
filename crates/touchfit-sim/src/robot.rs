//! The simulated WAM: a reduced-coordinate rapier multibody driven by explicit joint
//! torques, holding part A, among static parts on a table.
//!
//! Settings that matter (measured, see the project's rapier notes): contact recycling off
//! (stale contacts hovered 12 mm above a slot), contact skin 0 on every collider (skins add a
//! gap), self-contacts off for the arm (overlapping link shapes diverged), rapier's default
//! 0.1 N m s/rad joint damping replaced by the model's, and the fixed root's links placed
//! one joint at a time (`Multibody::apply_displacements` panics on a fixed root).

use crate::convert::{mat_to_g, pose_from_g, pose_to_g, vec_from_g, vec_to_g};
use crate::error::SimError;
use crate::scene::{PartShape, Scene, SensorModel};
use crate::truth::{ArmBody, ContactTruth, Obstacle, SimTruth};
use ::nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rapier3d_f64::glamx::DVec3;
use rapier3d_f64::math::Pose as GPose;
use rapier3d_f64::prelude::*;
use touchfit::{
    check_torques, dh_transform, ArmModel, Joints, Pose, Robot, RobotError, RobotState, DOF,
};

/// Which arm body a collider belongs to, and which obstacle a static collider is.
#[derive(Debug, Clone, Copy)]
enum Owner {
    Arm(ArmBody),
    Obstacle(Obstacle),
}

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

fn finite_pose(x: &Pose) -> bool {
    x.translation.vector.iter().all(|v| v.is_finite())
        && x.rotation.coords.iter().all(|v| v.is_finite())
}

/// Convex pieces of a shape in its part frame.
fn pieces(
    shape: &PartShape,
    part: &str,
    nested: bool,
) -> Result<Vec<(GPose, SharedShape)>, SimError> {
    let bad = |reason: String| SimError::BadShape {
        part: part.to_string(),
        reason,
    };
    let positive = |name: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(bad(format!("{name} must be positive and finite, got {v}")))
        }
    };
    Ok(match shape {
        PartShape::Cuboid { half_extents: h } => {
            for (k, v) in h.iter().enumerate() {
                positive(&format!("half_extents[{k}]"), *v)?;
            }
            vec![(GPose::IDENTITY, SharedShape::cuboid(h[0], h[1], h[2]))]
        }
        PartShape::Cylinder {
            radius,
            half_height,
        } => {
            let r = positive("radius", *radius)?;
            let hh = positive("half_height", *half_height)?;
            // rapier's cylinder axis is y; turn it onto z (Rx(+90 deg) maps y to z).
            let turn = GPose::from_rotation(rapier3d_f64::glamx::DQuat::from_rotation_x(
                std::f64::consts::FRAC_PI_2,
            ));
            vec![(turn, SharedShape::cylinder(hh, r))]
        }
        PartShape::Ball { radius } => {
            vec![(
                GPose::IDENTITY,
                SharedShape::ball(positive("radius", *radius)?),
            )]
        }
        PartShape::ConvexHull { points } => {
            if let Some(i) = points.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
                return Err(bad(format!("hull point {i} is not finite")));
            }
            // parry builds a flat "hull" of coplanar points; a solid needs volume.
            if points.len() < 4 || !has_volume(points) {
                return Err(bad(format!(
                    "the {} hull points are degenerate (fewer than 4, or all coplanar)",
                    points.len()
                )));
            }
            let pts: Vec<DVec3> = points
                .iter()
                .map(|p| DVec3::new(p[0], p[1], p[2]))
                .collect();
            let hull = SharedShape::convex_hull(&pts).ok_or_else(|| {
                bad(format!(
                    "the {} hull points are degenerate (fewer than 4 or coplanar)",
                    points.len()
                ))
            })?;
            vec![(GPose::IDENTITY, hull)]
        }
        PartShape::Compound { pieces: list } => {
            if nested {
                return Err(bad("a compound piece may not itself be a compound".into()));
            }
            if list.is_empty() {
                return Err(bad("a compound needs at least one piece".into()));
            }
            let mut out = Vec::new();
            for (k, (x, s)) in list.iter().enumerate() {
                if !finite_pose(x) {
                    return Err(bad(format!("pose of piece {k} is not finite")));
                }
                let gx = pose_to_g(x);
                for (px, ps) in pieces(s, &format!("{part} piece {k}"), true)? {
                    out.push((gx * px, ps));
                }
            }
            out
        }
    })
}

/// Whether a point set spans three dimensions: the smallest singular value of the centred
/// points is not negligible against the largest.
fn has_volume(points: &[[f64; 3]]) -> bool {
    let n = points.len() as f64;
    let c = points
        .iter()
        .fold(Vector3::zeros(), |a, p| a + Vector3::from(*p))
        / n;
    let m = ::nalgebra::DMatrix::from_fn(points.len(), 3, |i, j| points[i][j] - c[j]);
    let sv = m.singular_values();
    let (lo, hi) = (sv.min(), sv.max());
    hi > 0.0 && lo > 1e-9 * hi
}

/// A collider builder for a shape placed at `x` (in its parent body's frame), with the
/// contact settings every collider of the scene shares.
fn collider_for(
    shape: &PartShape,
    part: &str,
    x: &Pose,
    friction: f64,
) -> Result<ColliderBuilder, SimError> {
    let list = pieces(shape, part, false)?;
    let gx = pose_to_g(x);
    let b = if list.len() == 1 {
        let (px, s) = list.into_iter().next().expect("one piece");
        ColliderBuilder::new(s).position(gx * px)
    } else {
        ColliderBuilder::compound(list).position(gx)
    };
    Ok(b.friction(friction)
        .friction_combine_rule(CoefficientCombineRule::Min)
        .restitution(0.0)
        .contact_skin(0.0)
        .density(0.0))
}

fn setting(name: &str, value: f64, ok: bool, reason: &str) -> Result<(), SimError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(SimError::BadSetting {
            name: name.into(),
            value,
            reason: reason.into(),
        })
    }
}

impl SimRobot {
    /// Builds the world of `scene`: the arm at `scene.q0` at rest, the held part, the
    /// static parts at their true poses and the table.
    pub fn new(scene: &Scene) -> Result<SimRobot, SimError> {
        let m = &scene.arm;
        let ph = &scene.physics;
        let rate = m.control.control_rate_hz;
        setting(
            "arm.control.control_rate_hz",
            rate,
            rate > 0.0,
            "must be positive",
        )?;
        setting(
            "physics.substeps",
            ph.substeps as f64,
            ph.substeps >= 1,
            "must be >= 1",
        )?;
        setting(
            "physics.solver_iterations",
            ph.solver_iterations as f64,
            ph.solver_iterations >= 1,
            "must be >= 1",
        )?;
        setting(
            "physics.contact_natural_frequency",
            ph.contact_natural_frequency,
            ph.contact_natural_frequency > 0.0,
            "must be positive",
        )?;
        setting("physics.gravity", ph.gravity, true, "must be finite")?;
        setting(
            "friction",
            scene.friction,
            scene.friction >= 0.0,
            "must be >= 0",
        )?;
        let s = &scene.sensor;
        setting(
            "sensor.quantum",
            s.quantum,
            s.quantum >= 0.0,
            "must be >= 0",
        )?;
        setting(
            "sensor.position_noise",
            s.position_noise,
            s.position_noise >= 0.0,
            "must be >= 0",
        )?;
        setting(
            "sensor.velocity_noise",
            s.velocity_noise,
            s.velocity_noise >= 0.0,
            "must be >= 0",
        )?;
        for i in 0..DOF {
            setting(&format!("q0[{i}]"), scene.q0[i], true, "must be finite")?;
            let r = scene.links.radius[i];
            setting(&format!("links.radius[{i}]"), r, r >= 0.0, "must be >= 0")?;
            let ar = scene.armature[i];
            setting(&format!("armature[{i}]"), ar, ar >= 0.0, "must be >= 0")?;
            let d = m.joint_damping[i];
            setting(
                &format!("arm.joint_damping[{i}]"),
                d,
                d >= 0.0,
                "must be >= 0",
            )?;
        }

        let period = 1.0 / rate;
        let mut world = PhysicsWorld::new();
        world.gravity = DVec3::new(0.0, 0.0, -ph.gravity);
        let ip = &mut world.integration_parameters;
        ip.dt = period / ph.substeps as f64;
        ip.num_solver_iterations = ph.solver_iterations;
        ip.contact_recycling = false;
        // Clustering hands the solver merged manifolds and leaves the narrow-phase ones
        // without impulses; the ground-truth contact forces read the latter.
        ip.contact_clustering = false;
        ip.static_contact_softness.natural_frequency = ph.contact_natural_frequency;

        // The multibody: a fixed root at the shoulder, then link i in DH frame i. Joint i
        // turns about z of frame i-1. rapier's revolute DOF is the x axis of the joint frame,
        // so the joint frame is frame i-1 turned by Ry(-90 deg) (x onto z) in the parent, and
        // in the child it is that frame seen from frame i: C_i^-1 * Ry(-90 deg), where
        // T_i = Rz(theta) C_i (Eq. 14). Then parent_from_child = Rz(theta) C_i.
        let joint_frame = GPose::from_rotation(rapier3d_f64::glamx::DQuat::from_rotation_y(
            -std::f64::consts::FRAC_PI_2,
        ));
        let root = world.insert_body(RigidBodyBuilder::fixed().build());
        let mut bodies = [root; DOF + 1];
        let mut owners = Vec::new();
        for i in 0..DOF {
            let li = &m.links[i];
            setting(
                &format!("arm.links[{i}].mass"),
                li.mass,
                li.mass > 0.0,
                "must be positive",
            )?;
            let mut mprops = MassProperties::with_inertia_matrix(
                vec_to_g(&li.com),
                li.mass,
                mat_to_g(&li.inertia),
            );
            if i == DOF - 1 {
                if let Some(h) = &scene.held {
                    setting("held.mass", h.mass, h.mass >= 0.0, "must be >= 0")?;
                    if !finite_pose(&h.x_ea) {
                        return Err(SimError::BadPose {
                            what: "held.x_ea".into(),
                        });
                    }
                    if h.mass > 0.0 {
                        mprops += MassProperties::new(
                            vec_to_g(&h.x_ea.translation.vector),
                            h.mass,
                            DVec3::ZERO,
                        );
                    }
                }
            }
            let body = RigidBodyBuilder::dynamic()
                .additional_mass_properties(mprops)
                .can_sleep(false)
                .build();
            let h = world.insert_body(body);
            bodies[i + 1] = h;
            let dh = &m.dh[i];
            let c = dh_transform(dh.a, dh.alpha, dh.d, 0.0).to_pose();
            let c_inv = pose_to_g(&c.inverse());
            let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(joint_frame)
                .local_frame2(c_inv * joint_frame)
                .build();
            world
                .multibody_joints
                .insert(bodies[i], h, joint, true)
                .ok_or_else(|| SimError::BadSetting {
                    name: format!("joint {}", i + 1),
                    value: i as f64 + 1.0,
                    reason: "rapier refused the multibody joint".into(),
                })?;

            // Link collider: from the origin of frame i-1 (seen from frame i) to frame i's.
            let r = scene.links.radius[i];
            if r > 0.0 {
                let a = c.inverse().translation.vector;
                let b = Vector3::zeros();
                let builder = if i == DOF - 1 {
                    // A cylinder ending flush with the tool plate.
                    let len = a.norm().max(1e-3);
                    let axis = if a.norm() > 1e-9 {
                        a / a.norm()
                    } else {
                        -Vector3::z()
                    };
                    let rot = ::nalgebra::UnitQuaternion::rotation_between(&Vector3::y(), &axis)
                        .unwrap_or_else(::nalgebra::UnitQuaternion::identity);
                    let x = Pose::from_parts(::nalgebra::Translation3::from(axis * len / 2.0), rot);
                    ColliderBuilder::cylinder(len / 2.0, r).position(pose_to_g(&x))
                } else if (a - b).norm() < 1e-6 {
                    ColliderBuilder::ball(r)
                } else {
                    ColliderBuilder::capsule_from_endpoints(vec_to_g(&a), vec_to_g(&b), r)
                };
                let col = builder
                    .friction(scene.friction)
                    .friction_combine_rule(CoefficientCombineRule::Min)
                    .contact_skin(0.0)
                    .density(0.0)
                    .build();
                let ch = world.insert_collider(col, Some(h));
                owners.push((ch, Owner::Arm(ArmBody::Link(i + 1))));
            }
        }

        let mut held = None;
        if let Some(hp) = &scene.held {
            let col = collider_for(&hp.shape, &hp.name, &hp.x_ea, scene.friction)?.build();
            let ch = world.insert_collider(col, Some(bodies[DOF]));
            owners.push((ch, Owner::Arm(ArmBody::Held)));
            held = Some((ch, hp.x_ea));
        }

        let mut parts = Vec::new();
        for (k, p) in scene.parts.iter().enumerate() {
            if !finite_pose(&p.x_wb) {
                return Err(SimError::BadPose {
                    what: format!("part '{}' x_wb", p.name),
                });
            }
            let col = collider_for(&p.shape, &p.name, &p.x_wb, scene.friction)?.build();
            let ch = world.insert_collider(col, None);
            owners.push((ch, Owner::Obstacle(Obstacle::Part(k))));
            parts.push((p.name.clone(), p.x_wb));
        }
        if let Some(t) = &scene.table {
            let h = t.height_below_shoulder;
            setting("table.height_below_shoulder", h, true, "must be finite")?;
            setting(
                "table.half_size",
                t.half_size,
                t.half_size > 0.0,
                "must be positive",
            )?;
            let col = ColliderBuilder::cuboid(t.half_size, t.half_size, 0.05)
                .translation(DVec3::new(0.0, 0.0, -h - 0.05))
                .friction(scene.friction)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .contact_skin(0.0)
                .build();
            let ch = world.insert_collider(col, None);
            owners.push((ch, Owner::Obstacle(Obstacle::Table)));
        }

        // Self-contacts off; damping from the model (each insert wrote rapier's 0.1 default);
        // the initial configuration one joint at a time (see the module comment).
        {
            let link = *world
                .multibody_joints
                .rigid_body_link(bodies[1])
                .expect("link 1 is in the multibody");
            let mb = world
                .multibody_joints
                .get_multibody_mut(link.multibody)
                .expect("the arm's multibody exists");
            mb.set_self_contacts_enabled(false);
            for i in 1..=DOF {
                let l = mb.link_mut(i).expect("seven links");
                l.joint.apply_displacement(&[scene.q0[i - 1]]);
            }
            let ids: Vec<usize> = (1..=DOF)
                .map(|i| mb.link(i).expect("seven links").assembly_id())
                .collect();
            let damping = mb.damping_mut();
            for (i, id) in ids.iter().enumerate() {
                damping[*id] = m.joint_damping[i];
            }
            let armature = mb.armature_mut();
            for (i, id) in ids.iter().enumerate() {
                armature[*id] = scene.armature[i];
            }
            mb.forward_kinematics(&world.bodies, false);
            mb.update_rigid_bodies(&mut world.bodies, true);
        }

        let mut sim = SimRobot {
            model: m.clone(),
            world,
            bodies,
            owners,
            held,
            parts,
            period,
            substeps: ph.substeps,
            sensor: *s,
            rng: ChaCha8Rng::seed_from_u64(s.seed),
            ticks: 0,
            sensed: RobotState {
                time: 0.0,
                q: Joints::zeros(),
                qd: Joints::zeros(),
            },
        };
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
        let x_wa = self.held.map(|(_, x_ea)| x_we * x_ea);
        let dt = self.world.integration_parameters.dt;
        let mut contacts = Vec::new();
        let owner = |h: ColliderHandle| self.owners.iter().find(|(c, _)| *c == h).map(|(_, o)| *o);
        for pair in self.world.narrow_phase.contact_pairs() {
            let (o1, o2) = match (owner(pair.collider1), owner(pair.collider2)) {
                (Some(a), Some(b)) => (a, b),
                _ => continue,
            };
            // Orient each pair arm-first; `sign` turns quantities of collider 1 into the arm's.
            let (arm, obstacle, arm_is_1) = match (o1, o2) {
                (Owner::Arm(a), Owner::Obstacle(b)) => (a, b, true),
                (Owner::Obstacle(b), Owner::Arm(a)) => (a, b, false),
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
        self.sensed = self.sense();
        Ok(self.sensed)
    }
}
