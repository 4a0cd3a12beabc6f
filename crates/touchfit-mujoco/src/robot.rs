//! The simulated WAM in MuJoCo: the scene's MJCF compiled and stepped, joint torques applied
//! as generalised forces each control period, encoder readings out. The release of A swaps in
//! the world's second document ([`released_mjcf`]), A a free body there, and carries the
//! arm's state over.

use crate::error::MujocoError;
use crate::mjcf::{released_mjcf, scene_mjcf, GeomOwner, Mjcf};
use mujoco_rs::prelude::{MjData, MjModel};
use mujoco_rs::wrappers::mj_data::MjtWarning;
use mujoco_rs::wrappers::mj_model::MjtObjBase;
use nalgebra::{Quaternion, Translation3, UnitQuaternion, Vector3};
use touchfit::math::{Joints, Pose, DOF};
use touchfit::robot::{check_torques, Robot, RobotError, RobotState};
use touchfit_sim::stops::StopRecorder;
use touchfit_sim::{ArmBody, JointStopHit, Obstacle};
use touchfit_sim::{
    ContactTruth, Encoders, PlantDraw, ReleasedBody, Scene, SimTruth, SimWorld, WorldError,
};

/// The arm and its world in MuJoCo. Implements [`Robot`]: the executor sees only sensed
/// joints. Ground truth for scoring is [`MujocoRobot::truth`], as from the rapier backend.
pub struct MujocoRobot {
    data: MjData<Box<MjModel>>,
    /// A copy of the model whose joint friction is set for the next step, then swapped in
    /// (the binding changes a live model's numbers only through unsafe code).
    spare: Option<Box<MjModel>>,
    ids: Ids,
    /// The scene, for the document after the release.
    scene: Scene,
    held_x_ea: Option<Pose>,
    /// After the release: the free body's mass properties.
    released: Option<ReleasedBody>,
    /// MuJoCo's count of bad accelerations (it resets the state on one) before this tick.
    bad_qacc: i32,
    parts: Vec<(String, Pose)>,
    period: f64,
    substeps: usize,
    ticks: u64,
    encoders: Encoders,
    sensed: RobotState,
    plant: Option<PlantDraw>,
    stops: Option<StopRecorder>,
}

impl std::fmt::Debug for MujocoRobot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MujocoRobot")
            .field("period", &self.period)
            .field("substeps", &self.substeps)
            .field("time", &self.sensed.time)
            .field("parts", &self.parts.len())
            .finish_non_exhaustive()
    }
}

impl MujocoRobot {
    /// Builds and compiles the world of `scene`: the arm at `scene.q0` at rest, the held
    /// part, the fixed parts at their true poses and the table.
    pub fn new(scene: &Scene) -> Result<MujocoRobot, MujocoError> {
        let mjcf = scene_mjcf(scene)?;
        let (model, ids) = compile(&mjcf, false)?;
        let physical = scene.physical();
        let plant = scene.plant.clone();
        let spare = plant.as_ref().map(|_| Box::new(model.clone()));
        let mut data = MjData::new(Box::new(model));
        for i in 0..DOF {
            data.qpos_mut()[ids.qpos[i]] = scene.q0[i];
        }
        data.forward();
        let period = mjcf.period;
        let mut robot = MujocoRobot {
            data,
            spare,
            ids,
            scene: scene.clone(),
            released: None,
            bad_qacc: 0,
            held_x_ea: physical.held.as_ref().map(|h| h.x_ea),
            parts: scene
                .parts
                .iter()
                .map(|p| (p.name.clone(), p.x_wb))
                .collect(),
            period,
            substeps: scene.physics.substeps,
            ticks: 0,
            encoders: Encoders::of_scene(scene, period),
            sensed: RobotState {
                time: 0.0,
                q: Joints::zeros(),
                qd: Joints::zeros(),
            },
            stops: plant
                .as_ref()
                .filter(|d| d.joint_stops)
                .map(|_| StopRecorder::new(scene.arm.joint_min, scene.arm.joint_max)),
            plant,
        };
        robot.record_stops();
        let (q, qd) = robot.true_joints();
        robot.sensed = robot.encoders.read(0, &q, &qd);
        Ok(robot)
    }

    fn true_joints(&self) -> (Joints, Joints) {
        let (qp, qv) = (self.data.qpos(), self.data.qvel());
        (
            Joints::from_fn(|i, _| qp[self.ids.qpos[i]]),
            Joints::from_fn(|i, _| qv[self.ids.dofs[i]]),
        )
    }

    fn record_stops(&mut self) {
        let (q, _) = self.true_joints();
        let time = self.ticks as f64 * self.period;
        if let Some(r) = self.stops.as_mut() {
            r.record(time, &q);
        }
    }

    /// Each joint's dry-friction bound for the next physics step, from the Stribeck curve at
    /// its true velocity (MuJoCo's frictionloss is the same implicit, impulse-bounded dry
    /// friction as the rapier backend's joint friction).
    fn set_joint_friction(&mut self) {
        let (Some(d), Some(mut spare)) = (self.plant.as_ref(), self.spare.take()) else {
            return;
        };
        let (_, qd) = self.true_joints();
        let loss = spare.dof_frictionloss_mut();
        for i in 0..DOF {
            loss[self.ids.dofs[i]] = d.friction.dry_bound(i, qd[i]);
        }
        let old = self.data.swap_model(spare);
        self.spare = Some(old);
    }

    /// The plant's draw (`None` for the ideal plant). Truth: for scoring and reports.
    #[must_use]
    pub fn plant(&self) -> Option<&PlantDraw> {
        self.plant.as_ref()
    }

    /// Every arrival of a joint at one of its stops so far (empty without stops).
    #[must_use]
    pub fn joint_stop_hits(&self) -> &[JointStopHit] {
        self.stops.as_ref().map_or(&[], StopRecorder::hits)
    }

    /// Ground truth for **scoring and tests only**, in the rapier backend's terms.
    #[must_use]
    pub fn truth(&self) -> SimTruth {
        let (q, qd) = self.true_joints();
        let (xpos, xquat) = (self.data.xpos(), self.data.xquat());
        let pose = |b: usize| {
            let (p, r) = (xpos[b], xquat[b]);
            Pose::from_parts(
                Translation3::new(p[0], p[1], p[2]),
                UnitQuaternion::from_quaternion(Quaternion::new(r[0], r[1], r[2], r[3])),
            )
        };
        let link_poses: [Pose; DOF] = std::array::from_fn(|i| pose(self.ids.links[i]));
        let x_we = link_poses[DOF - 1];
        let x_wa = match self.ids.released {
            Some((body, _, _)) => Some(pose(body)),
            None => self.held_x_ea.map(|x_ea| x_we * x_ea),
        };
        SimTruth {
            time: self.ticks as f64 * self.period,
            q,
            qd,
            link_poses,
            x_we,
            x_wa,
            parts: self.parts.clone(),
            contacts: self.contacts(),
        }
    }

    /// Contacts between the arm's side and an obstacle that carry force. MuJoCo's contact
    /// normal points from geom1 to geom2 and its contact force (in the contact frame, normal
    /// first) is the one geom1 exerts on geom2.
    fn contacts(&self) -> Vec<ContactTruth> {
        let mut out = Vec::new();
        for (k, c) in self.data.contact().iter().enumerate() {
            let owner = |g: i32| {
                usize::try_from(g)
                    .ok()
                    .and_then(|g| self.ids.owners.get(g).copied().flatten())
            };
            let (Some(o1), Some(o2)) = (owner(c.geom1), owner(c.geom2)) else {
                continue;
            };
            // The released part is the arm's side against an obstacle and an obstacle
            // against a link.
            let (arm, obstacle, arm_is_1) = match (o1, o2) {
                (GeomOwner::Arm(a), GeomOwner::Obstacle(b)) => (a, b, true),
                (GeomOwner::Obstacle(b), GeomOwner::Arm(a)) => (a, b, false),
                (GeomOwner::Released, GeomOwner::Obstacle(b)) => (ArmBody::Held, b, true),
                (GeomOwner::Obstacle(b), GeomOwner::Released) => (ArmBody::Held, b, false),
                (GeomOwner::Arm(a), GeomOwner::Released) => (a, Obstacle::Held, true),
                (GeomOwner::Released, GeomOwner::Arm(a)) => (a, Obstacle::Held, false),
                _ => continue,
            };
            let f = self.data.contact_force(k);
            if f[0] <= 0.0 {
                continue;
            }
            let fr = &c.frame;
            let axis = |r: usize| Vector3::new(fr[3 * r], fr[3 * r + 1], fr[3 * r + 2]);
            let n12 = axis(0);
            let on_2 = n12 * f[0] + axis(1) * f[1] + axis(2) * f[2];
            let (force_on_arm, normal_w) = if arm_is_1 { (-on_2, -n12) } else { (on_2, n12) };
            out.push(ContactTruth {
                arm,
                obstacle,
                point_w: Vector3::new(c.pos[0], c.pos[1], c.pos[2]),
                normal_w,
                normal_force: f[0],
                force_on_arm,
                penetration: -c.dist,
            });
        }
        out
    }
}

impl Robot for MujocoRobot {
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
            let f = self.data.qfrc_applied_mut();
            for i in 0..DOF {
                f[self.ids.dofs[i]] = tau[i];
            }
            self.data.step();
        }
        self.ticks += 1;
        // On a bad acceleration MuJoCo resets the state to the model's reference
        // configuration and carries on: that is a divergence, not a motion.
        let bad = self.data.warning()[MjtWarning::mjWARN_BADQACC as usize].number;
        if bad > self.bad_qacc {
            self.bad_qacc = bad;
            return Err(RobotError::Failure {
                time: self.ticks as f64 * self.period,
                message: "the physics diverged: MuJoCo found a bad acceleration and reset the \
                          state"
                    .into(),
            });
        }
        let (q, qd) = self.true_joints();
        if let Some(i) = (0..DOF).find(|&i| !q[i].is_finite() || !qd[i].is_finite()) {
            return Err(RobotError::Failure {
                time: self.ticks as f64 * self.period,
                message: format!("the physics diverged: joint {} state is not finite", i + 1),
            });
        }
        self.record_stops();
        self.sensed = self.encoders.read(self.ticks, &q, &qd);
        Ok(self.sensed)
    }
}

/// Ids and addresses in a compiled model.
#[derive(Clone)]
struct Ids {
    /// Body ids of links 1..7.
    links: [usize; DOF],
    /// qpos and qvel addresses of joints 1..7.
    qpos: [usize; DOF],
    dofs: [usize; DOF],
    /// Each geom id's owner.
    owners: Vec<Option<GeomOwner>>,
    /// The released part's body id and its free joint's qpos and qvel addresses (after the
    /// release).
    released: Option<(usize, usize, usize)>,
}

/// Compiles `mjcf` and finds the ids the robot needs (with `released`, the free body too).
fn compile(mjcf: &Mjcf, released: bool) -> Result<(MjModel, Ids), MujocoError> {
    let model =
        MjModel::from_xml_string(&mjcf.xml).map_err(|e| MujocoError::Compile(e.to_string()))?;
    let id = |kind: MjtObjBase, label: &'static str, name: &str| {
        model.name_to_id(kind, name).ok_or(MujocoError::Missing {
            kind: label,
            name: name.to_string(),
        })
    };
    let mut links = [0; DOF];
    let mut qpos = [0; DOF];
    let mut dofs = [0; DOF];
    for i in 0..DOF {
        links[i] = id(MjtObjBase::mjOBJ_BODY, "body", &format!("link{}", i + 1))?;
        let j = id(MjtObjBase::mjOBJ_JOINT, "joint", &format!("joint{}", i + 1))?;
        qpos[i] = model.jnt_qposadr()[j] as usize;
        dofs[i] = model.jnt_dofadr()[j] as usize;
    }
    let mut owners = vec![None; model.ngeom() as usize];
    for (name, owner) in &mjcf.geoms {
        owners[id(MjtObjBase::mjOBJ_GEOM, "geom", name)?] = Some(*owner);
    }
    let released = if released {
        let body = id(MjtObjBase::mjOBJ_BODY, "body", "released")?;
        let joint = id(MjtObjBase::mjOBJ_JOINT, "joint", "released")?;
        let (qadr, vadr) = (model.jnt_qposadr()[joint], model.jnt_dofadr()[joint]);
        Some((body, qadr as usize, vadr as usize))
    } else {
        None
    };
    let ids = Ids {
        links,
        qpos,
        dofs,
        owners,
        released,
    };
    Ok((model, ids))
}

impl MujocoRobot {
    /// Lets go of the held part (see [`SimWorld::release_held`]): the world's document after
    /// the release is compiled, the arm's joint state carried over, and A placed as a free
    /// body where it is, with the velocity of link 7 at that place.
    pub fn release_held(&mut self) -> Result<(), MujocoError> {
        let refuse = |reason: &str| MujocoError::Release(reason.to_string());
        let Some(x_ea) = self.held_x_ea else {
            return Err(refuse("nothing is held: there is no part to release"));
        };
        if self.released.is_some() {
            return Err(refuse("the held part was released already"));
        }
        let body = ReleasedBody::of(&self.scene)
            .map_err(|e| refuse(&e.to_string()))?
            .ok_or_else(|| refuse("nothing is held: there is no part to release"))?;
        // Link 7's velocity now: its frame origin's (world) and its angular velocity.
        self.data.forward();
        let link7 = self.ids.links[DOF - 1];
        let v = self
            .data
            .object_velocity(MjtObjBase::mjOBJ_XBODY, link7, false);
        let (w7, v7) = (
            Vector3::new(v[0], v[1], v[2]),
            Vector3::new(v[3], v[4], v[5]),
        );
        let truth = self.truth();
        let x_wa = truth.x_we * x_ea;
        let (q, qd) = self.true_joints();
        let mjcf = released_mjcf(&self.scene, &x_wa, &body)?;
        let (model, ids) = compile(&mjcf, true)?;
        let spare = self.plant.as_ref().map(|_| Box::new(model.clone()));
        let mut data = MjData::new(Box::new(model));
        for i in 0..DOF {
            data.qpos_mut()[ids.qpos[i]] = q[i];
            data.qvel_mut()[ids.dofs[i]] = qd[i];
        }
        let (_, adr, dof) = ids.released.expect("compiled with the released body");
        let p = x_wa.translation.vector;
        let r = x_wa.rotation.quaternion();
        data.qpos_mut()[adr..adr + 7].copy_from_slice(&[p.x, p.y, p.z, r.w, r.i, r.j, r.k]);
        // A free joint's velocity: its frame origin's, in the world, then the angular
        // velocity in the body's own axes.
        let v_a = v7 + w7.cross(&(p - truth.x_we.translation.vector));
        let w_a = x_wa.rotation.inverse() * w7;
        data.qvel_mut()[dof..dof + 6].copy_from_slice(&[v_a.x, v_a.y, v_a.z, w_a.x, w_a.y, w_a.z]);
        data.forward();
        self.data = data;
        self.spare = spare;
        self.ids = ids;
        self.released = Some(body);
        self.bad_qacc = 0;
        Ok(())
    }

    /// The released part's linear velocity at its centre of mass and its angular velocity,
    /// in the world (see [`SimWorld::released_velocity`]).
    #[must_use]
    pub fn released_velocity(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let ((_, adr, dof), b) = (self.ids.released?, self.released.as_ref()?);
        // From the state itself (the bodies' velocities lag it by a physics step).
        let (qp, qv) = (self.data.qpos(), self.data.qvel());
        let r = UnitQuaternion::from_quaternion(Quaternion::new(
            qp[adr + 3],
            qp[adr + 4],
            qp[adr + 5],
            qp[adr + 6],
        ));
        let v0 = Vector3::new(qv[dof], qv[dof + 1], qv[dof + 2]);
        let w = r * Vector3::new(qv[dof + 3], qv[dof + 4], qv[dof + 5]);
        Some((v0 + w.cross(&(r * b.com_a)), w))
    }
}

impl MujocoRobot {
    /// An independent copy of the world as it stands (MuJoCo's `mj_copyData`, which copies
    /// the whole state with the solver's warm start, and a copy of the model): stepped with
    /// the same torques, the copy goes on bit for bit as the original would.
    #[must_use]
    pub fn fork(&self) -> MujocoRobot {
        MujocoRobot {
            data: self.data.clone(),
            spare: self.spare.clone(),
            ids: self.ids.clone(),
            scene: self.scene.clone(),
            held_x_ea: self.held_x_ea,
            released: self.released,
            bad_qacc: self.bad_qacc,
            parts: self.parts.clone(),
            period: self.period,
            substeps: self.substeps,
            ticks: self.ticks,
            encoders: self.encoders.clone(),
            sensed: self.sensed,
            plant: self.plant.clone(),
            stops: self.stops.clone(),
        }
    }
}

impl SimWorld for MujocoRobot {
    fn engine(&self) -> &'static str {
        "mujoco"
    }
    fn truth(&self) -> SimTruth {
        MujocoRobot::truth(self)
    }
    fn plant(&self) -> Option<&PlantDraw> {
        MujocoRobot::plant(self)
    }
    fn joint_stop_hits(&self) -> &[JointStopHit] {
        MujocoRobot::joint_stop_hits(self)
    }
    fn release_held(&mut self) -> Result<(), WorldError> {
        MujocoRobot::release_held(self).map_err(Into::into)
    }
    fn released_velocity(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        MujocoRobot::released_velocity(self)
    }
    fn fork(&self) -> Box<dyn SimWorld> {
        Box::new(self.fork())
    }
}
