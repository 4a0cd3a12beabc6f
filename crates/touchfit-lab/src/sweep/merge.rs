//! The merge of a sharded sweep: the shards' folders read ([`read_shard`]), checked to be
//! parts of one sweep that hold every trial exactly once ([`merge`]), and written as the
//! folder an unsharded run writes ([`write_merged`]; sweep.json and success.png follow from
//! [`summarise_rows`](super::summarise_rows) and the plots).

use super::output::write_rows;
use super::{draw_in, read_rows, Shard, SweepMeta, SweepSpec, TrialRow};
use crate::LabError;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Why shards cannot be merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// No folder given.
    #[error("no shard folders given")]
    NoShards,
    /// A shard folder's file could not be read or parsed.
    #[error("shard folder {}: {cause}", dir.display())]
    Read {
        /// The shard folder.
        dir: PathBuf,
        /// Why (in the message, so not also a `source` that would print it twice).
        cause: LabError,
    },
    /// A shard has not written its sweep.json, so it has not finished.
    #[error("shard folder {} has no sweep.json: that shard has not finished (rerun it with --resume)", dir.display())]
    Unfinished {
        /// The shard folder.
        dir: PathBuf,
    },
    /// A shard's sweep-args.json lacks an argument the merge needs.
    #[error("shard folder {}: its sweep-args.json does not record {argument} (made by an older touchfit: rerun that shard)", dir.display())]
    Unrecorded {
        /// The shard folder.
        dir: PathBuf,
        /// The argument.
        argument: &'static str,
    },
    /// Two shards were run with different arguments.
    #[error("the shards were run with different {argument}: {first} in {} but {other} in {}", first_dir.display(), other_dir.display())]
    Mismatch {
        /// The argument, as on the command line.
        argument: &'static str,
        /// The first shard's folder.
        first_dir: PathBuf,
        /// Its value.
        first: String,
        /// The folder that differs.
        other_dir: PathBuf,
        /// Its value.
        other: String,
    },
    /// A folder holds a trial that is not its shard's.
    #[error("shard folder {} (shard {shard}) holds trial {trial}, which is not in that shard", dir.display())]
    ForeignTrial {
        /// The shard folder.
        dir: PathBuf,
        /// Its shard.
        shard: String,
        /// The trial.
        trial: usize,
    },
    /// A row's drawn pose is not the one its arguments draw.
    #[error("shard folder {}: trial {trial}'s drawn pose of B is not the draw of its sweep-args.json (sweep.csv from another sweep?)", dir.display())]
    WrongDraw {
        /// The shard folder.
        dir: PathBuf,
        /// The trial.
        trial: usize,
    },
    /// Trials present more than once.
    #[error("trials present more than once: {0}")]
    Duplicate(String),
    /// Trials missing.
    #[error("{count} of {trials} trials missing: {list}")]
    Missing {
        /// How many.
        count: usize,
        /// Trials of the sweep.
        trials: usize,
        /// Which, and in which shard.
        list: String,
    },
}

/// One shard's folder as read.
#[derive(Debug, Clone)]
pub struct ShardDir {
    /// The folder.
    pub dir: PathBuf,
    /// Its sweep-args.json.
    pub meta: SweepMeta,
    /// Its sweep.csv's finished rows.
    pub rows: Vec<TrialRow>,
    /// Its sweep.json's wall time (s).
    pub wall_time_s: f64,
}

/// Reads a shard's sweep-args.json, sweep.csv and sweep.json (for its wall time, and as the
/// sign that the shard finished).
pub fn read_shard(dir: &Path) -> Result<ShardDir, MergeError> {
    let read_err = |cause| MergeError::Read {
        dir: dir.to_path_buf(),
        cause,
    };
    let meta_path = dir.join("sweep-args.json");
    let text =
        std::fs::read_to_string(&meta_path).map_err(|e| read_err(LabError::io(&meta_path, e)))?;
    let meta: SweepMeta = serde_json::from_str(&text).map_err(|e| {
        read_err(LabError::io(
            &meta_path,
            format!("not a sweep's arguments: {e}"),
        ))
    })?;
    let json_path = dir.join("sweep.json");
    if !json_path.exists() {
        return Err(MergeError::Unfinished {
            dir: dir.to_path_buf(),
        });
    }
    let text =
        std::fs::read_to_string(&json_path).map_err(|e| read_err(LabError::io(&json_path, e)))?;
    let wall_time_s = serde_json::from_str::<serde_json::Value>(&text)
        .ok()
        .and_then(|v| v["wall_time_s"].as_f64())
        .ok_or_else(|| read_err(LabError::io(&json_path, "not a sweep.json: no wall_time_s")))?;
    let rows = read_rows(&dir.join("sweep.csv")).map_err(read_err)?;
    Ok(ShardDir {
        dir: dir.to_path_buf(),
        meta,
        rows,
        wall_time_s,
    })
}

/// The merged sweep.
#[derive(Debug, Clone)]
pub struct Merged {
    /// The arguments of the whole sweep (no shard).
    pub meta: SweepMeta,
    /// The same as a spec, for the summary.
    pub spec: SweepSpec,
    /// Every trial, in trial order.
    pub rows: Vec<TrialRow>,
    /// The sum of the shards' wall times (s): the compute the sweep took, not how long it
    /// took to wait for.
    pub wall_time_s: f64,
}

/// The arguments every shard must share, by their command-line names, with their values.
fn shared_arguments(m: &SweepMeta) -> [(&'static str, String); 12] {
    let opt = |v: Option<String>| v.unwrap_or_else(|| "(unrecorded)".into());
    [
        ("task name", m.task.clone()),
        ("task file (SHA-256)", opt(m.task_sha256.clone())),
        ("--trials", m.trials.to_string()),
        ("--seed", m.seed.to_string()),
        ("--max-offset-m", m.max_offset_m.to_string()),
        ("--max-angle-deg", m.max_angle_deg.to_string()),
        ("--max-height-m", m.max_height_m.to_string()),
        ("--max-tilt-deg", m.max_tilt_deg.to_string()),
        ("--bins", opt(m.bins.map(|b| b.to_string()))),
        ("--plant", m.plant_or_ideal().to_string()),
        ("--engine", m.engine_or_rapier().to_string()),
        (
            "shard count N of --shard K/N",
            m.shard.map_or(1, |s| s.count).to_string(),
        ),
    ]
}

/// Trial numbers as a short list: runs of consecutive numbers as `a-b`.
fn ranges(v: &[usize]) -> String {
    let mut out = String::new();
    let mut k = 0;
    while k < v.len() {
        let mut j = k;
        while j + 1 < v.len() && v[j + 1] == v[j] + 1 {
            j += 1;
        }
        if !out.is_empty() {
            out.push_str(", ");
        }
        if j == k {
            let _ = write!(out, "{}", v[k]);
        } else {
            let _ = write!(out, "{}-{}", v[k], v[j]);
        }
        k = j + 1;
    }
    out
}

/// Checks that `shards` are parts of one sweep (the same arguments, the same task file
/// digest, each row the draw its arguments make and in its own shard) that together hold
/// every trial exactly once, and returns the whole sweep.
pub fn merge(shards: &[ShardDir]) -> Result<Merged, MergeError> {
    let Some(first) = shards.first() else {
        return Err(MergeError::NoShards);
    };
    for s in shards {
        if s.meta.bins.is_none() {
            return Err(MergeError::Unrecorded {
                dir: s.dir.clone(),
                argument: "--bins",
            });
        }
        let (a, b) = (shared_arguments(&first.meta), shared_arguments(&s.meta));
        if let Some(((argument, x), (_, y))) = a.into_iter().zip(b).find(|(x, y)| x.1 != y.1) {
            return Err(MergeError::Mismatch {
                argument,
                first_dir: first.dir.clone(),
                first: x,
                other_dir: s.dir.clone(),
                other: y,
            });
        }
    }
    let m = &first.meta;
    let whole = Shard::new(0, 1).expect("0/1 is a shard");
    let mut owner: BTreeMap<usize, Vec<&Path>> = BTreeMap::new();
    let mut rows = Vec::new();
    for s in shards {
        let shard = s.meta.shard.unwrap_or(whole);
        for r in &s.rows {
            if !shard.holds(r.trial) || r.trial >= m.trials {
                return Err(MergeError::ForeignTrial {
                    dir: s.dir.clone(),
                    shard: shard.to_string(),
                    trial: r.trial,
                });
            }
            let d = draw_in(m.seed, r.trial, &spec_of(m).range());
            if (d.sim_seed, d.dx, d.dy, d.dz) != (r.sim_seed, r.dx_m, r.dy_m, r.dz_m) {
                return Err(MergeError::WrongDraw {
                    dir: s.dir.clone(),
                    trial: r.trial,
                });
            }
            owner.entry(r.trial).or_default().push(&s.dir);
            rows.push(r.clone());
        }
    }
    let dup: Vec<String> = owner
        .iter()
        .filter(|(_, dirs)| dirs.len() > 1)
        .map(|(t, dirs)| {
            let dirs: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
            format!("trial {t} (in {})", dirs.join(", "))
        })
        .collect();
    if !dup.is_empty() {
        return Err(MergeError::Duplicate(dup.join("; ")));
    }
    let missing: Vec<usize> = (0..m.trials).filter(|t| !owner.contains_key(t)).collect();
    if !missing.is_empty() {
        let n = m.shard.map_or(1, |s| s.count);
        let mut by_shard: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
        for &t in &missing {
            by_shard.entry(t % n).or_default().push(t);
        }
        let given: Vec<usize> = shards
            .iter()
            .map(|s| s.meta.shard.unwrap_or(whole).index)
            .collect();
        let list: Vec<String> = by_shard
            .iter()
            .map(|(k, ts)| {
                let why = if given.contains(k) {
                    "its folder lacks them"
                } else {
                    "no folder of that shard given"
                };
                format!("{} (shard {k}/{n}: {why})", ranges(ts))
            })
            .collect();
        return Err(MergeError::Missing {
            count: missing.len(),
            trials: m.trials,
            list: list.join("; "),
        });
    }
    rows.sort_by_key(|r| r.trial);
    let meta = SweepMeta {
        shard: None,
        ..m.clone()
    };
    let spec = SweepSpec {
        bins: m.bins.expect("checked above"),
        ..spec_of(m)
    };
    Ok(Merged {
        meta,
        spec,
        rows,
        wall_time_s: shards.iter().map(|s| s.wall_time_s).sum(),
    })
}

/// Writes the merged sweep.csv (in trial order) and sweep-args.json into `out`, which must
/// not hold a sweep.csv already.
pub fn write_merged(out: &Path, merged: &Merged) -> Result<(), LabError> {
    let csv = out.join("sweep.csv");
    if csv.exists() {
        return Err(LabError::Argument {
            argument: "OUT",
            message: format!(
                "{} exists: merge into a new folder (or remove that one)",
                csv.display()
            ),
        });
    }
    std::fs::create_dir_all(out).map_err(|e| LabError::io(out, e))?;
    let meta_path = out.join("sweep-args.json");
    let text = serde_json::to_string_pretty(&merged.meta).expect("plain data serialises");
    std::fs::write(&meta_path, text).map_err(|e| LabError::io(&meta_path, e))?;
    write_rows(&csv, &merged.rows)
}

/// The spec of a sweep's meta data (bins as recorded, or 1; the whole sweep).
fn spec_of(m: &SweepMeta) -> SweepSpec {
    SweepSpec {
        trials: m.trials,
        max_offset_m: m.max_offset_m,
        max_angle_deg: m.max_angle_deg,
        max_height_m: m.max_height_m,
        max_tilt_deg: m.max_tilt_deg,
        seed: m.seed,
        bins: m.bins.unwrap_or(1),
        shard: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::draw;

    const SEED: u64 = 5;

    /// A row of trial `t` with the draw of the spec below, as a real shard writes it.
    fn row(t: usize) -> TrialRow {
        let d = draw(SEED, t, 0.07, 30f64.to_radians());
        TrialRow {
            trial: t,
            sim_seed: d.sim_seed,
            dx_m: d.dx,
            dy_m: d.dy,
            offset_m: d.dx.hypot(d.dy),
            angle_deg: d.angle.to_degrees(),
            seated_estimation: !t.is_multiple_of(3),
            wall_s: 0.5,
            ..TrialRow::default()
        }
    }

    fn shard(k: usize, n: usize, trials: usize) -> ShardDir {
        let spec = SweepSpec {
            trials,
            max_offset_m: 0.07,
            max_angle_deg: 30.0,
            max_height_m: 0.0,
            max_tilt_deg: 0.0,
            seed: SEED,
            bins: 4,
            shard: Some(Shard::new(k, n).unwrap()),
        };
        ShardDir {
            dir: PathBuf::from(format!("out/shard-{k}")),
            meta: SweepMeta::of("cradle", &spec).with_task_file("tasks/cradle.toml", "ab12"),
            rows: (0..trials).filter(|t| t % n == k).map(row).collect(),
            wall_time_s: 2.0,
        }
    }

    #[test]
    fn complete_shards_merge_into_the_whole_sweep_in_trial_order() {
        let m = merge(&[shard(2, 3, 10), shard(0, 3, 10), shard(1, 3, 10)]).unwrap();
        assert_eq!(m.rows, (0..10).map(row).collect::<Vec<_>>());
        assert_eq!(m.meta.shard, None);
        assert_eq!(m.spec.bins, 4);
        assert_eq!(m.wall_time_s, 6.0);
    }

    #[test]
    fn a_missing_shard_is_named_with_its_trials() {
        let e = merge(&[shard(0, 3, 10), shard(2, 3, 10)])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(
                "3 of 10 trials missing: 1, 4, 7 (shard 1/3: no folder of that shard given)"
            ),
            "{e}"
        );
        let mut part = shard(1, 3, 10);
        part.rows.retain(|r| r.trial != 4);
        let e = merge(&[shard(0, 3, 10), part, shard(2, 3, 10)])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("1 of 10 trials missing: 4 (shard 1/3: its folder lacks them)"),
            "{e}"
        );
    }

    #[test]
    fn a_shard_given_twice_names_the_duplicate_trials() {
        let e = merge(&[shard(0, 2, 4), shard(1, 2, 4), shard(1, 2, 4)])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("trial 1 (in out/shard-1, out/shard-1); trial 3"),
            "{e}"
        );
    }

    #[test]
    fn shards_of_different_arguments_name_the_argument() {
        let mut other = shard(1, 2, 4);
        other.meta.seed = 6;
        other.dir = PathBuf::from("elsewhere");
        let e = merge(&[shard(0, 2, 4), other]).unwrap_err().to_string();
        assert!(
            e.contains("different --seed: 5 in out/shard-0 but 6 in elsewhere"),
            "{e}"
        );
        let mut other = shard(1, 2, 4);
        other.meta.task_sha256 = Some("cd34".into());
        let e = merge(&[shard(0, 2, 4), other]).unwrap_err().to_string();
        assert!(e.contains("different task file (SHA-256): ab12"), "{e}");
        let e = merge(&[shard(0, 2, 4), shard(1, 3, 4)])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("different shard count N of --shard K/N: 2"),
            "{e}"
        );
        let mut other = shard(1, 2, 4);
        other.meta.bins = Some(7);
        let e = merge(&[shard(0, 2, 4), other]).unwrap_err().to_string();
        assert!(e.contains("different --bins: 4"), "{e}");
    }

    #[test]
    fn rows_that_are_not_their_shards_or_not_their_draws_are_refused() {
        let mut s = shard(0, 2, 4);
        s.rows.push(row(1));
        let e = merge(&[s, shard(1, 2, 4)]).unwrap_err().to_string();
        assert!(e.contains("(shard 0/2) holds trial 1"), "{e}");
        let mut s = shard(0, 2, 4);
        s.rows[1].dx_m += 1e-9;
        let e = merge(&[s, shard(1, 2, 4)]).unwrap_err().to_string();
        assert!(e.contains("trial 2's drawn pose"), "{e}");
    }

    #[test]
    fn a_shard_folder_is_read_back_and_an_unfinished_one_is_named() {
        let dir = std::env::temp_dir().join(format!("touchfit-lab-shard-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let s = shard(1, 3, 10);
        let (out, _) = super::super::SweepOutput::open(&dir, &s.meta, false).unwrap();
        for r in &s.rows {
            out.append(r).unwrap();
        }
        drop(out);
        let e = read_shard(&dir).unwrap_err().to_string();
        assert!(
            e.contains("has no sweep.json") && e.contains("--resume"),
            "{e}"
        );
        std::fs::write(dir.join("sweep.json"), r#"{"wall_time_s": 3.5}"#).unwrap();
        let back = read_shard(&dir).unwrap();
        assert_eq!(
            (back.meta, back.rows, back.wall_time_s),
            (s.meta, s.rows, 3.5)
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn trial_lists_are_compressed_into_ranges() {
        assert_eq!(ranges(&[1, 2, 3, 5, 7, 8]), "1-3, 5, 7-8");
        assert_eq!(ranges(&[]), "");
    }
}
