//! The arm model file format (TOML) and its validation.
//!
//! Fields (see `data/wam7.toml` for a complete, commented example):
//! - `name` (optional string)
//! - `[kinematics]`: `dh` = 7 rows `[a, alpha, d]` or `[a, alpha, d, theta_offset]`;
//!   `joint_min`, `joint_max`, `home` (7 numbers each); `d7_libbarrett` (optional, unused).
//! - `[control]`: `kp`, `ki`, `kd`, `torque_limits`,
//!   `torque_limits_libbarrett` (7 numbers each), `control_rate_hz`,
//!   `position_error_max_m`.
//! - `[dynamics]` (optional): `joint_damping` (7 numbers, N m s / rad; default 0).
//! - `[[links]]` x 7: `mass`, `com` (3), `inertia` (3x3 about the centre of mass), and
//!   optionally `inertial_frame_rot_x` (rad) when the inertial data are given in the DH frame
//!   turned about its x axis.

use super::{rotate_inertia_about_x, ArmModel, ControlDefaults, DhRow, LinkInertia};
use crate::math::{Joints, DOF};
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;

/// Problems loading or using an arm model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read.
    #[error("cannot read arm model {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The TOML is malformed or a field has the wrong type or count.
    #[error("arm model {origin}: {message}")]
    Parse {
        /// File name or other origin.
        origin: String,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A value is out of its valid range.
    #[error("arm model {origin}: field `{field}`: {message}")]
    Invalid {
        /// File name or other origin.
        origin: String,
        /// The offending field, e.g. `links[3].mass`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A joint value outside its limits.
    #[error("joint {joint} = {value} is outside its limits [{min}, {max}]")]
    JointLimit {
        /// Joint number, 1-based.
        joint: usize,
        /// The value.
        value: f64,
        /// Lower limit.
        min: f64,
        /// Upper limit.
        max: f64,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileModel {
    name: Option<String>,
    kinematics: FileKinematics,
    control: FileControl,
    dynamics: Option<FileDynamics>,
    links: Vec<FileLink>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileKinematics {
    dh: Vec<Vec<f64>>,
    joint_min: [f64; DOF],
    joint_max: [f64; DOF],
    home: [f64; DOF],
    #[allow(dead_code)]
    d7_libbarrett: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileControl {
    torque_limits: [f64; DOF],
    control_rate_hz: f64,
    position_error_max_m: f64,
    kp: [f64; DOF],
    ki: [f64; DOF],
    kd: [f64; DOF],
    torque_limits_libbarrett: [f64; DOF],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileDynamics {
    joint_damping: [f64; DOF],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileLink {
    mass: f64,
    com: [f64; 3],
    inertia: [[f64; 3]; 3],
    inertial_frame_rot_x: Option<f64>,
}

pub(super) fn parse(text: &str, origin: &str) -> Result<ArmModel, ModelError> {
    let f: FileModel = toml::from_str(text).map_err(|e| ModelError::Parse {
        origin: origin.to_string(),
        message: e.to_string().trim().replace('\n', " "),
    })?;
    let invalid = |field: String, message: String| ModelError::Invalid {
        origin: origin.to_string(),
        field,
        message,
    };
    let finite = |field: String, vals: &[f64]| -> Result<(), ModelError> {
        match vals.iter().position(|v| !v.is_finite()) {
            Some(i) => Err(invalid(
                format!("{field}[{i}]"),
                "not a finite number".into(),
            )),
            None => Ok(()),
        }
    };

    if f.kinematics.dh.len() != DOF {
        return Err(invalid(
            "kinematics.dh".into(),
            format!("needs {DOF} rows, found {}", f.kinematics.dh.len()),
        ));
    }
    let mut dh = [DhRow {
        a: 0.0,
        alpha: 0.0,
        d: 0.0,
        theta_offset: 0.0,
    }; DOF];
    for (i, row) in f.kinematics.dh.iter().enumerate() {
        if row.len() != 3 && row.len() != 4 {
            return Err(invalid(
                format!("kinematics.dh[{i}]"),
                format!(
                    "needs [a, alpha, d] or [a, alpha, d, theta_offset], found {} numbers",
                    row.len()
                ),
            ));
        }
        finite(format!("kinematics.dh[{i}]"), row)?;
        dh[i] = DhRow {
            a: row[0],
            alpha: row[1],
            d: row[2],
            theta_offset: row.get(3).copied().unwrap_or(0.0),
        };
    }
    finite("kinematics.joint_min".into(), &f.kinematics.joint_min)?;
    finite("kinematics.joint_max".into(), &f.kinematics.joint_max)?;
    finite("kinematics.home".into(), &f.kinematics.home)?;
    for i in 0..DOF {
        if f.kinematics.joint_min[i] >= f.kinematics.joint_max[i] {
            return Err(invalid(
                format!("kinematics.joint_min[{i}]"),
                format!(
                    "lower limit {} is not below the upper limit {}",
                    f.kinematics.joint_min[i], f.kinematics.joint_max[i]
                ),
            ));
        }
    }
    // `home` is not checked against the limits: the WAM's libbarrett home rests on the
    // elbow stop at q4 = 3.14, just past Table 2's 3.1.

    let c = &f.control;
    for (name, vals) in [
        ("control.kp", &c.kp),
        ("control.ki", &c.ki),
        ("control.kd", &c.kd),
        ("control.torque_limits", &c.torque_limits),
        (
            "control.torque_limits_libbarrett",
            &c.torque_limits_libbarrett,
        ),
    ] {
        finite(name.into(), vals)?;
        if let Some(i) = vals.iter().position(|v| *v < 0.0) {
            return Err(invalid(
                format!("{name}[{i}]"),
                "must not be negative".into(),
            ));
        }
    }
    if !(c.control_rate_hz.is_finite() && c.control_rate_hz > 0.0) {
        return Err(invalid(
            "control.control_rate_hz".into(),
            "must be a positive number".into(),
        ));
    }
    if !(c.position_error_max_m.is_finite() && c.position_error_max_m > 0.0) {
        return Err(invalid(
            "control.position_error_max_m".into(),
            "must be a positive number".into(),
        ));
    }

    let joint_damping = match &f.dynamics {
        Some(d) => {
            finite("dynamics.joint_damping".into(), &d.joint_damping)?;
            if let Some(i) = d.joint_damping.iter().position(|v| *v < 0.0) {
                return Err(invalid(
                    format!("dynamics.joint_damping[{i}]"),
                    "must not be negative".into(),
                ));
            }
            Joints::from_row_slice(&d.joint_damping)
        }
        None => Joints::zeros(),
    };

    if f.links.len() != DOF {
        return Err(invalid(
            "links".into(),
            format!("needs {DOF} [[links]] tables, found {}", f.links.len()),
        ));
    }
    let mut links = [LinkInertia {
        mass: 0.0,
        com: Vector3::zeros(),
        inertia: Matrix3::zeros(),
    }; DOF];
    for (i, l) in f.links.iter().enumerate() {
        if !(l.mass.is_finite() && l.mass > 0.0) {
            return Err(invalid(
                format!("links[{i}].mass"),
                format!("{} is not a positive mass", l.mass),
            ));
        }
        finite(format!("links[{i}].com"), &l.com)?;
        let flat: Vec<f64> = l.inertia.iter().flatten().copied().collect();
        finite(format!("links[{i}].inertia"), &flat)?;
        let inertia = Matrix3::from_row_slice(&flat);
        if (inertia - inertia.transpose()).abs().max() > 1e-9 * inertia.abs().max().max(1e-12) {
            return Err(invalid(
                format!("links[{i}].inertia"),
                "is not symmetric".into(),
            ));
        }
        let eig = inertia.symmetric_eigenvalues();
        if eig.iter().any(|&e| e <= 0.0) {
            return Err(invalid(
                format!("links[{i}].inertia"),
                format!("is not positive definite (eigenvalues {eig:?})"),
            ));
        }
        let mut link = LinkInertia {
            mass: l.mass,
            com: Vector3::from(l.com),
            inertia,
        };
        if let Some(angle) = l.inertial_frame_rot_x {
            if !angle.is_finite() {
                return Err(invalid(
                    format!("links[{i}].inertial_frame_rot_x"),
                    "not a finite number".into(),
                ));
            }
            link = rotate_inertia_about_x(link, angle);
        }
        links[i] = link;
    }

    Ok(ArmModel {
        name: f.name.unwrap_or_else(|| origin.to_string()),
        dh,
        joint_min: Joints::from_row_slice(&f.kinematics.joint_min),
        joint_max: Joints::from_row_slice(&f.kinematics.joint_max),
        home: Joints::from_row_slice(&f.kinematics.home),
        links,
        joint_damping,
        control: ControlDefaults {
            kp: Joints::from_row_slice(&c.kp),
            ki: Joints::from_row_slice(&c.ki),
            kd: Joints::from_row_slice(&c.kd),
            torque_limits: Joints::from_row_slice(&c.torque_limits),
            torque_limits_libbarrett: Joints::from_row_slice(&c.torque_limits_libbarrett),
            control_rate_hz: c.control_rate_hz,
            position_error_max_m: c.position_error_max_m,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::WAM7_TOML;

    fn err(text: &str) -> String {
        parse(text, "test.toml").unwrap_err().to_string()
    }

    #[test]
    fn malformed_files_name_the_field() {
        let e = err(&WAM7_TOML.replace("mass = 3.8749", "mass = -3.8749"));
        assert!(e.contains("links[1].mass"), "{e}");
        let e = err(&WAM7_TOML.replace("home = [0.0, -1.9,", "home = [0.0, nan,"));
        assert!(e.contains("kinematics.home[1]"), "{e}");
        let e = err(&WAM7_TOML.replace("joint_min = [-2.6, -2.0,", "joint_min = [-2.6, 2.0,"));
        assert!(e.contains("kinematics.joint_min[1]"), "{e}");
        let e = err(&WAM7_TOML.replace("control_rate_hz = 500.0", "control_rate_hz = 0.0"));
        assert!(e.contains("control_rate_hz"), "{e}");
        let e = err(&WAM7_TOML.replace("kp = [900.0,", "kpp = [900.0,"));
        assert!(e.contains("kpp") || e.contains("kp"), "{e}");
        let e = err(&WAM7_TOML.replace("[ 0.0,     0.0,                 0.06 ],", ""));
        assert!(e.contains("kinematics.dh"), "{e}");
        let e = err("not toml [");
        assert!(e.contains("test.toml"), "{e}");
        let e = err(&WAM7_TOML.replace(
            "inertia = [[0.00003911, 0.00000019, 0.0]",
            "inertia = [[-0.00003911, 0.00000019, 0.0]",
        ));
        assert!(e.contains("links[6].inertia"), "{e}");
    }

    #[test]
    fn optional_dynamics_section_is_read() {
        let text = format!(
            "{WAM7_TOML}\n[dynamics]\njoint_damping = [1.0, 2.0, 0.5, 0.5, 0.1, 0.1, 0.05]\n"
        );
        let m = parse(&text, "x").unwrap();
        assert_eq!(m.joint_damping[1], 2.0);
        let e = err(&format!(
            "{WAM7_TOML}\n[dynamics]\njoint_damping = [1.0, -2.0, 0.5, 0.5, 0.1, 0.1, 0.05]\n"
        ));
        assert!(e.contains("dynamics.joint_damping[1]"), "{e}");
    }
}
