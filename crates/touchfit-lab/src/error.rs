//! Errors of the experiments.

use std::path::PathBuf;
use touchfit::task::{ExecFailure, TaskError};

/// What can stop an experiment before it has a result.
#[derive(Debug, thiserror::Error)]
pub enum LabError {
    /// The task file is malformed.
    #[error(transparent)]
    Task(Box<TaskError>),
    /// The task has no `[truth]` section, so there is nothing to simulate.
    #[error("task {task}: the task has no [truth] section: nothing to simulate")]
    NoTruth {
        /// Task name.
        task: String,
    },
    /// The task has no `[goal]`, so runs cannot be scored.
    #[error(
        "task {task}: the task has no [goal] section: runs cannot be scored (demo and sweep \
         need one; `touchfit run` runs it unscored)"
    )]
    NoGoal {
        /// Task name.
        task: String,
    },
    /// Two plants of one demo have the same name (their runs would share folders).
    #[error("two plants are both named `{name}`: a demo's plants need distinct names")]
    DuplicatePlant {
        /// The name.
        name: String,
    },
    /// A step cannot be planned or reached from the nominal pose (checked before any motion).
    #[error("task {task}: {failure} (checked before any motion)")]
    Preflight {
        /// Task name.
        task: String,
        /// Why.
        failure: Box<ExecFailure>,
    },
    /// The simulator refused the scene.
    #[error("simulator: {0}")]
    Sim(#[from] touchfit_sim::SimError),
    /// The engine could not let go of the held part.
    #[error("release of the held part: {0}")]
    Release(String),
    /// The engine failed to build or run the world (another engine's error, as text).
    #[error("{engine}: {message}")]
    Engine {
        /// The engine's name.
        engine: &'static str,
        /// What it said.
        message: String,
    },
    /// The simulator lost the held part.
    #[error("the simulator holds no part")]
    NoHeldPart,
    /// A scenario name the task does not define.
    #[error("task {task} has no scenario `{name}` (it has: {known})")]
    UnknownScenario {
        /// Task name.
        task: String,
        /// The name asked for.
        name: String,
        /// The names it has.
        known: String,
    },
    /// A sweep or demo argument out of range.
    #[error("{argument}: {message}")]
    Argument {
        /// The argument, e.g. `--trials`.
        argument: &'static str,
        /// What is wrong.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{}: {message}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Another sweep writes into the folder.
    #[error(
        "another sweep (pid {pid}) is writing into this folder (lock file {lock}): wait for it, \
         choose another --out, or remove the lock if that process is not a sweep"
    )]
    Locked {
        /// The lock file.
        lock: String,
        /// The pid in it.
        pid: u32,
    },
    /// A resumed sweep's earlier output does not match this one.
    #[error("--resume: {0}")]
    Resume(String),
    /// A trial failed to run (not: failed to seat).
    #[error("trial {trial}: {source}")]
    Trial {
        /// Trial index.
        trial: usize,
        /// Why.
        source: Box<LabError>,
    },
    /// A demo scenario failed to run.
    #[error("scenario `{scenario}` {} estimation: {source}", if *.estimation { "with" } else { "without" })]
    Scenario {
        /// Scenario name.
        scenario: String,
        /// With estimation?
        estimation: bool,
        /// Why.
        source: Box<LabError>,
    },
}

impl From<TaskError> for LabError {
    fn from(e: TaskError) -> LabError {
        LabError::Task(Box::new(e))
    }
}

impl LabError {
    /// The failure of a preflight check of `task`.
    #[must_use]
    pub fn preflight(task: &str, failure: ExecFailure) -> LabError {
        LabError::Preflight {
            task: task.to_string(),
            failure: Box::new(failure),
        }
    }

    /// An I/O error naming its file.
    pub fn io(path: impl Into<PathBuf>, e: impl std::fmt::Display) -> LabError {
        LabError::Io {
            path: path.into(),
            message: e.to_string(),
        }
    }
}
