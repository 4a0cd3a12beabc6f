//! Wall time per simulated assembly: the cradle task end to end (planning, path conversion,
//! the 500 Hz controller on the simulator, estimation, scoring), with and without estimation,
//! the pair of the two a sweep's trial makes (the second replaying the beginning it shares
//! with the first, next to the two runs made one after the other), and sweep throughput, on
//! the ideal plant and on the realistic one (`touchfit sweep`'s default), with rapier and,
//! in a binary built with MuJoCo, with MuJoCo; and on both plants with the arm's own chain
//! dynamics stepping free space (engine `rapier-chain`). The ideal plant's rapier
//! rows keep their first names; the others say their plant and engine.

use super::BenchRow;
use std::path::Path;
use std::time::Instant;
use touchfit::task::{LoadedTask, Task, Truth};
use touchfit_lab::stats::median;
use touchfit_lab::sweep::{draw, run_trial_on};
use touchfit_lab::{EngineRef, PlantProfile, Rapier, RapierChain, RunOptions};

/// The cradle task file: `tasks/cradle.toml` under the working directory, else the one of
/// the source tree the binary was built from.
fn cradle() -> Option<(Task, Truth)> {
    let here = Path::new("tasks/cradle.toml");
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks/cradle.toml");
    [here.to_path_buf(), built]
        .iter()
        .find(|p| p.exists())
        .and_then(|p| LoadedTask::from_file(p).ok())
        .and_then(|l| Some((l.task, l.truth?)))
}

/// A plant and an engine to measure, and what their rows' names add.
struct World {
    plant: PlantProfile,
    engine: EngineRef,
    /// Appended to the row names: "" for the ideal plant on rapier (the rows' first names).
    suffix: String,
}

/// The ideal and the realistic plant on each engine the binary has.
fn worlds() -> Vec<World> {
    let mut engines = vec![("", EngineRef::new(Rapier))];
    if let Ok(m) = crate::engine::engine("mujoco") {
        engines.push((" (mujoco)", m));
    }
    let mut out = Vec::new();
    for (tag, engine) in engines {
        for (plant, name) in [
            (PlantProfile::Ideal, ""),
            (PlantProfile::realistic(), ", realistic plant"),
        ] {
            out.push(World {
                plant,
                engine: engine.clone(),
                suffix: format!("{name}{tag}"),
            });
        }
    }
    // rapier with the arm's own chain dynamics stepping free space (engine `rapier-chain`,
    // opt-in), on both plants, side by side with rapier's rows (the realistic plant's
    // rows first had it alone).
    out.push(World {
        plant: PlantProfile::realistic(),
        engine: EngineRef::new(RapierChain),
        suffix: ", realistic plant, chain dynamics in free space".into(),
    });
    out.push(World {
        plant: PlantProfile::Ideal,
        engine: EngineRef::new(RapierChain),
        suffix: ", ideal plant, chain dynamics in free space".into(),
    });
    out
}

/// Measures the rows (median of repeated runs; one with `quick`).
pub fn run(quick: bool) -> Vec<BenchRow> {
    let Some((task, truth)) = cradle() else {
        return Vec::new();
    };
    let mut rows = Vec::new();
    for w in worlds() {
        rows.extend(world_rows(&task, &truth, &w, quick));
    }
    rows
}

/// The assembly wall times and the sweep throughput in world `w`.
fn world_rows(task: &Task, truth: &Truth, w: &World, quick: bool) -> Vec<BenchRow> {
    let reps = if quick { 1 } else { 5 };
    let plant_note = match w.plant {
        PlantProfile::Ideal => "ideal plant".to_string(),
        _ => "realistic plant drawn from seed 1".to_string(),
    };
    let mut rows = Vec::new();
    let opts = |estimation| RunOptions {
        estimation,
        seed: 1,
        x_wb_true: None,
        logs: None,
        plant: w.plant.clone(),
        engine: w.engine.clone(),
        strategy: Default::default(),
    };
    // The two single runs' medians, for the pair's row.
    let mut singles = 0.0;
    for estimation in [true, false] {
        let mut walls = Vec::new();
        let mut sim_s = 0.0;
        for _ in 0..reps {
            let t0 = Instant::now();
            let Ok(o) = touchfit_lab::run(task, truth, &opts(estimation)) else {
                return rows;
            };
            walls.push(t0.elapsed().as_secs_f64());
            sim_s = o.execution.end_time;
        }
        let wall = median(walls);
        singles += wall;
        let label = if estimation {
            "with estimation"
        } else {
            "without estimation"
        };
        rows.push(BenchRow::new(
            "assembly",
            &format!("cradle assembly wall time, {label}{}", w.suffix),
            wall,
            "s",
            format!(
                "tasks/cradle.toml, B at Eq. 71, {plant_note}, {}, median of {reps}; {sim_s:.1} s simulated ({:.0}x real time)",
                w.engine.name(),
                sim_s / wall
            ),
        ));
    }
    // The pair a sweep trial makes: the run without estimation replays the beginning it
    // shares with the run with estimation (touchfit_lab::run_pair).
    let mut walls = Vec::new();
    let mut shared = 0;
    for _ in 0..reps {
        let t0 = Instant::now();
        let Ok(p) = touchfit_lab::run_pair(task, truth, &opts(true)) else {
            return rows;
        };
        walls.push(t0.elapsed().as_secs_f64());
        shared = p.shared_ticks;
    }
    let pair = median(walls);
    rows.push(BenchRow::new(
        "assembly",
        &format!("cradle run pair wall time (with and without estimation){}", w.suffix),
        pair,
        "s",
        format!(
            "tasks/cradle.toml, B at Eq. 71, {plant_note}, {}, median of {reps}; the second run replays the first one's {shared} shared ticks; {:.2} of the two runs made one after the other ({singles:.3} s, the rows above)",
            w.engine.name(),
            pair / singles
        ),
    ));
    // Sweep throughput: trials (each with and without estimation) drawn as `touchfit sweep`
    // draws them, run on every core.
    let trials = if quick { 2 } else { 8 };
    let t0 = Instant::now();
    let ok = {
        use rayon::prelude::*;
        (0..trials)
            .into_par_iter()
            .map(|i| {
                let d = draw(1, i, 0.07, 30f64.to_radians());
                run_trial_on(task, truth, &d, &w.plant, &w.engine).is_ok()
            })
            .filter(|&ok| ok)
            .count()
    };
    let wall = t0.elapsed().as_secs_f64();
    if ok == trials {
        rows.push(BenchRow::new(
            "assembly",
            &format!("sweep throughput (cradle, 7 cm / 30 deg){}", w.suffix),
            trials as f64 / wall * 60.0,
            "trials/min",
            format!(
                "{trials} trials of `touchfit sweep` (each run with and without estimation, the second replaying the beginning they share), {plant_note} per trial, {}, on {} threads",
                w.engine.name(),
                rayon::current_num_threads()
            ),
        ));
    }
    rows
}
