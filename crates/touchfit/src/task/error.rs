//! Errors of loading a task file.

use crate::model::ModelError;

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
