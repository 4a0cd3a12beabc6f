//! The simulator's truth: the true pose of B, friction, sensor noise, and the named
//! scenarios a demo runs, with what a reference reported for them. Only the simulator and
//! scoring receive it (see [`LoadedTask`](super::LoadedTask)).

use super::bounds;
use super::checks::{within, Bad};
use super::error::TaskError;
use super::schema::{TruthSpecFile, WorldFaultSpecFile};
use crate::math::Pose;
use nalgebra::{Point3, Vector3};

/// The simulator's truth.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    /// The true pose of the static part.
    pub x_wb: Pose,
    /// Coulomb friction coefficient between the parts.
    pub friction: f64,
    /// Standard deviation of the encoder noise (rad).
    pub encoder_noise_rad: f64,
    /// Encoder quantum (rad); 0 for none.
    pub encoder_resolution_rad: f64,
    /// Seed of the simulator's random draws.
    pub seed: u64,
    /// The simulated plant the task asks for (`[truth] plant`): [`PlantChoice::Named`] for
    /// `ideal` or `realistic`, else a plant file, its path resolved against the task file's
    /// folder. `None`: the runner's default. A command line's `--plant` overrides it.
    pub plant: Option<PlantChoice>,
    /// Named alternative true poses of B (`touchfit demo` runs each with and without
    /// estimation); empty when the task defines none.
    pub scenarios: Vec<Scenario>,
    /// Faults the simulated world injects during a run (`[[truth.faults]]`); empty by
    /// default. The executor must find them from its sensed data.
    pub faults: Vec<WorldFault>,
}

/// A fault of the simulated world. Positions and displacements are in B's true frame, so
/// that one file places them for any true pose of B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WorldFault {
    /// From `time` (s) on, joint `joint`'s (1..=7) reading is `offset_rad` off: counts
    /// lost or gained, a jump no motion explains.
    EncoderJump {
        /// When (s of simulated time).
        time: f64,
        /// The joint, 1..=7.
        joint: usize,
        /// The jump (rad).
        offset_rad: f64,
    },
    /// At `time` (s), B moves by `displacement` (m, along B's axes): knocked, or its clamp
    /// gave way.
    BMoves {
        /// When (s of simulated time).
        time: f64,
        /// The displacement (m, B's frame).
        displacement: Vector3<f64>,
    },
    /// A box that is not in the model, fixed in the world from the start: centred at
    /// `centre` (m, B's frame), its faces along B's axes.
    Obstacle {
        /// Its centre (m, B's frame).
        centre: Point3<f64>,
        /// Its half-extents along B's axes (m).
        half_extents: Vector3<f64>,
    },
}

impl WorldFault {
    /// A short name: `encoder-jump`, `b-moves`, `obstacle`.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            WorldFault::EncoderJump { .. } => "encoder-jump",
            WorldFault::BMoves { .. } => "b-moves",
            WorldFault::Obstacle { .. } => "obstacle",
        }
    }
}

/// A named true pose of B for the simulator, with what a reference reported for it.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name, unique in the task.
    pub name: String,
    /// The true pose of B.
    pub x_wb: Pose,
    /// Where it comes from (free text, e.g. "Eq. 71").
    pub source: String,
    /// Seated without and with estimation, as the source reported it.
    pub reported: Option<Reported>,
}

/// A plant named in a task file (the simulator crate turns it into its plant profile).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PlantChoice {
    /// A built-in profile: `ideal` or `realistic`.
    Named(String),
    /// A plant profile file.
    File(std::path::PathBuf),
}

/// The built-in plant names.
pub const PLANT_NAMES: [&str; 2] = ["ideal", "realistic"];

/// Outcomes a reference reported for a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reported {
    /// Seated on the nominal pose, without estimation.
    pub nominal: bool,
    /// Seated with estimation.
    pub estimation: bool,
}

/// Validates the `[truth]` section.
pub(super) fn truth(
    t: &TruthSpecFile,
    dir: &std::path::Path,
    bad: Bad<'_>,
) -> Result<Truth, TaskError> {
    within(
        t.friction,
        (0.0, bounds::MAX_FRICTION),
        "",
        "truth.friction",
        bad,
    )?;
    let encoder = (0.0, bounds::MAX_ENCODER_RAD);
    let f = "truth.encoder_noise_rad";
    within(t.encoder_noise_rad, encoder, "rad", f, bad)?;
    let f = "truth.encoder_resolution_rad";
    within(t.encoder_resolution_rad, encoder, "rad", f, bad)?;
    let mut scenarios: Vec<Scenario> = Vec::with_capacity(t.scenarios.len());
    for (k, sc) in t.scenarios.iter().enumerate() {
        let at = |what: &str| format!("truth.scenarios[{k}] (`{}`).{what}", sc.name);
        if sc.name.trim().is_empty() {
            return Err(bad(
                format!("truth.scenarios[{k}].name"),
                "must not be empty".into(),
            ));
        }
        if scenarios.iter().any(|o| o.name == sc.name) {
            return Err(bad(at("name"), "is used by an earlier scenario".into()));
        }
        scenarios.push(Scenario {
            name: sc.name.clone(),
            x_wb: sc.x_wb.to_pose(&at("x_wb"), bad)?,
            source: sc.source.clone(),
            reported: sc.reported.map(|r| Reported {
                nominal: r.nominal,
                estimation: r.estimation,
            }),
        });
    }
    Ok(Truth {
        x_wb: t.x_wb.to_pose("truth.x_wb", bad)?,
        friction: t.friction,
        encoder_noise_rad: t.encoder_noise_rad,
        encoder_resolution_rad: t.encoder_resolution_rad,
        seed: t.seed,
        plant: t.plant.as_deref().map(|p| plant(p, dir, bad)).transpose()?,
        scenarios,
        faults: t
            .faults
            .iter()
            .enumerate()
            .map(|(k, f)| world_fault(k, f, bad))
            .collect::<Result<_, _>>()?,
    })
}

/// The longest a run's world may wait before a fault (s): a step's bound times the most
/// steps a task may have.
const MAX_FAULT_TIME_S: f64 = bounds::MAX_STEP_SECONDS * bounds::MAX_STEPS as f64;

/// `[[truth.faults]]` entry `k`, checked.
fn world_fault(k: usize, f: &WorldFaultSpecFile, bad: Bad<'_>) -> Result<WorldFault, TaskError> {
    let at = |what: &str| format!("truth.faults[{k}].{what}");
    let length = (-bounds::MAX_COORDINATE_M, bounds::MAX_COORDINATE_M);
    let vector = |v: &[f64; 3], what: &str, range: (f64, f64)| -> Result<Vector3<f64>, TaskError> {
        for (i, x) in v.iter().enumerate() {
            within(*x, range, "m", &at(&format!("{what}[{i}]")), bad)?;
        }
        Ok(Vector3::from(*v))
    };
    Ok(match *f {
        WorldFaultSpecFile::EncoderJump {
            time,
            joint,
            offset_rad,
        } => {
            within(time, (0.0, MAX_FAULT_TIME_S), "s", &at("time"), bad)?;
            if !(1..=crate::math::DOF as i64).contains(&joint) {
                return Err(bad(
                    at("joint"),
                    format!("must be a joint, 1..=7, found {joint}"),
                ));
            }
            let pi = std::f64::consts::PI;
            within(offset_rad, (-pi, pi), "rad", &at("offset_rad"), bad)?;
            if offset_rad == 0.0 {
                return Err(bad(at("offset_rad"), "must not be 0 (no jump)".into()));
            }
            WorldFault::EncoderJump {
                time,
                joint: joint as usize,
                offset_rad,
            }
        }
        WorldFaultSpecFile::BMoves { time, displacement } => {
            within(time, (0.0, MAX_FAULT_TIME_S), "s", &at("time"), bad)?;
            let d = vector(&displacement, "displacement", (-1.0, 1.0))?;
            if d == Vector3::zeros() {
                return Err(bad(at("displacement"), "must not be zero (no move)".into()));
            }
            WorldFault::BMoves {
                time,
                displacement: d,
            }
        }
        WorldFaultSpecFile::Obstacle {
            centre,
            half_extents,
        } => {
            let c = vector(&centre, "centre", length)?;
            let h = vector(
                &half_extents,
                "half_extents",
                (0.0, bounds::MAX_PART_SIZE_M),
            )?;
            if h.iter().any(|x| *x <= 0.0) {
                return Err(bad(at("half_extents"), "must all be positive".into()));
            }
            WorldFault::Obstacle {
                centre: Point3::from(c),
                half_extents: h,
            }
        }
    })
}

/// `[truth] plant`: a built-in name, or a plant file that exists (relative to the task file).
fn plant(p: &str, dir: &std::path::Path, bad: Bad<'_>) -> Result<PlantChoice, TaskError> {
    if PLANT_NAMES.contains(&p) {
        return Ok(PlantChoice::Named(p.to_string()));
    }
    let path = dir.join(p);
    if p.trim().is_empty() || !path.is_file() {
        return Err(bad(
            "truth.plant".into(),
            format!(
                "`{p}` is neither {} nor a plant file ({} is not a file)",
                PLANT_NAMES.join(" nor "),
                path.display()
            ),
        ));
    }
    Ok(PlantChoice::File(path))
}
