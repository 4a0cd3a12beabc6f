//! Errors of the MuJoCo backend, naming what and where.

/// Why a scene could not be turned into MJCF or simulated by MuJoCo.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MujocoError {
    /// A scene number MuJoCo cannot take.
    #[error("scene setting {name} = {value} cannot be simulated (must be finite and in range)")]
    BadSetting {
        /// The setting's name, as in the scene.
        name: String,
        /// The value.
        value: f64,
    },
    /// A part's shape is degenerate.
    #[error("shape of '{part}': {reason}")]
    BadShape {
        /// The geom's name.
        part: String,
        /// What is wrong.
        reason: String,
    },
    /// MuJoCo refused the generated model.
    #[error("MuJoCo could not compile the scene's MJCF: {0}")]
    Compile(String),
    /// The compiled model lacks a body, joint or geom the backend needs.
    #[error("the compiled MuJoCo model has no {kind} named '{name}'")]
    Missing {
        /// body, joint or geom.
        kind: &'static str,
        /// Its name.
        name: String,
    },
    /// The scene asks for something this backend does not simulate.
    #[error("{0} is not simulated by the MuJoCo backend (use --engine rapier)")]
    Unsupported(String),
    /// The held part cannot be released.
    #[error("release of the held part: {0}")]
    Release(String),
}
