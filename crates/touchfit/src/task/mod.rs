//! Tasks: the task file, the plan of each step in B's feature frames, and (with the
//! executor) the outer loop of Fig. 10.

mod spec;

pub use spec::{
    cradle_pieces, CradleSpec, EstimatorKind, Feature, FeatureSpec, MotionSpec, Part, PoseSpec,
    ShapeSpec, Step, StepKind, TableSpec, TaskError, TaskSpec, Truth,
};
