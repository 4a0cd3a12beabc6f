//! Same seed, same result: the demo run through the library on both plants (ideal and
//! realistic) reproduces tests/reference/demo.json (refreshed only by
//! scripts/refresh-reference.sh) in every field but the wall times and the schema version:
//! bit for bit in an optimised build (see [`EXACT`]). Every sigma must also be the root sum
//! of squares of its statistical and systematic parts.

use serde_json::Value;
use std::path::Path;
use touchfit::task::LoadedTask;
use touchfit_lab::demo::{demo_record, run_demo};
use touchfit_lab::PlantProfile;

fn strip(v: Value) -> Value {
    match v {
        Value::Object(m) => Value::Object(
            m.into_iter()
                .filter(|(k, _)| !matches!(k.as_str(), "wall_time_s" | "wall_s" | "schema_version"))
                .map(|(k, v)| (k, strip(v)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.into_iter().map(strip).collect()),
        v => v,
    }
}

/// Optimised builds must reproduce the reference exactly. An unoptimised build may differ in
/// the last bit of a number (LLVM lowers `powi` differently at different optimisation
/// levels), so there numbers are compared to 1e-9 relative and everything else exactly; CI
/// runs this test with `--release` too.
const EXACT: bool = !cfg!(debug_assertions);

/// The first path at which two JSON values differ.
fn first_difference(a: &Value, b: &Value, at: &str) -> Option<String> {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for k in x.keys().chain(y.keys()) {
                let d = first_difference(
                    x.get(k).unwrap_or(&Value::Null),
                    y.get(k).unwrap_or(&Value::Null),
                    &format!("{at}.{k}"),
                );
                if d.is_some() {
                    return d;
                }
            }
            None
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (p, q))| first_difference(p, q, &format!("{at}[{i}]"))),
        (Value::Number(x), Value::Number(y)) if !EXACT => {
            let (x, y) = (
                x.as_f64().unwrap_or(f64::NAN),
                y.as_f64().unwrap_or(f64::NAN),
            );
            ((x - y).abs() > 1e-9 * x.abs().max(y.abs()))
                .then(|| format!("{at}: {x} against {y} (relative 1e-9)"))
        }
        _ if a == b => None,
        _ => Some(format!("{at}: {a} against {b}")),
    }
}

#[test]
fn the_demo_reproduces_the_reference_record() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let loaded = LoadedTask::from_file(root.join("tasks/cradle.toml")).unwrap();
    let (task, truth) = (loaded.task, loaded.truth.unwrap());
    // Both plants, as `touchfit demo` runs them: same seed, same result under each.
    let plants = [PlantProfile::Ideal, PlantProfile::realistic()];
    let rows = run_demo(&task, &truth, truth.seed, None, &plants, &[]).unwrap();
    let got = serde_json::to_value(demo_record(&task, truth.seed, &rows, 0.0)).unwrap();
    let want: Value = serde_json::from_str(
        &std::fs::read_to_string(root.join("tests/reference/demo.json")).unwrap(),
    )
    .unwrap();
    // Every sigma is the root sum of squares of its parts, and the cradle's declared
    // calibration gives every estimate a systematic part.
    for row in rows.iter().flat_map(|p| &p.rows) {
        for o in [&row.nominal, &row.estimation] {
            for u in &o.execution.updates {
                for (k, (_, s)) in u.sigma_statistical.iter().enumerate() {
                    let (total, sys) = (u.sigma[k].1, u.sigma_systematic[k].1);
                    assert!(sys > 0.0, "{}: no systematic part", u.step);
                    let rss = s.hypot(sys);
                    assert!((total - rss).abs() <= 1e-15 * rss, "{total} against {rss}");
                }
            }
        }
    }
    let (got, want) = (strip(got), strip(want));
    if let Some(d) = first_difference(&got, &want, "demo") {
        panic!("the demo differs from tests/reference/demo.json at {d}");
    }
}
