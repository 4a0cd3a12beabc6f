//! Building the simulated world from a [`Scene`], stage by stage: check the settings, make
//! the physics world, build the arm multibody (links, joints, link colliders), add the held
//! part, the fixed parts and the table, then set the multibody's contacts, initial
//! configuration, damping and armature.
//!
//! The stages insert bodies and colliders in a fixed order (root, then per link its body,
//! joint and collider, then the held part, the parts, the table): rapier's handles and its
//! solver's iteration order follow insertion, so the order is part of the behaviour.

use crate::collider::{collider_for, finite_pose};
use crate::convert::{mat_to_g, pose_to_g, vec_to_g};
use crate::error::SimError;
use crate::groove::GrooveDispatcher;
use crate::plant::{j2mp_inverse, PlantDraw};
use crate::scene::{PhysicsSettings, Scene, SceneFault};
use crate::truth::{ArmBody, Obstacle};
use ::nalgebra::Vector3;
use rapier3d_f64::glamx::DVec3;
use rapier3d_f64::math::Pose as GPose;
use rapier3d_f64::prelude::*;
mod checks;
use checks::{check_plant, check_settings, setting};

use touchfit::{
    kinematics::dh_transform,
    math::{Pose, DOF},
};

/// Which arm body a collider belongs to, and which obstacle a static collider is.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Owner {
    Arm(ArmBody),
    Obstacle(Obstacle),
}

/// The built world and the handles the running simulation needs.
pub(crate) struct Built {
    pub(crate) world: PhysicsWorld,
    /// Rigid bodies of the multibody: 0 the fixed root, 1..=7 links 1..7.
    pub(crate) bodies: [RigidBodyHandle; DOF + 1],
    pub(crate) owners: Vec<(ColliderHandle, Owner)>,
    pub(crate) held: Option<(ColliderHandle, Pose)>,
    pub(crate) parts: Vec<(String, Pose)>,
    /// The control period (s).
    pub(crate) period: f64,
    /// What releasing the held part needs (`None` without a held part).
    pub(crate) release: Option<ReleaseInfo>,
}

/// What the simulator needs to let go of the held part: link 7's mass properties without
/// it, and the part's (physical) mass and centre of mass in its frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ReleaseInfo {
    pub(crate) link7_bare: MassProperties,
    pub(crate) mass: f64,
    pub(crate) com_a: Vector3<f64>,
    /// The free body's soft-CCD reach (the scene's `physics.soft_ccd_prediction`).
    pub(crate) soft_ccd_prediction: f64,
}

/// Builds the world of `scene`: the arm at `scene.q0` at rest, the held part, the static
/// parts at their true poses and the table.
pub(crate) fn build(scene: &Scene) -> Result<Built, SimError> {
    check_settings(scene)?;
    // A realistic plant builds the world of its physical arm and grasp; the ideal plant
    // (no draw) builds the scene as given.
    let physical;
    let scene = match &scene.plant {
        None => scene,
        Some(d) => {
            check_plant(d)?;
            physical = scene.physical();
            &physical
        }
    };
    let period = 1.0 / scene.arm.control.control_rate_hz;
    let mut world = physics_world(&scene.physics, period);
    let mut owners = Vec::new();
    let bodies = arm_multibody(&mut world, scene, &mut owners)?;
    let held = add_held(&mut world, scene, bodies[DOF], &mut owners)?;
    let parts = add_parts(&mut world, scene, &mut owners)?;
    add_table(&mut world, scene, &mut owners)?;
    set_up_multibody(&mut world, &bodies, scene);
    let release = scene.held.as_ref().map(|h| ReleaseInfo {
        link7_bare: bare_link_mass_properties(scene, DOF - 1),
        mass: h.mass,
        com_a: scene
            .plant
            .as_ref()
            .map_or_else(Vector3::zeros, |d| Vector3::from(d.held_com_offset_m)),
        soft_ccd_prediction: scene.physics.soft_ccd_prediction,
    });
    Ok(Built {
        world,
        bodies,
        owners,
        held,
        parts,
        period,
        release,
    })
}

/// An empty world with the scene's gravity and the solver settings that matter (see the
/// robot module's notes).
fn physics_world(ph: &PhysicsSettings, period: f64) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    // A cylinder in a groove meets the groove's exact surface (crate::groove).
    world.narrow_phase = NarrowPhase::with_query_dispatcher(GrooveDispatcher);
    world.gravity = DVec3::new(0.0, 0.0, -ph.gravity);
    let ip = &mut world.integration_parameters;
    ip.dt = period / ph.substeps as f64;
    ip.num_solver_iterations = ph.solver_iterations;
    ip.contact_recycling = false;
    // Clustering hands the solver merged manifolds and leaves the narrow-phase ones
    // without impulses; the ground-truth contact forces read the latter.
    ip.contact_clustering = false;
    ip.static_contact_softness.natural_frequency = ph.contact_natural_frequency;
    // The length unit is rapier's default 1 (m), so the normalized distance is in metres.
    ip.normalized_prediction_distance = ph.prediction_distance;
    world
}

/// The multibody: a fixed root at the shoulder, then link i in DH frame i, each with its
/// joint and its collider (inserted in that order, link by link).
///
/// Joint i turns about z of frame i-1. rapier's revolute DOF is the x axis of the joint
/// frame, so the joint frame is frame i-1 turned by Ry(-90 deg) (x onto z) in the parent, and
/// in the child it is that frame seen from frame i: C_i^-1 * Ry(-90 deg), where
/// T_i = Rz(theta) C_i (Eq. 14). Then parent_from_child = Rz(theta) C_i.
fn arm_multibody(
    world: &mut PhysicsWorld,
    scene: &Scene,
    owners: &mut Vec<(ColliderHandle, Owner)>,
) -> Result<[RigidBodyHandle; DOF + 1], SimError> {
    let m = &scene.arm;
    let joint_frame = GPose::from_rotation(rapier3d_f64::glamx::DQuat::from_rotation_y(
        -std::f64::consts::FRAC_PI_2,
    ));
    let root = world.insert_body(RigidBodyBuilder::fixed().build());
    let mut bodies = [root; DOF + 1];
    for i in 0..DOF {
        let mprops = link_mass_properties(scene, i)?;
        let body = RigidBodyBuilder::dynamic()
            .additional_mass_properties(mprops)
            .can_sleep(false)
            .soft_ccd_prediction(scene.physics.soft_ccd_prediction)
            .build();
        let h = world.insert_body(body);
        bodies[i + 1] = h;
        let dh = &m.dh[i];
        let c = dh_transform(dh.a, dh.alpha, dh.d, 0.0).to_pose();
        let c_inv = pose_to_g(&c.inverse());
        // T_i = Rz(q + theta_offset) C_i: a zero offset (the WAM's, and every ideal plant's)
        // leaves the parent-side frame untouched.
        let frame1 = if dh.theta_offset != 0.0 {
            GPose::from_rotation(rapier3d_f64::glamx::DQuat::from_rotation_z(dh.theta_offset))
                * joint_frame
        } else {
            joint_frame
        };
        let mut jb = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
            .local_frame1(frame1)
            .local_frame2(c_inv * joint_frame);
        if scene.plant.as_ref().is_some_and(|p| p.joint_stops) {
            // The joint coordinate is the joint angle q (see the robot module), so the stops
            // are the model's limits as they stand.
            jb = jb.limits(JointAxis::AngX, [m.joint_min[i], m.joint_max[i]]);
        }
        let joint = jb.build();
        world
            .multibody_joints
            .insert(bodies[i], h, joint, true)
            .ok_or_else(|| SimError::BadSetting {
                name: format!("joint {}", i + 1),
                value: i as f64 + 1.0,
                reason: "rapier refused the multibody joint".into(),
            })?;
        if let Some(col) = link_collider(scene, i, &c) {
            let ch = world.insert_collider(col, Some(h));
            owners.push((ch, Owner::Arm(ArmBody::Link(i + 1))));
        }
    }
    Ok(bodies)
}

/// Link i's mass properties in its DH frame; link 7 carries the held part's mass as a point
/// at the origin of A's frame (its inertia about that point is left out).
fn link_mass_properties(scene: &Scene, i: usize) -> Result<MassProperties, SimError> {
    let li = &scene.arm.links[i];
    setting(
        &format!("arm.links[{i}].mass"),
        li.mass,
        li.mass > 0.0,
        "must be positive",
    )?;
    let mut mprops = bare_link_mass_properties(scene, i);
    if i == DOF - 1 {
        if let Some(h) = &scene.held {
            setting("held.mass", h.mass, h.mass >= 0.0, "must be >= 0")?;
            if !finite_pose(&h.x_ea) {
                return Err(SimError::BadPose {
                    what: "held.x_ea".into(),
                });
            }
            if h.mass > 0.0 {
                // A realistic plant's held part has its centre of mass off A's origin.
                let at = match &scene.plant {
                    Some(d) => {
                        h.x_ea * ::nalgebra::Point3::from(Vector3::from(d.held_com_offset_m))
                    }
                    None => ::nalgebra::Point3::from(h.x_ea.translation.vector),
                };
                mprops += MassProperties::new(vec_to_g(&at.coords), h.mass, DVec3::ZERO);
            }
        }
    }
    Ok(mprops)
}

/// Link i's own mass properties in its DH frame (nothing held).
fn bare_link_mass_properties(scene: &Scene, i: usize) -> MassProperties {
    let li = &scene.arm.links[i];
    MassProperties::with_inertia_matrix(vec_to_g(&li.com), li.mass, mat_to_g(&li.inertia))
}

/// Link i's collider, from the origin of frame i-1 (seen from frame i, `c` being link i's
/// fixed DH transform C_i) to frame i's: a capsule (a ball when the two coincide), and for
/// link 7 a cylinder ending flush with the tool plate. `None` for a zero radius.
fn link_collider(scene: &Scene, i: usize, c: &Pose) -> Option<Collider> {
    let r = scene.links.radius[i];
    if r <= 0.0 {
        return None;
    }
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
    Some(
        builder
            .friction(scene.friction)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .contact_skin(0.0)
            .density(0.0)
            .build(),
    )
}

/// The held part A's collider on link 7, placed by `x_ea`.
fn add_held(
    world: &mut PhysicsWorld,
    scene: &Scene,
    link7: RigidBodyHandle,
    owners: &mut Vec<(ColliderHandle, Owner)>,
) -> Result<Option<(ColliderHandle, Pose)>, SimError> {
    let Some(hp) = &scene.held else {
        return Ok(None);
    };
    let col = collider_for(&hp.shape, &hp.name, &hp.x_ea, scene.friction)?.build();
    let ch = world.insert_collider(col, Some(link7));
    owners.push((ch, Owner::Arm(ArmBody::Held)));
    Ok(Some((ch, hp.x_ea)))
}

/// The fixed parts B as fixed colliders at their true poses `x_wb`.
fn add_parts(
    world: &mut PhysicsWorld,
    scene: &Scene,
    owners: &mut Vec<(ColliderHandle, Owner)>,
) -> Result<Vec<(String, Pose)>, SimError> {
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
    Ok(parts)
}

/// The table, if any: a 10 cm slab whose top lies `height_below_shoulder` below the
/// shoulder.
fn add_table(
    world: &mut PhysicsWorld,
    scene: &Scene,
    owners: &mut Vec<(ColliderHandle, Owner)>,
) -> Result<(), SimError> {
    let Some(t) = &scene.table else {
        return Ok(());
    };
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
    Ok(())
}

/// Self-contacts off; damping from the model (each insert wrote rapier's 0.1 default); the
/// initial configuration one joint at a time (`Multibody::apply_displacements` panics on a
/// fixed root); the armature; then the link poses from the joints.
fn set_up_multibody(world: &mut PhysicsWorld, bodies: &[RigidBodyHandle; DOF + 1], scene: &Scene) {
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
        damping[*id] = scene.arm.joint_damping[i];
    }
    if let Some(d) = &scene.plant {
        // Viscous joint friction is rapier's joint damping on top of the model's; dry friction
        // starts at its static value (the arm is at rest) and follows the Stribeck curve
        // from the robot's step (see `SimRobot::set_joint_constraints`).
        let damping = mb.damping_mut();
        for (i, id) in ids.iter().enumerate() {
            damping[*id] += d.friction.viscous_nms[i];
        }
        let frictions = mb.frictions_mut();
        for (i, id) in ids.iter().enumerate() {
            frictions[*id] = d.friction.static_nm[i];
        }
    }
    let armature = mb.armature_mut();
    for (i, id) in ids.iter().enumerate() {
        armature[*id] = scene.armature[i];
    }
    mb.forward_kinematics(&world.bodies, false);
    mb.update_rigid_bodies(&mut world.bodies, true);
}

/// The held part of `scene` (its physical scene) as a free body, in A's frame: the shape's
/// mass properties at unit density scaled to the part's mass, the plant's centre-of-mass
/// offset added, exactly as [`SimRobot::release_held`](crate::SimRobot::release_held) gives
/// them to the released body.
pub(crate) fn released_mass(scene: &Scene) -> Result<Option<crate::world::ReleasedBody>, SimError> {
    let Some(h) = &scene.held else {
        return Ok(None);
    };
    if !(h.mass > 0.0 && h.mass.is_finite()) {
        return Err(SimError::BadSetting {
            name: "held.mass".into(),
            value: h.mass,
            reason: "must be positive for the part to be released as a free body".into(),
        });
    }
    let c = collider_for(&h.shape, &h.name, &Pose::identity(), 0.0)?.build();
    let mut props = c.shape().mass_properties(1.0).transform_by(c.position());
    props.set_mass(h.mass, true);
    if let Some(d) = &scene.plant {
        props.local_com += vec_to_g(&Vector3::from(d.held_com_offset_m));
    }
    let m = props.reconstruct_inertia_matrix();
    let col = |v: DVec3| Vector3::new(v.x, v.y, v.z);
    Ok(Some(crate::world::ReleasedBody {
        mass: h.mass,
        com_a: col(props.local_com),
        inertia_a: ::nalgebra::Matrix3::from_columns(&[
            col(m.x_axis),
            col(m.y_axis),
            col(m.z_axis),
        ]),
    }))
}
