//! Validation of a parsed task file into a [`LoadedTask`]: every number finite and in range,
//! every feature name known, every step with what its kind needs, each error naming its
//! place (`steps[3].feature_b`).

use super::bounds;
use super::definition::{Feature, LoadedTask, Part, Step, Task};
use super::error::TaskError;
use super::scenarios;
use super::schema::{
    ArmSpecFile, EstimatorKind, FeatureSpec, GoalSpecFile, MotionSpec, Mount, PartSpecFile,
    ShapeSpec, StepKind, StepSpecFile, TaskFile,
};
use crate::geometry::{
    board_pieces, cradle_pieces, cuboid, cylinder_prism, read_mesh, CircleEdge, ConvexMesh,
    GeometryError, Plane, Segment,
};
use crate::kinematics::{LinkOutline, TableKeepout};
use crate::math::{Joints, Pose};
use crate::model::ArmModel;
use nalgebra::{Point3, Vector3};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

pub(super) use super::checks::{num, positive_at_most, within, Bad};

mod calibration;
mod goal;
mod recovery;
mod steps;
use goal::goal;
use steps::steps;

/// A point or vector: every entry finite and at most `max` in magnitude.
fn bounded_vector(v: &[f64; 3], max: f64, field: &str, bad: Bad<'_>) -> Result<(), TaskError> {
    match v.iter().position(|x| !(x.is_finite() && x.abs() <= max)) {
        Some(i) => Err(bad(
            format!("{field}[{i}]"),
            format!(
                "must be a finite number within +-{max} m, found {}",
                num(v[i])
            ),
        )),
        None => Ok(()),
    }
}

/// Validates a parsed file; `origin` names it in errors and `dir` resolves its paths.
pub(super) fn validate(f: TaskFile, origin: &str, dir: &Path) -> Result<LoadedTask, TaskError> {
    let bad = |field: String, message: String| TaskError::Invalid {
        origin: origin.to_string(),
        field,
        message,
    };
    let bad: Bad<'_> = &bad;
    let (arm, start_joints, torque_limits) = arm(&f.arm, origin, dir, bad)?;
    motion(&f.motion, bad)?;
    within(
        f.table.height,
        (-bounds::MAX_COORDINATE_M, bounds::MAX_COORDINATE_M),
        "m",
        "table.height",
        bad,
    )?;
    let keepout = keepout(&f.arm, f.table.height, bad)?;
    let (held, x_ea) = held_part(&f.held, dir, bad)?;
    let calibration = calibration::calibration(
        f.arm.calibration.as_ref(),
        f.held.grasp_uncertainty.as_ref(),
        f.fixed.grasp_uncertainty.is_some(),
        bad,
    )?;
    let (fixed, x_wb_nominal) = fixed_part(&f.fixed, dir, bad)?;
    stands_on_table(
        &fixed,
        &x_wb_nominal,
        f.table.height,
        "static.x_wb_nominal",
        bad,
    )?;
    let truth = f
        .truth
        .as_ref()
        .map(|t| scenarios::truth(t, dir, bad))
        .transpose()?;
    if let Some(t) = &truth {
        stands_on_table(&fixed, &t.x_wb, f.table.height, "truth.x_wb", bad)?;
        for (k, sc) in t.scenarios.iter().enumerate() {
            let field = format!("truth.scenarios[{k}] (`{}`).x_wb", sc.name);
            stands_on_table(&fixed, &sc.x_wb, f.table.height, &field, bad)?;
        }
    }
    let goal = f.goal.as_ref().map(|g| goal(g, bad)).transpose()?;
    let validation = goal::validation(f.validation.as_ref(), bad)?;
    let monitor = goal::monitor(f.monitor.as_ref(), bad)?;
    let steps = steps(&f.steps, &held, &fixed, &f.motion, bad)?;
    let recoveries = recovery::recoveries(
        &f.recovery,
        &recovery::RecoveryContext {
            main: &steps,
            held: &held,
            fixed: &fixed,
            motion: &f.motion,
            table_height: f.table.height,
            x_wb_nominal: &x_wb_nominal,
        },
        bad,
    )?;
    let retry = f
        .retry
        .as_ref()
        .map(|r| recovery::retry(r, &steps, &recoveries, &held, &fixed, &f.motion, bad))
        .transpose()?;
    if retry.is_none() {
        recovery::retry_named_without_retry(&steps, bad)?;
    }
    Ok(LoadedTask {
        task: Task {
            name: f.name,
            description: f.description,
            arm,
            start_joints,
            torque_limits,
            motion: f.motion,
            table: f.table,
            keepout,
            held,
            x_ea,
            calibration,
            fixed,
            x_wb_nominal,
            goal,
            validation,
            monitor,
            steps,
            recoveries,
            retry,
        },
        truth,
    })
}

/// B stands on the table: the lowest point of its pieces at pose `x_wb` is at the table's
/// height (within [`bounds::TABLE_CONTACT_TOLERANCE_M`]), neither floating above it nor
/// sunk into it; B in a fixture ([`Mount::Fixture`]) may float, but not sink.
fn stands_on_table(
    fixed: &Part,
    x_wb: &Pose,
    table_height: f64,
    field: &str,
    bad: Bad<'_>,
) -> Result<(), TaskError> {
    let lowest = fixed
        .pieces
        .iter()
        .flat_map(|m| m.vertices().iter().map(|v| (x_wb * v).z))
        .fold(f64::INFINITY, f64::min);
    let gap = lowest - table_height;
    let floating_allowed = fixed.mount == Mount::Fixture && gap > 0.0;
    if gap.abs() > bounds::TABLE_CONTACT_TOLERANCE_M && !floating_allowed {
        let how = if gap > 0.0 {
            "floats above"
        } else {
            "sinks into"
        };
        return Err(bad(
            field.to_string(),
            format!(
                "the static part {how} the table: its lowest point is at z = {lowest:.6} m, \
                 the table (table.height) at {table_height} m ({:.1} mm apart; at most {} mm)",
                gap.abs() * 1e3,
                bounds::TABLE_CONTACT_TOLERANCE_M * 1e3
            ),
        ));
    }
    Ok(())
}

/// `arm.table_clearance` (default [`bounds::DEFAULT_TABLE_CLEARANCE_M`]) and `arm.link_radii`
/// (default the WAM's outline, [`LinkOutline::wam`]).
fn keepout(a: &ArmSpecFile, table_z: f64, bad: Bad<'_>) -> Result<TableKeepout, TaskError> {
    let margin = a
        .table_clearance
        .unwrap_or(bounds::DEFAULT_TABLE_CLEARANCE_M);
    within(
        margin,
        (0.0, bounds::MAX_TABLE_CLEARANCE_M),
        "m",
        "arm.table_clearance",
        bad,
    )?;
    let outline = match a.link_radii {
        Some(r) => {
            for (i, v) in r.iter().enumerate() {
                within(
                    *v,
                    (0.0, bounds::MAX_PART_SIZE_M),
                    "m",
                    &format!("arm.link_radii[{i}]"),
                    bad,
                )?;
            }
            LinkOutline { radius: r }
        }
        None => LinkOutline::wam(),
    };
    Ok(TableKeepout {
        outline,
        table_z,
        margin,
    })
}

fn arm(
    a: &ArmSpecFile,
    origin: &str,
    dir: &Path,
    bad: Bad<'_>,
) -> Result<(ArmModel, Joints, Joints), TaskError> {
    let arm = if a.model == "wam7" {
        ArmModel::wam()
    } else {
        ArmModel::from_file(dir.join(&a.model)).map_err(|source| TaskError::Model {
            origin: origin.to_string(),
            source,
        })?
    };
    let start_joints = Joints::from_row_slice(&a.start_joints);
    if let Some(i) = start_joints.iter().position(|v| !v.is_finite()) {
        return Err(bad(
            format!("arm.start_joints[{i}]"),
            "not a finite number".into(),
        ));
    }
    arm.check_limits(&start_joints)
        .map_err(|e| bad("arm.start_joints".into(), e.to_string()))?;
    let torque_limits = match a.torque_limits {
        Some(t) => {
            for (i, v) in t.iter().enumerate() {
                positive_at_most(
                    *v,
                    bounds::MAX_TORQUE_LIMIT_NM,
                    "N m",
                    &format!("arm.torque_limits[{i}]"),
                    bad,
                )?;
            }
            Joints::from_row_slice(&t)
        }
        None => arm.control.torque_limits,
    };
    Ok((arm, start_joints, torque_limits))
}

fn motion(m: &MotionSpec, bad: Bad<'_>) -> Result<(), TaskError> {
    use bounds::{ANGULAR_SPEED_RAD_S, KNOT_ANGLE_RAD, KNOT_SPACING_M, LINEAR_SPEED_M_S};
    let f = "motion.max_linear_speed";
    within(m.max_linear_speed, LINEAR_SPEED_M_S, "m/s", f, bad)?;
    let f = "motion.max_angular_speed";
    within(m.max_angular_speed, ANGULAR_SPEED_RAD_S, "rad/s", f, bad)?;
    let f = "motion.max_joint_speed";
    within(m.max_joint_speed, ANGULAR_SPEED_RAD_S, "rad/s", f, bad)?;
    within(
        m.knot_spacing,
        KNOT_SPACING_M,
        "m",
        "motion.knot_spacing",
        bad,
    )?;
    within(
        m.knot_angle,
        KNOT_ANGLE_RAD,
        "rad",
        "motion.knot_angle",
        bad,
    )?;
    positive_at_most(
        m.position_error_max_m,
        bounds::MAX_POSITION_ERROR_M,
        "m",
        "motion.position_error_max_m",
        bad,
    )?;
    Ok(())
}

/// The held part and its grasp `x_ea`.
fn held_part(p: &PartSpecFile, dir: &Path, bad: Bad<'_>) -> Result<(Part, Pose), TaskError> {
    let held = part(p, "held", dir, bad)?;
    let x_ea = match &p.x_ea {
        Some(x) => x.to_pose("held.x_ea", bad)?,
        None => {
            return Err(bad(
                "held.x_ea".into(),
                "the grasp x_ea of the held part is required".into(),
            ))
        }
    };
    if p.x_wb_nominal.is_some() {
        return Err(bad(
            "held.x_wb_nominal".into(),
            "only the static part has a nominal world pose".into(),
        ));
    }
    Ok((held, x_ea))
}

/// The fixed part and its nominal pose `x_wb_nominal` (Eq. 65).
fn fixed_part(p: &PartSpecFile, dir: &Path, bad: Bad<'_>) -> Result<(Part, Pose), TaskError> {
    let fixed = part(p, "static", dir, bad)?;
    if p.x_ea.is_some() {
        return Err(bad(
            "static.x_ea".into(),
            "only the held part has a grasp".into(),
        ));
    }
    let x_wb_nominal = match &p.x_wb_nominal {
        Some(x) => x.to_pose("static.x_wb_nominal", bad)?,
        None => {
            return Err(bad(
                "static.x_wb_nominal".into(),
                "the nominal pose of the static part is required".into(),
            ))
        }
    };
    Ok((fixed, x_wb_nominal))
}

fn part(p: &PartSpecFile, section: &str, dir: &Path, bad: Bad<'_>) -> Result<Part, TaskError> {
    let mut features = BTreeMap::new();
    for (name, spec) in &p.features {
        let field = format!("{section}.features.{name}");
        features.insert(name.clone(), feature(spec, &field, bad)?);
    }
    // The held part's mass loads the arm (gravity model, simulated plant): it must be
    // given, never defaulted to 0. The static part is clamped; a mass there would be unused.
    let mass = match (section, p.mass) {
        ("held", Some(m)) => positive_at_most(
            m,
            bounds::MAX_HELD_MASS_KG,
            "kg",
            &format!("{section}.mass"),
            bad,
        )?,
        ("held", None) => {
            return Err(bad(
                format!("{section}.mass"),
                "the mass of the held part (kg) is required".into(),
            ))
        }
        (_, Some(_)) => {
            return Err(bad(
                format!("{section}.mass"),
                "the static part is clamped: its mass is not used, remove it".into(),
            ))
        }
        (_, None) => 0.0,
    };
    let mount = match (section, p.mount) {
        ("held", Some(_)) => {
            return Err(bad(
                format!("{section}.mount"),
                "the held part is in the hand: only the static part has a mount".into(),
            ))
        }
        (_, m) => m.unwrap_or_default(),
    };
    let (shape, pieces) = shape_pieces(&p.shape, &p.name, &format!("{section}.shape"), dir, bad)?;
    Ok(Part {
        name: p.name.clone(),
        shape,
        pieces,
        mass,
        features,
        mount,
    })
}

fn feature(spec: &FeatureSpec, field: &str, bad: Bad<'_>) -> Result<Feature, TaskError> {
    let geo = |e: GeometryError| bad(field.to_string(), e.to_string());
    let max = bounds::MAX_COORDINATE_M;
    match spec {
        FeatureSpec::Plane { point, .. } => {
            bounded_vector(point, max, &format!("{field}.point"), bad)?
        }
        FeatureSpec::Circle { centre, radius, .. } => {
            bounded_vector(centre, max, &format!("{field}.centre"), bad)?;
            let f = format!("{field}.radius");
            positive_at_most(*radius, bounds::MAX_PART_SIZE_M, "m", &f, bad)?;
        }
        FeatureSpec::Segment { a, b } => {
            bounded_vector(a, max, &format!("{field}.a"), bad)?;
            bounded_vector(b, max, &format!("{field}.b"), bad)?;
        }
        FeatureSpec::Point { point } => bounded_vector(point, max, &format!("{field}.point"), bad)?,
    }
    Ok(match spec {
        FeatureSpec::Plane { point, normal } => {
            Feature::Plane(Plane::new(Point3::from(*point), Vector3::from(*normal)).map_err(geo)?)
        }
        FeatureSpec::Circle {
            centre,
            normal,
            radius,
        } => Feature::Circle(
            CircleEdge::new(Point3::from(*centre), Vector3::from(*normal), *radius).map_err(geo)?,
        ),
        FeatureSpec::Segment { a, b } => {
            Feature::Segment(Segment::new(Point3::from(*a), Point3::from(*b)).map_err(geo)?)
        }
        FeatureSpec::Point { point } => {
            if point.iter().any(|v| !v.is_finite()) {
                return Err(bad(field.to_string(), "not a finite number".into()));
            }
            Feature::Point(Point3::from(*point))
        }
    })
}

/// The shape as convex pieces (mesh paths resolved against `dir`).
fn shape_pieces(
    s: &ShapeSpec,
    part_name: &str,
    field: &str,
    dir: &Path,
    bad: Bad<'_>,
) -> Result<(ShapeSpec, Vec<ConvexMesh>), TaskError> {
    let geo = |e: GeometryError| bad(field.to_string(), e.to_string());
    match s {
        ShapeSpec::Cylinder { radius, length } => {
            let max = bounds::MAX_PART_SIZE_M;
            positive_at_most(*radius, max, "m", &format!("{field}.radius"), bad)?;
            positive_at_most(*length, max, "m", &format!("{field}.length"), bad)?;
            let prism = cylinder_prism(part_name, *radius, *length).map_err(geo)?;
            Ok((s.clone(), vec![prism]))
        }
        ShapeSpec::Cuboid {
            half_extents,
            centre,
        } => {
            for (i, h) in half_extents.iter().enumerate() {
                let f = format!("{field}.half_extents[{i}]");
                positive_at_most(*h, bounds::MAX_PART_SIZE_M, "m", &f, bad)?;
            }
            bounded_vector(
                centre,
                bounds::MAX_COORDINATE_M,
                &format!("{field}.centre"),
                bad,
            )?;
            let block = cuboid(part_name, half_extents, centre).map_err(geo)?;
            Ok((s.clone(), vec![block]))
        }
        ShapeSpec::Mesh { file } => {
            let path = dir.join(file);
            let mesh = read_mesh(&path).map_err(geo)?;
            Ok((ShapeSpec::Mesh { file: path }, vec![mesh]))
        }
        ShapeSpec::Compound { files } => {
            if files.is_empty() {
                return Err(bad(
                    format!("{field}.files"),
                    "a compound needs at least one convex piece".into(),
                ));
            }
            let mut pieces = Vec::with_capacity(files.len());
            let mut paths = Vec::with_capacity(files.len());
            for f in files {
                let path = dir.join(f);
                pieces.push(read_mesh(&path).map_err(geo)?);
                paths.push(path);
            }
            Ok((ShapeSpec::Compound { files: paths }, pieces))
        }
        ShapeSpec::Cradle(c) => {
            for (name, v) in [
                ("width", c.width),
                ("height", c.height),
                ("length", c.length),
                ("slot_radius", c.slot_radius),
                ("back_wall", c.back_wall),
            ] {
                let f = format!("{field}.{name}");
                positive_at_most(v, bounds::MAX_PART_SIZE_M, "m", &f, bad)?;
            }
            Ok((s.clone(), cradle_pieces(c, part_name).map_err(geo)?))
        }
        ShapeSpec::Board(b) => {
            for (name, v) in [
                ("width", b.width),
                ("depth", b.depth),
                ("thickness", b.thickness),
                ("hole_radius", b.hole_radius),
                ("hole_depth", b.hole_depth),
            ] {
                let f = format!("{field}.{name}");
                positive_at_most(v, bounds::MAX_PART_SIZE_M, "m", &f, bad)?;
            }
            let f = format!("{field}.chamfer");
            within(b.chamfer, (0.0, bounds::MAX_PART_SIZE_M), "m", &f, bad)?;
            Ok((s.clone(), board_pieces(b, part_name).map_err(geo)?))
        }
    }
}

#[cfg(test)]
mod tests;

/// Property tests of the task reader (issue 18 item 6): a task file with any span replaced
/// by arbitrary text is read or rejected, never a panic; an edited number is either
/// accepted or rejected with an error that names a field.
#[cfg(test)]
mod proptests;
