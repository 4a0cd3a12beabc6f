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

use super::urdf::UrdfError;
use super::{rotate_inertia_about_x, ArmModel, ControlDefaults, DhRow, LinkInertia};
use crate::math::{Joints, DOF};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Deserializer};

/// Reads a file that must be a regular file of at most `max_bytes` bytes. A device such as
/// `/dev/zero`, a FIFO or a directory is refused before anything is read (reading
/// `/dev/zero` never ends), and a file that grows past the limit while it is read is
/// refused too. The error is the operating system's, or `InvalidInput` saying which limit.
pub fn read_regular_file(path: &std::path::Path, max_bytes: u64) -> std::io::Result<Vec<u8>> {
    use std::io::{Error, ErrorKind, Read};
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(Error::new(
            ErrorKind::InvalidInput,
            "not a regular file (a directory, device or pipe)",
        ));
    }
    let too_big = |n: u64| {
        Error::new(
            ErrorKind::InvalidInput,
            format!("the file has {n} bytes or more, at most {max_bytes} are read"),
        )
    };
    if meta.len() > max_bytes {
        return Err(too_big(meta.len()));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)?
        .take(max_bytes + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
}

/// Largest arm model file (bytes).
pub const MAX_MODEL_FILE_BYTES: u64 = 16 << 20;

/// Serde helpers for fixed-length number lists in input files: the TOML deserializer fills
/// a `[f64; N]` from the first N entries and ignores the rest, so an 8-entry joint list
/// would be truncated silently. These read the whole list and reject any other length.
pub(crate) mod exact {
    use super::{Deserialize, Deserializer};
    use serde::de::Error;

    fn to_array<E: Error, const N: usize>(v: Vec<f64>) -> Result<[f64; N], E> {
        let n = v.len();
        <[f64; N]>::try_from(v)
            .map_err(|_| E::invalid_length(n, &format!("a list of exactly {N} numbers").as_str()))
    }

    /// Exactly `N` numbers.
    pub(crate) fn array<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<[f64; N], D::Error> {
        to_array(Vec::<f64>::deserialize(d)?)
    }

    /// Exactly `N` numbers when present (use with `#[serde(default)]`).
    pub(crate) fn option<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<Option<[f64; N]>, D::Error> {
        Option::<Vec<f64>>::deserialize(d)?
            .map(to_array)
            .transpose()
    }

    /// Exactly `R` rows of exactly `C` numbers.
    pub(crate) fn matrix<'de, D: Deserializer<'de>, const R: usize, const C: usize>(
        d: D,
    ) -> Result<[[f64; C]; R], D::Error> {
        let rows = Vec::<Vec<f64>>::deserialize(d)?;
        let n = rows.len();
        let rows = rows
            .into_iter()
            .map(to_array::<D::Error, C>)
            .collect::<Result<Vec<_>, _>>()?;
        <[[f64; C]; R]>::try_from(rows)
            .map_err(|_| D::Error::invalid_length(n, &format!("exactly {R} rows").as_str()))
    }
}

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
    /// A URDF document that is not a serial 7-DOF arm touchfit can read.
    #[error("URDF arm model {origin}: {error}")]
    Urdf {
        /// File name or other origin.
        origin: String,
        /// What is wrong, naming the joint or link (in the message, so not also a source:
        /// a chain printer would print it twice).
        error: UrdfError,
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
    #[serde(deserialize_with = "exact::array")]
    joint_min: [f64; DOF],
    #[serde(deserialize_with = "exact::array")]
    joint_max: [f64; DOF],
    #[serde(deserialize_with = "exact::array")]
    home: [f64; DOF],
    #[allow(dead_code)]
    d7_libbarrett: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileControl {
    #[serde(deserialize_with = "exact::array")]
    torque_limits: [f64; DOF],
    control_rate_hz: f64,
    position_error_max_m: f64,
    #[serde(deserialize_with = "exact::array")]
    kp: [f64; DOF],
    #[serde(deserialize_with = "exact::array")]
    ki: [f64; DOF],
    #[serde(deserialize_with = "exact::array")]
    kd: [f64; DOF],
    #[serde(deserialize_with = "exact::array")]
    torque_limits_libbarrett: [f64; DOF],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileDynamics {
    #[serde(deserialize_with = "exact::array")]
    joint_damping: [f64; DOF],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileLink {
    mass: f64,
    #[serde(deserialize_with = "exact::array")]
    com: [f64; 3],
    #[serde(deserialize_with = "exact::matrix")]
    inertia: [[f64; 3]; 3],
    inertial_frame_rot_x: Option<f64>,
}

/// Longest DH length `a` or `d` (m): an arm that reaches across a robot cell, no further
/// (a 1e308 m link overflows every pose).
pub const MAX_DH_LENGTH_M: f64 = 10.0;

/// Heaviest link (kg): the WAM's heaviest is 10.8 kg; far beyond this gravity torques stop
/// meaning anything (a 1e308 kg link gives infinite ones).
pub const MAX_LINK_MASS_KG: f64 = 1000.0;

/// Range of `control.control_rate_hz`: 1 Hz to 100 kHz (the WAM runs at 500 Hz).
pub const CONTROL_RATE_HZ: (f64, f64) = (1.0, 1e5);

pub(super) fn parse(text: &str, origin: &str) -> Result<ArmModel, ModelError> {
    let f: FileModel = toml::from_str(text).map_err(|e| ModelError::Parse {
        origin: origin.to_string(),
        message: e.to_string().trim().replace('\n', " "),
    })?;
    let check = Check { origin };
    let dh = check.dh_table(&f.kinematics)?;
    check.joint_ranges(&f.kinematics)?;
    // `home` is not checked against the limits: the WAM's libbarrett home rests on the
    // elbow stop at q4 = 3.14, just past Table 2's 3.1.
    let control = check.control(&f.control)?;
    let joint_damping = check.joint_damping(f.dynamics.as_ref())?;
    let links = check.links(&f.links)?;
    Ok(ArmModel {
        name: f.name.unwrap_or_else(|| origin.to_string()),
        dh,
        joint_min: Joints::from_row_slice(&f.kinematics.joint_min),
        joint_max: Joints::from_row_slice(&f.kinematics.joint_max),
        home: Joints::from_row_slice(&f.kinematics.home),
        links,
        joint_damping,
        control,
    })
}

/// The validation of one file, stage by stage; errors name the file and the field.
struct Check<'a> {
    origin: &'a str,
}

impl Check<'_> {
    fn invalid(&self, field: String, message: String) -> ModelError {
        ModelError::Invalid {
            origin: self.origin.to_string(),
            field,
            message,
        }
    }

    fn finite(&self, field: String, vals: &[f64]) -> Result<(), ModelError> {
        match vals.iter().position(|v| !v.is_finite()) {
            Some(i) => Err(self.invalid(format!("{field}[{i}]"), "not a finite number".into())),
            None => Ok(()),
        }
    }

    /// Finite and not negative, element by element.
    fn non_negative(&self, name: &str, vals: &[f64]) -> Result<(), ModelError> {
        self.finite(name.into(), vals)?;
        if let Some(i) = vals.iter().position(|v| *v < 0.0) {
            return Err(self.invalid(format!("{name}[{i}]"), "must not be negative".into()));
        }
        Ok(())
    }

    /// Seven DH rows of three or four finite numbers (Eq. 14).
    fn dh_table(&self, k: &FileKinematics) -> Result<[DhRow; DOF], ModelError> {
        if k.dh.len() != DOF {
            return Err(self.invalid(
                "kinematics.dh".into(),
                format!("needs {DOF} rows, found {}", k.dh.len()),
            ));
        }
        let mut dh = [DhRow {
            a: 0.0,
            alpha: 0.0,
            d: 0.0,
            theta_offset: 0.0,
        }; DOF];
        for (i, row) in k.dh.iter().enumerate() {
            if row.len() != 3 && row.len() != 4 {
                return Err(self.invalid(
                    format!("kinematics.dh[{i}]"),
                    format!(
                        "needs [a, alpha, d] or [a, alpha, d, theta_offset], found {} numbers",
                        row.len()
                    ),
                ));
            }
            self.finite(format!("kinematics.dh[{i}]"), row)?;
            if let Some(k) = [0, 2].into_iter().find(|&k| row[k].abs() > MAX_DH_LENGTH_M) {
                return Err(self.invalid(
                    format!("kinematics.dh[{i}][{k}]"),
                    format!(
                        "a link length of {:e} m is beyond {MAX_DH_LENGTH_M} m",
                        row[k]
                    ),
                ));
            }
            dh[i] = DhRow {
                a: row[0],
                alpha: row[1],
                d: row[2],
                theta_offset: row.get(3).copied().unwrap_or(0.0),
            };
        }
        Ok(dh)
    }

    /// Finite joint ranges, each lower limit below its upper limit; a finite home.
    fn joint_ranges(&self, k: &FileKinematics) -> Result<(), ModelError> {
        self.finite("kinematics.joint_min".into(), &k.joint_min)?;
        self.finite("kinematics.joint_max".into(), &k.joint_max)?;
        self.finite("kinematics.home".into(), &k.home)?;
        for i in 0..DOF {
            if k.joint_min[i] >= k.joint_max[i] {
                return Err(self.invalid(
                    format!("kinematics.joint_min[{i}]"),
                    format!(
                        "lower limit {} is not below the upper limit {}",
                        k.joint_min[i], k.joint_max[i]
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Gains and torque limits not negative; a positive rate and error threshold.
    fn control(&self, c: &FileControl) -> Result<ControlDefaults, ModelError> {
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
            self.non_negative(name, vals)?;
        }
        if !(CONTROL_RATE_HZ.0..=CONTROL_RATE_HZ.1).contains(&c.control_rate_hz) {
            return Err(self.invalid(
                "control.control_rate_hz".into(),
                format!(
                    "must be in [{}, {:e}] Hz, found {:e}",
                    CONTROL_RATE_HZ.0, CONTROL_RATE_HZ.1, c.control_rate_hz
                ),
            ));
        }
        if !(c.position_error_max_m.is_finite() && c.position_error_max_m > 0.0) {
            return Err(self.invalid(
                "control.position_error_max_m".into(),
                "must be a positive number".into(),
            ));
        }
        Ok(ControlDefaults {
            kp: Joints::from_row_slice(&c.kp),
            ki: Joints::from_row_slice(&c.ki),
            kd: Joints::from_row_slice(&c.kd),
            torque_limits: Joints::from_row_slice(&c.torque_limits),
            torque_limits_libbarrett: Joints::from_row_slice(&c.torque_limits_libbarrett),
            control_rate_hz: c.control_rate_hz,
            position_error_max_m: c.position_error_max_m,
        })
    }

    /// The optional joint damping (zero without a `[dynamics]` table).
    fn joint_damping(&self, d: Option<&FileDynamics>) -> Result<Joints, ModelError> {
        match d {
            Some(d) => {
                self.non_negative("dynamics.joint_damping", &d.joint_damping)?;
                Ok(Joints::from_row_slice(&d.joint_damping))
            }
            None => Ok(Joints::zeros()),
        }
    }

    /// Seven `[[links]]` tables.
    fn links(&self, file_links: &[FileLink]) -> Result<[LinkInertia; DOF], ModelError> {
        if file_links.len() != DOF {
            return Err(self.invalid(
                "links".into(),
                format!("needs {DOF} [[links]] tables, found {}", file_links.len()),
            ));
        }
        let mut links = [LinkInertia {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        }; DOF];
        for (i, l) in file_links.iter().enumerate() {
            links[i] = self.link(i, l)?;
        }
        Ok(links)
    }

    /// One link: a positive mass, a finite centre of mass, a symmetric positive definite
    /// inertia, turned into the DH frame if the file gives it in a rotated one.
    fn link(&self, i: usize, l: &FileLink) -> Result<LinkInertia, ModelError> {
        if !(l.mass.is_finite() && l.mass > 0.0) {
            return Err(self.invalid(
                format!("links[{i}].mass"),
                format!("{} is not a positive mass", l.mass),
            ));
        }
        if l.mass > MAX_LINK_MASS_KG {
            return Err(self.invalid(
                format!("links[{i}].mass"),
                format!("{:e} kg is above {MAX_LINK_MASS_KG} kg", l.mass),
            ));
        }
        self.finite(format!("links[{i}].com"), &l.com)?;
        let flat: Vec<f64> = l.inertia.iter().flatten().copied().collect();
        self.finite(format!("links[{i}].inertia"), &flat)?;
        let inertia = Matrix3::from_row_slice(&flat);
        if (inertia - inertia.transpose()).abs().max() > 1e-9 * inertia.abs().max().max(1e-12) {
            return Err(self.invalid(format!("links[{i}].inertia"), "is not symmetric".into()));
        }
        let eig = inertia.symmetric_eigenvalues();
        if eig.iter().any(|&e| e <= 0.0) {
            return Err(self.invalid(
                format!("links[{i}].inertia"),
                format!("is not positive definite (eigenvalues {eig:?})"),
            ));
        }
        let link = LinkInertia {
            mass: l.mass,
            com: Vector3::from(l.com),
            inertia,
        };
        match l.inertial_frame_rot_x {
            Some(angle) if !angle.is_finite() => Err(self.invalid(
                format!("links[{i}].inertial_frame_rot_x"),
                "not a finite number".into(),
            )),
            Some(angle) => Ok(rotate_inertia_about_x(link, angle)),
            None => Ok(link),
        }
    }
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
