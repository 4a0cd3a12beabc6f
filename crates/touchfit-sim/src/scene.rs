//! Scene descriptions: data only, serde-friendly, so that a task-file loader can build them.
//!
//! A [`Scene`] says everything the simulator needs and nothing it computes: the arm model,
//! the held part A (shape and its pose `x_ea` on the tool plate), the fixed parts B with
//! their *true* poses `x_wb`, the table, friction, the encoder model and the physics settings.
//! [`crate::SimRobot::new`] turns it into a running simulation.
//!
//! Shape frames: every shape is described in its own part frame. A cylinder's axis is the
//! part frame's z axis, centred on the origin (rapier's cylinders run along y; the builder
//! turns them).

use crate::groove::{cradle_groove, GrooveSurface};
use crate::plant::PlantDraw;
use serde::{Deserialize, Serialize};
use touchfit::{
    geometry::ConvexMesh,
    math::{Joints, Pose},
    model::ArmModel,
};

/// A part's geometry in its own frame. Every piece must be convex; concave parts are
/// compounds of convex pieces (see [`PartShape::from_pieces`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum PartShape {
    /// A box centred on the origin with these half-extents along x, y, z (m).
    Cuboid {
        /// Half-extents (m).
        half_extents: [f64; 3],
    },
    /// A cylinder with its axis along z, centred on the origin.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half of the length along z (m).
        half_height: f64,
    },
    /// A sphere centred on the origin.
    Ball {
        /// Radius (m).
        radius: f64,
    },
    /// The convex hull of a point set (m, part frame).
    ConvexHull {
        /// At least 4 points, not all coplanar.
        points: Vec<[f64; 3]>,
    },
    /// A union of convex pieces, each placed in the part frame. Pieces may overlap; they
    /// may not themselves be compounds.
    Compound {
        /// (pose of the piece in the part frame, piece).
        pieces: Vec<(Pose, PartShape)>,
    },
    /// A compound with a concave cylindrical groove: every shape meets the pieces, except a
    /// cylinder, which meets the groove's exact surface in place of the pieces that
    /// approximate it ([`GrooveSurface`], crate::groove's notes). Elsewhere (MuJoCo, the
    /// replay) it is its pieces.
    Groove {
        /// (pose of the piece in the part frame, piece), as a compound's.
        pieces: Vec<(Pose, PartShape)>,
        /// The groove's surface, in the part frame.
        groove: GrooveSurface,
        /// What a cylinder meets in place of the pieces the surface replaces, besides the
        /// surface: convex pieces (in the part frame) that fill the part around the groove
        /// and keep the surface's band clear.
        around: Vec<(Pose, PartShape)>,
        /// What a cylinder across the groove meets (no surface stands in): the part as
        /// `pieces`, with fewer pieces to the side faces.
        across: Vec<(Pose, PartShape)>,
    },
}

impl PartShape {
    /// The convex hull of one mesh's vertices (in the mesh's frame).
    #[must_use]
    pub fn hull_of(mesh: &ConvexMesh) -> PartShape {
        PartShape::ConvexHull {
            points: mesh.vertices().iter().map(|v| [v.x, v.y, v.z]).collect(),
        }
    }

    /// A compound of the convex hulls of `pieces`, all in the part frame: how a part built
    /// by [`touchfit::geometry`] (the cradle of [`touchfit::geometry::cradle_pieces`], a task
    /// file's boxes and prisms) enters the simulator, so that it simulates the very pieces the
    /// planner and the estimators use.
    #[must_use]
    pub fn from_pieces(pieces: &[ConvexMesh]) -> PartShape {
        PartShape::Compound {
            pieces: pieces
                .iter()
                .map(|m| (Pose::identity(), PartShape::hull_of(m)))
                .collect(),
        }
    }

    /// The cradle of [`touchfit::geometry::cradle_pieces`] with its groove's exact surface
    /// (crate::groove's notes): every shape but a cylinder meets the pieces; a cylinder
    /// meets the surface, each side's last slab (the lip and the top face), the back wall,
    /// and pieces around the groove that keep [`GROOVE_BAND`](crate::GROOVE_BAND) clear of it (the variant's
    /// `around`).
    /// A cradle whose walls are too thin for the band (under 4 times its width beside or
    /// under the groove) is its pieces only.
    ///
    /// # Errors
    /// The cradle's dimensions are not valid (see [`touchfit::geometry::cradle_pieces`]).
    pub fn cradle(
        spec: &touchfit::geometry::CradleSpec,
        name: &str,
    ) -> Result<PartShape, touchfit::geometry::GeometryError> {
        let real = touchfit::geometry::cradle_pieces(spec, name)?;
        let shape = PartShape::from_pieces(&real);
        let PartShape::Compound { pieces } = &shape else {
            unreachable!("from_pieces builds a compound")
        };
        let Some((groove, around, across)) = cradle_groove(spec, &real) else {
            return Ok(shape);
        };
        Ok(PartShape::Groove {
            pieces: pieces.clone(),
            groove,
            around,
            across,
        })
    }
}

/// The part held by the arm, rigidly fixed to the tool plate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeldPart {
    /// A name for reports.
    pub name: String,
    /// Geometry in the part frame A.
    pub shape: PartShape,
    /// Pose of A in the tool-plate frame E (`x_ea`).
    pub x_ea: Pose,
    /// Mass of the part (kg), at the origin of A. 0 (the default) keeps the model's gravity
    /// compensation exact; a non-zero mass is a load the model does not know about.
    #[serde(default)]
    pub mass: f64,
}

/// A clamped part on the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FixedPart {
    /// A name for reports.
    pub name: String,
    /// Geometry in the part frame B.
    pub shape: PartShape,
    /// The *true* pose of B in the world (`x_wb`); the estimators never see it.
    pub x_wb: Pose,
}

/// The table: a slab whose top face is the plane z = -`height_below_shoulder`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// Distance from the shoulder (world origin) down to the table top (m).
    pub height_below_shoulder: f64,
    /// Half-size of the table top along x and y, centred under the shoulder (m).
    pub half_size: f64,
}

impl Default for Table {
    /// The WAM's shoulder sits about 0.35 m above its mounting surface; the table top is
    /// taken 0.35 m below the shoulder, 2 m x 2 m.
    fn default() -> Self {
        Table {
            height_below_shoulder: 0.35,
            half_size: 1.0,
        }
    }
}

/// Encoder model: what the joint sensors report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorModel {
    /// Encoder resolution (rad); readings are rounded to multiples of it. 0 = exact.
    pub quantum: f64,
    /// Standard deviation of Gaussian noise added to each position reading (rad).
    pub position_noise: f64,
    /// Standard deviation of Gaussian noise added to each velocity reading (rad/s).
    pub velocity_noise: f64,
    /// Seed of the noise generator; a run is reproducible bit for bit from it.
    pub seed: u64,
}

impl Default for SensorModel {
    /// The WAM's joint encoders resolve about 4096 counts per motor revolution through
    /// gear ratios near 40:1, about 4e-5 rad at the joint; no extra noise.
    fn default() -> Self {
        SensorModel {
            quantum: 4.0e-5,
            position_noise: 0.0,
            velocity_noise: 0.0,
            seed: 0,
        }
    }
}

/// Physics settings. Defaults follow the measured facts in the project notes (rapier.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PhysicsSettings {
    /// Physics steps per control period (>= 1). Default 1 (2 ms steps): the checks hold at
    /// that step; more substeps cost proportionally.
    pub substeps: usize,
    /// rapier's solver iterations per physics step (>= 1). Default 1: every check of the
    /// crate (tracking, force estimate, slide contact error, cradle seat) came out the same
    /// with 4, and each iteration recomputes the multibody's mass matrix, the dominant cost.
    pub solver_iterations: usize,
    /// Natural frequency of the contact constraint against fixed parts (Hz); higher means
    /// less penetration (about 0.03 mm at 60 Hz and 20 N, 0.007 mm at 120 Hz).
    pub contact_natural_frequency: f64,
    /// Gravity along -z (m/s^2).
    pub gravity: f64,
    /// rapier's contact prediction distance (m): every pair of shapes closer than this gets
    /// contact constraints, touching or not. Default 0.25 mm. A groove 1 mm wider than the
    /// cylinder in it has every one of its 36 slabs within 1 mm of the cylinder, and each
    /// slab within the prediction distance is a constraint of its own (a 7x7 solve against the
    /// arm per direction while A is held): at 2 mm the cradle's slide-in and seat test ran
    /// with some 160 contact points, at 2 cm (rapier's own default) the groove was 3.4x
    /// slower again (docs/sim.md, "Speed"). What the distance is for, catching a contact
    /// before a step would carry a body through it, is `soft_ccd_prediction`'s job: the
    /// distance grows with each body's speed.
    #[serde(default = "default_prediction_distance")]
    pub prediction_distance: f64,
    /// The moving bodies' soft-CCD reach (m; rapier's `soft_ccd_prediction`): a pair's
    /// prediction distance is the larger of `prediction_distance` and the distance the
    /// relative linear velocity of its bodies' centres of mass covers in one step, each
    /// body's velocity capped at this reach per step. Default 2 cm: a part released 2 cm
    /// above a face falls 1.3 mm in its last step (sqrt(2 g h) dt), A at the tasks' tool
    /// speed limit (0.03 m/s) 0.06 mm. 0 turns soft CCD off.
    #[serde(default = "default_soft_ccd_prediction")]
    pub soft_ccd_prediction: f64,
    /// Who steps the arm while none of its shapes (links and held part) is near an
    /// obstacle: rapier's multibody (default) or the arm's own chain dynamics. Near means
    /// within `prediction_distance` plus [`FREE_SPACE_MARGIN`] plus twice what the shape's
    /// fastest point covers in a step (parry's exact distance between the shapes), or
    /// holding a contact point of rapier's. Contact is always rapier's.
    #[serde(default)]
    pub free_space: FreeSpaceDynamics,
}

/// Who steps the arm in free space ([`PhysicsSettings::free_space`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FreeSpaceDynamics {
    /// rapier's multibody on every step (the default: every reference figure is its).
    #[default]
    Rapier,
    /// touchfit-sim's own dynamics of the seven-link chain: the multibody's bodies, joint
    /// damping, armature and dry friction, integrated as rapier integrates them, in a
    /// fraction of its time (docs/sim.md, "Free space by the arm's own chain dynamics"; the
    /// lab's engine `rapier-chain`). Not the default: a run goes its own way from the
    /// first free-space tick, and every reference figure is rapier's (docs/sim.md, "Why it
    /// is not the default").
    Chain,
}

/// The clearance (m) beyond the contact prediction and a shape's doubled travel in a step
/// that every arm shape keeps from every obstacle while the chain steps the arm. rapier
/// applies a contact impulse only to a pair within its prediction distance or that closes
/// its gap within the step (soft CCD), so while the gap is larger the chain's
/// step is the contact-free step rapier would take; when rapier takes over, its first step
/// finds the pair still apart and with the bodies' true velocities.
pub const FREE_SPACE_MARGIN: f64 = 0.001;

fn default_prediction_distance() -> f64 {
    0.00025
}

fn default_soft_ccd_prediction() -> f64 {
    0.02
}

impl Default for PhysicsSettings {
    fn default() -> Self {
        PhysicsSettings {
            substeps: 1,
            solver_iterations: 1,
            contact_natural_frequency: 120.0,
            gravity: 9.81,
            prediction_distance: default_prediction_distance(),
            soft_ccd_prediction: default_soft_ccd_prediction(),
            free_space: FreeSpaceDynamics::Rapier,
        }
    }
}

/// Collision shapes of the links. Link i's shape runs from the origin of DH frame i-1 to
/// the origin of frame i: a capsule of `radius[i-1]` (a ball where the two origins
/// coincide), except link 7, a cylinder ending flush with the tool plate so that nothing
/// of the arm protrudes past the plate towards the held part.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinkShapes {
    /// Radius per link (m); 0 leaves that link without a collider.
    pub radius: [f64; 7],
}

impl Default for LinkShapes {
    /// The WAM's outline the planner keeps clear of the table,
    /// [`touchfit::kinematics::LinkOutline::wam`]: no collider for the shoulder pieces
    /// (links 1, 2), upper arm and elbow 5 cm, forearm 4.5 cm, wrist 4 cm, tool plate 4.5 cm.
    fn default() -> Self {
        LinkShapes::from(&touchfit::kinematics::LinkOutline::wam())
    }
}

impl From<&touchfit::kinematics::LinkOutline> for LinkShapes {
    fn from(o: &touchfit::kinematics::LinkOutline) -> Self {
        LinkShapes { radius: o.radius }
    }
}

/// Reflected motor (rotor) inertia of the WAM's joints, kg m^2: rotor inertia times the
/// square of the cable-drive ratio. The model file has no such figures; these are estimates
/// (shoulder and elbow motors about 1e-5 kg m^2 through ratios of 18-42, wrist motors about
/// 4e-6 through 9.5-15). They matter: without them the wrist's link inertias alone
/// (down to 7.6e-5 kg m^2 for link 7) make libbarrett's derivative gains unstable at
/// 500 Hz (kd dt / I = 1.3 for joint 7), which the real arm is not.
#[must_use]
pub fn default_armature() -> Joints {
    Joints::from([0.02, 0.01, 0.01, 0.005, 5e-4, 5e-4, 5e-4])
}

/// Everything needed to build a simulation. Data only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// The arm model. Not serialised: a loader sets it from its model file (default: the WAM).
    #[serde(skip, default = "ArmModel::wam")]
    pub arm: ArmModel,
    /// Initial joint configuration (rad).
    pub q0: Joints,
    /// Link collision shapes.
    #[serde(default)]
    pub links: LinkShapes,
    /// The part held by the arm, if any.
    pub held: Option<HeldPart>,
    /// Fixed parts on the table, with their true poses.
    #[serde(default)]
    pub parts: Vec<FixedPart>,
    /// The table, if any.
    pub table: Option<Table>,
    /// Coulomb friction coefficient between every pair of surfaces.
    pub friction: f64,
    /// Reflected motor inertia per joint (kg m^2), added to the diagonal of the joint-space
    /// mass matrix (see [`default_armature`]).
    #[serde(default = "default_armature")]
    pub armature: Joints,
    /// Encoder model.
    #[serde(default)]
    pub sensor: SensorModel,
    /// Physics settings.
    #[serde(default)]
    pub physics: PhysicsSettings,
    /// How the simulated plant differs from `arm` (see [`crate::plant`]); `None` (the
    /// default) is the ideal plant: the simulator is the controller's model.
    #[serde(default)]
    pub plant: Option<PlantDraw>,
    /// Faults the simulated world injects during the run (none by default): the executor
    /// must detect them from its sensed data alone.
    #[serde(default)]
    pub faults: Vec<SceneFault>,
}

/// A fault of the simulated world, in the world frame. (An unexpected obstacle is not a
/// fault of its own here: it is one more [`FixedPart`].)
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum SceneFault {
    /// From `time` (s) on, the reading of `joint` (1..=7) is off by `offset_rad`: counts
    /// lost or gained by an encoder, a jump no motion explains.
    EncoderJump {
        /// When the jump happens (s of simulated time).
        time: f64,
        /// The joint, 1..=7.
        joint: usize,
        /// The jump (rad).
        offset_rad: f64,
    },
    /// At `time` (s), fixed part `part` (an index into [`Scene::parts`]) is moved by
    /// `displacement_w` (m, world frame): a part knocked or a clamp that gave way.
    PartMoves {
        /// When it moves (s of simulated time).
        time: f64,
        /// Index into [`Scene::parts`].
        part: usize,
        /// The displacement (m, world frame).
        displacement_w: [f64; 3],
    },
}

impl Scene {
    /// The world a simulator builds for this scene: under a plant draw, the physical arm (its
    /// DH and inertial errors, [`PlantDraw::physical_arm`]), the true grasp and held mass; the
    /// plant stays on it for the friction, stops, sensing and held centre of mass. Without a
    /// draw (the ideal plant), the scene as it stands.
    #[must_use]
    pub fn physical(&self) -> Scene {
        let mut s = self.clone();
        if let Some(d) = &self.plant {
            s.arm = d.physical_arm(&self.arm);
            if let Some(h) = s.held.as_mut() {
                h.x_ea = d.physical_x_ea(&h.x_ea);
                h.mass *= d.held_mass_scale;
            }
        }
        s
    }

    /// The WAM at `q0` in free space over the default table, friction 0.3, default sensor
    /// and physics settings, nothing held.
    #[must_use]
    pub fn wam_free(q0: Joints) -> Scene {
        Scene {
            arm: ArmModel::wam(),
            q0,
            links: LinkShapes::default(),
            held: None,
            parts: Vec::new(),
            table: Some(Table::default()),
            friction: 0.3,
            armature: default_armature(),
            sensor: SensorModel::default(),
            physics: PhysicsSettings::default(),
            plant: None,
            faults: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scene_round_trips_through_json() {
        let mut s = Scene::wam_free(Joints::from([0.1, 0.2, 0.3, 1.4, 0.5, 0.6, 0.7]));
        s.parts.push(FixedPart {
            name: "cradle".into(),
            shape: PartShape::from_pieces(
                &touchfit::geometry::cradle_pieces(
                    &touchfit::geometry::CradleSpec {
                        width: 0.1,
                        height: 0.06,
                        length: 0.2,
                        slot_radius: 0.021,
                        back_wall: 0.01,
                        slabs: 4,
                    },
                    "cradle",
                )
                .unwrap(),
            ),
            x_wb: Pose::translation(0.4, 0.0, -0.25),
        });
        s.held = Some(HeldPart {
            name: "peg".into(),
            shape: PartShape::ConvexHull {
                points: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            },
            x_ea: Pose::translation(0.0, 0.0, 0.05),
            mass: 0.1,
        });
        let text = serde_json::to_string(&s).unwrap();
        let back: Scene = serde_json::from_str(&text).unwrap();
        // serde_json's float parsing may be off by an ulp; compare the values numerically.
        let (a, b) = (
            serde_json::to_value(&s).unwrap(),
            serde_json::to_value(&back).unwrap(),
        );
        assert!(close(&a, &b), "{a}\n{b}");
        assert_eq!(back.held.as_ref().unwrap().name, "peg");
    }

    fn close(a: &serde_json::Value, b: &serde_json::Value) -> bool {
        use serde_json::Value as V;
        match (a, b) {
            (V::Number(x), V::Number(y)) => {
                let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
                (x - y).abs() <= 1e-15 * (1.0 + x.abs())
            }
            (V::Array(x), V::Array(y)) => {
                x.len() == y.len() && x.iter().zip(y).all(|(u, v)| close(u, v))
            }
            (V::Object(x), V::Object(y)) => {
                x.len() == y.len() && x.iter().all(|(k, u)| y.get(k).is_some_and(|v| close(u, v)))
            }
            _ => a == b,
        }
    }
}
