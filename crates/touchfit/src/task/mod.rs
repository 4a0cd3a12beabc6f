//! Tasks: the task file, the plan of each step in B's feature frames, and (with the
//! executor) the outer loop of Fig. 10.

mod executor;
mod plan;
mod spec;

pub use executor::{
    ar1_widening, execute, preflight, step_feature_distance, task_controller, ExecEvent,
    ExecFailure, ExecOptions, Execution, StepRecord, UpdateRecord,
};
pub use plan::{feature_plane_distance, plan_step, PlanError, PlannedContact, PlannedStep};
pub use spec::{
    cradle_pieces, CradleSpec, EstimatorKind, Feature, FeatureSpec, Goal as TaskGoal, MotionSpec,
    Part, PoseSpec, Reported, Scenario, ShapeSpec, Step, StepKind, TableSpec, TaskError, TaskSpec,
    Truth,
};
