//! Checks before any motion, and the model's feature distance for reports and tests.

use super::ExecFailure;
use crate::kinematics::{closest_ik, fk, SearchMethod, WamIk};
use crate::math::Pose;
use crate::task::plan::{feature_plane_distance, plan_step};
use crate::task::{Feature, Step, Task};
use nalgebra::Translation3;

/// Checks before any motion that every step can be planned and reached from the nominal
/// pose: each step is planned from where the previous one would end nominally, and the end
/// of every step must have an IK solution. The error names the step.
pub fn preflight(task: &Task) -> Result<(), ExecFailure> {
    let ik = WamIk::new(&task.arm).map_err(ExecFailure::Ik)?;
    let mut q = task.start_joints;
    let mut x_we = fk(&task.arm, &q);
    for step in &task.steps {
        let planned =
            plan_step(task, step, &task.x_wb_nominal, &x_we).map_err(ExecFailure::Plan)?;
        let goal = *planned.path.goal();
        let Some(sol) = closest_ik(
            &ik,
            &goal,
            &q,
            SearchMethod::Exhaustive,
            &Default::default(),
        ) else {
            return Err(ExecFailure::Unreachable {
                step: step.name.clone(),
                knot: planned.path.len() - 1,
            });
        };
        q = sol.joints;
        // Contact-seeking steps nominally end at the model's contact, not at the overshoot.
        x_we = match planned.contact {
            Some(c) if step.kind.seeks_contact() => {
                let d_b = step.direction.expect("contact steps have a direction");
                let x_ba = Translation3::from(d_b * c.to_contact) * planned.x_ba[0];
                task.x_wb_nominal * x_ba * task.x_ea.inverse()
            }
            _ => goal,
        };
    }
    Ok(())
}

/// The model's signed distance between a step's features with B at `x_wb` and the tool plate
/// at `x_we` (for reports and tests).
#[must_use]
pub fn step_feature_distance(task: &Task, step: &Step, x_wb: &Pose, x_we: &Pose) -> Option<f64> {
    let x_ba = x_wb.inverse() * x_we * task.x_ea;
    let fa = task
        .feature_a(step.feature_a.as_deref()?)?
        .transformed(&x_ba);
    let Feature::Plane(p) = task.feature_b(step.feature_b.as_deref()?)? else {
        return None;
    };
    feature_plane_distance(&fa, p)
}
