//! Where a command's task comes from: the file given on the command line, or the cradle
//! task compiled into the binary, so that `touchfit demo` works from any folder and after
//! `cargo install`. The built-in copy is tasks/cradle.toml as it was at build time; the
//! cradle task names only the built-in WAM model and refers to no other file.

use anyhow::Result;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use touchfit::task::{read_task_text, LoadedTask};

/// What error messages and recorded metadata call the built-in task.
pub const BUILTIN_NAME: &str = "built-in tasks/cradle.toml";

/// tasks/cradle.toml, compiled in.
const CRADLE_TOML: &str = include_str!("../../../tasks/cradle.toml");

/// A task file's text and where it came from.
#[derive(Debug, Clone)]
pub struct TaskFile {
    /// The path as given, or [`BUILTIN_NAME`].
    pub origin: String,
    /// The TOML text.
    pub text: String,
    /// The folder relative paths inside resolve against.
    pub dir: PathBuf,
}

impl TaskFile {
    /// The file at `path`, or the built-in cradle task when `path` is `None`.
    pub fn read(path: Option<&Path>) -> Result<TaskFile> {
        let Some(path) = path else {
            return Ok(TaskFile {
                origin: BUILTIN_NAME.to_string(),
                text: CRADLE_TOML.to_string(),
                dir: PathBuf::new(),
            });
        };
        let text = read_task_text(path).map_err(|e| {
            anyhow::anyhow!("{e} (leave the task out to use the built-in cradle task)")
        })?;
        Ok(TaskFile {
            origin: path.display().to_string(),
            text,
            dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        })
    }

    /// Parses and validates the task.
    pub fn load(&self) -> Result<LoadedTask> {
        Ok(LoadedTask::from_toml_str(
            &self.text,
            &self.origin,
            &self.dir,
        )?)
    }

    /// SHA-256 of the text, lower-case hex.
    #[must_use]
    pub fn sha256(&self) -> String {
        sha256_hex(&self.text)
    }
}

/// SHA-256 of `text`, lower-case hex.
#[must_use]
pub fn sha256_hex(text: &str) -> String {
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_task_is_the_cradle_and_needs_no_other_file() {
        let mut f = TaskFile::read(None).unwrap();
        // Resolve relative paths against an empty folder: the task must not need any.
        let empty = std::env::temp_dir().join(format!("touchfit-empty-{}", std::process::id()));
        std::fs::create_dir_all(&empty).unwrap();
        f.dir = empty.clone();
        let loaded = f.load().unwrap();
        assert_eq!(loaded.task.name, "cradle");
        let truth = loaded.truth.expect("the cradle task has a [truth] section");
        assert_eq!(truth.scenarios.len(), 3);
        let on_disk = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml");
        assert_eq!(f.text, std::fs::read_to_string(on_disk).unwrap());
        std::fs::remove_dir_all(&empty).unwrap();
    }

    #[test]
    fn a_missing_file_is_named_and_the_digest_is_sha256() {
        let e = TaskFile::read(Some(Path::new("no/such/task.toml")))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no/such/task.toml"), "{e}");
        let f = TaskFile {
            origin: "x".into(),
            text: "abc".into(),
            dir: PathBuf::new(),
        };
        // The SHA-256 test vector of "abc" (FIPS 180-2, appendix B.1).
        assert_eq!(
            f.sha256(),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
