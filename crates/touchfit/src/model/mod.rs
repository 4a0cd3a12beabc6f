//! The immutable arm model (dissertation 2.2, 2.3, Appendix A.1): DH table (Eq. 14), joint
//! limits (Table 2), home, link inertial data and the controller defaults.
//!
//! An [`ArmModel`] is data only: every algorithm takes `&ArmModel` plus whatever state it
//! needs. The Barrett WAM ships with the crate ([`ArmModel::wam`]); another 7-DOF arm is a
//! TOML file with the same fields ([`ArmModel::from_toml_str`]) or a URDF file
//! ([`ArmModel::from_urdf_str`], converted to the DH table; [`ArmModel::to_urdf`] writes one).

mod file;
mod urdf;
mod urdf_export;
pub(crate) use file::exact;
pub use file::{read_regular_file, MAX_MODEL_FILE_BYTES};

use crate::math::{Joints, DOF};
use nalgebra::{Matrix3, Rotation3, Vector3};
use std::path::Path;

pub use file::ModelError;
pub use urdf::{UrdfError, DH_TOL};
pub use urdf_export::UrdfExportOptions;

/// The WAM model file, embedded so that [`ArmModel::wam`] needs no file system.
pub const WAM7_TOML: &str = include_str!("../../data/wam7.toml");

/// One row of a standard (distal) Denavit-Hartenberg table (Eq. 14):
/// `T_i = Rot_z(theta_i + theta_offset) * Trans_z(d) * Trans_x(a) * Rot_x(alpha)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhRow {
    /// Link length along x_i (m).
    pub a: f64,
    /// Link twist about x_i (rad).
    pub alpha: f64,
    /// Link offset along z_{i-1} (m).
    pub d: f64,
    /// Constant added to the joint angle (rad); 0 for the WAM.
    pub theta_offset: f64,
}

/// Inertial data of one link, expressed in that link's DH frame i.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkInertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in frame i (m).
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, axes of frame i (kg m^2).
    pub inertia: Matrix3<f64>,
}

/// Controller figures that belong to the arm (Chapter 5, libbarrett defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlDefaults {
    /// Joint PID proportional gains (N m / rad).
    pub kp: Joints,
    /// Joint PID integral gains (N m / (rad s)).
    pub ki: Joints,
    /// Joint PID derivative gains (N m s / rad).
    pub kd: Joints,
    /// The joint torque limits (PID output saturation `w` of Eq. 17) used in the
    /// dissertation's experiments (N m): 10 15 5 5 1 2 1. A task's default
    /// `torque_limits`.
    pub torque_limits: Joints,
    /// libbarrett's default joint torque limits (N m): 25 20 15 15 5 5 5.
    pub torque_limits_libbarrett: Joints,
    /// Control loop rate (Hz); 500 Hz on the WAM.
    pub control_rate_hz: f64,
    /// End-effector position-error threshold that stops a move (Eq. 32), metres.
    pub position_error_max_m: f64,
}

/// An immutable model of a 7-DOF serial arm with revolute joints.
///
/// The world frame is the base frame (for the WAM: the shoulder, where the axes of joints
/// 1-3 intersect). Frame i is attached to link i, after joint i; frame 7 is the tool plate
/// (the end-effector frame `e`).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmModel {
    /// A human-readable name.
    pub name: String,
    /// DH rows, joint 1 first.
    pub dh: [DhRow; DOF],
    /// Lower joint limits (rad).
    pub joint_min: Joints,
    /// Upper joint limits (rad).
    pub joint_max: Joints,
    /// The home (rest) configuration (rad). Not required to be inside the limits: the WAM's
    /// rests on the elbow stop at q4 = 3.14, past Table 2's 3.1.
    pub home: Joints,
    /// Link inertial data, link 1 first.
    pub links: [LinkInertia; DOF],
    /// Viscous joint damping of the physical arm (N m s / rad), used by simulators.
    pub joint_damping: Joints,
    /// Controller defaults.
    pub control: ControlDefaults,
}

/// A model file's text: a regular file of at most [`MAX_MODEL_FILE_BYTES`], UTF-8.
fn read_model_text(path: &Path) -> Result<String, ModelError> {
    let io = |message: String| ModelError::Io {
        path: path.display().to_string(),
        message,
    };
    let bytes = read_regular_file(path, MAX_MODEL_FILE_BYTES).map_err(|e| io(e.to_string()))?;
    String::from_utf8(bytes).map_err(|_| io("not UTF-8 text".into()))
}

impl ArmModel {
    /// The 7-DOF Barrett WAM with wrist: Table 1, Table 2, libbarrett's "wam7w" inertias.
    ///
    /// # Example
    /// ```
    /// let wam = touchfit::model::ArmModel::wam();
    /// assert_eq!(wam.dh[2].d, 0.55);
    /// ```
    #[must_use]
    pub fn wam() -> ArmModel {
        // The embedded file is part of the crate and covered by tests; failing to parse it is
        // a build defect, not a user error.
        Self::from_toml_str(WAM7_TOML, "wam7.toml (embedded)")
            .expect("the embedded WAM model file is valid")
    }

    /// Parses a model from TOML text; `origin` names the source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<ArmModel, ModelError> {
        file::parse(text, origin)
    }

    /// Reads a model from a TOML file.
    pub fn from_toml_file(path: impl AsRef<Path>) -> Result<ArmModel, ModelError> {
        let path = path.as_ref();
        Self::from_toml_str(&read_model_text(path)?, &path.display().to_string())
    }

    /// Parses a model from URDF text (a serial chain with 7 revolute joints; see
    /// docs/urdf.md for what is read and how); `origin` names the source in errors.
    ///
    /// The chain is converted to the standard DH table of Eq. 14 with the root link's frame
    /// as the world frame and the chain's last link as the tool plate; the link inertias are
    /// moved into the DH frames. URDF has no controller gains: those of the WAM are kept,
    /// and both torque-limit sets become the joints' `<limit effort>`.
    ///
    /// # Example
    /// ```
    /// use touchfit::model::{ArmModel, UrdfExportOptions};
    /// let wam = ArmModel::wam();
    /// let opts = UrdfExportOptions { link_radii: [0.05; 7], velocity_limits: None };
    /// let back = ArmModel::from_urdf_str(&wam.to_urdf(&opts), "wam.urdf").unwrap();
    /// // The same DH table to rounding: l1 = 0.55 comes back through products of frames.
    /// assert!((back.dh[2].d - 0.55).abs() < 1e-15);
    /// assert_eq!(back.dh[3].alpha, wam.dh[3].alpha);
    /// ```
    pub fn from_urdf_str(text: &str, origin: &str) -> Result<ArmModel, ModelError> {
        urdf::parse(text, origin)
    }

    /// Reads a model from a URDF file ([`ArmModel::from_urdf_str`]).
    pub fn from_urdf(path: impl AsRef<Path>) -> Result<ArmModel, ModelError> {
        let path = path.as_ref();
        Self::from_urdf_str(&read_model_text(path)?, &path.display().to_string())
    }

    /// Reads a model file: URDF if its name ends in `.urdf` (any case), TOML otherwise.
    pub fn from_file(path: impl AsRef<Path>) -> Result<ArmModel, ModelError> {
        let path = path.as_ref();
        let is_urdf = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
        if is_urdf {
            Self::from_urdf(path)
        } else {
            Self::from_toml_file(path)
        }
    }

    /// The model as a URDF document: links, joints (origins from the DH rows), limits,
    /// damping, inertias, the tool plate on a fixed joint, and collision shapes of the radii
    /// in `opts` (the simulator's capsules as cylinders and spheres). See docs/urdf.md.
    #[must_use]
    pub fn to_urdf(&self, opts: &UrdfExportOptions) -> String {
        urdf_export::write(self, opts)
    }

    /// Whether every joint is inside its limits (inclusive).
    #[must_use]
    pub fn within_limits(&self, q: &Joints) -> bool {
        (0..DOF).all(|i| q[i] >= self.joint_min[i] && q[i] <= self.joint_max[i])
    }

    /// The first joint outside its limits, if any.
    pub fn check_limits(&self, q: &Joints) -> Result<(), ModelError> {
        for i in 0..DOF {
            if !q[i].is_finite() || q[i] < self.joint_min[i] || q[i] > self.joint_max[i] {
                return Err(ModelError::JointLimit {
                    joint: i + 1,
                    value: q[i],
                    min: self.joint_min[i],
                    max: self.joint_max[i],
                });
            }
        }
        Ok(())
    }

    /// `q` with each joint clamped into its limits.
    #[must_use]
    pub fn clamp_to_limits(&self, q: &Joints) -> Joints {
        Joints::from_fn(|i, _| q[i].clamp(self.joint_min[i], self.joint_max[i]))
    }

    /// Total mass of the links (kg).
    #[must_use]
    pub fn total_mass(&self) -> f64 {
        self.links.iter().map(|l| l.mass).sum()
    }
}

/// Rotates inertial data given in a frame turned by `angle` about x into the unturned frame.
pub(crate) fn rotate_inertia_about_x(link: LinkInertia, angle: f64) -> LinkInertia {
    let r = Rotation3::from_axis_angle(&Vector3::x_axis(), angle);
    LinkInertia {
        mass: link.mass,
        com: r * link.com,
        inertia: r.matrix() * link.inertia * r.matrix().transpose(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wam_figures_match_table_1_and_2() {
        let m = ArmModel::wam();
        // Table 1: l1 = 0.55, l2 = 0.30, l3 = 0.06, k = 0.045.
        assert_eq!(m.dh[2].d, 0.55);
        assert_eq!(m.dh[4].d, 0.30);
        assert_eq!(m.dh[6].d, 0.06);
        assert_eq!(m.dh[2].a, 0.045);
        assert_eq!(m.dh[3].a, -0.045);
        assert_eq!(m.joint_min[4], -4.8);
        assert_eq!(m.joint_max[3], 3.1);
        assert_eq!(m.control.torque_limits[1], 15.0);
        assert_eq!(m.control.control_rate_hz, 500.0);
        // libbarrett wam7w link masses sum to 19.4588 kg.
        assert!(
            (m.total_mass() - 19.4588).abs() < 1e-3,
            "{}",
            m.total_mass()
        );
        // libbarrett's home rests on the elbow stop, just past Table 2's 3.1.
        assert!(m.home[3] > m.joint_max[3] && m.home[3] < std::f64::consts::PI);
    }

    #[test]
    fn shared_figures_file_loads_too() {
        // The figures file the project was started from loads without the touchfit extras.
        let text = include_str!("../../data/wam7.toml");
        let m = ArmModel::from_toml_str(text, "x").unwrap();
        assert_eq!(m.name, "Barrett WAM 7-DOF (wam7w)");
    }

    #[test]
    fn link7_inertia_is_rotated_into_frame_7() {
        let m = ArmModel::wam();
        // libbarrett com z = -3.35 mm becomes +y after turning by -pi/2 about x... checked
        // against the rotation directly.
        let raw = Vector3::new(0.00014836, 0.00007252, -0.00335185);
        let r = Rotation3::from_axis_angle(&Vector3::x_axis(), -std::f64::consts::FRAC_PI_2);
        assert!((m.links[6].com - r * raw).norm() < 1e-15);
        // Inertia stays symmetric positive definite.
        let i = m.links[6].inertia;
        assert!((i - i.transpose()).norm() < 1e-15);
        assert!(i.symmetric_eigenvalues().iter().all(|&e| e > 0.0));
    }

    #[test]
    fn limits_checks_name_the_joint() {
        let m = ArmModel::wam();
        let mut q = Joints::zeros();
        q[4] = 2.0;
        match m.check_limits(&q) {
            Err(ModelError::JointLimit { joint, value, .. }) => {
                assert_eq!(joint, 5);
                assert_eq!(value, 2.0);
            }
            other => panic!("expected a joint-limit error, got {other:?}"),
        }
        let c = m.clamp_to_limits(&q);
        assert_eq!(c[4], 1.3);
    }
}
