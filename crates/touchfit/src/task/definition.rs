//! The validated task: parts with their features and convex pieces, the steps, the goal.

use super::calibration::Calibration;
use super::scenarios::Truth;
use super::schema::{EstimatorKind, MotionSpec, Mount, ShapeSpec, StepKind, TableSpec};
use crate::estimate::PoseDof;
use crate::geometry::{CircleEdge, ConvexMesh, Plane, Segment};
use crate::kinematics::TableKeepout;
use crate::math::{Joints, Pose};
use crate::model::ArmModel;
use nalgebra::{Point3, Vector3};
use std::collections::BTreeMap;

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

/// When the assembly counts as done: A's pose in B's frame, compared by the position of A's
/// origin and the direction of A's z axis (rotation about A's own z is free: the cradle's
/// cylinder is symmetric about it). Scoring compares the true poses with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssemblyGoal {
    /// A's pose in B's frame when assembled.
    pub x_ba: Pose,
    /// Largest distance of A's origin from the goal (m).
    pub position_tolerance: f64,
    /// Largest angle between A's z axis and the goal's (rad).
    pub axis_tolerance: f64,
    /// The physical seat test: how A must lie after the hand released it and it came to
    /// rest (`[goal]`'s `seat_*` keys).
    pub seat: SeatTolerances,
    /// Whether an arm link may touch the table or B (`goal.allow_arm_contact`, default
    /// false): without it such a contact fails the run whatever the seat test says.
    pub allow_arm_contact: bool,
}

/// Tolerances of the physical seat test (the honest-plant issue, after the dissertation's
/// Fig. 37: the gripper lets go and the run fails unless the cylinder lies in the slot with
/// its bottom against the back wall). Errors are A's displacement from the goal pose at
/// rest, in the goal frame (A's frame when seated): `height` along its y (for the cradle the
/// table normal: A's surface above the groove's floor), `depth` along its z (A's bottom end
/// short of the back wall).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeatTolerances {
    /// Largest angle between A's axis and the goal's (rad). Default 1 deg.
    pub axis: f64,
    /// Largest height of A above its seat (m). Default 1.5 mm.
    pub height: f64,
    /// Largest distance of A's end from the back wall, along the axis (m). Default 3 mm.
    pub depth: f64,
}

impl Default for SeatTolerances {
    fn default() -> Self {
        SeatTolerances {
            axis: 1f64.to_radians(),
            height: 0.0015,
            depth: 0.003,
        }
    }
}

/// How the executor checks every estimate before it uses it (`[validation]`): an estimate
/// that fails one of these is rejected with the check's name and never updates x_wb
/// ([`ExecFailure::Rejected`](super::ExecFailure::Rejected)). Each limit is a physical
/// statement about the task, not a fit to outcomes: the defaults follow from the cradle's
/// goal and the sensing (see docs/assembly.md, "Validated estimates").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Validation {
    /// Largest sigma of an estimated translational DOF (m): an estimate less certain than
    /// the goal's position tolerance cannot place A within it. Default 4 mm.
    pub max_sigma_m: f64,
    /// Largest sigma of an estimated rotational DOF (rad). Default 1 deg, the seat test's
    /// axis tolerance.
    pub max_sigma_rad: f64,
    /// Largest RMS residual of a plane fit (m): contact points from one face scatter by the
    /// sensing noise and the part's tracking wobble, tenths of a millimetre; points from two
    /// features lie millimetres off any one plane. Default 1 mm.
    pub max_rms_m: f64,
    /// Largest distance of an earlier step's contact on the same feature of B from the face
    /// a later fit put there (m): two steps that touched the same face must agree on where it
    /// is. Default 3 mm.
    pub max_disagreement_m: f64,
    /// Largest angle between the Eq. 22 force at a contact-translation stop and the push
    /// into the assumed face (rad): a stop against the assumed face is pushed back within its
    /// friction cone (27 deg for a coefficient of 0.5), which the force estimate's error turns
    /// further (the joints' friction and the gravity model's error, about 2 N, on the 3-7 N a
    /// torque-limited wrist presses with at a stop: asin(2 / 5) = 24 deg); a stop on another
    /// feature (the side of a groove) is pushed back from the side. Default 50 deg.
    pub max_force_angle: f64,
    /// Least Eq. 22 force at a contact-translation stop (N): a stop with less shows no
    /// contact pushing A back, so it says nothing about where the face is. Default 1 N, below
    /// the 1.2-1.7 N measured at the guarded touch with the controller's exact model (the
    /// ideal plant) and above the noise of that estimate.
    pub min_stop_force_n: f64,
    /// Least angle by which the held part's body leans away from the face its rim slid on,
    /// in the new estimate (rad): the rim, not the side, touches a plane only while the body
    /// leans away from it. An estimate that leaves less says the face was turned towards the
    /// part's side, so its side may have touched the face's edge. Default 0 deg, the
    /// geometric bound itself: the dissertation's third scenario slid with a lean of 2.5 deg
    /// and its estimate held, so the wrist's yaw under friction needs no margin of degrees.
    pub min_lean: f64,
}

impl Default for Validation {
    fn default() -> Self {
        Validation {
            max_sigma_m: 0.004,
            max_sigma_rad: 1f64.to_radians(),
            max_rms_m: 0.001,
            max_disagreement_m: 0.003,
            max_force_angle: 50f64.to_radians(),
            min_stop_force_n: 1.0,
            min_lean: 0.0,
        }
    }
}

/// How the executor watches every move for faults of the world (`[monitor]`), from sensed
/// data alone: each fault ends the step with the arm holding where it is, and the run with a
/// named [`Fault`](crate::task::Fault). The defaults are statements about the arm and the
/// sensing, not fits to outcomes (see docs/robustness.md, "Faults").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Monitor {
    /// Fastest a joint reading may move between two ticks (rad/s): a faster jump is an
    /// encoder glitch, not motion. Default 5 rad/s, 10 mrad a tick at 500 Hz, above anything
    /// the torque-limited WAM reaches while following a plan (its planned joint speeds stay
    /// under 1 rad/s) and far above the counts' and the noise's steps (tens of microradians).
    pub max_joint_speed: f64,
    /// How far the held-back distance of a compliant slide may fall, as a fraction of the
    /// slide's planned penetration, within `contact_drop_travel_m` of planned travel before
    /// the contact counts as lost (B moved away). Default 0.5.
    pub contact_drop_fraction: f64,
    /// The planned travel (m) within which that fall counts as sudden. Default 3 mm: a face
    /// turned away from the slide by an angle t lets the held-back distance fall by tan t a
    /// metre of travel, 1.7 mm in 3 mm at 30 deg; a part that is no longer there lets the arm
    /// spring through the whole penetration in a few millimetres.
    pub contact_drop_travel_m: f64,
    /// How far short of its feature of B an insertion (a move of kind `insert` or
    /// `slide_to_stop` without an estimator, whose feature's place the model claims to know)
    /// may stop (m) before it counts as jammed. Default 1 cm: the realistic plant's
    /// kinematic and grasp errors place A within a few millimetres.
    pub jam_m: f64,
    /// The window (s) over which an `insert` with a `stop_error` tighter than
    /// `motion.position_error_max_m` compares the touching point's travel with its plan
    /// before its Eq. 32 stop counts ([`StallCheck`](crate::control::StallCheck)). Default
    /// 0.3 s: the planned travel at the tasks' insertion speed (15 mm/s) is then 4.5 mm, and
    /// a point that sticks and slips in the joints' friction covers it in jumps of tenths of
    /// a millimetre to 2.4 mm after sticks of 0.05-0.2 s (docs/robustness.md, "A lag is not a
    /// landing").
    pub stall_window_s: f64,
    /// The fraction of the planned travel over the window under which the point counts as
    /// blocked; 0 turns the check off. Default 0.6: a landing stops the point, or lets it
    /// pivot or slide on what stopped it at under half the planned speed, so its Eq. 32 error
    /// grows at more than half that speed; a lag that has reached the threshold keeps pace
    /// with the plan on average (0.7-0.84 of it over the window in the measured cases).
    pub stall_travel_fraction: f64,
}

impl Default for Monitor {
    fn default() -> Self {
        Monitor {
            max_joint_speed: 5.0,
            contact_drop_fraction: 0.5,
            contact_drop_travel_m: 0.003,
            jam_m: 0.01,
            stall_window_s: 0.3,
            stall_travel_fraction: 0.6,
        }
    }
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
    /// How the static part is held (always [`Mount::Table`] for the held part).
    pub mount: Mount,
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
    /// For [`EstimatorKind::Mesh`]: the DOFs of B's pose the fit frees (the rest stay at
    /// the current estimate); empty for the other estimators.
    pub mesh_dofs: Vec<PoseDof>,
    /// For [`EstimatorKind::ContactTranslation`] (`estimate.max_stop_travel`): the farthest
    /// A's touching point may still move into the assumed face over the last 0.2 s before
    /// the stop (m, sensed). A face that stops A holds the touching point still while the
    /// arm falls behind its plan to the stop threshold; something that only slows A (a lip
    /// it drags over) lets it creep on. Only for stops where the push runs along A's body
    /// (a part slid end-on into a wall): pushed sideways, the torque-limited wrist yields
    /// and the assumed rim point moves up to 2-3 mm into a face that did stop it.
    /// `None`: not checked.
    pub max_stop_travel: Option<f64>,
    /// What a rejected estimate of this step (or one its estimator could not make) leads to.
    pub on_reject: OnReject,
    /// The recovery a jam of this step starts (`on_jam = "NAME"`, only on a step the monitor
    /// judges for jams: an `insert`, or a `slide_to_stop` without an estimator), under the
    /// recovering strategy; `None`, or under the dissertation's strategy, the jam ends the run.
    pub on_jam: Option<String>,
    /// The recovery this step starts when a pose of its path is out of the arm's reach
    /// (`on_unreachable = "NAME"`), under the recovering strategy; `None`, or under the
    /// dissertation's strategy, the run ends. The step has not moved: the recovery starts from
    /// where the step before left the arm.
    pub on_unreachable: Option<String>,
}

impl Step {
    /// Whether the fault monitor judges this step's stop for a jam (stopped short of its
    /// feature of B, which the model places): an `insert`, or a `slide_to_stop` without an
    /// estimator (one that estimates is the move that locates its feature, so its stop is no
    /// jam).
    #[must_use]
    pub fn judged_for_jams(&self) -> bool {
        self.kind == StepKind::Insert
            || (self.kind == StepKind::SlideToStop && self.estimator.is_none())
    }

    /// The recoveries this step names, with the field that names each: `on_reject` (a
    /// recovery's name, not `continue` or `retry`), `on_jam`, `on_unreachable`.
    pub fn named_recoveries(&self) -> impl Iterator<Item = (&'static str, &str)> {
        [
            ("on_reject", self.on_reject.recovery()),
            ("on_jam", self.on_jam.as_deref()),
            ("on_unreachable", self.on_unreachable.as_deref()),
        ]
        .into_iter()
        .filter_map(|(field, name)| Some((field, name?)))
    }
}

/// What a step's rejected estimate leads to (`on_reject` in the task file).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum OnReject {
    /// The run ends with the rejection named (no `on_reject`).
    #[default]
    End,
    /// The estimate is set aside and the run goes on from the estimate of B it had before
    /// the step (`on_reject = "continue"`): for a step whose estimate refines what the run
    /// can do without, such as the floor's height read where a part is put down. The
    /// rejection is recorded ([`Execution::set_aside`](crate::task::Execution::set_aside)).
    Continue,
    /// The estimate is set aside and the run retries (`on_reject = "retry"`, the task's
    /// [`Retry`]): the updates from the retry's `resume` step on are set aside, its steps back
    /// A off and the main sequence runs again from `resume`, as after a believed failure; when
    /// no attempt is left, or under the dissertation's strategy, the run ends with the
    /// rejection. For a step whose stop can be a snag rather than the feature it seeks, such
    /// as a slide along a groove that halts short of the back wall.
    Retry,
    /// The named recovery (in [`Task::recoveries`]) runs, under the recovering strategy
    /// (`on_reject = "NAME"`); under the dissertation's, the run ends.
    Recover(String),
}

impl OnReject {
    /// The reserved `on_reject` value that sets a rejected estimate aside.
    pub const CONTINUE: &'static str = "continue";
    /// The reserved `on_reject` value that retries (`[retry]`).
    pub const RETRY: &'static str = "retry";

    /// Whether `name` is one of the reserved values (no recovery may be named so).
    #[must_use]
    pub fn is_reserved(name: &str) -> bool {
        name == Self::CONTINUE || name == Self::RETRY
    }

    /// From the task file's `on_reject`.
    #[must_use]
    pub fn from_field(field: Option<&str>) -> Self {
        match field {
            None => OnReject::End,
            Some(Self::CONTINUE) => OnReject::Continue,
            Some(Self::RETRY) => OnReject::Retry,
            Some(name) => OnReject::Recover(name.to_string()),
        }
    }

    /// The recovery it names, if any.
    #[must_use]
    pub fn recovery(&self) -> Option<&str> {
        match self {
            OnReject::Recover(name) => Some(name),
            OnReject::End | OnReject::Continue | OnReject::Retry => None,
        }
    }
}

/// `[retry]`: when a run has run every step and believes A is not seated (its
/// [`Belief`](crate::task::Belief) doubts the pose), it sets aside the updates made from
/// `resume` on, runs `steps` (backing A off) and the main sequence from `resume` on again,
/// planned from the estimate it holds: what it learned before `resume` stays in force. A main
/// step from `resume` on with `on_reject = "retry"` ([`OnReject::Retry`]) starts a retry the
/// same way when its estimate is rejected. At most `max_attempts` attempts in all, the first
/// included. Only runs with estimation under the recovering strategy retry.
#[derive(Debug, Clone, PartialEq)]
pub struct Retry {
    /// Attempts in all, the first included (at least 1; 1 never retries).
    pub max_attempts: u32,
    /// The step of the main sequence each retry runs again from.
    pub resume: String,
    /// The steps that back A off before the main sequence resumes (names unique across the
    /// task; no `on_reject` naming a recovery).
    pub steps: Vec<Step>,
}

/// `[[recovery]]`: another way to go on, run when a step that names it in `on_reject` has
/// its estimate rejected, one that names it in `on_jam` jams, or one that names it in
/// `on_unreachable` is out of reach. The recovery plans from
/// what the failure implies about where B stands ([`RecoveryPrior`]), runs its steps and then
/// continues the main sequence at `resume`. Each recovery runs at most once in a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Recovery {
    /// Name, unique among the recoveries.
    pub name: String,
    /// Why this recovery suits the failure, for reports and readers.
    pub description: String,
    /// The estimate of x_wb the recovery's steps are planned from.
    pub prior: RecoveryPrior,
    /// A jam starts the recovery only when it stopped at least this far short of its feature
    /// (m; `jam_min_short_m`, default 0): the stop's height tells which face A landed on, and
    /// a recovery suits one landing and not the others.
    pub jam_min_short_m: f64,
    /// The step of the main sequence that follows the recovery.
    pub resume: String,
    /// The recovery's steps, in order; their names are unique across the whole task.
    pub steps: Vec<Step>,
}

/// Where a recovery takes B to stand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RecoveryPrior {
    /// A new prior estimate of x_wb (`x_wb`): the updates made so far are set aside (a
    /// rejected exploration says the run's picture of B was wrong from the start).
    Replace(Pose),
    /// A correction of the estimate in force, in B's frame (`shift`): x_wb becomes
    /// `x_wb * shift`, and the updates made so far stay (a jam says where A landed on B, not
    /// that what the run measured before was wrong).
    Shift(Pose),
    /// The estimate in force, unchanged, with its updates (neither `x_wb` nor `shift`): the
    /// recovery only moves differently (another pose for a step out of reach).
    Keep,
}

impl RecoveryPrior {
    /// The estimate the recovery plans from, given the one in force.
    #[must_use]
    pub fn apply(&self, x_wb: &Pose) -> Pose {
        match self {
            RecoveryPrior::Replace(x) => *x,
            RecoveryPrior::Shift(shift) => x_wb * shift,
            RecoveryPrior::Keep => *x_wb,
        }
    }

    /// Whether the updates made so far are set aside.
    #[must_use]
    pub fn replaces(&self) -> bool {
        matches!(self, RecoveryPrior::Replace(_))
    }
}

/// A validated task: everything the planner, the executor and the estimators may know.
/// The simulator's truth is not in here; it loads separately ([`LoadedTask`]).
#[derive(Debug, Clone)]
pub struct Task {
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
    /// The space every arm link keeps from the table (`arm.table_clearance`,
    /// `arm.link_radii`, `table.height`): plans that would bring a link closer fail before
    /// the arm moves.
    pub keepout: TableKeepout,
    /// Part A, held.
    pub held: Part,
    /// The grasp: A's pose in the end-effector frame.
    pub x_ea: Pose,
    /// The user's stated accuracy of the DH table and the grasp (zero when the task file
    /// declares none): the estimators' systematic sigma.
    pub calibration: Calibration,
    /// Part B, static.
    pub fixed: Part,
    /// B's nominal pose, the planner's starting estimate (Eq. 65).
    pub x_wb_nominal: Pose,
    /// When the assembly counts as done (for scoring, and for the executor's own belief at
    /// the end of a run).
    pub goal: Option<AssemblyGoal>,
    /// The checks every estimate passes before it is used (`[validation]`).
    pub validation: Validation,
    /// The fault watch on every move (`[monitor]`).
    pub monitor: Monitor,
    /// The steps, in order.
    pub steps: Vec<Step>,
    /// Other ways to explore, run when a step's estimate is rejected (`on_reject`).
    pub recoveries: Vec<Recovery>,
    /// What a run that believes it failed does next (`[retry]`); `None`: it ends.
    pub retry: Option<Retry>,
}

impl Task {
    /// A step of the main sequence or of a recovery, by name.
    #[must_use]
    pub fn step_named(&self, name: &str) -> Option<&Step> {
        self.steps
            .iter()
            .chain(self.recoveries.iter().flat_map(|r| r.steps.iter()))
            .chain(self.retry.iter().flat_map(|r| r.steps.iter()))
            .find(|s| s.name == name)
    }

    /// A recovery by name.
    #[must_use]
    pub fn recovery(&self, name: &str) -> Option<&Recovery> {
        self.recoveries.iter().find(|r| r.name == name)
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

/// A task file as loaded: the task, and apart from it the simulator's truth. The two are
/// separate values so that the truth can be handed to the simulator and to scoring without
/// the executor ever receiving it: [`execute`](super::execute) takes a [`Task`] only.
#[derive(Debug, Clone)]
pub struct LoadedTask {
    /// What the executor may see.
    pub task: Task,
    /// The `[truth]` section, for the simulator and scoring; `None` for a task meant for a
    /// real robot.
    pub truth: Option<Truth>,
}
