//! `[arm] calibration` and `[held] grasp_uncertainty`: the user's stated calibration
//! accuracy, each a half-width of a uniform range, finite, non-negative and bounded.

use super::{within, Bad};
use crate::task::bounds::{MAX_CALIBRATION_ANGLE_DEG, MAX_CALIBRATION_LENGTH_M};
use crate::task::calibration::Calibration;
use crate::task::error::TaskError;
use crate::task::schema::{DhCalibrationSpecFile, GraspUncertaintySpecFile};

/// The declared calibration; absent sections are zero (no systematic part). A
/// `grasp_uncertainty` on the static part is an error: only the held part has a grasp.
pub(super) fn calibration(
    arm: Option<&DhCalibrationSpecFile>,
    grasp: Option<&GraspUncertaintySpecFile>,
    static_grasp: bool,
    bad: Bad<'_>,
) -> Result<Calibration, TaskError> {
    if static_grasp {
        return Err(bad(
            "static.grasp_uncertainty".into(),
            "only the held part has a grasp".into(),
        ));
    }
    let length = |v: f64, field: &str| within(v, (0.0, MAX_CALIBRATION_LENGTH_M), "m", field, bad);
    let angle = |v: f64, field: &str| {
        within(v, (0.0, MAX_CALIBRATION_ANGLE_DEG), "deg", field, bad).map(f64::to_radians)
    };
    let mut c = Calibration::default();
    if let Some(a) = arm {
        c.dh_length_m = length(a.dh_length_m, "arm.calibration.dh_length_m")?;
        c.dh_angle_rad = angle(a.dh_angle_deg, "arm.calibration.dh_angle_deg")?;
    }
    if let Some(g) = grasp {
        c.grasp_translation_m = length(g.translation_m, "held.grasp_uncertainty.translation_m")?;
        c.grasp_rotation_rad = angle(g.rotation_deg, "held.grasp_uncertainty.rotation_deg")?;
    }
    Ok(c)
}

#[cfg(test)]
mod tests;
