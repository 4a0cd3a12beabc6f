//! The `[goal]` section: the pose of A in B when assembled, the pre-release tolerances and
//! the physical seat test's.

use super::{bounds, positive_at_most, Bad, GoalSpecFile, TaskError};
use crate::task::definition::{AssemblyGoal, SeatTolerances};

/// Validates `[goal]`.
pub(super) fn goal(g: &GoalSpecFile, bad: Bad<'_>) -> Result<AssemblyGoal, TaskError> {
    Ok(AssemblyGoal {
        x_ba: g.x_ba.to_pose("goal.x_ba", bad)?,
        position_tolerance: positive_at_most(
            g.position_tolerance,
            bounds::MAX_GOAL_POSITION_TOLERANCE_M,
            "m",
            "goal.position_tolerance",
            bad,
        )?,
        axis_tolerance: positive_at_most(
            g.axis_tolerance_deg,
            180.0,
            "deg",
            "goal.axis_tolerance_deg",
            bad,
        )?
        .to_radians(),
        seat: SeatTolerances {
            axis: positive_at_most(
                g.seat_axis_tolerance_deg,
                180.0,
                "deg",
                "goal.seat_axis_tolerance_deg",
                bad,
            )?
            .to_radians(),
            height: positive_at_most(
                g.seat_height_tolerance,
                bounds::MAX_GOAL_POSITION_TOLERANCE_M,
                "m",
                "goal.seat_height_tolerance",
                bad,
            )?,
            depth: positive_at_most(
                g.seat_depth_tolerance,
                bounds::MAX_GOAL_POSITION_TOLERANCE_M,
                "m",
                "goal.seat_depth_tolerance",
                bad,
            )?,
        },
        allow_arm_contact: g.allow_arm_contact,
    })
}
