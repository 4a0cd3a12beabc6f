//! The `[goal]` section: the pose of A in B when assembled, the pre-release tolerances and
//! the physical seat test's.

use super::{bounds, positive_at_most, within, Bad, GoalSpecFile, TaskError};
use crate::task::definition::{AssemblyGoal, Monitor, SeatTolerances, Validation};
use crate::task::schema::{MonitorSpecFile, ValidationSpecFile};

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

/// Validates `[validation]` (absent: every default).
pub(super) fn validation(
    v: Option<&ValidationSpecFile>,
    bad: Bad<'_>,
) -> Result<Validation, TaskError> {
    let d = Validation::default();
    let v = v.copied().unwrap_or_default();
    let length = |value: Option<f64>, default: f64, field: &str| match value {
        None => Ok(default),
        Some(x) => positive_at_most(
            x,
            bounds::MAX_GOAL_POSITION_TOLERANCE_M,
            "m",
            &format!("validation.{field}"),
            bad,
        ),
    };
    let angle = |value: Option<f64>, default: f64, field: &str| match value {
        None => Ok(default),
        Some(x) => positive_at_most(x, 180.0, "deg", &format!("validation.{field}"), bad)
            .map(f64::to_radians),
    };
    Ok(Validation {
        max_sigma_m: length(v.max_sigma_m, d.max_sigma_m, "max_sigma_m")?,
        max_sigma_rad: angle(v.max_sigma_deg, d.max_sigma_rad, "max_sigma_deg")?,
        max_rms_m: length(v.max_rms_m, d.max_rms_m, "max_rms_m")?,
        max_disagreement_m: length(
            v.max_disagreement_m,
            d.max_disagreement_m,
            "max_disagreement_m",
        )?,
        max_force_angle: angle(
            v.max_force_angle_deg,
            d.max_force_angle,
            "max_force_angle_deg",
        )?,
        min_stop_force_n: match v.min_stop_force_n {
            None => d.min_stop_force_n,
            Some(x) => positive_at_most(
                x,
                bounds::MAX_STOP_FORCE_N,
                "N",
                "validation.min_stop_force_n",
                bad,
            )?,
        },
        min_lean: match v.min_lean_deg {
            None => d.min_lean,
            Some(x) => within(x, (0.0, 90.0), "deg", "validation.min_lean_deg", bad)?.to_radians(),
        },
    })
}

/// Validates `[monitor]`: every limit positive and finite, within what the arm can sense
/// (the stall check's fraction may be 0: no stall check).
pub(super) fn monitor(m: Option<&MonitorSpecFile>, bad: Bad<'_>) -> Result<Monitor, TaskError> {
    let d = Monitor::default();
    let m = m.copied().unwrap_or_default();
    let value = |v: Option<f64>, default: f64, hi: f64, unit: &str, field: &str| match v {
        None => Ok(default),
        Some(x) => positive_at_most(x, hi, unit, &format!("monitor.{field}"), bad),
    };
    Ok(Monitor {
        max_joint_speed: value(
            m.max_joint_speed,
            d.max_joint_speed,
            1e3,
            "rad/s",
            "max_joint_speed",
        )?,
        contact_drop_fraction: value(
            m.contact_drop_fraction,
            d.contact_drop_fraction,
            1.0,
            "",
            "contact_drop_fraction",
        )?,
        contact_drop_travel_m: value(
            m.contact_drop_travel_m,
            d.contact_drop_travel_m,
            bounds::MAX_TRAVEL_M,
            "m",
            "contact_drop_travel_m",
        )?,
        jam_m: value(m.jam_m, d.jam_m, bounds::MAX_TRAVEL_M, "m", "jam_m")?,
        stall_window_s: value(
            m.stall_window_s,
            d.stall_window_s,
            10.0,
            "s",
            "stall_window_s",
        )?,
        // 0 turns the stall check off.
        stall_travel_fraction: match m.stall_travel_fraction {
            None => d.stall_travel_fraction,
            Some(x) => within(x, (0.0, 1.0), "", "monitor.stall_travel_fraction", bad)?,
        },
    })
}
