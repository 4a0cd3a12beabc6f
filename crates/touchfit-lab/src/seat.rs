//! Scoring an assembly from the simulator's truth, in B's true frame against the task's
//! goal: the physical seat test on A's resting pose after the release ([`seat_at_rest`], the
//! verdict), and the pose while the hand still held A at the end of the last step
//! ([`seat()`], kept as `seat_before_release` so that a change of verdict can be explained).

use crate::release::Touch;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use touchfit::math::Pose;
use touchfit::task::AssemblyGoal;

/// How A ended against the goal while still held, from the true poses (the criterion of
/// the goal's `position_tolerance` and `axis_tolerance_deg`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Seat {
    /// Within the goal's pre-release tolerances.
    pub seated: bool,
    /// Distance of A's origin from the goal position (m).
    pub position_error_m: f64,
    /// Angle between A's axis (its z) and the goal's (deg).
    pub axis_error_deg: f64,
    /// A's origin minus the goal position, along B's axes (m).
    pub error_b: [f64; 3],
}

/// Scores the true pose of A (`x_wa`) against `goal` in the true frame of B (`x_wb`). A's
/// rotation about its own z axis is free (the goal compares axes only).
#[must_use]
pub fn seat(goal: &AssemblyGoal, x_wa: &Pose, x_wb: &Pose) -> Seat {
    let x_ba = x_wb.inverse() * x_wa;
    let d = x_ba.translation.vector - goal.x_ba.translation.vector;
    let za = x_ba.rotation * Vector3::z();
    let zg = goal.x_ba.rotation * Vector3::z();
    let ang = za.angle(&zg);
    Seat {
        seated: d.norm() <= goal.position_tolerance && ang <= goal.axis_tolerance,
        position_error_m: d.norm(),
        axis_error_deg: ang.to_degrees(),
        error_b: [d.x, d.y, d.z],
    }
}

/// How A lies after the release, at rest (or when the wait ended), in the goal frame: A's
/// origin's displacement from its goal position along the goal frame's axes (for the
/// cradle: `lateral` across the groove, `height` above the floor, i.e. the gap between A's
/// surface and the groove's floor at A's bottom end, `depth` short of the back wall) and the
/// angle between A's axis and the groove's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RestSeat {
    /// Lies in the groove at the back wall, touching nothing but B.
    pub seated: bool,
    /// Across the groove (m).
    pub lateral_m: f64,
    /// Above the seat (m).
    pub height_m: f64,
    /// Short of the back wall (m; negative past it).
    pub depth_m: f64,
    /// Angle between A's axis and the goal's (deg).
    pub axis_error_deg: f64,
    /// What A touches besides B.
    pub touching_other: Vec<Touch>,
    /// A came to rest before the wait ended.
    pub at_rest: bool,
    /// Seconds from the release to rest (or to the end of the wait).
    pub settle_s: f64,
    /// A's speed (m/s) and angular speed (rad/s) when scored.
    pub final_speeds: (f64, f64),
}

/// The physical seat test: A's resting pose `x_wa` in B's true frame `x_wb` against `goal`'s
/// seat tolerances, and what A touches (`touches`, B being `Part { index: 0 }`). How it
/// came to rest (`rest`) is recorded as given. A's rotation about its own axis is free.
#[must_use]
pub fn seat_at_rest(
    goal: &AssemblyGoal,
    x_wa: &Pose,
    x_wb: &Pose,
    touches: &[Touch],
    rest: &Rest,
) -> RestSeat {
    let x_ga = goal.x_ba.inverse() * x_wb.inverse() * x_wa;
    let d = x_ga.translation.vector;
    let axis = (x_ga.rotation * Vector3::z()).angle(&Vector3::z());
    let touching_other: Vec<Touch> = touches
        .iter()
        .copied()
        .filter(|t| *t != Touch::Part { index: 0 })
        .collect();
    let tol = &goal.seat;
    let seated = axis <= tol.axis
        && d.y.abs() <= tol.height
        && d.z.abs() <= tol.depth
        && touching_other.is_empty();
    RestSeat {
        seated,
        lateral_m: d.x,
        height_m: d.y,
        depth_m: d.z,
        axis_error_deg: axis.to_degrees(),
        touching_other,
        at_rest: rest.at_rest,
        settle_s: rest.settle_s,
        final_speeds: rest.final_speeds,
    }
}

/// How A came to rest, recorded beside the seat errors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rest {
    /// A came to rest before the wait ended.
    pub at_rest: bool,
    /// Seconds from the release to rest (or to the end of the wait).
    pub settle_s: f64,
    /// A's speed (m/s) and angular speed (rad/s) when scored.
    pub final_speeds: (f64, f64),
}

/// Whether `s` is seated with the back-wall tolerance `depth` (m) in place of the goal's,
/// the other criteria as they stand (the sweep's sensitivity to the back-wall criterion).
#[must_use]
pub fn seated_at_depth(goal: &AssemblyGoal, s: &RestSeat, depth: f64) -> bool {
    let tol = &goal.seat;
    s.axis_error_deg <= tol.axis.to_degrees()
        && s.height_m.abs() <= tol.height
        && s.depth_m.abs() <= depth
        && s.touching_other.is_empty()
}

/// Why A, at rest after the release, is not seated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum NotSeated {
    /// A does not lie in the slot: its axis or its height above the seat is outside the
    /// seat tolerances (A propped on a lip or stuck on a rim).
    Jammed {
        /// Axis error (deg).
        axis_error_deg: f64,
        /// Height above the seat along B's y (m).
        height_m: f64,
    },
    /// In the slot but away from the back wall.
    Short {
        /// Distance from the seat (m).
        distance_m: f64,
        /// How far short of the back wall, along the groove (m).
        short_m: f64,
    },
    /// In the slot at the wall, but resting on something besides B too.
    Touching {
        /// The first thing touched besides B.
        what: Touch,
    },
}

impl NotSeated {
    /// Classifies a resting A (`None` when it is seated): not lying in the groove (axis or
    /// height outside the seat tolerances) is `Jammed`, in the groove but away from the back
    /// wall is `Short`, seated but touching something besides B is `Touching`.
    #[must_use]
    pub fn of(goal: &AssemblyGoal, s: &RestSeat) -> Option<NotSeated> {
        let tol = &goal.seat;
        if s.seated {
            return None;
        }
        let in_groove = s.axis_error_deg <= tol.axis.to_degrees() && s.height_m.abs() <= tol.height;
        Some(if !in_groove {
            NotSeated::Jammed {
                axis_error_deg: s.axis_error_deg,
                height_m: s.height_m,
            }
        } else if s.depth_m.abs() > tol.depth {
            NotSeated::Short {
                distance_m: (s.lateral_m.powi(2) + s.height_m.powi(2) + s.depth_m.powi(2)).sqrt(),
                short_m: s.depth_m,
            }
        } else {
            NotSeated::Touching {
                what: s.touching_other.first().copied().unwrap_or(Touch::Table),
            }
        })
    }
}

impl std::fmt::Display for NotSeated {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            NotSeated::Jammed {
                axis_error_deg,
                height_m,
            } => write!(
                f,
                "jammed: not in the slot (axis {axis_error_deg:.1} deg off, {:.1} mm {} the seat)",
                height_m.abs() * 1e3,
                if height_m < 0.0 { "below" } else { "above" }
            ),
            NotSeated::Short {
                distance_m,
                short_m,
            } => write!(
                f,
                "not seated: {:.1} mm from the seat ({:.1} mm short of the back wall)",
                distance_m * 1e3,
                short_m * 1e3
            ),
            NotSeated::Touching { what } => {
                write!(f, "not seated: A rests against {what} as well as B")
            }
        }
    }
}

/// Translation error in the table plane (m) and the magnitude of the rotation about the
/// table normal (deg) between two poses of B.
#[must_use]
pub fn pose_error(a: &Pose, b: &Pose) -> (f64, f64) {
    let d = b.translation.vector - a.translation.vector;
    let dr = b.rotation * a.rotation.inverse();
    let yaw = dr.scaled_axis().z;
    ((d.x * d.x + d.y * d.y).sqrt(), yaw.to_degrees().abs())
}

#[cfg(test)]
mod tests;
