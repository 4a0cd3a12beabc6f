//! `touchfit bench`: speed figures measured side by side in one run.
//!
//! Each area of the library has a module here that returns [`BenchRow`]s; the command
//! prints them as a table or as JSON. Ratios are of medians over repeated runs, measured in
//! the same process one after the other, so that machine noise affects both sides alike.

use anyhow::Result;
use clap::Args;
use serde::Serialize;
use std::time::Instant;

mod assembly;
mod control;
mod estimate;
mod geometry;
mod kinematics;
mod path;
mod sim;

/// One measured figure.
#[derive(Debug, Clone, Serialize)]
pub struct BenchRow {
    /// Area (kinematics, path, geometry, ...).
    pub section: String,
    /// What was measured.
    pub name: String,
    /// The figure.
    pub value: f64,
    /// Its unit ("ns", "ratio", "evaluations", ...).
    pub unit: String,
    /// How it was measured or what it compares.
    pub note: String,
}

impl BenchRow {
    /// A row.
    pub fn new(section: &str, name: &str, value: f64, unit: &str, note: impl Into<String>) -> Self {
        BenchRow {
            section: section.into(),
            name: name.into(),
            value,
            unit: unit.into(),
            note: note.into(),
        }
    }
}

/// Median wall time in nanoseconds of `f` over `reps` repetitions (after one warm-up call).
pub fn median_ns<T>(reps: usize, mut f: impl FnMut() -> T) -> f64 {
    std::hint::black_box(f());
    let mut t: Vec<f64> = (0..reps.max(1))
        .map(|_| {
            let s = Instant::now();
            std::hint::black_box(f());
            s.elapsed().as_nanos() as f64
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// Arguments of `touchfit bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Print JSON: {"rows": [{section, name, value, unit, note}, ...]}.
    #[arg(long)]
    pub json: bool,
    /// Fewer repetitions (for smoke tests); the figures are noisier.
    #[arg(long)]
    pub quick: bool,
    /// Run only these sections (repeatable): kinematics, control, path, estimate, geometry,
    /// sim, assembly. Default: all of them.
    #[arg(long = "section", value_name = "SECTION", value_parser = clap::builder::PossibleValuesParser::new(SECTIONS.map(|(name, _)| name)))]
    pub sections: Vec<String>,
}

/// A section's measurement: its rows (fewer repetitions with `quick`).
type Section = fn(bool) -> Vec<BenchRow>;

/// The bench's sections, in the order they run.
const SECTIONS: [(&str, Section); 7] = [
    ("kinematics", kinematics::run),
    ("control", control::run),
    ("path", path::run),
    ("estimate", estimate::run),
    ("geometry", geometry::run),
    ("sim", sim::run),
    ("assembly", assembly::run),
];

/// Runs every section and prints the rows.
pub fn run(a: &BenchArgs) -> Result<()> {
    let mut rows: Vec<BenchRow> = Vec::new();
    let wanted = |s: &str| a.sections.is_empty() || a.sections.iter().any(|w| w == s);
    for (name, section) in SECTIONS {
        if wanted(name) {
            rows.extend(section(a.quick));
        }
    }
    if a.json {
        println!("{}", serde_json::json!({ "rows": rows }));
    } else {
        println!(
            "{:<12} {:<48} {:>14} {:<12} note",
            "section", "figure", "value", "unit"
        );
        for r in &rows {
            println!(
                "{:<12} {:<48} {:>14.4} {:<12} {}",
                r.section, r.name, r.value, r.unit, r.note
            );
        }
    }
    Ok(())
}
