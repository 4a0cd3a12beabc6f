//! Parsing of the numeric arguments shared by the subcommands.

use anyhow::{bail, Context, Result};
use std::path::PathBuf;
use touchfit::{
    math::{Joints, DOF},
    model::ArmModel,
};

/// Parses a comma- or whitespace-separated list of exactly `n` finite numbers; `what` names
/// the argument in errors.
pub fn parse_numbers(text: &str, n: usize, what: &str) -> Result<Vec<f64>> {
    let vals: Vec<f64> = text
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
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
    }
}
