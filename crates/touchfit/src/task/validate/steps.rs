//! The `[[steps]]` rules: each step's name, kind, features, speeds, the fields its kind needs,
//! its geometry against B's features and its estimator.

use super::*;
use crate::estimate::PoseDof;
use crate::task::definition::OnReject;

fn known(features: &BTreeMap<String, Feature>) -> String {
    features.keys().cloned().collect::<Vec<_>>().join(", ")
}

pub(super) fn steps(
    specs: &[StepSpecFile],
    held: &Part,
    fixed: &Part,
    motion: &MotionSpec,
    bad: Bad<'_>,
) -> Result<Vec<Step>, TaskError> {
    if specs.is_empty() {
        return Err(bad("steps".into(), "a task needs at least one step".into()));
    }
    if specs.len() > bounds::MAX_STEPS {
        return Err(bad(
            "steps".into(),
            format!(
                "{} steps, at most {} are allowed",
                specs.len(),
                bounds::MAX_STEPS
            ),
        ));
    }
    let mut steps = Vec::with_capacity(specs.len());
    let mut names = BTreeSet::new();
    for (i, s) in specs.iter().enumerate() {
        // Logs, reports and errors name steps: an empty or blank name names nothing.
        if s.name.trim().is_empty() {
            return Err(bad(
                format!("steps[{i}].name"),
                "a step needs a name (logs and reports name it)".into(),
            ));
        }
        if !names.insert(s.name.clone()) {
            return Err(bad(
                format!("steps[{i}].name"),
                format!("step name `{}` is used twice", s.name),
            ));
        }
        let step = step(i, s, held, fixed, motion, bad)?;
        if step.estimator == Some(EstimatorKind::Mesh) && held.pieces.len() != 1 {
            return Err(bad(
                format!("steps[{i}].estimate"),
                format!(
                    "the mesh estimator needs a convex held part (one piece), `{}` has {} pieces",
                    held.name,
                    held.pieces.len()
                ),
            ));
        }
        steps.push(step);
    }
    Ok(steps)
}

/// A feature name of a part, checked against the part's features.
fn feature_name(
    name: &Option<String>,
    part: &Part,
    which: &str,
    field: String,
    bad: Bad<'_>,
) -> Result<Option<String>, TaskError> {
    match name {
        Some(n) if !part.features.contains_key(n) => Err(bad(
            field,
            format!(
                "unknown feature `{n}` of the {which} part (known: {})",
                known(&part.features)
            ),
        )),
        other => Ok(other.clone()),
    }
}

fn step(
    i: usize,
    s: &StepSpecFile,
    held: &Part,
    fixed: &Part,
    motion: &MotionSpec,
    bad: Bad<'_>,
) -> Result<Step, TaskError> {
    let at = |what: &str| format!("steps[{i}].{what}");
    let feature_a = feature_name(&s.feature_a, held, "held", at("feature_a"), bad)?;
    let feature_b = feature_name(&s.feature_b, fixed, "static", at("feature_b"), bad)?;
    let target = s
        .target
        .as_ref()
        .map(|p| p.to_pose(&at("target"), bad))
        .transpose()?;
    let direction = match s.direction {
        Some(d) => {
            let v = Vector3::from(d);
            if !(v.iter().all(|x| x.is_finite()) && v.amax() > 1e-12) {
                return Err(bad(
                    at("direction"),
                    "must be a finite non-zero vector".into(),
                ));
            }
            // Normalise before squaring: |[1e308, 0, 0]| overflows to infinity and the
            // direction became zero. Ordinary vectors are normalised directly, as before.
            let len = v.norm();
            Some(if len.is_finite() {
                v / len
            } else {
                (v / v.amax()).normalize()
            })
        }
        None => None,
    };
    let optional_positive = |v: Option<f64>, max: f64, unit: &str, what: &str| {
        v.map(|v| positive_at_most(v, max, unit, &at(what), bad))
            .transpose()
    };
    let travel = bounds::MAX_TRAVEL_M;
    let length = optional_positive(s.length, travel, "m", "length")?;
    let overshoot = optional_positive(s.overshoot, travel, "m", "overshoot")?.unwrap_or(0.0);
    let penetration = optional_positive(s.penetration, travel, "m", "penetration")?.unwrap_or(0.0);
    let speed_scale = match s.speed_scale {
        Some(v) => within(
            v,
            (bounds::MIN_SPEED_SCALE, 1.0),
            "",
            &at("speed_scale"),
            bad,
        )?,
        None => 1.0,
    };
    step_speeds(motion, speed_scale, &at, bad)?;
    let stop_error = optional_positive(
        s.stop_error,
        bounds::MAX_POSITION_ERROR_M,
        "m",
        "stop_error",
    )?;
    let stop_force = optional_positive(s.stop_force, bounds::MAX_STOP_FORCE_N, "N", "stop_force")?;
    let max_stop_travel = match s.estimate.as_ref() {
        Some(e)
            if e.max_stop_travel.is_some() && e.estimator != EstimatorKind::ContactTranslation =>
        {
            return Err(bad(
                at("estimate.max_stop_travel"),
                format!(
                    "only the contact-translation estimator reads a single stop, not {}",
                    e.estimator.as_str()
                ),
            ))
        }
        Some(e) => optional_positive(
            e.max_stop_travel,
            bounds::MAX_POSITION_ERROR_M,
            "m",
            "estimate.max_stop_travel",
        )?,
        None => None,
    };
    let step = Step {
        name: s.name.clone(),
        kind: s.kind,
        target,
        direction,
        length,
        feature_a,
        feature_b,
        overshoot,
        penetration,
        orientation_hold: s.orientation_hold.unwrap_or(s.kind == StepKind::Slide),
        speed_scale,
        stop_error,
        stop_force,
        estimator: s.estimate.as_ref().map(|e| e.estimator),
        mesh_dofs: mesh_dofs(s, &at, bad)?,
        max_stop_travel,
        on_reject: OnReject::from_field(s.on_reject.as_deref()),
        on_jam: s.on_jam.clone(),
        on_unreachable: s.on_unreachable.clone(),
    };
    if step.on_jam.is_some() && !step.judged_for_jams() {
        return Err(bad(
            at("on_jam"),
            format!(
                "step `{}` cannot jam: the monitor judges only an `insert`, or a \
                 `slide_to_stop` without an estimator, for stopping short of its feature",
                step.name
            ),
        ));
    }
    step_needs(&step, s, &at, bad)?;
    step_geometry(&step, fixed, &at, bad)?;
    step_estimator(&step, &at, bad)?;
    Ok(step)
}

/// The step's speeds, the task's limits times its `speed_scale`, are fast enough that no
/// step of at most [`bounds::MAX_TRAVEL_M`] or a half turn lasts longer than
/// [`bounds::MAX_STEP_SECONDS`] (`max_linear_speed = 1e-6` once made a run last hours).
fn step_speeds(
    m: &MotionSpec,
    speed_scale: f64,
    at: &dyn Fn(&str) -> String,
    bad: Bad<'_>,
) -> Result<(), TaskError> {
    for (what, speed, min, unit) in [
        (
            "max_linear_speed",
            m.max_linear_speed,
            bounds::MIN_STEP_LINEAR_SPEED_M_S,
            "m/s",
        ),
        (
            "max_angular_speed",
            m.max_angular_speed,
            bounds::MIN_STEP_ANGULAR_SPEED_RAD_S,
            "rad/s",
        ),
    ] {
        if speed * speed_scale < min {
            return Err(bad(
                at("speed_scale"),
                format!(
                    "motion.{what} {speed} {unit} times speed_scale {speed_scale} is {:.3e} \
                     {unit}, below the slowest allowed {min:.3e} {unit} (a step would last \
                     over {} s)",
                    speed * speed_scale,
                    bounds::MAX_STEP_SECONDS
                ),
            ));
        }
    }
    Ok(())
}

/// What each kind of step needs.
fn step_needs(
    step: &Step,
    s: &StepSpecFile,
    at: &dyn Fn(&str) -> String,
    bad: Bad<'_>,
) -> Result<(), TaskError> {
    let need = |cond: bool, what: &str| -> Result<(), TaskError> {
        if cond {
            Ok(())
        } else {
            Err(bad(
                at(what),
                format!("a `{:?}` step needs `{what}`", step.kind).to_lowercase(),
            ))
        }
    };
    match step.kind {
        StepKind::Lift if step.target.is_none() => {
            // A lift may instead move A by `length` along `direction` from wherever it is.
            need(step.direction.is_some(), "target` or `direction")?;
            need(step.length.is_some(), "length")?;
        }
        StepKind::Lift => {
            if step.direction.is_some() || step.length.is_some() {
                return Err(bad(
                    at("target"),
                    "a `lift` step takes either `target` or `direction` and `length`, not both"
                        .into(),
                ));
            }
        }
        StepKind::Approach | StepKind::Rotate | StepKind::Place => {
            need(step.target.is_some(), "target")?;
        }
        StepKind::Guarded | StepKind::Insert | StepKind::SlideToStop => {
            need(step.direction.is_some(), "direction")?;
            need(step.feature_a.is_some(), "feature_a")?;
            need(step.feature_b.is_some(), "feature_b")?;
            need(s.overshoot.is_some(), "overshoot")?;
        }
        StepKind::Slide => {
            need(step.direction.is_some(), "direction")?;
            need(step.length.is_some(), "length")?;
            need(step.feature_a.is_some(), "feature_a")?;
            need(step.feature_b.is_some(), "feature_b")?;
            need(s.penetration.is_some(), "penetration")?;
        }
    }
    Ok(())
}

/// A contact-seeking step must approach a plane of B; a slide must run in one.
fn step_geometry(
    step: &Step,
    fixed: &Part,
    at: &dyn Fn(&str) -> String,
    bad: Bad<'_>,
) -> Result<(), TaskError> {
    let (Some(name_b), Some(d)) = (step.feature_b.as_ref(), step.direction) else {
        return Ok(());
    };
    let fb = &fixed.features[name_b];
    if step.kind.seeks_contact() {
        // The model's contact distance along the direction must be computable: a plane of
        // B that the direction approaches.
        let Feature::Plane(plane) = fb else {
            return Err(bad(at("feature_b"), format!("a contact-seeking step needs a plane feature of the static part, `{name_b}` is a {}", fb.kind())));
        };
        if d.dot(&plane.normal) > -1e-6 {
            return Err(bad(at("direction"), "the direction does not approach the plane of feature_b (it must point against its outward normal)".into()));
        }
    }
    if step.kind == StepKind::Slide {
        let Feature::Plane(plane) = fb else {
            return Err(bad(
                at("feature_b"),
                format!(
                    "a slide needs a plane feature of the static part, found a {}",
                    fb.kind()
                ),
            ));
        };
        if d.dot(&plane.normal).abs() > 1e-6 {
            return Err(bad(
                at("direction"),
                "a slide's direction must lie in the plane of feature_b".into(),
            ));
        }
    }
    Ok(())
}

/// `estimate.dofs`: given exactly for the mesh estimator, B's DOFs only, none twice.
fn mesh_dofs(
    s: &StepSpecFile,
    at: &dyn Fn(&str) -> String,
    bad: Bad<'_>,
) -> Result<Vec<PoseDof>, TaskError> {
    let Some(e) = &s.estimate else {
        return Ok(Vec::new());
    };
    let names = match (e.estimator, &e.dofs) {
        (EstimatorKind::Mesh, Some(names)) => names,
        (EstimatorKind::Mesh, None) => {
            return Err(bad(
                at("estimate.dofs"),
                "the mesh estimator needs the DOFs of B it fits (a list of b.tx, b.ty, b.tz, b.rx, b.ry, b.rz)".into(),
            ))
        }
        (_, Some(_)) => {
            return Err(bad(
                at("estimate.dofs"),
                format!("only the mesh estimator takes dofs, not {}", e.estimator.as_str()),
            ))
        }
        (_, None) => return Ok(Vec::new()),
    };
    if names.is_empty() {
        return Err(bad(at("estimate.dofs"), "the list of DOFs is empty".into()));
    }
    let mut dofs: Vec<PoseDof> = Vec::with_capacity(names.len());
    for (k, name) in names.iter().enumerate() {
        let here = at(&format!("estimate.dofs[{k}]"));
        let dof = PoseDof::parse(name)
            .ok()
            .filter(|d| PoseDof::ALL[..6].contains(d))
            .ok_or_else(|| {
                bad(
                    here.clone(),
                    format!(
                        "unknown DOF {name:?} (expected one of b.tx, b.ty, b.tz, b.rx, b.ry, b.rz)"
                    ),
                )
            })?;
        if dofs.contains(&dof) {
            return Err(bad(here, format!("{name} is listed twice")));
        }
        dofs.push(dof);
    }
    Ok(dofs)
}

fn step_estimator(step: &Step, at: &dyn Fn(&str) -> String, bad: Bad<'_>) -> Result<(), TaskError> {
    match step.estimator {
        Some(EstimatorKind::ContactTranslation) if !step.kind.seeks_contact() => Err(bad(
            at("estimate"),
            "contact-translation needs a contact-seeking step (guarded, insert, slide_to_stop)"
                .into(),
        )),
        Some(EstimatorKind::PlaneYaw) if step.kind != StepKind::Slide => {
            Err(bad(at("estimate"), "plane-yaw needs a slide".into()))
        }
        Some(EstimatorKind::Mesh) if !step.kind.seeks_contact() && step.kind != StepKind::Slide => {
            Err(bad(
                at("estimate"),
                "the mesh estimator needs a step that touches B (guarded, insert, slide_to_stop or slide)".into(),
            ))
        }
        _ => Ok(()),
    }
}
