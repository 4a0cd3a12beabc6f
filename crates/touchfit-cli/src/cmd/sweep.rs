//! `touchfit sweep`: success rate against the initial error of B, with and without
//! estimation (beyond the dissertation's three trials, Fig. 41).
//!
//! Trial `i` draws its true pose of B from its own random stream (ChaCha8 seeded by `--seed`,
//! stream `i`), so a trial's pose and simulator seed do not depend on which other trials ran,
//! in what order or on how many workers: an interrupted sweep resumed with `--resume` gives the
//! same results as one run straight through. The offset is drawn uniform in distance from the
//! nominal position (0 to `--max-offset-m`) and uniform in direction in the table plane; the
//! rotation about the table normal uniform in [-A, A]. Uniform in distance (not in area) puts
//! as many trials in each offset bin, which is what a success curve against offset needs.

use crate::assembly::{run_once, RunOptions};
use crate::plots::{self, Bin};
use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;
use touchfit::{Pose, TaskSpec};

/// Arguments of `touchfit sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The task file (TOML), e.g. tasks/cradle.toml.
    pub task: PathBuf,
    /// Number of trials (each runs with and without estimation).
    #[arg(long)]
    pub trials: usize,
    /// Largest offset of B from its nominal position in the table plane (m).
    #[arg(long, default_value_t = 0.07)]
    pub max_offset_m: f64,
    /// Largest rotation of B about the table normal (deg), drawn in [-A, A].
    #[arg(long, default_value_t = 30.0)]
    pub max_angle_deg: f64,
    /// Seed of the draws.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Simulations at once (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Output folder: sweep.csv (trial by trial), sweep.json, success.png.
    #[arg(long, default_value = "out/sweep")]
    pub out: PathBuf,
    /// Continue an interrupted sweep in OUT, skipping the trials sweep.csv already has.
    #[arg(long)]
    pub resume: bool,
    /// Number of bins over offset and over angle in the summary.
    #[arg(long, default_value_t = 7)]
    pub bins: usize,
}

/// A trial's draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Draw {
    /// Trial index.
    pub trial: usize,
    /// Seed of the simulator's sensor noise.
    pub sim_seed: u64,
    /// Offset of B in world x and y (m).
    pub dx: f64,
    /// See `dx`.
    pub dy: f64,
    /// Rotation about the table normal (rad).
    pub angle: f64,
}

/// Trial `trial`'s draw: its own ChaCha8 stream, independent of every other trial.
pub fn draw(seed: u64, trial: usize, max_offset_m: f64, max_angle_rad: f64) -> Draw {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(trial as u64);
    let r = max_offset_m * rng.random::<f64>();
    let phi = std::f64::consts::TAU * rng.random::<f64>();
    let angle = max_angle_rad * (2.0 * rng.random::<f64>() - 1.0);
    Draw {
        trial,
        sim_seed: rng.random::<u64>() >> 1,
        dx: r * phi.cos(),
        dy: r * phi.sin(),
        angle,
    }
}

/// The true pose of B for a draw: the nominal pose turned by `angle` about the table normal
/// through B's origin and shifted by (dx, dy) in the table plane.
pub fn true_pose(nominal: &Pose, d: &Draw) -> Pose {
    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), d.angle);
    let mut x = *nominal;
    x.rotation = rot * nominal.rotation;
    x.translation = Translation3::from(nominal.translation.vector + Vector3::new(d.dx, d.dy, 0.0));
    x
}

/// One finished trial: a row of sweep.csv.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRow {
    /// Trial index.
    pub trial: usize,
    /// Simulator seed.
    pub sim_seed: u64,
    /// Offset in world x (m).
    pub dx_m: f64,
    /// Offset in world y (m).
    pub dy_m: f64,
    /// Offset distance (m).
    pub offset_m: f64,
    /// Rotation about the table normal (deg, signed).
    pub angle_deg: f64,
    /// Seated with estimation.
    pub seated_estimation: bool,
    /// Seated without estimation.
    pub seated_nominal: bool,
    /// Why not, with estimation (empty when seated).
    pub failure_estimation: String,
    /// Why not, without estimation.
    pub failure_nominal: String,
    /// Class of the estimation run's failure (empty when seated), see `classify`.
    pub breakdown: String,
    /// Final estimate's translation error in the table plane (m).
    pub estimate_error_m: f64,
    /// Final estimate's rotation error about the table normal (deg).
    pub estimate_error_deg: f64,
    /// Sigma of the estimated rotation about the table normal (deg; NaN if none).
    pub sigma_rz_deg: f64,
    /// Sigma of the side face's offset along its normal (m; NaN if none).
    pub sigma_tn_m: f64,
    /// Peak contact force between the parts with estimation (N).
    pub peak_force_estimation_n: f64,
    /// Wall time of both runs (s); not part of the results' identity.
    pub wall_s: f64,
}

/// Classifies why an estimation run did not seat: where the assumption "the initial estimate
/// brings the right features into contact" broke, and in which step.
pub fn classify(report: &Value) -> String {
    if report["success"].as_bool() == Some(true) {
        return String::new();
    }
    let failure = report["failure"].as_str().unwrap_or("");
    // The executor's failures name the step as "step `name`".
    let step = failure
        .split("step `")
        .nth(1)
        .and_then(|r| r.split('`').next())
        .unwrap_or("");
    let kind = report["steps"].as_array().and_then(|s| {
        s.iter()
            .find(|x| x["name"] == step)
            .and_then(|x| x["kind"].as_str().map(str::to_string))
    });
    if failure.contains("without reaching contact") {
        match kind.as_deref() {
            Some("Guarded") => format!("guarded move `{step}` missed the face"),
            _ => format!("`{step}` ended without reaching contact"),
        }
    } else if failure.starts_with("estimation") {
        format!("no usable contact data from `{step}`")
    } else if failure.starts_with("singular") {
        format!("path of `{step}` went singular")
    } else if failure.starts_with("unreachable") {
        format!("a pose of `{step}` was out of reach")
    } else if failure.starts_with("plan") || failure.starts_with("robot") {
        format!("planning or the robot failed in `{step}`")
    } else {
        let em = report["final_error_m"].as_f64().unwrap_or(f64::NAN);
        let ed = report["final_error_deg"].as_f64().unwrap_or(f64::NAN);
        if em < 0.002 && ed < 0.5 {
            "estimate good, insertion jammed".into()
        } else {
            "estimate off (another feature touched), insertion jammed".into()
        }
    }
}

fn sigma_of(report: &Value, dof: &str, step_kind: &str) -> f64 {
    report["estimates"]
        .as_array()
        .and_then(|es| {
            es.iter()
                .rev()
                .find(|e| e["estimator"] == step_kind)
                .and_then(|e| e["sigma"][dof].as_f64())
        })
        .unwrap_or(f64::NAN)
}

/// Runs one trial with and without estimation.
pub fn run_trial(task: &TaskSpec, d: &Draw) -> Result<TrialRow> {
    let t0 = Instant::now();
    let x_wb = true_pose(&task.x_wb_nominal, d);
    let one = |estimation: bool| {
        run_once(
            task,
            &RunOptions {
                estimation,
                seed: d.sim_seed,
                x_wb_true: Some(x_wb),
                out: None,
            },
        )
        .with_context(|| format!("trial {}", d.trial))
    };
    let e = one(true)?;
    let n = one(false)?;
    let failure = |r: &Value| r["failure"].as_str().unwrap_or("").to_string();
    Ok(TrialRow {
        trial: d.trial,
        sim_seed: d.sim_seed,
        dx_m: d.dx,
        dy_m: d.dy,
        offset_m: d.dx.hypot(d.dy),
        angle_deg: d.angle.to_degrees(),
        seated_estimation: e.success,
        seated_nominal: n.success,
        failure_estimation: if e.success {
            String::new()
        } else {
            failure(&e.report)
        },
        failure_nominal: if n.success {
            String::new()
        } else {
            failure(&n.report)
        },
        breakdown: classify(&e.report),
        estimate_error_m: e.report["final_error_m"].as_f64().unwrap_or(f64::NAN),
        estimate_error_deg: e.report["final_error_deg"].as_f64().unwrap_or(f64::NAN),
        sigma_rz_deg: sigma_of(&e.report, "rz", "PlaneYaw").to_degrees(),
        sigma_tn_m: sigma_of(&e.report, "t_n", "PlaneYaw"),
        peak_force_estimation_n: e.report["peak_force_n"].as_f64().unwrap_or(f64::NAN),
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// Reads the finished trials of a sweep.csv (a partly written last line, from a kill in
/// mid-write, is dropped).
pub fn read_rows(path: &Path) -> Result<Vec<TrialRow>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    // Only complete lines count: a row is written with its newline in one call.
    let complete = match text.rfind('\n') {
        Some(k) => &text[..=k],
        None => "",
    };
    let mut rd = csv::Reader::from_reader(complete.as_bytes());
    let mut rows = Vec::new();
    for (k, r) in rd.deserialize().enumerate() {
        let row: TrialRow = r.with_context(|| format!("{}: row {}", path.display(), k + 2))?;
        rows.push(row);
    }
    Ok(rows)
}

fn csv_line(row: &TrialRow, header: bool) -> Result<String> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(header)
        .from_writer(Vec::new());
    w.serialize(row)?;
    Ok(String::from_utf8(w.into_inner()?)?)
}

/// Whether `v` falls in bin `k` of `n` equal bins over [0, hi]: half-open [lo, up), the last
/// bin closed, so every value in range is in exactly one bin.
fn in_bin(v: f64, k: usize, n: usize, hi: f64) -> bool {
    let w = hi / n as f64;
    let (lo, up) = (w * k as f64, w * (k + 1) as f64);
    v >= lo && (v < up || (k + 1 == n && v <= up))
}

/// Success-rate bins over `value(row)` in [0, hi], `n` bins.
fn bins(rows: &[TrialRow], n: usize, hi: f64, value: impl Fn(&TrialRow) -> f64) -> Vec<Bin> {
    let w = hi / n as f64;
    (0..n)
        .map(|k| {
            let (lo, up) = (w * k as f64, w * (k + 1) as f64);
            let inside: Vec<&TrialRow> =
                rows.iter().filter(|r| in_bin(value(r), k, n, hi)).collect();
            let sw = inside.iter().filter(|r| r.seated_estimation).count();
            let so = inside.iter().filter(|r| r.seated_nominal).count();
            Bin {
                lo,
                hi: up,
                n: inside.len(),
                success_with: sw,
                success_without: so,
                ci_with: plots::wilson_interval(sw, inside.len(), 1.959964),
                ci_without: plots::wilson_interval(so, inside.len(), 1.959964),
            }
        })
        .collect()
}

fn bin_json(
    (k, b): (usize, &Bin),
    n: usize,
    hi: f64,
    unit: &str,
    rows: &[TrialRow],
    value: &dyn Fn(&TrialRow) -> f64,
) -> Value {
    let rate = |s: usize| {
        if b.n == 0 {
            Value::Null
        } else {
            json!(s as f64 / b.n as f64)
        }
    };
    let mut reasons: BTreeMap<String, usize> = BTreeMap::new();
    for r in rows
        .iter()
        .filter(|r| !r.breakdown.is_empty() && in_bin(value(r), k, n, hi))
    {
        *reasons.entry(r.breakdown.clone()).or_default() += 1;
    }
    json!({
        format!("lo_{unit}"): b.lo, format!("hi_{unit}"): b.hi, "n": b.n,
        "success_estimation": rate(b.success_with), "ci95_estimation": [b.ci_with.0, b.ci_with.1],
        "success_nominal": rate(b.success_without), "ci95_nominal": [b.ci_without.0, b.ci_without.1],
        "estimation_failures": reasons,
    })
}

fn offset_of(r: &TrialRow) -> f64 {
    r.offset_m
}

fn angle_of(r: &TrialRow) -> f64 {
    r.angle_deg.abs()
}

/// sweep.json's content from the finished rows (sorted by trial) and their bins over offset
/// (`bo`) and |angle| (`ba`).
pub fn summary(
    args: &SweepArgs,
    task: &TaskSpec,
    rows: &[TrialRow],
    bo: &[Bin],
    ba: &[Bin],
    wall_s: f64,
) -> Value {
    let n = rows.len();
    let with = rows.iter().filter(|r| r.seated_estimation).count();
    let without = rows.iter().filter(|r| r.seated_nominal).count();
    let mut reasons: BTreeMap<String, usize> = BTreeMap::new();
    for r in rows.iter().filter(|r| !r.breakdown.is_empty()) {
        *reasons.entry(r.breakdown.clone()).or_default() += 1;
    }
    // Where estimation stops helping: the first bin (from small errors up) whose success rate
    // with estimation falls below 90 %.
    let first_below = |bs: &[Bin]| {
        bs.iter()
            .find(|b| b.n > 0 && (b.success_with as f64) < 0.9 * b.n as f64)
            .map(|b| b.lo)
    };
    let consistent: Vec<f64> = rows
        .iter()
        .filter(|r| r.seated_estimation && r.sigma_rz_deg > 0.0)
        .map(|r| (r.estimate_error_deg / r.sigma_rz_deg).abs())
        .collect();
    let median = |mut v: Vec<f64>| {
        if v.is_empty() {
            return f64::NAN;
        }
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    json!({
        "task": task.name,
        "trials": args.trials,
        "finished": n,
        "seed": args.seed,
        "max_offset_m": args.max_offset_m,
        "max_angle_deg": args.max_angle_deg,
        "draw": "offset uniform in distance [0, max_offset_m] and uniform in direction in the table plane; rotation about the table normal uniform in [-max_angle_deg, max_angle_deg]; trial i from ChaCha8 stream i of the seed",
        "summary": {
            "success_estimation": if n > 0 { json!(with as f64 / n as f64) } else { Value::Null },
            "ci95_estimation": plots::wilson_interval(with, n, 1.959964),
            "success_nominal": if n > 0 { json!(without as f64 / n as f64) } else { Value::Null },
            "ci95_nominal": plots::wilson_interval(without, n, 1.959964),
            "estimation_failures": reasons,
            "estimation_below_90_percent_from_offset_m": first_below(bo),
            "estimation_below_90_percent_from_angle_deg": first_below(ba),
            "estimation_at_least_nominal_in_every_bin": bo.iter().chain(ba.iter()).all(|b| b.success_with >= b.success_without),
            "median_rotation_error_over_sigma": median(consistent),
            "by_offset": bo.iter().enumerate().map(|kb| bin_json(kb, bo.len(), args.max_offset_m, "m", rows, &offset_of)).collect::<Vec<_>>(),
            "by_angle": ba.iter().enumerate().map(|kb| bin_json(kb, ba.len(), args.max_angle_deg, "deg", rows, &angle_of)).collect::<Vec<_>>(),
        },
        "wall_time_s": wall_s,
        "trials_data": rows,
    })
}

/// Runs the command.
pub fn run(a: &SweepArgs) -> Result<()> {
    if a.trials == 0 {
        bail!("--trials: must be at least 1");
    }
    if !(a.max_offset_m.is_finite() && a.max_offset_m > 0.0) {
        bail!(
            "--max-offset-m: must be a positive number of metres, found {}",
            a.max_offset_m
        );
    }
    if !(a.max_angle_deg.is_finite() && a.max_angle_deg > 0.0 && a.max_angle_deg <= 180.0) {
        bail!(
            "--max-angle-deg: must be in (0, 180], found {}",
            a.max_angle_deg
        );
    }
    if a.bins == 0 {
        bail!("--bins: must be at least 1");
    }
    let task = TaskSpec::from_file(&a.task)?;
    touchfit::preflight(&task)
        .map_err(|e| anyhow::anyhow!("task {}: {e} (checked before any motion)", task.name))?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let csv_path = a.out.join("sweep.csv");
    let meta_path = a.out.join("sweep-args.json");
    let meta = json!({
        "task": task.name, "trials": a.trials, "seed": a.seed,
        "max_offset_m": a.max_offset_m, "max_angle_deg": a.max_angle_deg,
    });
    let mut done: Vec<TrialRow> = Vec::new();
    if csv_path.exists() {
        if !a.resume {
            bail!(
                "{} exists: pass --resume to continue that sweep, or choose another --out",
                csv_path.display()
            );
        }
        let old: Value = serde_json::from_str(
            &std::fs::read_to_string(&meta_path)
                .with_context(|| format!("cannot read {}", meta_path.display()))?,
        )
        .with_context(|| format!("{} is not JSON", meta_path.display()))?;
        for k in ["task", "seed", "max_offset_m", "max_angle_deg"] {
            if old[k] != meta[k] {
                bail!(
                    "--resume: {} was made with {k} = {}, not {}",
                    a.out.display(),
                    old[k],
                    meta[k]
                );
            }
        }
        done = read_rows(&csv_path)?;
        // Rewrite the file with only its complete rows, so appends follow a clean line.
        let mut text = String::new();
        for (k, r) in done.iter().enumerate() {
            text.push_str(&csv_line(r, k == 0)?);
        }
        if done.is_empty() {
            text.clear();
        }
        std::fs::write(&csv_path, text)
            .with_context(|| format!("cannot write {}", csv_path.display()))?;
    } else {
        std::fs::write(&meta_path, serde_json::to_string_pretty(&meta)?)
            .with_context(|| format!("cannot write {}", meta_path.display()))?;
    }
    let finished: std::collections::HashSet<usize> = done.iter().map(|r| r.trial).collect();
    let todo: Vec<Draw> = (0..a.trials)
        .filter(|i| !finished.contains(i))
        .map(|i| draw(a.seed, i, a.max_offset_m, a.max_angle_deg.to_radians()))
        .collect();

    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&csv_path)
        .with_context(|| format!("cannot open {}", csv_path.display()))?;
    let header_needed = done.is_empty();
    let sink = Mutex::new((file, header_needed));
    let bar = ProgressBar::with_draw_target(
        Some(a.trials as u64),
        if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} trials  {elapsed} (eta {eta})  {msg}")
            .expect("a valid template"),
    );
    bar.set_position(done.len() as u64);
    let jobs = a.jobs.unwrap_or_else(rayon::current_num_threads).max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("cannot start the worker threads")?;
    let t0 = Instant::now();
    let results: Vec<Result<TrialRow>> = pool.install(|| {
        todo.par_iter()
            .map(|d| {
                let row = run_trial(&task, d)?;
                {
                    use std::io::Write;
                    let mut g = sink.lock().expect("no worker panics while writing");
                    let line = csv_line(&row, g.1)?;
                    g.1 = false;
                    // One write per row, newline included, then flushed: a kill loses at most
                    // the row being written, which --resume drops and reruns.
                    g.0.write_all(line.as_bytes())
                        .and_then(|()| g.0.flush())
                        .with_context(|| format!("cannot append to {}", csv_path.display()))?;
                }
                bar.inc(1);
                Ok(row)
            })
            .collect()
    });
    bar.finish_and_clear();
    for r in results {
        done.push(r?);
    }
    done.sort_by_key(|r| r.trial);
    let wall = t0.elapsed().as_secs_f64();
    let bo = bins(&done, a.bins, a.max_offset_m, offset_of);
    let ba = bins(&done, a.bins, a.max_angle_deg, angle_of);
    let s = summary(a, &task, &done, &bo, &ba, wall);
    std::fs::write(a.out.join("sweep.json"), serde_json::to_string_pretty(&s)?)
        .with_context(|| format!("cannot write {}", a.out.join("sweep.json").display()))?;
    plots::success_png(
        &a.out.join("success.png"),
        &bo,
        &ba,
        &plots::dissertation_markers(),
        &format!(
            "{}: seated against the initial error of B ({} trials)",
            task.name,
            done.len()
        ),
    )?;
    let sm = &s["summary"];
    println!(
        "{} trials: seated with estimation {:.0} %, without {:.0} %",
        done.len(),
        sm["success_estimation"].as_f64().unwrap_or(f64::NAN) * 100.0,
        sm["success_nominal"].as_f64().unwrap_or(f64::NAN) * 100.0
    );
    println!("by offset (m)      n   with estimation       nominal");
    for b in &bo {
        print_bin(b, "m");
    }
    println!("by |angle| (deg)   n   with estimation       nominal");
    for b in &ba {
        print_bin(b, "deg");
    }
    if let Some(r) = sm["estimation_failures"].as_object() {
        if !r.is_empty() {
            println!("estimation runs that did not seat, by cause:");
            for (k, v) in r {
                println!("  {v:>4}  {k}");
            }
        }
    }
    println!(
        "wrote {}/sweep.csv, sweep.json, success.png ({wall:.0} s)",
        a.out.display()
    );
    Ok(())
}

fn print_bin(b: &Bin, unit: &str) {
    let pct = |s: usize| {
        if b.n == 0 {
            "   -".to_string()
        } else {
            format!("{:>3.0} %", 100.0 * s as f64 / b.n as f64)
        }
    };
    let prec = if unit == "m" { 3 } else { 1 };
    println!(
        "{:>6.prec$}-{:<6.prec$} {:>4}   {} [{:>3.0}, {:>3.0}]   {} [{:>3.0}, {:>3.0}]",
        b.lo,
        b.hi,
        b.n,
        pct(b.success_with),
        b.ci_with.0 * 100.0,
        b.ci_with.1 * 100.0,
        pct(b.success_without),
        b.ci_without.0 * 100.0,
        b.ci_without.1 * 100.0,
    );
}
