//! Planning one step in B's frame from the current estimate of x_wb (dissertation 3.1, 4.4,
//! 4.5): every step is a path of the held part A relative to B's features, so an update of
//! x_wb moves every later step with it.
//!
//! A step is planned from the pose where A actually is (from the sensed joints, FK and the
//! grasp x_ea), expressed in B's frame through the current estimate. Contact-seeking steps
//! (guarded, insert, slide-to-stop) run along their direction until, according to the model,
//! the features would overlap by the step's overshoot (Fig. 21, Fig. 25); slides first move to
//! the planned penetration depth and then slide along the feature (Fig. 22).

use super::bounds;
use super::{Feature, Step, StepKind, Task};
use crate::geometry::Plane;
use crate::math::Pose;
use crate::path::{interpolate_pose, segment_count, CartesianPath, StepLimits};
use nalgebra::{Translation3, Vector3};

/// Problems planning a step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The step names a feature pair whose distance the planner cannot evaluate.
    #[error("step `{step}`: cannot measure the distance from `{feature_a}` ({kind_a}) to `{feature_b}` ({kind_b})")]
    FeaturePair {
        /// Step name.
        step: String,
        /// Feature of A.
        feature_a: String,
        /// Its kind.
        kind_a: &'static str,
        /// Feature of B.
        feature_b: String,
        /// Its kind.
        kind_b: &'static str,
    },
    /// A step lacks what its kind needs (the loader checks this; a hand-built step may not).
    #[error("step `{step}`: {message}")]
    Incomplete {
        /// Step name.
        step: String,
        /// What is missing.
        message: String,
    },
    /// The planned step needs more Cartesian knots than allowed (its travel over the
    /// task's `knot_spacing` / `knot_angle`).
    #[error("step `{step}`: the plan needs {knots} knots, at most {max} are allowed (raise motion.knot_spacing or motion.knot_angle, or shorten the step)")]
    TooManyKnots {
        /// Step name.
        step: String,
        /// Knots the plan would have.
        knots: usize,
        /// The bound.
        max: usize,
    },
    /// The planned step would last longer than allowed at its speed limits.
    #[error("step `{step}`: the plan lasts {seconds:.3e} s at the speed limits, at most {max} s are allowed (raise motion.max_linear_speed, motion.max_angular_speed or speed_scale, or shorten the step)")]
    TooLong {
        /// Step name.
        step: String,
        /// Planned duration (s).
        seconds: f64,
        /// The bound (s).
        max: f64,
    },
    /// The path could not be built.
    #[error("step `{step}`: {source}")]
    Path {
        /// Step name.
        step: String,
        /// The path error.
        source: crate::path::PathError,
    },
}

impl PlanError {
    /// The step that could not be planned.
    #[must_use]
    pub fn step(&self) -> &str {
        match self {
            PlanError::FeaturePair { step, .. }
            | PlanError::Incomplete { step, .. }
            | PlanError::TooManyKnots { step, .. }
            | PlanError::TooLong { step, .. }
            | PlanError::Path { step, .. } => step,
        }
    }
}

/// A planned step: the path of A in B's frame and of the tool plate in the world.
#[derive(Debug, Clone)]
pub struct PlannedStep {
    /// Knots of A's pose in B's frame, `x_ba`, first knot = where A is now.
    pub x_ba: Vec<Pose>,
    /// The same knots as tool-plate poses in the world, `x_we = x_wb x_ba x_ea^-1`.
    pub path: CartesianPath,
    /// For contact-seeking steps: the model's signed distance (m) between the features at
    /// the start, and how far along the direction the model puts the contact.
    pub contact: Option<PlannedContact>,
}

/// Where the model expects a contact-seeking step to touch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedContact {
    /// Signed distance between the features at the start (m; negative = overlapping).
    pub start_distance: f64,
    /// Distance along the step's direction to the model's contact (m).
    pub to_contact: f64,
    /// Planned travel (m): to the contact plus the overshoot.
    pub travel: f64,
}

/// Signed distance from a feature of A (already in B's frame) to a plane of B; `None` for
/// a pair the planner does not handle.
#[must_use]
pub fn feature_plane_distance(fa: &Feature, plane: &Plane) -> Option<f64> {
    match fa {
        Feature::Circle(c) => Some(c.signed_distance_to_plane(plane).distance),
        Feature::Segment(s) => Some(s.signed_distance_to_plane(plane).distance),
        Feature::Point(p) => Some(plane.signed_distance(p)),
        Feature::Plane(_) => None,
    }
}

/// The step's feature pair resolved for a distance measurement: A's feature expressed in B's
/// frame (A at `x_ba`) and B's plane.
fn pair(task: &Task, step: &Step, x_ba: &Pose) -> Result<(Feature, Plane), PlanError> {
    let incomplete = |m: &str| PlanError::Incomplete {
        step: step.name.clone(),
        message: m.into(),
    };
    let na = step
        .feature_a
        .as_deref()
        .ok_or_else(|| incomplete("no feature_a"))?;
    let nb = step
        .feature_b
        .as_deref()
        .ok_or_else(|| incomplete("no feature_b"))?;
    let fa = task
        .feature_a(na)
        .ok_or_else(|| incomplete("unknown feature_a"))?;
    let fb = task
        .feature_b(nb)
        .ok_or_else(|| incomplete("unknown feature_b"))?;
    let fa_b = fa.transformed(x_ba);
    match fb {
        Feature::Plane(p) if !matches!(fa, Feature::Plane(_)) => Ok((fa_b, *p)),
        _ => Err(PlanError::FeaturePair {
            step: step.name.clone(),
            feature_a: na.into(),
            kind_a: fa.kind(),
            feature_b: nb.into(),
            kind_b: fb.kind(),
        }),
    }
}

/// Straight knots from `a` to `b` (linear position, slerp rotation) within `limits`,
/// appended to `out` without repeating `a` when `out` already ends there.
///
/// The knot count and the duration at the step's speed limits are checked before anything
/// is allocated: a tiny `knot_angle` or a huge travel would otherwise ask for more knots
/// than memory holds ([`bounds::MAX_STEP_KNOTS`], [`bounds::MAX_STEP_SECONDS`]).
fn push_straight(
    out: &mut Vec<Pose>,
    a: &Pose,
    b: &Pose,
    limits: &StepLimits,
    task: &Task,
    step: &Step,
) -> Result<(), PlanError> {
    let n = segment_count(a, b, limits);
    let knots = out.len() + n;
    if knots > bounds::MAX_STEP_KNOTS {
        return Err(PlanError::TooManyKnots {
            step: step.name.clone(),
            knots,
            max: bounds::MAX_STEP_KNOTS,
        });
    }
    let travel = (b.translation.vector - a.translation.vector).norm();
    let turn = a.rotation.angle_to(&b.rotation);
    let seconds = (travel / (task.motion.max_linear_speed * step.speed_scale))
        .max(turn / (task.motion.max_angular_speed * step.speed_scale));
    if seconds.is_nan() || seconds > bounds::MAX_STEP_SECONDS {
        return Err(PlanError::TooLong {
            step: step.name.clone(),
            seconds,
            max: bounds::MAX_STEP_SECONDS,
        });
    }
    if out.is_empty() {
        out.push(*a);
    }
    out.reserve(n);
    for i in 1..=n {
        out.push(interpolate_pose(a, b, i as f64 / n as f64));
    }
    Ok(())
}

fn translated(x: &Pose, d: &Vector3<f64>) -> Pose {
    Translation3::from(*d) * x
}

/// Plans `step` from A's current pose.
///
/// `x_wb` is the current estimate of B's pose, `x_we_now` the tool-plate pose from the
/// sensed joints. The knots are spaced by the task's `knot_spacing` / `knot_angle`.
pub fn plan_step(
    task: &Task,
    step: &Step,
    x_wb: &Pose,
    x_we_now: &Pose,
) -> Result<PlannedStep, PlanError> {
    let limits = StepLimits {
        linear: task.motion.knot_spacing,
        angular: task.motion.knot_angle,
    };
    let x_ba_now = x_wb.inverse() * x_we_now * task.x_ea;
    let incomplete = |m: &str| PlanError::Incomplete {
        step: step.name.clone(),
        message: m.into(),
    };
    let mut knots = Vec::new();
    let mut contact = None;
    match step.kind {
        StepKind::Lift if step.target.is_none() => {
            // Relative: A's orientation kept, its origin moved `length` along `direction`.
            let d = step
                .direction
                .ok_or_else(|| incomplete("no target or direction"))?;
            let length = step.length.ok_or_else(|| incomplete("no length"))?;
            let end = translated(&x_ba_now, &(d * length));
            push_straight(&mut knots, &x_ba_now, &end, &limits, task, step)?;
        }
        StepKind::Approach | StepKind::Rotate | StepKind::Lift | StepKind::Place => {
            let target = step.target.ok_or_else(|| incomplete("no target"))?;
            push_straight(&mut knots, &x_ba_now, &target, &limits, task, step)?;
        }
        StepKind::Guarded | StepKind::Insert | StepKind::SlideToStop => {
            let d = step.direction.ok_or_else(|| incomplete("no direction"))?;
            let (fa, plane) = pair(task, step, &x_ba_now)?;
            let s0 =
                feature_plane_distance(&fa, &plane).ok_or_else(|| incomplete("feature pair"))?;
            // Translating A by t d changes the signed distance by t (d . n) (d . n < 0, the
            // loader checks that the direction approaches the plane).
            let dn = d.dot(&plane.normal);
            if dn >= 0.0 {
                return Err(incomplete("the direction does not approach feature_b"));
            }
            let to_contact = (s0 / -dn).max(0.0);
            let travel = to_contact + step.overshoot;
            let end = translated(&x_ba_now, &(d * travel));
            push_straight(&mut knots, &x_ba_now, &end, &limits, task, step)?;
            contact = Some(PlannedContact {
                start_distance: s0,
                to_contact,
                travel,
            });
        }
        StepKind::Slide => {
            let d = step.direction.ok_or_else(|| incomplete("no direction"))?;
            let length = step.length.ok_or_else(|| incomplete("no length"))?;
            let (fa, plane) = pair(task, step, &x_ba_now)?;
            let s0 =
                feature_plane_distance(&fa, &plane).ok_or_else(|| incomplete("feature pair"))?;
            // First into the planned penetration along the plane normal, then along the plane.
            let n = plane.normal.into_inner();
            let pressed = translated(&x_ba_now, &(-n * (s0 + step.penetration)));
            push_straight(&mut knots, &x_ba_now, &pressed, &limits, task, step)?;
            let end = translated(&pressed, &(d * length));
            let last = *knots.last().expect("push_straight adds knots");
            push_straight(&mut knots, &last, &end, &limits, task, step)?;
        }
    }
    let x_ae = task.x_ea.inverse();
    let world: Vec<Pose> = knots.iter().map(|x_ba| x_wb * x_ba * x_ae).collect();
    let path = CartesianPath::from_knots(world).map_err(|source| PlanError::Path {
        step: step.name.clone(),
        source,
    })?;
    Ok(PlannedStep {
        x_ba: knots,
        path,
        contact,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn cradle() -> Task {
        Task::from_file(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml"))
            .unwrap()
    }

    #[test]
    fn guarded_move_overshoots_the_model_contact() {
        let t = cradle();
        let step = t.steps.iter().find(|s| s.name == "touch_side").unwrap();
        // A at the approach target.
        let x_ba = t.steps[0].target.unwrap();
        let x_we = t.x_wb_nominal * x_ba * t.x_ea.inverse();
        let p = plan_step(&t, step, &t.x_wb_nominal, &x_we).unwrap();
        let c = p.contact.unwrap();
        // Approach leaves the rim 10 cm from the face (by construction of the task).
        assert!(
            (c.start_distance - 0.10).abs() < 2e-4,
            "{}",
            c.start_distance
        );
        assert!((c.travel - (c.to_contact + step.overshoot)).abs() < 1e-12);
        // At the end the model's features overlap by the overshoot.
        let end = p.x_ba.last().unwrap();
        let Feature::Plane(face) = t.feature_b("side_face").unwrap() else {
            panic!()
        };
        let rim = t.feature_a("bottom_edge").unwrap().transformed(end);
        let s = feature_plane_distance(&rim, face).unwrap();
        assert!((s + step.overshoot).abs() < 1e-9, "{s}");
        // World knots are the B-frame knots mapped through x_wb and the grasp.
        for (xb, xw) in p.x_ba.iter().zip(p.path.knots()) {
            let back = t.x_wb_nominal * xb * t.x_ea.inverse();
            assert!((back.to_homogeneous() - xw.to_homogeneous()).norm() < 1e-12);
        }
        // Spacing within the knot limits.
        for w in p.path.knots().windows(2) {
            assert!(
                (w[1].translation.vector - w[0].translation.vector).norm()
                    <= t.motion.knot_spacing + 1e-12
            );
        }
    }

    #[test]
    fn slide_keeps_the_planned_penetration() {
        let t = cradle();
        let step = t.steps.iter().find(|s| s.name == "explore_side").unwrap();
        // A touching the face (model distance 0).
        let x_ba = Translation3::new(0.10, 0.0, 0.0) * t.steps[0].target.unwrap();
        let x_we = t.x_wb_nominal * x_ba * t.x_ea.inverse();
        let p = plan_step(&t, step, &t.x_wb_nominal, &x_we).unwrap();
        let Feature::Plane(face) = t.feature_b("side_face").unwrap() else {
            panic!()
        };
        let fa = t.feature_a("bottom_edge").unwrap();
        let first = p.x_ba.first().unwrap();
        let last = p.x_ba.last().unwrap();
        assert!(
            feature_plane_distance(&fa.transformed(first), face)
                .unwrap()
                .abs()
                < 2e-4
        );
        assert!((feature_plane_distance(&fa.transformed(last), face).unwrap() + 0.01).abs() < 2e-4);
        // 8 cm along +z of B after pressing in.
        let dz = last.translation.z - first.translation.z;
        assert!((dz - 0.08).abs() < 1e-9, "{dz}");
        // Orientation unchanged throughout.
        for x in &p.x_ba {
            assert!(x.rotation.angle_to(&first.rotation) < 1e-12);
        }
    }

    #[test]
    fn an_update_of_x_wb_moves_the_plan() {
        let t = cradle();
        let step = &t.steps[0];
        let x_we = crate::kinematics::fk(&t.arm, &t.start_joints);
        let a = plan_step(&t, step, &t.x_wb_nominal, &x_we).unwrap();
        let moved = Translation3::new(0.01, -0.02, 0.0) * t.x_wb_nominal;
        let b = plan_step(&t, step, &moved, &x_we).unwrap();
        let ga = a.path.goal().translation.vector;
        let gb = b.path.goal().translation.vector;
        assert!((gb - ga - Vector3::new(0.01, -0.02, 0.0)).norm() < 1e-12);
        // Both start where A is now.
        assert!((a.path.knots()[0].translation.vector - x_we.translation.vector).norm() < 1e-12);
        assert!((b.path.knots()[0].translation.vector - x_we.translation.vector).norm() < 1e-12);
    }

    #[test]
    fn a_relative_lift_moves_a_along_its_direction_and_keeps_its_orientation() {
        let t = cradle();
        let step = t.step_named("rise").unwrap();
        let x_ba = t.steps[0].target.unwrap();
        let x_we = t.x_wb_nominal * x_ba * t.x_ea.inverse();
        let p = plan_step(&t, step, &t.x_wb_nominal, &x_we).unwrap();
        let last = p.x_ba.last().unwrap();
        let moved = last.translation.vector - x_ba.translation.vector;
        assert!(
            (moved - Vector3::new(0.0, 0.145, 0.0)).norm() < 1e-9,
            "{moved:?}"
        );
        assert!(last.rotation.angle_to(&x_ba.rotation) < 1e-9);
        assert!(p.contact.is_none());
    }
}
