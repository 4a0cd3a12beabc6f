//! The task file (TOML): the arm, the two parts with their named features, the nominal pose
//! of the static part, the simulator's truth, and the sequence of steps.
//!
//! The format is documented in `docs/task-format.md`; `tasks/cradle.toml` is the complete
//! example (the experiment of dissertation 4.5 and Chapter 5). Everything is validated when
//! the file is loaded, before any motion: a malformed field, an unknown feature name or a step
//! that lacks what its kind needs is an error that names the place (`steps[3].feature_b`).

use crate::geometry::{CircleEdge, ConvexMesh, Plane, Segment};
use crate::math::{pose_from_row_major, pose_from_translation_axis_angle, Joints, Pose, DOF};
use crate::model::{ArmModel, ModelError};
use nalgebra::{Point3, Vector3};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Problems with a task file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TaskError {
    /// The file could not be read.
    #[error("cannot read task file {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// TOML syntax, a wrong type, a missing or unknown field.
    #[error("task {origin}: {message}")]
    Parse {
        /// File name.
        origin: String,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A value that parsed but makes no sense.
    #[error("task {origin}: `{field}`: {message}")]
    Invalid {
        /// File name.
        origin: String,
        /// Where, e.g. `steps[2].feature_b`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The arm model named by the task could not be loaded.
    #[error("task {origin}: arm model: {source}")]
    Model {
        /// File name.
        origin: String,
        /// The model error.
        source: ModelError,
    },
}

/// A pose as written in a task file: `{ translation = [x, y, z], rotation = [rx, ry, rz] }`
/// (rotation as an axis-angle vector in radians) or `{ matrix = [16 numbers, row-major] }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// Translation (m).
    #[serde(default)]
    pub translation: Option<[f64; 3]>,
    /// Axis-angle rotation vector (rad).
    #[serde(default)]
    pub rotation: Option<[f64; 3]>,
    /// A full 4x4 homogeneous matrix, row-major.
    #[serde(default)]
    pub matrix: Option<Vec<f64>>,
}

impl PoseSpec {
    fn to_pose(
        &self,
        field: &str,
        bad: &dyn Fn(String, String) -> TaskError,
    ) -> Result<Pose, TaskError> {
        match (&self.matrix, &self.translation, &self.rotation) {
            (Some(m), None, None) => pose_from_row_major(m, 1e-3)
                .map_err(|e| bad(format!("{field}.matrix"), e.to_string())),
            (None, t, r) => {
                let t = t.unwrap_or([0.0; 3]);
                let r = r.unwrap_or([0.0; 3]);
                if t.iter().chain(r.iter()).any(|v| !v.is_finite()) {
                    return Err(bad(field.to_string(), "not a finite number".into()));
                }
                Ok(pose_from_translation_axis_angle(
                    &Vector3::from(t),
                    &Vector3::from(r),
                ))
            }
            _ => Err(bad(
                field.to_string(),
                "give either `matrix` or `translation`/`rotation`, not both".into(),
            )),
        }
    }
}

/// A named feature of a part, in the part's own frame (as written in the file).
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum FeatureSpec {
    /// A face's plane: a point on it and its outward normal.
    Plane {
        /// A point on the plane (m).
        point: [f64; 3],
        /// Outward normal (normalised on load).
        normal: [f64; 3],
    },
    /// A circular edge: centre, disk normal, radius.
    Circle {
        /// Centre (m).
        centre: [f64; 3],
        /// Disk normal.
        normal: [f64; 3],
        /// Radius (m).
        radius: f64,
    },
    /// A straight edge or an axis, from `a` to `b`.
    Segment {
        /// First end (m).
        a: [f64; 3],
        /// Second end (m).
        b: [f64; 3],
    },
    /// A vertex (a single contact point).
    Point {
        /// The point (m).
        point: [f64; 3],
    },
}

/// A feature after validation, in its part's frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Feature {
    /// A plane (face).
    Plane(Plane),
    /// A circle edge.
    Circle(CircleEdge),
    /// A segment (edge or axis).
    Segment(Segment),
    /// A vertex.
    Point(Point3<f64>),
}

impl Feature {
    /// The feature expressed in another frame: `x` maps the part frame into it.
    #[must_use]
    pub fn transformed(&self, x: &Pose) -> Feature {
        match self {
            Feature::Plane(p) => Feature::Plane(p.transformed(x)),
            Feature::Circle(c) => Feature::Circle(c.transformed(x)),
            Feature::Segment(s) => Feature::Segment(s.transformed(x)),
            Feature::Point(p) => Feature::Point(x * p),
        }
    }

    /// Kind name as written in files.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Feature::Plane(_) => "plane",
            Feature::Circle(_) => "circle",
            Feature::Segment(_) => "segment",
            Feature::Point(_) => "point",
        }
    }
}

/// The shape of a part, in its own frame.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ShapeSpec {
    /// A solid cylinder along the part's +z axis from z = 0 to z = `length`.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
    /// A box centred at `centre` with the given half extents.
    Cuboid {
        /// Half extents (m).
        half_extents: [f64; 3],
        /// Centre (m), default the origin.
        #[serde(default)]
        centre: [f64; 3],
    },
    /// A convex mesh from an OBJ or STL file (path relative to the task file).
    Mesh {
        /// The file.
        file: PathBuf,
    },
    /// A compound of convex meshes (a non-convex part as convex pieces).
    Compound {
        /// The files (relative to the task file).
        files: Vec<PathBuf>,
    },
    /// The cradle of dissertation 4.5: a block on the table with a blind half-cylinder
    /// groove along +z in its top, closed by a back wall at the +z end. Frame: origin at the
    /// centre of the top face, y up (the table normal), z along the groove towards the
    /// back wall, x across; the block reaches down to y = -height, where it stands. Built as convex pieces (tangent slabs around the groove).
    Cradle(CradleSpec),
}

/// Dimensions of the cradle (see [`ShapeSpec::Cradle`]).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CradleSpec {
    /// Extent across, along x (m).
    pub width: f64,
    /// Height above the table, along y (m).
    pub height: f64,
    /// Extent along the groove, z (m).
    pub length: f64,
    /// Groove radius (m): the held cylinder's radius plus the clearance.
    pub slot_radius: f64,
    /// Thickness of the back wall that closes the groove at +z (m).
    pub back_wall: f64,
    /// Number of tangent slabs per side of the groove.
    #[serde(default = "default_slabs")]
    pub slabs: usize,
}

fn default_slabs() -> usize {
    18
}

/// The arm section.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ArmSpecFile {
    model: String,
    start_joints: [f64; DOF],
    torque_limits: Option<[f64; DOF]>,
}

/// Speeds and the path discretisation.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionSpec {
    /// Cartesian speed limit of the tool plate (m/s).
    pub max_linear_speed: f64,
    /// Angular speed limit of the tool plate (rad/s).
    pub max_angular_speed: f64,
    /// Joint speed limit (rad/s).
    pub max_joint_speed: f64,
    /// Largest translation between two Cartesian knots (m).
    pub knot_spacing: f64,
    /// Largest rotation between two Cartesian knots (rad).
    pub knot_angle: f64,
    /// Eq. 32 threshold on the tool-plate position error that ends a guarded move (m).
    pub position_error_max_m: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct PartSpecFile {
    name: String,
    shape: ShapeSpec,
    #[serde(default)]
    mass: Option<f64>,
    #[serde(default)]
    x_ea: Option<PoseSpec>,
    #[serde(default)]
    x_wb_nominal: Option<PoseSpec>,
    #[serde(default)]
    features: BTreeMap<String, FeatureSpec>,
}

/// The surface the static part stands on.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableSpec {
    /// World z of the table surface (m).
    pub height: f64,
}

/// What only the simulator and the scoring may read: the true pose, friction, sensor noise.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct TruthSpecFile {
    x_wb: PoseSpec,
    #[serde(default = "default_friction")]
    friction: f64,
    #[serde(default)]
    encoder_noise_rad: f64,
    #[serde(default)]
    encoder_resolution_rad: f64,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    scenarios: Vec<ScenarioSpecFile>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioSpecFile {
    name: String,
    x_wb: PoseSpec,
    #[serde(default)]
    source: String,
    #[serde(default)]
    reported: Option<ReportedSpecFile>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
struct ReportedSpecFile {
    nominal: bool,
    estimation: bool,
}

fn default_friction() -> f64 {
    0.3
}

/// The simulator's truth.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    /// The true pose of the static part.
    pub x_wb: Pose,
    /// Coulomb friction coefficient between the parts.
    pub friction: f64,
    /// Standard deviation of the encoder noise (rad).
    pub encoder_noise_rad: f64,
    /// Encoder quantum (rad); 0 for none.
    pub encoder_resolution_rad: f64,
    /// Seed of the simulator's random draws.
    pub seed: u64,
    /// Named alternative true poses of B (`touchfit demo` runs each with and without
    /// estimation); empty when the task defines none.
    pub scenarios: Vec<Scenario>,
}

/// A named true pose of B for the simulator, with what a reference reported for it.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name, unique in the task.
    pub name: String,
    /// The true pose of B.
    pub x_wb: Pose,
    /// Where it comes from (free text, e.g. "Eq. 71").
    pub source: String,
    /// Seated without and with estimation, as the source reported it.
    pub reported: Option<Reported>,
}

/// Outcomes a reference reported for a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reported {
    /// Seated on the nominal pose, without estimation.
    pub nominal: bool,
    /// Seated with estimation.
    pub estimation: bool,
}

/// The kinds of step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepKind {
    /// Free-space move to a pose of A in B's frame.
    Approach,
    /// Move along a direction until contact, nominally overshooting (Fig. 21); ends on the
    /// Eq. 32 error threshold.
    Guarded,
    /// Compliant (exploratory) slide along a feature, nominally penetrating it (Fig. 22).
    Slide,
    /// Reorientation of A to a pose in B's frame.
    Rotate,
    /// Move away from B (clearance) to a pose in B's frame.
    Lift,
    /// Move to a pose above a feature, ready to be put down.
    Place,
    /// Move into contact with a feature (put down, insert), nominally overshooting.
    Insert,
    /// Slide along a direction until a feature stops A, nominally penetrating it (Fig. 25).
    SlideToStop,
}

impl StepKind {
    /// Whether the step moves towards a contact it must reach (an overshoot along a feature
    /// normal, ended by the Eq. 32 threshold).
    #[must_use]
    pub fn seeks_contact(self) -> bool {
        matches!(
            self,
            StepKind::Guarded | StepKind::Insert | StepKind::SlideToStop
        )
    }
}

/// Which estimator an exploratory step runs on its data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EstimatorKind {
    /// One translational DOF along the contacted plane's normal from the contact at the end
    /// of the move (Eq. 66).
    ContactTranslation,
    /// Point-to-plane fit of the contact points with the table normal as an orthogonality
    /// constraint (Eq. 64), then a rotation about the table normal with the
    /// contact-preserving translation (Eq. 67).
    PlaneYaw,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct EstimateSpecFile {
    estimator: EstimatorKind,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct StepSpecFile {
    name: String,
    kind: StepKind,
    #[serde(default)]
    target: Option<PoseSpec>,
    #[serde(default)]
    direction: Option<[f64; 3]>,
    #[serde(default)]
    length: Option<f64>,
    #[serde(default)]
    feature_a: Option<String>,
    #[serde(default)]
    feature_b: Option<String>,
    #[serde(default)]
    overshoot: Option<f64>,
    #[serde(default)]
    penetration: Option<f64>,
    #[serde(default)]
    orientation_hold: Option<bool>,
    #[serde(default)]
    speed_scale: Option<f64>,
    #[serde(default)]
    stop_error: Option<f64>,
    #[serde(default)]
    stop_force: Option<f64>,
    #[serde(default)]
    estimate: Option<EstimateSpecFile>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskFile {
    name: String,
    #[serde(default)]
    description: String,
    arm: ArmSpecFile,
    motion: MotionSpec,
    table: TableSpec,
    held: PartSpecFile,
    #[serde(rename = "static")]
    fixed: PartSpecFile,
    truth: Option<TruthSpecFile>,
    goal: Option<GoalSpecFile>,
    steps: Vec<StepSpecFile>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct GoalSpecFile {
    x_ba: PoseSpec,
    position_tolerance: f64,
    axis_tolerance_deg: f64,
}

/// When the assembly counts as done: A's pose in B's frame, compared by the position of A's
/// origin and the direction of A's z axis (rotation about A's own z is free: the cradle's
/// cylinder is symmetric about it). Scoring compares the true poses with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    /// A's pose in B's frame when assembled.
    pub x_ba: Pose,
    /// Largest distance of A's origin from the goal (m).
    pub position_tolerance: f64,
    /// Largest angle between A's z axis and the goal's (rad).
    pub axis_tolerance: f64,
}

/// A part after validation.
#[derive(Debug, Clone)]
pub struct Part {
    /// Name.
    pub name: String,
    /// Shape, as written (mesh paths resolved against the task file's folder).
    pub shape: ShapeSpec,
    /// The shape as convex pieces in the part frame (one piece for convex shapes).
    pub pieces: Vec<ConvexMesh>,
    /// Mass (kg) for the held part (0 when not given).
    pub mass: f64,
    /// Named features in the part frame.
    pub features: BTreeMap<String, Feature>,
}

/// One step after validation.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Name, unique in the task.
    pub name: String,
    /// Kind.
    pub kind: StepKind,
    /// Pose of A in B's frame at the end of the step (`x_ba`), for target moves.
    pub target: Option<Pose>,
    /// Direction of the move in B's frame (unit), for guarded, slide and slide-to-stop.
    pub direction: Option<Vector3<f64>>,
    /// Length of a slide (m).
    pub length: Option<f64>,
    /// Feature of A in contact (name).
    pub feature_a: Option<String>,
    /// Feature of B in contact (name).
    pub feature_b: Option<String>,
    /// How far past the model's contact a contact-seeking move is planned (m).
    pub overshoot: f64,
    /// How deep into `feature_b` a slide is planned (m).
    pub penetration: f64,
    /// Recompute the wrist joints each tick to hold the orientation (3.3).
    pub orientation_hold: bool,
    /// Factor on the task's speed limits for this step (0, 1].
    pub speed_scale: f64,
    /// This step's Eq. 32 threshold (m) in place of the task's `position_error_max_m`: a
    /// contact move that must stop soon after touching (a part put down into a groove, whose
    /// rim would lever it up if the arm kept pushing) sets a smaller one.
    pub stop_error: Option<f64>,
    /// Stop when the estimated end-effector force of Eq. 22 exceeds this (N).
    pub stop_force: Option<f64>,
    /// The estimator run after the step, if it is exploratory.
    pub estimator: Option<EstimatorKind>,
}

/// A validated task.
#[derive(Debug, Clone)]
pub struct TaskSpec {
    /// Name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// The arm model.
    pub arm: ArmModel,
    /// Where the arm starts.
    pub start_joints: Joints,
    /// Torque saturation of the joint PID (N m).
    pub torque_limits: Joints,
    /// Speeds and discretisation.
    pub motion: MotionSpec,
    /// The table.
    pub table: TableSpec,
    /// Part A, held.
    pub held: Part,
    /// The grasp: A's pose in the end-effector frame.
    pub x_ea: Pose,
    /// Part B, static.
    pub fixed: Part,
    /// B's nominal pose, the planner's starting estimate (Eq. 65).
    pub x_wb_nominal: Pose,
    /// Truth for the simulator and scoring; `None` for a task meant for a real robot.
    pub truth: Option<Truth>,
    /// When the assembly counts as done (for scoring).
    pub goal: Option<Goal>,
    /// The steps, in order.
    pub steps: Vec<Step>,
}

impl TaskSpec {
    /// Reads and validates a task file; relative paths inside are resolved against its folder.
    pub fn from_file(path: impl AsRef<Path>) -> Result<TaskSpec, TaskError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| TaskError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_toml_str(&text, &path.display().to_string(), &dir)
    }

    /// Parses and validates task text; `origin` names it in errors, `dir` resolves paths.
    pub fn from_toml_str(text: &str, origin: &str, dir: &Path) -> Result<TaskSpec, TaskError> {
        let f: TaskFile = toml::from_str(text).map_err(|e| TaskError::Parse {
            origin: origin.to_string(),
            message: e.to_string().trim().replace('\n', " "),
        })?;
        let bad = |field: String, message: String| TaskError::Invalid {
            origin: origin.to_string(),
            field,
            message,
        };
        validate(f, origin, dir, &bad)
    }

    /// A feature of A by name.
    #[must_use]
    pub fn feature_a(&self, name: &str) -> Option<&Feature> {
        self.held.features.get(name)
    }

    /// A feature of B by name.
    #[must_use]
    pub fn feature_b(&self, name: &str) -> Option<&Feature> {
        self.fixed.features.get(name)
    }
}

fn positive(
    v: f64,
    field: &str,
    bad: &dyn Fn(String, String) -> TaskError,
) -> Result<f64, TaskError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(bad(
            field.to_string(),
            format!("must be a positive number, found {v}"),
        ))
    }
}

fn validate(
    f: TaskFile,
    origin: &str,
    dir: &Path,
    bad: &dyn Fn(String, String) -> TaskError,
) -> Result<TaskSpec, TaskError> {
    let arm = if f.arm.model == "wam7" {
        ArmModel::wam()
    } else {
        ArmModel::from_toml_file(dir.join(&f.arm.model)).map_err(|source| TaskError::Model {
            origin: origin.to_string(),
            source,
        })?
    };
    let start_joints = Joints::from_row_slice(&f.arm.start_joints);
    if let Some(i) = start_joints.iter().position(|v| !v.is_finite()) {
        return Err(bad(
            format!("arm.start_joints[{i}]"),
            "not a finite number".into(),
        ));
    }
    arm.check_limits(&start_joints)
        .map_err(|e| bad("arm.start_joints".into(), e.to_string()))?;
    let torque_limits = match f.arm.torque_limits {
        Some(t) => {
            if let Some(i) = t.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(bad(
                    format!("arm.torque_limits[{i}]"),
                    "must be a positive number".into(),
                ));
            }
            Joints::from_row_slice(&t)
        }
        None => arm.control.torque_limits,
    };

    let m = f.motion;
    positive(m.max_linear_speed, "motion.max_linear_speed", bad)?;
    positive(m.max_angular_speed, "motion.max_angular_speed", bad)?;
    positive(m.max_joint_speed, "motion.max_joint_speed", bad)?;
    positive(m.knot_spacing, "motion.knot_spacing", bad)?;
    positive(m.knot_angle, "motion.knot_angle", bad)?;
    positive(m.position_error_max_m, "motion.position_error_max_m", bad)?;
    if !f.table.height.is_finite() {
        return Err(bad("table.height".into(), "not a finite number".into()));
    }

    let held = part(&f.held, "held", dir, bad)?;
    let x_ea = match &f.held.x_ea {
        Some(p) => p.to_pose("held.x_ea", bad)?,
        None => {
            return Err(bad(
                "held.x_ea".into(),
                "the grasp x_ea of the held part is required".into(),
            ))
        }
    };
    if f.held.x_wb_nominal.is_some() {
        return Err(bad(
            "held.x_wb_nominal".into(),
            "only the static part has a nominal world pose".into(),
        ));
    }
    let fixed = part(&f.fixed, "static", dir, bad)?;
    if f.fixed.x_ea.is_some() {
        return Err(bad(
            "static.x_ea".into(),
            "only the held part has a grasp".into(),
        ));
    }
    let x_wb_nominal = match &f.fixed.x_wb_nominal {
        Some(p) => p.to_pose("static.x_wb_nominal", bad)?,
        None => {
            return Err(bad(
                "static.x_wb_nominal".into(),
                "the nominal pose of the static part is required".into(),
            ))
        }
    };
    let truth = match &f.truth {
        Some(t) => {
            if !(t.friction.is_finite() && t.friction >= 0.0) {
                return Err(bad(
                    "truth.friction".into(),
                    "must be a non-negative number".into(),
                ));
            }
            if !(t.encoder_noise_rad.is_finite() && t.encoder_noise_rad >= 0.0) {
                return Err(bad(
                    "truth.encoder_noise_rad".into(),
                    "must be a non-negative number".into(),
                ));
            }
            if !(t.encoder_resolution_rad.is_finite() && t.encoder_resolution_rad >= 0.0) {
                return Err(bad(
                    "truth.encoder_resolution_rad".into(),
                    "must be a non-negative number".into(),
                ));
            }
            let mut scenarios: Vec<Scenario> = Vec::with_capacity(t.scenarios.len());
            for (k, sc) in t.scenarios.iter().enumerate() {
                let at = |what: &str| format!("truth.scenarios[{k}] (`{}`).{what}", sc.name);
                if sc.name.trim().is_empty() {
                    return Err(bad(
                        format!("truth.scenarios[{k}].name"),
                        "must not be empty".into(),
                    ));
                }
                if scenarios.iter().any(|o| o.name == sc.name) {
                    return Err(bad(at("name"), "is used by an earlier scenario".into()));
                }
                scenarios.push(Scenario {
                    name: sc.name.clone(),
                    x_wb: sc.x_wb.to_pose(&at("x_wb"), bad)?,
                    source: sc.source.clone(),
                    reported: sc.reported.map(|r| Reported {
                        nominal: r.nominal,
                        estimation: r.estimation,
                    }),
                });
            }
            Some(Truth {
                x_wb: t.x_wb.to_pose("truth.x_wb", bad)?,
                friction: t.friction,
                encoder_noise_rad: t.encoder_noise_rad,
                encoder_resolution_rad: t.encoder_resolution_rad,
                seed: t.seed,
                scenarios,
            })
        }
        None => None,
    };

    let goal = match &f.goal {
        Some(g) => Some(Goal {
            x_ba: g.x_ba.to_pose("goal.x_ba", bad)?,
            position_tolerance: positive(g.position_tolerance, "goal.position_tolerance", bad)?,
            axis_tolerance: positive(g.axis_tolerance_deg, "goal.axis_tolerance_deg", bad)?
                .to_radians(),
        }),
        None => None,
    };
    if f.steps.is_empty() {
        return Err(bad("steps".into(), "a task needs at least one step".into()));
    }
    let mut steps = Vec::with_capacity(f.steps.len());
    let mut names = std::collections::BTreeSet::new();
    for (i, s) in f.steps.iter().enumerate() {
        let at = |what: &str| format!("steps[{i}].{what}");
        if !names.insert(s.name.clone()) {
            return Err(bad(
                at("name"),
                format!("step name `{}` is used twice", s.name),
            ));
        }
        let feature_a = match &s.feature_a {
            Some(n) if !held.features.contains_key(n) => {
                return Err(bad(
                    at("feature_a"),
                    format!(
                        "unknown feature `{n}` of the held part (known: {})",
                        known(&held.features)
                    ),
                ));
            }
            other => other.clone(),
        };
        let feature_b = match &s.feature_b {
            Some(n) if !fixed.features.contains_key(n) => {
                return Err(bad(
                    at("feature_b"),
                    format!(
                        "unknown feature `{n}` of the static part (known: {})",
                        known(&fixed.features)
                    ),
                ));
            }
            other => other.clone(),
        };
        let target = s
            .target
            .as_ref()
            .map(|p| p.to_pose(&at("target"), bad))
            .transpose()?;
        let direction = match s.direction {
            Some(d) => {
                let v = Vector3::from(d);
                if !(v.iter().all(|x| x.is_finite()) && v.norm() > 1e-12) {
                    return Err(bad(
                        at("direction"),
                        "must be a finite non-zero vector".into(),
                    ));
                }
                Some(v.normalize())
            }
            None => None,
        };
        let length = s
            .length
            .map(|l| positive(l, &at("length"), bad))
            .transpose()?;
        let overshoot = s
            .overshoot
            .map(|v| positive(v, &at("overshoot"), bad))
            .transpose()?
            .unwrap_or(0.0);
        let penetration = s
            .penetration
            .map(|v| positive(v, &at("penetration"), bad))
            .transpose()?
            .unwrap_or(0.0);
        let speed_scale = match s.speed_scale {
            Some(v) if !(v.is_finite() && v > 0.0 && v <= 1.0) => {
                return Err(bad(
                    at("speed_scale"),
                    format!("must be in (0, 1], found {v}"),
                ));
            }
            Some(v) => v,
            None => 1.0,
        };
        let stop_error = s
            .stop_error
            .map(|v| positive(v, &at("stop_error"), bad))
            .transpose()?;
        let stop_force = s
            .stop_force
            .map(|v| positive(v, &at("stop_force"), bad))
            .transpose()?;
        // What each kind needs.
        let need = |cond: bool, what: &str| -> Result<(), TaskError> {
            if cond {
                Ok(())
            } else {
                Err(bad(
                    at(what),
                    format!("a `{:?}` step needs `{what}`", s.kind).to_lowercase(),
                ))
            }
        };
        match s.kind {
            StepKind::Approach | StepKind::Rotate | StepKind::Lift | StepKind::Place => {
                need(target.is_some(), "target")?;
            }
            StepKind::Guarded | StepKind::Insert | StepKind::SlideToStop => {
                need(direction.is_some(), "direction")?;
                need(feature_a.is_some(), "feature_a")?;
                need(feature_b.is_some(), "feature_b")?;
                need(s.overshoot.is_some(), "overshoot")?;
            }
            StepKind::Slide => {
                need(direction.is_some(), "direction")?;
                need(length.is_some(), "length")?;
                need(feature_a.is_some(), "feature_a")?;
                need(feature_b.is_some(), "feature_b")?;
                need(s.penetration.is_some(), "penetration")?;
            }
        }
        if s.kind.seeks_contact() {
            // The model's contact distance along the direction must be computable: a plane of
            // B that the direction approaches.
            let fb = &fixed.features[feature_b.as_ref().expect("checked")];
            let Feature::Plane(plane) = fb else {
                return Err(bad(at("feature_b"), format!("a contact-seeking step needs a plane feature of the static part, `{}` is a {}", feature_b.as_ref().expect("checked"), fb.kind())));
            };
            if direction.expect("checked").dot(&plane.normal) > -1e-6 {
                return Err(bad(at("direction"), "the direction does not approach the plane of feature_b (it must point against its outward normal)".into()));
            }
        }
        if s.kind == StepKind::Slide {
            let fb = &fixed.features[feature_b.as_ref().expect("checked")];
            let Feature::Plane(plane) = fb else {
                return Err(bad(
                    at("feature_b"),
                    format!(
                        "a slide needs a plane feature of the static part, found a {}",
                        fb.kind()
                    ),
                ));
            };
            if direction.expect("checked").dot(&plane.normal).abs() > 1e-6 {
                return Err(bad(
                    at("direction"),
                    "a slide's direction must lie in the plane of feature_b".into(),
                ));
            }
        }
        let estimator = s.estimate.as_ref().map(|e| e.estimator);
        match estimator {
            Some(EstimatorKind::ContactTranslation) if !s.kind.seeks_contact() => {
                return Err(bad(at("estimate"), "contact-translation needs a contact-seeking step (guarded, insert, slide_to_stop)".into()));
            }
            Some(EstimatorKind::PlaneYaw) if s.kind != StepKind::Slide => {
                return Err(bad(at("estimate"), "plane-yaw needs a slide".into()));
            }
            _ => {}
        }
        steps.push(Step {
            name: s.name.clone(),
            kind: s.kind,
            target,
            direction,
            length,
            feature_a,
            feature_b,
            overshoot,
            penetration,
            orientation_hold: s.orientation_hold.unwrap_or(s.kind == StepKind::Slide),
            speed_scale,
            stop_error,
            stop_force,
            estimator,
        });
    }

    Ok(TaskSpec {
        name: f.name,
        description: f.description,
        arm,
        start_joints,
        torque_limits,
        motion: m,
        table: f.table,
        held,
        x_ea,
        fixed,
        x_wb_nominal,
        truth,
        goal,
        steps,
    })
}

fn known(features: &BTreeMap<String, Feature>) -> String {
    features.keys().cloned().collect::<Vec<_>>().join(", ")
}

fn part(
    p: &PartSpecFile,
    section: &str,
    dir: &Path,
    bad: &dyn Fn(String, String) -> TaskError,
) -> Result<Part, TaskError> {
    let mut features = BTreeMap::new();
    for (name, spec) in &p.features {
        let field = format!("{section}.features.{name}");
        let geo = |e: crate::geometry::GeometryError| bad(field.clone(), e.to_string());
        let feature = match spec {
            FeatureSpec::Plane { point, normal } => Feature::Plane(
                Plane::new(Point3::from(*point), Vector3::from(*normal)).map_err(geo)?,
            ),
            FeatureSpec::Circle {
                centre,
                normal,
                radius,
            } => Feature::Circle(
                CircleEdge::new(Point3::from(*centre), Vector3::from(*normal), *radius)
                    .map_err(geo)?,
            ),
            FeatureSpec::Segment { a, b } => {
                Feature::Segment(Segment::new(Point3::from(*a), Point3::from(*b)).map_err(geo)?)
            }
            FeatureSpec::Point { point } => {
                if point.iter().any(|v| !v.is_finite()) {
                    return Err(bad(field, "not a finite number".into()));
                }
                Feature::Point(Point3::from(*point))
            }
        };
        features.insert(name.clone(), feature);
    }
    let mass = match p.mass {
        Some(m) => positive(m, &format!("{section}.mass"), bad)?,
        None => 0.0,
    };
    let (shape, pieces) = shape_pieces(&p.shape, &p.name, &format!("{section}.shape"), dir, bad)?;
    Ok(Part {
        name: p.name.clone(),
        shape,
        pieces,
        mass,
        features,
    })
}

fn shape_pieces(
    s: &ShapeSpec,
    part_name: &str,
    field: &str,
    dir: &Path,
    bad: &dyn Fn(String, String) -> TaskError,
) -> Result<(ShapeSpec, Vec<ConvexMesh>), TaskError> {
    let geo = |e: crate::geometry::GeometryError| bad(field.to_string(), e.to_string());
    match s {
        ShapeSpec::Cylinder { radius, length } => {
            positive(*radius, &format!("{field}.radius"), bad)?;
            positive(*length, &format!("{field}.length"), bad)?;
            // A 48-gon prism: the convex stand-in that mesh-based estimators and plots use;
            // the simulator uses the exact cylinder.
            let n = 48;
            let mut pts = Vec::with_capacity(2 * n);
            for k in 0..n {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                for z in [0.0, *length] {
                    pts.push(Point3::new(radius * a.cos(), radius * a.sin(), z));
                }
            }
            Ok((
                s.clone(),
                vec![ConvexMesh::from_points(part_name, &pts).map_err(geo)?],
            ))
        }
        ShapeSpec::Cuboid {
            half_extents,
            centre,
        } => {
            for (i, h) in half_extents.iter().enumerate() {
                positive(*h, &format!("{field}.half_extents[{i}]"), bad)?;
            }
            let c = Vector3::from(*centre);
            let mut pts = Vec::with_capacity(8);
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        pts.push(Point3::from(
                            c + Vector3::new(
                                sx * half_extents[0],
                                sy * half_extents[1],
                                sz * half_extents[2],
                            ),
                        ));
                    }
                }
            }
            Ok((
                s.clone(),
                vec![ConvexMesh::from_points(part_name, &pts).map_err(geo)?],
            ))
        }
        ShapeSpec::Mesh { file } => {
            let path = dir.join(file);
            let mesh = crate::geometry::read_mesh(&path).map_err(geo)?;
            Ok((ShapeSpec::Mesh { file: path }, vec![mesh]))
        }
        ShapeSpec::Compound { files } => {
            if files.is_empty() {
                return Err(bad(
                    format!("{field}.files"),
                    "a compound needs at least one convex piece".into(),
                ));
            }
            let mut pieces = Vec::with_capacity(files.len());
            let mut paths = Vec::with_capacity(files.len());
            for f in files {
                let path = dir.join(f);
                pieces.push(crate::geometry::read_mesh(&path).map_err(geo)?);
                paths.push(path);
            }
            Ok((ShapeSpec::Compound { files: paths }, pieces))
        }
        ShapeSpec::Cradle(c) => Ok((
            s.clone(),
            cradle_pieces(c, part_name).map_err(|m| bad(field.to_string(), m))?,
        )),
    }
}

/// The cradle as convex pieces (in its own frame, see [`ShapeSpec::Cradle`]): a base slab
/// under the groove, `slabs` tangent slabs on each side whose inner faces are tangent to the
/// groove circle (so the groove is circumscribed, never narrower than `slot_radius`), and
/// the back wall.
pub fn cradle_pieces(c: &CradleSpec, name: &str) -> Result<Vec<ConvexMesh>, String> {
    let ok = |v: f64| v.is_finite() && v > 0.0;
    if !(ok(c.width) && ok(c.height) && ok(c.length) && ok(c.slot_radius) && ok(c.back_wall)) {
        return Err("cradle dimensions must be positive numbers".into());
    }
    if c.slot_radius >= c.width / 2.0 - 1e-3 {
        return Err(format!(
            "slot_radius {} leaves no side walls in width {}",
            c.slot_radius, c.width
        ));
    }
    if c.slot_radius >= c.height - 1e-3 {
        return Err(format!(
            "slot_radius {} leaves no floor in height {}",
            c.slot_radius, c.height
        ));
    }
    if c.back_wall >= c.length - 1e-3 {
        return Err(format!(
            "back_wall {} leaves no groove in length {}",
            c.back_wall, c.length
        ));
    }
    if !(2..=256).contains(&c.slabs) {
        return Err(format!(
            "slabs must be between 2 and 256, found {}",
            c.slabs
        ));
    }
    // Built with the bottom at y = 0, then shifted down by the height so that the top face
    // is y = 0 (the frame origin).
    let (w2, h, l2) = (c.width / 2.0, c.height, c.length / 2.0);
    let r = c.slot_radius;
    let z0 = -l2;
    let z1 = l2 - c.back_wall;
    let prism =
        |poly: &[(f64, f64)], za: f64, zb: f64, label: &str| -> Result<ConvexMesh, String> {
            let mut pts = Vec::with_capacity(poly.len() * 2);
            for &(x, y) in poly {
                pts.push(Point3::new(x, y - h, za));
                pts.push(Point3::new(x, y - h, zb));
            }
            ConvexMesh::from_points(format!("{name}/{label}"), &pts).map_err(|e| e.to_string())
        };
    let mut pieces = Vec::new();
    // Floor under the groove, full length.
    let floor = h - r;
    pieces.push(prism(
        &[(-w2, 0.0), (w2, 0.0), (w2, floor), (-w2, floor)],
        -l2,
        l2,
        "floor",
    )?);
    // Tangent slabs: the groove axis is at (0, h); the polygon vertices lie on the circle of
    // radius r / cos(dphi / 2), so every chord is tangent to the circle of radius r.
    let n = c.slabs;
    let dphi = std::f64::consts::FRAC_PI_2 / n as f64;
    let rv = r / (dphi / 2.0).cos();
    for side in [-1.0f64, 1.0] {
        for k in 0..n {
            // phi from the bottom of the groove (0) to the lip (pi/2).
            let pa = dphi * k as f64;
            let pb = dphi * (k + 1) as f64;
            // The bottom and lip vertices lie exactly on the circle's extreme lines so that the
            // pieces meet the floor (y = h - r) and the top (y = h) flush.
            let pt = |phi: f64, rr: f64| (side * rr * phi.sin(), h - rr * phi.cos());
            let (ax, ay) = if k == 0 { (0.0, floor) } else { pt(pa, rv) };
            let (bx, by) = if k + 1 == n {
                (side * r, h)
            } else {
                pt(pb, rv)
            };
            let outer = side * w2;
            let poly = [
                (ax, ay.max(floor)),
                (bx, by.min(h)),
                (outer, by.min(h)),
                (outer, ay.max(floor)),
            ];
            pieces.push(prism(
                &poly,
                z0,
                z1,
                &format!("slab{}{}", if side < 0.0 { "L" } else { "R" }, k),
            )?);
        }
    }
    // Back wall closing the groove at +z, from the floor to the top.
    pieces.push(prism(
        &[(-w2, floor), (w2, floor), (w2, h), (-w2, h)],
        z1,
        l2,
        "back_wall",
    )?);
    Ok(pieces)
}

#[cfg(test)]
mod tests {
    use super::*;

    const CRADLE: &str = include_str!("../../../../tasks/cradle.toml");

    fn load(text: &str) -> Result<TaskSpec, TaskError> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks");
        TaskSpec::from_toml_str(text, "cradle.toml", &dir)
    }

    #[test]
    fn cradle_task_loads() {
        let t = load(CRADLE).unwrap();
        assert_eq!(t.name, "cradle");
        assert!(t.truth.is_some());
        assert!(t.steps.len() >= 6);
        assert!(t.feature_b("side_face").is_some());
        // Eq. 65: B at (0.4, 0, -0.01), B's y axis is the table normal.
        let y_b = t.x_wb_nominal.rotation * Vector3::y();
        assert!((y_b - Vector3::z()).norm() < 1e-12);
        assert!((t.x_wb_nominal.translation.vector - Vector3::new(0.4, 0.0, -0.01)).norm() < 1e-12);
    }

    #[test]
    fn errors_name_the_place() {
        let e = load(&CRADLE.replacen("feature_b = \"side_face\"", "feature_b = \"side_fase\"", 1))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("steps[") && e.contains("feature_b") && e.contains("side_fase"),
            "{e}"
        );
        let e = load(&CRADLE.replacen("max_linear_speed = ", "max_linear_speed = -", 1))
            .unwrap_err()
            .to_string();
        assert!(e.contains("motion.max_linear_speed"), "{e}");
        let e = load(&CRADLE.replacen("kind = \"guarded\"", "kind = \"guardd\"", 1))
            .unwrap_err()
            .to_string();
        assert!(e.contains("guardd"), "{e}");
        let e = load(&CRADLE.replacen("[truth]", "[truth]\nbogus = 1", 1))
            .unwrap_err()
            .to_string();
        assert!(e.contains("bogus"), "{e}");
        let e = load(
            &CRADLE
                .replacen("start_joints = [", "start_joints = [9.0, ", 1)
                .replacen(", 0.0]\ntorque", "]\ntorque", 1),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("arm.start_joints"), "{e}");
    }

    #[test]
    fn scenarios_and_step_stop_thresholds_load_and_are_checked() {
        let t = load(CRADLE).unwrap();
        let sc = &t.truth.as_ref().unwrap().scenarios;
        let names: Vec<&str> = sc.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["small", "large", "opposite"]);
        // Eq. 71's matrix, as the task's default truth.
        assert!(
            (sc[1].x_wb.translation.vector - t.truth.as_ref().unwrap().x_wb.translation.vector)
                .norm()
                < 1e-12
        );
        assert_eq!(
            sc[0].reported,
            Some(Reported {
                nominal: true,
                estimation: true
            })
        );
        let put_down = t.steps.iter().find(|s| s.name == "put_down").unwrap();
        assert_eq!(put_down.stop_error, Some(0.005));
        assert_eq!(put_down.stop_force, None);
        // A repeated scenario name, a bad threshold: the error names the place.
        let e = load(&CRADLE.replacen("name = \"large\"", "name = \"small\"", 1))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("truth.scenarios[1]") && e.contains("small"),
            "{e}"
        );
        let e = load(&CRADLE.replacen("stop_error = 0.005", "stop_error = -0.005", 1))
            .unwrap_err()
            .to_string();
        assert!(e.contains("stop_error") && e.contains("steps["), "{e}");
        let e = load(&CRADLE.replacen(
            "speed_scale = 0.5\n",
            "speed_scale = 0.5\nstop_force = nan\n",
            1,
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("stop_force"), "{e}");
    }

    #[test]
    fn cradle_pieces_leave_the_groove_clear() {
        let c = CradleSpec {
            width: 0.13,
            height: 0.11,
            length: 0.26,
            slot_radius: 0.042,
            back_wall: 0.02,
            slabs: 18,
        };
        let pieces = cradle_pieces(&c, "cradle").unwrap();
        assert_eq!(pieces.len(), 2 + 2 * 18);
        // No vertex of any piece lies strictly inside the groove's circle (in the groove's z range).
        for p in &pieces[..pieces.len() - 1] {
            for v in p.vertices() {
                let d = ((v.x).powi(2) + (v.y).powi(2)).sqrt();
                assert!(
                    d >= c.slot_radius - 1e-9 || v.y > -1e-12,
                    "{} at {v:?} d {d}",
                    p.name()
                );
            }
        }
        // The groove's centre line is free: points on the axis are outside every groove piece.
        for p in &pieces[..pieces.len() - 1] {
            for z in [-0.12, 0.0, 0.1] {
                assert!(p.plane_distance(&Point3::new(0.0, -0.5 * c.slot_radius, z)) > 0.0);
            }
        }
        // The block's outline: x in [-w/2, w/2], y in [-height, 0] (top face at the origin),
        // z in [-l/2, l/2]; the floor piece fills the block below the groove.
        let (mut lo, mut hi) = (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        );
        for p in &pieces {
            for v in p.vertices() {
                lo = lo.inf(&v.coords);
                hi = hi.sup(&v.coords);
            }
        }
        let (w2, l2) = (c.width / 2.0, c.length / 2.0);
        assert!(
            (lo - Vector3::new(-w2, -c.height, -l2)).norm() < 1e-12,
            "{lo:?}"
        );
        assert!((hi - Vector3::new(w2, 0.0, l2)).norm() < 1e-12, "{hi:?}");
        let floor = &pieces[0];
        for v in floor.vertices() {
            assert!(
                v.y >= -c.height - 1e-12 && v.y <= -c.slot_radius + 1e-12,
                "{v:?}"
            );
        }
        assert!(floor.plane_distance(&Point3::new(0.0, -c.slot_radius - 0.01, 0.0)) < 0.0);
        // A point in a side wall, just below the top, is inside some piece.
        let wall = Point3::new(0.5 * (c.slot_radius + w2), -0.002, 0.0);
        assert!(pieces.iter().any(|p| p.plane_distance(&wall) < 0.0));
        // Bad dimensions are errors.
        assert!(cradle_pieces(
            &CradleSpec {
                slot_radius: 0.07,
                ..c
            },
            "x"
        )
        .is_err());
    }
}
