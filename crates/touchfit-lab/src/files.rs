//! Output files that say what they are: whole files replaced atomically (written beside
//! their target, then renamed over it), a run folder's `INCOMPLETE` marker, and the lock
//! that keeps a second sweep out of a folder in use.
//!
//! A run folder holds `INCOMPLETE` from the moment a run starts writing into it until its
//! report.json is in place: a folder with `INCOMPLETE` and no report.json is a run that was
//! killed (or failed) midway, and its log.csv ends wherever the run stopped. A report.json is
//! only ever the complete one of the run whose logs lie beside it: the previous run's is
//! removed when a new run starts.

use crate::LabError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The marker of a run folder whose run has not finished (see the module's docs).
pub const INCOMPLETE: &str = "INCOMPLETE";

/// The lock file of a sweep folder.
pub const SWEEP_LOCK: &str = "sweep.lock";

/// Writes `bytes` to `path` atomically: into a temporary file in the same folder, synced,
/// then renamed over `path`. A reader (or a kill) sees the old file or the new one, never
/// part of one. Errors name the file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), LabError> {
    let name = path
        .file_name()
        .map_or_else(|| "output".into(), |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let written = std::fs::File::create(&tmp)
        .and_then(|mut f| f.write_all(bytes).and_then(|()| f.sync_all()))
        .map_err(|e| LabError::io(&tmp, e));
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        LabError::io(path, e)
    })
}

/// Removes `path` if it is there; a missing file is no error, any other failure names it.
pub fn remove_if_present(path: &Path) -> Result<(), LabError> {
    match std::fs::remove_file(path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(LabError::io(path, e)),
    }
}

/// Prepares `dir` for a new run: creates it, removes the report and plots of an earlier run
/// there, and writes the [`INCOMPLETE`] marker (removed by [`finish_run_dir`]).
pub fn start_run_dir(dir: &Path, task: &str) -> Result<(), LabError> {
    std::fs::create_dir_all(dir).map_err(|e| LabError::io(dir, e))?;
    let text = format!(
        "A run of task `{task}` (pid {}) is writing into this folder, or was stopped before \
         it finished: log.csv and truth.csv end where it stopped. This file is removed once \
         report.json is written.\n",
        std::process::id()
    );
    // The marker first: a kill between the two leaves an old report beside its own old
    // log, never a log without either.
    write_atomic(&dir.join(INCOMPLETE), text.as_bytes())?;
    for stale in ["report.json", "forces.png", "topview.png"] {
        remove_if_present(&dir.join(stale))?;
    }
    Ok(())
}

/// Writes a finished run's report.json into `dir` atomically, then removes the
/// [`INCOMPLETE`] marker.
pub fn finish_run_dir(dir: &Path, report_json: &str) -> Result<(), LabError> {
    write_atomic(&dir.join("report.json"), report_json.as_bytes())?;
    remove_if_present(&dir.join(INCOMPLETE))
}

/// A sweep folder's lock: `sweep.lock` holding the owner's pid, removed when dropped.
#[derive(Debug)]
pub struct SweepLock {
    path: PathBuf,
}

impl SweepLock {
    /// Takes the lock of `dir` (which must exist). A lock held by a live process is an error
    /// naming the lock file and the pid; the lock of a process that no longer runs (a killed
    /// sweep) is taken over with a warning on stderr.
    pub fn acquire(dir: &Path) -> Result<SweepLock, LabError> {
        let path = dir.join(SWEEP_LOCK);
        let me = std::process::id();
        for _ in 0..3 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    f.write_all(format!("{me}\n").as_bytes())
                        .and_then(|()| f.sync_all())
                        .map_err(|e| LabError::io(&path, e))?;
                    return Ok(SweepLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let text = std::fs::read_to_string(&path).unwrap_or_default();
                    let pid = text.trim().parse::<u32>().ok();
                    if let Some(pid) = pid.filter(|&p| p != me && process_alive(p)) {
                        return Err(LabError::Locked {
                            lock: path.display().to_string(),
                            pid,
                        });
                    }
                    eprintln!(
                        "warning: {} was left by a sweep that no longer runs (pid {}): taking it over",
                        path.display(),
                        pid.map_or_else(|| "unreadable".to_string(), |p| p.to_string())
                    );
                    remove_if_present(&path)?;
                }
                Err(e) => return Err(LabError::io(&path, e)),
            }
        }
        Err(LabError::io(&path, "cannot take the lock (contended)"))
    }
}

impl Drop for SweepLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Whether process `pid` runs. On Linux from /proc; elsewhere a lock is taken to be held
/// (remove a stale one by hand).
fn process_alive(pid: u32) -> bool {
    let proc_root = Path::new("/proc/self");
    if !proc_root.exists() {
        return true;
    }
    // A zombie (killed, not yet reaped by its parent) no longer writes: count it dead.
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => !stat
            .rsplit_once(')')
            .is_some_and(|(_, rest)| rest.trim_start().starts_with('Z')),
        Err(_) => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("touchfit-files-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_run_dir_is_marked_until_its_report_is_written() {
        let d = scratch("run");
        std::fs::write(d.join("report.json"), "old").unwrap();
        start_run_dir(&d, "t").unwrap();
        assert!(
            !d.join("report.json").exists(),
            "the stale report is removed"
        );
        assert!(d.join(INCOMPLETE).exists());
        finish_run_dir(&d, "{}").unwrap();
        assert_eq!(
            std::fs::read_to_string(d.join("report.json")).unwrap(),
            "{}"
        );
        assert!(!d.join(INCOMPLETE).exists());
        let leftovers: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(leftovers.len(), 1, "no temporary file left: {leftovers:?}");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_live_lock_is_refused_naming_the_pid_and_a_dead_one_is_taken_over() {
        let d = scratch("lock");
        let lock = SweepLock::acquire(&d).unwrap();
        // Another live process holds it: our parent (the test runner's parent) runs.
        let parent = std::fs::read_to_string("/proc/self/stat")
            .ok()
            .and_then(|s| s.rsplit_once(')').map(|(_, r)| r.to_string()))
            .and_then(|r| {
                r.split_whitespace()
                    .nth(1)
                    .and_then(|p| p.parse::<u32>().ok())
            });
        drop(lock);
        assert!(!d.join(SWEEP_LOCK).exists(), "dropping releases the lock");
        if let Some(ppid) = parent {
            std::fs::write(d.join(SWEEP_LOCK), format!("{ppid}\n")).unwrap();
            let e = SweepLock::acquire(&d).unwrap_err().to_string();
            assert!(
                e.contains(SWEEP_LOCK) && e.contains(&ppid.to_string()),
                "{e}"
            );
        }
        // A pid above the kernel's maximum (4194304) never runs.
        std::fs::write(d.join(SWEEP_LOCK), "4194305\n").unwrap();
        let lock = SweepLock::acquire(&d).unwrap();
        let held = std::fs::read_to_string(d.join(SWEEP_LOCK)).unwrap();
        assert_eq!(held.trim(), std::process::id().to_string());
        drop(lock);
        std::fs::remove_dir_all(&d).unwrap();
    }
}
