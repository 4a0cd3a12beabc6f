//! The logs a run writes as it goes, with the csv crate (a step name with a comma or a quote
//! is quoted, not a broken row): log.csv (what the controller sensed and commanded, each
//! tick) and truth.csv (the simulator's ground truth, 50 Hz).

use crate::LabError;
use nalgebra::Vector3;
use std::fs::File;
use std::io::LineWriter;
use std::path::{Path, PathBuf};
use touchfit::control::TickRecord;

/// log.csv: time, step, sensed joints, commanded torques, Eq. 22 force (empty where none).
/// Rows reach the disk at each step's end ([`LogWriter::flush`]), so an interrupted run
/// keeps every finished step.
#[derive(Debug)]
pub struct LogWriter {
    w: csv::Writer<File>,
    path: PathBuf,
    error: Option<String>,
}

impl LogWriter {
    /// Creates the file and writes the header.
    pub fn create(path: &Path) -> Result<LogWriter, LabError> {
        let f = File::create(path).map_err(|e| LabError::io(path, e))?;
        let mut w = csv::Writer::from_writer(f);
        let mut h = vec!["time".to_string(), "step".into()];
        h.extend((1..=7).map(|j| format!("q{j}")));
        h.extend((1..=7).map(|j| format!("tau{j}")));
        h.extend(["fx", "fy", "fz"].map(String::from));
        w.write_record(&h).map_err(|e| LabError::io(path, e))?;
        Ok(LogWriter {
            w,
            path: path.to_path_buf(),
            error: None,
        })
    }

    /// One tick of step `step`. The first error is kept for [`LogWriter::finish`].
    pub fn tick(&mut self, step: &str, r: &TickRecord) {
        if self.error.is_some() {
            return;
        }
        let mut fields: Vec<String> = Vec::with_capacity(19);
        fields.push(format!("{:.4}", r.time));
        fields.push(step.to_string());
        for v in r.q.iter().chain(r.torque.total.iter()) {
            fields.push(format!("{v:.7}"));
        }
        let f = r
            .force
            .as_ref()
            .map_or([f64::NAN; 3], |f| [f.force.x, f.force.y, f.force.z]);
        for v in f {
            fields.push(if v.is_finite() {
                format!("{v:.4}")
            } else {
                String::new()
            });
        }
        if let Err(e) = self.w.write_record(&fields) {
            self.error = Some(e.to_string());
        }
    }

    /// Pushes the rows so far to the disk.
    pub fn flush(&mut self) {
        if self.error.is_none() {
            if let Err(e) = self.w.flush() {
                self.error = Some(e.to_string());
            }
        }
    }

    /// Flushes and reports the first error of the run, naming the file.
    pub fn finish(mut self) -> Result<(), LabError> {
        self.flush();
        match self.error {
            Some(e) => Err(LabError::io(&self.path, e)),
            None => Ok(()),
        }
    }
}

/// One row of truth.csv: A in B's true frame, contact forces by kind, the strongest contact
/// point of A with B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthRow {
    /// Simulation time (s).
    pub time: f64,
    /// A's origin in B's true frame (m).
    pub a_b: Vector3<f64>,
    /// A's z axis in B's true frame.
    pub axis_b: Vector3<f64>,
    /// Normal force between A and B (N).
    pub force_ab_n: f64,
    /// Normal force between the arm's links and B (N).
    pub force_link_b_n: f64,
    /// Normal force between the arm's links and the table (N).
    pub force_link_table_n: f64,
    /// Normal force between A and the table (N).
    pub force_a_table_n: f64,
    /// The strongest contact point of A with B, in B's true frame (m).
    pub contact_b: Option<Vector3<f64>>,
}

/// truth.csv, line-buffered: every row reaches the disk as it is written.
#[derive(Debug)]
pub struct TruthWriter {
    w: csv::Writer<LineWriter<File>>,
    path: PathBuf,
    error: Option<String>,
}

/// truth.csv's columns.
pub const TRUTH_HEADER: [&str; 14] = [
    "time",
    "ax_b",
    "ay_b",
    "az_b",
    "axis_x_b",
    "axis_y_b",
    "axis_z_b",
    "force_ab_n",
    "force_link_b_n",
    "force_link_table_n",
    "force_a_table_n",
    "contact_x_b",
    "contact_y_b",
    "contact_z_b",
];

impl TruthWriter {
    /// Creates the file and writes the header.
    pub fn create(path: &Path) -> Result<TruthWriter, LabError> {
        let f = File::create(path).map_err(|e| LabError::io(path, e))?;
        let mut w = csv::Writer::from_writer(LineWriter::new(f));
        w.write_record(TRUTH_HEADER)
            .and_then(|()| w.flush().map_err(csv::Error::from))
            .map_err(|e| LabError::io(path, e))?;
        Ok(TruthWriter {
            w,
            path: path.to_path_buf(),
            error: None,
        })
    }

    /// Writes one row; the first error is kept for [`TruthWriter::finish`].
    pub fn row(&mut self, r: &TruthRow) {
        if self.error.is_some() {
            return;
        }
        let mut fields: Vec<String> = vec![format!("{:.4}", r.time)];
        for v in r.a_b.iter().chain(r.axis_b.iter()) {
            fields.push(format!("{v:.6}"));
        }
        for v in [
            r.force_ab_n,
            r.force_link_b_n,
            r.force_link_table_n,
            r.force_a_table_n,
        ] {
            fields.push(format!("{v:.3}"));
        }
        match r.contact_b {
            Some(c) => fields.extend(c.iter().map(|v| format!("{v:.6}"))),
            None => fields.extend([String::new(), String::new(), String::new()]),
        }
        // The csv writer buffers; flushing each row hands it to the line buffer, so a killed
        // run keeps every row written.
        if let Err(e) = self
            .w
            .write_record(&fields)
            .and_then(|()| self.w.flush().map_err(csv::Error::from))
        {
            self.error = Some(e.to_string());
        }
    }

    /// Reports the first error of the run, naming the file.
    pub fn finish(mut self) -> Result<(), LabError> {
        if self.error.is_none() {
            if let Err(e) = self.w.flush() {
                self.error = Some(e.to_string());
            }
        }
        match self.error {
            Some(e) => Err(LabError::io(&self.path, e)),
            None => Ok(()),
        }
    }
}
