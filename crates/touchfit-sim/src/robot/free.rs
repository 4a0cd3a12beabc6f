//! When the arm may step by its own chain dynamics ([`super::chain`]) instead of rapier's:
//! while no shape of the arm or of the held part is within a margin of any obstacle.

use super::chain::{Chain, ChainPose};
use crate::build::Owner;
use crate::convert::{vec_from_g, vec_to_g};
use crate::groove::GrooveDispatcher;
use crate::truth::{ArmBody, Obstacle};
use rapier3d_f64::parry::bounding_volume::{Aabb, BoundingVolume};
use rapier3d_f64::parry::query::QueryDispatcher;
use rapier3d_f64::prelude::*;
use touchfit::math::{Joints, DOF};

/// How far (m) around an arm shape obstacles are measured: a shape farther from every
/// obstacle has this much room.
const LOOKAHEAD: f64 = 0.02;

/// The fewest steps the check rests after a shape was found near an obstacle: a shape in
/// contact is measured every this many steps at most (each measurement is a GJK distance,
/// a few microseconds), and the chain takes over at most this late after a contact ends.
const MIN_REST: u32 = 25;

/// An obstacle's collider: its world box and handle.
type Member = (Aabb, ColliderHandle);

/// Free-space stepping: the chain, the shapes it must keep clear and the count of steps.
#[derive(Debug, Clone)]
pub(crate) struct FreeMotion {
    /// The chain, read from the multibody after rapier's first step (rapier computes the
    /// bodies' mass properties from their colliders there); `None` before.
    pub(crate) chain: Option<Chain>,
    /// The arm's colliders (links and held part): handle, the index of the link carrying
    /// it (0 for link 1) and its reach (m), the farthest its box's corners are from the
    /// link's frame origin.
    arm: Vec<(ColliderHandle, usize, f64)>,
    /// The obstacles' world boxes, one group per fixed part and the table: the group's
    /// union, then its colliders' boxes and handles.
    groups: Vec<(Aabb, Vec<Member>)>,
    /// How far (m) every arm shape's box must stay from every obstacle's box at rest; a
    /// moving shape's margin adds twice the distance its fastest point covers in a step.
    margin: f64,
    /// Per arm shape: how far (m) it may yet travel before its distance to the obstacles
    /// must be measured again ([`FreeMotion::clear`]).
    room: Vec<f64>,
    /// Checks still to skip after an arm shape was found near an obstacle.
    rest: u32,
    /// Per arm shape: the obstacle collider (group, member) measured nearest last.
    near: Vec<Option<(usize, usize)>>,
    /// The arm shape last found near an obstacle.
    blocker: Option<usize>,
    /// The chain's last pose and the joints it is of ([`FreeMotion::pose_at`]).
    pose: Option<(Joints, std::sync::Arc<ChainPose>)>,
    /// Whether the last physics step was the chain's: rapier's colliders and body
    /// velocities then lag the bodies and are brought up to date before its next step.
    pub(crate) parked: bool,
    /// Physics steps taken by the chain and by rapier.
    pub(crate) chain_steps: u64,
    pub(crate) rapier_steps: u64,
    /// Exact distances measured between an arm shape and an obstacle.
    pub(crate) distances: u64,
}

impl FreeMotion {
    /// `None` when the multibody is not the chain [`Chain::of`] can step.
    pub(crate) fn new(
        world: &PhysicsWorld,
        bodies: &[RigidBodyHandle; DOF + 1],
        owners: &[(ColliderHandle, Owner)],
        margin: f64,
    ) -> Option<FreeMotion> {
        read_chain(world, bodies)?;
        let mut arm = Vec::new();
        for (ch, o) in owners {
            if !matches!(o, Owner::Arm(ArmBody::Link(_) | ArmBody::Held)) {
                continue;
            }
            let c = world.colliders.get(*ch)?;
            let parent = c.parent()?;
            let link = bodies[1..].iter().position(|b| *b == parent)?;
            let local = c.shape().compute_aabb(c.position_wrt_parent()?);
            let reach = local
                .vertices()
                .iter()
                .fold(0.0f64, |m, v| m.max(v.length()));
            arm.push((*ch, link, reach));
        }
        let room = vec![0.0; arm.len()];
        let near = vec![None; arm.len()];
        let mut free = FreeMotion {
            chain: None,
            room,
            rest: 0,
            near,
            blocker: None,
            pose: None,
            arm,
            groups: Vec::new(),
            margin,
            parked: false,
            chain_steps: 0,
            rapier_steps: 0,
            distances: 0,
        };
        free.refresh_obstacles(&world.colliders, owners);
        Some(free)
    }

    /// The chain, read from the multibody once rapier has stepped (its bodies' masses are
    /// set in its first step).
    pub(crate) fn chain(
        &mut self,
        world: &PhysicsWorld,
        bodies: &[RigidBodyHandle; DOF + 1],
    ) -> Option<&Chain> {
        if self.chain.is_none() && self.rapier_steps > 0 {
            self.chain = read_chain(world, bodies);
        }
        self.chain.as_ref()
    }

    /// Takes the obstacles' boxes anew (after a part has moved).
    pub(crate) fn refresh_obstacles(
        &mut self,
        colliders: &ColliderSet,
        owners: &[(ColliderHandle, Owner)],
    ) {
        let mut groups: Vec<(Obstacle, Aabb, Vec<Member>)> = Vec::new();
        for (ch, o) in owners {
            let Owner::Obstacle(ob) = o else { continue };
            let Some(c) = colliders.get(*ch) else {
                continue;
            };
            let b = c.compute_aabb();
            match groups.iter_mut().find(|(g, _, _)| g == ob) {
                Some((_, union, members)) => {
                    *union = union.merged(&b);
                    members.push((b, *ch));
                }
                None => groups.push((*ob, b, vec![(b, *ch)])),
            }
        }
        self.groups = groups.into_iter().map(|(_, u, m)| (u, m)).collect();
        self.near.iter_mut().for_each(|n| *n = None);
        self.forget_room();
    }

    /// Whether every arm shape is clear of every obstacle by the margin after a step of
    /// `dt` from pose `pose` at joint velocities `qd`.
    ///
    /// A shape's distance to the obstacles is measured (parry's exact distance, for the
    /// obstacles whose boxes come within `LOOKAHEAD`) only when the room it had left at the
    /// last measurement is used up: each step spends twice the distance the shape's fastest
    /// point covers in it at the current speed. Any step by rapier spends all the room.
    /// After a shape was found near, the check rests ([`FreeMotion::resting`]) for the steps
    /// it would take at least to leave (rapier steps meanwhile, which is always safe).
    pub(crate) fn clear(
        &mut self,
        world: &PhysicsWorld,
        pose: &ChainPose,
        qd: &Joints,
        dt: f64,
    ) -> bool {
        let Some(chain) = self.chain.as_ref() else {
            return false;
        };
        let vels = chain.origin_velocities(pose, qd);
        // The shape found near last time first: it is most likely near again.
        let n = self.arm.len();
        let first = self.blocker.unwrap_or(0);
        for k in (0..n).map(|j| (first + j) % n) {
            let (ch, link, reach) = self.arm[k];
            let (v, w) = vels[link];
            let travel = 2.0 * (v.norm() + w.norm() * reach) * dt;
            if self.room[k] > travel {
                self.room[k] -= travel;
                continue;
            }
            let Some(c) = world.colliders.get(ch) else {
                continue;
            };
            let (Some(parent), Some(rel)) = (c.parent(), c.position_wrt_parent()) else {
                return false;
            };
            let Some(body) = world.bodies.get(parent) else {
                return false;
            };
            let x = *body.position() * *rel;
            let measured = std::cell::Cell::new(0u64);
            let measure = |g: usize, i: usize| -> f64 {
                measured.set(measured.get() + 1);
                // A pair parry cannot measure counts as touching.
                let Some(m) = world.colliders.get(self.groups[g].1[i].1) else {
                    return 0.0;
                };
                // The world's dispatcher: a grooved part is measured by its pieces.
                GrooveDispatcher
                    .distance(&x.inv_mul(m.position()), c.shape(), m.shape())
                    .map_or(0.0, |d| d.distance)
            };
            let near = |d: f64| d - self.margin - travel <= 0.0;
            // A shape in contact is near: rapier's last step found a contact point (within
            // its prediction distance, or a soft-CCD step's reach) closer than the margin, so
            // no distance needs measuring. This decides only "near", never "clear" (a
            // stale point costs one rapier step), and it spares the GJK distance of a
            // shape pressed into an obstacle (a tetrahedron of GJK per piece of a compound).
            let mut nearest = contact_distance(world, ch);
            if !near(nearest) {
                nearest = LOOKAHEAD;
                // The obstacle that was near last time first: a shape resting on a face is
                // found near by one measurement.
                if let Some((g, i)) = self.near[k] {
                    nearest = measure(g, i);
                }
            }
            if !near(nearest) {
                let b = c.shape().compute_aabb(&x).loosened(LOOKAHEAD);
                'groups: for (g, (union, members)) in self.groups.iter().enumerate() {
                    if !union.intersects(&b) {
                        continue;
                    }
                    for (i, (mb, _)) in members.iter().enumerate() {
                        if mb.intersects(&b) {
                            let d = measure(g, i);
                            if d < nearest {
                                nearest = d;
                                self.near[k] = Some((g, i));
                                if near(d) {
                                    break 'groups;
                                }
                            }
                        }
                    }
                }
            }
            self.distances += measured.get();
            let room = nearest - self.margin - travel;
            if room <= 0.0 {
                self.blocker = Some(k);
                self.room.iter_mut().for_each(|r| *r = 0.0);
                let leave = (self.margin + travel - nearest) / travel.max(1e-5);
                self.rest = leave.clamp(MIN_REST as f64, 50.0) as u32;
                return false;
            }
            self.room[k] = room;
        }
        true
    }

    /// The chain's pose at `q` (kept from the last call: a step's end is the next one's
    /// start). The chain must have been read.
    pub(crate) fn pose_at(&mut self, q: &Joints) -> std::sync::Arc<ChainPose> {
        if let Some((at, p)) = &self.pose {
            if at == q {
                return p.clone();
            }
        }
        let p = std::sync::Arc::new(self.chain.as_ref().expect("the chain was read").pose(q));
        self.pose = Some((*q, p.clone()));
        p
    }

    /// Whether the check rests this step (after a shape was found near an obstacle).
    pub(crate) fn resting(&mut self) -> bool {
        if self.rest > 0 {
            self.rest -= 1;
            true
        } else {
            false
        }
    }

    /// Forgets every shape's room (after rapier stepped, or an obstacle moved).
    pub(crate) fn forget_room(&mut self) {
        self.room.iter_mut().for_each(|r| *r = 0.0);
    }

    /// Brings rapier's colliders of the arm and its bodies' velocities up to the bodies'
    /// poses and the joints' velocities before rapier steps again after the chain.
    pub(crate) fn unpark(
        &mut self,
        world: &mut PhysicsWorld,
        bodies: &[RigidBodyHandle; DOF + 1],
        q: &Joints,
        qd: &Joints,
    ) {
        if !self.parked {
            return;
        }
        self.parked = false;
        if self.chain.is_none() {
            return;
        }
        // The pose the chain's last step ended at, kept by `pose_at`.
        let pose = self.pose_at(q);
        let chain = self.chain.as_ref().expect("checked above");
        let vels = chain.body_velocities(&pose, qd);
        for (i, (v, w)) in vels.iter().enumerate() {
            if let Some(rb) = world.bodies.get_mut(bodies[i + 1]) {
                rb.set_vels(
                    RigidBodyVelocity {
                        linvel: vec_to_g(v),
                        angvel: vec_to_g(w),
                    },
                    false,
                );
            }
        }
        for &(ch, _, _) in &self.arm {
            let Some(c) = world.colliders.get(ch) else {
                continue;
            };
            let (Some(parent), Some(rel)) = (c.parent(), c.position_wrt_parent().copied()) else {
                continue;
            };
            let Some(body) = world.bodies.get(parent) else {
                continue;
            };
            let x = *body.position() * rel;
            if let Some(c) = world.colliders.get_mut(ch) {
                c.set_position(x);
            }
        }
    }
}

/// The smallest distance (m) of a contact point that rapier's narrow phase holds for the
/// collider `ch` (infinity without one): its last step's manifolds, each point within the
/// pair's prediction distance.
fn contact_distance(world: &PhysicsWorld, ch: ColliderHandle) -> f64 {
    world
        .narrow_phase
        .contact_pairs_with(ch)
        .flat_map(|pair| pair.manifolds())
        .flat_map(|m| m.points.iter())
        .fold(f64::INFINITY, |d, p| d.min(p.dist))
}

fn read_chain(world: &PhysicsWorld, bodies: &[RigidBodyHandle; DOF + 1]) -> Option<Chain> {
    let link = world.multibody_joints.rigid_body_link(bodies[1])?;
    let mb = world.multibody_joints.get_multibody(link.multibody)?;
    Chain::of(mb, &world.bodies, bodies[0], vec_from_g(world.gravity))
}
