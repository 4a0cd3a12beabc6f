//! `touchfit convert`: a Cartesian path file to a timed, singularity-free joint trajectory
//! (dissertation 3.2). The file schema is documented in docs/path.md.

use crate::args::load_model;
use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use serde_json::{json, Map, Value};
use std::path::PathBuf;
use touchfit::task::bounds;
use touchfit::{
    kinematics::WamIk,
    math::{pose_from_row_major, Joints, Pose, DOF},
    path::{
        convert_path, time_knots, CartesianPath, ConvertOptions, Goal, JointSpline, SpeedLimits,
    },
};

/// Arguments of `touchfit convert`.
#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// Path file (JSON): {"knots": [[16 numbers, row-major], ...], "max_linear_speed": m/s,
    /// "max_angular_speed": rad/s, "max_joint_speed": rad/s, optional "goal_joints": [7]}.
    pub path: PathBuf,
    /// Arm model file (TOML); the WAM by default.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Print JSON: {"valid_from", "singularity": null or {"between": [i, j], "reason"},
    /// "duration_s", "knots": [{"t", "joints"}, ...]}.
    #[arg(long)]
    pub json: bool,
}

/// A parsed path file.
#[derive(Debug)]
pub struct PathFile {
    /// Knot poses x_we.
    pub knots: Vec<Pose>,
    /// Speed limits.
    pub limits: SpeedLimits,
    /// The caller's goal configuration, if any.
    pub goal_joints: Option<Joints>,
}

const FIELDS: [&str; 5] = [
    "knots",
    "max_linear_speed",
    "max_angular_speed",
    "max_joint_speed",
    "goal_joints",
];

/// A speed field within `range` (the task file's bounds, touchfit::task::bounds): a path
/// timed at 1e-300 m/s would give knot times near 1e300 s, one at 1e308 m/s an infinite
/// Eq. 31 ratio.
fn speed_field(obj: &Map<String, Value>, name: &str, range: (f64, f64)) -> Result<f64> {
    let x = positive_field(obj, name)?;
    if !(range.0..=range.1).contains(&x) {
        bail!(
            "field \"{name}\" must be in [{:e}, {:e}], found {x:e}",
            range.0,
            range.1
        );
    }
    Ok(x)
}

fn positive_field(obj: &Map<String, Value>, name: &str) -> Result<f64> {
    let v = obj
        .get(name)
        .ok_or_else(|| anyhow!("missing field \"{name}\""))?;
    let x = v
        .as_f64()
        .ok_or_else(|| anyhow!("field \"{name}\" must be a number, found {v}"))?;
    if !(x.is_finite() && x > 0.0) {
        bail!("field \"{name}\" must be a positive number, found {x}");
    }
    Ok(x)
}

fn numbers(v: &Value, what: &str) -> Result<Vec<f64>> {
    let arr = v
        .as_array()
        .ok_or_else(|| anyhow!("{what} must be an array of numbers"))?;
    arr.iter()
        .enumerate()
        .map(|(i, x)| {
            x.as_f64()
                .ok_or_else(|| anyhow!("{what}: entry {i} is not a number ({x})"))
        })
        .collect()
}

/// Parses a path file's text; errors name the field or the knot (0-based index).
pub fn parse_path_file(text: &str) -> Result<PathFile> {
    let v: Value = serde_json::from_str(text).context("not valid JSON")?;
    let obj = v
        .as_object()
        .ok_or_else(|| anyhow!("the path file must be a JSON object"))?;
    if let Some(k) = obj.keys().find(|k| !FIELDS.contains(&k.as_str())) {
        bail!("unknown field \"{k}\" (expected one of {FIELDS:?})");
    }
    let knots_v = obj
        .get("knots")
        .ok_or_else(|| anyhow!("missing field \"knots\""))?;
    let arr = knots_v
        .as_array()
        .ok_or_else(|| anyhow!("field \"knots\" must be an array of 16-number arrays"))?;
    if arr.is_empty() {
        bail!("field \"knots\" is empty: a path needs at least one knot");
    }
    let knots = arr
        .iter()
        .enumerate()
        .map(|(i, k)| {
            let what = format!("knot {i}");
            let m = numbers(k, &what)?;
            let x = pose_from_row_major(&m, 1e-6).with_context(|| what.clone())?;
            let far = x.translation.vector.amax();
            if far > bounds::MAX_COORDINATE_M {
                bail!(
                    "{what}: translation {far:e} m is beyond {} m (a robot cell)",
                    bounds::MAX_COORDINATE_M
                );
            }
            Ok(x)
        })
        .collect::<Result<Vec<Pose>>>()?;
    let limits = SpeedLimits::new(
        speed_field(obj, "max_linear_speed", bounds::LINEAR_SPEED_M_S)?,
        speed_field(obj, "max_angular_speed", bounds::ANGULAR_SPEED_RAD_S)?,
        speed_field(obj, "max_joint_speed", bounds::ANGULAR_SPEED_RAD_S)?,
    )?;
    let goal_joints = match obj.get("goal_joints") {
        None | Some(Value::Null) => None,
        Some(g) => {
            let q = numbers(g, "field \"goal_joints\"")?;
            if q.len() != DOF {
                bail!(
                    "field \"goal_joints\" needs {DOF} numbers, found {}",
                    q.len()
                );
            }
            Some(Joints::from_row_slice(&q))
        }
    };
    Ok(PathFile {
        knots,
        limits,
        goal_joints,
    })
}

/// Runs the command.
pub fn run(a: &ConvertArgs) -> Result<()> {
    let model = load_model(a.model.as_ref())?;
    let ik = WamIk::new(&model)?;
    let text = crate::args::read_input_text(&a.path)?;
    let file = parse_path_file(&text).with_context(|| a.path.display().to_string())?;
    let origin = a.path.display().to_string();
    let path = CartesianPath::from_knots(file.knots).with_context(|| origin.clone())?;
    let goal = match file.goal_joints {
        Some(q) => Goal::Joints(q),
        None => Goal::GraspPosture(model.clamp_to_limits(&model.home)),
    };
    let conv = convert_path(&model, &ik, &path, &goal, &ConvertOptions::default())
        .map_err(|e| match e {
            touchfit::path::PathError::GoalMismatch { .. }
            | touchfit::path::PathError::GoalOutsideLimits { .. } => {
                anyhow!("field \"goal_joints\": {e}")
            }
            e => anyhow!(e),
        })
        .with_context(|| origin.clone())?;
    let s = conv.valid_from;
    let timing = time_knots(&path.knots()[s..], &conv.joints, &file.limits)
        .with_context(|| origin.clone())?;
    // The spline may stretch segments to keep the joint and tool-plate speed limits between
    // the knots (see JointSpline::fit_with_cartesian); the knot times printed are the
    // spline's.
    let spline = JointSpline::fit_with_cartesian(&timing.knots, &model, &file.limits)
        .with_context(|| origin.clone())?;
    let knots: Vec<Value> = spline
        .times()
        .iter()
        .zip(spline.knots())
        .map(|(t, q)| json!({ "t": t, "joints": q.as_slice() }))
        .collect();
    let singularity = conv
        .singularity
        .map(|x| json!({ "between": [x.between.0, x.between.1], "reason": x.reason.as_str() }));
    if a.json {
        println!(
            "{}",
            json!({
                "valid_from": s,
                "singularity": singularity,
                "duration_s": spline.duration(),
                "knots": knots,
            })
        );
    } else {
        println!("path: {} knots, goal knot {}", path.len(), path.len() - 1);
        match conv.singularity {
            None => println!("converted whole: no singularity"),
            Some(x) => println!(
                "singularity ({}) between knots {} and {}: valid tail from knot {}",
                x.reason, x.between.0, x.between.1, s
            ),
        }
        println!(
            "duration {:.3} s (Eq. 31 c = {:.3}), {} joint knots, {} IK evaluations",
            spline.duration(),
            timing.c,
            spline.knots().len(),
            conv.ik_evaluations
        );
        let max = spline.max_speed();
        println!(
            "peak joint speeds (rad/s): {:.3?} (limit {})",
            max.as_slice(),
            file.limits.joint[0]
        );
        let (v, w) = spline.cartesian_peak(&model, 64);
        println!(
            "peak tool-plate speeds: {v:.4} m/s (limit {}), {w:.4} rad/s (limit {})",
            file.limits.linear, file.limits.angular
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(knots: &str, extra: &str) -> String {
        format!(
            "{{\"knots\": {knots}, \"max_linear_speed\": 0.05, \"max_angular_speed\": 0.3, \
             \"max_joint_speed\": 0.5{extra}}}"
        )
    }
    const ID: &str = "[1,0,0,0.5, 0,1,0,0, 0,0,1,0.3, 0,0,0,1]";

    #[test]
    fn parses_a_good_file() {
        let f = parse_path_file(&file(&format!("[{ID}, {ID}]"), "")).unwrap();
        assert_eq!(f.knots.len(), 2);
        assert_eq!(f.limits.joint, Joints::repeat(0.5));
        assert!(f.goal_joints.is_none());
        let f = parse_path_file(&file(
            &format!("[{ID}]"),
            ", \"goal_joints\": [0,1,0,1,0,0,0]",
        ))
        .unwrap();
        assert_eq!(f.goal_joints.unwrap()[1], 1.0);
    }

    #[test]
    fn errors_name_the_field_or_knot() {
        let err = |t: &str| format!("{:#}", parse_path_file(t).unwrap_err());
        assert!(err("{").contains("JSON"));
        assert!(err("[]").contains("object"));
        let e = err(&file(&format!("[{ID}, [1,2,3]]"), ""));
        assert!(e.contains("knot 1") && e.contains("16"), "{e}");
        let e = err(&file(
            &format!("[{ID}, [1,0,0,0, 0,1,0,0, 0,0,2,0, 0,0,0,1]]"),
            "",
        ));
        assert!(e.contains("knot 1") && e.contains("rotation"), "{e}");
        let e = err(&file(
            &format!("[{ID}, [1,0,0,\"x\", 0,1,0,0, 0,0,1,0, 0,0,0,1]]"),
            "",
        ));
        assert!(e.contains("knot 1") && e.contains("entry 3"), "{e}");
        let e = err(&file("[]", ""));
        assert!(e.contains("knots") && e.contains("empty"), "{e}");
        let e = err(&format!(
            "{{\"knots\": [{ID}], \"max_linear_speed\": 0.1, \"max_angular_speed\": 0.1}}"
        ));
        assert!(e.contains("max_joint_speed"), "{e}");
        let e = err(&file(&format!("[{ID}]"), ", \"max_joint_sped\": 1"));
        assert!(
            e.contains("unknown field") && e.contains("max_joint_sped"),
            "{e}"
        );
        let e = err(&file(&format!("[{ID}]"), ", \"goal_joints\": [1,2]"));
        assert!(e.contains("goal_joints") && e.contains("7"), "{e}");
        let e = err(&file(&format!("[{ID}]"), "").replace("0.05", "-1"));
        assert!(
            e.contains("max_linear_speed") && e.contains("positive"),
            "{e}"
        );
    }
}
