//! The task file's schema: the TOML as written, before validation (see `docs/task-format.md`).
//!
//! Every table rejects unknown keys, so a misspelt field is an error rather than a silent
//! default. The public types here are also part of the validated task (kinds of step,
//! speeds, the table); the file-only types are private to the task module.

use super::bounds;
use super::error::TaskError;
use crate::geometry::{BoardSpec, CradleSpec};
use crate::math::{pose_from_row_major, pose_from_translation_axis_angle, Pose, DOF};
use crate::model::exact;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// A pose as written in a task file: `{ translation = [x, y, z], rotation = [rx, ry, rz] }`
/// (rotation as an axis-angle vector in radians) or `{ matrix = [16 numbers, row-major] }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// Translation (m).
    #[serde(default, deserialize_with = "exact::option")]
    pub translation: Option<[f64; 3]>,
    /// Axis-angle rotation vector (rad).
    #[serde(default, deserialize_with = "exact::option")]
    pub rotation: Option<[f64; 3]>,
    /// A full 4x4 homogeneous matrix, row-major.
    #[serde(default)]
    pub matrix: Option<Vec<f64>>,
}

impl PoseSpec {
    pub(super) fn to_pose(
        &self,
        field: &str,
        bad: &dyn Fn(String, String) -> TaskError,
    ) -> Result<Pose, TaskError> {
        let pose = match (&self.matrix, &self.translation, &self.rotation) {
            (Some(m), None, None) => pose_from_row_major(m, 1e-3)
                .map_err(|e| bad(format!("{field}.matrix"), e.to_string()))?,
            (None, t, r) => {
                let t = t.unwrap_or([0.0; 3]);
                let r = r.unwrap_or([0.0; 3]);
                if t.iter().chain(r.iter()).any(|v| !v.is_finite()) {
                    return Err(bad(field.to_string(), "not a finite number".into()));
                }
                let r = Vector3::from(r);
                // An axis-angle vector beyond two turns is a typo, not a rotation.
                let max_angle = 4.0 * std::f64::consts::PI;
                if r.amax() > max_angle || r.norm() > max_angle {
                    return Err(bad(
                        format!("{field}.rotation"),
                        format!(
                            "the rotation angle must be at most 4 pi rad, found {}",
                            r.norm()
                        ),
                    ));
                }
                pose_from_translation_axis_angle(&Vector3::from(t), &r)
            }
            _ => {
                return Err(bad(
                    field.to_string(),
                    "give either `matrix` or `translation`/`rotation`, not both".into(),
                ))
            }
        };
        let t = pose.translation.vector;
        if let Some(i) = t.iter().position(|v| v.abs() > bounds::MAX_COORDINATE_M) {
            return Err(bad(
                format!("{field}.translation[{i}]"),
                format!(
                    "must be within +-{} m, found {}",
                    bounds::MAX_COORDINATE_M,
                    super::checks::num(t[i])
                ),
            ));
        }
        Ok(pose)
    }
}

/// A named feature of a part, in the part's own frame (as written in the file).
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum FeatureSpec {
    /// A face's plane: a point on it and its outward normal.
    Plane {
        /// A point on the plane (m).
        #[serde(deserialize_with = "exact::array")]
        point: [f64; 3],
        /// Outward normal (normalised on load).
        #[serde(deserialize_with = "exact::array")]
        normal: [f64; 3],
    },
    /// A circular edge: centre, disk normal, radius.
    Circle {
        /// Centre (m).
        #[serde(deserialize_with = "exact::array")]
        centre: [f64; 3],
        /// Disk normal.
        #[serde(deserialize_with = "exact::array")]
        normal: [f64; 3],
        /// Radius (m).
        radius: f64,
    },
    /// A straight edge or an axis, from `a` to `b`.
    Segment {
        /// First end (m).
        #[serde(deserialize_with = "exact::array")]
        a: [f64; 3],
        /// Second end (m).
        #[serde(deserialize_with = "exact::array")]
        b: [f64; 3],
    },
    /// A vertex (a single contact point).
    Point {
        /// The point (m).
        #[serde(deserialize_with = "exact::array")]
        point: [f64; 3],
    },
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
        #[serde(deserialize_with = "exact::array")]
        half_extents: [f64; 3],
        /// Centre (m), default the origin.
        #[serde(default)]
        #[serde(deserialize_with = "exact::array")]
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
    /// A board with a blind round hole, its top edge chamfered at 45 deg (the peg-in-hole
    /// family): frame origin at the hole's axis on the top face, z up (the table normal), the
    /// board reaching down to z = -thickness, where it stands. Built as convex pieces (a
    /// floor under the hole, one prism per sector around it).
    Board(BoardSpec),
}

/// The arm section.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ArmSpecFile {
    pub(super) model: String,
    #[serde(deserialize_with = "exact::array")]
    pub(super) start_joints: [f64; DOF],
    #[serde(default, deserialize_with = "exact::option")]
    pub(super) torque_limits: Option<[f64; DOF]>,
    /// Least clearance the plans keep between every link and the table (m).
    #[serde(default)]
    pub(super) table_clearance: Option<f64>,
    /// The links' outline for that check: a capsule radius per link (m).
    #[serde(default, deserialize_with = "exact::option")]
    pub(super) link_radii: Option<[f64; DOF]>,
    /// The user's stated accuracy of the DH table (see `Calibration`).
    #[serde(default)]
    pub(super) calibration: Option<DhCalibrationSpecFile>,
}

/// `[arm] calibration = { dh_length_m, dh_angle_deg }`: half-widths of uniform ranges.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DhCalibrationSpecFile {
    #[serde(default)]
    pub(super) dh_length_m: f64,
    #[serde(default)]
    pub(super) dh_angle_deg: f64,
}

/// `[held] grasp_uncertainty = { translation_m, rotation_deg }`: half-widths of uniform
/// ranges per axis of A's frame.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct GraspUncertaintySpecFile {
    #[serde(default)]
    pub(super) translation_m: f64,
    #[serde(default)]
    pub(super) rotation_deg: f64,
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
pub(super) struct PartSpecFile {
    pub(super) name: String,
    pub(super) shape: ShapeSpec,
    #[serde(default)]
    pub(super) mass: Option<f64>,
    #[serde(default)]
    pub(super) x_ea: Option<PoseSpec>,
    #[serde(default)]
    pub(super) x_wb_nominal: Option<PoseSpec>,
    #[serde(default)]
    pub(super) grasp_uncertainty: Option<GraspUncertaintySpecFile>,
    #[serde(default)]
    pub(super) features: BTreeMap<String, FeatureSpec>,
    /// The static part only: how it is held (default `table`).
    #[serde(default)]
    pub(super) mount: Option<Mount>,
}

/// How the static part is held in place.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mount {
    /// Standing on the table: its lowest point at the table's height, at every pose the task
    /// gives it (nominal, truth, scenarios, recoveries).
    #[default]
    Table,
    /// Clamped in a fixture above the table: it may stand off the table (a tilted or lowered
    /// fixture), but never below it.
    Fixture,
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
pub(super) struct TruthSpecFile {
    pub(super) x_wb: PoseSpec,
    /// Required: a friction coefficient is a physical quantity, not something to default.
    pub(super) friction: f64,
    #[serde(default)]
    pub(super) encoder_noise_rad: f64,
    #[serde(default)]
    pub(super) encoder_resolution_rad: f64,
    #[serde(default)]
    pub(super) seed: u64,
    /// The simulated plant: `ideal`, `realistic` or a plant file's path.
    #[serde(default)]
    pub(super) plant: Option<String>,
    #[serde(default)]
    pub(super) scenarios: Vec<ScenarioSpecFile>,
    /// Faults the simulated world injects (`[[truth.faults]]`).
    #[serde(default)]
    pub(super) faults: Vec<WorldFaultSpecFile>,
}

/// `[[truth.faults]]`: a fault of the simulated world, in B's (true) frame.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub(super) enum WorldFaultSpecFile {
    EncoderJump {
        time: f64,
        joint: i64,
        offset_rad: f64,
    },
    BMoves {
        time: f64,
        displacement: [f64; 3],
    },
    Obstacle {
        centre: [f64; 3],
        half_extents: [f64; 3],
    },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ScenarioSpecFile {
    pub(super) name: String,
    pub(super) x_wb: PoseSpec,
    #[serde(default)]
    pub(super) source: String,
    #[serde(default)]
    pub(super) reported: Option<ReportedSpecFile>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ReportedSpecFile {
    pub(super) nominal: bool,
    pub(super) estimation: bool,
}

/// The kinds of step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, Serialize)]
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

    /// Whether the step puts A into or onto B (`insert`, `slide_to_stop`) rather than
    /// exploring a face of it.
    #[must_use]
    pub fn is_insertion(self) -> bool {
        matches!(self, StepKind::Insert | StepKind::SlideToStop)
    }
}

/// Which estimator an exploratory step runs on its data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum EstimatorKind {
    /// One translational DOF along the contacted plane's normal from the contact at the end
    /// of the move (Eq. 66).
    ContactTranslation,
    /// Point-to-plane fit of the contact points with the table normal as an orthogonality
    /// constraint (Eq. 64), then a rotation about the table normal with the
    /// contact-preserving translation (Eq. 67).
    PlaneYaw,
    /// The convex-mesh fit (4.3.2): the listed DOFs of B's pose fitted to every contact pose
    /// of A gathered by the mesh steps so far, with the MTD against B's convex pieces (the
    /// smallest over the pieces) as the residual; no feature of B is assumed.
    Mesh,
}

impl EstimatorKind {
    /// The name used in task files and reports.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            EstimatorKind::ContactTranslation => "contact-translation",
            EstimatorKind::PlaneYaw => "plane-yaw",
            EstimatorKind::Mesh => "mesh",
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct EstimateSpecFile {
    pub(super) estimator: EstimatorKind,
    /// `mesh` only: the DOFs of B's pose to fit ("b.tx" ... "b.rz").
    #[serde(default)]
    pub(super) dofs: Option<Vec<String>>,
    /// `contact-translation` only: the largest travel into the face over the last 0.2 s
    /// before the stop (m).
    #[serde(default)]
    pub(super) max_stop_travel: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct StepSpecFile {
    pub(super) name: String,
    pub(super) kind: StepKind,
    #[serde(default)]
    pub(super) target: Option<PoseSpec>,
    #[serde(default, deserialize_with = "exact::option")]
    pub(super) direction: Option<[f64; 3]>,
    #[serde(default)]
    pub(super) length: Option<f64>,
    #[serde(default)]
    pub(super) feature_a: Option<String>,
    #[serde(default)]
    pub(super) feature_b: Option<String>,
    #[serde(default)]
    pub(super) overshoot: Option<f64>,
    #[serde(default)]
    pub(super) penetration: Option<f64>,
    #[serde(default)]
    pub(super) orientation_hold: Option<bool>,
    #[serde(default)]
    pub(super) speed_scale: Option<f64>,
    #[serde(default)]
    pub(super) stop_error: Option<f64>,
    #[serde(default)]
    pub(super) stop_force: Option<f64>,
    #[serde(default)]
    pub(super) estimate: Option<EstimateSpecFile>,
    #[serde(default)]
    pub(super) on_reject: Option<String>,
    #[serde(default)]
    pub(super) on_jam: Option<String>,
    #[serde(default)]
    pub(super) on_unreachable: Option<String>,
}

/// `[[recovery]]`: see `Recovery`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RecoverySpecFile {
    pub(super) name: String,
    #[serde(default)]
    pub(super) description: String,
    #[serde(default)]
    pub(super) x_wb: Option<PoseSpec>,
    #[serde(default)]
    pub(super) shift: Option<PoseSpec>,
    #[serde(default)]
    pub(super) jam_min_short_m: Option<f64>,
    pub(super) resume: String,
    pub(super) steps: Vec<StepSpecFile>,
}

/// `[retry]`: what a run that believes A is not seated does next.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RetrySpecFile {
    pub(super) max_attempts: u32,
    pub(super) resume: String,
    #[serde(default)]
    pub(super) steps: Vec<StepSpecFile>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TaskFile {
    pub(super) name: String,
    #[serde(default)]
    pub(super) description: String,
    pub(super) arm: ArmSpecFile,
    pub(super) motion: MotionSpec,
    pub(super) table: TableSpec,
    pub(super) held: PartSpecFile,
    #[serde(rename = "static")]
    pub(super) fixed: PartSpecFile,
    pub(super) truth: Option<TruthSpecFile>,
    pub(super) goal: Option<GoalSpecFile>,
    #[serde(default)]
    pub(super) validation: Option<ValidationSpecFile>,
    #[serde(default)]
    pub(super) monitor: Option<MonitorSpecFile>,
    pub(super) steps: Vec<StepSpecFile>,
    #[serde(default)]
    pub(super) recovery: Vec<RecoverySpecFile>,
    #[serde(default)]
    pub(super) retry: Option<RetrySpecFile>,
}

/// `[validation]`: the limits of the checks on every estimate (see `Validation`); a key left
/// out keeps its default.
#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ValidationSpecFile {
    #[serde(default)]
    pub(super) max_sigma_m: Option<f64>,
    #[serde(default)]
    pub(super) max_sigma_deg: Option<f64>,
    #[serde(default)]
    pub(super) max_rms_m: Option<f64>,
    #[serde(default)]
    pub(super) max_disagreement_m: Option<f64>,
    #[serde(default)]
    pub(super) max_force_angle_deg: Option<f64>,
    #[serde(default)]
    pub(super) min_stop_force_n: Option<f64>,
    #[serde(default)]
    pub(super) min_lean_deg: Option<f64>,
}

/// `[monitor]`: the fault watch's limits (see `Monitor`); a key left out keeps its default.
#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MonitorSpecFile {
    #[serde(default)]
    pub(super) max_joint_speed: Option<f64>,
    #[serde(default)]
    pub(super) contact_drop_fraction: Option<f64>,
    #[serde(default)]
    pub(super) contact_drop_travel_m: Option<f64>,
    #[serde(default)]
    pub(super) jam_m: Option<f64>,
    #[serde(default)]
    pub(super) stall_window_s: Option<f64>,
    #[serde(default)]
    pub(super) stall_travel_fraction: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct GoalSpecFile {
    pub(super) x_ba: PoseSpec,
    pub(super) position_tolerance: f64,
    pub(super) axis_tolerance_deg: f64,
    /// The physical seat test after release (see `SeatTolerances`).
    #[serde(default = "default_seat_axis_tolerance_deg")]
    pub(super) seat_axis_tolerance_deg: f64,
    #[serde(default = "default_seat_height_tolerance")]
    pub(super) seat_height_tolerance: f64,
    #[serde(default = "default_seat_depth_tolerance")]
    pub(super) seat_depth_tolerance: f64,
    /// Whether an arm link may touch the table or B (default: no, such a run failed).
    #[serde(default)]
    pub(super) allow_arm_contact: bool,
}

fn default_seat_axis_tolerance_deg() -> f64 {
    super::definition::SeatTolerances::default()
        .axis
        .to_degrees()
}

fn default_seat_height_tolerance() -> f64 {
    super::definition::SeatTolerances::default().height
}

fn default_seat_depth_tolerance() -> f64 {
    super::definition::SeatTolerances::default().depth
}
