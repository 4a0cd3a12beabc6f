//! Tasks: the task file (schema, validation, the truth kept apart), the plan of each step in
//! B's feature frames, and the executor, the outer loop of Fig. 10.

pub mod bounds;
pub mod calibration;
mod checks;
mod definition;
mod error;
mod executor;
mod load;
mod plan;
mod scenarios;
mod schema;
mod validate;

pub use calibration::Calibration;
pub use definition::{
    AssemblyGoal, Feature, LoadedTask, Monitor, OnReject, Part, Recovery, RecoveryPrior, Retry,
    SeatTolerances, Step, Task, Validation,
};
pub use error::TaskError;
pub use executor::{
    execute, preflight, step_feature_distance, task_controller, Belief, EstimatedDof,
    EstimationFailure, ExecEvent, ExecFailure, ExecOptions, Execution, Fault, RecoveryRecord,
    Rejection, RetryRecord, SetAside, StepRecord, Strategy, UpdateRecord,
};
pub use load::read_task_text;
pub use plan::{feature_plane_distance, plan_step, PlanError, PlannedContact, PlannedStep};
pub use scenarios::{PlantChoice, Reported, Scenario, Truth, WorldFault, PLANT_NAMES};
pub use schema::{
    EstimatorKind, FeatureSpec, MotionSpec, Mount, PoseSpec, ShapeSpec, StepKind, TableSpec,
};
