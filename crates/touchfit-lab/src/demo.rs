//! The demo: each of a task's scenarios (for the cradle, the dissertation's three
//! experiments, Eqs. 68, 71 and 74, as the true pose of B) run with and without estimation,
//! scored from the truth, beside what the dissertation reported (the Chapter 5 table), on
//! one or more simulated plants side by side (`touchfit demo` runs the ideal and the
//! realistic plant), on one physics engine or on several (`touchfit demo --engine both`).

use crate::engine::{engine_dir, EngineRef};
use crate::report::{sigmas_by_step, BeliefReport};
use crate::run::{require_goal, run, RunFailure, RunOptions, RunOutcome};
use crate::seat::{RestSeat, Seat};
use crate::LabError;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use touchfit::math::Pose;
use touchfit::task::{Reported, Task, Truth};
use touchfit_sim::PlantProfile;

/// The version of demo.json's layout.
pub const DEMO_SCHEMA_VERSION: u32 = 4;

/// A row of the table: one scenario with and without estimation.
#[derive(Debug)]
pub struct DemoRow {
    /// Scenario name.
    pub name: String,
    /// Where the scenario comes from.
    pub source: String,
    /// What the source reported.
    pub reported: Option<Reported>,
    /// Without estimation.
    pub nominal: RunOutcome,
    /// With estimation.
    pub estimation: RunOutcome,
}

/// The rows of one plant on one engine.
#[derive(Debug)]
pub struct PlantRows {
    /// The plant's name (`ideal`, `realistic`, or a plant file's `name`).
    pub plant: String,
    /// The physics engine's name (`rapier`, `mujoco`).
    pub engine: String,
    /// One row per scenario.
    pub rows: Vec<DemoRow>,
}

/// The run directory of a cell under a plant's output folder.
#[must_use]
pub fn cell_dir(out: &Path, scenario: &str, estimation: bool) -> std::path::PathBuf {
    out.join(format!(
        "{scenario}-{}",
        if estimation { "estimation" } else { "nominal" }
    ))
}

/// The output folder of a plant's runs under the demo's: `OUT/<plant>`.
#[must_use]
pub fn plant_dir(out: &Path, plant: &str) -> std::path::PathBuf {
    out.join(plant)
}

/// Runs every scenario of the task with and without estimation on each plant of `plants`
/// and each engine of `engines` (rapier when empty), all cells at once on the current rayon
/// pool (a task without scenarios gives one row for its `[truth]` pose). The rows come
/// engine by engine, each engine's plants in order. With `out`, each run's logs go to
/// [`cell_dir`]`(`[`plant_dir`]`(`[`engine_dir`]`(out, engine), plant), ..)`. Plants must
/// have distinct names.
pub fn run_demo(
    task: &Task,
    truth: &Truth,
    seed: u64,
    out: Option<&Path>,
    plants: &[PlantProfile],
    engines: &[EngineRef],
) -> Result<Vec<PlantRows>, LabError> {
    for (k, p) in plants.iter().enumerate() {
        if plants[..k].iter().any(|q| q.name() == p.name()) {
            return Err(LabError::DuplicatePlant {
                name: p.name().to_string(),
            });
        }
    }
    let default = [EngineRef::default()];
    let engines = if engines.is_empty() {
        &default[..]
    } else {
        engines
    };
    let worlds: Vec<(&EngineRef, &PlantProfile)> = engines
        .iter()
        .flat_map(|e| plants.iter().map(move |p| (e, p)))
        .collect();
    worlds
        .par_iter()
        .map(|&(e, p)| {
            let dir = out.map(|o| plant_dir(&engine_dir(o, e.name()), p.name()));
            Ok(PlantRows {
                plant: p.name().to_string(),
                engine: e.name().to_string(),
                rows: run_scenarios_with(task, truth, seed, dir.as_deref(), p, e)?,
            })
        })
        .collect()
}

/// Runs every scenario of the task with and without estimation on the ideal plant
/// ([`run_scenarios_on`]).
pub fn run_scenarios(
    task: &Task,
    truth: &Truth,
    seed: u64,
    out: Option<&Path>,
) -> Result<Vec<DemoRow>, LabError> {
    run_scenarios_on(task, truth, seed, out, &PlantProfile::Ideal)
}

/// Every scenario with and without estimation on the plant `plant` on rapier
/// ([`run_scenarios_with`]).
pub fn run_scenarios_on(
    task: &Task,
    truth: &Truth,
    seed: u64,
    out: Option<&Path>,
    plant: &PlantProfile,
) -> Result<Vec<DemoRow>, LabError> {
    run_scenarios_with(task, truth, seed, out, plant, &EngineRef::default())
}

/// Every scenario with and without estimation on the plant `plant` (every cell draws it
/// from the same seed, so the runs with and without estimation of a scenario share one
/// plant), simulated by `engine`. With `out`, each run's logs go to [`cell_dir`].
pub fn run_scenarios_with(
    task: &Task,
    truth: &Truth,
    seed: u64,
    out: Option<&Path>,
    plant: &PlantProfile,
    engine: &EngineRef,
) -> Result<Vec<DemoRow>, LabError> {
    require_goal(task)?;
    let scenarios: Vec<(String, String, Option<Reported>, Pose)> = if truth.scenarios.is_empty() {
        vec![("truth".into(), "[truth].x_wb".into(), None, truth.x_wb)]
    } else {
        truth
            .scenarios
            .iter()
            .map(|s| (s.name.clone(), s.source.clone(), s.reported, s.x_wb))
            .collect()
    };
    let cells: Vec<(usize, bool)> = (0..scenarios.len())
        .flat_map(|i| [(i, true), (i, false)])
        .collect();
    let runs: Vec<Result<RunOutcome, LabError>> = cells
        .par_iter()
        .map(|&(i, estimation)| {
            let (name, _, _, x_wb) = &scenarios[i];
            let opts = RunOptions {
                estimation,
                seed,
                x_wb_true: Some(*x_wb),
                logs: out.map(|o| cell_dir(o, name, estimation)),
                plant: plant.clone(),
                engine: engine.clone(),
                strategy: Default::default(),
            };
            run(task, truth, &opts).map_err(|e| LabError::Scenario {
                scenario: name.clone(),
                estimation,
                source: Box::new(e),
            })
        })
        .collect();
    let mut runs = runs.into_iter();
    let mut rows = Vec::with_capacity(scenarios.len());
    for (name, source, reported, _) in scenarios {
        // Cells run in the order (scenario, with), (scenario, without).
        let estimation = runs.next().expect("a cell per scenario and mode")?;
        let nominal = runs.next().expect("a cell per scenario and mode")?;
        rows.push(DemoRow {
            name,
            source,
            reported,
            nominal,
            estimation,
        });
    }
    Ok(rows)
}

/// demo.json.
#[derive(Debug, Clone, Serialize)]
pub struct DemoRecord {
    /// [`DEMO_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Task name.
    pub task: String,
    /// Seed of the simulator's sensor noise.
    pub seed: u64,
    /// Wall time of the whole demo (s).
    pub wall_time_s: f64,
    /// Each plant's rows, in the order they ran.
    pub plants: Vec<DemoPlant>,
}

/// One plant's part of demo.json (on one engine).
#[derive(Debug, Clone, Serialize)]
pub struct DemoPlant {
    /// The plant's name.
    pub plant: String,
    /// The physics engine's name.
    pub engine: String,
    /// Outcomes that agree with the reported ones, of those reported ([`agreement`]).
    pub agree: usize,
    /// Outcomes reported.
    pub reported: usize,
    /// The rows.
    pub scenarios: Vec<DemoScenario>,
}

/// One row of demo.json.
#[derive(Debug, Clone, Serialize)]
pub struct DemoScenario {
    /// Scenario name.
    pub name: String,
    /// Where it comes from.
    pub source: String,
    /// What the source reported.
    pub reported: Option<ReportedRecord>,
    /// Without estimation.
    pub nominal: DemoCell,
    /// With estimation.
    pub estimation: DemoCell,
}

/// What a source reported, in demo.json.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ReportedRecord {
    /// Seated without estimation.
    pub nominal: bool,
    /// Seated with estimation.
    pub estimation: bool,
}

/// One run of demo.json.
#[derive(Debug, Clone, Serialize)]
pub struct DemoCell {
    /// Seated, by the truth.
    pub seated: bool,
    /// What the run itself believes (since schema version 4).
    pub belief: BeliefReport,
    /// Why not.
    pub failure: Option<String>,
    /// Nominal against true B (m, in the table plane).
    pub initial_error_m: f64,
    /// Nominal against true B (deg, about the table normal).
    pub initial_error_deg: f64,
    /// Final estimate against true B (m).
    pub final_error_m: f64,
    /// Final estimate against true B (deg).
    pub final_error_deg: f64,
    /// The sigma of every estimate, keyed `dof (step)`.
    pub sigma: BTreeMap<String, f64>,
    /// The physical seat test: A at rest after the release.
    pub seat: Option<RestSeat>,
    /// A against the goal while still held, at the end of the last step.
    pub seat_before_release: Option<Seat>,
    /// Largest contact force between the parts (N).
    pub peak_force_n: f64,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall time (s).
    pub wall_time_s: f64,
}

impl DemoCell {
    fn of(o: &RunOutcome) -> DemoCell {
        let r = &o.report;
        DemoCell {
            seated: o.seated,
            belief: r.belief.clone(),
            failure: r.failure.clone(),
            initial_error_m: r.initial_error_m,
            initial_error_deg: r.initial_error_deg,
            final_error_m: r.final_error_m,
            final_error_deg: r.final_error_deg,
            sigma: sigmas_by_step(&o.execution),
            seat: r.seat.clone(),
            seat_before_release: r.seat_before_release,
            peak_force_n: r.peak_force_n,
            sim_time_s: r.sim_time_s,
            wall_time_s: r.wall_time_s,
        }
    }
}

/// demo.json of a finished demo.
#[must_use]
pub fn demo_record(task: &Task, seed: u64, plants: &[PlantRows], wall_s: f64) -> DemoRecord {
    DemoRecord {
        schema_version: DEMO_SCHEMA_VERSION,
        task: task.name.clone(),
        seed,
        wall_time_s: wall_s,
        plants: plants
            .iter()
            .map(|p| {
                let (agree, reported) = agreement(&p.rows);
                DemoPlant {
                    plant: p.plant.clone(),
                    engine: p.engine.clone(),
                    agree,
                    reported,
                    scenarios: p.rows.iter().map(scenario_record).collect(),
                }
            })
            .collect(),
    }
}

fn scenario_record(r: &DemoRow) -> DemoScenario {
    DemoScenario {
        name: r.name.clone(),
        source: r.source.clone(),
        reported: r.reported.map(|x| ReportedRecord {
            nominal: x.nominal,
            estimation: x.estimation,
        }),
        nominal: DemoCell::of(&r.nominal),
        estimation: DemoCell::of(&r.estimation),
    }
}

fn yes(b: bool) -> &'static str {
    if b {
        "seated"
    } else {
        "not seated"
    }
}

/// Whether a run has an outcome to compare: a seat, and numbers that stayed finite.
fn scored(o: &RunOutcome) -> bool {
    o.seat.is_some() && !o.failure.as_ref().is_some_and(RunFailure::is_non_finite)
}

/// How many outcomes agree with the reported ones, of how many reported.
#[must_use]
pub fn agreement(rows: &[DemoRow]) -> (usize, usize) {
    let agree = rows
        .iter()
        .filter_map(|r| {
            // Only a scored run can agree: one without a seat (no goal) or ended on a NaN is
            // not "not seated".
            r.reported.map(|x| {
                usize::from(scored(&r.nominal) && x.nominal == r.nominal.seated)
                    + usize::from(scored(&r.estimation) && x.estimation == r.estimation.seated)
            })
        })
        .sum();
    (
        agree,
        rows.iter().filter(|r| r.reported.is_some()).count() * 2,
    )
}

/// A's resting pose in a table cell: lateral, height and depth errors (mm) and the axis
/// error (deg), and whether the hand had it seated before the release.
fn rest_cell(run: &RunOutcome) -> String {
    let before = match run.seat_before_release {
        Some(b) if b.seated => "; seated before release",
        Some(_) => "; not seated before release",
        None => "",
    };
    match &run.seat {
        Some(s) => format!(
            "{:.1} / {:.1} / {:.1} mm, {:.2} deg{before}",
            s.lateral_m * 1e3,
            s.height_m * 1e3,
            s.depth_m * 1e3,
            s.axis_error_deg
        ),
        None => format!("-{before}"),
    }
}

/// The table as Markdown: a row per scenario and plant (and engine), the plants of a
/// scenario side by side. The last two columns are A's resting pose after the release
/// (lateral / height / depth errors, axis error; see [`RestSeat`]). A table of rapier's runs
/// only has no engine column.
#[must_use]
pub fn table_markdown(task: &Task, plants: &[PlantRows]) -> String {
    let mut s = String::new();
    let engines = plants.iter().any(|p| p.engine != "rapier");
    let _ = writeln!(
        s,
        "| scenario | {} | initial error of B | without estimation | reported | with estimation | reported | believed seated (without / with) | final estimate error | peak force (with) | A at rest without | A at rest with |",
        if engines { "plant / engine" } else { "plant" }
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    let label = |p: &PlantRows| {
        if engines {
            format!("{} / {}", p.plant, p.engine)
        } else {
            p.plant.clone()
        }
    };
    let n = plants.iter().map(|p| p.rows.len()).max().unwrap_or(0);
    for i in 0..n {
        for p in plants {
            if let Some(r) = p.rows.get(i) {
                row_markdown(&mut s, &label(p), r);
            }
        }
    }
    for p in plants {
        let (agree, total) = agreement(&p.rows);
        if total > 0 {
            let _ = writeln!(
                s,
                "\n{} plant{}: {agree} of {total} outcomes agree with the reported ones (task `{}`).",
                p.plant,
                if engines { format!(" on {}", p.engine) } else { String::new() },
                task.name
            );
        }
    }
    s
}

/// `yes (0.98)`, `yes`, or `no`: the run's belief and its confidence where it has one.
fn belief_cell(run: &RunOutcome) -> String {
    let b = &run.report.belief;
    match (b.seated, b.confidence) {
        (true, Some(c)) => format!("yes ({c:.2})"),
        (true, None) => "yes".into(),
        (false, _) => "no".into(),
    }
}

fn row_markdown(s: &mut String, plant: &str, r: &DemoRow) {
    let e = &r.estimation.report;
    // The verdict is the cell's first word: a failure text that repeats it ("not seated:
    // 47 mm short") keeps only what follows.
    let reason = |run: &RunOutcome| match (&run.report.failure, run.seated) {
        (Some(f), false) => format!(" ({})", f.strip_prefix("not seated: ").unwrap_or(f)),
        _ => String::new(),
    };
    let _ = writeln!(
        s,
        "| {} ({}) | {plant} | {:.1} mm / {:.1} deg | {}{} | {} | {}{} | {} | {} / {} | {:.2} mm / {:.3} deg | {:.0} N | {} | {} |",
        r.name,
        r.source,
        e.initial_error_m * 1e3,
        e.initial_error_deg,
        yes(r.nominal.seated),
        reason(&r.nominal),
        r.reported.map_or("-", |x| yes(x.nominal)),
        yes(r.estimation.seated),
        reason(&r.estimation),
        r.reported.map_or("-", |x| yes(x.estimation)),
        belief_cell(&r.nominal),
        belief_cell(&r.estimation),
        e.final_error_m * 1e3,
        e.final_error_deg,
        e.peak_force_n,
        rest_cell(&r.nominal),
        rest_cell(&r.estimation),
    );
}
