//! Plant profiles: how the simulated arm differs from the model the controller and the
//! estimators use (issue 12, item 1; dissertation 2.3.2-2.3.4).
//!
//! A [`PlantProfile`] is either [`PlantProfile::Ideal`] (the simulator is the controller's own
//! model, exact sensing: the regression plant) or [`PlantProfile::Realistic`] with
//! [`PlantRanges`] (loadable from TOML; the shipped ranges are `data/realistic.toml`, every
//! figure with its source or marked as an estimate). A profile and a seed give a
//! [`PlantDraw`]: the concrete values of one run, drawn uniformly within the ranges from their
//! own ChaCha8 stream (never the sensor-noise stream), serialisable for report.json.
//!
//! A draw is applied when the scene is built ([`crate::Scene::plant`]):
//! - dynamics: link masses, centres of mass and inertias, the held part's mass and centre of
//!   mass (the controller's gravity model keeps the nominal figures);
//! - kinematics: DH lengths, twists and joint zero offsets, and the grasp `x_ea`, for the
//!   simulator's bodies only, so contact points computed from the nominal model are off;
//! - joint friction: viscous (added to the joint damping) and dry friction with stiction
//!   (a Stribeck curve from static to Coulomb friction, set per joint before every physics
//!   step as rapier's implicit joint-friction bound, so a joint really sticks);
//! - joint stops at the model's joint limits, recorded when hit ([`JointStopHit`]);
//! - sensing: motor encoders quantised through the transmission (`j2mp`), one control period
//!   of latency, and the joint velocity only as differenced quantised positions through a
//!   first-order low-pass (libbarrett's), never the simulator's.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::Path;
use touchfit::{
    math::{Pose, DOF},
    model::ArmModel,
};

/// The shipped realistic ranges (see the file for every figure's source).
pub const REALISTIC_TOML: &str = include_str!("../data/realistic.toml");

/// Problems loading a plant profile.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// The file could not be read.
    #[error("cannot read plant profile {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// Malformed TOML, a missing or unknown key, a wrong type or count.
    #[error("plant profile {origin}: {message}")]
    Parse {
        /// File name or other origin.
        origin: String,
        /// The parser's message (names the key).
        message: String,
    },
    /// A value out of its valid range.
    #[error("plant profile {origin}: field `{field}`: {message}")]
    Invalid {
        /// File name or other origin.
        origin: String,
        /// The offending field, e.g. `friction.coulomb_nm[2]`.
        field: String,
        /// What is wrong.
        message: String,
    },
}

/// Which plant a run simulates.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum PlantProfile {
    /// The simulator is the controller's model; exact sensing. Bit-identical to the plant
    /// before plant profiles existed.
    #[default]
    Ideal,
    /// Seeded draws within these ranges.
    Realistic(Box<PlantRanges>),
}

impl PlantProfile {
    /// The shipped realistic profile (`data/realistic.toml`).
    #[must_use]
    pub fn realistic() -> PlantProfile {
        PlantProfile::Realistic(Box::new(PlantRanges::realistic()))
    }

    /// `ideal`, `realistic`, or the path of a plant TOML file.
    pub fn from_arg(arg: &str) -> Result<PlantProfile, PlantError> {
        match arg {
            "ideal" => Ok(PlantProfile::Ideal),
            "realistic" => Ok(PlantProfile::realistic()),
            path => Ok(PlantProfile::Realistic(Box::new(
                PlantRanges::from_toml_file(path)?,
            ))),
        }
    }

    /// The plant a task file names (`[truth] plant`).
    pub fn from_choice(c: &touchfit::task::PlantChoice) -> Result<PlantProfile, PlantError> {
        match c {
            touchfit::task::PlantChoice::Named(n) => PlantProfile::from_arg(n),
            touchfit::task::PlantChoice::File(p) => Ok(PlantProfile::Realistic(Box::new(
                PlantRanges::from_toml_file(p)?,
            ))),
        }
    }

    /// The plant of a run: the command line's `--plant` when given, else the task file's
    /// `[truth] plant`, else the realistic profile (the default of `run`, `demo` and
    /// `sweep`).
    pub fn resolve(
        arg: Option<&str>,
        task_choice: Option<&touchfit::task::PlantChoice>,
    ) -> Result<PlantProfile, PlantError> {
        match (arg, task_choice) {
            (Some(a), _) => PlantProfile::from_arg(a),
            (None, Some(c)) => PlantProfile::from_choice(c),
            (None, None) => Ok(PlantProfile::realistic()),
        }
    }

    /// The profile's name for reports: `ideal`, or the ranges' `name`.
    #[must_use]
    pub fn name(&self) -> &str {
        match self {
            PlantProfile::Ideal => "ideal",
            PlantProfile::Realistic(r) => &r.name,
        }
    }

    /// The concrete plant of one run, drawn from `seed` (`None` for the ideal plant).
    #[must_use]
    pub fn draw(&self, seed: u64) -> Option<PlantDraw> {
        match self {
            PlantProfile::Ideal => None,
            PlantProfile::Realistic(r) => Some(r.draw(seed)),
        }
    }
}

/// Ranges of the dynamic parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicsRanges {
    /// Relative error of each link's mass (mass scaled by 1 + u, |u| <= this), < 1.
    pub link_mass_rel: f64,
    /// Error of each link's centre of mass per axis (m).
    pub link_com_m: f64,
    /// Relative error of each link's inertia tensor (one factor per link), < 1.
    pub link_inertia_rel: f64,
    /// Relative error of the held part's mass, < 1.
    pub held_mass_rel: f64,
    /// Error of the held part's centre of mass per axis of A (m).
    pub held_com_m: f64,
}

/// Ranges of the kinematic parameters (simulator bodies only).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KinematicsRanges {
    /// Error of each DH length a and d (m).
    pub dh_length_m: f64,
    /// Error of each DH twist alpha and joint zero offset (deg).
    pub dh_angle_deg: f64,
    /// Error of the grasp x_ea per axis (m).
    pub grasp_m: f64,
    /// Error of the grasp x_ea about each axis (deg).
    pub grasp_deg: f64,
}

/// Ranges of the joint friction: `[low, high]` per joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionRanges {
    /// Coulomb (sliding) friction per joint (N m).
    pub coulomb_nm: [[f64; 2]; DOF],
    /// Static over Coulomb friction, >= 1.
    pub stiction_ratio: [f64; 2],
    /// Viscous friction per joint (N m s/rad).
    pub viscous_nms: [[f64; 2]; DOF],
    /// Velocity scale of the Stribeck curve (rad/s), > 0.
    pub stribeck_velocity_rad_s: f64,
}

/// The sensing figures (fixed, not drawn).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensingFigures {
    /// Motor encoder counts per motor revolution.
    pub encoder_counts_per_motor_rev: u32,
    /// Transmission: motor position = j2mp * joint position (must be invertible).
    pub j2mp: [[f64; DOF]; DOF],
    /// Whole control periods by which the sensed state lags the true one.
    pub latency_ticks: u32,
    /// Corner frequency of the first-order low-pass on the differenced positions (rad/s).
    pub velocity_low_pass_rad_s: f64,
}

/// Joint stops.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopFigures {
    /// Hard stops at the model's joint limits.
    pub enabled: bool,
}

/// A realistic plant's ranges, as in a plant TOML file (every section required, unknown keys
/// rejected).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantRanges {
    /// The profile's name, written into reports.
    pub name: String,
    /// Dynamics.
    pub dynamics: DynamicsRanges,
    /// Kinematics.
    pub kinematics: KinematicsRanges,
    /// Joint friction.
    pub friction: FrictionRanges,
    /// Sensing.
    pub sensing: SensingFigures,
    /// Joint stops.
    pub stops: StopFigures,
}

impl PlantRanges {
    /// The shipped realistic ranges.
    #[must_use]
    pub fn realistic() -> PlantRanges {
        // The embedded file is covered by tests; failing to parse it is a build defect.
        Self::from_toml_str(REALISTIC_TOML, "realistic.toml (embedded)")
            .expect("the embedded realistic plant profile is valid")
    }

    /// Parses and checks ranges from TOML text; `origin` names the source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<PlantRanges, PlantError> {
        let r: PlantRanges = toml::from_str(text).map_err(|e| PlantError::Parse {
            origin: origin.to_string(),
            message: e.to_string().trim().replace('\n', " "),
        })?;
        r.check(origin)?;
        Ok(r)
    }

    /// Reads ranges from a TOML file.
    pub fn from_toml_file(path: impl AsRef<Path>) -> Result<PlantRanges, PlantError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| PlantError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Checks every range, naming the first bad field.
    pub fn check(&self, origin: &str) -> Result<(), PlantError> {
        let bad = |field: String, message: String| {
            Err(PlantError::Invalid {
                origin: origin.to_string(),
                field,
                message,
            })
        };
        let d = &self.dynamics;
        let k = &self.kinematics;
        let scalars = [
            ("dynamics.link_mass_rel", d.link_mass_rel, Some(1.0)),
            ("dynamics.link_com_m", d.link_com_m, None),
            ("dynamics.link_inertia_rel", d.link_inertia_rel, Some(1.0)),
            ("dynamics.held_mass_rel", d.held_mass_rel, Some(1.0)),
            ("dynamics.held_com_m", d.held_com_m, None),
            ("kinematics.dh_length_m", k.dh_length_m, None),
            ("kinematics.dh_angle_deg", k.dh_angle_deg, None),
            ("kinematics.grasp_m", k.grasp_m, None),
            ("kinematics.grasp_deg", k.grasp_deg, None),
        ];
        for (field, v, below) in scalars {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field.into(), format!("must be a range >= 0, found {v}"));
            }
            if let Some(b) = below {
                if v >= b {
                    return bad(field.into(), format!("must be below {b}, found {v}"));
                }
            }
        }
        let f = &self.friction;
        let pair = |field: String, p: [f64; 2], min: f64| {
            if !(p[0].is_finite() && p[1].is_finite() && p[0] >= min && p[1] >= p[0]) {
                bad(
                    field,
                    format!("must be [low, high] with {min} <= low <= high, found {p:?}"),
                )
            } else {
                Ok(())
            }
        };
        for i in 0..DOF {
            pair(format!("friction.coulomb_nm[{i}]"), f.coulomb_nm[i], 0.0)?;
            pair(format!("friction.viscous_nms[{i}]"), f.viscous_nms[i], 0.0)?;
        }
        pair("friction.stiction_ratio".into(), f.stiction_ratio, 1.0)?;
        if !(f.stribeck_velocity_rad_s.is_finite() && f.stribeck_velocity_rad_s > 0.0) {
            return bad(
                "friction.stribeck_velocity_rad_s".into(),
                format!("must be positive, found {}", f.stribeck_velocity_rad_s),
            );
        }
        let s = &self.sensing;
        if s.encoder_counts_per_motor_rev == 0 {
            return bad(
                "sensing.encoder_counts_per_motor_rev".into(),
                "must be at least 1".into(),
            );
        }
        if s.j2mp.iter().flatten().any(|v| !v.is_finite()) || j2mp_inverse(&s.j2mp).is_none() {
            return bad(
                "sensing.j2mp".into(),
                "must be a finite invertible 7x7 matrix".into(),
            );
        }
        if !(s.velocity_low_pass_rad_s.is_finite() && s.velocity_low_pass_rad_s > 0.0) {
            return bad(
                "sensing.velocity_low_pass_rad_s".into(),
                format!("must be positive, found {}", s.velocity_low_pass_rad_s),
            );
        }
        Ok(())
    }

    /// One run's plant. Every value is uniform within its range, drawn from a ChaCha8 stream
    /// seeded with `seed` in this fixed order: per link mass, com (x, y, z), inertia; held
    /// mass, com (x, y, z); per joint a, d, alpha, theta offset; grasp offset (x, y, z),
    /// rotation (x, y, z); per joint Coulomb, stiction ratio, viscous.
    #[must_use]
    pub fn draw(&self, seed: u64) -> PlantDraw {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut sym = |r: f64| {
            let u: f64 = rng.random_range(-1.0..=1.0);
            u * r
        };
        let d = &self.dynamics;
        let k = &self.kinematics;
        let mut out = PlantDraw::nominal(&self.name);
        out.seed = seed;
        for i in 0..DOF {
            out.link_mass_scale[i] = 1.0 + sym(d.link_mass_rel);
            for c in 0..3 {
                out.link_com_offset_m[i][c] = sym(d.link_com_m);
            }
            out.link_inertia_scale[i] = 1.0 + sym(d.link_inertia_rel);
        }
        out.held_mass_scale = 1.0 + sym(d.held_mass_rel);
        for c in 0..3 {
            out.held_com_offset_m[c] = sym(d.held_com_m);
        }
        let ang = k.dh_angle_deg.to_radians();
        for i in 0..DOF {
            out.dh_a_delta_m[i] = sym(k.dh_length_m);
            out.dh_d_delta_m[i] = sym(k.dh_length_m);
            out.dh_alpha_delta_rad[i] = sym(ang);
            out.dh_theta_offset_rad[i] = sym(ang);
        }
        for c in 0..3 {
            out.grasp_offset_m[c] = sym(k.grasp_m);
        }
        for c in 0..3 {
            out.grasp_rotation_rad[c] = sym(k.grasp_deg.to_radians());
        }
        let f = &self.friction;
        let mut within = |p: [f64; 2]| {
            let u: f64 = rng.random_range(0.0..=1.0);
            p[0] + u * (p[1] - p[0])
        };
        for i in 0..DOF {
            let coulomb = within(f.coulomb_nm[i]);
            let ratio = within(f.stiction_ratio);
            out.friction.coulomb_nm[i] = coulomb;
            out.friction.static_nm[i] = coulomb * ratio;
            out.friction.viscous_nms[i] = within(f.viscous_nms[i]);
        }
        out.friction.stribeck_velocity_rad_s = f.stribeck_velocity_rad_s;
        let s = &self.sensing;
        out.sensing = Some(PlantSensing::new(
            s.encoder_counts_per_motor_rev,
            s.j2mp,
            s.latency_ticks,
            s.velocity_low_pass_rad_s,
        ));
        out.joint_stops = self.stops.enabled;
        out
    }
}

/// The inverse of a transmission matrix (motor to joint), if it is invertible.
#[must_use]
pub fn j2mp_inverse(j2mp: &[[f64; DOF]; DOF]) -> Option<nalgebra::SMatrix<f64, DOF, DOF>> {
    let m = nalgebra::SMatrix::<f64, DOF, DOF>::from_fn(|r, c| j2mp[r][c]);
    m.try_inverse()
        .filter(|inv| inv.iter().all(|v| v.is_finite()))
}

/// Joint friction of one plant, per joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointFriction {
    /// Coulomb (sliding) friction (N m).
    pub coulomb_nm: [f64; DOF],
    /// Static friction, the largest torque a resting joint resists (N m), >= Coulomb.
    pub static_nm: [f64; DOF],
    /// Viscous friction (N m s/rad).
    pub viscous_nms: [f64; DOF],
    /// Stribeck velocity (rad/s): the dry-friction bound is
    /// `coulomb + (static - coulomb) exp(-(qd / v_s)^2)`.
    pub stribeck_velocity_rad_s: f64,
}

impl JointFriction {
    /// No friction.
    #[must_use]
    pub fn none() -> JointFriction {
        JointFriction {
            coulomb_nm: [0.0; DOF],
            static_nm: [0.0; DOF],
            viscous_nms: [0.0; DOF],
            stribeck_velocity_rad_s: 0.01,
        }
    }

    /// The largest dry-friction torque joint `i` can exert at velocity `qd` (N m).
    #[must_use]
    pub fn dry_bound(&self, i: usize, qd: f64) -> f64 {
        let v = qd / self.stribeck_velocity_rad_s;
        self.coulomb_nm[i] + (self.static_nm[i] - self.coulomb_nm[i]) * (-v * v).exp()
    }
}

/// The sensor model of a realistic plant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantSensing {
    /// Motor encoder counts per motor revolution.
    pub encoder_counts_per_motor_rev: u32,
    /// Transmission: motor position = j2mp * joint position.
    pub j2mp: [[f64; DOF]; DOF],
    /// The joint motion of one count of the coarsest motor acting on each joint (rad): the
    /// joint's encoder resolution, derived from the two figures above.
    pub encoder_step_rad: [f64; DOF],
    /// Whole control periods by which the sensed state lags the true one.
    pub latency_ticks: u32,
    /// Corner frequency of the low-pass on the differenced positions (rad/s).
    pub velocity_low_pass_rad_s: f64,
}

impl PlantSensing {
    /// The sensing of these figures, with each joint's encoder step worked out.
    ///
    /// # Panics
    /// If `j2mp` is singular (ranges loaded through [`PlantRanges`] are checked).
    #[must_use]
    pub fn new(
        counts: u32,
        j2mp: [[f64; DOF]; DOF],
        latency_ticks: u32,
        velocity_low_pass_rad_s: f64,
    ) -> PlantSensing {
        let inv = j2mp_inverse(&j2mp).expect("checked invertible");
        let count = std::f64::consts::TAU / f64::from(counts.max(1));
        let encoder_step_rad = std::array::from_fn(|i| {
            (0..DOF).map(|k| inv[(i, k)].abs()).fold(0.0, f64::max) * count
        });
        PlantSensing {
            encoder_counts_per_motor_rev: counts,
            j2mp,
            encoder_step_rad,
            latency_ticks,
            velocity_low_pass_rad_s,
        }
    }
}

/// The concrete plant of one run: what the simulator's world is, against the nominal model
/// the controller and the estimators use. Written into report.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantDraw {
    /// The profile it was drawn from.
    pub profile: String,
    /// The seed of the draw's own stream.
    pub seed: u64,
    /// Each link's true mass over the model's.
    pub link_mass_scale: [f64; DOF],
    /// Each link's true centre of mass minus the model's, in link frame i (m).
    pub link_com_offset_m: [[f64; 3]; DOF],
    /// Each link's true inertia tensor over the model's (one factor).
    pub link_inertia_scale: [f64; DOF],
    /// The held part's true mass over the task's.
    pub held_mass_scale: f64,
    /// The held part's true centre of mass relative to where the task puts it, in the
    /// simulator's held-part frame (m).
    pub held_com_offset_m: [f64; 3],
    /// True DH length a minus the model's (m).
    pub dh_a_delta_m: [f64; DOF],
    /// True DH offset d minus the model's (m).
    pub dh_d_delta_m: [f64; DOF],
    /// True DH twist alpha minus the model's (rad).
    pub dh_alpha_delta_rad: [f64; DOF],
    /// True joint zero offset minus the model's (rad): link angle = encoder angle + this.
    pub dh_theta_offset_rad: [f64; DOF],
    /// The true grasp is `x_ea * (this translation, m) * (rotation below)`.
    pub grasp_offset_m: [f64; 3],
    /// Rotation vector (axis times angle, rad) of the grasp error, in the held-part frame.
    pub grasp_rotation_rad: [f64; 3],
    /// Joint friction.
    pub friction: JointFriction,
    /// Sensing; `None` keeps the scene's [`crate::SensorModel`] with the true velocity (as
    /// the ideal plant).
    pub sensing: Option<PlantSensing>,
    /// Hard stops at the model's joint limits.
    pub joint_stops: bool,
}

impl PlantDraw {
    /// A plant equal to the model in every figure, no friction, the scene's sensor model, no
    /// stops: a base to switch single effects on in tests (a friction-only plant).
    #[must_use]
    pub fn nominal(profile: &str) -> PlantDraw {
        PlantDraw {
            profile: profile.to_string(),
            seed: 0,
            link_mass_scale: [1.0; DOF],
            link_com_offset_m: [[0.0; 3]; DOF],
            link_inertia_scale: [1.0; DOF],
            held_mass_scale: 1.0,
            held_com_offset_m: [0.0; 3],
            dh_a_delta_m: [0.0; DOF],
            dh_d_delta_m: [0.0; DOF],
            dh_alpha_delta_rad: [0.0; DOF],
            dh_theta_offset_rad: [0.0; DOF],
            grasp_offset_m: [0.0; 3],
            grasp_rotation_rad: [0.0; 3],
            friction: JointFriction::none(),
            sensing: None,
            joint_stops: false,
        }
    }

    /// The arm the simulator builds: `nominal` with this draw's DH and inertial errors.
    #[must_use]
    pub fn physical_arm(&self, nominal: &ArmModel) -> ArmModel {
        let mut m = nominal.clone();
        for i in 0..DOF {
            let r = &mut m.dh[i];
            r.a += self.dh_a_delta_m[i];
            r.d += self.dh_d_delta_m[i];
            r.alpha += self.dh_alpha_delta_rad[i];
            r.theta_offset += self.dh_theta_offset_rad[i];
            let l = &mut m.links[i];
            l.mass *= self.link_mass_scale[i];
            l.com += nalgebra::Vector3::from(self.link_com_offset_m[i]);
            l.inertia *= self.link_inertia_scale[i];
        }
        m
    }

    /// The true grasp for a nominal `x_ea`.
    #[must_use]
    pub fn physical_x_ea(&self, x_ea: &Pose) -> Pose {
        let delta = Pose::new(
            nalgebra::Vector3::from(self.grasp_offset_m),
            nalgebra::Vector3::from(self.grasp_rotation_rad),
        );
        x_ea * delta
    }
}

/// A joint arriving at one of its stops.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointStopHit {
    /// Joint number, 1-based.
    pub joint: usize,
    /// The upper stop (else the lower).
    pub upper: bool,
    /// Simulated time of arrival (s).
    pub time: f64,
}

#[cfg(test)]
mod tests;
