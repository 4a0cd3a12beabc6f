//! Two sweeps of the same seeded trials compared trial by trial: on two engines (or two
//! plants), do the seated verdicts agree, and where they do not, at which step did the two
//! runs part?

use super::draw::{true_pose, Draw};
use super::merge::ShardDir;
use super::trial::{trial_options, TrialRow};
use crate::engine::EngineRef;
use crate::run::{run, RunOutcome};
use crate::seat::pose_error;
use crate::LabError;
use serde::Serialize;
use touchfit::task::{Task, Truth};
use touchfit_sim::PlantProfile;

/// The verdicts of two sweeps over the trials both ran.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Agreement {
    /// What the two sweeps ran on (`engine, plant` of each).
    pub sides: [String; 2],
    /// Trials both sweeps ran.
    pub trials: usize,
    /// Trials whose verdict with estimation agrees.
    pub agree_estimation: usize,
    /// Trials whose verdict without estimation agrees.
    pub agree_nominal: usize,
    /// Each disagreement, by trial and mode.
    pub disagreements: Vec<Disagreement>,
}

/// One trial and mode whose verdicts differ.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Disagreement {
    /// Trial number.
    pub trial: usize,
    /// With estimation (else the nominal plan).
    pub estimation: bool,
    /// B's offset (m) and turn (deg) in this trial.
    pub dx_m: f64,
    /// B's offset in y (m).
    pub dy_m: f64,
    /// B's turn about the table normal (deg).
    pub angle_deg: f64,
    /// Seated on each side.
    pub seated: [bool; 2],
    /// Why not, on each side (empty when seated).
    pub failure: [String; 2],
    /// Where the two runs parted, when re-run ([`divergence`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diverged: Option<Divergence>,
}

/// The first step at which two runs of one trial differ.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Divergence {
    /// The step (`None`: every step ended alike and only the release differed).
    pub step: Option<String>,
    /// How the runs differ there.
    pub what: String,
}

/// What "alike" means when two runs' steps are compared: a step's end time may differ by
/// this much (s; a guarded move ends on contact, so its time is where the contact was) ...
pub const STEP_TIME_TOLERANCE_S: f64 = 0.25;
/// ... and an update's estimates by this much (m, in the table plane) ...
pub const ESTIMATE_TOLERANCE_M: f64 = 2e-3;
/// ... and this much (deg, about the table normal).
pub const ESTIMATE_TOLERANCE_DEG: f64 = 0.5;

/// The label of a sweep folder's world: its engine and plant.
#[must_use]
pub fn side_label(s: &ShardDir) -> String {
    format!("{}, {}", s.meta.engine_or_rapier(), s.meta.plant_or_ideal())
}

/// Compares the verdicts of the sweeps in `a` and `b` trial by trial. Both must be sweeps of
/// the same task file, seed and ranges (so each trial number is the same draw); they may
/// differ in engine and plant. Trials only one of them ran are left out.
pub fn compare_verdicts(a: &ShardDir, b: &ShardDir) -> Result<Agreement, LabError> {
    let same = |what: &str, x: String, y: String| {
        if x == y {
            Ok(())
        } else {
            Err(LabError::Argument {
                argument: "sweep-compare",
                message: format!(
                    "the two sweeps differ in {what} ({x} in {}, {y} in {}): their trials are not the same draws",
                    a.dir.display(),
                    b.dir.display()
                ),
            })
        }
    };
    same("task", a.meta.task.clone(), b.meta.task.clone())?;
    same(
        "the task file's SHA-256",
        format!("{:?}", a.meta.task_sha256),
        format!("{:?}", b.meta.task_sha256),
    )?;
    same("--seed", a.meta.seed.to_string(), b.meta.seed.to_string())?;
    same(
        "--max-offset-m",
        a.meta.max_offset_m.to_string(),
        b.meta.max_offset_m.to_string(),
    )?;
    same(
        "--max-angle-deg",
        a.meta.max_angle_deg.to_string(),
        b.meta.max_angle_deg.to_string(),
    )?;
    let by_trial: std::collections::BTreeMap<usize, &TrialRow> =
        b.rows.iter().map(|r| (r.trial, r)).collect();
    let mut out = Agreement {
        sides: [side_label(a), side_label(b)],
        trials: 0,
        agree_estimation: 0,
        agree_nominal: 0,
        disagreements: Vec::new(),
    };
    for ra in &a.rows {
        let Some(rb) = by_trial.get(&ra.trial) else {
            continue;
        };
        if ra.sim_seed != rb.sim_seed || ra.dx_m != rb.dx_m || ra.dy_m != rb.dy_m {
            return Err(LabError::Argument {
                argument: "sweep-compare",
                message: format!("trial {}: the two sweeps drew different poses", ra.trial),
            });
        }
        out.trials += 1;
        for (estimation, sa, sb, fa, fb) in [
            (
                true,
                ra.seated_estimation,
                rb.seated_estimation,
                &ra.failure_estimation,
                &rb.failure_estimation,
            ),
            (
                false,
                ra.seated_nominal,
                rb.seated_nominal,
                &ra.failure_nominal,
                &rb.failure_nominal,
            ),
        ] {
            if sa == sb {
                if estimation {
                    out.agree_estimation += 1;
                } else {
                    out.agree_nominal += 1;
                }
                continue;
            }
            out.disagreements.push(Disagreement {
                trial: ra.trial,
                estimation,
                dx_m: ra.dx_m,
                dy_m: ra.dy_m,
                angle_deg: ra.angle_deg,
                seated: [sa, sb],
                failure: [fa.clone(), fb.clone()],
                diverged: None,
            });
        }
    }
    Ok(out)
}

/// The draw of a sweep row (its trial, simulator seed and B's offset and turn).
#[must_use]
pub fn draw_of(r: &TrialRow) -> Draw {
    Draw {
        trial: r.trial,
        sim_seed: r.sim_seed,
        dx: r.dx_m,
        dy: r.dy_m,
        angle: r.angle_deg.to_radians(),
        dz: r.dz_m,
        tilt: [r.tilt_x_deg.to_radians(), r.tilt_y_deg.to_radians()],
    }
}

/// Runs trial `d` in one mode on both worlds (`worlds[k]`: engine and plant) and finds the
/// first step at which the runs differ ([`first_difference`]).
pub fn divergence(
    task: &Task,
    truth: &Truth,
    d: &Draw,
    estimation: bool,
    worlds: [(&EngineRef, &PlantProfile); 2],
) -> Result<Divergence, LabError> {
    let x_wb = true_pose(&task.x_wb_nominal, d);
    let one = |(engine, plant): (&EngineRef, &PlantProfile)| {
        run(
            task,
            truth,
            &trial_options(d, x_wb, plant, engine, estimation),
        )
    };
    let (a, b) = (one(worlds[0])?, one(worlds[1])?);
    Ok(first_difference(
        [worlds[0].0.name(), worlds[1].0.name()],
        &a,
        &b,
    ))
}

/// The first step at which two runs of the same trial differ: one ran a step the other did
/// not reach, the step stopped for another reason, ended more than
/// [`STEP_TIME_TOLERANCE_S`] apart, its estimate updated the model in one run only, or the
/// update after it differs by more than [`ESTIMATE_TOLERANCE_M`] or
/// [`ESTIMATE_TOLERANCE_DEG`]. When every step ended alike, the difference is in the release
/// and the seat test.
#[must_use]
pub fn first_difference(names: [&str; 2], a: &RunOutcome, b: &RunOutcome) -> Divergence {
    let (sa, sb) = (&a.execution.steps, &b.execution.steps);
    let ended = |o: &RunOutcome| {
        o.failure
            .as_ref()
            .map_or_else(|| "it ended".to_string(), ToString::to_string)
    };
    for k in 0..sa.len().max(sb.len()) {
        let (x, y) = match (sa.get(k), sb.get(k)) {
            (Some(x), Some(y)) => (x, y),
            (Some(x), None) => {
                return Divergence {
                    step: Some(x.name.clone()),
                    what: format!("ran on {} only; on {}: {}", names[0], names[1], ended(b)),
                }
            }
            (None, Some(y)) => {
                return Divergence {
                    step: Some(y.name.clone()),
                    what: format!("ran on {} only; on {}: {}", names[1], names[0], ended(a)),
                }
            }
            (None, None) => unreachable!("k is below the longer length"),
        };
        let step = Some(x.name.clone());
        if x.stop.name() != y.stop.name() {
            return Divergence {
                step,
                what: format!(
                    "stopped on {} ({}), on {} ({})",
                    x.stop.name(),
                    names[0],
                    y.stop.name(),
                    names[1]
                ),
            };
        }
        if (x.t_end - y.t_end).abs() > STEP_TIME_TOLERANCE_S {
            return Divergence {
                step,
                what: format!(
                    "ended at {:.2} s ({}), at {:.2} s ({})",
                    x.t_end, names[0], y.t_end, names[1]
                ),
            };
        }
        let update = |o: &RunOutcome| {
            o.execution
                .updates
                .iter()
                .find(|u| u.step == x.name)
                .map(|u| u.x_wb)
        };
        match (update(a), update(b)) {
            (Some(ua), Some(ub)) => {
                let (dm, ddeg) = pose_error(&ua, &ub);
                if dm > ESTIMATE_TOLERANCE_M || ddeg > ESTIMATE_TOLERANCE_DEG {
                    return Divergence {
                        step,
                        what: format!(
                            "the estimates after it differ by {:.1} mm / {:.2} deg",
                            dm * 1e3,
                            ddeg
                        ),
                    };
                }
            }
            (None, None) => {}
            // One run's estimate updated the model and the other's did not (rejected, or set
            // aside): the runs part there even when every step ended alike.
            (ua, _) => {
                let (kept, other, o) = if ua.is_some() {
                    (names[0], names[1], b)
                } else {
                    (names[1], names[0], a)
                };
                let why = o
                    .execution
                    .set_aside
                    .iter()
                    .find(|s| s.step == x.name)
                    .map_or_else(|| ended(o), |s| format!("set aside: {}", s.cause));
                return Divergence {
                    step,
                    what: format!(
                        "its estimate updated the model on {kept} only; on {other}: {why}"
                    ),
                };
            }
        }
    }
    let rest = |o: &RunOutcome| {
        o.seat.as_ref().map_or_else(
            || "no seat test".to_string(),
            |s| {
                format!(
                    "A at rest {:.1} mm short, {:.2} deg off",
                    s.depth_m * 1e3,
                    s.axis_error_deg
                )
            },
        )
    };
    Divergence {
        step: None,
        what: format!(
            "every step ended alike; after the release: {} on {}, {} on {}",
            rest(a),
            names[0],
            rest(b),
            names[1]
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::{SweepMeta, SweepSpec};
    use crate::RunOptions;

    fn side(dir: &str, engine: &str, verdicts: &[(bool, bool)]) -> ShardDir {
        let spec = SweepSpec {
            trials: verdicts.len(),
            max_offset_m: 0.07,
            max_angle_deg: 30.0,
            max_height_m: 0.0,
            max_tilt_deg: 0.0,
            seed: 1,
            bins: 4,
            shard: None,
        };
        let meta = SweepMeta::of("cradle", &spec)
            .with_task_file("tasks/cradle.toml", "abc")
            .with_plant("realistic")
            .with_engine(engine);
        let rows = verdicts
            .iter()
            .enumerate()
            .map(|(trial, &(est, nom))| TrialRow {
                trial,
                sim_seed: 100 + trial as u64,
                dx_m: 0.01 * trial as f64,
                dy_m: -0.01,
                angle_deg: 3.0 * trial as f64,
                seated_estimation: est,
                seated_nominal: nom,
                failure_estimation: if est { String::new() } else { "short".into() },
                failure_nominal: if nom { String::new() } else { "jammed".into() },
                ..TrialRow::default()
            })
            .collect();
        ShardDir {
            dir: dir.into(),
            meta,
            rows,
            wall_time_s: 1.0,
        }
    }

    #[test]
    fn verdicts_are_compared_trial_by_trial() {
        let a = side(
            "a",
            "rapier",
            &[(true, false), (true, true), (false, false), (true, false)],
        );
        let b = side(
            "b",
            "mujoco",
            &[(true, false), (false, true), (false, true), (true, false)],
        );
        let g = compare_verdicts(&a, &b).unwrap();
        assert_eq!(g.sides, ["rapier, realistic", "mujoco, realistic"]);
        assert_eq!((g.trials, g.agree_estimation, g.agree_nominal), (4, 3, 3));
        let d: Vec<(usize, bool)> = g
            .disagreements
            .iter()
            .map(|d| (d.trial, d.estimation))
            .collect();
        assert_eq!(d, [(1, true), (2, false)]);
        assert_eq!(g.disagreements[0].seated, [true, false]);
        assert_eq!(
            g.disagreements[0].failure,
            [String::new(), "short".to_string()]
        );
        assert!((g.disagreements[1].angle_deg - 6.0).abs() < 1e-12);
        // A trial only one side ran is left out.
        let mut short = b.clone();
        short.rows.truncate(2);
        assert_eq!(compare_verdicts(&a, &short).unwrap().trials, 2);
    }

    #[test]
    fn an_estimate_that_updated_the_model_in_one_run_only_is_where_the_runs_part() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tasks");
        let text = std::fs::read_to_string(root.join("cradle.toml")).unwrap();
        let loaded =
            touchfit::task::LoadedTask::from_toml_str(&text, "cradle.toml", &root).unwrap();
        let (task, truth) = (loaded.task, loaded.truth.unwrap());
        let opts = RunOptions {
            estimation: true,
            ..RunOptions::default()
        };
        let a = run(&task, &truth, &opts).unwrap();
        let mut b = run(&task, &truth, &opts).unwrap();
        // The same run twice: nothing parts them.
        let same = first_difference(["a", "b"], &a, &b);
        assert_eq!(same.step, None, "{}", same.what);
        // b as a run whose last estimate was rejected or set aside after the same motion
        // leaves it (as seed 1's trial 84, whose put-down estimate rapier set aside and
        // MuJoCo kept).
        let last = b.execution.updates.pop().unwrap();
        let d = first_difference(["a", "b"], &a, &b);
        assert_eq!(d.step.as_deref(), Some(last.step.as_str()));
        assert!(
            d.what
                .starts_with("its estimate updated the model on a only; on b: "),
            "{}",
            d.what
        );
        let d = first_difference(["b", "a"], &b, &a);
        assert!(d.what.contains("on a only; on b: "), "{}", d.what);
    }

    #[test]
    fn sweeps_of_other_draws_are_refused() {
        let a = side("a", "rapier", &[(true, true), (true, true)]);
        let mut b = side("b", "mujoco", &[(true, true), (true, true)]);
        b.meta.seed = 2;
        let e = compare_verdicts(&a, &b).unwrap_err().to_string();
        assert!(
            e.contains("--seed") && e.contains("not the same draws"),
            "{e}"
        );
        let mut c = side("c", "mujoco", &[(true, true), (true, true)]);
        c.rows[1].dx_m += 1e-3;
        let e = compare_verdicts(&a, &c).unwrap_err().to_string();
        assert!(
            e.contains("trial 1") && e.contains("different poses"),
            "{e}"
        );
        let mut d = side("d", "mujoco", &[(true, true)]);
        d.meta.task_sha256 = Some("other".into());
        let e = compare_verdicts(&a, &d).unwrap_err().to_string();
        assert!(e.contains("SHA-256"), "{e}");
    }
}
