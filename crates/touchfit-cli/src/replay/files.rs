//! A finished run's output folder read back: log.csv (sensed joints and the Eq. 22 force at
//! each tick), truth.csv (the simulator's truth at 50 Hz) and report.json (B's true pose and
//! every update of x_wb with the contact points it used).
//!
//! The replay reads these files, not the run's memory, so that `touchfit run --rrd` and
//! `touchfit replay RUN_DIR` build the recording by one code path.

use anyhow::{bail, Context, Result};
use nalgebra::Vector3;
use serde::Deserialize;
use std::path::Path;
use touchfit::math::{pose_from_row_major, Joints, Pose, DOF};

/// One row of log.csv.
#[derive(Debug, Clone, PartialEq)]
pub struct LogRow {
    /// Simulation time (s).
    pub time: f64,
    /// The step that ran the tick.
    pub step: String,
    /// Sensed joints (rad).
    pub q: Joints,
    /// The Eq. 22 force estimate in the world frame (N), where there was one.
    pub force_w: Option<Vector3<f64>>,
}

/// One row of truth.csv, as far as the replay needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthSample {
    /// Simulation time (s).
    pub time: f64,
    /// The strongest contact point of A with B, in B's true frame (m).
    pub contact_b: Option<Vector3<f64>>,
}

/// One update of x_wb from report.json.
#[derive(Debug, Clone, PartialEq)]
pub struct UpdateRow {
    /// The step whose data were used.
    pub step: String,
    /// x_wb after the update.
    pub x_wb: Pose,
    /// The contact points the update used (world, m).
    pub contact_points_w: Vec<Vector3<f64>>,
}

/// Everything the replay reads from a run's folder.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFiles {
    /// report.json's task name.
    pub task: String,
    /// B's nominal pose.
    pub x_wb_nominal: Pose,
    /// B's true pose.
    pub x_wb_true: Pose,
    /// log.csv.
    pub log: Vec<LogRow>,
    /// truth.csv.
    pub truth: Vec<TruthSample>,
    /// report.json's updates, in order.
    pub updates: Vec<UpdateRow>,
}

/// The parts of report.json the replay reads.
#[derive(Debug, Deserialize)]
struct ReportView {
    task: String,
    x_wb_nominal: Vec<f64>,
    x_wb_true: Vec<f64>,
    estimates: Vec<EstimateView>,
}

#[derive(Debug, Deserialize)]
struct EstimateView {
    step: String,
    x_wb: Vec<f64>,
    #[serde(default)]
    contact_points_w: Vec<[f64; 3]>,
}

impl RunFiles {
    /// Reads log.csv, truth.csv and report.json from `dir`.
    pub fn read(dir: &Path) -> Result<RunFiles> {
        let path = dir.join("report.json");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let r: ReportView = serde_json::from_str(&text)
            .with_context(|| format!("{} is not a run's report.json", path.display()))?;
        let pose = |what: &str, v: &[f64]| -> Result<Pose> {
            pose_from_row_major(v, 1e-9).with_context(|| format!("{}: {what}", path.display()))
        };
        let mut updates = Vec::new();
        for (k, e) in r.estimates.iter().enumerate() {
            updates.push(UpdateRow {
                step: e.step.clone(),
                x_wb: pose(&format!("estimates[{k}].x_wb"), &e.x_wb)?,
                contact_points_w: e
                    .contact_points_w
                    .iter()
                    .map(|p| Vector3::from(*p))
                    .collect(),
            });
        }
        Ok(RunFiles {
            task: r.task,
            x_wb_nominal: pose("x_wb_nominal", &r.x_wb_nominal)?,
            x_wb_true: pose("x_wb_true", &r.x_wb_true)?,
            log: read_log(&dir.join("log.csv"))?,
            truth: read_truth(&dir.join("truth.csv"))?,
            updates,
        })
    }
}

/// A csv file's records with its header checked: `columns` names the leading columns.
fn records(path: &Path, columns: &[&str]) -> Result<Vec<csv::StringRecord>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    let header = r
        .headers()
        .with_context(|| format!("{}: no header", path.display()))?
        .clone();
    for (i, c) in columns.iter().enumerate() {
        if header.get(i) != Some(c) {
            bail!(
                "{}: column {} is {:?}, expected {c:?} (not a touchfit run's file?)",
                path.display(),
                i + 1,
                header.get(i).unwrap_or("")
            );
        }
    }
    r.records()
        .collect::<Result<Vec<_>, _>>()
        .with_context(|| format!("cannot read {}", path.display()))
}

/// Field `i` of a row as a number; an empty field is `None`.
fn number(path: &Path, row: usize, rec: &csv::StringRecord, i: usize) -> Result<Option<f64>> {
    let s = rec.get(i).unwrap_or("").trim();
    if s.is_empty() {
        return Ok(None);
    }
    let v: f64 = s.parse().with_context(|| {
        format!(
            "{} row {}: field {} ({s:?}) is not a number",
            path.display(),
            row + 2,
            i + 1
        )
    })?;
    Ok(Some(v))
}

/// Fields `i..i+3` as a vector: all three or none.
fn vector(
    path: &Path,
    row: usize,
    rec: &csv::StringRecord,
    i: usize,
) -> Result<Option<Vector3<f64>>> {
    let v = [
        number(path, row, rec, i)?,
        number(path, row, rec, i + 1)?,
        number(path, row, rec, i + 2)?,
    ];
    match v {
        [Some(x), Some(y), Some(z)] => Ok(Some(Vector3::new(x, y, z))),
        [None, None, None] => Ok(None),
        _ => bail!(
            "{} row {}: fields {}-{} are partly empty",
            path.display(),
            row + 2,
            i + 1,
            i + 3
        ),
    }
}

/// A field that must be there.
fn required(path: &Path, row: usize, rec: &csv::StringRecord, i: usize) -> Result<f64> {
    number(path, row, rec, i)?.with_context(|| {
        format!(
            "{} row {}: field {} is empty",
            path.display(),
            row + 2,
            i + 1
        )
    })
}

/// log.csv: time, step, q1..q7, tau1..tau7, fx, fy, fz.
fn read_log(path: &Path) -> Result<Vec<LogRow>> {
    let mut out = Vec::new();
    for (k, rec) in records(path, &["time", "step", "q1"])?.iter().enumerate() {
        let mut q = Joints::zeros();
        for j in 0..DOF {
            q[j] = required(path, k, rec, 2 + j)?;
        }
        out.push(LogRow {
            time: required(path, k, rec, 0)?,
            step: rec.get(1).unwrap_or("").to_string(),
            q,
            force_w: vector(path, k, rec, 2 + 2 * DOF)?,
        });
    }
    Ok(out)
}

/// truth.csv: time, A in B, forces, the strongest A-B contact point in B's true frame.
fn read_truth(path: &Path) -> Result<Vec<TruthSample>> {
    let cols = touchfit_lab::logs::TRUTH_HEADER;
    let at = cols
        .iter()
        .position(|c| *c == "contact_x_b")
        .context("truth.csv's header has no contact_x_b")?;
    let mut out = Vec::new();
    for (k, rec) in records(path, &cols)?.iter().enumerate() {
        out.push(TruthSample {
            time: required(path, k, rec, 0)?,
            contact_b: vector(path, k, rec, at)?,
        });
    }
    Ok(out)
}
