//! `touchfit sweep`: success rate against the initial error of B, with and without
//! estimation. The draws, trials, bins, resume and summary are the lab's
//! (`touchfit_lab::sweep`), and so are the shards; this file parses the arguments, shows
//! progress, writes sweep.json and success.png and prints the summary (also for
//! `touchfit sweep-merge`).

use crate::plots::{self, Bin};
use crate::task_file::TaskFile;
use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;
use touchfit::task::{preflight, LoadedTask};
use touchfit_lab::sweep::{
    run_trials_on, summarise, Shard, SweepMeta, SweepOutput, SweepRecord, SweepSpec,
};
use touchfit_lab::LabError;

/// Arguments of `touchfit sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The task file (TOML), e.g. tasks/cradle.toml (default: the built-in cradle task).
    pub task: Option<PathBuf>,
    /// The simulated plant: ideal, realistic, or a plant profile TOML file (default: the
    /// task's `[truth] plant`, else realistic).
    #[arg(long)]
    pub plant: Option<String>,
    /// The physics engine: rapier (default), rapier-chain (rapier with the arm's own chain
    /// dynamics stepping free space, docs/sim.md) or mujoco (a binary built with
    /// `--features mujoco`, see docs/engines.md).
    #[arg(long, default_value = "rapier")]
    pub engine: String,
    /// Number of trials (each runs with and without estimation).
    #[arg(long, value_parser = crate::args::count_in::<1, { touchfit_lab::sweep::MAX_TRIALS }>)]
    pub trials: usize,
    /// Largest offset of B from its nominal position in the table plane (m).
    #[arg(long, default_value_t = 0.07)]
    pub max_offset_m: f64,
    /// Largest rotation of B about the table normal (deg), drawn in [-A, A].
    #[arg(long, default_value_t = 30.0)]
    pub max_angle_deg: f64,
    /// Largest change of B's height (m), drawn in [-H, H] (default 0: B stays at its height).
    #[arg(long, default_value_t = 0.0)]
    pub max_height_m: f64,
    /// Largest tilt of B's table normal (deg), uniform in angle about a direction uniform in
    /// the table plane (default 0: B stays level).
    #[arg(long, default_value_t = 0.0)]
    pub max_tilt_deg: f64,
    /// Seed of the draws.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Simulations at once (default: all cores).
    #[arg(long, value_parser = crate::args::count_in::<1, { touchfit_lab::MAX_JOBS }>)]
    pub jobs: Option<usize>,
    /// Output folder: sweep.csv (trial by trial), sweep.json, success.png.
    #[arg(long, default_value = "out/sweep")]
    pub out: PathBuf,
    /// Continue an interrupted sweep in OUT, skipping the trials sweep.csv already has.
    #[arg(long)]
    pub resume: bool,
    /// Number of bins over offset and over angle in the summary.
    #[arg(long, default_value_t = 7, value_parser = crate::args::count_in::<1, { touchfit_lab::sweep::MAX_BINS }>)]
    pub bins: usize,
    /// Run only shard K of N, the trials i with i mod N = K (e.g. 0/3), for a sweep split
    /// across machines; `touchfit sweep-merge` joins the shards' folders.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Print sweep.json's content on stdout instead of the summary table.
    #[arg(long)]
    pub json: bool,
}

fn progress_bar(trials: usize, done: usize) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(
        Some(trials as u64),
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
    bar.set_position(done as u64);
    bar
}

/// The plant as a sweep records it: `ideal`, or the profile's name and the first 16 hex
/// digits of the SHA-256 of its ranges (so that a plant file edited under the same name is
/// told apart on `--resume` and by `sweep-merge`).
pub(crate) fn plant_id(plant: &touchfit_lab::PlantProfile) -> String {
    match plant {
        touchfit_lab::PlantProfile::Ideal => "ideal".to_string(),
        touchfit_lab::PlantProfile::Realistic(r) => {
            let digest = crate::task_file::sha256_hex(&format!("{r:?}"));
            format!("{} ({})", plant.name(), &digest[..16])
        }
    }
}

/// Runs the command.
pub fn run(a: &SweepArgs) -> Result<()> {
    let spec = SweepSpec {
        trials: a.trials,
        max_offset_m: a.max_offset_m,
        max_angle_deg: a.max_angle_deg,
        max_height_m: a.max_height_m,
        max_tilt_deg: a.max_tilt_deg,
        seed: a.seed,
        bins: a.bins,
        shard: a.shard,
    };
    spec.check()?;
    let file = TaskFile::read(a.task.as_deref())?;
    let LoadedTask { task, truth } = file.load()?;
    let truth = truth
        .ok_or_else(|| LabError::NoTruth {
            task: task.name.clone(),
        })
        .with_context(|| file.origin.clone())?;
    touchfit_lab::require_goal(&task).with_context(|| file.origin.clone())?;
    preflight(&task).map_err(|failure| LabError::preflight(&task.name, failure))?;
    let plant = touchfit_lab::PlantProfile::resolve(a.plant.as_deref(), truth.plant.as_ref())
        .context("--plant")?;
    let engine = crate::engine::engine(&a.engine)?;
    let meta = SweepMeta::of(&task.name, &spec)
        .with_task_file(&file.origin, &file.sha256())
        .with_plant(&plant_id(&plant))
        .with_engine(&a.engine);
    let (output, mut done) = SweepOutput::open(&a.out, &meta, a.resume)?;
    let finished = done.iter().map(|r| r.trial).collect();
    let todo = spec.draws_except(&finished);
    let total = a.shard.map_or(a.trials, |s| s.len_of(a.trials));
    let bar = progress_bar(total, done.len());
    let pool = touchfit_lab::worker_pool(a.jobs)?;
    let t0 = Instant::now();
    let rows = pool.install(|| {
        run_trials_on(&task, &truth, &todo, &plant, &engine, &|row| {
            output.append(row)?;
            bar.inc(1);
            Ok(())
        })
    });
    bar.finish_and_clear();
    done.extend(rows?);
    done.sort_by_key(|r| r.trial);
    let wall = t0.elapsed().as_secs_f64();
    let record = summarise(&task, &spec, done, wall);
    write_record(&a.out, &record)?;
    print_record(&a.out, &record, a.json)
}

/// Writes sweep.json and success.png of `record` into `out`.
pub fn write_record(out: &Path, record: &SweepRecord) -> Result<()> {
    let sm = &record.summary;
    let shard = record
        .shard
        .map_or(String::new(), |s| format!(", shard {s}"));
    plots::success_png(
        &out.join("success.png"),
        &sm.by_offset,
        &sm.by_angle,
        &plots::dissertation_markers(),
        &format!(
            "{}: seated against the initial error of B ({} trials{shard})",
            record.task, record.finished
        ),
    )?;
    // Last and atomically: a sweep.json is there only when the sweep finished, and then it
    // describes every row of sweep.csv.
    touchfit_lab::files::write_atomic(
        &out.join("sweep.json"),
        serde_json::to_string_pretty(record)?.as_bytes(),
    )?;
    Ok(())
}

/// Prints sweep.json's content (`json`) or the summary table.
pub fn print_record(out: &Path, record: &SweepRecord, json: bool) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(record)?);
        return Ok(());
    }
    let (n, sm, wall) = (record.finished, &record.summary, record.wall_time_s);
    if let Some(s) = record.shard {
        println!("shard {s} of a sweep of {} trials", record.trials);
    }
    println!(
        "{n} trials: seated with estimation {:.0} %, without {:.0} %",
        sm.success_estimation.unwrap_or(f64::NAN) * 100.0,
        sm.success_nominal.unwrap_or(f64::NAN) * 100.0
    );
    for (runs, c) in [
        ("with estimation", &sm.belief_estimation),
        ("without", &sm.belief_nominal),
    ] {
        println!(
            "  belief {runs}: {} believed seated ({} seated, {} false claims); {} missed successes, {} known failures",
            c.believed(),
            c.seated_believed,
            c.false_claims,
            c.missed_successes,
            c.known_failures
        );
    }
    let pct = |r: Option<f64>| r.map_or("-".to_string(), |x| format!("{:.0} %", x * 100.0));
    for d in &sm.success_by_depth_tolerance {
        println!(
            "  at {:.0} mm from the back wall: seated with estimation {}, without {}",
            d.depth_tolerance_m * 1e3,
            pct(d.estimation),
            pct(d.nominal)
        );
    }
    println!("by offset (m)      n   with estimation       nominal   believed  false  missed");
    for b in &sm.by_offset {
        print_bin(b);
    }
    println!("by |angle| (deg)   n   with estimation       nominal   believed  false  missed");
    for b in &sm.by_angle {
        print_bin(b);
    }
    println!("by angle (deg)     n   with estimation       nominal   believed  false  missed");
    for b in &sm.by_signed_angle {
        print_bin(b);
    }
    if sm.recovered_estimation > 0 {
        println!(
            "recoveries (after a rejected estimate, a jam or a pose out of reach): {} runs, {} of them seated",
            sm.recovered_estimation, sm.recovered_seated_estimation
        );
        for (name, [n, seated]) in &sm.recoveries_by_name_estimation {
            println!("  {name}: {n} runs, {seated} of them seated");
        }
    }
    if sm.retried_estimation > 0 {
        println!(
            "retries (after a believed failure or a rejected estimate marked retry): {} runs, {} of them seated",
            sm.retried_estimation, sm.retried_seated_estimation
        );
    }
    if !sm.set_aside_estimation.is_empty() {
        println!("estimates set aside (on_reject = \"continue\"), by step and check:");
        for (k, v) in &sm.set_aside_estimation {
            println!("  {v:>4}  {k}");
        }
    }
    if !sm.estimation_failures.is_empty() {
        println!("estimation runs that did not seat, by cause:");
        for (k, v) in &sm.estimation_failures {
            println!("  {v:>4}  {k}");
        }
    }
    println!(
        "wrote {}/sweep.csv, sweep.json, success.png ({wall:.0} s)",
        out.display()
    );
    Ok(())
}

fn print_bin(b: &Bin) {
    let pct = |s: usize| {
        if b.n == 0 {
            "   -".to_string()
        } else {
            format!("{:>3.0} %", 100.0 * s as f64 / b.n as f64)
        }
    };
    let prec = if b.unit == "m" { 3 } else { 1 };
    println!(
        "{:>6.prec$}-{:<6.prec$} {:>4}   {} [{:>3.0}, {:>3.0}]   {} [{:>3.0}, {:>3.0}]   {:>8} {:>6} {:>7}",
        b.lo,
        b.hi,
        b.n,
        pct(b.success_with),
        b.ci_with.0 * 100.0,
        b.ci_with.1 * 100.0,
        pct(b.success_without),
        b.ci_without.0 * 100.0,
        b.ci_without.1 * 100.0,
        b.belief_with.believed(),
        b.belief_with.false_claims,
        b.belief_with.missed_successes,
    );
}
