//! Compliant path conversion (dissertation 3.2 and 4.4): Cartesian paths of tool-plate
//! poses, their conversion backwards from the goal into joint knots by closest-IK search
//! with the singularity check of Eqs. 26-29, time scaling by Eqs. 30-31, monotone cubic
//! splines sampled at the control rate, and patching a new plan onto the joints where the
//! last move ended.
//!
//! The pipeline, one function per stage:
//! [`CartesianPath`] -> [`convert_path`] ([`Conversion`]) -> [`time_knots`] ([`Timing`])
//! -> [`JointSpline::fit_with_cartesian`] (or [`JointSpline::fit`] for joint limits only)
//! -> [`JointSpline::sample`]; [`patch`] joins a new plan to the current joints.
//!
//! For comparing the closest-IK searches over a whole path, [`closest_ik_chain`] walks the
//! same way without the singularity check, and [`sample_slide_turn`] is a fixed sample path
//! through the wrist singularity. [`convert_path_forward`] walks the other way, from the arm's
//! configuration, for a path whose backwards conversion lands on another branch.

mod cartesian;
mod chain;
mod convert;
mod forward;
mod patch;
mod samples;
mod speed_bound;
mod spline;
mod timing;

pub use cartesian::{interpolate_pose, segment_count, CartesianPath, StepLimits};
pub use chain::{closest_ik_chain, IkChain};
pub use convert::{
    check_segment, convert_path, Conversion, ConvertOptions, Goal, SegmentFault, Singularity,
    SingularityOptions, SingularityReason,
};
pub use forward::convert_path_forward;
pub use patch::{closest_knot, patch, PatchMode, Patched};
pub use samples::{sample_slide_turn, SAMPLE_SLIDE_TURN_MID};
pub use spline::{
    CartesianCheck, JointSpline, TrajectorySample, CARTESIAN_CHECKS, CARTESIAN_MARGIN,
};
pub use timing::{time_knots, SpeedLimits, TimedKnots, Timing};

/// Problems with a path, its parameters or its goal. Fields say what and where (knot
/// indices count from 0, the first knot of the path).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PathError {
    /// Not enough knots.
    #[error("a path needs at least {min} knot(s), found {found}")]
    TooFewKnots {
        /// How many were given.
        found: usize,
        /// How many are needed.
        min: usize,
    },
    /// A knot pose has a NaN or infinite entry.
    #[error("knot {knot}: the pose is not finite")]
    NonFiniteKnot {
        /// Knot index.
        knot: usize,
    },
    /// A parameter is not a positive finite number.
    #[error("{name} must be a positive finite number, found {value}")]
    BadParameter {
        /// Which parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A primitive's direction or axis is zero or degenerate.
    #[error("{what} is zero or degenerate")]
    Degenerate {
        /// What is degenerate.
        what: &'static str,
    },
    /// No IK solution inside the joint limits for the goal knot.
    #[error("the goal (knot {knot}) has no IK solution inside the joint limits")]
    GoalUnreachable {
        /// Index of the goal knot (the last).
        knot: usize,
    },
    /// A given goal configuration is outside the joint limits.
    #[error("goal joints: joint {joint} = {value} is outside [{min}, {max}]")]
    GoalOutsideLimits {
        /// Joint number (1-based).
        joint: usize,
        /// Its value (rad).
        value: f64,
        /// Lower limit.
        min: f64,
        /// Upper limit.
        max: f64,
    },
    /// A given goal configuration does not reach the goal knot.
    #[error(
        "goal joints do not reach the goal knot: FK is {position_error:.3e} m and \
         {angle_error:.3e} rad away (tolerance {tolerance:.1e})"
    )]
    GoalMismatch {
        /// Distance of FK(goal joints) from the goal knot's position (m).
        position_error: f64,
        /// Angle between their orientations (rad).
        angle_error: f64,
        /// The tolerance used (m and rad).
        tolerance: f64,
    },
    /// A joint knot has a NaN or infinite entry.
    #[error("joint knot {knot} is not finite")]
    NonFiniteJoints {
        /// Knot index.
        knot: usize,
    },
    /// The configuration a conversion starts from has a NaN or infinite entry.
    #[error("start joints: joint {joint} is not finite")]
    NonFiniteStart {
        /// Joint number (1-based).
        joint: usize,
    },
    /// Poses and joint knots differ in number.
    #[error("{poses} poses but {joints} joint knots")]
    LengthMismatch {
        /// Number of poses.
        poses: usize,
        /// Number of joint knots.
        joints: usize,
    },
    /// Knot times do not increase.
    #[error("knot times must increase: t[{knot}] = {t} after {previous}")]
    TimesNotIncreasing {
        /// Index of the offending knot.
        knot: usize,
        /// Its time (s).
        t: f64,
        /// The previous knot's time (s).
        previous: f64,
    },
}

/// Checks that `value` is positive and finite.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, PathError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(PathError::BadParameter { name, value })
    }
}

pub(crate) fn pose_is_finite(x: &crate::math::Pose) -> bool {
    x.translation.vector.iter().all(|v| v.is_finite())
        && x.rotation.coords.iter().all(|v| v.is_finite())
}
