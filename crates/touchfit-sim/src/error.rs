//! Errors of the simulator: bad scene data, and physics failures at run time.

/// What went wrong building or running a simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A part's shape is malformed (non-positive size, NaN, degenerate hull, nested compound).
    #[error("shape of part '{part}': {reason}")]
    BadShape {
        /// Which part.
        part: String,
        /// What is wrong.
        reason: String,
    },
    /// A scalar setting is out of range.
    #[error("scene setting {name} = {value}: {reason}")]
    BadSetting {
        /// Setting name.
        name: String,
        /// Its value.
        value: f64,
        /// The allowed range.
        reason: String,
    },
    /// A pose in the scene is not finite.
    #[error("pose of {what} is not finite")]
    BadPose {
        /// Which pose.
        what: String,
    },
}
