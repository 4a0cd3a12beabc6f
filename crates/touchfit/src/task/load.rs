//! Loading a task file: read (a bounded regular file), parse, validate; the task apart from
//! its truth.

use super::bounds;
use super::definition::{LoadedTask, Task};
use super::error::TaskError;
use super::schema::TaskFile;
use super::validate::validate;
use crate::model::read_regular_file;
use std::path::Path;

impl Task {
    /// Reads and validates a task file, keeping only what the executor may see (a `[truth]`
    /// section is validated and dropped; use [`LoadedTask::from_file`] to keep it).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Task, TaskError> {
        LoadedTask::from_file(path).map(|l| l.task)
    }

    /// Parses and validates task text, keeping only what the executor may see; `origin`
    /// names it in errors, `dir` resolves paths.
    pub fn from_toml_str(text: &str, origin: &str, dir: &Path) -> Result<Task, TaskError> {
        LoadedTask::from_toml_str(text, origin, dir).map(|l| l.task)
    }
}

impl LoadedTask {
    /// Reads and validates a task file; relative paths inside are resolved against its folder.
    pub fn from_file(path: impl AsRef<Path>) -> Result<LoadedTask, TaskError> {
        let path = path.as_ref();
        let text = read_task_text(path)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_toml_str(&text, &path.display().to_string(), &dir)
    }

    /// Parses and validates task text; `origin` names it in errors, `dir` resolves paths.
    pub fn from_toml_str(text: &str, origin: &str, dir: &Path) -> Result<LoadedTask, TaskError> {
        let f: TaskFile = toml::from_str(text).map_err(|e| TaskError::Parse {
            origin: origin.to_string(),
            message: e.to_string().trim().replace('\n', " "),
        })?;
        validate(f, origin, dir)
    }
}

/// A task file's text: a regular file (`/dev/zero` or a FIFO would never end) of at most
/// [`bounds::MAX_TASK_FILE_BYTES`], UTF-8.
pub fn read_task_text(path: &Path) -> Result<String, TaskError> {
    let io = |message: String| TaskError::Io {
        path: path.display().to_string(),
        message,
    };
    let bytes =
        read_regular_file(path, bounds::MAX_TASK_FILE_BYTES).map_err(|e| io(e.to_string()))?;
    String::from_utf8(bytes).map_err(|e| {
        io(format!(
            "not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ))
    })
}
