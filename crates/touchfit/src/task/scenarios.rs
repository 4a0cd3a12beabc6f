//! The simulator's truth: the true pose of B, friction, sensor noise, and the named
//! scenarios a demo runs, with what a reference reported for them. Only the simulator and
//! scoring receive it (see [`LoadedTask`](super::LoadedTask)).

use super::bounds;
use super::checks::{within, Bad};
use super::error::TaskError;
use super::schema::TruthSpecFile;
use crate::math::Pose;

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
