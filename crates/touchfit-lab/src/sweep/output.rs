//! sweep.csv, written a row at a time as trials finish, and the resume of an interrupted
//! sweep from it (with sweep-args.json saying what the sweep was).

use super::{Shard, SweepSpec, TrialRow};
use crate::files::{remove_if_present, write_atomic, SweepLock};
use crate::LabError;
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// sweep-args.json: what a sweep in a folder was run with, checked by `--resume` and by a
/// merge of shards. The fields after `max_angle_deg` came later: a sweep-args.json written
/// before them reads them as `None` (unknown), and checks skip what is unknown.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepMeta {
    /// Task name.
    pub task: String,
    /// Trials asked for.
    pub trials: usize,
    /// Seed of the draws.
    pub seed: u64,
    /// Largest offset (m).
    pub max_offset_m: f64,
    /// Largest rotation (deg).
    pub max_angle_deg: f64,
    /// Largest height change (m; absent in sweeps of a level B, and before six-DOF draws).
    #[serde(default, skip_serializing_if = "super::is_zero")]
    pub max_height_m: f64,
    /// Largest tilt (deg; likewise).
    #[serde(default, skip_serializing_if = "super::is_zero")]
    pub max_tilt_deg: f64,
    /// Number of bins of the summary.
    #[serde(default)]
    pub bins: Option<usize>,
    /// The shard of the sweep this folder holds (`None`: the whole sweep).
    #[serde(default)]
    pub shard: Option<Shard>,
    /// The task file as given on the command line (or the built-in task's name); where it
    /// was, for people: the checks compare `task_sha256`, which does not depend on the path.
    #[serde(default)]
    pub task_file: Option<String>,
    /// SHA-256 of the task file's text (lower-case hex).
    #[serde(default)]
    pub task_sha256: Option<String>,
    /// The simulated plant: its profile's name and a digest of its ranges (unrecorded in
    /// sweeps made before plant profiles, which all ran the ideal plant).
    #[serde(default)]
    pub plant: Option<String>,
    /// The physics engine (unrecorded: rapier, the only engine before there were two).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub engine: Option<String>,
}

impl SweepMeta {
    /// The draw of trial `trial` of this sweep (B's pose and the simulator's seed), as the
    /// sweep drew it; `None` past its last trial.
    #[must_use]
    pub fn draw(&self, trial: usize) -> Option<super::Draw> {
        let range = super::DrawRange::of_degrees(
            self.max_offset_m,
            self.max_angle_deg,
            self.max_height_m,
            self.max_tilt_deg,
        );
        (trial < self.trials).then(|| super::draw_in(self.seed, trial, &range))
    }

    /// The meta data of a sweep of `task` by `spec` (the task file unrecorded; see
    /// [`SweepMeta::with_task_file`]).
    #[must_use]
    pub fn of(task: &str, spec: &SweepSpec) -> SweepMeta {
        SweepMeta {
            task: task.to_string(),
            trials: spec.trials,
            seed: spec.seed,
            max_offset_m: spec.max_offset_m,
            max_angle_deg: spec.max_angle_deg,
            max_height_m: spec.max_height_m,
            max_tilt_deg: spec.max_tilt_deg,
            bins: Some(spec.bins),
            shard: spec.shard,
            task_file: None,
            task_sha256: None,
            plant: None,
            engine: None,
        }
    }

    /// The same, recording the plant (see [`SweepMeta::plant`]).
    #[must_use]
    pub fn with_plant(self, plant: &str) -> SweepMeta {
        SweepMeta {
            plant: Some(plant.to_string()),
            ..self
        }
    }

    /// The same, recording the engine (rapier is left unrecorded, as in sweeps made before
    /// there was a second engine).
    #[must_use]
    pub fn with_engine(self, engine: &str) -> SweepMeta {
        SweepMeta {
            engine: (engine != "rapier").then(|| engine.to_string()),
            ..self
        }
    }

    /// The engine, `rapier` where unrecorded.
    #[must_use]
    pub fn engine_or_rapier(&self) -> &str {
        self.engine.as_deref().unwrap_or("rapier")
    }

    /// The plant, `ideal` where unrecorded.
    #[must_use]
    pub fn plant_or_ideal(&self) -> &str {
        self.plant.as_deref().unwrap_or("ideal")
    }

    /// The same, recording the task file and the SHA-256 of its text.
    #[must_use]
    pub fn with_task_file(self, file: &str, sha256: &str) -> SweepMeta {
        SweepMeta {
            task_file: Some(file.to_string()),
            task_sha256: Some(sha256.to_string()),
            ..self
        }
    }

    /// The first field in which `self` (the folder's sweep) differs from `other` (the
    /// resume), with both values: every argument that changes the results (task, its
    /// file's SHA-256, seed, ranges, bins, shard, plant; the trial count may only rise).
    /// `--jobs` and `--json` change no result and are not compared.
    fn mismatch(&self, other: &SweepMeta) -> Option<(&'static str, String, String)> {
        if self.task != other.task {
            return Some(("task", self.task.clone(), other.task.clone()));
        }
        if self.seed != other.seed {
            return Some(("seed", self.seed.to_string(), other.seed.to_string()));
        }
        let ranges = [
            ("max_offset_m", self.max_offset_m, other.max_offset_m),
            ("max_angle_deg", self.max_angle_deg, other.max_angle_deg),
            ("max_height_m", self.max_height_m, other.max_height_m),
            ("max_tilt_deg", self.max_tilt_deg, other.max_tilt_deg),
        ];
        if let Some(&(name, a, b)) = ranges.iter().find(|(_, a, b)| a != b) {
            return Some((name, a.to_string(), b.to_string()));
        }
        if let (Some(a), Some(b)) = (self.bins, other.bins) {
            if a != b {
                return Some(("bins", a.to_string(), b.to_string()));
            }
        }
        // A resume may raise the trial count; fewer trials than the folder's sweep would
        // leave rows of trials the new count does not have.
        if other.trials < self.trials {
            let (a, b) = (self.trials, other.trials);
            return Some((
                "trials (a resume may raise --trials, not lower it)",
                a.to_string(),
                b.to_string(),
            ));
        }
        if self.shard != other.shard {
            let show = |s: Option<Shard>| s.map_or("none".to_string(), |s| s.to_string());
            return Some(("shard", show(self.shard), show(other.shard)));
        }
        if let (Some(a), Some(b)) = (&self.task_sha256, &other.task_sha256) {
            if a != b {
                return Some(("the task file's SHA-256", a.clone(), b.clone()));
            }
        }
        if self.plant_or_ideal() != other.plant_or_ideal() {
            let (a, b) = (self.plant_or_ideal(), other.plant_or_ideal());
            return Some(("plant", a.to_string(), b.to_string()));
        }
        if self.engine_or_rapier() != other.engine_or_rapier() {
            let (a, b) = (self.engine_or_rapier(), other.engine_or_rapier());
            return Some(("engine", a.to_string(), b.to_string()));
        }
        None
    }
}

/// Reads the finished trials of a sweep.csv (a partly written last line, from a kill in
/// mid-write, is dropped).
pub fn read_rows(path: &Path) -> Result<Vec<TrialRow>, LabError> {
    let text = std::fs::read_to_string(path).map_err(|e| LabError::io(path, e))?;
    // Only complete lines count: a row is written with its newline in one call.
    let complete = match text.rfind('\n') {
        Some(k) => &text[..=k],
        None => "",
    };
    let mut rd = csv::Reader::from_reader(complete.as_bytes());
    let mut rows = Vec::new();
    for (k, r) in rd.deserialize().enumerate() {
        let row: TrialRow = r.map_err(|e| LabError::io(path, format!("row {}: {e}", k + 2)))?;
        rows.push(row);
    }
    Ok(rows)
}

/// Writes `rows` as a whole sweep.csv (header first) at `path`.
pub(super) fn write_rows(path: &Path, rows: &[TrialRow]) -> Result<(), LabError> {
    let mut text = String::new();
    for (k, r) in rows.iter().enumerate() {
        text.push_str(&csv_line(r, k == 0)?);
    }
    write_atomic(path, text.as_bytes())
}

fn csv_line(row: &TrialRow, header: bool) -> Result<String, LabError> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(header)
        .from_writer(Vec::new());
    let to_err = |e: String| LabError::io("sweep.csv", e);
    w.serialize(row).map_err(|e| to_err(e.to_string()))?;
    let bytes = w.into_inner().map_err(|e| to_err(e.to_string()))?;
    String::from_utf8(bytes).map_err(|e| to_err(e.to_string()))
}

/// sweep.csv open for appending, shared by the workers.
#[derive(Debug)]
pub struct SweepOutput {
    path: PathBuf,
    file: Mutex<(File, bool)>,
    /// Held while the sweep writes; dropped (removed) with the output.
    _lock: SweepLock,
}

impl SweepOutput {
    /// Opens `dir/sweep.csv` for the sweep `meta`. A sweep.csv there already is an error
    /// unless `resume`, and then its sweep-args.json must match `meta`; its finished rows are
    /// returned (and the file rewritten with only them, so appends follow a clean line).
    pub fn open(
        dir: &Path,
        meta: &SweepMeta,
        resume: bool,
    ) -> Result<(SweepOutput, Vec<TrialRow>), LabError> {
        std::fs::create_dir_all(dir).map_err(|e| LabError::io(dir, e))?;
        let lock = SweepLock::acquire(dir)?;
        let path = dir.join("sweep.csv");
        let meta_path = dir.join("sweep-args.json");
        let mut done = Vec::new();
        // A sweep.csv without a finished trial (a start that failed, or a kill before the
        // first row) blocks nothing: it is started afresh.
        let has_rows = path.exists() && read_rows(&path).map_or(true, |r| !r.is_empty());
        if has_rows {
            if !resume {
                return Err(LabError::Argument {
                    argument: "--out",
                    message: format!(
                        "{} exists: pass --resume to continue that sweep, or choose another --out",
                        path.display()
                    ),
                });
            }
            let text =
                std::fs::read_to_string(&meta_path).map_err(|e| LabError::io(&meta_path, e))?;
            let old: SweepMeta = serde_json::from_str(&text)
                .map_err(|e| LabError::io(&meta_path, format!("not a sweep's arguments: {e}")))?;
            if let Some((field, was, now)) = old.mismatch(meta) {
                return Err(LabError::Resume(format!(
                    "{} was made with {field} = {was}, not {now}",
                    dir.display()
                )));
            }
            done = read_rows(&path)?;
            write_rows(&path, &done)?;
        } else {
            remove_if_present(&path)?;
        }
        // The summary of an earlier (or the interrupted) sweep would not describe the rows
        // about to be written: it goes, and comes back when this sweep ends.
        for stale in ["sweep.json", "success.png"] {
            remove_if_present(&dir.join(stale))?;
        }
        // Written also on a resume: it may raise the trial count, and a sweep-args.json from
        // before the later fields gains them.
        let text = serde_json::to_string_pretty(meta).expect("plain data serialises");
        write_atomic(&meta_path, text.as_bytes())?;
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(|e| LabError::io(&path, e))?;
        let header_needed = done.is_empty();
        Ok((
            SweepOutput {
                path,
                file: Mutex::new((file, header_needed)),
                _lock: lock,
            },
            done,
        ))
    }

    /// Appends one row: one write per row, newline included, then flushed, so a kill loses
    /// at most the row being written, which a resume drops and reruns.
    pub fn append(&self, row: &TrialRow) -> Result<(), LabError> {
        let mut g = self.file.lock().expect("no worker panics while writing");
        let line = csv_line(row, g.1)?;
        g.1 = false;
        g.0.write_all(line.as_bytes())
            .and_then(|()| g.0.flush())
            .map_err(|e| LabError::io(&self.path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_round_trip_and_a_torn_last_line_is_dropped() {
        let dir = std::env::temp_dir().join(format!("touchfit-lab-out-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let spec = SweepSpec {
            trials: 3,
            max_offset_m: 0.07,
            max_angle_deg: 30.0,
            max_height_m: 0.0,
            max_tilt_deg: 0.0,
            seed: 1,
            bins: 7,
            shard: None,
        };
        let meta = SweepMeta::of("t", &spec);
        let (out, done) = SweepOutput::open(&dir, &meta, false).unwrap();
        assert!(done.is_empty());
        let row = |trial| TrialRow {
            trial,
            failure_estimation: "step `a, b`: \"quoted\"".into(),
            ..TrialRow::default()
        };
        out.append(&row(0)).unwrap();
        out.append(&row(2)).unwrap();
        drop(out);
        // A kill in mid-write leaves part of a row.
        let csv = dir.join("sweep.csv");
        let mut f = std::fs::OpenOptions::new().append(true).open(&csv).unwrap();
        f.write_all(b"1,5,0.1").unwrap();
        drop(f);
        assert!(SweepOutput::open(&dir, &meta, false).is_err());
        let other = SweepMeta {
            seed: 2,
            ..meta.clone()
        };
        let e = SweepOutput::open(&dir, &other, true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("seed = 1, not 2"), "{e}");
        let other = SweepMeta {
            shard: Some(Shard::new(0, 2).unwrap()),
            ..meta.clone()
        };
        let e = SweepOutput::open(&dir, &other, true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("shard = none, not 0/2"), "{e}");
        let other = meta.clone().with_task_file("b.toml", "ff");
        let with_digest = meta.clone().with_task_file("a.toml", "ee");
        std::fs::write(
            dir.join("sweep-args.json"),
            serde_json::to_string(&with_digest).unwrap(),
        )
        .unwrap();
        let e = SweepOutput::open(&dir, &other, true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("SHA-256 = ee, not ff"), "{e}");
        let (_, done) = SweepOutput::open(&dir, &meta, true).unwrap();
        assert_eq!(done, vec![row(0), row(2)]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
