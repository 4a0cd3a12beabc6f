//! Parsing of the numeric arguments shared by the subcommands.

use anyhow::{bail, Context, Result};
use std::path::PathBuf;
use touchfit::{
    math::{Joints, DOF},
    model::ArmModel,
};

/// Parses a comma- or whitespace-separated list of exactly `n` finite numbers; `what` names
/// the argument in errors. An empty field between commas (`0.5,,0`) is an error: skipping
/// it would shift every later number to the wrong joint.
pub fn parse_numbers(text: &str, n: usize, what: &str) -> Result<Vec<f64>> {
    let mut fields = Vec::new();
    let commas = text.matches(',').count();
    for (k, field) in text.split(',').enumerate() {
        let before = fields.len();
        fields.extend(field.split_whitespace());
        if fields.len() == before && commas > 0 {
            bail!(
                "{what}: field {} of the comma-separated list is empty (after {} numbers)",
                k + 1,
                before
            );
        }
    }
    let vals: Vec<f64> = fields
        .into_iter()
        .enumerate()
        .map(|(i, s)| {
            let v: f64 = s
                .parse()
                .with_context(|| format!("{what}: entry {} ({s:?}) is not a number", i + 1))?;
            if !v.is_finite() {
                bail!("{what}: entry {} is not finite", i + 1);
            }
            Ok(v)
        })
        .collect::<Result<_>>()?;
    if vals.len() != n {
        bail!("{what}: expected {n} numbers, found {}", vals.len());
    }
    Ok(vals)
}

/// Largest JSON input (`fit`, `convert`; bytes).
pub const MAX_INPUT_FILE_BYTES: u64 = 64 << 20;

/// Reads a text input given on the command line: a regular file (not `/dev/zero`, whose
/// reading never ended) of at most [`MAX_INPUT_FILE_BYTES`].
pub fn read_input_text(path: &std::path::Path) -> Result<String> {
    let bytes = touchfit::model::read_regular_file(path, MAX_INPUT_FILE_BYTES)
        .with_context(|| format!("cannot read {}", path.display()))?;
    String::from_utf8(bytes).with_context(|| format!("{} is not UTF-8 text", path.display()))
}

/// Parses 7 joint angles (rad).
pub fn parse_joints(text: &str, what: &str) -> Result<Joints> {
    Ok(Joints::from_row_slice(&parse_numbers(text, DOF, what)?))
}

/// The arm model: the WAM unless a model file is given (URDF if it ends in `.urdf`, TOML
/// otherwise).
pub fn load_model(path: Option<&PathBuf>) -> Result<ArmModel> {
    match path {
        Some(p) => Ok(ArmModel::from_file(p)?),
        None => Ok(ArmModel::wam()),
    }
}

/// A count argument within `[LO, HI]` (clap value parser): the error names the bound, and
/// clap adds the flag. Unbounded counts once allocated gigabytes (`--trials 2^64-1`),
/// panicked (`--reps 18446744073709551615`: capacity overflow) or spent a minute creating
/// threads (`--jobs 100000`).
pub fn count_in<const LO: usize, const HI: usize>(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(v) if (LO..=HI).contains(&v) => Ok(v),
        Ok(v) => Err(format!("{v} is outside the allowed range [{LO}, {HI}]")),
        Err(_) => Err(format!("not a whole number in [{LO}, {HI}]")),
    }
}

/// Smallest and largest `ik --step` (rad): the theta3 grid of 3.1.2. Below 1e-4 rad the
/// grid over joint 3's range has more than 50 000 points (`--step 1e-300` never ended, and
/// at 1e-20 the grid arithmetic lost the solutions); above 0.5 rad it misses branches.
pub const THETA3_STEP_RAD: (f64, f64) = (1e-4, 0.5);

/// `ik --step` within [`THETA3_STEP_RAD`] (clap value parser).
pub fn theta3_step(text: &str) -> Result<f64, String> {
    let (lo, hi) = THETA3_STEP_RAD;
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && (lo..=hi).contains(&v) => Ok(v),
        Ok(v) => Err(format!(
            "{v} rad is outside the allowed range [{lo}, {hi}] rad"
        )),
        Err(_) => Err(format!("not a number in [{lo}, {hi}] rad")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_parse_and_errors_name_the_entry() {
        assert_eq!(
            parse_numbers("1, 2 3", 3, "x").unwrap(),
            vec![1.0, 2.0, 3.0]
        );
        let e = parse_numbers("1,zz,3", 3, "--joints")
            .unwrap_err()
            .to_string();
        assert!(e.contains("--joints") && e.contains("entry 2"), "{e}");
        let e = parse_numbers("1,2", 3, "--joints").unwrap_err().to_string();
        assert!(e.contains("expected 3"), "{e}");
        assert!(parse_numbers("1,nan,3", 3, "x").is_err());
        // Issue 18: an empty field is an error, not skipped.
        for bad in ["0.5,,0", ",1,2", "1,2,", "1, ,2"] {
            let e = parse_numbers(bad, 2, "--joints").unwrap_err().to_string();
            assert!(e.contains("--joints") && e.contains("empty"), "{bad}: {e}");
        }
        assert_eq!(parse_numbers(" 1 2 ", 2, "x").unwrap(), vec![1.0, 2.0]);
    }

    #[test]
    fn counts_and_steps_are_bounded() {
        assert_eq!(count_in::<1, 10>("10"), Ok(10));
        assert!(count_in::<1, 10>("0").unwrap_err().contains("[1, 10]"));
        assert!(count_in::<1, 10>("18446744073709551615").is_err());
        assert!(count_in::<1, 10>("1e8").is_err());
        assert!(count_in::<1, 10>("-1").is_err());
        assert_eq!(theta3_step("0.01"), Ok(0.01));
        for bad in ["1e-8", "1e-300", "1e-20", "nan", "inf", "-0.01", "2"] {
            assert!(theta3_step(bad).is_err(), "{bad}");
        }
    }
}
